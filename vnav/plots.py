"""Figures in the spirit of the paper's Figs 4-7, and an animation."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Circle, Polygon

from .metrics import _uniform, active_controller, is_switch

COLORS = {"vs": "#1f77b4", "oa": "#2ca02c", "ca": "#d62728", "blend": "#9467bd", "start": "0.5",
          "arrived": "k", "occlusion_stop": "k", "collided": "k"}


@dataclass(frozen=True)
class RunSamples:
    """What the figures draw of a run, on a uniform grid: small and picklable.

    A :class:`hybrid.Trace` holds the compiled model and does not cross process
    boundaries; these samples do, so a study's workers can hand them back
    instead of the parent simulating the runs again.
    """

    grid: np.ndarray       # t [s]
    states: np.ndarray     # x, y, theta, pan, l per grid point
    controls: np.ndarray   # v, omega, pan rate
    modes: list
    mus: np.ndarray        # (mu_occ, mu_coll), nan for the dynamical models
    switch_times: tuple    # instants where the control law changes

    @classmethod
    def of(cls, trace, dt: float = 0.05) -> "RunSamples":
        grid, states, controls, modes, mus = _uniform(trace, dt)
        return cls(grid, states, controls, list(modes), mus,
                   tuple(float(e.t) for e in trace.events if is_switch(e)))


def _samples(run, dt: float = 0.05) -> RunSamples:
    return run if isinstance(run, RunSamples) else RunSamples.of(run, dt)


def _mark_switches(ax, samples: RunSamples):
    for t in samples.switch_times:
        ax.axvline(t, color="0.55", lw=0.6, ls=":")


def _finish(fig, path):
    fig.tight_layout()
    if path:
        fig.savefig(path, dpi=130)
        plt.close(fig)
    return fig


def draw_world(ax, scenario, envelopes=True):
    """Obstacles (with ξ-, ξ0, ξ+), the landmark, the start and the goal."""
    env = scenario.envelopes
    for ob in scenario.obstacles:
        tall = ob.height >= float(np.min(scenario.landmark.points()[:, 2]))
        ax.add_patch(Circle((ob.x, ob.y), ob.radius, color="0.25" if tall else "0.6", zorder=3))
        ax.text(ob.x, ob.y, ob.name, color="w", ha="center", va="center", fontsize=7, zorder=4)
        if envelopes:
            for d, style in ((env.d_minus, ":"), (env.d_0, "--"), (env.d_plus, ":")):
                ax.add_patch(Circle((ob.x, ob.y), ob.radius + d, fill=False, ls=style, lw=0.7, color="0.4"))
    pts = scenario.landmark.points()
    ax.plot(pts[:2, 0], pts[:2, 1], color="orange", lw=4, solid_capstyle="butt", zorder=4, label="landmark")
    goal, phi = scenario.goal_camera_pose()
    ax.plot(*goal, marker="*", color="orange", ms=10, zorder=4, label="goal (camera)")
    x, y, theta, _ = scenario.start
    ax.plot(x, y, "ko", ms=4, zorder=4)


def draw_robot(ax, x, y, theta, pan, scenario, color="k"):
    r = scenario.geometry.body_radius
    ax.add_patch(Circle((x, y), r, fill=False, color=color, lw=0.8))
    px, py = x + scenario.geometry.Dx * math.cos(theta), y + scenario.geometry.Dx * math.sin(theta)
    half = math.atan(scenario.camera.y_max)
    reach = 0.6
    phi = theta + pan
    ax.add_patch(Polygon([(px, py), (px + reach * math.cos(phi - half), py + reach * math.sin(phi - half)),
                          (px + reach * math.cos(phi + half), py + reach * math.sin(phi + half))],
                         closed=True, alpha=0.25, color=color))


def plot_trajectory(ax, scenario, run, title=None):
    """The path of M coloured by the controller in force (``run``: a trace or :class:`RunSamples`)."""
    samples = _samples(run)
    grid, states, modes, mus = samples.grid, samples.states, samples.modes, samples.mus
    draw_world(ax, scenario)
    active = [active_controller(m, *mu) for m, mu in zip(modes, mus)]
    for k in range(len(grid) - 1):
        ax.plot(states[k:k + 2, 0], states[k:k + 2, 1], color=COLORS.get(active[k], "k"), lw=1.6)
    for label in ("vs", "oa", "ca", "blend"):
        if label in active:
            ax.plot([], [], color=COLORS[label], lw=2, label=label)
    step = max(1, len(grid) // 6)
    for k in range(0, len(grid), step):
        draw_robot(ax, *states[k, :4], scenario, color="0.3")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(fontsize=7, loc="best")
    ax.set_title(title or f"{scenario.name}: trajectory")
    ax.grid(alpha=0.3)


def figure_run(scenario, run, strategy, path=None):
    """Trajectory, risks / active controller, v, and ω, ϖ (deg/s) of one run (a trace or :class:`RunSamples`)."""
    samples = _samples(run)
    grid, controls, modes, mus = samples.grid, samples.controls, samples.modes, samples.mus
    fig = plt.figure(figsize=(11, 7.5))
    ax_traj = fig.add_subplot(2, 2, 1)
    plot_trajectory(ax_traj, scenario, samples, f"{scenario.name} — {strategy}")
    ax_mu = fig.add_subplot(2, 2, 2)
    if strategy == "convex":
        ax_mu.plot(grid, mus[:, 0], label="μ_occ")
        ax_mu.plot(grid, mus[:, 1], label="μ_coll")
        ax_mu.set_ylabel("risk weights")
        ax_mu.set_ylim(-0.05, 1.05)
    else:
        names = ["vs", "oa", "ca"]
        level = [names.index(m) if m in names else np.nan for m in modes]
        ax_mu.step(grid, level, where="post", color="k")
        ax_mu.set_yticks(range(3), names)
        ax_mu.set_ylabel("active controller")
    ax_mu.legend(fontsize=7) if strategy == "convex" else None
    ax_v = fig.add_subplot(2, 2, 3)
    ax_v.plot(grid, controls[:, 0], color="k")
    ax_v.set_ylabel("v [m/s]")
    ax_w = fig.add_subplot(2, 2, 4)
    ax_w.plot(grid, np.degrees(controls[:, 1]), label="ω")
    ax_w.plot(grid, np.degrees(controls[:, 2]), label="ϖ (pan)")
    ax_w.set_ylabel("[deg/s]")
    ax_w.legend(fontsize=7)
    for ax in (ax_mu, ax_v, ax_w):
        _mark_switches(ax, samples)
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
    return _finish(fig, path)


def figure_compare(scenario, runs, path=None):
    """Both strategies on one scenario: trajectories side by side, and v.

    ``runs`` maps a strategy to its trace or :class:`RunSamples`.
    """
    fig, axes = plt.subplots(2, len(runs), figsize=(5.5 * len(runs), 8), squeeze=False)
    for col, (strategy, run) in enumerate(runs.items()):
        samples = _samples(run)
        plot_trajectory(axes[0, col], scenario, samples, f"{scenario.name} — {strategy}")
        grid, controls, mus = samples.grid, samples.controls, samples.mus
        ax = axes[1, col]
        ax.plot(grid, controls[:, 0], color="k", label="v [m/s]")
        ax.plot(grid, controls[:, 1], color="tab:blue", lw=0.8, label="ω [rad/s]")
        ax.plot(grid, controls[:, 2], color="tab:green", lw=0.8, label="ϖ [rad/s]")
        if strategy == "convex":
            ax.plot(grid, mus[:, 0], color="tab:orange", ls="--", lw=0.8, label="μ_occ")
            ax.plot(grid, mus[:, 1], color="tab:red", ls="--", lw=0.8, label="μ_coll")
        _mark_switches(ax, samples)
        ax.set_xlabel("t [s]")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    return _finish(fig, path)


def animate(scenario, trace, path, fps=15, speedup=4.0):
    """A GIF of the run: the robot, its camera cone and its path."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    dt = speedup / fps
    grid, states, controls, modes, mus = _uniform(trace, dt)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    draw_world(ax, scenario)
    xs, ys = states[:, 0], states[:, 1]
    pad = 0.8
    ax.set_xlim(min(xs.min(), scenario.landmark.x) - pad, max(xs.max(), scenario.landmark.x) + pad)
    ax.set_ylim(min(ys.min(), min((o.y - o.radius for o in scenario.obstacles), default=0)) - pad,
                max(ys.max(), max((o.y + o.radius for o in scenario.obstacles), default=0)) + pad)
    ax.set_aspect("equal")
    line, = ax.plot([], [], color="tab:blue")
    patches = []
    title = ax.set_title("")

    def update(k):
        for p in patches:
            p.remove()
        patches.clear()
        line.set_data(xs[: k + 1], ys[: k + 1])
        before = set(ax.patches)
        draw_robot(ax, *states[k, :4], scenario, color=COLORS.get(active_controller(modes[k], *mus[k]), "k"))
        patches.extend(p for p in ax.patches if p not in before)
        title.set_text(f"{scenario.name}  t = {grid[k]:5.1f} s  [{active_controller(modes[k], *mus[k])}]")
        return [line, title, *patches]

    anim = FuncAnimation(fig, update, frames=len(grid), blit=False)
    anim.save(path, writer=PillowWriter(fps=fps))
    plt.close(fig)
    return Path(path)
