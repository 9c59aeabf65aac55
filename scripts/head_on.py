"""A low obstacle across the straight way to the landmark: how each strategy gets past it.

``models/scenarios/approach.yaml`` with its obstacle at x = 3.5 m, given radius and centre y (the straight
way is y = 0, so y below radius + body radius means head-on); both strategies, to ``--t-end``. One row per
run: outcome, arrival time, clearance, how far the base turned (``heading_range_deg`` above 360: it went
round the obstacle) and the path length.

    python scripts/head_on.py --radius 0.4 0.6 0.8 --y 0.1 0.4 0.7 --t-end 200

(docs/theory.md, "Leaving, a deviation we had to make").
"""

from __future__ import annotations

import argparse
import sys
import warnings
from concurrent.futures import ProcessPoolExecutor
FIELDS = ("status", "t_final_s", "min_clearance_m", "heading_range_deg", "path_length_m", "manoeuvres")


def run_case(radius: float, y: float, strategy: str, t_end: float, params: dict | None = None) -> dict:
    warnings.simplefilter("ignore")
    from vnav.metrics import run_metrics
    from vnav.runner import run
    from vnav.study import head_on_scenario
    scenario, trace = run(head_on_scenario(radius, y), strategy, t_end=t_end, params=params)
    m = run_metrics(scenario, trace, strategy)
    return {"radius_m": radius, "y_m": y, "strategy": strategy, **{k: m[k] for k in FIELDS}}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--radius", type=float, nargs="+", default=[0.4, 0.6, 0.8])
    parser.add_argument("--y", type=float, nargs="+", default=[0.1, 0.4, 0.7])
    parser.add_argument("--strategy", nargs="+", default=["convex", "dynamical"])
    parser.add_argument("--t-end", type=float, default=200.0)
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args(argv)
    if args.t_end <= 0 or any(r <= 0 for r in args.radius):
        parser.error("--t-end and --radius must be positive")
    cases = [(r, y, st) for r in args.radius for y in args.y for st in args.strategy]
    if args.jobs <= 1:
        rows = [run_case(*case, args.t_end) for case in cases]
    else:
        with ProcessPoolExecutor(max_workers=args.jobs) as pool:
            rows = list(pool.map(run_case, *zip(*cases), [args.t_end] * len(cases)))
    for row in rows:
        print(", ".join(f"{k}={round(v, 3) if isinstance(v, float) else v}" for k, v in row.items()), flush=True)
    for st in args.strategy:
        mine = [r for r in rows if r["strategy"] == st]
        arrived = sum(r["status"] == "arrived" for r in mine)
        round_ = sum(r["heading_range_deg"] > 360 for r in mine)
        print(f"{st}: {arrived} of {len(mine)} arrive; {round_} turn the base through more than 360 deg")
    return 0


if __name__ == "__main__":
    sys.exit(main())
