"""What the guard checks inside the solver's steps buy in rooms nobody picked: each room run with vnav's
guard spacing (0.2 s) and with the step ends only (or with more checks), their events compared.

Run:  python benchmarks/bench_guard_spacing.py [--rooms 60] [--seed 0] [--jobs 2] [--hold 0.1] [--samples N]

Draws ``--rooms`` rooms (``vnav.study.rooms.generate``, default knobs), runs both strategies in each (continuous
control, or under a ``--hold`` of that period), once with ``vnav.runner.GUARD_SPACING`` and once with the guards
checked at the solver's step ends only — or, with ``--samples N``, at N more points inside every step as well
as every 0.2 s — and prints how many runs end differently, how many have another sequence of events, and the
wall time of each setting.  A run whose events differ is one where a guard's excursion fell inside a step.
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


def _one(text: str, name: str, strategy: str, spacing: float, samples: int, hold):
    import warnings
    warnings.simplefilter("ignore")
    from vnav.runner import run
    from vnav.scenario import load_scenario
    scene = load_scenario(f"{name}.yaml", text=text)
    start = time.perf_counter()
    _, trace = run(scene, strategy, hold=hold, guard_spacing=spacing, guard_samples=samples)
    return (trace.final_mode, [e.name for e in trace.events], time.perf_counter() - start)


def main(argv=None) -> int:
    from vnav.study.rooms import generate
    from vnav.runner import GUARD_SAMPLES, GUARD_SPACING
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rooms", type=int, default=60)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--hold", type=float, default=None, help="the control's hold period (s); continuous if omitted")
    parser.add_argument("--samples", type=int, default=0,
                        help="compare against N more checks inside every step, not the step ends only")
    args = parser.parse_args(argv)
    rooms = generate(args.rooms, args.seed)
    tasks = [(text, name, strategy) for name, text in rooms for strategy in ("convex", "dynamical")]
    other = (GUARD_SPACING, GUARD_SAMPLES + args.samples) if args.samples else (math.inf, 0)
    settings = {"vnav's": (GUARD_SPACING, GUARD_SAMPLES), "other": other}
    results = {}
    with ProcessPoolExecutor(args.jobs) as pool:
        for key, (spacing, samples) in settings.items():
            n = len(tasks)
            results[key] = list(pool.map(_one, *zip(*tasks), [spacing] * n, [samples] * n, [args.hold] * n))
    spaced, ends = results["vnav's"], results["other"]
    other_end = sum(a[0] != b[0] for a, b in zip(spaced, ends))
    other_events = sum(a[1] != b[1] for a, b in zip(spaced, ends))
    control = "continuous control" if not args.hold else f"{args.hold:g} s hold"
    print(f"{len(tasks)} runs ({args.rooms} rooms of seed {args.seed}, both strategies, {control})")
    print(f"guards every {GUARD_SPACING:g} s: {sum(r[2] for r in spaced):7.1f} s of runs")
    label = f"+ {args.samples} per step:" if args.samples else "step ends only:"
    print(f"{label:<20} {sum(r[2] for r in ends):7.1f} s of runs")
    print(f"runs that end in another mode: {other_end}; runs with another sequence of events: {other_events}")
    for (text, name, strategy), a, b in zip(tasks, spaced, ends):
        if a[1] != b[1]:
            print(f"  {name} {strategy}: {a[0]} ({len(a[1])} events) against {b[0]} ({len(b[1])} events)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
