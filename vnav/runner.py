"""Running a strategy on a scenario through the hybrid engine."""

from __future__ import annotations

import difflib
import math
import warnings
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from hybrid import ModelWarning, load_model
from hybrid.model import is_number

from .scenario import SCENARIO_PARAMS, SEED_RULE, Scenario, is_geometry_setting, is_scenario_setting, is_seed, \
    load_scenario, with_settings
from .system import DEFAULT_GAINS, gain_problem

#: the package's models and the paper's scenarios: package data, found wherever vnav is installed
MODELS = Path(__file__).resolve().parent / "models"
STRATEGIES = {
    "convex": MODELS / "vnav_convex.yaml",
    "dynamical": MODELS / "vnav_dynamical.yaml",
    "dynamical2": MODELS / "vnav_dynamical_order2.yaml",
}
CONTROLLERS = {name: MODELS / "controllers" / f"{name}.yaml" for name in ("vs", "oa", "ca")}

#: solver settings of the vnav runs: DOP853 at rtol 1e-9 with no bound on the step puts every switching instant
#: of the paper's tests within 1e-5 s of the converged ones (DOP853 at 1e-11) in about 200 steps a mission;
#: RK45 at 1e-7 with 50 ms steps, the settings before, took 2800 steps and was 2 ms off in test 2
#: (docs/performance.md, "The solver settings")
SOLVER = {"method": "DOP853", "rtol": 1e-9, "atol": 1e-11, "max_step": math.inf}
#: chattering between controllers is Zeno behaviour at the scale of the robot:
#: 50 events within 10 ms stop the run
ZENO = {"zeno_events": 50, "zeno_window": 0.01}
#: the guards are checked at the solver's step ends and at most GUARD_SPACING s apart inside its steps (which
#: grow to 15 s in the visual-servoing tail): an excursion of a guard longer than 0.2 s (5 cm of travel at
#: v_r) is found whatever the steps; the points per step alone (hybrid's default 10) would leave 1.4 s
#: between checks there (docs/framework.md, "Guards faster than the flow")
GUARD_SAMPLES = 0
GUARD_SPACING = 0.2
#: the sonar ring fires every 40 ms (16 sensors in turn); with noise each firing draws new readings
SONAR_PERIOD = 0.04
#: hysteresis of the tracked sonar with noise of std sigma: at least SONAR_MARGIN_SIGMAS * sigma, so that two
#: sensors at the same distance swap by noise alone at a firing with probability P(N(0, 2 sigma^2) > 3 sigma)
#: = 1.7 % (24 % with the models' 1 cm at sigma = 1 cm; docs/theory.md, "The hysteresis follows the noise")
SONAR_MARGIN_SIGMAS = 3.0


def sonar_margin(noise: float, floor: float) -> float:
    """The hysteresis (m) of the tracked sonar for readings with noise of std ``noise`` (m), ``floor`` at
    least (the model's ``sonar_margin_m``)."""
    return max(float(floor), SONAR_MARGIN_SIGMAS * float(noise))


def scenario_params(scenario: Scenario) -> dict:
    """The model parameters a scenario sets: geometry, world, envelopes, gains."""
    X, Y, z = scenario.desired_features()
    env = scenario.envelopes
    g = scenario.geometry
    params = {
        "Dx": g.Dx, "Cx": g.Cx, "Cy": g.Cy, "camera_height": g.camera_height, "body_radius": g.body_radius,
        "focal_px": scenario.camera.focal_px, "width_px": scenario.camera.width_px,
        "landmark": [float(v) for v in scenario.landmark.points().reshape(-1)],
        "s_star": [float(v) for v in np.column_stack([X, Y]).reshape(-1)],
        "z_star": [float(v) for v in z],
        "obstacles": [float(v) for ob in scenario.obstacles for v in (ob.x, ob.y, ob.radius, ob.height)],
        "D_minus": env.D_minus, "D_0": env.D_0, "D_plus": env.D_plus,
        "d_minus": env.d_minus, "d_0": env.d_0, "d_plus": env.d_plus,
        "sonar": 1.0 if scenario.sensing == "sonar" else 0.0, "sonar_noise": scenario.sonar_noise,
        "sonar_period": SONAR_PERIOD if scenario.sensing == "sonar" and scenario.sonar_noise > 0 else 0.0,
        "seed": float(scenario.seed),
    }
    for key, value in scenario.gains.items():
        if key not in DEFAULT_GAINS and key not in SCENARIO_PARAMS:
            raise ValueError(f"{scenario.source}: unknown gain {key!r}; gains are {sorted(DEFAULT_GAINS)}")
        params[key] = value
    return params


def initial_values(scenario: Scenario) -> dict:
    x, y, theta, pan = scenario.start
    return {"x": x, "y": y, "theta": theta, "pan": pan, "l": 0.0}


#: models loaded in this process, by file and the file's modification time and size: a command loads its model
#: several times (to check --set names, then to run), a sweep once per run; the automaton is not changed by a
#: run (its compiled programs are made once and kept in it)
_LOADED: dict = {}


def load(path):
    """The automaton of a model file, loaded once per process while the file is unchanged."""
    path = Path(path)
    try:
        stat = path.stat()
        key = (str(path.resolve()), stat.st_mtime_ns, stat.st_size)
    except OSError:
        key = None
    model = _LOADED.get(key) if key is not None else None
    if model is None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ModelWarning)
            model = load_model(path)
        if key is not None:
            _LOADED[key] = model
    return model


def strategy_model(strategy: str) -> Path:
    """The YAML model of a strategy (convex, dynamical, dynamical2) or of one controller alone."""
    table = {**STRATEGIES, **CONTROLLERS}
    if not isinstance(strategy, str) or strategy not in table:
        raise ValueError(f"unknown strategy {strategy!r}; choose one of {sorted(table)}")
    return table[strategy]


def check_params(params, model, path) -> None:
    """ValueError naming every key of ``params`` that is not a parameter of ``model`` (loaded from
    ``path``), with the nearest parameter name when there is one, or whose value is out of its range
    (:func:`check_values`)."""
    if params is not None and not isinstance(params, Mapping):
        raise ValueError(f"params: a mapping of parameter names to values, got {params!r}")
    # OWNER.FIELD names the scenario's geometry (O1.x): checked against the scenario when it is applied
    unknown = sorted(name for name in set(params or {}) - set(model.params) if not is_geometry_setting(name))
    if unknown:
        hints = [f"{name!r}" + (f" (did you mean {close[0]!r}?)" if (close := difflib.get_close_matches(
            name, list(model.params), n=1)) else "") for name in unknown]
        raise ValueError(f"{', '.join(hints)}: not a parameter of {Path(path).name}")
    derived = sorted(set(params or {}) & DERIVED)
    if derived:
        raise ValueError(f"{', '.join(map(repr, derived))}: made from the scenario ({DERIVED_FROM}); change the "
                         f"scenario file instead")
    check_values(params)


#: model parameters computed from a scenario's sections, which a value alone cannot replace consistently
DERIVED = {"landmark", "s_star", "z_star", "obstacles"}
DERIVED_FROM = "its landmark, goal and obstacles sections"


def split_settings(scenario: Scenario, params: dict | None) -> tuple[Scenario, dict]:
    """``params`` split into the scenario's own settings (geometry, camera, envelopes), applied to
    ``scenario`` and checked as its file is (:func:`vnav.scenario.with_settings`), and the other model
    parameters."""
    params = dict(params or {})
    own = {name: params.pop(name) for name in list(params) if is_scenario_setting(name)}
    return with_settings(scenario, own), params


#: model parameters of the run's settings that take only some numbers: (what they must be, the test)
SETTINGS = {
    "sonar": ("a flag, 1 (the sonar ring) or 0 (exact distances)", lambda v: v in (0, 1)),
    "seed": (SEED_RULE, is_seed),
    "sonar_noise": ("a standard deviation, >= 0 m", lambda v: v >= 0),
    "sonar_period": ("a period, >= 0 s (0: the noise drawn once)", lambda v: v >= 0),
    "hold": ("the hold period, >= 0 s (0: continuous control)", lambda v: v >= 0),
}


def check_values(params) -> None:
    """ValueError naming a value of ``params`` that no run can use: nan, or a gain that is not finite and
    > 0 (λ, τ, k, v_r; the secondary-task gains β and the damping may be 0), as a scenario's ``gains`` are
    checked (``vnav.scenario``), or a setting of :data:`SETTINGS` out of its range.  Other parameters may be
    infinite (``leave_ramp_s=inf``: eq (19) alone)."""
    for name, value in (params or {}).items():
        if not is_number(value):
            continue
        problem = gain_problem(name, value) if name in DEFAULT_GAINS else (
            f"must be a finite number, got {value!r}" if value != value else None)
        if problem:
            raise ValueError(f"{name!r}: {problem}")
        if name in SETTINGS:
            rule, allowed = SETTINGS[name]
            if not allowed(value):
                raise ValueError(f"{name!r}: {rule}, got {value!r}")


def run(scenario: Scenario | str | Path, strategy: str = "dynamical", *, hold: float | None = None,
        t_end: float | None = None, model_path=None, params: dict | None = None, progress: bool = False,
        **options):
    """Simulate ``strategy`` (convex, dynamical, dynamical2, or vs/oa/ca alone) on a scenario.

    Parameters
    ----------
    hold : float, optional
        Sampling period of a zero-order hold on the control (the paper's 0.1 s);
        continuous control when omitted.

    Returns
    -------
    (Scenario, hybrid.Trace)
    """
    if hold is not None and not (is_number(hold) and math.isfinite(hold) and hold >= 0):
        raise ValueError(f"hold: the hold period must be a number of seconds >= 0 (0 or None: continuous "
                         f"control), got {hold!r}")
    if t_end is not None and not (is_number(t_end) and math.isfinite(t_end) and t_end > 0):
        raise ValueError(f"t_end must be a positive number of seconds (None: the scenario's), got {t_end!r}")
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    path = strategy_model(strategy) if model_path is None else model_path
    model = load(path)
    check_params(params, model, path)
    scenario, params = split_settings(scenario, params)
    merged = scenario_params(scenario)
    merged["hold"] = float(hold or 0.0)
    if scenario.sensing == "sonar" and "sonar_margin_m" in model.params:
        merged["sonar_margin_m"] = sonar_margin(scenario.sonar_noise, model.params["sonar_margin_m"])
    merged.update(params)
    merged = {k: v for k, v in merged.items() if k in model.params}
    solver = dict(SOLVER)
    solver.update(ZENO)
    solver["guard_samples"], solver["guard_spacing"] = GUARD_SAMPLES, GUARD_SPACING
    solver.update(options)
    from hybrid import simulate   # the engine (and scipy) when a run is made, not when the module is
    trace = simulate(model, scenario.t_end if t_end is None else t_end, params=merged, initial=initial_values(scenario),
                     progress=progress, **solver)
    return scenario, trace
