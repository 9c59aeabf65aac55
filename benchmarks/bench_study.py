"""Where the time of `vnav reproduce` goes: the processor time of each of its runs, phase by phase.

Run:  python benchmarks/bench_study.py [--jobs 2] [--phase "main runs"] [--top 10]

Makes every run of the study (``vnav.study.runs.study_calls``: the paper's tests, the approach family, the
gain and stiff studies, both head-on families) in a pool of worker processes as ``vnav reproduce`` does,
without its figures and report, and prints for each phase the number of runs, the processor time of its
runs (each measured in its worker with ``time.process_time``, so a neighbour on a shared machine changes it
less than the wall time) and its longest run; then the total, the wall time and the longest runs of all.
The main runs write their JSON and figures to a temporary folder.  Compare two versions of the code by
their processor times measured the same day; the whole study takes several minutes.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
import os
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from vnav.study.runs import study_calls  # noqa: E402
from hybrid.sweep import default_jobs  # noqa: E402
from vnav.compiled import worker_setup  # noqa: E402


def timed(function, args) -> float:
    """Processor time (s) of ``function(*args)`` in this process."""
    warnings.simplefilter("ignore")
    start = time.process_time()
    function(*args)
    return time.process_time() - start


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--jobs", type=int, default=None, help="worker processes (default: one per processor)")
    parser.add_argument("--phase", action="append", default=None, metavar="NAME",
                        help="only this phase (repeatable; the names are those printed)")
    parser.add_argument("--top", type=int, default=10, help="longest runs listed (default 10)")
    args = parser.parse_args(argv)
    from tqdm import tqdm
    with tempfile.TemporaryDirectory() as out:
        phases = study_calls(Path(out))
        names = [name for name, _, _ in phases]
        unknown = set(args.phase or ()) - set(names)
        if unknown:
            parser.error(f"--phase: the phases are {', '.join(map(repr, names))}, got {', '.join(sorted(unknown))}")
        phases = [p for p in phases if args.phase is None or p[0] in args.phase]
        jobs = args.jobs or default_jobs()
        start = time.perf_counter()
        # the workers set up as the study's are (vnav.compiled.worker_setup: the compiled kernel of a point, or
        # the Python functions with VNAV_NUMBA=0), that setup in the wall time but not in the runs' times
        with ProcessPoolExecutor(max_workers=jobs, initializer=worker_setup, initargs=(os.getpid(),)) as pool:
            futures = [(name, function.__name__, call, pool.submit(timed, function, call))
                       for name, function, calls in phases for call in calls]
            rows = [(name, label, call, future.result())
                    for name, label, call, future in tqdm(futures, desc="runs", unit="run")]
        wall = time.perf_counter() - start
    print(f"{'phase':56s} {'runs':>5s} {'cpu [s]':>9s} {'longest [s]':>12s}")
    for name in dict.fromkeys(row[0] for row in rows):
        times = [row[3] for row in rows if row[0] == name]
        print(f"{name:56s} {len(times):5d} {sum(times):9.1f} {max(times):12.1f}")
    total = sum(row[3] for row in rows)
    print(f"{'all':56s} {len(rows):5d} {total:9.1f} {max(row[3] for row in rows):12.1f}")
    print(f"wall {wall:.1f} s with {jobs} workers (processor time / wall: {total / wall:.2f})")
    print("longest runs:")
    for name, label, call, seconds in sorted(rows, key=lambda row: -row[3])[:args.top]:
        shown = ", ".join(Path(a).stem if isinstance(a, (str, Path)) and "/" in str(a) else repr(a) for a in call)
        print(f"  {seconds:6.1f} s  {name}: {label}({shown[:90]})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
