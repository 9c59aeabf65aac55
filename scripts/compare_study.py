"""Compare two outputs of `vnav reproduce --out DIR`: same switches, instants and metrics within tolerance.

Run:  python scripts/compare_study.py BASELINE_DIR NEW_DIR [--t-tol 1e-4] [--rel-tol 1e-3] [--abs-tol 1e-9]
                                      [--skip KEY,...]

Every JSON file of the baseline folder is read with its namesake in the new one and compared value by value:
strings and truth values equal, lists of the same length, times (keys ``t``, ``t_final_s`` and the event and
switch instants) within ``--t-tol`` seconds, other numbers within ``--rel-tol`` relative or ``--abs-tol``
absolute (a numerical zero such as a control jump of 1e-15 against 3e-15).  Wall times and messages (which
quote instants to every digit) are left out, and the keys given to ``--skip`` (a model's bookkeeping that a
change restates without changing the motion, such as ``kappa,t_s`` when a switch sets them again).  Prints the largest differences found and exits 1 when any
value is out of tolerance.  A change that should change nothing but speed must pass it.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

SKIPPED = {"wall_s", "message", "elapsed_s", "wall_time_s"}
TIMES = {"t", "t_final_s", "t0", "t1"}


def compare(a, b, path, report, tol, skipped=SKIPPED):
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b)):
            if key in skipped:
                continue
            if key not in a or key not in b:
                report.append((math.inf, f"{path}/{key}", "present in one only"))
                continue
            compare(a[key], b[key], f"{path}/{key}", report, tol, skipped)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            report.append((math.inf, path, f"lengths {len(a)} and {len(b)}"))
            return
        for i, (x, y) in enumerate(zip(a, b)):
            compare(x, y, f"{path}[{i}]", report, tol, skipped)
    elif isinstance(a, bool) or isinstance(b, bool) or isinstance(a, str) or a is None or b is None:
        if a != b:
            report.append((math.inf, path, f"{a!r} against {b!r}"))
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)):
        if a == b or (math.isnan(a) and math.isnan(b)):
            return
        key = path.rsplit("/", 1)[-1].split("[")[0]
        diff = abs(a - b)
        if key in TIMES:
            excess = diff / tol["t"]
            report.append((excess, path, f"{a!r} against {b!r}: {diff:.3g} s"))
        else:
            allowed = tol["rel"] * max(abs(a), abs(b)) + tol["abs"]
            report.append((diff / allowed, path, f"{a!r} against {b!r}: {diff / max(abs(a), abs(b)):.3g} relative"))
    else:
        report.append((math.inf, path, f"{a!r} against {b!r}"))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("baseline", type=Path)
    parser.add_argument("new", type=Path)
    parser.add_argument("--t-tol", type=float, default=1e-4)
    parser.add_argument("--rel-tol", type=float, default=1e-3)
    parser.add_argument("--abs-tol", type=float, default=1e-9)
    parser.add_argument("--show", type=int, default=12, help="largest differences listed (default 12)")
    parser.add_argument("--skip", default="", help="keys left out, comma-separated (default none)")
    args = parser.parse_args(argv)
    skipped = SKIPPED | {k for k in args.skip.split(",") if k}
    tol = {"t": args.t_tol, "rel": args.rel_tol, "abs": args.abs_tol}
    report, files = [], 0
    for old in sorted(args.baseline.glob("*.json")):
        new = args.new / old.name
        if not new.exists():
            report.append((math.inf, old.name, "missing in the new output"))
            continue
        files += 1
        a, b = json.loads(old.read_text()), json.loads(new.read_text())
        if old.name.endswith("_events.json"):   # the solver's samples are compared by the metrics drawn from them
            a.pop("samples", None), b.pop("samples", None)
        compare(a, b, old.name, report, tol, skipped)
    report.sort(key=lambda r: -r[0])
    bad = [r for r in report if r[0] > 1]
    print(f"{files} files compared, {len(report)} values differ, {len(bad)} out of tolerance "
          f"(times {args.t_tol:g} s, others {args.rel_tol:g} relative or {args.abs_tol:g})")
    for excess, where, what in report[:args.show]:
        print(f"  {'OUT ' if excess > 1 else ''}{where}: {what} ({excess:.3g} of the tolerance)")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
