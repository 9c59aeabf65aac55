"""What a run of the study costs once its mission is over: its metrics and the JSON of its events.

Run:  python benchmarks/bench_post.py [--tree DIR] [--repeat 3]

Makes six runs (test 1 by convex combination with the noisy sonar, by dynamical sequencing continuous,
test 2 by convex combination with the 100 ms hold, three head-on runs, two at the stiff gains, one of them
with the tracked danger chattering: 977 events), then times
``run_metrics`` and ``Trace.to_json`` on each, in processor time, the best of ``--repeat``.  ``--tree`` takes
the code from another checkout (its ``vnav`` and ``hybrid``), to compare two versions in one sitting: run
the script for each tree in turn, twice.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def cases():
    """``(label, strategy, scenario, trace)`` of the six runs."""
    from vnav.runner import MODELS, run
    from vnav.scenario import load_scenario
    from vnav.study.design import STIFF_GAINS, head_on_scenario
    made = []
    for name, strategy, control in (("test1", "convex", "sonar"), ("test1", "dynamical", "continuous"),
                                    ("test2", "convex", "hold")):
        scenario = load_scenario(MODELS / "scenarios" / f"{name}.yaml")
        if control == "sonar":
            scenario = dataclasses.replace(scenario, sensing="sonar", sonar_noise=0.01)
        made.append((f"{name} {strategy} {control}", strategy,
                     *run(scenario, strategy, hold=0.1 if control == "hold" else None)))
    made.append(("head-on 0.8/0.4 convex", "convex", *run(head_on_scenario(0.8, 0.4), "convex", t_end=200.0)))
    made.append(("head-on 0.6/0.4 dynamical, stiff", "dynamical",
                 *run(head_on_scenario(0.6, 0.4), "dynamical", t_end=200.0, params=STIFF_GAINS)))
    made.append(("head-on 0.8/0.1 convex, stiff", "convex",
                 *run(head_on_scenario(0.8, 0.1), "convex", t_end=200.0, params=STIFF_GAINS)))
    return made


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--tree", type=Path, default=ROOT, help="the checkout whose code is timed (default this one)")
    parser.add_argument("--repeat", type=int, default=3, help="timings of each, the best kept (default 3)")
    args = parser.parse_args(argv)
    sys.path.insert(0, str(args.tree.resolve()))
    warnings.simplefilter("ignore")
    from vnav.study.metrics import run_metrics
    out = Path(tempfile.mkdtemp()) / "events.json"
    totals = [0.0, 0.0]
    print(f"{args.tree.resolve()}: processor time, best of {args.repeat}")
    print(f"{'run':34s} {'metrics [s]':>12s} {'events JSON [s]':>16s} {'events':>7s}")
    for label, strategy, scenario, trace in cases():
        best = [float("inf"), float("inf")]
        for _ in range(args.repeat):
            start = time.process_time()
            run_metrics(scenario, trace, strategy)
            middle = time.process_time()
            trace.to_json(out)
            best = [min(best[0], middle - start), min(best[1], time.process_time() - middle)]
        totals = [totals[0] + best[0], totals[1] + best[1]]
        print(f"{label:34s} {best[0]:12.3f} {best[1]:16.3f} {len(trace.events):7d}")
    print(f"{'all':34s} {totals[0]:12.3f} {totals[1]:16.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
