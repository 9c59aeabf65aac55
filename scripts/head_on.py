"""A low obstacle across the straight way to the landmark: how each strategy gets past it.

``vnav/models/scenarios/approach.yaml`` with its obstacle at x = 3.5 m, given radius and centre y (the straight
way is y = 0, so y below radius + body radius means head-on); both strategies, to ``--t-end``. One row per
run: outcome, arrival time, clearance, how far the base turned (``heading_range_deg`` above 360: it went
round the obstacle) and the path length.

    python scripts/head_on.py --radius 0.4 0.6 0.8 --y 0.1 0.4 0.7 --t-end 200

(these are the defaults: the family `vnav reproduce` runs for docs/results.md; docs/theory.md, "The floor
after LEAVE starts at d1"); `vnav reproduce` runs it again with the stiffer collision avoidance of
``vnav.study.design.STIFF_GAINS``:

    python scripts/head_on.py --set lambda_ca=2 --set k_coll=0.2 --set beta_ca=0.06

``--height`` makes the obstacle tall enough to hide the landmark (collision and occlusion risks from one
obstacle, docs/theory.md, "A tall obstacle across the way"):

    python scripts/head_on.py --radius 0.3 0.4 0.6 --y 0.3 0.5 0.7 0.9 --height 1.5
"""

from __future__ import annotations

import argparse
import sys


def main(argv=None) -> int:
    from vnav.cli import JOBS_HELP, assignment, check_parameters, worker_count
    from hybrid.sweep import default_jobs
    from vnav.study.design import HEAD_ON, HEAD_ON_T_END, STRATEGIES
    from vnav.study.runs import head_on_family
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--radius", type=float, nargs="+", default=list(HEAD_ON["radius"]))
    parser.add_argument("--y", type=float, nargs="+", default=list(HEAD_ON["y"]))
    parser.add_argument("--strategy", nargs="+", default=list(STRATEGIES))
    parser.add_argument("--t-end", type=float, default=HEAD_ON_T_END)
    parser.add_argument("--height", type=float, help="the obstacle's height in m (default 0.1: a danger for the "
                                                     "base only; from 0.4 m it can hide the landmark)")
    parser.add_argument("--jobs", type=worker_count, default=None, help=JOBS_HELP % default_jobs())
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", type=assignment,
                        help="a model parameter (a gain) for every run, e.g. --set lambda_ca=2 (repeatable)")
    args = parser.parse_args(argv)
    if args.t_end <= 0 or any(r <= 0 for r in args.radius) or (args.height is not None and args.height <= 0):
        parser.error("--t-end, --radius and --height must be positive")
    params = dict(args.set)
    check_parameters(parser, params, args.strategy)
    rows = head_on_family(args.radius, args.y, args.strategy, args.t_end, jobs=args.jobs, params=params or None,
                          height=args.height)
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
