"""What the guard checks inside the solver's steps buy in rooms nobody picked: each room run with vnav's
guard spacing (0.2 s) and with the step ends only, their events compared.

Run:  python benchmarks/bench_guard_spacing.py [--rooms 60] [--seed 0] [--jobs 2]

Draws ``--rooms`` rooms (``vnav.study.rooms.generate``, default knobs), runs both strategies in each, continuous
control, once with ``vnav.runner.GUARD_SPACING`` and once with the guards checked at the solver's step ends
only, and prints how many runs end differently, how many have another sequence of events, and the wall time
of each setting.  A run whose events differ is one where a guard's excursion fell inside a step.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _one(text: str, name: str, strategy: str, spacing: float):
    import warnings
    warnings.simplefilter("ignore")
    from vnav.runner import run
    from vnav.scenario import load_scenario
    scene = load_scenario(f"{name}.yaml", text=text)
    start = time.perf_counter()
    _, trace = run(scene, strategy, guard_spacing=spacing)
    return (trace.final_mode, [e.name for e in trace.events], time.perf_counter() - start)


def main(argv=None) -> int:
    from vnav.study.rooms import generate
    from vnav.runner import GUARD_SPACING
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rooms", type=int, default=60)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args(argv)
    rooms = generate(args.rooms, args.seed)
    tasks = [(text, name, strategy) for name, text in rooms for strategy in ("convex", "dynamical")]
    results = {}
    with ProcessPoolExecutor(args.jobs) as pool:
        for spacing in (GUARD_SPACING, math.inf):
            results[spacing] = list(pool.map(_one, *zip(*tasks), [spacing] * len(tasks)))
    spaced, ends = results[GUARD_SPACING], results[math.inf]
    other_end = sum(a[0] != b[0] for a, b in zip(spaced, ends))
    other_events = sum(a[1] != b[1] for a, b in zip(spaced, ends))
    print(f"{len(tasks)} runs ({args.rooms} rooms of seed {args.seed}, both strategies, continuous control)")
    print(f"guards every {GUARD_SPACING:g} s: {sum(r[2] for r in spaced):7.1f} s of runs")
    print(f"step ends only:      {sum(r[2] for r in ends):7.1f} s of runs")
    print(f"runs that end in another mode: {other_end}; runs with another sequence of events: {other_events}")
    for (text, name, strategy), a, b in zip(tasks, spaced, ends):
        if a[1] != b[1]:
            print(f"  {name} {strategy}: {a[0]} ({len(a[1])} events) against {b[0]} ({len(b[1])} events)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
