"""Scenario files: the world a run takes place in (``vnav/models/scenarios/*.yaml``).

A scenario gives the robot's start, its geometry, the camera, the landmark,
the goal (desired camera pose), the obstacles, the envelopes and optional
gain overrides.  Loading checks it and explains each problem with
``FILE:LINE:COL`` like the framework's model errors.  Angles are written in
degrees in files and kept in radians in code.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hybrid.errors import Location, ModelError, elide
from hybrid.loader import builtin_path
from hybrid.outputs import FILE_NAME_RULE, is_file_name
from hybrid.yamlsource import LocatedDict, LocatedList, as_name, description_problem, kind_of, load_yaml

from .camera import Camera, Landmark, project
from .robot import Geometry
from hybrid.model import is_number

from .scenario_checks import SHOWN_WARNINGS, ScenarioWarning, check_world  # noqa: F401 - public here too
from .system import DEFAULT_GAINS, gain_problem

#: model parameters besides the gains that a scenario may set (``gains:``)
SCENARIO_PARAMS = {"goal_px", "eps_bord_px"}


@dataclass(frozen=True)
class Obstacle:
    """A vertical cylinder; ``height`` above the landmark's lowest point occludes."""

    name: str
    x: float
    y: float
    radius: float
    height: float

    @property
    def centre(self) -> np.ndarray:
        return np.array([self.x, self.y])


@dataclass(frozen=True)
class Envelopes:
    """``D-, D0, D+`` in pixels (image) and ``d-, d0, d+`` in metres (floor)."""

    D_minus: float = 50.0
    D_0: float = 100.0
    D_plus: float = 150.0
    d_minus: float = 0.3
    d_0: float = 0.5
    d_plus: float = 0.7


@dataclass(frozen=True)
class Scenario:
    name: str
    start: tuple  # (x, y, theta, pan), radians
    landmark: Landmark
    goal_distance: float
    obstacles: tuple = ()
    geometry: Geometry = field(default_factory=Geometry)
    camera: Camera = field(default_factory=Camera)
    envelopes: Envelopes = field(default_factory=Envelopes)
    gains: dict = field(default_factory=dict)
    sensing: str = "exact"
    sonar_noise: float = 0.0
    seed: int = 0
    t_end: float = 120.0
    description: str = ""
    source: str = "<scenario>"

    def goal_camera_pose(self) -> tuple[np.ndarray, float]:
        """The desired camera pose: ``goal_distance`` in front of the target, facing it."""
        position = np.array([self.landmark.x, self.landmark.y]) + self.goal_distance * self.landmark.normal
        return position, float(self.landmark.facing + np.pi)

    def goal_clearance(self, obstacle: "Obstacle") -> float:
        """Distance from the body to ``obstacle``'s surface with the camera at the goal (pan 0, camera on
        the base axis); below d+ collision avoidance would stay active at the end."""
        position, phi = self.goal_camera_pose()
        reach = self.geometry.Dx + self.geometry.Cx
        goal_m = position - reach * np.array([np.cos(phi), np.sin(phi)])
        return float(math.hypot(*(goal_m - obstacle.centre)) - obstacle.radius - self.geometry.body_radius)

    def desired_features(self):
        """``s*`` (normalized ``X, Y``) and depths ``z*`` of the landmark at the goal."""
        position, phi = self.goal_camera_pose()
        return project(self.landmark.points(), position, phi, self.geometry.camera_height)

    def with_gains(self, **gains) -> "Scenario":
        merged = dict(self.gains)
        merged.update(gains)
        return _replace(self, gains=merged)


def _replace(obj, **changes):
    from dataclasses import replace
    return replace(obj, **changes)


_SECTIONS = {"name", "description", "robot", "camera", "landmark", "goal", "obstacles", "envelopes", "gains",
             "sensing", "t_end", "allow_hidden_start"}


class _Fields:
    def __init__(self, source):
        self.source = source
        self.errors: list = []

    def where(self, mapping, key=None):
        if isinstance(mapping, (LocatedDict, LocatedList)):
            return mapping.where(key)
        return Location(self.source, 1, 1)

    def empty(self, parent):
        return LocatedDict(location=self.where(parent))

    def section(self, data, key, required=True):
        value = data.get(key)
        if value is None:
            if required:
                self.errors.append((self.where(data), f"missing section '{key}'"))
            return self.empty(data)
        if not isinstance(value, dict):
            self.errors.append((self.where(data, key), f"section '{key}' must be a mapping"))
            return self.empty(data)
        return value

    def unknown(self, mapping, allowed, what):
        import difflib
        for key in mapping:
            if key not in allowed:
                close = difflib.get_close_matches(str(key), sorted(allowed), n=1)
                hint = f"; did you mean '{close[0]}'?" if close else f"; allowed: {', '.join(sorted(allowed))}"
                where = mapping.where_key(key) if isinstance(mapping, LocatedDict) else self.where(mapping)
                self.errors.append((where, f"unknown field '{key}' in {what}{hint}"))

    def name(self, mapping, default: str, what: str) -> str:
        """The ``name`` field of ``mapping`` as text (a number as its digits), ``default`` without one."""
        value = mapping.get("name", default)
        name = as_name(value)
        if name is None:
            self.errors.append((self.where(mapping, "name"), f"{what}: 'name' must be text, got {kind_of(value)}"))
        return default if name is None else name

    def number(self, mapping, key, what, default=None, positive=False):
        if key not in mapping:
            if default is None:
                self.errors.append((self.where(mapping), f"{what}: missing field '{key}' (a number)"))
                return 0.0
            return float(default)
        value = mapping[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(_float(value)):
            self.errors.append((self.where(mapping, key), f"{what}: '{key}' must be a number, got "
                                                          f"{elide(value)}"))
            return float(default or 0.0)
        if positive and value <= 0:
            self.errors.append((self.where(mapping, key), f"{what}: '{key}' must be positive, got {value!r}"))
        return float(value)


def _float(value) -> float:
    """A YAML number as a float, an integer past the floats' range as inf (float() raises for it)."""
    try:
        return float(value)
    except OverflowError:
        return math.inf if value > 0 else -math.inf


#: the paper's scenarios and the study's, package data: ``vnav run test1`` names one (``vnav scenarios``)
SCENARIOS_DIR = Path(__file__).resolve().parent / "models" / "scenarios"


def builtin_scenarios() -> dict[str, Path]:
    """The scenarios that come with vnav, by name."""
    return {path.stem: path for path in sorted(SCENARIOS_DIR.glob("*.yaml"))}


def _robot(f, data) -> tuple:
    """``robot``: the start (x, y, θ, ϑ) and the geometry, with the geometry's section (for its errors)."""
    robot = f.section(data, "robot")
    f.unknown(robot, {"start", "geometry"}, "robot")
    start = f.section(robot, "start") if robot else f.empty(data)
    f.unknown(start, {"x", "y", "theta_deg", "pan_deg"}, "robot.start")
    x0 = (f.number(start, "x", "robot.start"), f.number(start, "y", "robot.start"),
          math.radians(f.number(start, "theta_deg", "robot.start", 0.0)),
          math.radians(f.number(start, "pan_deg", "robot.start", 0.0)))
    geo = f.section(robot, "geometry", required=False)
    f.unknown(geo, {"Dx", "Cx", "Cy", "camera_height", "body_radius"}, "robot.geometry")
    base = Geometry()
    geometry = Geometry(**{k: f.number(geo, k, "robot.geometry", getattr(base, k)) for k in
                           ("Dx", "Cx", "Cy", "camera_height", "body_radius")})
    return x0, geometry, geo


def _landmark(f, data) -> Landmark:
    """``landmark``: the square target, its lower edge above the floor."""
    lm = f.section(data, "landmark")
    f.unknown(lm, {"x", "y", "height", "size", "facing_deg"}, "landmark")
    landmark = Landmark(f.number(lm, "x", "landmark"), f.number(lm, "y", "landmark"),
                        f.number(lm, "height", "landmark", 0.4), f.number(lm, "size", "landmark", 0.3, positive=True),
                        math.radians(f.number(lm, "facing_deg", "landmark", 180.0)))
    if landmark.height - 0.5 * landmark.size < 0:
        f.errors.append((f.where(lm, "height"), f"landmark: its lower edge (height - size/2 = "
                                                f"{landmark.height - 0.5 * landmark.size:g} m) is below the floor; "
                                                f"'height' is the height of its centre"))
    return landmark


def _envelopes(f, data) -> tuple:
    """``envelopes``: the image and distance envelopes, with their two sections (for their errors)."""
    env = f.section(data, "envelopes", required=False)
    f.unknown(env, {"image_px", "distance_m"}, "envelopes")
    image = f.section(env, "image_px", required=False)
    dist = f.section(env, "distance_m", required=False)
    f.unknown(image, {"D_minus", "D_0", "D_plus"}, "envelopes.image_px")
    f.unknown(dist, {"d_minus", "d_0", "d_plus"}, "envelopes.distance_m")
    d = Envelopes()
    envelopes = Envelopes(*(f.number(image, k, "envelopes.image_px", getattr(d, k)) for k in ("D_minus", "D_0", "D_plus")),
                          *(f.number(dist, k, "envelopes.distance_m", getattr(d, k)) for k in ("d_minus", "d_0", "d_plus")))
    return envelopes, image, dist


def _obstacles(f, data) -> list:
    """``obstacles``: a list of cylinders, each with a name of its own."""
    obstacles = []
    raw = data.get("obstacles", []) or []
    if not isinstance(raw, list):
        f.errors.append((f.where(data, "obstacles"), "section 'obstacles' must be a list"))
        raw = []
    named = {}
    for i, item in enumerate(raw):
        if not isinstance(item, dict):
            f.errors.append((raw.where(i), "each obstacle must be a mapping {x, y, radius, height}"))
            continue
        f.unknown(item, {"name", "x", "y", "radius", "height"}, f"obstacle {i + 1}")
        name = f.name(item, f"O{i + 1}", f"obstacle {i + 1}")
        if name in named:   # messages and figures name obstacles: two of one name could not be told apart
            f.errors.append((f.where(item, "name"), f"obstacle {i + 1}: name {name!r} is obstacle {named[name]}'s "
                                                    f"already; give each obstacle its own"))
        named.setdefault(name, i + 1)
        obstacles.append(Obstacle(name, f.number(item, "x", f"obstacle {i + 1}"),
                                  f.number(item, "y", f"obstacle {i + 1}"),
                                  f.number(item, "radius", f"obstacle {i + 1}", positive=True),
                                  f.number(item, "height", f"obstacle {i + 1}", positive=True)))
    return obstacles


def _gains(f, data) -> dict:
    """``gains``: model parameters the scenario sets, each checked by the rule ``--set`` follows too."""
    gains = {}
    raw_gains = f.section(data, "gains", required=False)
    f.unknown(raw_gains, set(DEFAULT_GAINS) | SCENARIO_PARAMS, "gains")
    for key in raw_gains:
        if key in SCENARIO_PARAMS:
            gains[key] = f.number(raw_gains, key, "gains", positive=True)
        elif key in DEFAULT_GAINS:   # the rule of --set and of run(params=...) too
            gains[key] = f.number(raw_gains, key, "gains")
            problem = gain_problem(key, gains[key]) if key in raw_gains and is_number(raw_gains[key]) else None
            if problem:
                f.errors.append((f.where(raw_gains, key), f"gains: '{key}': {problem}"))
    return gains


def _sensing(f, data) -> tuple:
    """``sensing``: the collision sensing (exact or sonar), the sonar noise and its seed."""
    sensing = f.section(data, "sensing", required=False)
    f.unknown(sensing, {"collision", "noise_m", "seed"}, "sensing")
    mode = sensing.get("collision", "exact")
    if mode not in ("exact", "sonar"):
        f.errors.append((f.where(sensing, "collision"), f"sensing.collision must be 'exact' or 'sonar', got {mode!r}"))
    noise = f.number(sensing, "noise_m", "sensing", 0.0)
    if noise < 0:
        f.errors.append((f.where(sensing, "noise_m"), f"sensing: 'noise_m' is a standard deviation and must be "
                                                      f">= 0, got {noise!r}"))
    seed = f.number(sensing, "seed", "sensing", 0)
    if not is_seed(seed):
        f.errors.append((f.where(sensing, "seed"), f"sensing: 'seed' is {SEED_RULE}, got {seed:g}"))
    seed = int(seed) if is_seed(seed) else 0
    return mode, noise, seed


def _run_fields(f, data, source: str) -> tuple:
    """``t_end``, ``allow_hidden_start``, ``name`` and ``description``."""
    t_end = f.number(data, "t_end", "scenario", 120.0, positive=True)
    if not isinstance(data.get("allow_hidden_start", False), bool):
        f.errors.append((f.where(data, "allow_hidden_start"), "the scenario: 'allow_hidden_start' is true or false"))
    if t_end > MAX_T_END:
        f.errors.append((f.where(data, "t_end"), f"scenario: 't_end' is {t_end:g} s, more than {MAX_T_END:,} s (ten "
                                                 f"hours; the paper's missions take 100-200 s): give a shorter one"))
    name = f.name(data, Path(source).stem, "the scenario")
    if "name" in data and not is_file_name(name):   # figures are named after it
        f.errors.append((f.where(data, "name"), f"the scenario: 'name' {elide(name)} names its figure files; use "
                                                f"{FILE_NAME_RULE}"))
    description, problem = data.get("description"), description_problem(data.get("description"))
    if problem:
        f.errors.append((f.where(data, "description"), problem))
    return t_end, name, description or ""


def load_scenario(path: str | Path, text: str | None = None) -> Scenario:
    """Load and check a scenario file, or a built-in scenario named without a path or suffix (``"test1"``,
    :func:`builtin_scenarios`) when no such file exists.

    Raises
    ------
    ModelError
        With ``FILE:LINE:COL`` for a missing or mistyped field, a robot
        starting inside or touching an obstacle, a landmark not entirely in
        view at the start, or envelopes out of order.

    Warns
    -----
    ScenarioWarning
        When two obstacles are closer than ``2 d+`` (section 2.5.1).
    """
    if text is None:
        path = builtin_path(path, builtin_scenarios, "scenario")
    source = str(path)
    data = load_yaml(source, text)
    f = _Fields(source)
    if not isinstance(data, dict):
        raise ModelError("a scenario must be a YAML mapping", Location(source, 1, 1))
    f.unknown(data, _SECTIONS, "the scenario")

    x0, geometry, geo = _robot(f, data)
    cam = f.section(data, "camera", required=False)
    f.unknown(cam, {"focal_px", "width_px"}, "camera")
    camera = Camera(f.number(cam, "focal_px", "camera", Camera.focal_px),
                    f.number(cam, "width_px", "camera", Camera.width_px))
    landmark = _landmark(f, data)
    goal = f.section(data, "goal")
    f.unknown(goal, {"distance"}, "goal")
    goal_distance = f.number(goal, "distance", "goal", positive=True)
    envelopes, image, dist = _envelopes(f, data)
    sections = {"robot.geometry": geo, "camera": cam, "envelopes.image_px": image, "envelopes.distance_m": dist}
    for section, key, message in setting_problems(geometry, camera, envelopes):
        f.errors.append((f.where(sections[section], key), f"{section}: {message}"))
    obstacles = _obstacles(f, data)
    gains = _gains(f, data)
    mode, noise, seed = _sensing(f, data)
    t_end, name, description = _run_fields(f, data, source)
    if f.errors:
        raise ModelError(diagnostics=f.errors)

    scenario = Scenario(name, x0, landmark, goal_distance, tuple(obstacles),
                        geometry, camera, envelopes, gains, mode, noise, seed, t_end,
                        description, source)
    check_world(scenario, data, f)
    return scenario


#: the settings of a scenario's robot, camera and envelopes that ``--set NAME=VALUE`` may change (a model
#: parameter of the same name): their section, the dataclass field, and the rule each value must keep
SETTINGS = {
    "Dx": ("robot.geometry", "geometry"), "Cx": ("robot.geometry", "geometry"), "Cy": ("robot.geometry", "geometry"),
    "camera_height": ("robot.geometry", "geometry"), "body_radius": ("robot.geometry", "geometry"),
    "focal_px": ("camera", "camera"), "width_px": ("camera", "camera"),
    **{k: ("envelopes.image_px", "envelopes") for k in ("D_minus", "D_0", "D_plus")},
    **{k: ("envelopes.distance_m", "envelopes") for k in ("d_minus", "d_0", "d_plus")},
}
#: (name, test, what it must be): a value failing its test makes the camera or the robot meaningless
#: (a focal length of 1e-300 px sees every point at the image centre and reports the goal reached at t = 0)
RULES = (
    ("Dx", lambda v: v != 0, "Dx must not be 0 (J_r is singular, det J_r = Dx)"),
    ("body_radius", lambda v: v >= 0, "'body_radius' must be >= 0 (0: a point robot)"),
    ("camera_height", lambda v: v > 0, "'camera_height' is the camera's height above the floor and must be positive"),
    ("focal_px", lambda v: v >= 1, "'focal_px' is the focal length in pixels: at least 1 (a real camera's is "
                                   "hundreds)"),
    ("width_px", lambda v: v >= 2, "'width_px' is the image width in pixels: at least 2"),
    *((k, lambda v: v > 0, f"'{k}' must be positive") for k in ("D_minus", "D_0", "D_plus", "d_minus", "d_0", "d_plus")),
)


def setting_problems(geometry: Geometry, camera: Camera, envelopes: Envelopes) -> list[tuple[str, str, str]]:
    """``(section, field, message)`` for each value of the robot, the camera and the envelopes that breaks
    :data:`RULES` or an order the envelopes need: the one check a scenario file and ``--set`` both go
    through."""
    parts = {"geometry": geometry, "camera": camera, "envelopes": envelopes}
    problems = []
    for name, test, rule in RULES:
        section, part = SETTINGS[name]
        value = getattr(parts[part], name)
        if not test(value):
            problems.append((section, name, f"{rule}, got {value:g}"))
    e = envelopes
    if not e.D_minus < e.D_0 < e.D_plus:
        problems.append(("envelopes.image_px", "D_0", "need D_minus < D_0 < D_plus"))
    elif e.D_plus >= camera.width_px / 2:
        problems.append(("envelopes.image_px", "D_plus", f"D_plus ({e.D_plus:g} px) must be less than half the "
                                                         f"image width ({camera.width_px / 2:g} px): no feature "
                                                         f"could ever be out of the occlusion envelope"))
    if not e.d_minus < e.d_0 < e.d_plus:
        problems.append(("envelopes.distance_m", "d_0", "need d_minus < d_0 < d_plus"))
    return problems


#: the fields of a scenario's geometry that ``--set OWNER.FIELD=VALUE`` may change: an obstacle's (by its
#: name) and the landmark's; those that must be positive
GEOMETRY_FIELDS = {"obstacle": ("x", "y", "radius", "height"), "landmark": ("x", "y", "height", "size")}
POSITIVE_FIELDS = {"radius", "height", "size"}


def is_geometry_setting(name: str) -> bool:
    """Whether ``name`` is of the form ``OWNER.FIELD`` (``O1.x``, ``landmark.y``): a setting of the scenario's
    geometry, checked against the scenario itself (:func:`with_settings`)."""
    return isinstance(name, str) and name.count(".") == 1


def is_scenario_setting(name: str) -> bool:
    """Whether ``--set NAME=...`` changes the scenario itself (its robot, camera, envelopes or geometry: what
    :func:`with_settings` takes) rather than a parameter of the model alone."""
    return name in SETTINGS or is_geometry_setting(name)


def _with_geometry(scenario: Scenario, name: str, value: float, origin: str) -> Scenario:
    owner, field_name = name.split(".")
    if owner == "landmark":
        if field_name not in GEOMETRY_FIELDS["landmark"]:
            raise ValueError(f"{origin} {name}: the landmark's fields are {', '.join(GEOMETRY_FIELDS['landmark'])}")
        part = {"landmark": _replace(scenario.landmark, **{field_name: value})}
    else:
        names = [ob.name for ob in scenario.obstacles]
        if owner not in names:
            raise ValueError(f"{origin} {name}: {scenario.source} has no obstacle {owner!r} (its obstacles: "
                             f"{', '.join(names) or 'none'}; or landmark.FIELD)")
        if field_name not in GEOMETRY_FIELDS["obstacle"]:
            raise ValueError(f"{origin} {name}: an obstacle's fields are {', '.join(GEOMETRY_FIELDS['obstacle'])}")
        part = {"obstacles": tuple(_replace(ob, **{field_name: value}) if ob.name == owner else ob
                                   for ob in scenario.obstacles)}
    if field_name in POSITIVE_FIELDS and not value > 0:
        raise ValueError(f"{origin} {name}: '{field_name}' must be positive, got {value:g}")
    return _replace(scenario, **part)


def with_settings(scenario: Scenario, values: dict, origin: str = "--set") -> Scenario:
    """``scenario`` with some of its :data:`SETTINGS` changed (``{"body_radius": 0.3}``), or of its geometry
    (``{"O1.x": 2.5, "landmark.y": 0.2}``: :func:`is_geometry_setting`), checked as the file's values are: by
    :func:`setting_problems` and the start's checks (in view, outside every obstacle, not hidden).  A
    ValueError names ``origin`` and the value otherwise."""
    if not values:
        return scenario
    changes: dict = {}
    for name, value in values.items():
        if not is_number(value) or not math.isfinite(value):
            raise ValueError(f"{origin} {name}: must be a finite number, got {elide(value)}")
        if is_geometry_setting(name):
            continue
        part = SETTINGS[name][1]
        changes[part] = _replace(changes.get(part, getattr(scenario, part)), **{name: float(value)})
    changed = _replace(scenario, **changes)
    for name, value in values.items():
        if is_geometry_setting(name):
            changed = _with_geometry(changed, name, float(value), origin)
    shown = " ".join(f"{n}={v:g}" for n, v in values.items())
    problems = setting_problems(changed.geometry, changed.camera, changed.envelopes)
    if problems:
        raise ValueError("; ".join(f"{origin} {shown}: {section}: {message}" for section, _, message in problems))
    try:
        check_world(changed, LocatedDict(), _Fields(scenario.source))
    except ModelError as exc:
        raise ValueError("; ".join(f"{origin} {shown}: {message}" for _, message in exc.diagnostics)) from None
    return changed


#: the longest mission a scenario may ask for, s: ten hours, 180 000 checks of the guards at vnav's spacing of
#: 0.2 s (vnav.runner.GUARD_SPACING), and no one's robot runs longer on one battery
MAX_T_END = 36_000


#: what the seed of the sonar noise must be (numpy's generators take no other), in the scenario and in --set
SEED_RULE = "the noise's seed, a whole number >= 0"


def is_seed(value: float) -> bool:
    return math.isfinite(value) and value >= 0 and value == int(value)
