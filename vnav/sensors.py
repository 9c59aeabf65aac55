"""What the robot senses: occlusions in the image (2.4.1) and obstacles (2.5.1).

All functions are pure: world geometry and a pose in, numbers out.
Image quantities are normalized (focal length 1); multiply by the focal
length in pixels to compare with the paper's pixel envelopes.
"""

from __future__ import annotations

import math
from operator import mul
from typing import NamedTuple

import numpy as np

FIXED = math.inf  # depth given to an image side: it does not move in the image
#: the index of no obstacle and of no sonar sensor: the vnav models' constant NONE (vnav_base.yaml)
NONE = -1
#: the stand-in for "no obstacle" of :func:`vnav.model.d_coll` and :func:`vnav.model.clearance` (m)
NO_OBSTACLE_M = 1e3


def metres(value) -> float:
    """A distance (m) with inf (nothing sensed) as :data:`NO_OBSTACLE_M`, which a guard can compare."""
    return float(value) if math.isfinite(value) else NO_OBSTACLE_M


class Occlusion(NamedTuple):
    """The occlusion quantities of Fig. 2 for the most dangerous object (a named tuple: several are made at
    every point the solver evaluates, and a frozen dataclass of twelve fields took 2.7 µs to make, this 0.6).

    ``source`` is the obstacle index, or -1 / -2 for the right / left image
    side (used when nothing closer threatens the features, Remark 1).
    """

    d_occ: float
    d_bord: float
    Y_s: float
    z_s: float
    Y_occ: float
    z_occ: float
    Y_bord: float
    eps_occ: float
    eps_bord: float
    source: int
    occluded: bool
    n_in_view: int


def obstacle_borders(centre, radius, position, phi):
    """Image ordinates ``(Y_O-, Y_O+)`` of a cylinder's silhouette and their depths.

    Returns None when the cylinder is behind the camera or contains it.
    """
    dx, dy = centre[0] - position[0], centre[1] - position[1]   # in floats: two arrays per obstacle cost more
    z_c = dx * math.cos(phi) + dy * math.sin(phi)
    y_c = -dx * math.sin(phi) + dy * math.cos(phi)
    rho = math.hypot(z_c, y_c)
    if rho <= radius * (1 + 1e-9):
        return None
    beta = math.atan2(y_c, z_c)
    half = math.asin(radius / rho)
    lo, hi = beta - half, beta + half
    limit = 0.5 * math.pi - 1e-6
    if hi <= -limit or lo >= limit:
        return None
    lo, hi = max(lo, -limit), min(hi, limit)
    tangent = math.sqrt(rho * rho - radius * radius)
    return math.tan(lo), math.tan(hi), tangent * math.cos(lo), tangent * math.cos(hi), rho


def occlusion_candidates(Y_points, z_points, obstacles, position, phi, y_max, occluder_height):
    """Every danger for the features' visibility, with the quantities of Fig. 2.

    Parameters
    ----------
    Y_points, z_points : arrays
        Image ordinates and depths of the landmark points.
    obstacles : sequence of (x, y, radius, height)
    position, phi : camera position (world) and heading
    y_max : normalized half-width of the image
    occluder_height : obstacles at least this tall can hide the landmark

    The candidates are the two image sides (Remark 1's fallback when no
    object threatens the features) and every obstacle tall enough, in front
    of the camera, nearer than the landmark and at least partly in the image
    (``d_bord > 0``).  When an obstacle leaves the image its inner border
    meets the image side, so the smallest ``d_occ`` stays continuous.
    """
    return candidates_of(image_features(Y_points, z_points), obstacles, position, phi, y_max, occluder_height)


def candidates_of(features, obstacles, position, phi, y_max, occluder_height) -> list:
    """:func:`occlusion_candidates` from the image points' :func:`image_features`."""
    candidates = [_side_candidate(features, y_max, -1), _side_candidate(features, y_max, -2)]
    for index, obstacle in enumerate(obstacles):
        if obstacle[3] < occluder_height:   # too low to hide the landmark (asked here too: a call fewer)
            continue
        found = _obstacle_candidate(index, obstacle, features, position, phi, y_max, occluder_height)
        if found is not None:
            candidates.append(found)
    return candidates


def tracked_candidate(features, obstacles, position, phi, y_max, occluder_height, tracked: int):
    """The candidate of :func:`candidates_of` whose source is ``tracked`` (an image side, -1 or -2, is always
    one), or None where that obstacle is no candidate: the same numbers without the geometry of the other
    obstacles (the flow reads only the danger tracked, at every point the solver evaluates)."""
    if tracked in (-1, -2):
        return _side_candidate(features, y_max, tracked)
    if not 0 <= tracked < len(obstacles):   # no candidate has that source
        return None
    return _obstacle_candidate(tracked, obstacles[tracked], features, position, phi, y_max, occluder_height)


def image_features(Y_points, z_points) -> tuple:
    """``(Y_min, Y_max, z at Y_min, z at Y_max, the landmark's nearest range)`` of the image points: what the
    occlusion candidates read of them."""
    # over Python floats: four points, at every point the solver evaluates, where numpy's calls cost more than
    # the arithmetic; min and max keep the first of equal values, as argmin and argmax do, and index finds
    # that one (no equal value comes before it)
    Ys, zs = _floats(Y_points), _floats(z_points)
    i_min, i_max = Ys.index(min(Ys)), Ys.index(max(Ys))
    landmark_range = min(map(math.hypot, zs, map(mul, Ys, zs)))   # |(z, Y z)|, the point's range
    return Ys[i_min], Ys[i_max], zs[i_min], zs[i_max], landmark_range


def _floats(values) -> list:
    """``values`` as a list of floats (a list from :func:`vnav.kernels.project` as it is)."""
    if type(values) is list:
        return values
    return values.tolist() if hasattr(values, "tolist") else [float(v) for v in values]


def _side_candidate(features, y_max: float, source: int) -> Occlusion:
    """An image side (``source`` -1 right, -2 left): ``Y_occ`` is the side, which does not move, and
    ``d_bord = 0``."""
    ys_min, ys_max, z_min, z_max, _ = features
    if source == -1:
        return Occlusion(ys_min + y_max, 0.0, ys_min, z_min, -y_max, FIXED, -y_max, 1.0, 0.0, -1, False, 0)
    return Occlusion(y_max - ys_max, 0.0, ys_max, z_max, y_max, FIXED, y_max, -1.0, 0.0, -2, False, 0)


def _obstacle_candidate(index: int, obstacle, features, position, phi, y_max, occluder_height):
    """Obstacle ``index``'s candidate, or None where it is none (too low, behind the camera, beyond the
    landmark, or out of the image)."""
    ox, oy, radius, height = obstacle
    if height < occluder_height:
        return None
    borders = obstacle_borders((ox, oy), radius, position, phi)
    if borders is None:
        return None
    ys_min, ys_max, z_min, z_max, landmark_range = features
    y_lo, y_hi, z_lo, z_hi, rho = borders
    if rho - radius >= landmark_range or not (y_hi > -y_max and y_lo < y_max):
        return None
    if y_hi <= ys_min:      # to the right of the features: leaves by the right side
        return Occlusion(ys_min - y_hi, y_hi + y_max, ys_min, z_min, y_hi, z_hi, -y_max, 1.0, 1.0, index, False, 1)
    if y_lo >= ys_max:      # to the left
        return Occlusion(y_lo - ys_max, y_max - y_lo, ys_max, z_max, y_lo, z_lo, y_max, -1.0, -1.0, index, False, 1)
    if 0.5 * (y_lo + y_hi) < 0.5 * (ys_min + ys_max):   # overlaps the features: an occlusion
        return Occlusion(0.0, y_hi + y_max, ys_min, z_min, y_hi, z_hi, -y_max, 1.0, 1.0, index, True, 1)
    return Occlusion(0.0, y_max - y_lo, ys_max, z_max, y_lo, z_lo, y_max, -1.0, -1.0, index, True, 1)


def select_occlusion(candidates, tracked: int | None = None):
    """The candidate to avoid: the tracked one if it still exists, else the nearest.

    Remark 1 takes the smallest ``d_occ``.  Followed literally in continuous
    time the choice chatters where two candidates are equally near, so a run
    keeps the chosen one (``tracked``) and re-selects by an event when another
    becomes nearer by a margin (see the ``retarget`` transitions).
    """
    if tracked is not None:
        for c in candidates:
            if c.source == tracked:
                return c
    return min(candidates, key=lambda c: c.d_occ)


def occlusion(Y_points, z_points, obstacles, position, phi, y_max, occluder_height):
    """The nearest danger of :func:`occlusion_candidates` (Remark 1)."""
    return select_occlusion(occlusion_candidates(Y_points, z_points, obstacles, position, phi, y_max,
                                                 occluder_height))


class Proximity(NamedTuple):
    """Collision-detection data of section 2.5.1 for the nearest obstacle.

    ``d_coll`` is measured from the robot's body (where the sonars are) to
    the obstacle's surface, so ``d_coll = 0`` is contact.  ``theta_det`` is
    the direction of the obstacle relative to the heading, ``sensor`` the
    index of the sonar (or of the nearest direction sector for the exact
    variant), ``radius`` the radius of the circle of centres M cannot enter
    (obstacle radius plus body radius), ``index`` which obstacle.
    """

    d_coll: float
    theta_det: float
    sensor: int
    index: int
    radius: float


_TWO_PI = 2 * math.pi


def wrap(angle):
    """Angle in (-pi, pi]."""
    return (angle + math.pi) % _TWO_PI - math.pi   # math.pi is np.pi, the same float


def proximity_exact(x, y, theta, obstacles, body_radius=0.0, only: int | None = None) -> Proximity:
    """Ground truth: distance from the body to the nearest obstacle surface
    (to obstacle ``only`` when given: the one an avoidance tracks)."""
    nearest, best = NONE, math.inf
    for index in (range(len(obstacles)) if only is None else (only,) if 0 <= only < len(obstacles) else ()):
        ox, oy, radius, _height = obstacles[index]
        distance = math.hypot(ox - x, oy - y) - radius - body_radius
        if distance < best:   # of equal distances, the first obstacle's
            nearest, best = index, distance
    if nearest == NONE:
        return Proximity(math.inf, 0.0, 0, NONE, 1.0)
    ox, oy, radius, _height = obstacles[nearest]   # its bearing, once: the nearest's alone is read
    det = float(wrap(math.atan2(oy - y, ox - x) - theta))
    return Proximity(best, det, sector(det), nearest, radius + body_radius)


SONAR_COUNT = 16


def sector(det: float) -> int:
    """The sensor of the ring nearest the direction ``det`` (rad from the heading): the ``sensor`` of an exact
    Proximity, halves rounded to even as Python rounds."""
    return int(round(det / (2 * math.pi / SONAR_COUNT))) % SONAR_COUNT


#: m: a disc whose nearest point lies this much beyond the best echo so far, or beyond the range, cannot give
#: a nearer echo (a reading off a disc is never below its nearest point's distance; this covers the rounding)
NEARER_SLACK = 1e-9


#: each sensor's axis against the heading, 2 n π / 16 (Fig. 3a)
SONAR_AXES = 2 * np.arange(SONAR_COUNT) * math.pi / SONAR_COUNT
#: the same axes as floats, and each sensor's θ_det = wrap(2 n π / 16), for the one-sensor form in floats
_AXES = tuple(SONAR_AXES.tolist())
_DETECTED = tuple(float(wrap(2 * n * math.pi / SONAR_COUNT)) for n in range(SONAR_COUNT))


def sonar_ring(x, y, theta, obstacles, body_radius, half_cone=math.radians(12.5), max_range=3.0, noise=None):
    """Readings of 16 ultrasonic sensors at ``2 n pi / 16`` around the body (Fig. 3a).

    Each sensor sits on the body circle and returns the distance to the
    nearest obstacle surface inside its cone, ``max_range`` when nothing is
    in range, 0 when it is inside an obstacle.  ``noise`` (array of 16) is
    added to each echo.  Returns the readings and, for each sensor, the
    obstacle that gave its reading (-1: none in range).
    """
    return with_noise(ring_echoes(x, y, theta, obstacles, body_radius, half_cone, max_range), noise)


def ring_echoes(x, y, theta, obstacles, body_radius, half_cone=math.radians(12.5), max_range=3.0):
    """The ring's readings without noise, the obstacle behind each (-1: none in range) and where there is an
    echo: what :func:`sonar_ring` adds its noise to (the geometry of one state, whatever the firing)."""
    axis = theta + SONAR_AXES
    sx, sy = x + body_radius * np.cos(axis), y + body_radius * np.sin(axis)
    obs = np.asarray(obstacles, dtype=float).reshape(-1, 4)
    if not len(obs):
        return np.full(SONAR_COUNT, float(max_range)), np.full(SONAR_COUNT, -1), np.zeros(SONAR_COUNT, bool)
    radius = obs[:, 2]
    # sensors x obstacles: distance and bearing of each centre from each sensor, off its axis
    dx, dy = obs[:, 0] - sx[:, None], obs[:, 1] - sy[:, None]
    rho = np.hypot(dx, dy)
    off = np.abs(wrap(np.arctan2(dy, dx) - axis[:, None]))
    spread = np.arcsin(radius / np.maximum(rho, radius))   # half the angle the disc subtends (inside: read 0 below)
    # centre outside the cone but the disc across its edge: the edge ray's nearest intersection
    perp = rho * np.sin(off - half_cone)
    edge = rho * np.cos(off - half_cone) - np.sqrt(np.maximum(0.0, radius * radius - perp * perp))
    reading = np.where(off <= half_cone, rho - radius, np.where(off - spread <= half_cone, edge, np.inf))
    reading[rho <= radius] = 0.0
    nearest = reading.argmin(axis=1)   # of equal readings, the first obstacle's
    best = reading[np.arange(SONAR_COUNT), nearest]
    echo = best < max_range
    return np.where(echo, best, float(max_range)), np.where(echo, nearest, -1), echo


def with_noise(echoes, noise=None):
    """``(readings, which)`` of :func:`ring_echoes`'s result with ``noise`` (16 values) on the echoes only: a
    sensor with nothing in range keeps reading max_range."""
    readings, which, echo = echoes
    if noise is not None:
        readings = readings.copy()
        readings[echo] = np.maximum(0.0, readings[echo] + np.asarray(noise)[echo])
    return readings, which


def proximity_sonar(x, y, theta, obstacles, body_radius, noise=None, max_range=3.0) -> Proximity:
    """Rough collision data from the sonar ring (section 2.5.1, steps i-ii).

    ``d_coll`` is the smallest reading (the sensors sit on the body),
    ``theta_det = 2 n pi / 16`` of the sensor that gave it.
    """
    readings, which = sonar_ring(x, y, theta, obstacles, body_radius, noise=noise, max_range=max_range)
    return sonar_proximity(readings, which, obstacles, body_radius)


def sonar_proximity(readings, which, obstacles, body_radius, sensor: int | None = None) -> Proximity:
    """Collision data from the reading of ``sensor`` (default: the smallest reading).

    A tracked sensor keeps ``theta_det`` fixed between events
    (``vnav.model.sonar_switch``): with the smallest reading alone it jumps by
    2 pi / 16 wherever two readings cross, inside the flow.
    """
    if sensor is None:
        echoes = np.flatnonzero(which >= 0)
        n = int(echoes[np.argmin(readings[echoes])]) if len(echoes) else 0
    else:
        n = int(sensor)
    return _sensor_proximity(n, readings[n], which[n], obstacles, body_radius)


def sonar_sensor(x, y, theta, obstacles, body_radius, sensor: int, noise=None, max_range=3.0,
                 half_cone=math.radians(12.5)) -> Proximity:
    """:func:`sonar_proximity` of ``sensor``'s reading, its ring firing with ``noise`` (16 values, as for
    :func:`sonar_ring`): the same geometry for one sensor in Python floats (the flow reads the tracked
    sensor at every point the solver evaluates, and numpy's dispatch on so few numbers costs 15 times more)."""
    n = int(sensor)
    axis = theta + _AXES[n]
    sx, sy = x + body_radius * math.cos(axis), y + body_radius * math.sin(axis)
    best, nearest = math.inf, NONE
    bound = max_range + NEARER_SLACK   # a disc beyond it can give neither an echo nor a nearer one
    for index, (ox, oy, radius, _height) in enumerate(obstacles):
        dx, dy = ox - sx, oy - sy
        rho = math.hypot(dx, dy)
        if rho - radius > bound:   # no reading off a disc is below its nearest point's distance
            continue
        if rho <= radius:
            reading = 0.0
        else:
            off = abs((math.atan2(dy, dx) - axis + math.pi) % (2 * math.pi) - math.pi)   # wrap(), then |.|
            if off <= half_cone:
                reading = rho - radius
            elif off - math.asin(radius / rho) <= half_cone:   # the disc across the cone's edge
                perp = rho * math.sin(off - half_cone)
                reading = rho * math.cos(off - half_cone) - math.sqrt(max(0.0, radius * radius - perp * perp))
            else:
                reading = math.inf
        if reading < best:   # of equal readings, the first obstacle's
            best, nearest = reading, index
            bound = min(best, max_range) + NEARER_SLACK
    if not best < max_range:
        return _sensor_proximity(n, float(max_range), NONE, obstacles, body_radius)
    if noise is not None:   # on an echo only, as in the ring
        best = max(0.0, best + float(noise[n]))
    return _sensor_proximity(n, best, nearest, obstacles, body_radius)


def _sensor_proximity(n: int, reading, obstacle, obstacles, body_radius) -> Proximity:
    """The Proximity of sensor ``n`` reading ``reading`` off obstacle ``obstacle`` (NONE: none in range)."""
    if obstacle == NONE:
        return Proximity(math.inf, 0.0, n, NONE, 1.0)
    det = _DETECTED[n] if 0 <= n < SONAR_COUNT else float(wrap(2 * n * math.pi / SONAR_COUNT))
    return Proximity(float(reading), det, n, int(obstacle), float(obstacles[obstacle][2]) + body_radius)


def path_errors(prox: Proximity, d0: float, side: float):
    """Path-following errors ``(δ, α)`` and curvature ``χ`` about ξ0 (eq 9).

    ``side`` is ε: +1 when the robot goes round with the obstacle on its
    right (clockwise), -1 with it on its left (counter-clockwise).  With
    ``θ_ob = θ + θ_det + ε π/2`` the paper's ``α = θ - θ_ob = -θ_det - ε π/2``;
    the signed distance ``δ = ε (d_coll - d0)``, the radius ``R = -ε (r +
    d0)`` and ``σ = -1`` give ``χ = -ε / (r + d_coll)`` (``r`` is
    ``prox.radius``, obstacle plus body) and make
    ``δ̇ = v sin α``, ``α̇ = ω - v χ cos α`` hold on both sides (tested
    against the geometry of a disc).
    """
    alpha = float(wrap(-prox.theta_det - side * 0.5 * math.pi))
    delta = side * (prox.d_coll - d0)
    R = -side * (prox.radius + d0)
    chi = (1.0 / R) / (1.0 - delta / R)   # eq (9) with sigma = -1
    return delta, alpha, chi
