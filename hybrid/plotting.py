"""Plots of a trace: states over time, mode bands, events."""

from __future__ import annotations

import matplotlib.pyplot as plt

from .outputs import atomic_path


def tight(fig) -> None:
    """Lay ``fig`` out once (``tight_layout``) and drop the layout engine it leaves behind: with one set,
    matplotlib (3.6 and later) draws the whole figure once more in ``savefig`` to lay it out again, to the
    same pixels (about a tenth of a figure's time)."""
    fig.tight_layout()
    fig.set_layout_engine(None)


def mode_colors(names):
    cmap = plt.get_cmap("tab10")
    return {name: cmap(i % 10) for i, name in enumerate(names)}


def shade_modes(ax, trace, colors=None, alpha=0.12):
    """Shade the time axis of ``ax`` by the mode in force; mark switches."""
    colors = colors or mode_colors(trace.automaton.modes)
    seen = set()
    for mode, t0, t1 in trace.timeline():
        label = mode if mode not in seen else None
        seen.add(mode)
        ax.axvspan(t0, t1, color=colors[mode], alpha=alpha, lw=0, label=label)
    for event in trace.switches():
        ax.axvline(event.t, color="0.3", lw=0.6, ls=":")


def plot_trace(trace, path=None, states=None, ax=None):
    """States against time, the mode in force shaded, events as dotted lines."""
    names = list(states or trace.state_names)
    if ax is None:
        fig, axes = plt.subplots(len(names), 1, sharex=True, figsize=(7, 1.8 + 1.6 * len(names)), squeeze=False)
        axes = axes[:, 0]
    else:
        fig, axes = ax.figure, [ax] * len(names)
    for axis, name in zip(axes, names):
        shade_modes(axis, trace)
        axis.plot(trace.t, trace.state(name), lw=1.2, color="k")
        axis.set_ylabel(name)
    for event in trace.events:
        if event.source == event.target:
            for axis in axes:
                axis.axvline(event.t, color="0.6", lw=0.4, ls=":")
    axes[0].legend(loc="upper right", fontsize=7, ncol=4)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title(f"{trace.automaton.name} ({trace.status}, {len(trace.events)} events)")
    tight(fig)
    if path is not None:
        with atomic_path(path) as temporary:
            fig.savefig(temporary, dpi=150)
        plt.close(fig)
    return fig
