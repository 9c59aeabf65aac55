"""What makes a held run of a rooms study stop on Remark 1: the last sample of the hold before the stop, the
command it held, and whether a shorter hold gets the same room through.

Run:  python scripts/held_stops.py OUT [--control 100ms] [--strategy convex] [--rooms 40] [--holds 0.05 0.02]
          [--jobs 2] [--set NAME=VALUE]...

``OUT`` is the ``--out`` folder of ``vnav study --rooms N`` (its ``rooms/``, ``rooms.json`` and
``runs_<control>.csv``).  Each of the first ``--rooms`` held runs of ``--strategy`` that ended on a Remark-1
stop runs again with the study's parameters (``rooms.json``'s ``params``, then ``--set``), and the script
prints, per stop:

- ``t_stop`` and how long after the hold's last sample it came (at most one period, as the sample is the last);
- ``d_occ`` at that sample (px): how far the features then were from the danger they were lost to;
- the held command ``u = (v, ω, ϖ)`` and the rate of the camera's heading it gives, ``ω + ϖ`` (eq 1: the
  camera turns with the base and the pan);
- ``ϖ`` of the law at the stop: what the pan would have done had the control been sampled there;
- how the same room ends under each of ``--holds`` (``arrived``, ``occlusion_stop``, ...).

Then the medians and, per shorter hold, the endings counted.  docs/theory.md ("Under the hold, image-side
stops") quotes what it printed.
"""

from __future__ import annotations

import argparse
import collections
import csv
import json
import statistics
import sys
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from method_variants import ending  # noqa: E402
from vnav.cli import assignment, check_parameters  # noqa: E402


def last_sample(path: str, strategy: str, hold: float, params: dict) -> dict:
    """The held run of ``strategy`` on the room at ``path`` again, and at its Remark-1 stop: when it came
    (``t_stop``), the hold's last sample before it (``t_sample``), ``d_occ`` there (px), the command held from
    it (``u``) and the law's own command at the stop (``law``); ``{"ending": ...}`` alone when the run did not
    stop on Remark 1."""
    warnings.simplefilter("ignore")
    from vnav.runner import run
    _, trace = run(path, strategy, hold=hold, params=params)
    if trace.final_mode != "occlusion_stop":
        return {"ending": trace.final_mode if trace.automaton.modes[trace.final_mode].terminal else trace.status}
    t_stop = trace.final_t
    sample = [e for e in trace.events if e.name.startswith("sample") and e.t < t_stop][-1]
    d_occ = float(trace.evaluate("d_occ_px", [sample.t])[0])
    stop = trace.events[-1]   # into occlusion_stop: the law of the mode it left, at the state of the stop
    x = [stop.state_before[name] for name in trace.automaton.states]
    law = [float(c) for c in trace.namespace(stop.source, stop.t, x, stop.discrete_before)["qdot"]]
    return {"ending": "occlusion_stop", "t_stop": t_stop, "t_sample": sample.t, "d_occ_px": d_occ,
            "u": [float(c) for c in sample.discrete_after["u"]], "law": law}


def held_rows(out: Path, control: str, strategy: str, rooms: int) -> list[dict]:
    """The first ``rooms`` rows of ``out/runs_<control>.csv`` for ``strategy`` that ended on a Remark-1 stop."""
    table = out / f"runs_{control}.csv"
    if not table.is_file():
        raise SystemExit(f"{table}: no such table; give the --out folder of `vnav study --rooms N` and a control "
                         f"it ran (--control)")
    with table.open(newline="", encoding="utf-8") as f:
        rows = [r for r in csv.DictReader(f) if r["strategy"] == strategy and r["status"] == "occlusion_unavoidable"]
    return sorted(rows, key=lambda r: r["scenario"])[:rooms]


def study_params(out: Path, given) -> dict:
    """The study's parameters (``rooms.json``), then each ``(name, value)`` of ``given`` (``--set``)."""
    meta = out / "rooms.json"
    params = dict(json.loads(meta.read_text(encoding="utf-8")).get("params", {})) if meta.is_file() else {}
    params.update(given)
    return params


def report(stops: list[dict], shorter: dict) -> list[str]:
    """The lines printed after the table: the medians over ``stops`` and the endings under each shorter hold
    (``{hold: [ending, ...]}``)."""
    stopped = [s for s in stops if s["ending"] == "occlusion_stop"]
    if not stopped:
        return ["no run stopped on Remark 1 again"]
    med = statistics.median
    lines = [f"{len(stopped)} stops: after the last sample {med(s['t_stop'] - s['t_sample'] for s in stopped):.3f} s "
             f"(median), d_occ there {med(s['d_occ_px'] for s in stopped):.1f} px, held |ω + ϖ| "
             f"{med(abs(s['u'][1] + s['u'][2]) for s in stopped):.2f} rad/s, held |ϖ| "
             f"{med(abs(s['u'][2]) for s in stopped):.2f} rad/s, the law's |ϖ| at the stop "
             f"{med(abs(s['law'][2]) for s in stopped):.2f} rad/s"]
    for hold, ends in shorter.items():
        counted = ", ".join(f"{end} {n}" for end, n in sorted(collections.Counter(ends).items()))
        lines.append(f"the same {len(ends)} rooms under a {hold:g} s hold: {counted}")
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", help="the --out folder of a rooms study")
    parser.add_argument("--control", default="100ms", help="the held control of the study (default 100ms)")
    parser.add_argument("--strategy", choices=("convex", "dynamical"), default="convex")
    parser.add_argument("--rooms", type=int, default=40, help="how many of its stops (default 40)")
    parser.add_argument("--holds", type=float, nargs="*", default=[0.05, 0.02],
                        help="shorter hold periods to run the same rooms under, s (default 0.05 0.02)")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", type=assignment,
                        help="a model parameter for every run (repeatable)")
    args = parser.parse_args(argv)
    check_parameters(parser, dict(args.set), [args.strategy])
    out = Path(args.out)
    rows = held_rows(out, args.control, args.strategy, args.rooms)
    if not rows:
        print(f"no held run of {args.strategy} stopped on Remark 1 in {out / f'runs_{args.control}.csv'}")
        return 0
    params = study_params(out, args.set)
    paths = [str(out / "rooms" / f"{r['scenario']}.yaml") for r in rows]
    holds = [float(r["hold_s"]) for r in rows]
    with ProcessPoolExecutor(args.jobs) as pool:
        stops = list(pool.map(last_sample, paths, [args.strategy] * len(paths), holds, [params] * len(paths)))
        shorter = {h: list(pool.map(ending, paths, [args.strategy] * len(paths), [None] * len(paths),
                                    [h] * len(paths), [params] * len(paths))) for h in args.holds}
    print(f"{len(rows)} held Remark-1 stops of {args.strategy} in {out.name} ({args.control}), parameters {params}")
    print(f"{'room':12s} {'t_stop':>8s} {'after':>6s} {'d_occ':>7s}   held (v, ω, ϖ)       ω+ϖ   law ϖ  "
          + "  ".join(f"{h:g} s" for h in args.holds))
    for k, (row, stop) in enumerate(zip(rows, stops)):
        later = "  ".join(shorter[h][k] for h in args.holds)
        if stop["ending"] != "occlusion_stop":
            print(f"{row['scenario']:12s} ended {stop['ending']} this time  {later}")
            continue
        v, w, p = stop["u"]
        print(f"{row['scenario']:12s} {stop['t_stop']:8.3f} {stop['t_stop'] - stop['t_sample']:6.3f} "
              f"{stop['d_occ_px']:7.1f}   ({v:5.2f}, {w:5.2f}, {p:5.2f})  {w + p:5.2f}  {stop['law'][2]:6.2f}  {later}")
    print("\n".join(report(stops, shorter)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
