"""Where the time of a vnav run goes: integration, guards, resets, the model's functions.

Run:  python benchmarks/bench_profile.py [--t-end 30] [--scenario vnav/models/scenarios/test1.yaml]

Profiles (cProfile) dynamical sequencing on the scenario three ways — exact sensing, the sonar ring
without noise, the sonar ring with 1 cm noise (a firing every 40 ms: many self-loop events) — and
prints, for each, the wall time without the profiler, the wall time of its metrics (``run_metrics``: the
model evaluated on a 10 ms grid) against the run's, the number of events, and the share of the
profiled time spent in the solver (``hybrid.engine.stepper.integrate``), in the engine's check of guards carried across zero by a reset
(``_jumped``) and in the vnav geometry of proximity and occlusion (called from both, so the shares
overlap).  Shares are ratios measured in the same run, so they mean something on a shared machine
where absolute times do not.
"""

from __future__ import annotations

import argparse
import cProfile
import dataclasses
import pstats
import sys
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from vnav.study.metrics import run_metrics  # noqa: E402
from vnav.runner import run  # noqa: E402
from vnav.scenario import load_scenario  # noqa: E402


def cumulative(stats: pstats.Stats, function: str, module: str = "") -> float:
    """Cumulative time (s) of the functions named ``function`` (in files whose path contains ``module``)."""
    return sum(v[3] for k, v in stats.stats.items() if k[2] == function and module in k[0])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", default=str(ROOT / "vnav" / "models" / "scenarios" / "test1.yaml"))
    parser.add_argument("--t-end", type=float, default=30.0)
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    base = load_scenario(args.scenario)
    cases = {"exact": base, "sonar": dataclasses.replace(base, sensing="sonar", sonar_noise=0.0),
             "sonar, 1 cm noise": dataclasses.replace(base, sensing="sonar", sonar_noise=0.01)}
    print(f"{base.name}, dynamical sequencing, {args.t_end:g} s simulated")
    print(f"{'sensing':20s} {'wall [s]':>9s} {'metrics':>8s} {'events':>7s} {'integrate':>10s} {'_jumped':>8s} "
          f"{'sensors':>8s}")
    for name, scenario in cases.items():
        start = time.perf_counter()
        ran, trace = run(scenario, "dynamical", t_end=args.t_end)
        wall = time.perf_counter() - start
        start = time.perf_counter()
        run_metrics(ran, trace, "dynamical")
        metrics = (time.perf_counter() - start) / wall
        profile = cProfile.Profile()
        profile.enable()
        run(scenario, "dynamical", t_end=args.t_end)
        profile.disable()
        stats = pstats.Stats(profile)
        total = cumulative(stats, "simulate", "engine")
        shares = [cumulative(stats, "integrate", "stepper") / total, cumulative(stats, "_jumped", "engine") / total,
                  sum(cumulative(stats, f, "sensors") for f in ("proximity_exact", "sonar_proximity",
                                                                  "occlusion_candidates")) / total]
        print(f"{name:20s} {wall:9.2f} {metrics:7.2f}x {len(trace.events):7d} "
              + " ".join(f"{100 * s:9.1f}%" for s in shares))
    return 0


if __name__ == "__main__":
    sys.exit(main())
