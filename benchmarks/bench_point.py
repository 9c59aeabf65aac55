"""What a point of the flow costs: the Python snapshot against the compiled kernel of a point.

Run:  python benchmarks/bench_point.py [--cold] [--update docs/performance.md]

Records the snapshots two runs of the study make (test 3 by convex combination at the stiff gains, and test
1 by convex combination with the noisy sonar), then makes each again, by :class:`vnav.system.Snapshot` and
by :class:`vnav.compiled.CompiledSnapshot`, and reads what the flow reads of it: ``q̇_vs`` with the danger
avoided and the proximity (the flow far from obstacles), and the three controllers (near them).  Prints the
mean time a point, best of three, and the time to load the kernel (``--cold``: compiled first, its numba
cache removed).  The two give the same numbers to the bit (``tests/test_point_kernel.py``).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from markers import commit_of, write_between  # noqa: E402


READS = {"the flow far from obstacles (q̇_vs, occlusion, proximity)": ("qdot_vs", "occlusion", "proximity"),
         "the three controllers": ("qdot_vs", "occlusion", "proximity", "qdot_oa", "qdot_ca")}


def per_point(kind, ctx, made, names) -> float:
    best = float("inf")
    for _ in range(3):
        start = time.perf_counter()
        for args in made:
            snapshot = kind(ctx, *args[1:])
            for name in names:
                getattr(snapshot, name)
        best = min(best, time.perf_counter() - start)
    return best / len(made) * 1e6


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cold", action="store_true", help="remove the kernel's numba cache first")
    parser.add_argument("--update", type=Path, default=None, metavar="FILE", help="write the table into FILE")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    if args.cold:
        for path in (ROOT / "vnav" / "__pycache__").glob("point_kernel.*.nb*"):
            path.unlink()
    start = time.perf_counter()
    from vnav import compiled
    if not compiled.enable():
        sys.exit("bench_point.py: the compiled kernel is not available (numba missing, or VNAV_NUMBA=0)")
    lines = [f"kernel {'compiled' if args.cold else 'loaded'} in {time.perf_counter() - start:.2f} s (with numba's "
             f"import)", ""]
    print(lines[0])
    compiled._state["enabled"] = False   # the runs below record Python snapshots
    from vnav.compiled import recorded_snapshots
    from vnav.runner import MODELS
    from vnav.scenario import load_scenario
    from vnav.study.design import STIFF_GAINS
    sonar = dataclasses.replace(load_scenario(MODELS / "scenarios" / "test1.yaml"), sensing="sonar", sonar_noise=0.01)
    runs = {"test 3, convex, stiff gains": recorded_snapshots(MODELS / "scenarios" / "test3.yaml", "convex", 20000,
                                                    params=dict(STIFF_GAINS), t_end=60.0),
            "test 1, convex, noisy sonar": recorded_snapshots(sonar, "convex", 20000, t_end=40.0)}
    lines += ["| run | reads | points | Python [µs] | compiled [µs] | ratio |", "|---|---|---:|---:|---:|---:|"]
    print(*lines[-2:], sep="\n")
    for label, made in runs.items():
        ctx = made[0][0]
        fast = dataclasses.replace(ctx, kernel=compiled.arrays(ctx))
        for reads, names in READS.items():
            slow, quick = per_point(compiled.Snapshot, ctx, made, names), per_point(compiled.CompiledSnapshot, fast,
                                                                                     made, names)
            lines.append(f"| {label} | {reads} | {len(made)} | {slow:.1f} | {quick:.1f} | {slow / quick:.1f} |")
            print(lines[-1])
    if args.update:
        command = "python benchmarks/bench_point.py" + (" --cold" if args.cold else "")
        write_between(args.update, "bench_point", "points",
                      f"`{command}` on {commit_of(ROOT)}:\n\n" + "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
