"""The ``vnav`` command: run a strategy, compare both, reproduce the study."""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from pathlib import Path

from hybrid import Interrupted, SimulationError
from hybrid.cli import FAULTS, RUN_ERROR, exit_code, first_sentence, run_command, terminate_as_interrupt, \
    whole_number
from hybrid.outputs import check_outputs, in_folder, json_text, write_or_rescue

from .runner import SOLVER, STRATEGIES, CONTROLLERS
from .study.design import SCENARIOS
from hybrid.cli_sweep import add_table_options, values_argument
from hybrid.sweep import default_jobs


def _write_json(option, path, data) -> bool:
    return write_or_rescue(option, path, lambda p: p.write_text(json_text(data), encoding="utf-8"))


def _summary(m: dict) -> str:
    rms = m["rms_delta_ca_m"]
    sensing = "" if m["sensing"] != "sonar" else f" sonar={m['sonar_noise_m']:g}m"
    return (f"{m['scenario']:8s} {m['strategy']:10s} hold={m['hold_s']:<4g}{sensing} {m['status']:22s} "
            f"success={m['success']!s:5s} t={m['t_final_s']:6.1f}s clearance={_metres(m['min_clearance_m'])} "
            f"error={m['final_feature_error_px']:.2f}px max_jump={m['max_control_jump']:.2e} "
            f"rms_delta={'-' if rms is None else f'{rms:.3f}'}m manoeuvres={m['manoeuvres']}")


def _metres(value) -> str:
    """A distance of the summary lines; ``-`` where there is none (no obstacle in the room)."""
    return "-" if value is None else f"{value:.3f}m"


def _check_times(args) -> None:
    for option, value in (("--hold", getattr(args, "hold", None)), ("--t-end", getattr(args, "t_end", None))):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise ValueError(f"{option} must be a positive number of seconds, got {value:g}")


def _scenario(args):
    """The scenario file, with ``--sonar`` applied; ``--hold`` and ``--t-end`` checked."""
    _check_times(args)
    import dataclasses
    from .scenario import load_scenario
    scenario = load_scenario(args.scenario)
    if args.sonar is not None:
        if args.sonar < 0:
            raise ValueError(f"--sonar: the noise is a standard deviation in metres and must be >= 0, "
                             f"got {args.sonar:g}")
        scenario = dataclasses.replace(scenario, sensing="sonar", sonar_noise=args.sonar)
    return scenario


def _applying(strategy: str, params: dict) -> dict:
    """The values of ``params`` that name parameters of ``strategy``'s model, or the scenario's geometry
    (``O1.x``: the same room for both strategies)."""
    from .runner import load, strategy_model
    from .scenario import is_geometry_setting
    known = load(strategy_model(strategy)).params
    return {name: value for name, value in params.items() if name in known or is_geometry_setting(name)}


def _overrides(args) -> tuple[dict, dict]:
    """``--set`` values for each strategy the command runs, and solver options.  `vnav run` refuses a name
    its model lacks; `vnav compare` one that neither model has (a parameter of one strategy only, such as
    convex combination's ``leave_ramp_s``, is applied to that strategy's runs)."""
    params = dict(args.set or [])
    if hasattr(args, "strategy"):
        check_parameters(args.parser, params, [args.strategy])
        per_strategy = {args.strategy: params}
    else:
        per_strategy = {st: _applying(st, params) for st in ("convex", "dynamical")}
        used = set().union(*per_strategy.values())
        check_parameters(args.parser, {k: v for k, v in params.items() if k not in used}, ["convex"])
    solver = {}
    for option, key in (("--rtol", "rtol"), ("--atol", "atol"), ("--max-step", "max_step")):
        value = getattr(args, key)
        if value is not None:
            if not (math.isfinite(value) and value > 0):
                args.parser.error(f"{option} must be a positive number, got {value:g}")
            solver[key] = value
    return per_strategy, solver


def _recorded(metrics: dict, params: dict, solver: dict) -> dict:
    """The metrics with what the command changed: ``set`` (parameters) and ``solver`` (options)."""
    return {**metrics, "set": params, "solver": solver}


def cmd_run(args) -> int:
    from .study.metrics import run_metrics
    from .runner import run
    scenario = _scenario(args)
    per_strategy, solver = _overrides(args)
    params = per_strategy[args.strategy]
    check_outputs(args, {"--json": False, "--events": False, "--plots": True, "--animate": (".gif",)})
    _check_window(args)
    try:
        scenario, trace = run(scenario, args.strategy, hold=args.hold, t_end=args.t_end, params=params,
                              progress=args.progress, **solver)
    except Interrupted as stopped:   # Ctrl-C: the metrics and figures of the run up to it (status interrupted)
        trace = stopped.trace   # (``scenario`` is already the Scenario the run was given)
    # the engine's record first: it needs no metrics, and a Ctrl-C during them then still leaves it
    written = [write_or_rescue("--events", args.events, trace.to_json)] if args.events else []
    late = False   # Ctrl-C (or SIGTERM) once the run was over: its metrics are finished all the same
    try:
        metrics = _recorded(run_metrics(scenario, trace, args.strategy), params, solver)
    except KeyboardInterrupt:
        print("vnav run: interrupted after the run: finishing its metrics, a second or two (interrupt again to "
              "stop without them)", file=sys.stderr)
        try:
            metrics = _recorded(run_metrics(scenario, trace, args.strategy), params, solver)
        except KeyboardInterrupt:
            kept = f"; the run's events are in {args.events}" if args.events else ""
            print(f"vnav run: interrupted while computing the metrics (run {trace.status} at "
                  f"t={trace.final_t:g} s){kept}", file=sys.stderr)
            return 130
        late = True
    print(_summary(metrics))
    for s in metrics["switches"]:
        jump = f"  jump {s['jump']:.2e}" if "jump" in s else ""
        print(f"  t={s['t']:10.6f}  {s['name']:18s} {s['from']} -> {s['to']}{jump}")
    if args.json:
        written.append(_write_json("--json", args.json, metrics))
    if late:   # the metrics are written; the figures are what the interrupt asked to skip
        return 130
    if args.plots or args.animate:
        from .study.plots import RunSamples, animate, figure_run   # matplotlib: about a second, only when drawing
    if args.plots:
        out = Path(args.plots)
        out.mkdir(parents=True, exist_ok=True)
        samples = RunSamples.of(trace)

        def write():
            for ext in ("png", "svg"):
                figure_run(scenario, samples, args.strategy, in_folder(out, f"{scenario.name}_{args.strategy}.{ext}"),
                           time_window=args.time_window)
            print(f"figures in {out}/")
        written.append(_figures(write))
    if args.animate:
        animate(scenario, trace, args.animate, fps=args.fps, speedup=args.speedup)
        print(f"animation: {args.animate}")
    return exit_code(written, trace, failed=not metrics["success"])


def cmd_compare(args) -> int:
    from .study.metrics import run_metrics
    from .study.plots import figure_compare
    from .runner import run
    runs, table = {}, []
    scenario = _scenario(args)
    per_strategy, solver = _overrides(args)
    check_outputs(args, {"--json": False, "--plots": True})
    _check_window(args)
    interrupted = None
    for strategy, applied in per_strategy.items():
        try:
            _, trace = run(scenario, strategy, hold=args.hold, t_end=args.t_end, params=applied, **solver)
        except Interrupted as stopped:   # Ctrl-C: the runs so far, this one up to it; the others not made
            trace = interrupted = stopped.trace
        runs[strategy] = trace
        table.append(_recorded(run_metrics(scenario, trace, strategy), applied, solver))
        print(_summary(table[-1]))
        if interrupted is not None:
            break
    written = [_write_json("--json", args.json, table)] if args.json else []
    if args.plots:
        out = Path(args.plots)
        out.mkdir(parents=True, exist_ok=True)

        def write():
            path = in_folder(out, f"{scenario.name}_compare.png")
            figure_compare(scenario, runs, path, time_window=args.time_window)
            print(f"figure: {path}")
        written.append(_figures(write))
    faults = [runs[row["strategy"]] for row in table if runs[row["strategy"]].status in FAULTS]
    return exit_code(written, interrupted or (faults[0] if faults else None),
                     failed=not all(row["success"] for row in table))


def cmd_scenarios(args) -> int:
    """The built-in scenarios: name, file, and the first sentence of the description."""
    from .scenario import builtin_scenarios, load_scenario
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for name, path in builtin_scenarios().items():
            about = first_sentence(load_scenario(path).description)
            print(f"{name:10s} {about}")
    print("(vnav run NAME runs one; vnav run FILE.yaml runs a scenario of your own, docs/scenarios.md)")
    return 0


def cmd_reproduce(args) -> int:
    from .study.reproduce import reproduce
    check_outputs(args, {"--out": True, "--docs": True})
    try:
        reproduce(Path(args.out), docs=Path(args.docs) if args.docs else None, jobs=args.jobs,
                  scenarios=args.scenarios, progress=not args.quiet, resume=args.resume)
    except KeyboardInterrupt:
        from .study.pool import finished_runs
        print(f"vnav reproduce: interrupted; {finished_runs(Path(args.out))} finished runs are kept in "
              f"{args.out}; vnav reproduce --out {args.out} --resume goes on from them", file=sys.stderr)
        return 130
    return 0


def assignment(text: str) -> tuple[str, float]:
    """An argparse type for ``--set NAME=NUMBER`` (one value; the scripts' form of ``vnav sweep --set``)."""
    name, _, value = text.partition("=")
    try:
        return name.strip(), float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--set expects NAME=NUMBER, got {text!r}") from None


def check_parameters(parser: argparse.ArgumentParser, params: dict, strategies) -> None:
    """``parser.error`` unless every name of ``params`` is a parameter of each strategy's model (the message of
    :func:`vnav.runner.check_params`: the nearest name, the model file)."""
    from .runner import check_params, load, strategy_model
    for strategy in strategies:
        path = strategy_model(strategy)
        try:
            check_params(params, load(path), path)
        except ValueError as exc:
            parser.error(f"--set {exc}")


#: an argparse type for ``--jobs``: a whole number of worker processes, at least 1
worker_count = whole_number(1, "--jobs expects a whole number of processes")


JOBS_HELP = "worker processes (default: every processor this process may use, %d here)"


def _sweep_summary(rows: list[dict]) -> list[str]:
    """One line per (scenario, strategy) of a sweep: how many of its runs succeed, and how the others end."""
    from collections import Counter
    groups: dict = {}
    for row in rows:
        groups.setdefault((row["scenario"], row["strategy"]), []).append(row)
    lines = []
    for (scenario, strategy), mine in groups.items():
        failed = Counter(r["status"] for r in mine if not r["success"])
        how = "; ".join(f"{status} {n}" for status, n in failed.items())
        lines.append(f"{scenario} {strategy}: {sum(bool(r['success']) for r in mine)} of {len(mine)} succeed"
                     + (f" ({how})" if how else ""))
    return lines


def cmd_sweep(args) -> int:
    from .study.sweep import SweepInterrupted, sweep
    values = dict(args.set or [])
    _check_times(args)
    check_outputs(args, {"--csv": False, "--json": False, "--parquet": (".parquet",)})
    if args.resume and not args.csv:
        args.parser.error("--resume continues the table of --csv OUT: give it")
    scenarios = args.scenarios
    if args.sonar is not None:   # each scenario with the sonar ring (seeds: --set seed=0,1,...)
        scenarios = [_scenario(argparse.Namespace(scenario=path, sonar=args.sonar)) for path in args.scenarios]
    try:
        rows = sweep(scenarios, args.strategy, values, hold=args.hold, t_end=args.t_end,
                     jobs=args.jobs, dask=args.dask, progress=not args.quiet, out=args.csv, resume=args.resume,
                     parquet=args.parquet)
        interrupted = None
    except SweepInterrupted as stop:
        rows, interrupted = stop.rows, stop
    names = list(values)
    for row in rows:
        setting = " ".join(f"{n}={row[n]:g}" for n in names)
        if row["status"] == "error":
            print(f"error: {row['scenario']} {row['strategy']} {setting}: {row['message']}", file=sys.stderr)
            continue
        print(f"{row['scenario']:8s} {row['strategy']:10s} {setting:30s} {row['status']:22s} "
              f"success={row['success']!s:5s} t={row['t_final_s']:6.1f}s clearance={_metres(row['min_clearance_m'])}")
    if len(rows) > 1:
        for line in _sweep_summary(rows):
            print(line)
    written = []   # the --csv table is the sweep's own: each row streamed to it, the whole written at the end
    if args.json:
        written.append(_write_json("--json", args.json, rows))
    if interrupted is not None:
        resume = f"; vnav sweep ... --csv {args.csv} --resume makes the others" if args.csv else ""
        print(f"vnav sweep: {interrupted}; their rows are written{resume}", file=sys.stderr)
        return 130
    code = exit_code(written)
    # a run that raised or that the engine stopped on an error fails the sweep, once every row is written
    return code or (RUN_ERROR if any(row["status"] == "error" for row in rows) else 0)


def _window_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--time-window", nargs=2, type=float, metavar=("T0", "T1"),
                        help="the time plots of --plots show T0 <= t <= T1 (s) only, the trajectory the whole run")


def _check_window(args) -> None:
    """A usage error (exit 2) before the run for a window that cannot be right."""
    if args.time_window is None:
        return
    from .study.plots import check_window
    if not args.plots:
        args.parser.error("--time-window shapes the figures of --plots: give --plots DIR too")
    try:
        check_window(args.time_window)
    except ValueError as exc:
        args.parser.error(f"--time-window: {exc}")


def _figures(write) -> bool:
    """``write()`` the figures; False, with the reason on stderr, when the time window holds nothing of the
    run (known only once it is over, e.g. it arrived before T0): what was written before is kept."""
    from .study.plots import EmptyWindow
    try:
        write()
    except EmptyWindow as exc:
        print(f"error: --time-window: {exc}; no figures written", file=sys.stderr)
        return False
    return True


def _change_options(parser: argparse.ArgumentParser) -> None:
    """``--set`` and the solver options of ``vnav run`` and ``vnav compare``."""
    parser.add_argument("--set", action="append", type=assignment, metavar="NAME=VALUE",
                        help="a model parameter (a gain, a distance) for this run, e.g. --set lambda_ca=2, or an "
                             "obstacle's or the landmark's field, e.g. --set O1.x=2.5 (repeatable)")
    solver = parser.add_argument_group(f"solver ({SOLVER['method']}; vnav.runner.SOLVER)")
    solver.add_argument("--rtol", type=float, help=f"relative tolerance of solve_ivp (default {SOLVER['rtol']:g})")
    solver.add_argument("--atol", type=float, help=f"absolute tolerance (default {SOLVER['atol']:g})")
    solver.add_argument("--max-step", type=float, help=f"largest solver step in s (default {SOLVER['max_step']:g})")
    parser.set_defaults(parser=parser)


#: the animation's frame rate (frames per second of the GIF) and speed-up (seconds of the run per second of it)
ANIMATION_FPS, ANIMATION_SPEEDUP = 10.0, 10.0


def _positive(option: str):
    """An argparse type: a finite number > 0, else a usage error naming ``option``."""
    def read(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and value > 0):
            raise argparse.ArgumentTypeError(f"{option} must be a number > 0, got {text!r}")
        return value
    return read


#: what each --strategy is (the paper's section and equation)
STRATEGY_HELP = ("convex: convex combination, eq (17)-(19); dynamical: dynamical sequencing, eq (26)-(31); "
                 "dynamical2: dynamical sequencing with the second-order switching dynamics of eq (25); "
                 "vs, oa, ca: one controller alone, eq (13), (14), (15)")
#: what a command's exit code says (hybrid.cli)
EXIT_HELP = ("exit codes: 0 every mission succeeded, 1 a scenario or model file with errors, 2 a usage error, "
             "3 the engine could not finish a run, 4 a mission did not succeed, 130 interrupted")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="vnav", description="Vision-based navigation with sequenced controllers.",
                                     epilog=EXIT_HELP)
    sub = parser.add_subparsers(dest="command", required=True)
    strategies = sorted({**STRATEGIES, **CONTROLLERS})
    _run_parser(sub, strategies)
    _compare_parser(sub)
    _sweep_parser(sub, strategies)
    sub.add_parser("scenarios", help="list the built-in scenarios").set_defaults(run=cmd_scenarios)
    _reproduce_parser(sub)
    from .cli_rooms import add_parsers
    add_parsers(sub, worker_count, JOBS_HELP % default_jobs())
    return parser


def _run_parser(sub, strategies) -> None:
    run = sub.add_parser("run", help="run one strategy on a scenario", epilog=EXIT_HELP)
    run.add_argument("scenario", help="a built-in scenario (test1, test2, test3, approach: vnav scenarios) or a "
                                     "scenario file")
    run.add_argument("--strategy", default="dynamical", choices=strategies,
                     help=f"the sequencing (default dynamical). {STRATEGY_HELP}")
    run.add_argument("--hold", type=float, metavar="T", help="zero-order hold period (s), e.g. 0.1 (default: "
                                                                "continuous control)")
    run.add_argument("--t-end", type=float, help="end time (default: the scenario's)")
    run.add_argument("--sonar", type=float, nargs="?", const=0.0, metavar="NOISE_M",
                     help="sense obstacles with the 16-sonar ring (optional noise, m) instead of the scenario's sensing")
    run.add_argument("--json", metavar="OUT", help="write the metrics JSON")
    run.add_argument("--events", metavar="OUT", help="write the engine's run JSON (event log, final state)")
    run.add_argument("--plots", metavar="DIR", help="write figures (PNG and SVG)")
    run.add_argument("--animate", metavar="OUT.gif", help="write an animation (GIF)")
    run.add_argument("--fps", type=_positive("--fps"), default=ANIMATION_FPS, metavar="N",
                     help=f"frames per second of the animation (default {ANIMATION_FPS:g}; a GIF holds each "
                          f"frame a whole number of hundredths of a second)")
    run.add_argument("--speedup", type=_positive("--speedup"), default=ANIMATION_SPEEDUP, metavar="X",
                     help=f"seconds of the run per second of the animation (default {ANIMATION_SPEEDUP:g}: a 140 s "
                          f"mission lasts {140 / ANIMATION_SPEEDUP:g} s)")
    _window_option(run)
    run.add_argument("--progress", action="store_true", help="a progress bar over simulated time")
    _change_options(run)
    run.set_defaults(run=cmd_run)


def _compare_parser(sub) -> None:
    compare = sub.add_parser("compare", help="both strategies on one scenario", epilog=EXIT_HELP)
    compare.add_argument("scenario", help="a built-in scenario (vnav scenarios) or a scenario file")
    compare.add_argument("--hold", type=float, metavar="T", help="zero-order hold period (s), e.g. 0.1 "
                                                                    "(default: continuous control)")
    compare.add_argument("--t-end", type=float, help="end time (default: the scenario's)")
    compare.add_argument("--sonar", type=float, nargs="?", const=0.0, metavar="NOISE_M",
                         help="sense obstacles with the 16-sonar ring (optional noise, m)")
    compare.add_argument("--json", metavar="OUT", help="write both runs' metrics JSON (a list)")
    compare.add_argument("--plots", metavar="DIR", default=None, help="write the comparison figure (PNG)")
    _window_option(compare)
    _change_options(compare)
    compare.set_defaults(run=cmd_compare)


def _sweep_parser(sub, strategies) -> None:
    sw = sub.add_parser("sweep", help="runs over a grid of parameter values, to a table of metrics")
    sw.add_argument("scenarios", nargs="+", help="built-in scenarios (vnav scenarios) or scenario files")
    sw.add_argument("--strategy", nargs="+", default=["dynamical"], choices=strategies,
                    help=f"one or more (default dynamical). {STRATEGY_HELP}")
    sw.add_argument("--set", action="append", type=values_argument, metavar="NAME=V1,V2,...",
                    help="a model parameter, or an obstacle's or the landmark's field (O1.x, landmark.y), and its "
                         "values, numbers or ranges START:STOP[:STEP] (seed=0:10 is 0,1,...,9; repeatable: the grid "
                         "is their product)")
    sw.add_argument("--hold", type=float, metavar="T", help="zero-order hold period (s) of every run "
                                                               "(default: continuous control)")
    sw.add_argument("--t-end", type=float, help="end time of every run, s (default: each scenario's)")
    sw.add_argument("--sonar", type=float, nargs="?", const=0.0, metavar="NOISE_M",
                    help="sense obstacles with the 16-sonar ring (optional noise, m); vary the noise draws "
                         "with --set seed=0,1,2")
    add_table_options(sw, worker_count)
    sw.add_argument("--json", metavar="OUT", help="the table as JSON (a list of rows), written at the end")
    sw.set_defaults(run=cmd_sweep, parser=sw)


def _reproduce_parser(sub) -> None:
    rep = sub.add_parser("reproduce", help="the paper's study end to end")
    rep.add_argument("--out", default="out/study", help="figures, JSON and results.md (default out/study)")
    rep.add_argument("--docs", default=None, help="write results.md and its figures here instead (maintainers: "
                                                  "--docs docs regenerates the committed report)")
    rep.add_argument("--jobs", type=worker_count, default=None, help=JOBS_HELP % default_jobs())
    rep.add_argument("--scenarios", nargs="*", default=None, choices=SCENARIOS,
                     help="subset of test1 test2 test3")
    rep.add_argument("--quiet", action="store_true", help="no progress bars")
    rep.add_argument("--resume", action="store_true", help="reuse the runs an interrupted study of the same "
                                                           "--out finished (kept in OUT/runs)")
    rep.set_defaults(run=cmd_reproduce)


def _show_warning(message, category, filename, lineno, file=None, line=None, _default=warnings.showwarning):
    """A scenario's or a model's warning as one ``warning: FILE:LINE:COL: ...`` line (it names its own place
    in the YAML); any other warning as Python shows it."""
    from hybrid import ModelWarning
    from .scenario import ScenarioWarning
    from .study.sweep import SweepWarning
    if issubclass(category, (ScenarioWarning, ModelWarning, SweepWarning)):
        print(f"warning: {message}", file=sys.stderr if file is None else file)
    else:
        _default(message, category, filename, lineno, file, line)


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    with warnings.catch_warnings(), terminate_as_interrupt():
        warnings.simplefilter("default")
        warnings.showwarning = _show_warning
        # SimulationError: arguments no run can take that only the engine can tell (--hold 1e-300: a hold
        # period the floats near t_end cannot keep)
        return run_command(args.run, args, "vnav", usage_errors=(OSError, ValueError, SimulationError))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
