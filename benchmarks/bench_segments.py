"""Where the time of a segment goes: the engine's pieces timed in one vnav run, per call and per segment.

Run:  python benchmarks/bench_segments.py [--run test1:convex:hold] [--run test3:convex:continuous:stiff] ...
                                          [--update docs/performance.md --section segments]

Runs each ``SCENARIO:STRATEGY:CONTROL`` (control ``continuous``, ``hold`` for the 100 ms hold or ``sonar`` for
the noisy ring; ``:stiff`` after it for the study's stiff gains) once to warm up (the model loaded, its programs compiled), then again with the engine's
pieces wrapped in timers: the flow, the guards at a step's end and around a reset, the reset, the firing and
what follows it, and scipy's own work in a step (``RungeKutta._step_impl`` and the dense output, less the flow
evaluations inside them) and in making the solver of each segment.  A run of the study with a hold or the
sonar is a segment per sample or firing, each one solver step: how its time splits says what a faster flow
would give, and what only a cheaper segment would.  The timers add about a microsecond per call, and the
pieces nest (the flow runs inside the step), so the rows do not add up to the run; "scipy's own" rows are
the ones with the nested flow time taken out.  Times move with the load of the machine; the shares less.
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import sys
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from markers import commit_of, write_between  # noqa: E402

#: (class path, method, label) of the pieces timed
PIECES = (("hybrid.engine.evaluate.Evaluation", "flow", "flow"),
          ("hybrid.engine.evaluate.Evaluation", "guards_at", "guards around a reset"),
          ("hybrid.engine.evaluate.Evaluation", "reset_values", "reset values"),
          ("hybrid.engine.run._Run", "_integrate", "integrate a segment"),
          ("hybrid.engine.run._Run", "settle", "fire and settle"),
          ("hybrid.engine.run._Run", "_jumped", "guards crossed by a reset"),
          ("hybrid.engine.run._Run", "urgent", "urgent transitions"),
          ("hybrid.engine.run._Run", "_watch", "event functions of a segment"),
          ("hybrid.engine.stepper", "_take_step", "a step's end (dense output, guards)"),
          ("scipy.integrate._ivp.rk.RungeKutta", "_step_impl", "solver step"),
          ("scipy.integrate._ivp.rk.DOP853", "_dense_output_impl", "dense output"),
          ("scipy.integrate._ivp.rk.DOP853", "__init__", "solver made"))


class Timers:
    """Total time, calls and flow time inside each wrapped piece."""

    def __init__(self):
        self.total, self.calls, self.flow_inside = collections.Counter(), collections.Counter(), collections.Counter()
        self.open: list = []   # labels of the pieces under way, innermost last
        self.saved: list = []

    def wrap(self, owner, name: str, label: str) -> None:
        original = getattr(owner, name)
        self.saved.append((owner, name, original))
        timers = self

        def timed(*args, **kwargs):
            timers.open.append(label)
            start = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                spent = time.perf_counter() - start
                timers.open.pop()
                timers.total[label] += spent
                timers.calls[label] += 1
                if label == "flow":
                    for outer in set(timers.open):
                        timers.flow_inside[outer] += spent
        setattr(owner, name, timed)

    def restore(self) -> None:
        for owner, name, original in reversed(self.saved):
            setattr(owner, name, original)
        self.saved.clear()


def _owner(path: str):
    import importlib
    module, _, attribute = path.rpartition(".")
    try:
        return getattr(importlib.import_module(module), attribute)
    except ModuleNotFoundError:   # a module path, not a class
        return importlib.import_module(path)


def run_case(spec: str):
    """``(seconds, segments, Timers)`` of one timed run of ``SCENARIO:STRATEGY:CONTROL``."""
    from vnav.runner import MODELS, run
    from vnav.scenario import load_scenario
    from vnav.study.design import STIFF_GAINS
    name, strategy, control, *stiff = spec.split(":")
    if stiff not in ([], ["stiff"]):
        raise SystemExit(f"--run {spec}: SCENARIO:STRATEGY:CONTROL, then :stiff or nothing")
    params = STIFF_GAINS if stiff else None
    scenario = load_scenario(MODELS / "scenarios" / f"{name}.yaml")
    if control == "sonar":
        scenario = dataclasses.replace(scenario, sensing="sonar", sonar_noise=0.01)
    elif control not in ("hold", "continuous"):
        raise SystemExit(f"--run {spec}: the control is continuous, hold or sonar")
    hold = 0.1 if control == "hold" else None
    run(scenario, strategy, hold=hold, params=params)   # the model loaded and its programs compiled, as in a study's worker
    timers = Timers()
    for path, method, label in PIECES:
        timers.wrap(_owner(path), method, label)
    try:
        start = time.perf_counter()
        _, trace = run(scenario, strategy, hold=hold, params=params)
        seconds = time.perf_counter() - start
    finally:
        timers.restore()
    return seconds, len(trace.segments), timers


def table(spec: str, seconds: float, segments: int, timers: Timers) -> str:
    lines = [f"{spec}: {seconds:.2f} s, {segments} segments, {1e6 * seconds / segments:.0f} µs a segment", "",
             "| piece | calls | µs a call | µs a segment | share of the run | scipy's own (flow out), share |",
             "|---|---:|---:|---:|---:|---:|"]
    for label in [label for _, _, label in PIECES]:
        calls = timers.calls[label]
        if not calls:
            continue
        total = timers.total[label]
        own = ""
        if label in ("solver step", "dense output", "solver made"):
            own = f"{100 * (total - timers.flow_inside[label]) / seconds:.1f} %"
        lines.append(f"| {label} | {calls} | {1e6 * total / calls:.1f} | {1e6 * total / segments:.0f} | "
                     f"{100 * total / seconds:.1f} % | {own} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--run", action="append", default=None, metavar="SCENARIO:STRATEGY:CONTROL",
                        help="a run to time (repeatable; default test1:convex:hold and test1:convex:sonar)")
    parser.add_argument("--update", type=Path, default=None, metavar="FILE", help="write the tables into FILE")
    parser.add_argument("--section", default="segments", help="the section --update writes (default segments)")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    tables = []
    for spec in args.run or ["test1:convex:hold", "test1:convex:sonar"]:
        tables.append(table(spec, *run_case(spec)))
        print(tables[-1])
    if args.update:
        command = "python benchmarks/bench_segments.py " + " ".join(f"--run {r}" for r in args.run or ())
        body = f"`{command.strip()}` on {commit_of(ROOT)}:\n\n" + "\n".join(tables)
        write_between(args.update, "bench_segments", args.section, body)
    return 0


if __name__ == "__main__":
    sys.exit(main())
