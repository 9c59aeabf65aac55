"""The ``hybrid`` command: check, simulate and draw models.

Exit codes: 0 ok (the run ended as the model made it end: ``completed``, a terminal mode, ``zeno``), 1 model
error (``FILE:LINE:COL: message`` lines on stderr), 2 usage error, 3 the engine could not finish the run (a
status of :data:`FAULTS`: a model function failed, the solver failed, a limit was hit; the outputs asked for
are written all the same), 4 (vnav) a mission that did not succeed, 130 Ctrl-C.
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import warnings
from contextlib import contextmanager

from .engine.options import MAX_STEPS
from .errors import Interrupted, ModelError, SimulationError
from .model import ModelWarning, is_number
from .outputs import FIGURE_SUFFIXES, OutputError, check_outputs, write_or_rescue

#: exit code of a run the engine could not finish (a status of FAULTS)
RUN_ERROR = 3
#: the statuses of a run the engine stopped short of what the model says: a failure or a limit, not an outcome
FAULTS = frozenset({"error", "solver_failed", "step_limit", "chain", "max_events", "invariant_violated"})
#: exit code of ``vnav run`` / ``vnav compare`` when a mission did not succeed (collision, timeout, Remark-1 stop)
MISSION_FAILED = 4
#: the exit code of a run stopped by Ctrl-C (its outputs written), as a shell gives a process SIGINT ended
INTERRUPTED = 130


def exit_code(written, trace=None, failed: bool = False) -> int:
    """A command's exit code once its run is over: 2 if one of its outputs had to be rescued (``written``:
    one bool per output), else 130 if ``trace`` was interrupted (Ctrl-C), 3 if it stopped with a status of
    :data:`FAULTS`, 4 if ``failed`` (a mission that did not succeed), else 0."""
    if not all(written):
        return 2
    if trace is not None and trace.status == "interrupted":
        return INTERRUPTED
    if trace is not None and trace.status in FAULTS:
        return RUN_ERROR
    return MISSION_FAILED if failed else 0

#: numpy writes an .npz archive to NAME.npz whatever NAME ends with: the name must say .npz
SIMULATE_OUTPUTS = {"--json": False, "--csv": False, "--npz": (".npz",), "--plot": FIGURE_SUFFIXES}


def _parse_value(text: str):
    lowered = text.strip().lower()
    if lowered in ("true", "false"):
        return lowered == "true"
    if lowered in ("inf", "+inf", "-inf", ".inf", "-.inf"):   # as a parameter may be .inf in YAML
        return -math.inf if lowered.startswith("-") else math.inf
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        raise argparse.ArgumentTypeError(f"value {text!r} is not a number (inf allowed), true/false or a JSON "
                                         f"list") from None


def parse_assignment(text: str) -> tuple[str, object]:
    """``NAME=VALUE`` -> (name, value)."""
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"--set expects NAME=VALUE, got {text!r}")
    name, value = text.split("=", 1)
    if name.strip() == "mode":   # the initial mode: a name, not a number
        return "mode", value.strip()
    return name.strip(), _parse_value(value)


def split_assignments(model, assignments) -> tuple[dict, dict]:
    """Sort ``--set`` values into parameters and initial values."""
    params, initial = {}, {}
    for name, value in assignments:
        if name in model.params:
            params[name] = value
        elif name in model.states or name in model.vectors or name in model.discrete or name == "mode":
            initial[name] = value
        else:
            raise SimulationError(f"--set {name}=...: {name!r} is not a parameter, state, discrete variable or "
                                  f"'mode'; parameters are {sorted(model.params)}")
    return params, initial


def _load(path, allow):
    from .loader import load_model
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ModelWarning)
        model = load_model(path, allow_modules=allow)
    for warning in caught:
        print(f"warning: {warning.message}", file=sys.stderr)
    return model


def _count(n: int, noun: str) -> str:
    """``1 mode``, ``2 modes``."""
    return f"{n} {noun}{'' if n == 1 else 's'}"


def first_sentence(text) -> str:
    """The first sentence of a description, on one line (the listings of ``hybrid examples`` and
    ``vnav scenarios``)."""
    return " ".join(str(text or "").split()).split(". ")[0].rstrip(".")


def cmd_examples(args) -> int:
    """The example models that come with hybrid, by name, with their description's first sentence."""
    from .loader import examples
    from .yamlsource import load_yaml
    for name, path in examples().items():
        about = first_sentence(load_yaml(path).get("description"))
        print(f"{name:22s} {about}")
    print("(hybrid simulate NAME --t-end T runs one; any model file works the same)")
    return 0


def cmd_check(args) -> int:
    model = _load(args.model, args.allow_module)
    print(f"{args.model}: ok — {_count(len(model.modes), 'mode')}, {_count(len(model.transitions), 'transition')}, "
          f"states {list(model.states)}")
    return 0


def whole_number(minimum: int, what: str):
    """An argparse type: an int >= ``minimum``; otherwise a usage error "``what`` >= minimum, got TEXT"."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < minimum:
            raise argparse.ArgumentTypeError(f"{what} >= {minimum}, got {text!r}")
        return value
    return parse


def cmd_simulate(args) -> int:
    from .engine import simulate
    model = _load(args.model, args.allow_module)
    params, initial = split_assignments(model, args.set or [])
    check_outputs(args, SIMULATE_OUTPUTS)
    signals = [name for name in (args.signals or "").split(",") if name]
    if signals and not args.csv:
        args.parser.error("--signals adds columns to --csv OUT: give it")
    if model.unknown_signals(signals):
        args.parser.error(f"--signals: {model.unknown_signals(signals)}")
    try:
        trace = simulate(model, args.t_end, params=params, initial=initial, method=args.method, rtol=args.rtol,
                         atol=args.atol, max_step=args.max_step, dt_out=args.dt_out, progress=args.progress,
                         guard_samples=args.guard_samples, guard_spacing=args.guard_spacing, max_steps=args.max_steps, max_events=args.max_events)
    except Interrupted as stopped:   # Ctrl-C: the outputs of the run up to it are written all the same
        trace = stopped.trace
    writers = {"--json": trace.to_json, "--csv": lambda path: trace.to_csv(path, signals), "--npz": trace.to_npz,
               "--plot": trace.plot}
    written = [write_or_rescue(option, getattr(args, option[2:]), write)
               for option, write in writers.items() if getattr(args, option[2:])]
    print(f"status: {trace.status} — {trace.message}")
    print(f"events: {len(trace.events)}, final mode {trace.final_mode!r} at t={trace.final_t:.12g}")
    for event in trace.events[: args.show_events]:
        print(f"  t={event.t:.12g}  {event.name}: {event.source} -> {event.target}")
    if len(trace.events) > args.show_events > 0:
        where = f"all in {args.json}" if args.json else "--json for all"
        print(f"  ... {len(trace.events) - args.show_events} more ({where})")
    print("final state: " + ", ".join(f"{k}={v:.12g}" for k, v in trace.final_state.items()))
    return exit_code(written, trace)


def _read_run(path, model) -> dict:
    """The JSON of ``hybrid simulate --json`` named by ``--trace``, checked against ``model``: what the graph
    reads of it (the events' transitions, the timeline's modes, the time in each mode) must be there, of the
    right kind, and name the model's own transitions and modes."""
    try:
        with open(path) as handle:
            run = json.load(handle)
    except OSError as exc:
        raise OutputError(f"--trace {path}: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise OutputError(f"--trace {path}:{exc.lineno}:{exc.colno}: not JSON ({exc.msg})") from None
    except RecursionError:
        raise OutputError(f"--trace {path}: nests too deeply to be a run written by 'hybrid simulate --json'") from None
    written = "written by 'hybrid simulate --json'"
    if not isinstance(run, dict) or not isinstance(run.get("events"), list):
        raise OutputError(f"--trace {path}: not a run {written} (no 'events' list)")
    transitions = {tr.name for tr in model.transitions}
    for index, event in enumerate(run["events"]):
        if not isinstance(event, dict) or not isinstance(event.get("name"), str) or event["name"] not in transitions:
            name = event.get("name") if isinstance(event, dict) else event
            raise OutputError(f"--trace {path}: event {index} is {name!r}, not a transition of model "
                              f"{model.name!r}; give a run of this model, {written}")
    timeline = run.get("timeline", [])
    if not isinstance(timeline, list):
        raise OutputError(f"--trace {path}: 'timeline' is not a list of stays in modes; give a run of model "
                          f"{model.name!r}, {written}")
    for index, stay in enumerate(timeline):
        if not isinstance(stay, dict) or not isinstance(stay.get("mode"), str) or stay["mode"] not in model.modes:
            raise OutputError(f"--trace {path}: timeline entry {index} is not a stay in a mode of model "
                              f"{model.name!r}; give a run of this model, {written}")
    times = run.get("time_in_modes", {})
    if not isinstance(times, dict) or any(m not in model.modes or not is_number(v) for m, v in times.items()):
        raise OutputError(f"--trace {path}: 'time_in_modes' is not a number of seconds for modes of model "
                          f"{model.name!r}; give a run of this model, {written}")
    return run


def cmd_graph(args) -> int:
    from .graph import export
    to_stdout = args.output == "-"
    if to_stdout and args.format in ("svg", "png"):
        raise OutputError(f"--output -: {args.format} is an image; give a file name (standard output takes "
                          f"dot, mermaid and graphml)")
    model = _load(args.model, args.allow_module)
    if not to_stdout:
        check_outputs(args, {"--output": False})
    run = _read_run(args.trace, model) if args.trace else None
    if to_stdout:
        sys.stdout.flush()
        export(model, sys.stdout.buffer, args.format, run)
        sys.stdout.buffer.flush()
        return 0
    if args.renderer != "layered" and args.format not in ("svg", "png"):
        raise OutputError(f"--renderer {args.renderer}: a renderer draws pictures (svg, png), not {args.format}")
    try:
        used = export(model, args.output, args.format, run, renderer=args.renderer)
    except ValueError as exc:
        if "renderer graphviz" not in str(exc):
            raise
        raise OutputError(f"--renderer graphviz: {str(exc).split(': ', 1)[1]}") from None
    print(f"wrote {args.output} ({used} picture)" if args.format in ("svg", "png") else f"wrote {args.output} ({used})")
    return 0


#: the model argument of the commands
MODEL_HELP = "a model file, or a built-in model's name (hybrid examples lists them)"


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="hybrid", description="Hybrid automata with event-driven integration.")
    parser.add_argument("--allow-module", action="append", default=[], metavar="MODULE",
                        help="trust MODULE for 'module:function' references in models (repeatable)")
    sub = parser.add_subparsers(dest="command", required=True)

    sub.add_parser("examples", help="list the built-in example models").set_defaults(run=cmd_examples)

    check = sub.add_parser("check", help="load and check a model")
    check.add_argument("model", help=MODEL_HELP)
    check.set_defaults(run=cmd_check)

    _simulate_parser(sub)
    _graph_parser(sub)
    from .cli_sweep import add_parser as add_sweep
    add_sweep(sub, MODEL_HELP, whole_number(1, "--jobs expects a whole number of processes"))
    return parser


def _simulate_parser(sub) -> None:
    sim = sub.add_parser("simulate", help="simulate a model")
    sim.add_argument("model", help=MODEL_HELP)
    sim.add_argument("--t-end", type=float, required=True, help="end time (s)")
    sim.add_argument("--set", action="append", type=parse_assignment, metavar="NAME=VALUE",
                     help="set a parameter, an initial value or the initial mode (mode=NAME) (repeatable)")
    sim.add_argument("--json", metavar="OUT", help="write status, events and final values as JSON")
    sim.add_argument("--csv", metavar="OUT", help="write the samples as CSV")
    sim.add_argument("--signals", metavar="NAME,...", help="signals or mode outputs to add to --csv, computed at "
                                                          "each sample (a vector one column per element)")
    sim.add_argument("--npz", metavar="OUT", help="write the samples as NumPy NPZ")
    sim.add_argument("--plot", metavar="OUT", help="plot the states with mode bands (PNG, SVG, PDF)")
    sim.add_argument("--method", help="solve_ivp method (default DOP853)")
    sim.add_argument("--rtol", type=float, help="relative tolerance of the solver (default: the model's options, "
                                                 "else 1e-10)")
    sim.add_argument("--atol", type=float, help="absolute tolerance (default: the model's options, else 1e-12)")
    sim.add_argument("--max-step", type=float, help="the longest solver step, s (default: the model's options, "
                                                    "else none)")
    sim.add_argument("--max-steps", type=whole_number(1, "--max-steps expects a whole number of steps"),
                     default=MAX_STEPS, metavar="N", help=f"solver steps the run may take in all; past them it "
                                                          f"stops with status step_limit, outputs written "
                                                          f"(default {MAX_STEPS:,})")
    sim.add_argument("--max-events", type=whole_number(1, "--max-events expects a whole number of events"),
                     default=100_000, metavar="N", help="events the run may take (default 100,000)")
    sim.add_argument("--guard-samples", type=whole_number(0, "expects a whole number"), metavar="N",
                     help="points inside each solver step where every guard is checked too (default 10; 0: step "
                          "ends only)")
    sim.add_argument("--guard-spacing", type=float, metavar="S",
                     help="the longest time between two of those checks, s: long steps get more points (default: "
                          "the model's options, else no bound)")
    sim.add_argument("--dt-out", type=float, help="record samples on a uniform grid of this step")
    sim.add_argument("--show-events", type=whole_number(0, "--show-events expects a whole number of events"),
                     default=20, metavar="N", help="events printed (default 20; 0: none)")
    sim.add_argument("--progress", action="store_true", help="show a progress bar")
    sim.set_defaults(run=cmd_simulate, parser=sim)


def _graph_parser(sub) -> None:
    graph = sub.add_parser("graph", help="export the mode graph")
    graph.add_argument("model", help=MODEL_HELP)
    graph.add_argument("--format", required=True, choices=["dot", "mermaid", "graphml", "svg", "png"],
                       help="the file's format: text (dot, mermaid, graphml) or a picture (svg, png)")
    graph.add_argument("-o", "--output", required=True, help="the file to write, or - for standard output "
                                                               "(dot, mermaid, graphml)")
    graph.add_argument("--trace", metavar="RUN.json", help="annotate with a run written by 'simulate --json'")
    graph.add_argument("--renderer", choices=["layered", "graphviz"], default="layered",
                       help="how a picture is drawn: layered (the default; matplotlib alone: modes in columns, "
                            "edges named, a table of each transition's guard, condition and reset) or graphviz "
                            "(every label on its edge; needs Graphviz's dot program installed)")
    graph.set_defaults(run=cmd_graph)


@contextmanager
def terminate_as_interrupt():
    """SIGTERM (a batch scheduler's or ``kill``'s stop) taken as Ctrl-C while the block runs: the command
    writes what it has and exits 130, instead of dying with nothing written."""
    def handler(signum, frame):
        raise KeyboardInterrupt
    try:
        previous = signal.signal(signal.SIGTERM, handler)
    except ValueError:   # not the main thread: leave the signal alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def run_command(command, args, prog: str, usage_errors=(SimulationError, OSError)) -> int:
    """Run a subcommand with the exit codes of both CLIs: 0 ok, 1 model error, 2 usage error (3, a run that
    stopped with status 'error', is the subcommand's own return value)."""
    try:
        return command(args)
    except BrokenPipeError:  # output piped into head & co.
        sys.stderr.close()
        return 0
    except ModelError as exc:
        for line in exc.lines:
            print(line, file=sys.stderr)
        return 1
    except usage_errors as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:   # Ctrl-C outside a run (loading, the metrics, writing): no traceback
        print(f"{prog}: interrupted", file=sys.stderr)
        return INTERRUPTED


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command == "simulate" and args.t_end < 0:
        parser.error("--t-end must be >= 0")
    with terminate_as_interrupt():
        return run_command(args.run, args, "hybrid")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
