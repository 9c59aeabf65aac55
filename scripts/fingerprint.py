"""A SHA-1 of what a set of missions computes, to check that a change altered only speed.

Run:  python scripts/fingerprint.py [T_END] [--jobs 2] [--tree DIR]

Runs test 1-3 by both strategies, continuous and with the 100 ms hold, test 1 with the noisy sonar,
test 3 and three head-on rooms at the stiff gains, and the thermostat by RK45 and DOP853, each up to
``T_END`` seconds (default 40), and hashes every event (instant, modes, states and discrete values before
and after) and every output point of the trace, as bytes.  Two checkouts that print the same ``ALL`` line
computed the same missions to the bit.  ``--tree`` takes the code from another checkout.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import sys
import warnings
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def cases() -> list[tuple]:
    """``(label, scenario-or-model, strategy, control, stiff)`` of every run."""
    made = [(f"{name} {strategy} {control}", name, strategy, control, False)
            for name in ("test1", "test2", "test3") for strategy in ("convex", "dynamical")
            for control in ("continuous", "hold")]
    made += [(f"test1 {strategy} sonar", "test1", strategy, "sonar", False) for strategy in ("convex", "dynamical")]
    made += [(f"test3 {strategy} stiff", "test3", strategy, "continuous", True) for strategy in ("convex", "dynamical")]
    made += [("head-on 0.8/0.4 convex", (0.8, 0.4), "convex", "continuous", False),
             ("head-on 0.6/0.4 dynamical stiff", (0.6, 0.4), "dynamical", "continuous", True),
             ("head-on 0.8/0.1 convex stiff", (0.8, 0.1), "convex", "continuous", True)]
    made += [(f"thermostat {method}", "thermostat", method, "continuous", False) for method in ("RK45", "DOP853")]
    return made


def _trace(case, t_end: float):
    _label, where, strategy, control, stiff = case
    if where == "thermostat":
        from hybrid import load_model, simulate
        model = load_model(ROOT / "hybrid" / "examples" / "thermostat.yaml")
        return simulate(model, t_end, method=strategy, rtol=1e-10 if strategy == "DOP853" else 1e-6)
    from vnav.runner import MODELS, run
    from vnav.scenario import load_scenario
    from vnav.study.design import STIFF_GAINS, head_on_scenario
    scenario = (head_on_scenario(*where) if isinstance(where, tuple)
                else load_scenario(MODELS / "scenarios" / f"{where}.yaml"))
    if control == "sonar":
        scenario = dataclasses.replace(scenario, sensing="sonar", sonar_noise=0.01)
    _, trace = run(scenario, strategy, hold=0.1 if control == "hold" else None, t_end=t_end,
                   params=STIFF_GAINS if stiff else None)
    return trace


def digest(case, t_end: float, tree: str) -> tuple[str, str, int]:
    """``(label, sha1, events)`` of one run."""
    sys.path.insert(0, tree)
    warnings.simplefilter("ignore")
    trace = _trace(case, t_end)
    sha = hashlib.sha1()
    for event in trace.events:
        sha.update(repr((float(event.t), event.source, event.target, event.name, event.skipped,
                         sorted(event.state_before.items()), sorted(event.state_after.items()),
                         sorted(event.discrete_before.items()), sorted(event.discrete_after.items()))).encode())
    sha.update(trace.t.tobytes())
    sha.update(trace.x.tobytes())
    return case[0], sha.hexdigest(), len(trace.events)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("t_end", type=float, nargs="?", default=40.0, help="seconds simulated per run (default 40)")
    parser.add_argument("--jobs", type=int, default=2, help="processes (default 2)")
    parser.add_argument("--tree", type=Path, default=ROOT, help="the checkout whose code runs (default this one)")
    args = parser.parse_args(argv)
    tree = str(args.tree.resolve())
    every = hashlib.sha1()
    with ProcessPoolExecutor(args.jobs) as pool:
        for label, sha, events in pool.map(partial(digest, t_end=args.t_end, tree=tree), cases()):
            print(f"{label:34s} {events:6d} {sha}")
            every.update(sha.encode())
    print(f"ALL {every.hexdigest()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
