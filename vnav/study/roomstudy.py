"""Both strategies over random rooms (``vnav study --rooms N``): success rates with confidence intervals,
outcomes paired by room, every failure classified, and the figures and report that show them.

The rooms are :mod:`vnav.study.rooms`'; the runs go through :func:`vnav.study.sweep.sweep` (all local cores, or a Dask
cluster), one table per control (continuous, the paper's 100 ms hold), each row streamed to
``OUT/runs_<control>.csv`` as its run ends, so an interrupted study ``--resume``s with no run lost or made
twice.  Everything the report says is computed here from those tables.
"""

from __future__ import annotations

import math
from collections import Counter
from pathlib import Path

import numpy as np

from .rooms import Knobs, generate, write_rooms
from .visibility import KEPT, LOST, UNDECIDED

STRATEGIES = ("convex", "dynamical")
#: the controls of the study: name -> hold period (None: continuous control)
CONTROLS = {"continuous": None, "100ms": 0.1}
#: outcome of a run that did not arrive, by its status (``classify`` refines Remark-1 stops)
FAILURES = {"collision": "collision", "occlusion_unavoidable": "Remark-1 stop", "timeout": "timeout",
            "error": "engine error", "zeno": "chattering (Zeno)"}
#: a Remark-1 stop that neither strategy got past, by the room's verdict (vnav.study.visibility)
VIEW_CLASSES = {KEPT: "avoidable (a path keeps the landmark in view)",
                LOST: "unavoidable (no path keeps the landmark in view)",
                UNDECIDED: "not decided (by the grid of views)"}
#: metrics summarised over the runs (median and the 10th-90th percentiles)
SUMMARISED = {"t_final_s": "time to goal (s)", "path_length_m": "path length (m)",
              "min_clearance_m": "minimum clearance (m)", "peak_linear_acceleration": "peak dv/dt (m/s²)",
              "peak_angular_acceleration": "peak dω/dt (rad/s²)", "max_control_jump": "largest jump of q̇",
              "manoeuvres": "reversals of v", "heading_range_deg": "range of the heading (deg)"}


#: what the report shows of the runs of one outcome (their medians): when it ended, how fast the robot went,
#: how near it came to an obstacle
STATUS_FACTS = ("t_final_s", "max_speed", "min_clearance_m", "time_in_ca_s", "time_in_oa_s")


def wilson(successes: int, runs: int) -> tuple[float, float]:
    """The 95 % Wilson score interval of a success rate (scipy's ``binomtest``), (nan, nan) for no runs."""
    if runs == 0:
        return math.nan, math.nan
    from scipy.stats import binomtest
    interval = binomtest(successes, runs).proportion_ci(0.95, method="wilson")
    return float(interval.low), float(interval.high)


def mcnemar(only_a: int, only_b: int) -> float:
    """Exact two-sided McNemar p-value of paired outcomes: are the rooms only one strategy gets through
    equally likely to be either's?  1.0 when no room separates them."""
    if only_a + only_b == 0:
        return 1.0
    from scipy.stats import binomtest
    return float(binomtest(only_a, only_a + only_b, 0.5).pvalue)


def classify(row: dict, other: dict | None, view: str | None = None) -> str:
    """What a run's outcome was: ``arrived``, or why it did not.  A Remark-1 stop in a room the other
    strategy got through is *avoidable* (a weakness of this controller, not of the room); one where both
    failed is judged by ``view``, the room's :func:`vnav.study.visibility.room_verdict` (could any path have
    kept the landmark in view, out of every ξ-?), and is *not shown avoidable* without it."""
    if row["success"]:
        return "arrived"
    what = FAILURES.get(row["status"], row["status"])
    if row["status"] == "occlusion_unavoidable":
        if other is not None and other["success"]:
            return f"{what}, avoidable (the other strategy arrived)"
        return f"{what}, {VIEW_CLASSES.get(view, 'not shown avoidable')}"
    if row["status"] == "arrived":   # arrived, but through an obstacle or with the landmark hidden on the way
        return "arrived with a collision or an occlusion"
    return what


def needs_view(row: dict, other: dict | None) -> bool:
    """Is ``row`` a Remark-1 stop that only the room's geometry can classify (the other strategy failed too)?"""
    return row["status"] == "occlusion_unavoidable" and not row["success"] and not (other and other["success"])


def _other(strategy: str) -> str:
    return "dynamical" if strategy == "convex" else "convex"


def _by_room(rows) -> dict:
    """``{(scenario, strategy): row}``."""
    return {(row["scenario"], row["strategy"]): row for row in rows}


def _success_by(runs, group_of, groups) -> dict:
    """For each of ``groups`` (in that order, those with runs): its runs, how many arrived, Wilson's interval,
    and its runs' outcomes by status; ``group_of(row)`` names a run's group."""
    found = {}
    for name in groups:
        group = [r for r in runs if group_of(r) == name]
        if group:
            k = sum(bool(r["success"]) for r in group)
            found[name] = {"runs": len(group), "arrived": k, "interval": wilson(k, len(group)),
                           "statuses": dict(Counter(r["status"] for r in group).most_common())}
    return found


def summarise(rows: list[dict], rooms: dict, starts: dict | None = None, views: dict | None = None,
              placed: dict | None = None) -> dict:
    """The study's numbers for one control: per strategy the success rate and its interval, the outcomes,
    the share of runs that needed each avoidance, the metrics' distributions, success by clutter and by where
    the start lies among the image's envelopes; the outcomes paired by room.  ``rooms`` maps each room's name
    to its number of tall obstacles, ``starts`` to its :func:`start_band` (None: not summarised), ``views`` to
    its :func:`vnav.study.visibility.room_verdict` where one was made; ``placed`` gives each room's band of
    each :data:`PLACED` knob (:func:`room_facts`)."""
    table = _by_room(rows)
    names = sorted(rooms)
    result = {"rooms": len(names), "strategies": {}, "paired": {}}
    for strategy in STRATEGIES:
        runs = [table[(name, strategy)] for name in names if (name, strategy) in table]
        other = _other(strategy)
        wins = sum(bool(r["success"]) for r in runs)
        low, high = wilson(wins, len(runs))
        outcomes = Counter(classify(r, table.get((r["scenario"], other)), (views or {}).get(r["scenario"]))
                           for r in runs)
        arrived = [r for r in runs if r["success"]]
        metrics = {}
        for key in SUMMARISED:
            values = np.array([r[key] for r in (arrived if key in ("t_final_s", "path_length_m") else runs)
                               if r.get(key) is not None], dtype=float)
            metrics[key] = (None if not len(values) else
                            dict(zip(("p10", "median", "p90"), map(float, np.percentile(values, [10, 50, 90])))))
        by_clutter = _success_by(runs, lambda r: rooms[r["scenario"]], sorted(set(rooms.values())))
        by_start = {} if starts is None else _success_by(runs, lambda r: starts[r["scenario"]], START_BANDS)
        by_knob = {name: _success_by(runs, lambda r, rooms_=knob["rooms"]: rooms_[r["scenario"]], knob["bands"])
                   for name, knob in (placed or {}).items()}
        by_status = {}
        for status in sorted({r["status"] for r in runs}):
            group = [r for r in runs if r["status"] == status]
            by_status[status] = {"runs": len(group), **{key: _median(group, key) for key in STATUS_FACTS}}
        result["strategies"][strategy] = {
            "runs": len(runs), "arrived": wins, "rate": wins / len(runs) if runs else math.nan,
            "interval": (low, high), "outcomes": dict(outcomes.most_common()),
            "needed_oa": _share(runs, lambda r: (r.get("time_in_oa_s") or 0) + (r.get("time_in_blend_s") or 0) > 0),
            "needed_ca": _share(runs, lambda r: (r.get("time_in_ca_s") or 0) > 0),
            "turned_round": _share(runs, lambda r: (r.get("heading_range_deg") or 0) > 180),
            "metrics": metrics, "by_tall_obstacles": by_clutter, "by_start": by_start, "by_knob": by_knob,
            "by_status": by_status,
            "stops": dict(Counter(f"{r.get('stop_danger') or 'unknown'}, in {r.get('stop_controller') or 'unknown'}"
                                  for r in runs if r["status"] == "occlusion_unavoidable").most_common()),
            "wall_s": float(sum(r.get("wall_s") or 0.0 for r in runs))}
    pairs = [(table[(n, "convex")]["success"], table[(n, "dynamical")]["success"]) for n in names
             if (n, "convex") in table and (n, "dynamical") in table]
    both, neither = sum(a and b for a, b in pairs), sum(not a and not b for a, b in pairs)
    only_convex, only_dynamical = sum(a and not b for a, b in pairs), sum(b and not a for a, b in pairs)
    result["paired"] = {"rooms": len(pairs), "both": both, "neither": neither, "only_convex": only_convex,
                        "only_dynamical": only_dynamical, "mcnemar_p": mcnemar(only_convex, only_dynamical)}
    return result


def _median(rows, key):
    values = [r[key] for r in rows if r.get(key) is not None]
    return float(np.median(values)) if values else None


def _share(runs, test) -> float:
    return sum(1 for r in runs if test(r)) / len(runs) if runs else math.nan


#: where a room's start lies among the envelopes of the image (eq 6, 18): the nearest tall obstacle's
#: silhouette in the first image within D-, between D- and D0, between D0 and D+, or farther (or none)
START_BANDS = ("inside Ξ-", "Ξ- to Ξ0", "Ξ0 to Ξ+", "outside Ξ+")


def start_band(d_occ_px: float, envelopes=None) -> str:
    """The :data:`START_BANDS` name of a start whose nearest tall silhouette is ``d_occ_px`` from the features
    (``inf``: none in the image), against ``envelopes``' D-, D0, D+ (the rooms': :class:`vnav.scenario.Envelopes`)."""
    from ..scenario import Envelopes
    env = envelopes or Envelopes()
    for limit, band in zip((env.D_minus, env.D_0, env.D_plus), START_BANDS):
        if d_occ_px <= limit:
            return band
    return START_BANDS[-1]


#: the knobs drawn once per room that the report splits the success by: (name, what it is, unit)
PLACED = (("distance_m", "the landmark's distance", "m"), ("bearing_deg", "the landmark's bearing", "deg"),
          ("pan_deg", "the initial pan off the landmark", "deg"))
#: the bands of each of them: the knob's range cut in this many equal parts
PLACED_BANDS = 3


def placed_values(scene) -> dict:
    """The :data:`PLACED` knobs' values in ``scene``: the landmark's distance and bearing from the start
    (its absolute value, against the heading), and the pan's absolute offset from the landmark's direction."""
    x, y, theta, pan = scene.start
    bearing = math.atan2(scene.landmark.y - y, scene.landmark.x - x) - theta
    return {"distance_m": math.hypot(scene.landmark.x - x, scene.landmark.y - y),
            "bearing_deg": abs(math.degrees(bearing)), "pan_deg": abs(math.degrees(pan - bearing))}


def placed_bands(knobs: Knobs) -> dict:
    """``{knob: [(low, high, label), ...]}``: the bands of each :data:`PLACED` knob over its range."""
    ranges = {"distance_m": knobs.distance_m, "bearing_deg": (0.0, knobs.bearing_deg),
              "pan_deg": (0.0, knobs.pan_deg)}
    found = {}
    for name, _, unit in PLACED:
        edges = np.linspace(*ranges[name], PLACED_BANDS + 1)
        found[name] = [(float(a), float(b), f"{a:.3g}–{b:.3g} {unit}") for a, b in zip(edges[:-1], edges[1:])]
    return found


def _band_of(value: float, bands) -> str:
    for low, high, label in bands:
        if value <= high:
            return label
    return bands[-1][2]


def room_facts(paths, knobs: Knobs = Knobs()) -> tuple[dict, dict, dict]:
    """Each room's number of tall obstacles (those that can hide the landmark), its :func:`start_band` and the
    band of each :data:`PLACED` knob, by its name: ``(clutter, starts, placed)``, ``placed`` as ``{knob:
    {"bands": labels in order, "rooms": {room: label}}}``; each room's file read once."""
    from ..scenario import load_scenario
    from .rooms import nearest_occluder_px
    bands = placed_bands(knobs)
    clutter, starts = {}, {}
    placed = {name: {"bands": [label for _, _, label in bands[name]], "rooms": {}} for name, _, _ in PLACED}
    for path in paths:
        scene = load_scenario(path)
        lowest = float(np.min(scene.landmark.points()[:, 2]))
        clutter[scene.name] = sum(1 for ob in scene.obstacles if ob.height >= lowest)
        starts[scene.name] = start_band(nearest_occluder_px(scene), scene.envelopes)
        for name, value in placed_values(scene).items():
            placed[name]["rooms"][scene.name] = _band_of(value, bands[name])
    return clutter, starts, placed


def run_study(count: int, out, *, seed: int = 0, knobs: Knobs = Knobs(), controls=tuple(CONTROLS),
              jobs: int | None = None, dask: str | None = None, resume: bool = False,
              progress: bool = True, params: dict | None = None) -> tuple[dict, dict]:
    """Draw ``count`` rooms into ``out/rooms``, run both strategies in each under each of ``controls``
    (rows streamed to ``out/runs_<control>.csv``, and the table as ``runs_<control>.parquet`` too where pyarrow
    is installed), with the models' parameters but ``params`` (``{name: value}``, e.g. a gain): the summaries
    by control, and each control's rows (for the figures of its failures)."""
    from hybrid.rowlog import parquet_problem
    from .sweep import sweep
    out = Path(out)
    paths = write_rooms(generate(count, seed, knobs), out / "rooms")
    clutter, starts, placed = room_facts(paths, knobs)
    params = {name: float(value) for name, value in (params or {}).items()}
    values = {name: [value] for name, value in params.items()}   # one setting: a column of each row
    summaries, tables, views = {}, {}, {}
    for control in controls:
        rows = sweep([str(p) for p in paths], list(STRATEGIES), values, hold=CONTROLS[control], jobs=jobs,
                     dask=dask, progress=progress, desc=f"rooms, {control}", out=out / f"runs_{control}.csv",
                     resume=resume, parquet=None if parquet_problem() else out / f"runs_{control}.parquet")
        views.update(room_views(rows, paths, views, progress))
        summaries[control], tables[control] = summarise(rows, clutter, starts, views, placed), rows
    study = {"count": count, "seed": seed, "knobs": {k: list(v) if isinstance(v, tuple) else v
                                                     for k, v in vars(knobs).items()},
             "params": params, "controls": summaries, "views": views}
    if "continuous" in tables and "100ms" in tables:
        study["hold_pairs"] = hold_pairs(tables["continuous"], tables["100ms"])
    return study, tables


def hold_pairs(continuous: list[dict], held: list[dict]) -> dict:
    """What the hold changes, per strategy, over the rooms run under both controls: how many both arrive in,
    only continuous control, only the held control, neither; and how the runs only continuous control got
    through ended under the hold (``lost``: status -> runs)."""
    found = {}
    steady, sampled = _by_room(continuous), _by_room(held)
    for strategy in STRATEGIES:
        rooms = sorted(name for name, s in steady if s == strategy and (name, strategy) in sampled)
        pairs = [(steady[(n, strategy)], sampled[(n, strategy)]) for n in rooms]
        lost = Counter(h["status"] for c, h in pairs if c["success"] and not h["success"])
        found[strategy] = {"rooms": len(pairs), "both": sum(bool(c["success"] and h["success"]) for c, h in pairs),
                           "only_continuous": sum(bool(c["success"] and not h["success"]) for c, h in pairs),
                           "only_held": sum(bool(h["success"] and not c["success"]) for c, h in pairs),
                           "neither": sum(not (c["success"] or h["success"]) for c, h in pairs),
                           "lost": dict(lost.most_common())}
    return found


def room_views(rows: list[dict], paths, known: dict, progress: bool = False) -> dict:
    """:func:`vnav.study.visibility.room_verdict` of each room with a Remark-1 stop that the other strategy did
    not get past either (:func:`needs_view`), but those in ``known``: ``{room: verdict}``."""
    from tqdm import tqdm
    from ..scenario import load_scenario
    from .visibility import room_verdict
    table, by_name = _by_room(rows), {Path(p).stem: p for p in paths}
    rooms = sorted({r["scenario"] for r in rows
                    if needs_view(r, table.get((r["scenario"], _other(r["strategy"])))) and r["scenario"] not in known})
    return {room: room_verdict(load_scenario(by_name[room]))
            for room in tqdm(rooms, desc="views of the rooms", disable=not progress or not rooms)}
