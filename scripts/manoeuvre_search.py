"""Search test-2-like geometries for a convex-combination manoeuvre (section 4, test 2).

The paper reports that near its first obstacle convex combination reverses the
linear velocity (a local minimum) while dynamical sequencing does not.  This
script draws random variants of ``vnav/models/scenarios/test2.yaml`` (position,
radius and height of O1 and O2, start heading and pan), runs convex
combination on the first ``--t-end`` seconds (the part near the obstacles) and
counts reversals of v after ``--skip`` seconds (a reversal at the very start is
occlusion avoidance backing away from an occluder the robot starts next to).

    python scripts/manoeuvre_search.py --samples 40 --seed 7 --jobs 2

runs variants until ``--samples`` of them have moved (variants whose landmark is
hidden at the start stop at once and are counted apart) and prints one row per
variant and a summary; ``--csv FILE`` keeps the rows.

``--family graze`` draws a narrower family instead: one tall obstacle O1 beside
the straight way to the landmark, at 0.30-0.55 m from the body's path (inside
xi_0, outside xi_-), so that near it the collision and occlusion risks come
together while mu_coll stays below 1 (the situation section 4 describes for
test 2), and a low O2 off the path.  ``vnav/models/scenarios/test2.yaml`` is the
variant of ``--family graze --samples 30 --seed 5 --t-end 40`` with two
reversals:

    python scripts/manoeuvre_search.py --family graze --samples 30 --seed 5 --t-end 40

``--family low_and_tall`` separates the two risks: a low O1 grazed inside xi_0 and a tall O2 near the line
of sight beyond it.  A run the engine stopped says so in ``outcome`` (``zeno in navigate``), and
``max_pan_rate`` shows a blow-up of the pan; ``heading_range_deg`` above 180 says the base went back on
itself (it circled an obstacle) and ``max_abs_pan_deg`` how far the pan turned to keep the landmark.

``--family tall_across`` moves graze's tall O1 nearer the way (from 0.2 m across the body's path to 0.3 m
beside it) and ``--family low_across`` puts a low O1 across the way with a tall O2 beyond it: the searches
for a test-2 manoeuvre at stiffer collision avoidance (``--set lambda_ca=2 --set k_coll=0.2 --set
beta_ca=0.06``, docs/theory.md).

``--family near_test2`` perturbs test 2 itself (its robustness, docs/theory.md).  ``--family test1_like``
puts two low obstacles beside test 1's path (how often each strategy gets past both, docs/theory.md):

    python scripts/manoeuvre_search.py --family test1_like --samples 24 --seed 2 --strategy dynamical --t-end 200
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import functools
import math
import sys
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


@functools.lru_cache(maxsize=None)
def stored_scenario(name: str):
    """A scenario of vnav/models/scenarios, read once per process (draws and runs reuse it)."""
    from vnav.scenario import load_scenario
    return load_scenario(ROOT / "vnav" / "models" / "scenarios" / f"{name}.yaml")


def draw(rng) -> dict:
    """One random variant: two obstacles (0.1 m high: only a danger for the base; 1.5 m: can hide
    the landmark) and a start pose."""
    return {
        "o1": (rng.uniform(1.5, 3.5), rng.uniform(-0.3, 1.0), rng.uniform(0.25, 0.6), float(rng.choice([0.1, 1.5]))),
        "o2": (rng.uniform(2.5, 4.5), rng.uniform(-1.2, 1.2), rng.uniform(0.2, 0.35), float(rng.choice([0.1, 1.5]))),
        "theta_deg": rng.uniform(-15.0, 15.0),
        "pan_deg": rng.uniform(-25.0, 25.0),
    }


def _tall_beside(rng, radii: tuple, clearances: tuple) -> dict:
    """A tall O1 of radius in ``radii`` at x = 2.5-5 m, its surface ``clearances`` (m) from the body's path
    along the straight way y = 0 (negative: across it), on either side; a low O2 off the path."""
    radius, x, clearance = rng.uniform(*radii), rng.uniform(2.5, 5.0), rng.uniform(*clearances)
    side = float(rng.choice([-1, 1]))
    return {"o1": (x, side * (radius + 0.25 + clearance), radius, 1.5), "o2": (6.0, -2.5 * side, 0.2, 0.1),
            "theta_deg": rng.uniform(-5.0, 5.0), "pan_deg": rng.uniform(-5.0, 5.0)}


def draw_graze(rng) -> dict:
    """One tall obstacle grazed by the straight way to the landmark (see the module docstring)."""
    return _tall_beside(rng, (0.3, 0.6), (0.3, 0.55))


def draw_tall_across(rng) -> dict:
    """``graze`` with O1 nearer the way: its surface from 0.2 m across the body's path to 0.3 m beside it
    (radius 0.25-0.6 m), so that the collision risk is straight ahead (xi_- is reached unless the base turns
    away) while O1's border is near the landmark in the image."""
    return _tall_beside(rng, (0.25, 0.6), (-0.2, 0.3))


def draw_low_across(rng) -> dict:
    """A low O1 across the straight way (radius 0.3-0.8 m, centre 0-0.6 m off it, at x = 2.5-4 m: the body's
    path along the way crosses it, or passes at most 5 cm from it, as in the head-on family) and a tall O2
    (radius 0.2-0.35 m) whose centre is 1-2 m beyond O1's far side and 0.3-0.9 m off the line of sight, on
    either side, near the way out. The two are not always 2 d+ apart."""
    r1 = rng.uniform(0.3, 0.8)
    o1 = (rng.uniform(2.5, 4.0), float(rng.choice([-1, 1])) * rng.uniform(0.0, 0.6), r1, 0.1)
    o2 = (o1[0] + r1 + rng.uniform(1.0, 2.0), float(rng.choice([-1, 1])) * rng.uniform(0.3, 0.9),
          rng.uniform(0.2, 0.35), 1.5)
    return {"o1": o1, "o2": o2, "theta_deg": rng.uniform(-3.0, 3.0), "pan_deg": rng.uniform(-3.0, 3.0)}


def draw_near_test2(rng) -> dict:
    """test2.yaml with O1 moved by up to 10 cm along x, 5 cm along y, its radius changed by up to
    3 cm and the start angles by up to 2 degrees: is the test-2 finding robust?"""
    test2 = stored_scenario("test2")
    o1, o2 = test2.obstacles[:2]
    theta, pan = (math.degrees(a) for a in test2.start[2:])
    x, y, radius = o1.x + rng.uniform(-0.1, 0.1), o1.y + rng.uniform(-0.05, 0.05), o1.radius + rng.uniform(-0.03, 0.03)
    return {"o1": (x, y, radius, o1.height), "o2": (o2.x, o2.y, o2.radius, o2.height),
            "theta_deg": theta + rng.uniform(-2.0, 2.0), "pan_deg": pan + rng.uniform(-2.0, 2.0)}


def draw_low_and_tall(rng) -> dict:
    """Two obstacles that bring the two risks from different places: a low O1 (0.1 m: a danger for the base
    only) beside the straight way, its surface 0.30-0.55 m from the body's path (inside xi_0), at x = 2-3.5 m,
    and a tall O2 (1.5 m: it can hide the landmark) at x = 3.8-5 m, 0.35-0.9 m off the line of sight, on
    either side of it."""
    r1 = rng.uniform(0.25, 0.45)
    y1 = float(rng.choice([-1, 1])) * (0.25 + r1 + rng.uniform(0.30, 0.55))
    r2 = rng.uniform(0.2, 0.4)
    return {"o1": (rng.uniform(2.0, 3.5), y1, r1, 0.1),
            "o2": (rng.uniform(3.8, 5.0), float(rng.choice([-1, 1])) * rng.uniform(0.35, 0.9), r2, 1.5),
            "theta_deg": rng.uniform(-3.0, 3.0), "pan_deg": rng.uniform(-3.0, 3.0)}


#: test 1 without obstacles: M's path (x, y) sampled from the runs (both strategies pass within a few cm)
TEST1_PATH = np.array([[0.79, -0.33], [1.06, -0.44], [2.0, -0.58], [2.29, -0.63], [2.82, -0.57], [3.0, -0.58],
                       [3.33, -0.49], [3.45, -0.5], [3.68, -0.42], [3.76, -0.43], [3.92, -0.35], [3.98, -0.36],
                       [4.1, -0.3]])


#: where test1_like puts its two obstacles along x (m)
TEST1_RANGES = ((1.6, 2.3), (3.2, 3.9))


def draw_test1_like(rng) -> dict:
    """test 1's start with two low obstacles beside its obstacle-free path, one near x = 1.6-2.3 m and one
    near x = 3.2-3.9 m, each on the path's normal with its surface 0.05-0.25 m from the body there, on
    either side, at least 1.45 m apart (surfaces) and outside d+ of the robot at the goal (the spacing
    and the goal assumptions of section 2.5.1): does each strategy get past both?"""
    from vnav.scenario import Obstacle
    test1 = stored_scenario("test1")
    xs, ys = TEST1_PATH.T
    while True:
        obstacles = []
        for low, high in TEST1_RANGES:
            x, r, c, side = rng.uniform(low, high), rng.choice([0.25, 0.3]), rng.uniform(0.05, 0.25), rng.choice([-1, 1])
            y = np.interp(x, xs, ys)
            heading = math.atan((np.interp(x + 0.05, xs, ys) - np.interp(x - 0.05, xs, ys)) / 0.1)
            offset = side * (r + 0.25 + c)
            obstacles.append((x - offset * math.sin(heading), y + offset * math.cos(heading), float(r), 0.1))
        (a, b) = obstacles
        if (math.hypot(a[0] - b[0], a[1] - b[1]) - a[2] - b[2] >= 1.45
                and min(test1.goal_clearance(Obstacle("O", *o)) for o in obstacles) >= test1.envelopes.d_plus):
            return {"o1": a, "o2": b, "theta_deg": 0.0, "pan_deg": -26.0}


FAMILIES = {"variants": draw, "graze": draw_graze, "near_test2": draw_near_test2, "test1_like": draw_test1_like,
            "low_and_tall": draw_low_and_tall, "tall_across": draw_tall_across, "low_across": draw_low_across}


def run_variant(variant: dict, strategy: str, t_end: float, skip: float, params: dict | None = None) -> dict:
    warnings.simplefilter("ignore")
    from vnav.study.metrics import count_manoeuvres
    from vnav.runner import run
    from vnav.scenario import Obstacle

    base = stored_scenario("test2")
    obstacles = [Obstacle(name, *values) for name, values in (("O1", variant["o1"]), ("O2", variant["o2"]))]
    scenario = dataclasses.replace(base, obstacles=obstacles,
                                   start=(0.0, 0.0, math.radians(variant["theta_deg"]),
                                          math.radians(variant["pan_deg"])))
    row = {"o1": " ".join(f"{v:.2f}" for v in variant["o1"]), "o2": " ".join(f"{v:.2f}" for v in variant["o2"]),
           "theta_deg": round(variant["theta_deg"], 1), "pan_deg": round(variant["pan_deg"], 1),
           "strategy": strategy}
    try:
        _, trace = run(scenario, strategy, t_end=t_end, params=params)
    except ValueError as error:          # e.g. a start inside an obstacle
        return {**row, "outcome": f"rejected: {error}"}
    grid = np.arange(0.0, trace.final_t, 0.02)
    if len(grid) < 2:
        return {**row, "outcome": f"stopped at t=0 ({trace.final_mode})"}
    qdot = np.array(trace.evaluate(lambda ns: [float(u) for u in ns["qdot"]], grid))
    heading, pan = np.array(trace.evaluate(lambda ns: [float(ns["theta"]), float(ns["pan"])], grid)).T
    v = qdot[:, 0]
    mu_coll = np.array(trace.evaluate(lambda ns: float(ns["mu_coll"]) if "mu_coll" in ns else math.nan, grid))
    late = grid > skip
    # the obstacles whose xi_0 the base entered (convex) or whose xi_- started collision avoidance (dynamical)
    met = sorted({int(e.discrete_after["coll_track"]) for e in trace.events
                  if e.name in ("coll_zone", "coll_retarget")} if strategy == "convex" else
                 {int(e.discrete_after["coll_obstacle"]) for e in trace.events if e.target == "ca" and e.source != "ca"})
    # a run the engine stopped (zeno, error) says so: its reversals may be a blow-up, not a manoeuvre
    outcome = trace.final_mode if trace.status in ("completed", "terminal") else f"{trace.status} in {trace.final_mode}"
    return {**row, "outcome": outcome, "t_s": round(float(trace.final_t), 1),
            "obstacles_met": " ".join(f"O{i + 1}" for i in met) or "none",
            "reversals_after_skip": count_manoeuvres(v[late]), "reversals_all": count_manoeuvres(v),
            "min_v_after_skip": round(float(np.min(v[late])), 3) if late.any() else None,
            "t_min_v": round(float(grid[late][np.argmin(v[late])]), 2) if late.any() else None,
            "max_mu_coll": round(float(np.nanmax(mu_coll)), 2) if np.isfinite(mu_coll).any() else None,
            "max_pan_rate": round(float(np.max(np.abs(qdot[:, 2]))), 2),
            # a base that has turned through more than 180 deg has gone back on itself (circled an obstacle)
            "heading_range_deg": round(math.degrees(float(np.ptp(heading))), 1),
            "max_abs_pan_deg": round(math.degrees(float(np.max(np.abs(pan)))), 1)}


def main(argv=None) -> int:
    from vnav.cli import JOBS_HELP, assignment, check_parameters, worker_count
    from hybrid.sweep import default_jobs
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--samples", type=int, default=40)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--strategy", default="convex")
    parser.add_argument("--t-end", type=float, default=30.0)
    parser.add_argument("--skip", type=float, default=2.0, help="ignore reversals before this time (s)")
    parser.add_argument("--jobs", type=worker_count, default=None, help=JOBS_HELP % default_jobs())
    parser.add_argument("--csv")
    parser.add_argument("--family", choices=sorted(FAMILIES), default="variants",
                        help="what to draw: test-2 variants (default) or another family (module docstring)")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", type=assignment,
                        help="a model parameter (a gain) for every run, e.g. --set lambda_ca=2 (repeatable)")
    one = parser.add_argument_group("one given variant instead of a random search")
    one.add_argument("--o1", type=float, nargs=4, metavar=("X", "Y", "R", "H"))
    one.add_argument("--o2", type=float, nargs=4, metavar=("X", "Y", "R", "H"), default=(3.9, -1.1, 0.25, 0.3))
    one.add_argument("--theta", type=float, default=0.0, help="start heading (deg)")
    one.add_argument("--pan", type=float, default=0.0, help="start pan angle (deg)")
    args = parser.parse_args(argv)
    params = dict(args.set)
    check_parameters(parser, params, [args.strategy])
    if args.o1:
        variant = {"o1": tuple(args.o1), "o2": tuple(args.o2), "theta_deg": args.theta, "pan_deg": args.pan}
        row = run_variant(variant, args.strategy, args.t_end, args.skip, params)
        print(", ".join(f"{k}={v}" for k, v in row.items()))
        return 0
    rng = np.random.default_rng(args.seed)
    rows: list[dict] = []
    ran: list[dict] = []
    # variants whose landmark is hidden at the start stop at once: draw until --samples have run
    with ProcessPoolExecutor(max_workers=args.jobs or default_jobs()) as pool:
        while len(ran) < args.samples and len(rows) < 20 * args.samples:
            variants = [FAMILIES[args.family](rng) for _ in range(2 * (args.samples - len(ran)))]
            for row in pool.map(run_variant, variants, [args.strategy] * len(variants),
                                [args.t_end] * len(variants), [args.skip] * len(variants),
                                [params] * len(variants)):
                if len(ran) >= args.samples:
                    break
                rows.append(row)
                print(", ".join(f"{k}={v}" for k, v in row.items()), flush=True)
                if "reversals_after_skip" in row:
                    ran.append(row)
    late = [r for r in ran if r["reversals_after_skip"] > 0]
    early = [r for r in ran if r["reversals_all"] > r["reversals_after_skip"]]
    print(f"\n{len(rows)} variants, {len(ran)} ran ({len(rows) - len(ran)} stopped at once: the landmark hidden "
          f"or the start inside an obstacle); {len(early)} reversed v before {args.skip:g} s, {len(late)} after; "
          f"{sum(r['heading_range_deg'] > 180 for r in ran)} turned the base through more than 180 deg.")
    if args.csv:
        names = list(dict.fromkeys(k for r in rows for k in r))   # every field, in first-seen order
        with open(args.csv, "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=names)
            writer.writeheader()
            writer.writerows(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
