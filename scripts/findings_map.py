"""Where in gain space each finding of section 4 holds: a map over the gains of collision avoidance.

For every setting of λ_ca, k (eq 10, 15, 32), v_r (eq 10) and β_ca (eq 11), the same for both strategies and
every test (continuous control), it runs test 1 and test 3 with both strategies and test 2 with convex
combination, and says of the setting:

- *ξ0*: dynamical sequencing is back on ξ0 sooner after its deepest point and on ξ0 longer than convex
  combination, in test 1 and in test 3 (the paper's account of its test 1; ``vnav.study.claims.xi0_comparison``);
- *reversals*: how many times convex combination reverses v in test 2 (the paper's test-2 manoeuvre);
- *fails*: the runs that do not succeed.

and draws one panel per (v_r, β_ca), a cell per (λ_ca, k): green where the ξ0 finding holds, the test-2
reversals written in the cell, a cross where a run fails.

    python scripts/findings_map.py --out docs/figures/findings_map.png --csv findings.csv
    python scripts/findings_map.py --from-csv findings.csv --out map.png     # redraw without running

(the defaults: λ_ca 0.6 1.2 2, k 0.2 0.3 0.4, v_r 0.12 0.18 0.25, β_ca 0.006 0.06; 270 runs, docs/theory.md
gives the time they take here).
"""

from __future__ import annotations

import argparse
import csv
import itertools
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

#: the gains the map spans by default (ours: λ_ca 0.6, k 0.4, v_r 0.25, β_ca 0.006)
AXES = {"lambda_ca": [0.6, 1.2, 2.0], "k_coll": [0.2, 0.3, 0.4], "v_r": [0.12, 0.18, 0.25],
        "beta_ca": [0.006, 0.06]}
OURS = {"lambda_ca": 0.6, "k_coll": 0.4, "v_r": 0.25, "beta_ca": 0.006}
#: the columns of a row that are numbers (a CSV gives strings back)
NUMBERS = ("lambda_ca", "k_coll", "v_r", "beta_ca", "hold_s", "t_final_s", "peak_delta_ca_m", "back_on_xi0_s",
           "time_on_xi0_s", "manoeuvres")


def run_rows(axes: dict, jobs=None, progress: bool = True) -> list[dict]:
    """The sweep rows of the map: test 1 and 3 with both strategies, test 2 with convex combination."""
    from vnav.study.sweep import sweep
    scenes = ROOT / "vnav" / "models" / "scenarios"
    both = sweep([scenes / "test1.yaml", scenes / "test3.yaml"], ["convex", "dynamical"], axes, jobs=jobs,
                 progress=progress, desc="tests 1 and 3")
    test2 = sweep([scenes / "test2.yaml"], ["convex"], axes, jobs=jobs, progress=progress, desc="test 2")
    return both + test2


def read_rows(path) -> list[dict]:
    """Rows of a CSV written by ``--csv`` (or by ``vnav sweep --csv``), numbers as numbers, blanks as None."""
    def value(key, text):
        if key == "success":
            return text == "True"
        if key in NUMBERS:
            return float(text) if text != "" else None
        return text
    with open(path, newline="") as handle:
        return [{k: value(k, v) for k, v in row.items()} for row in csv.DictReader(handle)]


def findings(rows: list[dict], axes=tuple(AXES)) -> dict:
    """``{setting: {"xi0": bool, "reversals": int | None, "fails": [...]}}``, a setting being the tuple of
    the values of ``axes`` in a row."""
    from vnav.study.claims import xi0_comparison
    by: dict = {}
    for row in rows:
        by.setdefault(tuple(row[a] for a in axes), {})[(row["scenario"], row["strategy"])] = row
    out = {}
    for key, runs in by.items():
        pairs = {s: (runs[(s, "convex")], runs[(s, "dynamical")]) for s in ("test1", "test3")
                 if (s, "convex") in runs and (s, "dynamical") in runs}
        compared = xi0_comparison(pairs)
        t2 = runs.get(("test2", "convex"))
        out[key] = {
            # the finding in both tests: each must have both strategies avoid
            "xi0": compared["xi0_holds"] and set(compared["avoided"]) == {"test1", "test3"},
            "reversals": None if t2 is None else int(t2["manoeuvres"]),
            "fails": [f"{s}/{st}: {r['status']}" for (s, st), r in runs.items() if not r["success"]],
        }
    return out


def draw(result: dict, axes: dict, path, ours: dict = OURS) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch
    lams, ks, vrs, betas = (axes[a] for a in ("lambda_ca", "k_coll", "v_r", "beta_ca"))
    fig, grid = plt.subplots(len(betas), len(vrs), figsize=(3.2 * len(vrs), 2.9 * len(betas)), squeeze=False,
                             sharex=True, sharey=True)
    for (i, beta), (j, vr) in itertools.product(enumerate(betas), enumerate(vrs)):
        ax = grid[i][j]
        for (a, lam), (b, k) in itertools.product(enumerate(lams), enumerate(ks)):
            cell = result.get((lam, k, vr, beta))
            if cell is None:
                continue
            ax.add_patch(plt.Rectangle((a - 0.5, b - 0.5), 1, 1, facecolor="#9bd69b" if cell["xi0"] else "#e4e4e4",
                                       edgecolor="white", lw=1.5))
            reversals = cell["reversals"]
            if reversals:
                ax.text(a, b + 0.12, f"{reversals} rev.", ha="center", va="center", fontsize=9, weight="bold",
                        color="#7a1f1f")
            if cell["fails"]:
                ax.plot(a, b - 0.2, marker="x", color="#b00000", markersize=9, mew=2)
            if (lam, k, vr, beta) == tuple(ours[x] for x in ("lambda_ca", "k_coll", "v_r", "beta_ca")):
                ax.add_patch(plt.Rectangle((a - 0.47, b - 0.47), 0.94, 0.94, fill=False, lw=2, color="black"))
        ax.set_xlim(-0.5, len(lams) - 0.5)
        ax.set_ylim(-0.5, len(ks) - 0.5)
        ax.set_xticks(range(len(lams)), [f"{x:g}" for x in lams])
        ax.set_yticks(range(len(ks)), [f"{x:g}" for x in ks])
        ax.set_title(f"v_r = {vr:g} m/s, β_ca = {beta:g}", fontsize=10)
        if i == len(betas) - 1:
            ax.set_xlabel("λ_ca")
        if j == 0:
            ax.set_ylabel("k")
    fig.legend(handles=[Patch(color="#9bd69b", label="ξ0: dynamical back sooner and on ξ0 longer (tests 1, 3)"),
                        Patch(color="#e4e4e4", label="ξ0 finding does not hold"),
                        plt.Line2D([], [], color="#7a1f1f", marker="$n$", ls="", label="convex reversals in test 2"),
                        plt.Line2D([], [], color="#b00000", marker="x", ls="", mew=2, label="a run fails"),
                        Patch(fill=False, edgecolor="black", lw=2, label="our gains")],
               loc="lower center", ncol=3, fontsize=8, frameon=False)
    fig.suptitle("The findings of section 4 over the gains of collision avoidance (continuous control)")
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def numbers(text: str) -> list[float]:
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected numbers separated by commas, got {text!r}") from None


def main(argv=None) -> int:
    from vnav.cli import JOBS_HELP, worker_count
    from hybrid.sweep import default_jobs
    from vnav.study.sweep import write_csv
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    for name, values in AXES.items():
        parser.add_argument(f"--{name.replace('_', '-')}", type=numbers, default=values,
                            help=f"values, comma-separated (default {','.join(f'{v:g}' for v in values)})")
    parser.add_argument("--out", required=True, help="the figure (.png, .svg, .pdf)")
    parser.add_argument("--csv", help="also write the runs' rows here")
    parser.add_argument("--from-csv", help="draw from rows written before instead of running")
    parser.add_argument("--jobs", type=worker_count, default=None, help=JOBS_HELP % default_jobs())
    parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args(argv)
    from hybrid.outputs import FIGURE_SUFFIXES, OutputError, check_output, write_or_rescue
    try:   # before the runs: a bad name must not cost them
        check_output("--out", args.out, suffixes=FIGURE_SUFFIXES)
        if args.csv:
            check_output("--csv", args.csv)
    except OutputError as exc:
        parser.error(str(exc))
    axes = {name: getattr(args, name) for name in AXES}
    rows = read_rows(args.from_csv) if args.from_csv else run_rows(axes, args.jobs, not args.quiet)
    if args.csv:
        write_or_rescue("--csv", args.csv, lambda path: write_csv(rows, path))
    result = findings(rows)
    for key, cell in result.items():
        print(", ".join(f"{a}={v:g}" for a, v in zip(AXES, key)), f"xi0={cell['xi0']}",
              f"test2_reversals={cell['reversals']}", f"fails={len(cell['fails'])}", flush=True)
    both = [key for key, cell in result.items() if cell["xi0"] and cell["reversals"] and not cell["fails"]]
    print(f"{sum(c['xi0'] for c in result.values())} of {len(result)} settings give the xi0 finding, "
          f"{sum(bool(c['reversals']) for c in result.values())} a test-2 reversal, {len(both)} both with no "
          f"run failing")
    # the axes the rows span (with --from-csv, those of the rows read)
    drawn = {a: sorted({key[i] for key in result}) for i, a in enumerate(AXES)}
    draw(result, drawn, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
