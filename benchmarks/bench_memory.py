"""What a trace holds in memory: the dense output of every solver step, for exact states at any instant.

Run:  python benchmarks/bench_memory.py [--t-end 1000]

For a sampled-data controller over many ticks (``hybrid/examples/sampled_p_control.yaml``, one segment per
0.1 s tick), the bouncing ball up to its Zeno stop, and vnav's test 1 (dynamical sequencing, continuous;
convex combination under the 100 ms hold), it prints the events, segments and solver steps of the run, the
memory the trace holds once the run is over and the peak during it (``tracemalloc``: every allocation made by
Python and numpy), the bytes per solver step, and the wall time of the same run made again without
``tracemalloc`` (which slows allocation-heavy code several times).  ``Trace.segments[i].solution`` keeps the
solver's interpolants, one object per step (DOP853: a 7 x n array, n the number of states; RK45: n x 4), so
memory grows with the steps; with few states most of it is the objects themselves, not their numbers.
"""

from __future__ import annotations

import argparse
import gc
import sys
import time
import tracemalloc
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hybrid import load_model, simulate  # noqa: E402
from vnav.runner import run  # noqa: E402


def solver_steps(trace) -> int:
    """Steps whose interpolants the trace keeps (scipy's OdeSolution holds one per step; a segment of one step
    keeps its interpolant alone)."""
    return sum(len(getattr(s.solution, "interpolants", [s.solution])) for s in trace.segments
               if s.solution is not None)


def measure(make):
    """(trace, memory held by it after the run, peak during it, wall time of an untraced run)."""
    gc.collect()
    tracemalloc.start()
    trace = make()
    held, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    del trace
    gc.collect()
    start = time.perf_counter()
    trace = make()
    return trace, held, peak, time.perf_counter() - start


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--t-end", type=float, default=1000.0, help="simulated time of the sampled controller (s)")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    sampled = load_model(ROOT / "hybrid" / "examples" / "sampled_p_control.yaml")
    ball = load_model(ROOT / "hybrid" / "examples" / "bouncing_ball.yaml")
    test1 = str(ROOT / "vnav" / "models" / "scenarios" / "test1.yaml")
    cases = {
        f"sampled_p_control, {args.t_end:g} s": lambda: simulate(sampled, args.t_end, max_events=10**7),
        "bouncing_ball (to its Zeno stop)": lambda: simulate(ball, 10.0),
        "vnav test1, dynamical": lambda: run(test1, "dynamical")[1],
        "vnav test1, convex, 100 ms hold": lambda: run(test1, "convex", sampled=0.1)[1],
    }
    print(f"{'run':36s} {'events':>7s} {'segments':>8s} {'steps':>7s} {'held [MB]':>9s} {'peak [MB]':>9s} "
          f"{'B/step':>7s} {'wall [s]':>8s}")
    for name, make in cases.items():
        trace, held, peak, wall = measure(make)
        steps = solver_steps(trace)
        print(f"{name:36s} {len(trace.events):7d} {len(trace.segments):8d} {steps:7d} {held / 1e6:9.1f} "
              f"{peak / 1e6:9.1f} {held / max(steps, 1):7.0f} {wall:8.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
