"""The figures of docs/framework.md "Smooth switching": the two-link arm's mode graph, and its joint rates
through the switches with tasks (hybrid.tasks) against the same switches made plainly.

Run:  python scripts/figure_tasks.py [--out docs/figures]

Writes ``graph_arm.svg`` and ``arm_switch.png`` and prints the largest jump of the joint rates at the
switches of each run (the numbers the section quotes).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hybrid import load_model, simulate  # noqa: E402
from hybrid.graph import render  # noqa: E402

RUNS = {"with tasks (smooth)": "arm_two_tasks", "plain switching": "arm_two_tasks_plain"}
T_END = 60.0


def rates(model, trace, grid):
    """q̇ at the instants ``grid``: each instant in the mode of the segment that holds it."""
    modes, _, (values,) = trace.sample(["qdot"], grid)
    return np.array([np.asarray(v, dtype=float) for v in values])


def jumps(model, trace) -> list[float]:
    """|q̇(t_s+) - q̇(t_s-)| at each switch into to_a or to_b."""
    out = []
    for e in trace.events:
        if e.target not in ("to_a", "to_b"):
            continue
        after = model.namespace(e.target, e.t, np.array([e.state_after[s] for s in model.states]), e.discrete_after,
                                model.params)["qdot"]
        before = model.namespace(e.source, e.t, np.array([e.state_before[s] for s in model.states]),
                                 e.discrete_before, model.params)["qdot"]
        out.append(float(np.max(np.abs(np.asarray(after, dtype=float) - np.asarray(before, dtype=float)))))
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "figures")
    args = parser.parse_args(argv)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    args.out.mkdir(parents=True, exist_ok=True)
    render(load_model("arm_two_tasks"), args.out / "graph_arm.svg", "svg")
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), sharey=True)
    for ax, (label, name) in zip(axes, RUNS.items()):
        model = load_model(name)
        trace = simulate(model, T_END)
        grid = np.linspace(0.0, trace.final_t, 2000)
        q = rates(model, trace, grid)
        ax.plot(grid, q[:, 0], label="q1'")
        ax.plot(grid, q[:, 1], label="q2'")
        for e in trace.events:
            if e.target in ("to_a", "to_b") and e.t > 0:
                ax.axvline(e.t, color="0.6", lw=0.8, ls="--")
        found = jumps(model, trace)
        ax.set_title(f"{label}: largest jump {max(found):.2g} rad/s")
        ax.set_xlabel("t [s]")
        print(f"{name}: jumps of q' at the switches (rad/s): " + ", ".join(f"{j:.3g}" for j in found))
    axes[0].set_ylabel("joint rate [rad/s]")
    axes[0].legend(loc="best")
    fig.tight_layout()
    fig.savefig(args.out / "arm_switch.png", dpi=110)
    print(f"wrote {args.out / 'graph_arm.svg'} and {args.out / 'arm_switch.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
