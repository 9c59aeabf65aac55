"""Numbers that say how a run went (the metrics JSON of ``vnav run``)."""

from __future__ import annotations

import math

import numpy as np

from . import episodes


#: the tag of the transitions that change the control law (``tags: [switch]`` in the models): a change of
#: controller, of the mix of eq (17)-(19), or of the obstacle or sonar the law acts on; not a sample, a firing
#: of the sonar ring or bookkeeping of a flag
SWITCH_TAG = "switch"
TERMINALS = {"arrived": "arrived", "occlusion_stop": "occlusion_unavoidable", "collided": "collision"}
#: speed (m/s) below which the sign of v does not count for manoeuvres
MANOEUVRE_SPEED = 0.01
#: the step of the uniform grid the metrics are computed on (s)
GRID_DT = 0.01
#: a run succeeds with its final feature error below this (px), among other conditions
SUCCESS_ERROR_PX = 1.0
#: |δ| (m) and |α| (rad) within which the robot is on ξ0 and moving along it (eq 9's goal (0, 0))
XI0_TOLERANCE_M = 0.02
XI0_ALPHA_RAD = 0.1
#: parameters that shape the sequencing, as counted in section 4.2
PARAMETERS = {
    "convex": {"gains": 3, "flags": 3, "switching_functions": 2, "distances": 6, "total": 14},
    "dynamical": {"gains": 2, "flags": 4, "distances": 3, "total": 9},
}


def count_manoeuvres(v) -> int:
    """Reversals of the linear velocity between real motions (``|v| > MANOEUVRE_SPEED``).

    A creep through zero (a start from rest, numerical noise) does not count.

    >>> count_manoeuvres([0.0, -0.005, 0.2, 0.1, -0.05, -0.02, 0.1])
    2
    """
    v = np.asarray(v, dtype=float)
    moving = v[np.abs(v) > MANOEUVRE_SPEED]
    return int(np.sum(np.diff(np.sign(moving)) != 0)) if len(moving) > 1 else 0


def is_switch(event) -> bool:
    """An event that changes the control law: its transition is tagged :data:`SWITCH_TAG`; in a model of one's
    own that tags none of its transitions, a change of mode (not from ``start``)."""
    if event.tags:
        return SWITCH_TAG in event.tags
    return event.source != event.target and event.source != "start"


def _boundaries(trace):
    """For each event instant: the last sample before and the first after."""
    segments = [s for s in trace.segments if len(s.t)]
    pairs = {}
    for before, after in zip(segments, segments[1:]):
        if after.t0 == before.t1:
            pairs[before.t1] = (before, after)
    return pairs


def _qdot(trace, segment, t: float, x) -> np.ndarray:
    ns = trace.namespace(segment.mode, t, x, segment.discrete)
    return np.asarray(ns["qdot"], dtype=float)


def _rate_points(segment, t: float, side: int) -> tuple | None:
    """``(points, h)``: the three points ``(segment, t', x(t'))`` of a one-sided second-order difference of q̇
    at ``t`` within ``segment`` (``side`` +1: from the right, -1: from the left) and its step ``h``; None for a
    segment of no duration."""
    length = segment.t1 - segment.t0
    if length <= 0:
        return None
    h = min(1e-3, length / 4)
    times = [t + k * side * h for k in range(3)]
    states = segment.at_many(times)   # one call of the dense output (a run at the stiff gains has 900 switches)
    return [(segment, tk, xk) for tk, xk in zip(times, states)], h


def _switch_rows(trace) -> list[dict]:
    """A row per switch of the control law; an instantaneous chain (e.g. ca -> vs -> oa) is one switch from the
    first mode to the last."""
    rows = []
    for event in trace.events:
        if not is_switch(event):
            continue
        if rows and rows[-1]["t"] == event.t:
            rows[-1]["to"] = event.target
            rows[-1]["name"] += "+" + event.name
            continue
        rows.append({"t": float(event.t), "from": event.source, "to": event.target, "name": event.name})
    return rows


def switch_jumps(trace, vectorized: bool = True) -> list[dict]:
    """``|q̇(t_s+) - q̇(t_s-)|`` at every switch of the control law, and with continuous control (no
    zero-order hold) the jump of the acceleration ``|q̈(t_s+) - q̈(t_s-)|`` (dynamical sequencing is
    continuous at first order only, section 4.2), by one-sided differences of q̇ on the dense output.  Every
    q̇ needed is evaluated in one pass over arrays (:func:`vnav.study.grid.laws_at`; ``vectorized=False``: point
    by point, the reference)."""
    pairs = _boundaries(trace)
    rows = _switch_rows(trace)
    points, wanted = [], []   # the points at which q̇ is needed, and per row where they are in points
    for row in rows:
        if row["t"] not in pairs or row["to"] in TERMINALS:
            wanted.append(None)
            continue
        before, after = pairs[row["t"]]
        ends = [(after, after.t[0], after.x[0]), (before, before.t[-1], before.x[-1])]
        rates = [None, None]
        if not trace.params.get("hold"):
            rates = [_rate_points(before, row["t"], -1), _rate_points(after, row["t"], +1)]
        start = len(points)
        points += ends + [p for rate in rates if rate is not None for p in rate[0]]
        wanted.append((start, rates))
    from .grid import laws_at
    laws = laws_at(trace, points) if points and vectorized else [None] * len(points)
    qdot = [law if law is not None else _qdot(trace, *point) for law, point in zip(laws, points)]
    for row, where in zip(rows, wanted):
        if where is None:
            continue
        start, rates = where
        row["jump"] = float(np.linalg.norm(qdot[start] - qdot[start + 1]))
        if rates[0] is not None and rates[1] is not None:
            (_, h_left), (_, h_right) = rates
            f = qdot[start + 2:start + 8]
            left = -(-3.0 * f[0] + 4.0 * f[1] - f[2]) / (2.0 * h_left)
            right = (-3.0 * f[3] + 4.0 * f[4] - f[5]) / (2.0 * h_right)
            row["accel_jump"] = float(np.linalg.norm(right - left))
    return rows


def _grid_values(trace, dt, wanted, vectorized: bool = True):
    """What the metrics and the figures read on the uniform grid (:func:`vnav.study.grid.grid_values`)."""
    from .grid import grid_values
    return grid_values(trace, dt, wanted, vectorized)


def _uniform(trace, dt=0.01):
    """Samples of t, state, q̇, mode and (μ_occ, μ_coll) on a uniform grid."""
    grid, states, modes, values = _grid_values(trace, dt, ("qdot", "mu"))
    return grid, states, values["qdot"], modes, values["mu"]


def _rms(values):
    """Root mean square, None for no samples."""
    return float(np.sqrt(np.mean(np.square(values)))) if len(values) else None


def active_controller(mode: str, mu_occ: float, mu_coll: float) -> str:
    if mode in ("vs", "oa", "ca"):
        return mode
    if mode != "navigate":
        return mode
    if mu_coll >= 1:
        return "ca"
    if mu_coll <= 0 and mu_occ <= 0:
        return "vs"
    if mu_coll <= 0 and mu_occ >= 1:
        return "oa"
    return "blend"


def active_controllers(modes, mus) -> np.ndarray:
    """:func:`active_controller` at every sample (``modes`` a list, ``mus`` rows of (μ_occ, μ_coll))."""
    modes = np.asarray(modes, dtype=object)
    mus = np.asarray(mus, dtype=float).reshape(len(modes), 2)
    mu_occ, mu_coll = mus[:, 0], mus[:, 1]
    blended = np.select([mu_coll >= 1, (mu_coll <= 0) & (mu_occ <= 0), (mu_coll <= 0) & (mu_occ >= 1)],
                        ["ca", "vs", "oa"], "blend").astype(object)
    return np.where(modes == "navigate", blended, modes)


def _deepest_avoidance(delta, active):
    """``|δ|`` from the largest ``|δ|`` of the avoidance that holds it to that avoidance's end
    (``active`` marks the samples where ``q̇_ca`` acts; an avoidance is a run of active samples)."""
    delta, active = np.abs(np.asarray(delta, dtype=float)), np.asarray(active, dtype=bool)
    idx = np.flatnonzero(active)
    if not len(idx):
        return None
    episodes = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
    episode = max(episodes, key=lambda ep: float(np.max(delta[ep])))
    d = delta[episode]
    return d[int(np.argmax(d)):]


def _first_below(values, level, dt):
    below = np.flatnonzero(values <= level)
    return float(below[0] * dt) if len(below) else None


def half_return_time(delta, active, dt: float):
    """Time from the largest ``|δ|`` of an avoidance to ``|δ|`` half of it, in the same avoidance.

    How fast the robot is brought back towards ξ0 (section 4, first test).
    None when nothing was avoided or ``|δ|`` never halved before the
    avoidance ended.

    >>> half_return_time([0.0, 0.1, 0.4, 0.3, 0.2, 0.1], [False, True, True, True, True, True], 0.5)
    1.0
    """
    d = _deepest_avoidance(delta, active)
    return None if d is None else _first_below(d, 0.5 * d[0], dt)


def back_on_envelope_time(delta, active, dt: float, tolerance: float = XI0_TOLERANCE_M):
    """Time from the largest ``|δ|`` of an avoidance until ``|δ| <= tolerance`` (the robot is back
    on ξ0), in the same avoidance; None when the avoidance ends first.

    >>> back_on_envelope_time([0.3, 0.2, 0.1, 0.01], [True] * 4, 0.5, 0.02)
    1.5
    """
    d = _deepest_avoidance(delta, active)
    return None if d is None else _first_below(d, tolerance, dt)


def on_envelope(delta, alpha, active, tolerance: float = XI0_TOLERANCE_M, alpha_tolerance: float = XI0_ALPHA_RAD):
    """Samples where the robot follows ξ0 while ``q̇_ca`` acts: the path-following errors of eq (9)
    are near their goal ``(δ, α) = (0, 0)`` — on the envelope and along it, not crossing it.

    >>> on_envelope([0.0, 0.01, 0.01, 0.3], [0.0, 0.5, 0.05, 0.0], [True, True, True, True]).tolist()
    [True, False, True, False]
    """
    delta, alpha = np.abs(np.asarray(delta, dtype=float)), np.abs(np.asarray(alpha, dtype=float))
    return np.asarray(active, dtype=bool) & (delta <= tolerance) & (alpha <= alpha_tolerance)


def stop_cause(trace) -> tuple[str | None, str | None]:
    """For a run that stopped on Remark 1: what the features came within ``lost_px`` of (``obstacle``: a tall
    obstacle's silhouette; ``image side``: the edge of the image) and the controller in force then
    (:func:`active_controller`); (None, None) for any other end."""
    if trace.final_mode != "occlusion_stop":
        return None, None
    before = [seg for seg in trace.segments if seg.mode != "occlusion_stop" and len(seg.t)]
    if not before:
        return None, None
    seg = before[-1]
    ns = trace.namespace(seg.mode, seg.t1, seg.x[-1], seg.discrete)
    from .. import model as functions
    danger = "obstacle" if functions.occluder(ns) >= 0 else "image side"
    mu = (float(ns["mu_occ"]), float(ns["mu_coll"])) if "mu_occ" in ns else (math.nan, math.nan)
    return danger, active_controller(seg.mode, *mu)


def run_metrics(scenario, trace, strategy: str, dt: float = GRID_DT, vectorized: bool = True) -> dict:
    """The metrics of one run (see ``docs/results.md`` for their meaning); ``vectorized=False`` evaluates the
    model point by point on the grid (:func:`vnav.study.grid.grid_values`), the reference the fast pass is tested
    against."""
    # one pass over the grid; its last point is the end of the run
    grid, states, modes, values = _grid_values(trace, dt, ("qdot", "mu", "clearance", "occluded", "path"),
                                               vectorized)
    controls, mus = values["qdot"], values["mu"]
    clearance, occluded = values["clearance"], values["occluded"]
    delta, alpha = values["path"].T
    final_seg = trace.segments[-1]
    ns_final = trace.namespace(final_seg.mode, final_seg.t1, final_seg.x[-1], final_seg.discrete)
    final_error = float(ns_final["feature_error_px"])
    status, collision = _status(scenario, trace, clearance)
    occlusion = bool(np.any(np.array(occluded) > 0))
    danger, controller = stop_cause(trace)
    active = active_controllers(modes, mus)
    in_ca = (active == "ca") | ((active == "blend") & (mus[:, 1] > 0))
    return {
        "scenario": scenario.name,
        "strategy": strategy,
        "hold_s": float(trace.params.get("hold", 0.0)),
        "sensing": scenario.sensing,
        "sonar_noise_m": scenario.sonar_noise if scenario.sensing == "sonar" else None,
        "sonar_margin_m": trace.params.get("sonar_margin_m") if scenario.sensing == "sonar" else None,
        "success": bool(status == "arrived" and not collision and not occlusion and final_error < SUCCESS_ERROR_PX),
        "status": status,
        "engine_status": trace.status,
        "message": trace.message,
        "collision": collision,
        "occlusion": occlusion,
        # null in a room without obstacles: there is no distance to report (the model's 1e3 is a stand-in)
        "min_clearance_m": float(np.min(clearance)) if scenario.obstacles else None,
        "final_feature_error_px": final_error,
        "t_final_s": float(trace.final_t),
        **_switch_facts(trace, vectorized),
        "path_length_m": float(np.sum(np.hypot(*np.diff(states[:, :2], axis=0).T))),
        **_xi0_facts(delta, alpha, in_ca, active == "ca", dt),
        **_motion_facts(trace, controls, states, dt),
        "time_in_controller_s": {name: float(dt * np.count_nonzero(active == name))
                                 for name in ("vs", "oa", "ca", "blend")},
        "events": len(trace.events),
        "stop_danger": danger,
        "stop_controller": controller,
        # the episodes of section 4's accounts of its tests (vnav.study.episodes)
        "avoidances": episodes.avoidances(scenario, grid, episodes.tracked_obstacle(trace, grid), mus[:, 1],
                                          on_envelope(delta, alpha, in_ca), dt),
        "initial_occlusion": episodes.initial_occlusion(scenario, grid, states, modes, mus),
        "parameters": PARAMETERS.get("dynamical" if strategy.startswith("dynamical") else strategy, {}),
    }


def _status(scenario, trace, clearance) -> tuple[str, bool]:
    """How the run ended, and whether the body touched an obstacle."""
    collision = bool((scenario.obstacles and np.min(clearance) <= 0.0) or trace.final_mode == "collided")
    if trace.final_mode in TERMINALS:
        status = TERMINALS[trace.final_mode]
    elif collision and trace.status in ("completed", "interrupted"):   # a controller alone has no 'collided'
        status = "collision"   # mode: the body went through an obstacle and the run went on
    elif trace.status == "completed":
        status = "timeout"
    else:
        status = trace.status
    return status, collision


def _switch_facts(trace, vectorized: bool = True) -> dict:
    """Every switch with the jumps of q̇ and q̈ across it, and the largest of each."""
    jumps = switch_jumps(trace, vectorized)
    measured = [j["jump"] for j in jumps if "jump" in j]
    accel_jumps = [j["accel_jump"] for j in jumps if "accel_jump" in j]
    return {"switches": jumps, "switch_count": len(jumps),
            "max_control_jump": float(max(measured)) if measured else 0.0,
            "max_acceleration_jump": float(max(accel_jumps)) if accel_jumps else None}


def _xi0_facts(delta, alpha, in_ca, only_ca, dt: float) -> dict:
    """How the path followed ξ0 while q̇_ca acted (``in_ca``) and while it acted alone (``only_ca``)."""
    return {"rms_delta_ca_m": _rms(delta[in_ca]), "rms_delta_ca_only_m": _rms(delta[only_ca]),
            "peak_delta_ca_m": float(np.max(np.abs(delta[in_ca]))) if in_ca.any() else None,
            "delta_half_return_s": half_return_time(delta, in_ca, dt),
            "back_on_xi0_s": back_on_envelope_time(delta, in_ca, dt),
            "time_on_xi0_s": float(dt * np.sum(on_envelope(delta, alpha, in_ca)))}


def _motion_facts(trace, controls, states, dt: float) -> dict:
    """Reversals of v, peak accelerations and velocities, how far the pan and the heading turned."""
    v = controls[:, 0]
    accel = np.diff(controls[:-1], axis=0) / dt if len(controls) > 2 else np.zeros((1, 3))
    return {
        "manoeuvres": count_manoeuvres(v),
        "peak_linear_acceleration": float(np.max(np.abs(accel[:, 0]))),
        "peak_angular_acceleration": float(np.max(np.abs(accel[:, 1]))),
        "peak_pan_acceleration": float(np.max(np.abs(accel[:, 2]))),
        "max_speed": float(np.max(np.abs(v))),
        "peak_angular_velocity": float(np.max(np.abs(controls[:, 1]))),
        "peak_pan_rate": float(np.max(np.abs(controls[:, 2]))),
        # the paper's pan platform has no travel limit; a real one does (beyond 180 deg the camera looks back)
        "max_abs_pan_deg": float(np.degrees(np.max(np.abs(states[:, trace.automaton.state_index("pan")])))),
        # above 180 deg the base has gone back on itself (turned round, circled an obstacle)
        "heading_range_deg": float(np.degrees(np.ptp(states[:, trace.automaton.state_index("theta")]))),
        "min_linear_velocity": float(np.min(v)),
    }


def agreement(reference: dict, other: dict) -> dict:
    """How far the metrics of one run (``other``) are from those of the same run made more accurately
    (``reference``, e.g. at tighter solver tolerances): the same outcome and sequence of switches, and the
    largest differences of the switching instants and of the main numbers."""
    ref_sw, oth_sw = reference["switches"], other["switches"]
    same_switches = [(s["name"], s["to"]) for s in ref_sw] == [(s["name"], s["to"]) for s in oth_sw]
    return {
        "same_status": reference["status"] == other["status"],
        "same_switches": same_switches,
        "same_manoeuvres": reference["manoeuvres"] == other["manoeuvres"],
        "max_switch_dt_s": (max((abs(a["t"] - b["t"]) for a, b in zip(ref_sw, oth_sw)), default=0.0)
                            if same_switches else None),
        "t_final_dt_s": abs(reference["t_final_s"] - other["t_final_s"]),
        "min_clearance_dm": (None if reference["min_clearance_m"] is None or other["min_clearance_m"] is None
                             else abs(reference["min_clearance_m"] - other["min_clearance_m"])),
        "path_length_dm": abs(reference["path_length_m"] - other["path_length_m"]),
    }
