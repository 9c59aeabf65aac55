"""The framework's own work in a compiled flow program: vnav's convex flow with its Python functions stubbed.

Run:  python benchmarks/bench_programs.py [--repeat 7]

``hybrid.compiled.Program`` turns a mode's flow into one generated function; in vnav's convex model it reads
the Python functions of the robot (``qdot_vs``, ``qdot_oa``, ``qdot_ca``, ``d_occ_px``, ``d_coll``) and
blends their values by the weights of eq (17)-(19). Here those functions return fixed values, so the time
printed is the program's alone: its loads, its branches, the weights and the blends. Two cases: both weights
strictly between 0 and 1 (every controller read and blended), and both at 0 (visual servoing alone). The
best of ``--repeat`` rounds is printed, in µs per call; compare two checkouts by running the script in each.
"""

from __future__ import annotations

import argparse
import sys
import timeit
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from vnav.runner import MODELS, load  # noqa: E402

#: (label, d_coll [m], d_occ [px]): both weights blended (d- < d_coll < d0, D- < d_occ < D0), none
CASES = (("both weights blended", 0.4, 120.0), ("visual servoing alone", 0.9, 300.0))
PARAMS = {"hold": 0.0, "D_0": 150.0, "D_minus": 100.0, "D_plus": 200.0, "d_0": 0.5, "d_minus": 0.3,
          "d_plus": 0.7, "leave_ramp_s": 2.0}


def stubbed(program, d_coll: float, d_occ: float):
    """``program``'s function run again with its Python functions returning fixed values."""
    qdot = np.array([0.1, 0.2, 0.3])
    glb = dict(program.function.__globals__)
    for name in glb:
        if name.startswith("_C_"):
            glb[name] = (lambda point, value=(qdot if "qdot" in name else d_coll if "coll" in name else d_occ):
                         value)
    exec(compile(program.tree, "<model program>", "exec"), glb)  # noqa: S102 - the program's own checked tree
    return glb["_program"]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    program = load(MODELS / "vnav_convex.yaml").program(("flow", "navigate"), "navigate", None)
    discrete = {"AVOID": False, "D1": 0.0, "LEAVE": False, "LEAVE_OCC": False, "OCCLU": False, "d1": 0.0,
                "t_leave": 0.0, "u": np.zeros(3)}
    x, number = [0.0, 0.0, 0.1, 0.0, 0.0], 100_000
    print("vnav_convex flow program, its Python functions stubbed: µs per call (best of "
          f"{args.repeat} rounds of {number:,})")
    for label, d_coll, d_occ in CASES:
        function = stubbed(program, d_coll, d_occ)
        best = min(timeit.repeat(lambda: function(1.0, x, PARAMS, discrete, None, lambda: None), number=number,
                                 repeat=args.repeat))
        print(f"  {label:24s} {best / number * 1e6:6.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
