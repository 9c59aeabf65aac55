"""Would a free choice of the method, made otherwise, remove the failures of random rooms?  The rooms of a
rooms study run as the models have them and with one variant, side by side.

Run:  python scripts/method_variants.py OUT [--variant sight|occluder|bend|bound] [--bend 0.15] [--rooms 100]
          [--start 0] [--jobs 2] [--t-end T] [--hold 0.1] [--set NAME=VALUE ...]

``OUT`` is the ``--out`` folder of ``vnav study --rooms N`` (its ``rooms/``).  Each variant replaces one vnav
function in the worker processes that make its runs (the models and the code stay as they are):

- ``sight``: the avoidance side ε chosen so that the robot passes the obstacle on the side that faces the line
  from the camera to the landmark, instead of keeping the obstacle on the side it is on
  (:func:`vnav.model.side_now`; the paper leaves the choice of ε open);
- ``occluder``: ε such that the way round the obstacle moves the line of sight away from the nearest other tall
  obstacle in the image (the models' rule when there is none);
- ``bend``: ξ0 pushed outwards by ``--bend`` m times the weight of eq (18), ``clip((D0 - d_occ) / (D0 - D-),
  0, 1)``, while the features near an occluder (the path errors of eq 9, :attr:`vnav.system.Snapshot.path`);
- ``bound``: each controller's output of eq (13)-(15) scaled down, its direction kept, so that
  ``|v| <= --max-speed`` and ``|ω|, |ϖ| <= --max-rate`` (the paper bounds nothing; convex combination only: the
  dynamical models' flows are their tasks' own).

``--hold`` runs under a zero-order hold of that period; ``--set`` gives every run a model parameter.

Prints, for each strategy, how the runs ended: ``arrived``,
``occlusion_stop`` (Remark 1), ``collided``, or ``completed`` (still under way at the end: a timeout).
docs/theory.md ("The avoidance side and ξ0 chosen otherwise") quotes what it printed.
"""

from __future__ import annotations

import argparse
import collections
import math
import sys
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

STRATEGIES = ("convex", "dynamical")


def _side_by(pick) -> None:
    """Replace ``vnav.model.side_now`` by ε from an obstacle ``pick(snapshot)`` names (its index, or None for
    the models' rule): +1 (round by the left) when that obstacle is right of the line from the camera to the
    landmark, -1 when it is left.  Sonar sensing, which cannot tell obstacles apart, keeps the models' rule."""
    import numpy as np
    from hybrid.points import takes_points
    from vnav import model

    @takes_points
    def side_now(ns):
        snap = model._snap(ns)
        prox = snap.nearest_proximity
        chosen = None if snap.ctx.sonar or prox.index < 0 else pick(snap)
        if chosen is None:
            return 1.0 if prox.theta_det < 0 else -1.0
        ox, oy = snap.ctx.obstacles[int(chosen)][:2]
        cx, cy, _ = snap._pose
        lx, ly = np.mean(snap.ctx.landmark_points[:, :2], axis=0)
        across = (lx - cx) * (oy - cy) - (ly - cy) * (ox - cx)   # < 0: the obstacle right of the line of sight
        return 1.0 if across < 0 else -1.0
    model.side_now = side_now


def _avoided(snap):
    return snap.nearest_proximity.index


def _nearest_other_occluder(snap):
    prox = snap.nearest_proximity
    others = [c for c in snap.occlusion_candidates if c.source >= 0 and c.source != prox.index]
    return min(others, key=lambda c: c.d_occ).source if others else None


def side_from_sight() -> None:
    """ε such that the obstacle avoided stays on the far side of the robot from the line of sight."""
    _side_by(_avoided)


def side_from_occluder() -> None:
    """ε such that the robot's way round the obstacle moves the line of sight away from the nearest other tall
    obstacle in the image (the one whose silhouette is nearest the features), the models' rule when there is
    none: the line of sight follows the robot to the side it goes round by."""
    _side_by(_nearest_other_occluder)


def bent_envelope(bend: float) -> None:
    """Replace ``Snapshot.path``: the path errors of eq (9) about ξ0 at ``d_0 + bend * weight``."""
    from vnav import system
    from vnav.sensors import path_errors

    def path(self):
        prox = self.proximity
        if not math.isfinite(prox.d_coll):
            return 0.0, 0.0, 0.0
        d_minus, d_zero, _ = self.ctx.D
        weight = min(1.0, max(0.0, (d_zero - self.occlusion.d_occ) / (d_zero - d_minus)))
        return path_errors(prox, self.ctx.d[1] + bend * weight, self.side)
    path.__name__ = "path"
    system.Snapshot.path = system.lazy(path)


def bounded_controllers(max_speed: float, max_rate: float) -> None:
    """Replace ``Snapshot.qdot_vs``, ``qdot_oa`` and ``qdot_ca`` by their values scaled down, direction kept, to
    ``|v| <= max_speed`` and ``|ω|, |ϖ| <= max_rate``."""
    from vnav import system

    def bound(name):
        original = getattr(system.Snapshot, name).function

        def bounded(self):
            q = original(self)
            v, w, p = (abs(float(c)) for c in q)
            scale = min(1.0, max_speed / v if v else 1.0, max_rate / w if w else 1.0, max_rate / p if p else 1.0)
            return type(q)(c * scale for c in q) if isinstance(q, (list, tuple)) else q * scale
        bounded.__name__ = name
        setattr(system.Snapshot, name, system.lazy(bounded))
    for name in ("qdot_vs", "qdot_oa", "qdot_ca"):
        bound(name)


def ending(path: str, strategy: str, t_end, hold=None, params=None) -> str:
    """How the run of ``strategy`` on the scenario at ``path`` ended."""
    warnings.simplefilter("ignore")
    from vnav.runner import run
    _, trace = run(path, strategy, t_end=t_end, hold=hold, params=params)
    return trace.final_mode if trace.automaton.modes[trace.final_mode].terminal else trace.status


def endings(paths, t_end, jobs: int, initializer=None, initargs=(), hold=None, params=None,
            strategies=STRATEGIES) -> list[tuple[str, str]]:
    """``(strategy, ending)`` of each strategy on each room, in worker processes set up by ``initializer``."""
    tasks = [(str(path), strategy, t_end, hold, params) for path in paths for strategy in strategies]
    with ProcessPoolExecutor(jobs, initializer=initializer, initargs=initargs) as pool:
        return [(task[1], end) for task, end in zip(tasks, pool.map(ending, *zip(*tasks)))]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", help="the --out folder of a rooms study")
    parser.add_argument("--variant", choices=("sight", "occluder", "bend", "bound"), default="sight",
                        help="the choice made otherwise (default sight)")
    parser.add_argument("--max-speed", type=float, default=1.0, help="bound: |v| at most, m/s (default 1)")
    parser.add_argument("--max-rate", type=float, default=1.5, help="bound: |ω| and |ϖ| at most, rad/s (default 1.5)")
    parser.add_argument("--hold", type=float, default=None, help="the control's hold period, s (default: continuous)")
    parser.add_argument("--set", nargs="*", default=[], metavar="NAME=VALUE", help="a model parameter for every run")
    parser.add_argument("--bend", type=float, default=0.15, help="bend: how far ξ0 moves out at most, m "
                                                                 "(default 0.15)")
    parser.add_argument("--rooms", type=int, default=100, help="how many rooms (default 100)")
    parser.add_argument("--start", type=int, default=0, help="the first room, by its place in rooms/ (default 0)")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--t-end", type=float, default=None, help="end time of each run, s (default: the room's)")
    args = parser.parse_args(argv)
    paths = sorted((Path(args.out) / "rooms").glob("*.yaml"))[args.start:args.start + args.rooms]
    if not paths:
        parser.error(f"{Path(args.out) / 'rooms'}: no rooms there; give the --out folder of `vnav study --rooms N`")
    variant = {"sight": (side_from_sight, ()), "occluder": (side_from_occluder, ()),
               "bend": (bent_envelope, (args.bend,)),
               "bound": (bounded_controllers, (args.max_speed, args.max_rate))}[args.variant]
    try:
        params = {name: float(value) for name, value in (item.split("=", 1) for item in args.set)}
    except ValueError:
        parser.error(f"--set: NAME=VALUE with a number, got {' '.join(args.set)}")
    strategies = ("convex",) if args.variant == "bound" else STRATEGIES
    counts = collections.Counter()
    for label, (initializer, initargs) in (("the models", (None, ())), (args.variant, variant)):
        for strategy, end in endings(paths, args.t_end, args.jobs, initializer, initargs, args.hold, params or None,
                                     strategies):
            counts[(strategy, label, end)] += 1
    control = "continuous control" if not args.hold else f"a {args.hold:g} s hold"
    gains = "the models' gains" + (" but " + ", ".join(args.set) if args.set else "")
    bounds = f", |v| <= {args.max_speed:g} m/s, |ω|, |ϖ| <= {args.max_rate:g} rad/s"
    print(f"{len(paths)} rooms from {paths[0].stem}, {control}, {gains}"
          + (f", bend {args.bend:g} m" if args.variant == "bend" else "") + (bounds if args.variant == "bound" else ""))
    for strategy in strategies:
        for label in ("the models", args.variant):
            ends = {end: n for (s, l, end), n in sorted(counts.items()) if s == strategy and l == label}
            print(f"{strategy:9s} {label:10s} " + ", ".join(f"{end} {n}" for end, n in ends.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
