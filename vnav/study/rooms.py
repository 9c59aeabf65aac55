"""Rooms nobody picked: seeded random scenarios under the paper's assumptions.

A room is drawn around the straight way from the start to the landmark, where an obstacle tests something:
the robot at the origin heading along +x, the landmark ``distance`` ahead at a bearing within ``bearing_deg``
and facing the robot, the camera panned towards it give or take ``pan_deg``, and ``obstacles`` cylinders
whose centres lie within ``lateral_m`` of the line from the start to the goal, each tall (it can hide the
landmark and stop the base) with probability ``tall`` or low (it only stops the base).  A draw is kept when
the scenario loader accepts it with no warning and it meets the assumptions of section 2.5.1 and 4:
obstacles more than 2 d+ apart, the start outside every ξ+, the goal pose outside every ξ+, the landmark
entirely in view and hidden by nothing at the start, and no tall obstacle within ``clear_px`` of the features
in the image there (by default :data:`START_OCCLUSION_PX`; nearer than D- the run starts in an occlusion
risk, as the paper's test 3 does, and ``clear_px`` = D+ asks for a start outside every Ξ+ of the image, as it
is outside every ξ+ of the floor).  Each room is written as ordinary scenario YAML, so
it reruns, plots and sweeps alone (``vnav run rooms/room_0_0007.yaml``).
"""

from __future__ import annotations

import math
import warnings
from collections import Counter
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from hybrid.errors import ModelError

from ..robot import Geometry
from ..scenario import Envelopes

#: the landmark and goal of every room: the paper's square target seen head-on from 2 m (section 4)
LANDMARK = {"height": 0.4, "size": 0.5}
GOAL_DISTANCE = 2.0
#: the default and least ``clear_px`` (px): twice the models' lost_px, below which Remark 1 stops the robot, so
#: that no run stops before it has moved (in a first study without any such rule 3 rooms of 100 stopped at
#: t = 0, an obstacle's border 0.01-0.46 px from the features)
START_OCCLUSION_PX = 1.0
#: draws tried for one room before the knobs are said to leave no room
ATTEMPTS = 2000


@dataclass(frozen=True)
class Knobs:
    """How hard the rooms are.  Ranges are ``(low, high)``, drawn uniformly."""

    obstacles: int = 3                      # cylinders per room
    radius_m: tuple = (0.15, 0.35)          # their radii
    tall: float = 0.5                       # share of tall ones (occlusion and collision)
    low_height_m: float = 0.1               # height of a low one: under the landmark's lowest corner
    tall_height_m: tuple = (0.7, 1.2)       # heights of a tall one: above the landmark's top
    lateral_m: float = 0.6                  # centres at most this far from the straight way start -> goal
    distance_m: tuple = (6.0, 9.0)          # landmark from the start
    bearing_deg: float = 15.0               # landmark bearing from the start heading, at most
    pan_deg: float = 15.0                   # initial pan off the landmark's direction, at most
    clear_px: float = START_OCCLUSION_PX    # tall obstacles farther than this from the features at the start, px
    t_end: float = 300.0                    # s: a mission that has not arrived by then is a timeout

    def problems(self) -> list[str]:
        """What no room can have, one line per knob (empty when the knobs are fine)."""
        found = []
        lowest, top = LANDMARK["height"] - LANDMARK["size"] / 2, LANDMARK["height"] + LANDMARK["size"] / 2
        if not (isinstance(self.obstacles, int) and not isinstance(self.obstacles, bool) and 0 <= self.obstacles <= 50):
            found.append(f"obstacles: a whole number from 0 to 50, got {self.obstacles!r}")
        for name in ("radius_m", "tall_height_m", "distance_m"):
            low, high = getattr(self, name)
            if not (0 < low <= high < math.inf):
                found.append(f"{name}: a range 0 < low <= high, got {low!r} {high!r}")
        if not 0 <= self.tall <= 1:
            found.append(f"tall: a share from 0 to 1, got {self.tall!r}")
        if not 0 < self.low_height_m < lowest:
            found.append(f"low_height_m: a low obstacle is under the landmark's lowest corner, {lowest:g} m, so "
                         f"between 0 and {lowest:g} m; got {self.low_height_m!r}")
        if self.tall > 0 and not self.tall_height_m[0] > top:
            found.append(f"tall_height_m: a tall obstacle rises above the landmark's top, {top:g} m; got "
                         f"{self.tall_height_m[0]!r}")
        if self.distance_m[0] <= GOAL_DISTANCE + 1.0:
            found.append(f"distance_m: the landmark must be more than {GOAL_DISTANCE + 1:g} m away (the goal is "
                         f"{GOAL_DISTANCE:g} m in front of it), got {self.distance_m[0]!r}")
        for name, limit in (("lateral_m", 5.0), ("bearing_deg", 60.0), ("pan_deg", 25.0)):
            value = getattr(self, name)
            if not 0 <= value <= limit:
                found.append(f"{name}: from 0 to {limit:g}, got {value!r}")
        if not START_OCCLUSION_PX <= self.clear_px <= 1000:
            found.append(f"clear_px: from {START_OCCLUSION_PX:g} px (twice the 0.5 px at which Remark 1 stops "
                         f"the robot) to 1000 px, got {self.clear_px!r}")
        if not 0 < self.t_end <= 36_000:
            found.append(f"t_end: a number of seconds from 0 to 36000, got {self.t_end!r}")
        return found


#: tries for one obstacle's place before the whole room is drawn again
PLACES = 200
#: margin (m) kept beyond each distance the assumptions bound, so that rounding to mm cannot break one
MARGIN = 0.01


def _place(rng, knobs: Knobs, bearing: float, along: float, placed: list, keep_clear: list):
    """A centre and radius for the next obstacle: within ``lateral_m`` of the way, more than 2 d+ from every
    obstacle ``placed`` and more than d+ from the bodies at ``keep_clear`` (the start, the goal); None after
    :data:`PLACES` tries."""
    d_plus, body = Envelopes().d_plus, Geometry().body_radius
    for _ in range(PLACES):
        s, offset = rng.uniform(0.8, along - 0.3), rng.uniform(-knobs.lateral_m, knobs.lateral_m)
        x = s * math.cos(bearing) - offset * math.sin(bearing)
        y = s * math.sin(bearing) + offset * math.cos(bearing)
        radius = rng.uniform(*knobs.radius_m)
        if all(math.hypot(x - o[0], y - o[1]) - radius - o[2] > 2 * d_plus + MARGIN for o in placed) and \
                all(math.hypot(x - p[0], y - p[1]) - radius - body > d_plus + MARGIN for p in keep_clear):
            return x, y, radius
    return None


def _draw(rng: np.random.Generator, knobs: Knobs) -> dict | None:
    """One candidate room as the fields of a scenario file (None: its obstacles found no place)."""
    bearing = math.radians(rng.uniform(-knobs.bearing_deg, knobs.bearing_deg))
    distance = rng.uniform(*knobs.distance_m)
    landmark = (distance * math.cos(bearing), distance * math.sin(bearing))
    # the base's centre at the goal: the camera GOAL_DISTANCE in front of the landmark, Dx + Cx ahead of it
    back = GOAL_DISTANCE + Geometry().Dx + Geometry().Cx
    goal = (landmark[0] - back * math.cos(bearing), landmark[1] - back * math.sin(bearing))
    pan = math.degrees(bearing) + rng.uniform(-knobs.pan_deg, knobs.pan_deg)
    placed = []
    for _ in range(knobs.obstacles):
        found = _place(rng, knobs, bearing, math.hypot(*goal), placed, [(0.0, 0.0), goal])
        if found is None:
            return None
        placed.append(found)
    obstacles = []
    for k, (x, y, radius) in enumerate(placed):
        tall = rng.uniform() < knobs.tall
        height = rng.uniform(*knobs.tall_height_m) if tall else knobs.low_height_m
        obstacles.append({"name": f"O{k + 1}", "x": round(x, 3), "y": round(y, 3), "radius": round(radius, 3),
                          "height": round(height, 3)})
    return {"start": {"x": 0.0, "y": 0.0, "theta_deg": 0.0, "pan_deg": round(pan, 2)},
            "landmark": {"x": round(landmark[0], 3), "y": round(landmark[1], 3), **LANDMARK,
                         "facing_deg": round(math.degrees(bearing) + 180.0, 2)},
            "obstacles": obstacles}


def room_text(name: str, fields_: dict, knobs: Knobs, seed: int, index: int) -> str:
    """The scenario file of a drawn room (YAML that the scenario loader reads back to the same numbers)."""
    def inline(mapping):
        return "{" + ", ".join(f"{k}: {v}" for k, v in mapping.items()) + "}"
    knob_text = ", ".join(f"{k}={v}" for k, v in asdict(knobs).items())
    lines = [f"name: {name}",
             "description: >",
             f"  Random room {index} of seed {seed} (vnav rooms), knobs: {knob_text}.",
             "robot:", f"  start: {inline(fields_['start'])}",
             f"landmark: {inline(fields_['landmark'])}",
             f"goal: {{distance: {GOAL_DISTANCE}}}",
             "obstacles:" + ("" if fields_["obstacles"] else " []")]
    lines += [f"  - {inline(ob)}" for ob in fields_["obstacles"]]
    lines.append(f"t_end: {knobs.t_end:g}")
    return "\n".join(lines) + "\n"


def _rejection(text: str, source: str, clear_px: float = START_OCCLUSION_PX):
    """Why a drawn room breaks the assumptions (a short reason, for counting), or None when it is valid."""
    from ..scenario import ScenarioWarning, load_scenario
    with warnings.catch_warnings():
        warnings.simplefilter("error", ScenarioWarning)
        try:
            scenario = load_scenario(source, text=text)
        except ScenarioWarning as warning:
            return "obstacles closer than 2 d+" if "2 d+" in str(warning) else "an obstacle inside d+ at the goal"
        except ModelError as error:
            message = str(error)
            if "hides" in message:
                return "the landmark hidden at the start"
            if "not entirely in view" in message:
                return "the landmark out of view at the start"
            return "the robot inside an obstacle at the start"
    d_plus, body = scenario.envelopes.d_plus, scenario.geometry.body_radius
    x, y = scenario.start[0], scenario.start[1]
    for ob in scenario.obstacles:
        if math.hypot(x - ob.x, y - ob.y) - ob.radius - body <= d_plus:
            return "the start inside an obstacle's ξ+"
    if nearest_occluder_px(scenario) <= clear_px:
        return f"a tall obstacle within {clear_px:g} px of the features at the start"
    return None


def nearest_occluder_px(scenario) -> float:
    """``d_occ`` (px) of the tall obstacle nearest to the features in the image at the start (inf: none in the
    image)."""
    from ..camera import project
    from ..robot import camera_pose
    from ..sensors import occlusion_candidates
    position, phi = camera_pose(np.array(scenario.start), scenario.geometry)
    _, Y, z = project(scenario.landmark.points(), position, phi, scenario.geometry.camera_height)
    lowest = float(np.min(scenario.landmark.points()[:, 2]))
    obstacles = [(ob.x, ob.y, ob.radius, ob.height) for ob in scenario.obstacles]
    found = [c.d_occ for c in occlusion_candidates(Y, z, obstacles, position, phi, scenario.camera.y_max, lowest)
             if c.source >= 0]
    return min(found, default=math.inf) * scenario.camera.focal_px


def generate(count: int, seed: int = 0, knobs: Knobs = Knobs()) -> list[tuple[str, str]]:
    """``count`` rooms as ``(name, scenario text)``; room ``i`` depends only on ``seed``, ``i`` and the knobs
    (numpy's generator seeded by ``[seed, i]``), so any room is drawn again alone.  A ValueError names the
    knobs that cannot give a valid room, with the reasons the draws failed."""
    problems = knobs.problems()
    if not (isinstance(count, int) and count >= 0):
        problems.insert(0, f"count: a whole number of rooms >= 0, got {count!r}")
    if not (isinstance(seed, int) and seed >= 0):
        problems.insert(0, f"seed: a whole number >= 0, got {seed!r}")
    if problems:
        raise ValueError("; ".join(problems))
    rooms = []
    for index in range(count):
        rng = np.random.default_rng([seed, index])
        reasons: Counter = Counter()
        name = f"room_{seed}_{index:04d}"
        for _ in range(ATTEMPTS):
            drawn = _draw(rng, knobs)
            if drawn is None:
                reasons["no place 2 d+ from the others and d+ from the start and the goal"] += 1
                continue
            text = room_text(name, drawn, knobs, seed, index)
            reason = _rejection(text, f"{name}.yaml", knobs.clear_px)
            if reason is None:
                rooms.append((name, text))
                break
            reasons[reason] += 1
        else:
            shown = ", ".join(f"{why} ({n})" for why, n in reasons.most_common(3))
            raise ValueError(f"no valid room in {ATTEMPTS} draws (room {index} of seed {seed}): {shown}; fewer or "
                             f"smaller obstacles (obstacles={knobs.obstacles}, radius_m={knobs.radius_m}), a "
                             f"wider lateral_m ({knobs.lateral_m}) or a longer distance_m ({knobs.distance_m}) "
                             f"leave room for them")
    return rooms


def write_rooms(rooms, folder) -> list[Path]:
    """Each room to ``folder/NAME.yaml`` (whole or absent: :func:`hybrid.outputs.write_text`)."""
    from hybrid.outputs import write_text
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, text in rooms:
        path = folder / f"{name}.yaml"
        write_text(path, text)
        paths.append(path)
    return paths


def knob_fields() -> dict:
    """Each knob's name and default, for the command line."""
    return {f.name: f.default for f in fields(Knobs)}
