"""Figures in the spirit of the paper's Figs 4-7, and an animation."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Circle, Polygon

from hybrid.outputs import atomic_path
from hybrid.plotting import tight

from .metrics import XI0_ALPHA_RAD, XI0_TOLERANCE_M, _uniform, active_controller, is_switch

COLORS = {"vs": "#1f77b4", "oa": "#2ca02c", "ca": "#d62728", "blend": "#9467bd", "start": "0.5",
          "arrived": "k", "occlusion_stop": "k", "collided": "k"}


class EmptyWindow(ValueError):
    """A time window that holds no sample of the run (known only once the run is over)."""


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

    def within(self, window) -> "RunSamples":
        """The samples with ``window[0] <= t <= window[1]`` (all of them for ``None``), for time plots that
        show part of a run: the axes then scale to what is shown."""
        if window is None:
            return self
        t0, t1 = window
        keep = (self.grid >= t0) & (self.grid <= t1)
        if not keep.any():
            raise EmptyWindow(f"the time window {t0:g}-{t1:g} s holds no sample of the run "
                             f"({self.grid[0]:g}-{self.grid[-1]:g} s)")
        return replace(self, grid=self.grid[keep], states=self.states[keep], controls=self.controls[keep],
                       modes=[m for m, k in zip(self.modes, keep) if k], mus=self.mus[keep],
                       switch_times=tuple(t for t in self.switch_times if t0 <= t <= t1))


def _samples(run, dt: float = 0.05) -> RunSamples:
    return run if isinstance(run, RunSamples) else RunSamples.of(run, dt)


def check_window(window) -> tuple[float, float] | None:
    """``window`` as ``(t0, t1)`` with t0 < t1, or None; a ValueError that says what is wrong otherwise."""
    if window is None:
        return None
    try:
        t0, t1 = (float(v) for v in window)
    except (TypeError, ValueError):
        raise ValueError(f"a time window is two times T0 T1 (s), got {window!r}") from None
    if not (math.isfinite(t0) and math.isfinite(t1) and t0 < t1):
        raise ValueError(f"a time window needs T0 < T1 (s), got {t0:g} {t1:g}")
    return t0, t1


def _mark_switches(ax, samples: RunSamples):
    """A dotted line across the axes at each switch, all of them one collection (a line each, as axvline
    makes them, cost seconds to draw for a run with hundreds of switches, and the legend's search for its
    place went through every one)."""
    if len(samples.switch_times):
        ax.vlines(samples.switch_times, 0.0, 1.0, transform=ax.get_xaxis_transform(), colors="0.55", lw=0.6,
                  linestyles=":", zorder=2)


def _time_axis(ax, window):
    ax.set_xlabel("t [s]")
    ax.grid(alpha=0.3)
    if window is not None:
        ax.set_xlim(*window)


def _finish(fig, path):
    tight(fig)
    if path:
        with atomic_path(path) as temporary:
            fig.savefig(temporary, dpi=130)
        plt.close(fig)
    return fig


def draw_world(ax, scenario, envelopes=True):
    """Obstacles (with ξ-, ξ0, ξ+), the landmark, the start and the goal.

    The envelopes are drawn where the base's centre M is when ``d_coll`` (measured from the body,
    section 2.5.1) is d-, d0, d+: at obstacle radius + body radius + d, so that the path of M
    lies on the ξ0 circle while the robot follows ξ0.
    """
    env = scenario.envelopes
    body = scenario.geometry.body_radius
    for ob in scenario.obstacles:
        tall = ob.height >= float(np.min(scenario.landmark.points()[:, 2]))
        ax.add_patch(Circle((ob.x, ob.y), ob.radius, color="0.25" if tall else "0.6", zorder=3))
        ax.text(ob.x, ob.y, ob.name, color="w", ha="center", va="center", fontsize=7, zorder=4)
        if envelopes:
            for d, style in ((env.d_minus, ":"), (env.d_0, "--"), (env.d_plus, ":")):
                ax.add_patch(Circle((ob.x, ob.y), ob.radius + body + d, fill=False, ls=style, lw=0.7, color="0.4"))
    pts = scenario.landmark.points()
    ax.plot(pts[:2, 0], pts[:2, 1], color="orange", lw=4, solid_capstyle="butt", zorder=4, label="landmark")
    goal, phi = scenario.goal_camera_pose()
    ax.plot(*goal, marker="*", color="orange", ms=10, zorder=4, label="goal (camera)")
    x, y, theta, _ = scenario.start
    ax.plot(x, y, "ko", ms=4, zorder=4)


def draw_robot(ax, x, y, theta, pan, scenario, color="k"):
    r = scenario.geometry.body_radius
    ax.add_patch(Circle((x, y), r, fill=False, color=color, lw=0.8))
    # the base's heading θ as a tick to the body's edge (the camera's wedge below points along θ + ϑ)
    ax.plot([x, x + r * math.cos(theta)], [y, y + r * math.sin(theta)], color=color, lw=0.8)
    px, py = x + scenario.geometry.Dx * math.cos(theta), y + scenario.geometry.Dx * math.sin(theta)
    half = math.atan(scenario.camera.y_max)
    reach = 0.6
    phi = theta + pan
    ax.add_patch(Polygon([(px, py), (px + reach * math.cos(phi - half), py + reach * math.sin(phi - half)),
                          (px + reach * math.cos(phi + half), py + reach * math.sin(phi + half))],
                         closed=True, alpha=0.25, color=color))


def _path_by_controller(ax, samples: RunSamples, origin=(0.0, 0.0), lw=1.6) -> list:
    """The path of M (less ``origin``), each piece in the colour of the controller in force; the controllers."""
    active = [active_controller(m, *mu) for m, mu in zip(samples.modes, samples.mus)]
    xy = samples.states[:, :2] - np.asarray(origin, dtype=float)
    # one line per stretch (a line per sample made a 140 s run 2800 lines: seconds to draw, a megabyte of SVG)
    for start, stop, controller in _stretches(active):
        ax.plot(xy[start:stop + 1, 0], xy[start:stop + 1, 1], color=COLORS.get(controller, "k"), lw=lw)
    return active


def _stretches(active: list) -> list[tuple[int, int, str]]:
    """``(start, stop, controller)`` for each stretch of samples under one controller; ``stop`` is the first
    sample of the next stretch (or the last sample), so that drawn pieces join."""
    changes = [k for k in range(1, len(active)) if active[k] != active[k - 1]]
    return [(start, stop, active[start]) for start, stop in zip([0] + changes, changes + [len(active) - 1])
            if stop > start]


def plot_trajectory(ax, scenario, run, title=None):
    """The path of M coloured by the controller in force (``run``: a trace or :class:`RunSamples`)."""
    samples = _samples(run)
    grid, states = samples.grid, samples.states
    draw_world(ax, scenario)
    active = _path_by_controller(ax, samples)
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


def figure_run(scenario, run, strategy, path=None, time_window=None):
    """Trajectory, risks / active controller, v, and ω, ϖ (rad/s, as the comparison figure and the metrics) of one run (a trace or :class:`RunSamples`).

    ``time_window``: ``(t0, t1)`` in s, the part of the run the time plots show (the trajectory is always
    the whole run); the whole run when omitted."""
    window = check_window(time_window)
    whole = _samples(run)
    samples = whole.within(window)
    grid, controls, modes, mus = samples.grid, samples.controls, samples.modes, samples.mus
    fig = plt.figure(figsize=(11, 7.5))
    ax_traj = fig.add_subplot(2, 2, 1)
    plot_trajectory(ax_traj, scenario, whole, f"{scenario.name} — {strategy}")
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
    ax_w.plot(grid, controls[:, 1], label="ω")
    ax_w.plot(grid, controls[:, 2], label="ϖ (pan)")
    ax_w.set_ylabel("[rad/s]")
    ax_w.legend(fontsize=7)
    for ax in (ax_mu, ax_v, ax_w):
        _mark_switches(ax, samples)
        _time_axis(ax, window)
        _say_if_instant(ax, whole)
    return _finish(fig, path)


def _say_if_instant(ax, samples) -> None:
    """A run that ended where it began (a stop at t = 0) has no time to plot: say so on the axes instead of
    leaving them empty from -0.04 to 0.04 s."""
    t0, t1 = float(samples.grid[0]), float(samples.grid[-1])
    if t1 > t0:
        return
    ax.set_xlim(t0 - 1.0, t0 + 1.0)
    ax.text(0.5, 0.5, f"the run ended at t = {t1:g} s\n(final mode: {samples.modes[-1]})", transform=ax.transAxes,
            ha="center", va="center", fontsize=9, color="0.3")


def figure_compare(scenario, runs, path=None, note: str = "", time_window=None):
    """Both strategies on one scenario: trajectories side by side, and below each its controls (with μ_occ,
    μ_coll for convex combination) on time axes of one span and one scale of values.

    ``runs`` maps a strategy to its trace or :class:`RunSamples`; ``note`` is added to each title
    (the gains, when they are not the models' own); ``time_window`` as for :func:`figure_run`.
    """
    window = check_window(time_window)
    fig, axes = plt.subplots(2, len(runs), figsize=(5.5 * len(runs), 8), squeeze=False)
    for col, (strategy, run) in enumerate(runs.items()):
        whole = _samples(run)
        samples = whole.within(window)
        title = f"{scenario.name} — {strategy}" + (f"\n({note})" if note else "")
        plot_trajectory(axes[0, col], scenario, whole, title)
        grid, controls, mus = samples.grid, samples.controls, samples.mus
        ax = axes[1, col]
        ax.plot(grid, controls[:, 0], color="k", label="v [m/s]")
        ax.plot(grid, controls[:, 1], color="tab:blue", lw=0.8, label="ω [rad/s]")
        ax.plot(grid, controls[:, 2], color="tab:green", lw=0.8, label="ϖ [rad/s]")
        if strategy == "convex":
            ax.plot(grid, mus[:, 0], color="tab:orange", ls="--", lw=0.8, label="μ_occ")
            ax.plot(grid, mus[:, 1], color="tab:red", ls="--", lw=0.8, label="μ_coll")
        else:   # the controller in force, as the path above is coloured (visual servoing left blank)
            shaded = set()
            for start, stop, controller in _stretches(list(samples.modes)):
                if controller in ("oa", "ca"):
                    ax.axvspan(grid[start], grid[stop], color=COLORS[controller], alpha=0.12, lw=0,
                               label=None if controller in shaded else f"{controller} in force")
                    shaded.add(controller)
        _mark_switches(ax, samples)
        _time_axis(ax, window)
        ax.legend(fontsize=7)
    # the strategies side by side on one scale: the same span of time (the longer run's) and of values
    timed = axes[1]
    xs, ys = [ax.get_xlim() for ax in timed], [ax.get_ylim() for ax in timed]
    for ax in timed:
        ax.set_ylim(min(lo for lo, _ in ys), max(hi for _, hi in ys))
        if window is None:
            ax.set_xlim(min(lo for lo, _ in xs), max(hi for _, hi in xs))
    return _finish(fig, path)


def figure_approach(rows, samples: dict, envelopes, radius: float, body: float, path=None, shown=(0.0, 0.1, 0.2)):
    """ξ0 tracking against the approach (the approach family of the study).

    ``rows``: one per run (``clearance_m``, ``strategy``, ``obstacle_xy`` and the metrics of
    :func:`vnav.study.runs.approach_family`); ``samples``: :class:`RunSamples` by
    ``(clearance, strategy)``.  Top: the paths of the ``shown`` clearances in
    the obstacle's frame, with ξ-, ξ0, ξ+ where M is on them (radius + ``body`` + d); bottom: peak ``|δ|`` and the time
    on ξ0 against the clearance of the straight way.
    """
    strategies = list(dict.fromkeys(r["strategy"] for r in rows))
    fig, axes = plt.subplots(2, len(strategies), figsize=(5.5 * len(strategies), 8), squeeze=False)
    for col, strategy in enumerate(strategies):
        ax = axes[0, col]
        ax.add_patch(Circle((0, 0), radius, color="0.6", zorder=3))
        for d, style in ((envelopes.d_minus, ":"), (envelopes.d_0, "--"), (envelopes.d_plus, ":")):
            ax.add_patch(Circle((0, 0), radius + body + d, fill=False, ls=style, lw=0.8, color="0.4"))
        used = set()
        for clearance in shown:
            run = samples.get((clearance, strategy))
            if run is None:
                continue
            (row,) = [r for r in rows if r["clearance_m"] == clearance and r["strategy"] == strategy]
            used.update(_path_by_controller(ax, run, origin=row["obstacle_xy"], lw=1.2))
        for label in ("vs", "ca", "blend"):
            if label in used:
                ax.plot([], [], color=COLORS[label], lw=2, label=label)
        reach = radius + body + envelopes.d_plus + 0.3
        ax.set_xlim(-reach - 0.3, reach + 0.5)
        ax.set_ylim(-reach, 0.6 * reach)
        ax.set_aspect("equal")
        ax.set_title(f"{strategy}: straight way at {', '.join(f'{c:g}' for c in shown)} m (obstacle frame)")
        ax.set_xlabel("x - x_O [m]")
        ax.set_ylabel("y - y_O [m]")
        ax.legend(fontsize=7, loc="upper left")
        ax.grid(alpha=0.3)
    for col, (key, label) in enumerate((("peak_delta_ca_m", "peak |δ| while q̇_ca acts [m]"),
                                        ("time_on_xi0_s", f"time on ξ0 (|δ| ≤ {100 * XI0_TOLERANCE_M:g} cm, |α| ≤ {XI0_ALPHA_RAD:g}) [s]"))):
        ax = axes[1, min(col, len(strategies) - 1)]
        for strategy in strategies:
            mine = [r for r in rows if r["strategy"] == strategy]
            ax.plot([r["clearance_m"] for r in mine], [np.nan if r[key] is None else r[key] for r in mine],
                    "o-", label=strategy)
        ax.set_xlabel("clearance of the straight way [m]")
        ax.set_ylabel(label)
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    return _finish(fig, path)


#: the colours a GIF frame is reduced to (one palette for every frame, made from the first and the last)
GIF_COLORS = 64


def _gif_palette(frames, colors):
    """One palette for every frame of a GIF: the colours of ``colors``, solid and at the cone's alpha over
    white, as entries of their own (so that a controller's colour that the sample ``frames`` do not show keeps
    its own, and a tint is never merged into a neighbour), and the rest chosen from ``frames``."""
    from matplotlib.colors import to_rgb
    from PIL import Image
    swatches = []
    for color in colors:
        rgb = np.array(to_rgb(color))
        swatches += [rgb, 0.25 * rgb + 0.75]
    fixed = [int(v) for v in (np.array(swatches) * 255).round().astype(np.uint8).reshape(-1)]
    sheet = Image.new("RGB", (max(frame.width for frame in frames), sum(f.height for f in frames)), "white")
    top = 0
    for frame in frames:
        sheet.paste(frame, (0, top))
        top += frame.height
    chosen = GIF_COLORS - len(swatches)
    base = sheet.quantize(colors=chosen, dither=Image.Dither.NONE).getpalette()[:3 * chosen]
    palette = Image.new("P", (1, 1))
    palette.putpalette(base + [0] * (3 * chosen - len(base)) + fixed)
    return palette


class _Room:
    """The room drawn once by matplotlib, as Pillow pictures, one per controller (the title names it), with the
    map from the room's coordinates to the pictures' pixels (matplotlib counts rows from the bottom, Pillow
    from the top)."""

    def __init__(self, scenario, states, controllers, dpi):
        from PIL import Image
        fig, ax = plt.subplots(figsize=(7, 4.5), dpi=dpi)
        draw_world(ax, scenario)
        xs, ys, pad = states[:, 0], states[:, 1], 0.8
        ax.set_xlim(min(xs.min(), scenario.landmark.x) - pad, max(xs.max(), scenario.landmark.x) + pad)
        ax.set_ylim(min(ys.min(), min((o.y - o.radius for o in scenario.obstacles), default=0)) - pad,
                    max(ys.max(), max((o.y + o.radius for o in scenario.obstacles), default=0)) + pad)
        ax.set_aspect("equal")
        title = ax.set_title(" ")
        fig.canvas.draw()   # the whole figure once; each controller's title is drawn over it alone
        room = fig.canvas.copy_from_bbox(fig.bbox)
        size = fig.canvas.get_width_height()
        self.pictures = {}
        for controller in dict.fromkeys(controllers):
            fig.canvas.restore_region(room)
            title.set_text(f"{scenario.name}  [{controller}]")
            ax.draw_artist(title)
            self.pictures[controller] = Image.frombuffer("RGBA", size, fig.canvas.buffer_rgba(), "raw", "RGBA", 0,
                                                         1).convert("RGB")
        self.height, self.transform = size[1], ax.transData.frozen()
        self.clock_at = (ax.bbox.x1 - 90, size[1] - ax.bbox.y1 + 4)   # inside the axes' top right corner
        plt.close(fig)

    def pixels(self, x, y) -> np.ndarray:
        points = self.transform.transform(np.column_stack([np.atleast_1d(x), np.atleast_1d(y)]))
        return np.column_stack([points[:, 0], self.height - points[:, 1]])


def animate(scenario, trace, path, fps: float, speedup: float, progress: bool = True, dpi=80):
    """A GIF of the run: the robot, its camera cone and its path, ``fps`` frames per second of the GIF, each
    ``speedup / fps`` s of the run after the last (``progress``: a bar over the frames).

    Each frame is the picture of the room (:class:`_Room`) with the robot, its path and a clock drawn over it
    by Pillow, then reduced to one palette shared by all frames, and Pillow writes them in one pass.  Redrawing
    matplotlib artists at every frame (blitting) took 6 ms a frame, drawing the whole figure a tenth of a
    second."""
    from matplotlib.colors import to_rgb
    from PIL import Image, ImageDraw
    from tqdm import tqdm

    grid, states, _, modes, mus = _uniform(trace, speedup / fps)
    controllers = [active_controller(modes[k], *mus[k]) for k in range(len(grid))]
    room = _Room(scenario, states, controllers, dpi)
    path_px = [tuple(p) for p in room.pixels(states[:, 0], states[:, 1])]
    r, g = scenario.geometry.body_radius, scenario.geometry
    radius_px = abs(room.pixels(r, 0.0)[0, 0] - room.pixels(0.0, 0.0)[0, 0])
    half, reach = math.atan(scenario.camera.y_max), 0.6
    rgb = {name: tuple(round(255 * c) for c in to_rgb(color))
           for name, color in [*COLORS.items(), ("path", "tab:blue")]}

    def frame(k) -> Image.Image:
        x, y, theta, pan = states[k, :4]
        color = rgb.get(controllers[k], (0, 0, 0))
        image = room.pictures[controllers[k]].copy()
        draw = ImageDraw.Draw(image, "RGBA")   # RGBA fills blend over the picture: the cone lets the room show
        px, py, phi = x + g.Dx * math.cos(theta), y + g.Dx * math.sin(theta), theta + pan   # the camera's wedge
        cone = room.pixels([px, px + reach * math.cos(phi - half), px + reach * math.cos(phi + half)],
                           [py, py + reach * math.sin(phi - half), py + reach * math.sin(phi + half)])
        draw.polygon([tuple(p) for p in cone], fill=(*color, 64))
        if k:
            draw.line(path_px[: k + 1], fill=rgb["path"], width=2)
        (cx, cy), (hx, hy) = room.pixels([x, x + r * math.cos(theta)], [y, y + r * math.sin(theta)])   # heading θ
        draw.ellipse([cx - radius_px, cy - radius_px, cx + radius_px, cy + radius_px], outline=color, width=1)
        draw.line([(cx, cy), (hx, hy)], fill=color, width=1)
        draw.text(room.clock_at, f"t = {grid[k]:5.1f} s", fill=(0, 0, 0))
        return image

    count = len(grid)
    palette = _gif_palette([frame(0), frame(count - 1)], [*COLORS.values(), "tab:blue"])
    frames = []
    with tqdm(total=count, desc=f"animation {Path(path).name}", unit="frame", disable=not progress) as bar:
        for k in range(count):
            frames.append(frame(k).quantize(palette=palette, dither=Image.Dither.NONE))
            bar.update(1)
    with atomic_path(path) as temporary:
        frames[0].save(temporary, format="GIF", save_all=True, append_images=frames[1:],
                       duration=10 * max(1, round(100 / fps)), loop=0,   # GIF times are hundredths of a second
                       optimize=False)   # the frames share one palette already: Pillow's pass over it took 40 %
    return Path(path)


def figure_views(cases, path=None):
    """One panel per ``(title, scenario, grids, path_states)`` of :mod:`vnav.study.visibility`: the cells out of
    every ξ- where the landmark is in view from every sampled heading, from some, from none, the world drawn
    over them, and the motion that keeps it in view where one was found."""
    from matplotlib.colors import ListedColormap
    fig, axes = plt.subplots(len(cases), 1, figsize=(9, 3.4 * len(cases)), squeeze=False)
    colours = ListedColormap(["0.45", "0.82", "#b7d7a8", "#6aa84f"])
    for ax, (title, scenario, grids, states) in zip(axes[:, 0], cases):
        xs, ys, free, seen = grids["xs"], grids["ys"], grids["free"], grids["seen"]
        level = np.where(~free, 0, np.where(seen.all(axis=0), 3, np.where(seen.any(axis=0), 2, 1)))
        step = xs[1] - xs[0]
        ax.imshow(level, origin="lower", cmap=colours, vmin=0, vmax=3, interpolation="nearest",
                  extent=[xs[0] - step / 2, xs[-1] + step / 2, ys[0] - step / 2, ys[-1] + step / 2])
        draw_world(ax, scenario, envelopes=False)
        if states:
            ax.plot([xs[c] for _, _, c in states], [ys[r] for _, r, _ in states], color="tab:blue", lw=1.4,
                    label="a motion that keeps the landmark in view")
            ax.legend(fontsize=7, loc="lower left")
        ax.set_xlim(xs[0], max(xs[-1], scenario.landmark.x + 0.3))
        ax.set_ylim(ys[0], ys[-1])
        ax.set_aspect("equal")
        ax.set_title(title, fontsize=9)
    fig.text(0.01, 0.005, "dark: within a ξ-; grey: landmark in view from no heading; light green: from some; "
             "green: from every", fontsize=7)
    return _finish(fig, path)
