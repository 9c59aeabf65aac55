"""Instructions a vnav run executes, counted by valgrind, on two code trees: an A/B that the machine's load does not move.

Run:  python benchmarks/bench_instructions.py OLD_TREE NEW_TREE [--run test1:convex:sonar ...] [--ends 3 9] [--jobs 2]
      python benchmarks/bench_instructions.py OLD_TREE NEW_TREE --run thermostat:engine:RK45 thermostat:hand:RK45 --ends 1 2
      ... --update docs/performance.md --section NAME   # the table written between that section's markers

Each tree is a checkout of this repository (``git worktree add /tmp/old REV`` gives one of an older commit).
Each run (scenario:strategy:variant, the variants of ``vnav.study.runs.VARIANTS`` and ``stiff``, continuous
control at ``vnav.study.design.STIFF_GAINS``) is simulated under ``valgrind --tool=callgrind`` up to two end
times, in a fresh interpreter with the tree first on ``sys.path``; the difference of the two counts is what
the simulation between them executed, without the interpreter's start, the imports and the model's loading.
Wall and processor times on this shared machine moved by a third from one run of the same code to the next
(docs/performance.md). Two runs of the same code gave the same count to the instruction; setting PYTHONHASHSEED
(now always 0) moved it by 0.7 %. Each process runs in an empty folder of its own: run from the shared /tmp,
whose listing the import system reads again whenever it changed, the same code counted 1-6 % apart from one
invocation to the next (a change measured 0.947 of the old count in one and 1.082 in the next); from its
own folder, 0.003 % apart.
Under valgrind a run is about 50 times slower: keep the end times short. ``VNAV_NUMBA=1`` in the environment is
handed on, so that the runs take the compiled kernel of a point, as a study's workers do (a tree without it
ignores it).

``thermostat:engine:METHOD`` and ``thermostat:hand:METHOD`` are the calibrator of ``bench_speed.py`` (200
switches of its thermostat by ``hybrid.simulate`` and by its hand-written solve_ivp loop, at its tolerances
for METHOD): for them the two end values are numbers of whole runs, and with both in ``--run`` the table adds
the engine's count over the hand loop's for each tree, the calibrator's ratio without the machine's noise.
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from markers import commit_of, write_between  # noqa: E402

#: what one run does: the run of vnav.study.runs' main runs, ended at argv's end time
RUN = """
import dataclasses, sys, warnings
warnings.simplefilter("ignore")
from vnav.runner import run
from vnav.scenario import load_scenario
from vnav.study.runs import VARIANTS, MODELS
from vnav.study.design import STIFF_GAINS
name, strategy, variant, t_end = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4])
how = VARIANTS["continuous" if variant == "stiff" else variant]
scenario = load_scenario(MODELS / "scenarios" / f"{name}.yaml")
if how["sonar_noise"] is not None:
    scenario = dataclasses.replace(scenario, sensing="sonar", sonar_noise=how["sonar_noise"])
run(scenario, strategy, hold=how["hold"], params=STIFF_GAINS if variant == "stiff" else None, t_end=t_end)
"""


#: ``thermostat:engine:METHOD`` or ``thermostat:hand:METHOD`` run ``argv[3]`` times (bench_speed.py's calibrator)
THERMOSTAT = """
import sys
sys.path.insert(0, sys.argv[4])
import bench_speed as b
from hybrid import load_model, simulate
_, side, method, runs = sys.argv[:4]
rtol, atol = b.TOLERANCES[method]
model = load_model("thermostat2.yaml", text=b.THERMOSTAT)
for _ in range(int(float(runs))):
    simulate(model, b.T_END, method=method, rtol=rtol, atol=atol) if side == "engine" else b.hand_loop(method, rtol, atol)
"""


def instructions(tree: Path, spec: str, t_end: float, collect: bool = True) -> int:
    """Instructions executed by ``spec`` (scenario:strategy:variant) run to ``t_end`` with ``tree`` first on the path
    (a thermostat's spec: ``t_end`` runs)."""
    # the same inputs in every process: a fixed environment, the same hash seed (the same order of every set),
    # one BLAS thread, and addresses not randomized
    env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "HOME": os.environ.get("HOME", "/tmp"),
           "PYTHONPATH": str(tree), "PYTHONHASHSEED": "0", "PYTHONDONTWRITEBYTECODE": "1",
           "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    if "VNAV_NUMBA" in os.environ:   # VNAV_NUMBA=1: the runs by the compiled kernel of a point (vnav.compiled)
        env["VNAV_NUMBA"] = os.environ["VNAV_NUMBA"]
    fixed = ["setarch", platform.machine(), "-R"] if shutil.which("setarch") else []
    thermostat = spec.startswith("thermostat:")
    code, words, extra = ((THERMOSTAT, spec.split(":")[1:], [str(tree / "benchmarks")]) if thermostat
                          else (RUN, spec.split(":"), []))
    if not collect:   # the cyclic collector off: when its passes fall depends on every allocation before
        code = "import gc; gc.disable()\n" + code
    # run from an empty folder of its own: `python -c` puts its working folder first on sys.path, before
    # PYTHONPATH, so a checkout there would be imported, and the import system lists that folder again whenever
    # it changed (from the shared /tmp the same code counted 1-6 % apart between invocations; from its own
    # empty folder, 0.003 %)
    with tempfile.TemporaryDirectory() as folder:
        done = subprocess.run([*fixed, "valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null",
                               sys.executable, "-c", code, *words, repr(t_end), *extra], env=env,
                              capture_output=True, text=True, cwd=folder)
    found = re.search(r"Collected\s*:\s*(\d+)", done.stderr)
    if done.returncode or not found:
        raise SystemExit(f"{spec} on {tree} to t = {t_end:g} s failed:\n{done.stderr[-2000:]}")
    return int(found.group(1))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("old", type=Path, help="the tree of the code before (a checkout of this repository)")
    parser.add_argument("new", type=Path, help="the tree of the code after")
    parser.add_argument("--run", nargs="+", default=["test1:convex:sonar", "test1:dynamical:continuous"],
                        help="runs as scenario:strategy:variant (variants: continuous, hold, sonar, stiff), or "
                             "thermostat:engine:METHOD and thermostat:hand:METHOD (RK45, DOP853)")
    parser.add_argument("--ends", nargs=2, type=float, default=[3.0, 9.0], metavar=("T0", "T1"),
                        help="the two end times (s); the table counts what runs between them")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="valgrind processes at once")
    parser.add_argument("--no-gc", action="store_true",
                        help="run with Python's cyclic garbage collector off (one source of variation less: when "
                             "its passes fall depends on every allocation before)")
    parser.add_argument("--update", type=Path, default=None, metavar="FILE",
                        help="write the table into FILE between '<!-- bench_instructions:SECTION -->' and "
                             "'<!-- /bench_instructions:SECTION -->'")
    parser.add_argument("--section", default="latest", help="the section --update writes (default latest)")
    args = parser.parse_args(argv)
    args.old, args.new = args.old.resolve(), args.new.resolve()   # each process runs in a folder of its own
    if shutil.which("valgrind") is None:
        parser.error("valgrind is not installed (Debian: apt-get install valgrind); it counts the instructions")
    for tree in (args.old, args.new):
        if not (tree / "vnav" / "runner.py").is_file():
            parser.error(f"{tree} is no checkout of this repository (no vnav/runner.py there)")
    if not args.ends[0] < args.ends[1]:
        parser.error(f"--ends: the first end time must be the smaller, got {args.ends}")
    jobs = [(tree, spec, t) for spec in args.run for tree in (args.old, args.new) for t in args.ends]
    with ThreadPoolExecutor(args.jobs) as pool:
        counts = dict(zip(jobs, pool.map(lambda job: instructions(*job, collect=not args.no_gc), jobs)))
    lines = table(counts, args.run, args.old, args.new, *args.ends)
    print("\n".join(lines))
    if args.update is not None:
        words = [a for a in (argv if argv is not None else sys.argv[1:]) if not str(a).startswith("--update")
                 and a != str(args.update)]
        body = (f"Measured with `python benchmarks/bench_instructions.py {' '.join(map(str, words))}`, old = "
                f"{commit_of(args.old)}, new = {commit_of(args.new)}:\n\n```\n" + "\n".join(lines) + "\n```\n")
        write_between(args.update, "bench_instructions", args.section, body)
    return 0


def table(counts: dict, runs, old_tree: Path, new_tree: Path, t0: float, t1: float) -> list[str]:
    """The lines of the table: each run's count between the two ends in each tree, and for the thermostat the
    engine's count over the hand loop's."""
    lines = [f"instructions executed between t = {t0:g} and {t1:g} s of each run (the thermostat's: between "
             f"{t0:g} and {t1:g} whole runs; valgrind --tool=callgrind)",
             f"{'run':34s} {'old':>15s} {'new':>15s} {'new / old':>9s}"]
    for spec in runs:
        old, new = (counts[(tree, spec, t1)] - counts[(tree, spec, t0)] for tree in (old_tree, new_tree))
        lines.append(f"{spec:34s} {old:15,d} {new:15,d} {new / old:9.3f}")
    for method in sorted({spec.split(":")[2] for spec in runs if spec.startswith("thermostat:")}):
        engine, hand = f"thermostat:engine:{method}", f"thermostat:hand:{method}"
        if engine in runs and hand in runs:
            ratios = [(counts[(tree, engine, t1)] - counts[(tree, engine, t0)])
                      / (counts[(tree, hand, t1)] - counts[(tree, hand, t0)]) for tree in (old_tree, new_tree)]
            lines.append(f"{'engine / hand loop, ' + method:34s} {ratios[0]:15.3f} {ratios[1]:15.3f}")
    return lines


if __name__ == "__main__":
    sys.exit(main())
