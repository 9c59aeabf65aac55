"""Do the study's numbers depend on the solver's tolerances?  Each run again, looser and tighter.

Runs each scenario with each strategy at the three solver settings of ``vnav.study.design.TOLERANCES`` —
looser than the study's (rtol 1e-7, atol 1e-9), the study's own (``vnav.runner.SOLVER``: DOP853,
rtol 1e-9, atol 1e-11, no bound on the step) and tighter (rtol 1e-11, atol 1e-13) —
and prints, against the tighter run, whether the outcome, the sequence of switches and the number
of manoeuvres are the same, and the largest difference of the switching instants, of the arrival
time, of the minimum clearance and of the path length (``vnav.study.metrics.agreement``):

    python scripts/tolerance_check.py                       # test1-3, both strategies, continuous control
    python scripts/tolerance_check.py --hold 0.1 --json tol.json

Exit status 1 when the study's setting differs from the tighter one in outcome, switches or
manoeuvres.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    from hybrid.outputs import check_outputs, write_or_rescue
    from vnav.cli import JOBS_HELP, worker_count
    from vnav.study.design import STRATEGIES
    from vnav.study.runs import tolerance_check
    from hybrid.sweep import default_jobs
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", nargs="+", default=["test1", "test2", "test3"],
                        help="names in vnav/models/scenarios or scenario files")
    parser.add_argument("--strategy", nargs="+", default=list(STRATEGIES), choices=["convex", "dynamical", "dynamical2"])
    parser.add_argument("--hold", type=float, metavar="T", help="zero-order hold period (s)")
    parser.add_argument("--t-end", type=float, help="end time (default: each scenario's)")
    parser.add_argument("--jobs", type=worker_count, default=None, help=JOBS_HELP % default_jobs())
    parser.add_argument("--json", metavar="OUT", help="write every run's metrics and its agreement")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    files = []
    for name in args.scenarios:
        path = Path(name) if name.endswith((".yaml", ".yml")) else ROOT / "vnav" / "models" / "scenarios" / f"{name}.yaml"
        if not path.is_file():
            parser.error(f"--scenarios: no scenario {name!r} (looked for {path})")
        files.append(path)
    for option, value in (("--hold", args.hold), ("--t-end", args.t_end)):
        if value is not None and not value > 0:
            parser.error(f"{option} must be a positive number of seconds, got {value:g}")
    try:
        check_outputs(args, {"--json": False})
    except ValueError as exc:
        parser.error(str(exc))
    rows = tolerance_check(files, args.strategy, hold=args.hold, t_end=args.t_end, jobs=args.jobs,
                           progress=not args.quiet)
    print(f"{'scenario':9s} {'strategy':10s} {'setting':8s} {'status':12s} {'same':5s} {'switches':>8s} "
          f"{'max |dt_s| [s]':>14s} {'|dt_final| [s]':>14s} {'|d clear| [m]':>13s} {'|d path| [m]':>12s} "
          f"{'manoeuvres':>10s}")
    differs = False
    for row in rows:
        a, m = row["agreement"], row["metrics"]
        same = a["same_status"] and a["same_switches"] and a["same_manoeuvres"]
        differs |= row["setting"] == "study" and not same
        dt = "-" if a["max_switch_dt_s"] is None else f"{a['max_switch_dt_s']:.1e}"
        print(f"{m['scenario']:9s} {row['strategy']:10s} {row['setting']:8s} {m['status']:12s} {str(same):5s} "
              f"{m['switch_count']:8d} {dt:>14s} {a['t_final_dt_s']:14.1e} {a['min_clearance_dm']:13.1e} "
              f"{a['path_length_dm']:12.1e} {m['manoeuvres']:10d}")
    if args.json:
        write_or_rescue("--json", args.json, lambda p: p.write_text(json.dumps(rows, indent=1, default=str) + "\n"))
    return 1 if differs else 0


if __name__ == "__main__":
    sys.exit(main())
