"""What the vnav runs' solver settings cost and what they decide: wall time, steps and switching instants.

Run:  python benchmarks/bench_solver.py

For test 1 with dynamical sequencing and tests 2 and 3 with convex combination (the runs whose switching
instants move most), prints for each solver setting the wall time, the solver steps and the largest
difference of its switching instants from those of the runs' own settings (``vnav.runner.SOLVER``: DOP853 at
rtol 1e-9 with no bound on the step, the guards checked every 0.2 s) and from converged ones (DOP853 at rtol
1e-11 with steps of at most 50 ms and the guards every 5 ms, where tighter settings no longer move them), all
computed in this run.  A setting that takes fewer steps is only a
speed-up if it keeps the instants the study reports; the table shows which do.
"""

from __future__ import annotations

import math
import sys
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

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


def shift(trace, other) -> str:
    """The largest difference of the event instants of two runs with the same events."""
    a, b = [(e.t, e.name) for e in trace.events], [(e.t, e.name) for e in other.events]
    if [n for _, n in a] != [n for _, n in b]:
        return "other events"
    return f"{max(abs(x[0] - y[0]) for x, y in zip(a, b)):.2e}"


def main() -> int:
    warnings.simplefilter("ignore")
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
