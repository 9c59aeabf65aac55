"""What makes a scenario's world usable: the checks of its start and the warnings of its layout.

The robot must start outside every obstacle, with the landmark entirely in view, hidden by no obstacle and
facing the camera (else the run would stop at once, or never start); obstacles closer than 2 d+ to each other
or inside d+ at the goal break an assumption of section 2.5.1 and are warned of.  A scenario file
(:func:`vnav.scenario.load_scenario`) and a ``--set`` of its geometry (:func:`vnav.scenario.with_settings`)
both go through :func:`check_world`.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from hybrid.errors import ModelError
from hybrid.yamlsource import LocatedList

from .camera import project, visible
from .robot import camera_pose


class ScenarioWarning(UserWarning):
    """A scenario that breaks an assumption of the paper but can still run."""


def _degrees_pm180(angle: float) -> float:
    """``angle`` (radians) in degrees, in (-180, 180]."""
    d = math.degrees(angle) % 360.0
    return d - 360.0 if d > 180.0 else d


#: warnings of one kind a scenario gives one by one; past them, one more says how many were left out (1000
#: close obstacles printed 499,500 lines, 86 MB)
SHOWN_WARNINGS = 5


def _warn_some(messages: list[str], what: str) -> None:
    for message in messages[:SHOWN_WARNINGS]:
        warnings.warn(message, ScenarioWarning, stacklevel=4)
    if len(messages) > SHOWN_WARNINGS:
        warnings.warn(f"... and {len(messages) - SHOWN_WARNINGS:,} more {what} ({len(messages):,} in all)",
                      ScenarioWarning, stacklevel=4)


def _hidden_at_start(s, raw, f, position, phi, X, Y, z) -> list:
    """An error at each obstacle that hides part of the landmark from the camera at the start, naming the
    corners behind it: the run would stop at t = 0 on Remark 1 (``occlusion_unavoidable``) with nothing to
    say which obstacle hid what.  ``allow_hidden_start: true`` in the scenario runs it all the same."""
    from .sensors import obstacle_borders, occlusion_candidates
    if not np.all(visible(X, Y, z, s.camera)):   # out of view: said by its own error
        return []
    points = s.landmark.points()
    lowest = float(np.min(points[:, 2]))
    obstacles = [(ob.x, ob.y, ob.radius, ob.height) for ob in s.obstacles]
    errors = []
    for c in occlusion_candidates(Y, z, obstacles, position, phi, s.camera.y_max, lowest):
        if not c.occluded:
            continue
        ob = s.obstacles[c.source]
        y_lo, y_hi = obstacle_borders((ob.x, ob.y), ob.radius, position, phi)[:2]
        corners = [i + 1 for i in range(len(Y)) if y_lo <= Y[i] <= y_hi and points[i, 2] <= ob.height]
        where = raw.where(c.source) if isinstance(raw, LocatedList) else f.where({})
        hidden = (f"corner{'s' if len(corners) > 1 else ''} {', '.join(map(str, corners))}" if corners
                  else "part")
        errors.append((where, f"obstacle {ob.name!r} ({ob.height:g} m tall) stands between the camera and the "
                              f"landmark at the start and hides {hidden} of it (lowest corner at {lowest:g} m): "
                              f"the run would stop at once (Remark 1); move the obstacle, the robot or the pan, "
                              f"or lower the obstacle below {lowest:g} m (allow_hidden_start: true runs it anyway)"))
    return errors


def check_world(s, data, f) -> None:
    """Raise a ModelError with an error, located in ``data`` through ``f`` (the scenario's reader), for each
    thing that makes the world of scenario ``s`` unusable at the start (the robot inside an obstacle, the
    landmark out of view, hidden or facing away); warn of obstacles closer than 2 d+ and inside d+ at the
    goal (:class:`ScenarioWarning`)."""
    errors = []
    raw = data.get("obstacles", []) or []
    start_where = f.where(data.get("robot") or f.empty(data), "start")
    x, y = s.start[0], s.start[1]
    for i, ob in enumerate(s.obstacles):
        gap = math.hypot(x - ob.x, y - ob.y) - ob.radius - s.geometry.body_radius
        if gap <= 0:
            errors.append((start_where, f"robot.start: the robot (body radius {s.geometry.body_radius} m) starts "
                                        f"inside or touching obstacle {ob.name!r} (gap {gap:.3f} m); move it out"))
    close = []
    for i, a in enumerate(s.obstacles):
        for j in range(i + 1, len(s.obstacles)):
            b = s.obstacles[j]
            gap = math.hypot(a.x - b.x, a.y - b.y) - a.radius - b.radius
            if gap < 2 * s.envelopes.d_plus:
                where = raw.where(j) if isinstance(raw, LocatedList) else f.where(data)
                close.append(f"{where}: obstacles {a.name!r} and {b.name!r} are {gap:.2f} m apart, less than "
                             f"2 d+ = {2 * s.envelopes.d_plus:.2f} m: the collision detection may consider "
                             f"both at once (section 2.5.1)")
    _warn_some(close, "pairs of obstacles closer than 2 d+")
    near_goal = []
    for i, ob in enumerate(s.obstacles):
        gap = s.goal_clearance(ob)
        if gap < s.envelopes.d_plus:
            where = raw.where(i) if isinstance(raw, LocatedList) else f.where(data)
            near_goal.append(f"{where}: obstacle {ob.name!r} is {gap:.2f} m from the robot at the goal, inside "
                             f"d+ = {s.envelopes.d_plus} m: collision avoidance would stay active at the end")
    _warn_some(near_goal, "obstacles inside d+ at the goal")
    position, phi = camera_pose(np.array(s.start), s.geometry)
    X, Y, z = project(s.landmark.points(), position, phi, s.geometry.camera_height)
    if not np.all(visible(X, Y, z, s.camera)):
        errors.append((f.where(data, "landmark"), f"landmark: not entirely in view at the start (image ordinates "
                                                  f"{np.round(Y * s.camera.focal_px).tolist()} px, image half-width "
                                                  f"{s.camera.width_px / 2:g} px); turn the camera (robot.start.pan_deg)"
                                                  f" or move the robot"))
    if not data.get("allow_hidden_start", False):
        errors += _hidden_at_start(s, raw, f, position, phi, X, Y, z)
    to_camera = position - np.array([s.landmark.x, s.landmark.y])
    front = float(s.landmark.normal @ to_camera)
    if front <= 0:
        lm = data.get("landmark")
        where = f.where(lm, "facing_deg") if isinstance(lm, dict) and "facing_deg" in lm else f.where(data, "landmark")
        errors.append((where, f"landmark: the camera starts {-front:.2f} m behind the side it faces "
                              f"(facing_deg {math.degrees(s.landmark.facing):g}) and the goal is in front of it; "
                              f"turn it towards the robot, e.g. facing_deg "
                              f"{_degrees_pm180(math.atan2(to_camera[1], to_camera[0])):.0f}"))
    if errors:
        raise ModelError(diagnostics=errors)
