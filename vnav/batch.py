"""The robot's geometry at many states at once, for the metrics' pass over a run.

:class:`vnav.system.Snapshot` computes each quantity of the paper at one state, in Python floats: what the
solver needs, one point at a time.  The metrics read a few of them — the clearance, whether the landmark is
hidden, the path errors of eq (9), the distances ``d_occ`` and ``d_coll`` the blend weights of eq (18)-(19)
read — on a 10 ms grid, thousands of states of one segment with the same discrete choices.  Here they are
computed as numpy arrays over those states, with the same formulas and the same choices as the snapshot
(``tests/test_batch.py`` checks them against it, point by point, on the test rooms).
"""

from __future__ import annotations

import math

import numpy as np

from .sensors import SONAR_AXES, SONAR_COUNT, wrap

#: the metrics' stand-in for "no obstacle" (:func:`vnav.model.d_coll`, :func:`vnav.model.clearance`)
NO_OBSTACLE_M = 1e3


def camera_poses(ctx, states):
    """``(c_x, c_y, φ)`` over states ``(x, y, θ, ϑ, ...)`` (:func:`vnav.kernels.camera_pose`)."""
    g = ctx.geometry
    x, y, theta, pan = (states[:, i] for i in range(4))
    phi = theta + pan
    cos_phi, sin_phi = np.cos(phi), np.sin(phi)
    px, py = x + g.Dx * np.cos(theta), y + g.Dx * np.sin(theta)
    return px + g.Cx * cos_phi - g.Cy * sin_phi, py + g.Cx * sin_phi + g.Cy * cos_phi, phi


def project(ctx, cx, cy, phi):
    """``X``, ``Y``, ``z`` of the landmark points (one column each) from the camera poses
    (:func:`vnav.kernels.project`)."""
    points = np.asarray(ctx.landmark_points, dtype=float)
    c, s = np.cos(phi)[:, None], np.sin(phi)[:, None]
    dx, dy = points[:, 0] - cx[:, None], points[:, 1] - cy[:, None]
    z = dx * c + dy * s
    safe = np.where(np.abs(z) > 1e-9, z, 1e-9)
    return (ctx.geometry.camera_height - points[:, 2]) / safe, (dy * c - dx * s) / safe, z


def _obstacle_candidates(ctx, cx, cy, phi, Y, z):
    """For each tall obstacle, over the states: whether it is a danger of
    :func:`vnav.sensors.occlusion_candidates`, its ``d_occ`` and whether it hides the landmark."""
    y_max = ctx.camera.y_max
    ys_min, ys_max = Y.min(axis=1), Y.max(axis=1)
    landmark_range = np.hypot(z, Y * z).min(axis=1)
    cos_phi, sin_phi = np.cos(phi), np.sin(phi)
    limit = 0.5 * math.pi - 1e-6
    found = []
    for index, (ox, oy, radius, height) in enumerate(ctx.obstacles):
        if height < ctx.occluder_height:
            continue
        dx, dy = ox - cx, oy - cy
        z_c, y_c = dx * cos_phi + dy * sin_phi, -dx * sin_phi + dy * cos_phi
        rho = np.hypot(z_c, y_c)
        outside = rho > radius * (1 + 1e-9)
        with np.errstate(invalid="ignore", divide="ignore"):
            beta, half = np.arctan2(y_c, z_c), np.arcsin(np.where(outside, radius / rho, 0.0))
        lo, hi = beta - half, beta + half
        valid = outside & ~((hi <= -limit) | (lo >= limit))
        y_lo, y_hi = np.tan(np.maximum(lo, -limit)), np.tan(np.minimum(hi, limit))
        valid &= (rho - radius < landmark_range) & (y_hi > -y_max) & (y_lo < y_max)
        right, left = y_hi <= ys_min, y_lo >= ys_max
        d_occ = np.where(right, ys_min - y_hi, np.where(left, y_lo - ys_max, 0.0))
        found.append((index, valid, d_occ, valid & ~right & ~left))
    return found


def occlusion_distances(ctx, states, tracked: int | None):
    """``(d_occ, occluded)`` over the states: the normalized ``d_occ`` of the danger avoided (the tracked
    candidate where it is one, else the nearest: :attr:`vnav.system.Snapshot.occlusion`) and whether an
    obstacle in the image overlaps the landmark (:attr:`vnav.system.Snapshot.occluded`)."""
    cx, cy, phi = camera_poses(ctx, states)
    _, Y, z = project(ctx, cx, cy, phi)
    y_max = ctx.camera.y_max
    # the candidates in the snapshot's order: the right side (-1), the left side (-2), then the obstacles
    sources = [-1, -2]
    d = [Y.min(axis=1) + y_max, y_max - Y.max(axis=1)]
    present = [np.ones(len(states), bool), np.ones(len(states), bool)]
    occluded = np.zeros(len(states), bool)
    for index, valid, d_occ, hides in _obstacle_candidates(ctx, cx, cy, phi, Y, z):
        sources.append(index)
        d.append(d_occ)
        present.append(valid)
        occluded |= hides
    d, present = np.array(d), np.array(present)
    nearest = np.where(present, d, np.inf).argmin(axis=0)   # the first of equal ones, as min() over a list
    chosen = d[nearest, np.arange(len(states))]
    if tracked is not None and tracked in sources:
        row = sources.index(tracked)
        chosen = np.where(present[row], d[row], chosen)
    return chosen, occluded


def _exact(ctx, states, only: int | None = None):
    """``(d_coll, θ_det, radius)`` of the nearest obstacle (``only``: that one) from the geometry
    (:func:`vnav.sensors.proximity_exact`); ``d_coll`` inf where there is none."""
    x, y, theta = states[:, 0], states[:, 1], states[:, 2]
    body = ctx.geometry.body_radius
    obstacles = [(i, row) for i, row in enumerate(ctx.obstacles) if only is None or i == only]
    if not obstacles:
        n = len(states)
        return np.full(n, np.inf), np.zeros(n), np.ones(n)
    ox = np.array([row[0] for _, row in obstacles])
    oy = np.array([row[1] for _, row in obstacles])
    radius = np.array([row[2] for _, row in obstacles])
    distance = np.hypot(ox - x[:, None], oy - y[:, None]) - radius - body
    k = distance.argmin(axis=1)
    rows = np.arange(len(states))
    det = wrap(np.arctan2(oy[k] - y, ox[k] - x) - theta)
    return distance[rows, k], det, radius[k] + body


def _sonar(ctx, states, sensor: int | None, sonar_k: int):
    """``(d_coll, θ_det, radius)`` from the reading of ``sensor`` (None: the smallest echo) of the ring
    (:func:`vnav.sensors.sonar_ring`, :func:`vnav.sensors.sonar_proximity`)."""
    x, y, theta = states[:, 0], states[:, 1], states[:, 2]
    body, n = ctx.geometry.body_radius, len(states)
    obs = np.asarray(ctx.obstacles, dtype=float).reshape(-1, 4)
    if not len(obs):
        return np.full(n, np.inf), np.zeros(n), np.ones(n)
    half_cone, max_range = math.radians(12.5), 3.0
    axis = theta[:, None] + SONAR_AXES
    sx, sy = x[:, None] + body * np.cos(axis), y[:, None] + body * np.sin(axis)
    radius = obs[:, 2]
    dx, dy = obs[:, 0] - sx[..., None], obs[:, 1] - sy[..., None]
    rho = np.hypot(dx, dy)
    off = np.abs(wrap(np.arctan2(dy, dx) - axis[..., None]))
    spread = np.arcsin(radius / np.maximum(rho, radius))
    perp = rho * np.sin(off - half_cone)
    edge = rho * np.cos(off - half_cone) - np.sqrt(np.maximum(0.0, radius * radius - perp * perp))
    reading = np.where(off <= half_cone, rho - radius, np.where(off - spread <= half_cone, edge, np.inf))
    reading[rho <= radius] = 0.0
    nearest = reading.argmin(axis=2)
    best = np.take_along_axis(reading, nearest[..., None], axis=2)[..., 0]
    echo = best < max_range
    readings = np.where(echo, best, max_range)
    if ctx.noise is not None:
        noise = ctx.noise[sonar_k % len(ctx.noise)]
        readings = np.where(echo, np.maximum(0.0, readings + noise), readings)
    which = np.where(echo, nearest, -1)
    rows = np.arange(n)
    if sensor is None:   # the smallest echo, the first of equal ones
        k = np.where(echo, readings, np.inf).argmin(axis=1)
    else:
        k = np.full(n, int(sensor))
    hit = which[rows, k]
    d_coll = np.where(hit >= 0, readings[rows, k], np.inf)
    det = np.where(hit >= 0, wrap(2 * k * math.pi / SONAR_COUNT), 0.0)
    return d_coll, det, np.where(hit >= 0, radius[np.maximum(hit, 0)] + body, 1.0)


def proximity(ctx, states, discrete):
    """``(d_coll, θ_det, radius)`` of what collision avoidance acts on (:attr:`vnav.system.Snapshot.proximity`)
    and of the nearest obstacle (:attr:`~vnav.system.Snapshot.nearest_proximity`)."""
    if ctx.sonar:
        sensor, k = int(discrete.get("sonar_n", -1)), int(discrete.get("sonar_k", 0))
        nearest = _sonar(ctx, states, None, k)
        return (_sonar(ctx, states, sensor, k) if sensor >= 0 else nearest), nearest
    nearest = _exact(ctx, states)
    tracked = int(discrete.get("coll_track", -1))
    return (_exact(ctx, states, tracked) if tracked >= 0 else nearest), nearest


def clearance(ctx, states):
    """Distance from the body to the nearest obstacle surface from the geometry (m; 1e3 without
    obstacles): :func:`vnav.model.clearance`."""
    d = _exact(ctx, states)[0]
    return np.where(np.isfinite(d), d, NO_OBSTACLE_M)


def path_errors(ctx, states, discrete):
    """``(δ, α)`` of eq (9) over the states (:attr:`vnav.system.Snapshot.path`; 0 where nothing is sensed)."""
    (d_coll, det, _), (_, near_det, _) = proximity(ctx, states, discrete)
    side = discrete.get("side", 0.0)
    side = np.full(len(states), float(np.sign(side))) if side else np.where(near_det < 0, 1.0, -1.0)
    finite = np.isfinite(d_coll)
    alpha = np.where(finite, wrap(-det - side * 0.5 * math.pi), 0.0)
    delta = np.where(finite, side * (np.where(finite, d_coll, 0.0) - ctx.d[1]), 0.0)
    return delta, alpha


def d_coll(ctx, states, discrete):
    """:func:`vnav.model.d_coll` over the states (m; 1e3 where nothing is sensed)."""
    d = proximity(ctx, states, discrete)[0][0]
    return np.where(np.isfinite(d), d, NO_OBSTACLE_M)
