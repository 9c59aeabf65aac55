"""``hybrid sweep MODEL --set NAME=VALUES ...``: a model run for each point of a grid, to a table."""

from __future__ import annotations

import argparse
import sys
from collections import Counter

#: rows printed at the end of a sweep (the table file holds them all)
SHOWN_ROWS = 20


def values_argument(text: str):
    """An argparse type for ``--set NAME=V1,V2,...`` of a sweep (:func:`hybrid.sweep.parse_values`; ``hybrid
    sweep`` and ``vnav sweep``): ``(name, values)``, or a usage error saying what is wrong."""
    from .sweep import parse_values
    try:
        return parse_values(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _printed(rows: list[dict], names: list[str], shown: int) -> list[str]:
    """The first ``shown`` rows as aligned text (the swept values, how each run ended), and the count of each
    way the runs ended."""
    heads = [*names, "status", "t_final_s", "final_mode", "events"]
    cells = [[_cell(row.get(h)) for h in heads] for row in rows[:shown]]
    widths = [max(len(h), *(len(c[k]) for c in cells)) if cells else len(h) for k, h in enumerate(heads)]
    lines = ["  ".join(h.rjust(w) for h, w in zip(heads, widths))]
    lines += ["  ".join(c.rjust(w) for c, w in zip(cell, widths)) for cell in cells]
    if len(rows) > shown:
        lines.append(f"... {len(rows) - shown} more rows")
    ended = Counter(row.get("status") for row in rows)
    lines.append(f"{len(rows)} runs: " + ", ".join(f"{status} {n}" for status, n in ended.most_common()))
    return lines


def _cell(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return "" if value is None else str(value)


def cmd_sweep(args) -> int:
    from .cli import FAULTS, INTERRUPTED, RUN_ERROR, check_outputs
    from .sweep import SweepInterrupted, sweep_model
    values = {}
    for name, options in args.set:
        if name in values:
            args.parser.error(f"--set {name} is given twice; give its values once: --set {name}=V1,V2,...")
        values[name] = options
    check_outputs(args, {"--csv": False, "--parquet": (".parquet",)})
    signals = [name for name in (args.signals or "").split(",") if name]
    solver = {k: v for k, v in (("method", args.method), ("rtol", args.rtol), ("atol", args.atol),
                                ("max_step", args.max_step)) if v is not None}
    try:
        rows = sweep_model(args.model, values, args.t_end, signals=signals, solver=solver,
                           allow_modules=args.allow_module, jobs=args.jobs, dask=args.dask, out=args.csv,
                           resume=args.resume, parquet=args.parquet, progress=not args.quiet)
    except SweepInterrupted as stopped:
        print(f"interrupted: {len(stopped.rows)} of {stopped.total} runs had finished"
              + (f"; their rows are in {args.csv} (--resume goes on)" if args.csv else ""), file=sys.stderr)
        return INTERRUPTED
    except ValueError as exc:
        args.parser.error(str(exc))
    for line in _printed(rows, list(values), args.show):
        print(line)
    if args.csv:
        print(f"table: {args.csv}" + (f" and {args.parquet}" if args.parquet else ""))
    return RUN_ERROR if any(row.get("status") in FAULTS for row in rows) else 0


def add_parser(sub, model_help: str, jobs_type) -> None:
    sweep = sub.add_parser("sweep", help="simulate a model once for each point of a grid of values")
    sweep.add_argument("model", help=model_help)
    sweep.add_argument("--t-end", type=float, required=True, help="end time of every run (s)")
    sweep.add_argument("--set", action="append", type=values_argument, required=True, metavar="NAME=V1,V2,...",
                       help="a parameter, initial state or initial discrete value and its values: numbers or "
                            "ranges START:STOP[:STEP] (x0=0:1:0.25 is 0, 0.25, 0.5, 0.75); repeatable, the runs "
                            "are every combination")
    sweep.add_argument("--signals", metavar="NAME,...", help="signals or mode outputs whose final values each "
                                                             "row holds (final_NAME)")
    add_table_options(sweep, jobs_type)
    sweep.add_argument("--method", help="solve_ivp method (default: the model's options, else DOP853)")
    sweep.add_argument("--rtol", type=float, help="relative tolerance (default: the model's options, else 1e-10)")
    sweep.add_argument("--atol", type=float, help="absolute tolerance (default: the model's options, else 1e-12)")
    sweep.add_argument("--max-step", type=float, help="the longest solver step, s (default: the model's options, "
                                                      "else none)")
    sweep.add_argument("--show", type=int, default=SHOWN_ROWS, metavar="N",
                       help=f"rows printed at the end (default {SHOWN_ROWS}; the table holds them all)")
    sweep.set_defaults(run=cmd_sweep, parser=sweep)


def add_table_options(parser, jobs_type) -> None:
    """The options every sweep command has (``hybrid sweep``, ``vnav sweep``): where its table goes, how to
    resume it, where its runs run."""
    from .sweep import default_jobs
    parser.add_argument("--csv", metavar="OUT", help="the table: one row per run, appended as each run finishes "
                                                     "(column run: its index in the grid), in grid order once the "
                                                     "sweep ends")
    parser.add_argument("--resume", action="store_true", help="continue the sweep whose rows --csv OUT holds (an "
                                                              "interrupted one): only the runs not in it are made")
    parser.add_argument("--parquet", metavar="OUT.parquet", help="the table as Parquet, written at the end (needs "
                                                                 "pyarrow: pip install 'hybrid-vnav[parquet]')")
    parser.add_argument("--jobs", type=jobs_type, default=None,
                        help=f"worker processes (default: every processor this process may use, {default_jobs()} "
                             f"here)")
    parser.add_argument("--dask", "--scheduler", dest="dask", metavar="ADDRESS",
                        help="run on the Dask scheduler at ADDRESS (tcp://host:8786) instead of local processes "
                             "(pip install -e '.[dask]'; docs/framework.md, \"On a cluster\")")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
