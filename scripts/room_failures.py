"""Does a gain change remove the failures of a rooms study?  The failing runs of one kind, again with each change.

Run:  python scripts/room_failures.py OUT [--strategy dynamical] [--status collision] [--rooms 6]
          [--set tau_ca=10] [--set lambda_vs=0.02] [--set damping_oa=0.1] [--t-end 40]

``OUT`` is the ``--out`` folder of ``vnav study --rooms N`` (its ``rooms/`` and ``runs_continuous.csv``).
Takes the first ``--rooms`` rooms where ``--strategy`` ended in ``--status``, runs each again as it was and
with each ``--set`` change alone (continuous control, ``--t-end`` s), and prints how each run ended: status,
end time and top speed.  docs/theory.md ("Rooms nobody picked") quotes what it printed.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main(argv=None) -> int:
    from vnav.cli import assignment
    from hybrid.rowlog import read_rows
    from vnav.study.sweep import run_one
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", help="the --out folder of a rooms study")
    parser.add_argument("--strategy", default="dynamical", choices=("convex", "dynamical"))
    parser.add_argument("--status", default="collision", help="the outcome to look at (default collision)")
    parser.add_argument("--rooms", type=int, default=6, help="how many such rooms (default 6)")
    parser.add_argument("--set", action="append", type=assignment, metavar="NAME=VALUE", default=None,
                        help="a change to try alone (repeatable; default tau_ca=10, lambda_vs=0.02, damping_oa=0.1)")
    parser.add_argument("--t-end", type=float, default=40.0, help="end time of each run, s (default 40)")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    changes = args.set or [("tau_ca", 10.0), ("lambda_vs", 0.02), ("damping_oa", 0.1)]
    table = Path(args.out) / "runs_continuous.csv"
    if not table.exists():
        parser.error(f"{table}: no such table; give the --out folder of `vnav study --rooms N`")
    rows = [r for r in read_rows(table) if r["strategy"] == args.strategy and r["status"] == args.status]
    print(f"{len(rows)} runs of {args.strategy} ended in {args.status}; the first {min(args.rooms, len(rows))}:")
    for row in rows[:args.rooms]:
        path = Path(args.out) / "rooms" / f"{row['scenario']}.yaml"
        cells = []
        for name, value in [(None, None), *changes]:
            params = {} if name is None else {name: value}
            again = run_one(str(path), args.strategy, params, t_end=args.t_end)
            label = "as in the study" if name is None else f"{name}={value:g}"
            cells.append(f"{label}: {again['status']} at {again['t_final_s']:.1f} s, top speed "
                         f"{again['max_speed']:.2f} m/s")
        print(f"{row['scenario']}  " + " | ".join(cells))
    return 0


if __name__ == "__main__":
    sys.exit(main())
