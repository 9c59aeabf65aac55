"""What the vnav runs' solver settings cost and what they decide: wall time, steps and switching instants.

Run:  python benchmarks/bench_solver.py [--ticked]

For test 1 with dynamical sequencing and tests 2 and 3 with convex combination (the runs whose switching
instants move most), prints for each solver setting the wall time, the solver steps and the largest
difference of its switching instants from those of the runs' own settings (``vnav.runner.SOLVER``: DOP853 at
rtol 1e-9 with no bound on the step, the guards checked every 0.2 s) and from converged ones (DOP853 at rtol
1e-11 with steps of at most 50 ms and the guards every 5 ms, where tighter settings no longer move them), all
computed in this run.  A setting that takes fewer steps is only a
speed-up if it keeps the instants the study reports; the table shows which do.

``--ticked``: the runs whose steps a clock bounds instead (test 1 under the 100 ms hold and with the sonar
ring's 40 ms firings, and the stiff-gain run of test 3 under the hold, whose chattering amplifies any
difference), against RK45 at the same tolerances, with its flow evaluations; converged there is DOP853 at
rtol 1e-12 (the steps are the periods whatever the tolerance).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from vnav.runner import run  # noqa: E402

RUNS = (("test1", "dynamical"), ("test2", "convex"), ("test3", "convex"))
SETTINGS = {
    "RK45 1e-7, 50 ms (before)": {"method": "RK45", "rtol": 1e-7, "atol": 1e-9, "max_step": 0.05,
                                  "guard_spacing": math.inf},
    "RK45 1e-9, no max_step": {"method": "RK45", "rtol": 1e-9, "atol": 1e-11},
    "DOP853 1e-9, guards 1 s": {"guard_spacing": 1.0},
    "DOP853 1e-9, step ends only": {"guard_spacing": math.inf},
    "DOP853 1e-11, no max_step": {"rtol": 1e-11, "atol": 1e-13},
}
#: the converged instants: DOP853 at rtol 1e-11 with 50 ms steps and the guards every 5 ms
CONVERGED = {"rtol": 1e-11, "atol": 1e-13, "max_step": 0.05, "guard_spacing": 0.005}


#: runs a clock's ticks bound: (label, scenario, strategy, hold, sonar noise, gains)
TICKED_RUNS = (("test1 convex, 100 ms hold", "test1", "convex", 0.1, None, None),
               ("test1 convex, sonar ring", "test1", "convex", None, 0.01, None),
               ("test3 dynamical, stiff, hold", "test3", "dynamical", 0.1, None,
                {"lambda_ca": 2.0, "k_coll": 0.2, "beta_ca": 0.06}))
TICKED_SETTINGS = {"RK45 1e-9 (same tolerances)": {"method": "RK45"}}
TICKED_CONVERGED = {"rtol": 1e-12, "atol": 1e-14}


def shift(trace, other) -> str:
    """The largest difference of the event instants of two runs with the same events."""
    a, b = [(e.t, e.name) for e in trace.events], [(e.t, e.name) for e in other.events]
    if [n for _, n in a] != [n for _, n in b]:
        return "other events"
    return f"{max(abs(x[0] - y[0]) for x, y in zip(a, b)):.2e}"


def ticked() -> int:
    """The runs a clock bounds: the default, RK45 at the same tolerances, and their flow evaluations."""
    from bench_speed import Counting
    from vnav.scenario import load_scenario
    print(f"{'run':30s} {'setting':28s} {'wall [s]':>9s} {'flows':>7s} {'max |t_s - default| [s]':>24s} "
          f"{'max |t_s - converged| [s]':>26s}")
    for label, name, strategy, hold, noise, gains in TICKED_RUNS:
        scene = load_scenario(ROOT / "vnav" / "models" / "scenarios" / f"{name}.yaml")
        if noise is not None:
            scene = dataclasses.replace(scene, sensing="sonar", sonar_noise=noise)
        _, converged = run(scene, strategy, hold=hold, params=gains, **TICKED_CONVERGED)
        default = None
        for setting, options in {"default (vnav.runner.SOLVER)": {}, **TICKED_SETTINGS}.items():
            start = time.perf_counter()
            with Counting() as counts:
                _, trace = run(scene, strategy, hold=hold, params=gains, **options)
            wall = time.perf_counter() - start
            default = default or trace
            print(f"{label if trace is default else '':30s} {setting:28s} {wall:9.2f} {counts.flows:7d} "
                  f"{'-' if trace is default else shift(trace, default):>24s} {shift(trace, converged):>26s}")
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticked", action="store_true", help="the runs a clock's ticks bound, against RK45")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    if args.ticked:
        return ticked()
    print(f"{'run':16s} {'setting':28s} {'wall [s]':>9s} {'steps':>6s} {'max |t_s - default| [s]':>24s} "
          f"{'max |t_s - converged| [s]':>26s}")
    for name, strategy in RUNS:
        path = ROOT / "vnav" / "models" / "scenarios" / f"{name}.yaml"
        start = time.perf_counter()
        _, default = run(path, strategy)
        wall = time.perf_counter() - start
        steps = sum(len(s.t) for s in default.segments)
        _, converged = run(path, strategy, **CONVERGED)
        print(f"{name + ' ' + strategy:16s} {'default (vnav.runner.SOLVER)':28s} {wall:9.2f} {steps:6d} {'-':>24s} "
              f"{shift(default, converged):>26s}")
        for label, options in SETTINGS.items():
            start = time.perf_counter()
            _, trace = run(path, strategy, **options)
            wall = time.perf_counter() - start
            print(f"{'':16s} {label:28s} {wall:9.2f} {sum(len(s.t) for s in trace.segments):6d} "
                  f"{shift(trace, default):>24s} {shift(trace, converged):>26s}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
