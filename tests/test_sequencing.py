"""The two sequencing automata: continuity, eq (25)/(26), sampling, Remark 1."""

import numpy as np
import pytest

from vnav.study.metrics import run_metrics, switch_jumps
from vnav.runner import run
from conftest import MODELS, ROOT

SCENARIOS = ROOT / "tests" / "scenarios"


def test_dynamical_sequencing_is_continuous_at_every_switch():
    scenario, trace = run(MODELS / "scenarios" / "test1.yaml", "dynamical", t_end=22.0)
    jumps = [s for s in switch_jumps(trace) if "jump" in s]
    kinds = {s["to"] for s in jumps}
    assert {"ca", "vs"} <= kinds and len(jumps) >= 3
    assert max(s["jump"] for s in jumps) < 1e-6
    # and the control does move: the switches are not between zero controls
    q = trace.evaluate("qdot")
    assert np.max(np.abs(q[:, 0])) > 0.1


def test_second_order_dynamics_eq25_matches_eq26_with_k1_k2():
    """k1 = λ + τ, k2 = λτ: eq (25) and (26) give the same motion in visual servoing."""
    _, first = run(SCENARIOS / "free.yaml", "dynamical", t_end=30.0, rtol=1e-10, atol=1e-12)
    _, second = run(SCENARIOS / "free.yaml", "dynamical2", t_end=30.0, rtol=1e-10, atol=1e-12)
    assert [e.name for e in first.events] == [e.name for e in second.events] == ["begin"]
    for t in (2.0, 5.0, 10.0, 20.0, 30.0):
        np.testing.assert_allclose(first.at(t)[:4], second.at(t)[:4], atol=1e-6)
    moved = np.linalg.norm(first.at(30.0)[:2] - first.at(0.0)[:2])
    assert moved > 1.0


def test_sampled_control_is_held_between_exact_ticks():
    _, trace = run(SCENARIOS / "free.yaml", "dynamical", hold=0.1, t_end=3.0)
    ticks = [e for e in trace.events if e.name == "sample_vs"]
    assert [e.t for e in ticks] == [k * 0.1 for k in range(len(ticks))]
    assert len(ticks) == 31
    held = trace.discrete("u")
    for seg in trace.segments:
        if len(seg.t) > 1:
            # inside a segment the applied control is the held value: v = dl/dt is constant
            v = np.diff(seg.x[:, 4]) / np.diff(seg.t)
            np.testing.assert_allclose(v, seg.discrete["u"][0], atol=1e-7)
    assert held.shape[1] == 3


def test_unavoidable_occlusion_stops_the_robot_with_a_status():
    scenario, trace = run(SCENARIOS / "hidden.yaml", "dynamical")
    metrics = run_metrics(scenario, trace, "dynamical")
    assert metrics["status"] == "occlusion_unavoidable"
    assert metrics["success"] is False
    assert trace.final_mode == "occlusion_stop"
    assert trace.status == "terminal"



def test_the_hold_alone_can_make_an_occlusion_unavoidable_for_convex_combination():
    """hold_stop.yaml: with μ_coll = 1 only q̇_ca acts (Table 1), and under the 100 ms hold
    its pan rate lags the base's turn until the landmark is lost; the continuous run goes on."""
    scenario, held = run(SCENARIOS / "hold_stop.yaml", "convex", hold=0.1)
    m = run_metrics(scenario, held, "convex")
    assert m["status"] == "occlusion_unavoidable" and not m["collision"]
    assert held.final_mode == "occlusion_stop"
    assert held.discrete("AVOID")[-1], "the stop happens while collision avoidance acts alone"
    assert held.evaluate("d_occ_px")[-1] == pytest.approx(0.5, abs=1e-3)   # lost_px, located exactly
    _, continuous = run(SCENARIOS / "hold_stop.yaml", "convex")
    assert continuous.final_mode == "navigate" and continuous.status == "completed"


@pytest.mark.parametrize("strategy", ["convex", "dynamical"])
def test_metrics_have_the_guide_fields(strategy):
    scenario, trace = run(MODELS / "scenarios" / "test1.yaml", strategy, t_end=8.0)
    m = run_metrics(scenario, trace, strategy)
    for key in ("success", "status", "collision", "occlusion", "min_clearance_m", "final_feature_error_px",
                "t_final_s", "switches", "max_control_jump", "path_length_m"):
        assert key in m
    assert m["status"] == "timeout" and m["t_final_s"] == pytest.approx(8.0)
    assert all({"t", "from", "to"} <= set(s) for s in m["switches"])
    # path length against the integral of |v| on the same samples
    assert m["path_length_m"] == pytest.approx(np.sum(np.abs(np.diff(trace.state("l")))), rel=0.02)
    # the pan's travel and rate against the solver's own samples of the pan state (its finite differences)
    pan, t = trace.state("pan"), trace.t
    assert m["max_abs_pan_deg"] == pytest.approx(np.degrees(np.max(np.abs(pan))), rel=0.01)
    steps = np.diff(t) > 1e-6
    assert m["peak_pan_rate"] == pytest.approx(np.max(np.abs(np.diff(pan)[steps] / np.diff(t)[steps])), rel=0.05)


def test_manoeuvres_count_reversals_between_real_motions():
    from vnav.study.metrics import count_manoeuvres
    t = np.linspace(0, 10, 1001)
    assert count_manoeuvres(0.3 * np.sin(2 * np.pi * t / 4)) == 4        # sign changes at 2, 4, 6, 8 s
    assert count_manoeuvres(np.r_[-0.005, np.full(50, 0.2)]) == 0         # a creep at the start
    assert count_manoeuvres(np.r_[np.full(5, 0.2), np.full(5, -0.2), np.full(5, 0.2)]) == 2


def _delta_from_geometry(trace, t):
    """δ = ε (d_coll - d0) from the pose and the obstacles alone (eq 9), not from the model's snapshot."""
    from vnav.sensors import proximity_exact
    x, y, theta = trace.at(t)[:3]
    params = trace.params
    obstacles = np.reshape(params["obstacles"], (-1, 4))
    discrete = trace.segment_at(t).discrete
    tracked = int(discrete.get("coll_track", -1))
    prox = proximity_exact(x, y, theta, [tuple(o) for o in obstacles], params["body_radius"],
                           only=tracked if tracked >= 0 else None)
    return discrete["side"] * (prox.d_coll - params["d_0"])


@pytest.mark.parametrize("strategy", ["convex", "dynamical"])
def test_tracking_metrics_match_an_independent_computation(strategy):
    """RMS and peak of δ while q̇_ca acts, recomputed from the poses on the metrics' 10 ms grid."""
    scenario, trace = run(MODELS / "scenarios" / "test1.yaml", strategy, t_end=22.0)
    m = run_metrics(scenario, trace, strategy)
    grid = np.linspace(0.0, trace.final_t, int(round(trace.final_t / 0.01)) + 1)
    if strategy == "dynamical":
        alone = np.array([trace.mode_at(t) == "ca" for t in grid])
        weighted = alone
    else:
        mu = np.array(trace.evaluate("mu_coll", grid))
        alone, weighted = mu >= 1.0, mu > 0.0
    assert alone.sum() > 200                 # collision avoidance acted alone for more than 2 s
    delta = np.array([_delta_from_geometry(trace, t) for t in grid])
    assert m["rms_delta_ca_only_m"] == pytest.approx(np.sqrt(np.mean(delta[alone] ** 2)), rel=0.02)
    assert m["rms_delta_ca_m"] == pytest.approx(np.sqrt(np.mean(delta[weighted] ** 2)), rel=0.02)
    assert m["peak_delta_ca_m"] == pytest.approx(np.max(np.abs(delta[weighted])), rel=0.02)
    v = np.array(trace.evaluate(lambda ns: float(ns["qdot"][0]), grid))
    assert m["min_linear_velocity"] == pytest.approx(np.min(v), abs=1e-3)


def _hidden_jumps(trace, dt=1e-3, refine=20):
    """Jumps of q̇ inside segments (no event there): for each segment the steepest 1 ms step is
    resampled ``refine`` times finer; a jump keeps its size, a steep but continuous change shrinks
    about ``refine`` times.  Returns the largest (1 ms change, finest change) pair."""
    def control(seg, t):
        return np.asarray(trace.automaton.namespace(seg.mode, t, seg.at(t), seg.discrete, trace.params)["qdot"])

    worst = (0.0, 0.0)
    for seg in trace.segments:
        if seg.t1 - seg.t0 < 2 * dt:
            continue
        grid = np.arange(seg.t0, seg.t1 - dt / 2, dt)
        q = np.array([control(seg, t) for t in grid])
        steps = np.linalg.norm(np.diff(q, axis=0), axis=1)
        k = int(np.argmax(steps))
        fine = np.array([control(seg, t) for t in np.linspace(grid[k], grid[k + 1], refine + 1)])
        finest = float(np.max(np.linalg.norm(np.diff(fine, axis=0), axis=1)))
        if steps[k] > worst[0]:
            worst = (float(steps[k]), finest)
    return worst


@pytest.mark.parametrize("strategy", ["convex", "dynamical"])
def test_the_avoided_danger_changes_only_at_events(strategy):
    """When the tracked occluder leaves the image, a retarget event re-selects the danger (Remark 1);
    between events the control is smooth, and dynamical sequencing stays continuous through them."""
    scenario, trace = run(SCENARIOS / "leaving.yaml", strategy, t_end=7.0)
    tracks = [e.discrete_after["occ_track"] for e in trace.events if "track" in e.name or "retarget" in e.name]
    assert {0, -2, 1} <= set(tracks)       # O1, then the left image side, then O2
    coarse, finest = _hidden_jumps(trace)
    assert coarse < 0.01 or finest < 0.2 * coarse, (coarse, finest)
    if strategy == "dynamical":
        assert run_metrics(scenario, trace, strategy)["max_control_jump"] < 1e-6


def _assert_smooth_between_events_and_safe(scenario, trace, strategy):
    """q̇ has no jump inside a segment, no collision, and dynamical sequencing is continuous at events."""
    coarse, finest = _hidden_jumps(trace)
    assert coarse < 0.01 or finest < 0.2 * coarse, (coarse, finest)
    m = run_metrics(scenario, trace, strategy)
    assert not m["collision"]
    if strategy == "dynamical":
        assert m["max_control_jump"] < 1e-6


def _surface_distances(trace, t):
    """Distance from the body to each obstacle's surface, from the pose alone."""
    x, y = trace.at(t)[:2]
    obstacles = np.reshape(trace.params["obstacles"], (-1, 4))
    return np.hypot(obstacles[:, 0] - x, obstacles[:, 1] - y) - obstacles[:, 2] - trace.params["body_radius"]


@pytest.mark.parametrize("strategy", ["convex", "dynamical"])
def test_collision_avoidance_moves_to_a_nearer_obstacle_only_at_an_event(strategy):
    """close_pair.yaml: going round O1 brings O2 nearer.  The obstacle q̇_ca follows changes by a
    coll_retarget event, located where O2 is nearer by retarget_m; between events q̇ is smooth and
    δ is measured to the tracked obstacle; dynamical sequencing stays continuous through the change."""
    scenario, trace = run(SCENARIOS / "close_pair.yaml", strategy, t_end=12.0)
    moves = [e for e in trace.events if e.name == "coll_retarget"]
    assert moves and (moves[0].discrete_before["coll_track"], moves[0].discrete_after["coll_track"]) == (0, 1)
    for e in moves:            # located where the new obstacle is nearer by retarget_m
        d = _surface_distances(trace, e.t)
        old, new = int(e.discrete_before["coll_track"]), int(e.discrete_after["coll_track"])
        assert d[old] - d[new] == pytest.approx(trace.params["retarget_m"], abs=1e-6)
    for t in np.linspace(moves[0].t - 1.0, moves[0].t + 1.0, 9):
        discrete = trace.segment_at(t).discrete
        d = _surface_distances(trace, t)
        assert trace.evaluate("d_coll", [t])[0] == pytest.approx(d[int(discrete["coll_track"])], abs=1e-9)
        assert trace.evaluate("clearance", [t])[0] == pytest.approx(d.min(), abs=1e-9)
    _assert_smooth_between_events_and_safe(scenario, trace, strategy)


@pytest.mark.parametrize("strategy", ["convex", "dynamical"])
def test_leaving_an_obstacle_needs_the_pan_to_come_back_from_the_avoidance_side(strategy):
    """θ = ϑ ends an avoidance only when the pan returns to 0 from the side the avoidance turned it to;
    a pan that starts on the other side must not end it at once (Remark 4 would then disable it)."""
    scenario, trace = run(SCENARIOS / "pan_other_side.yaml", strategy, t_end=12.0)
    m = run_metrics(scenario, trace, strategy)
    assert not m["collision"] and m["min_clearance_m"] > 0.05
    enter = "coll_vs" if strategy == "dynamical" else "avoid_on"
    leave = "coll_end" if strategy == "dynamical" else "leave"
    t_enter = next(e.t for e in trace.events if e.name == enter)
    t_leave = next(e.t for e in trace.events if e.name == leave)
    entry = next(e for e in trace.events if e.name == enter)
    side = entry.discrete_after["side"]
    assert side * entry.state_after["pan"] > 0          # the case: the pan starts on the other side
    assert t_leave - t_enter > 1.0                      # the avoidance lasted
    assert trace.at(t_leave)[3] == pytest.approx(0.0, abs=1e-6)   # it ended with the pan back at 0


def test_camera_and_base_aligned_again_a_full_turn_later_also_ends_collision_avoidance():
    """θ = ϑ compares directions: pan = 2π on the side opposite the avoidance is the camera along the base
    again.  In round_the_back.yaml the pan never reaches the avoidance side, so pan = 0 never comes back;
    the avoidance ends at pan = 2π (coll_end_turn) after one turn round O1, and the robot arrives."""
    scenario, trace = run(SCENARIOS / "round_the_back.yaml", "dynamical")
    m = run_metrics(scenario, trace, "dynamical")
    assert m["success"], m["status"]
    (turn,) = [e for e in trace.events if e.name == "coll_end_turn"]
    entry = [e for e in trace.events if e.name.startswith("coll_") and e.target == "ca" and e.t < turn.t][-1]
    side = entry.discrete_after["side"]
    assert not turn.discrete_before["pan_armed"]                 # pan = 0 from the avoidance side: impossible
    assert side * turn.state_before["pan"] == pytest.approx(2 * np.pi, abs=1e-6)
    # between entry and this end the pan stayed on the other side, so it never crossed 0
    grid = np.linspace(entry.t, turn.t, 400)
    assert np.all(side * np.array([trace.at(t)[3] for t in grid]) > 0)


def test_entering_xi0_again_while_leaving_restarts_the_abscissa_reference_of_convex_combination():
    """slow_leave.yaml: q̇_ca regains weight inside ξ0 during LEAVE; its reference l - v_r t restarts there
    (coll_zone_leaving) as at an entry into ξ0, and the speed stays near v_r
    instead of the 2.5 m/s catch-up that drove the base into O2."""
    scenario, trace = run(SCENARIOS / "slow_leave.yaml", "convex", t_end=60.0)
    m = run_metrics(scenario, trace, "convex")
    assert not m["collision"] and m["min_clearance_m"] > 0.1
    again = [e for e in trace.events if e.name == "coll_zone_leaving"]
    assert again
    for e in again:
        # a return below min(d1, d0) after the base had been farther out, not the instant of LEAVE
        (leave,) = [w for w in trace.events if w.name in ("leave", "leave_turn") and w.t < e.t][-1:]
        back = min(e.discrete_before["d1"], trace.params["d_0"])
        grid = np.linspace(leave.t, e.t, 200)[1:-1]
        assert e.t > leave.t and max(trace.evaluate("d_coll", grid)) > back + 1e-3
        x = [e.state_after[name] for name in trace.automaton.states]
        ns = trace.automaton.namespace("navigate", e.t, x, e.discrete_after, trace.params)
        # as at coll_zone: l - v_r t - c_l = -v_r / λ_ca, so that q̇_ca asks for v = v_r (eq 10, 15)
        lag = ns["l"] - trace.params["v_r"] * e.t - e.discrete_after["c_l"]
        assert lag == pytest.approx(-trace.params["v_r"] / trace.params["lambda_ca"], abs=1e-9)
    assert m["max_speed"] < 2 * trace.params["v_r"]


def test_damping_the_inverse_of_J_occ_removes_the_convex_reversal_of_leaving_yaml():
    """Eq (5) near a rank loss of J_occ makes q̇_oa swing and convex combination back up
    (docs/theory.md); the damped inverse (damping_oa, not in the paper) keeps v > 0 there."""
    from vnav.study.metrics import count_manoeuvres
    reversals = {}
    for rho in (0.0, 0.2):
        _, trace = run(SCENARIOS / "leaving.yaml", "convex", t_end=12.0, params={"damping_oa": rho})
        grid = np.arange(2.0, trace.final_t, 0.02)
        v = np.array(trace.evaluate(lambda ns: float(ns["qdot"][0]), grid))
        reversals[rho] = count_manoeuvres(v)
    assert reversals[0.0] >= 1 and reversals[0.2] == 0


def _sonar(name, noise=0.0):
    import dataclasses
    from vnav.scenario import load_scenario
    return dataclasses.replace(load_scenario(MODELS / "scenarios" / f"{name}.yaml"), sensing="sonar",
                               sonar_noise=noise)


@pytest.mark.parametrize("strategy", ["convex", "dynamical"])
def test_sonar_direction_changes_only_at_events(strategy):
    """θ_det = 2nπ/16 of the smallest reading (section 2.5.1) jumps where two readings cross.  The
    tracked sensor changes by an event instead (hysteresis sonar_margin_m): between events q̇ is
    smooth, and the run passes 18 s (it stalled near 17 s when the jump was left inside the flow)."""
    scenario, trace = run(_sonar("test1"), strategy, t_end=25.0)
    assert trace.status == "completed"
    retracks = [e for e in trace.events if e.name.startswith("sonar_") and not e.name.startswith("sonar_fire")]
    assert len(retracks) >= 5
    assert all(e.discrete_before["sonar_n"] != e.discrete_after["sonar_n"] for e in retracks)
    _assert_smooth_between_events_and_safe(scenario, trace, strategy)


def test_a_new_sonar_reading_below_d_minus_starts_collision_avoidance_at_the_firing():
    """With noise the ring's readings change at each firing (every 40 ms): d_coll can jump below d-
    without crossing it in a flow.  The engine counts that jump as a crossing, so COLL is set at the
    firing instant."""
    scenario, trace = run(_sonar("test1", noise=0.01), "dynamical", t_end=14.0)
    entry = next(e for e in trace.events if e.name == "coll_vs")
    i = trace.events.index(entry)
    assert trace.events[i - 1].name == "sonar_fire_vs" and trace.events[i - 1].t == entry.t
    assert entry.t / 0.04 == pytest.approx(round(entry.t / 0.04), abs=1e-9)

    def d_coll(seg):
        return trace.automaton.namespace(seg.mode, entry.t, seg.at(entry.t), seg.discrete, trace.params)["d_coll"]

    before = [s for s in trace.segments if s.t1 == entry.t][-1]
    after = [s for s in trace.segments if s.t0 == entry.t][0]
    d_minus = trace.params["d_minus"]
    assert d_coll(before) > d_minus > d_coll(after)
    assert run_metrics(scenario, trace, "dynamical")["collision"] is False


def test_the_sonar_hysteresis_follows_the_noise():
    """With noise of std sigma the tracked sensor changes once another reads less by 3 sigma (1 cm at
    least): two sensors at the same distance then swap by noise alone with probability 1.7 % at a firing
    instead of 24 %.  Test 3, seed 3, dynamical sequencing: with 1 cm at sigma = 1 cm theta_det swaps 20
    times in its collision avoidance, q̇_ca's turn rate jumps with it, the pan handed to vs after it is
    too fast and the landmark is lost (Remark 1 at 7.9 s); with 3 cm it swaps 6 times and the robot is
    still under way at 10 s."""
    from scipy.stats import norm
    from vnav.runner import sonar_margin
    assert sonar_margin(0.0, 0.01) == 0.01 and sonar_margin(0.002, 0.01) == 0.01
    assert sonar_margin(0.01, 0.01) == pytest.approx(0.03)
    assert norm.sf(3 / np.sqrt(2)) == pytest.approx(0.017, abs=5e-4)
    assert norm.sf(1 / np.sqrt(2)) == pytest.approx(0.24, abs=5e-3)
    swaps, ends = {}, {}
    for margin in (0.01, None):
        params = {"seed": 3} if margin is None else {"seed": 3, "sonar_margin_m": margin}
        scenario, trace = run(_sonar("test3", noise=0.01), "dynamical", t_end=10.0, params=params)
        assert trace.params["sonar_margin_m"] == pytest.approx(0.01 if margin else 0.03)
        swaps[margin] = sum(1 for e in trace.events
                            if e.source == "ca" and e.discrete_before["sonar_n"] != e.discrete_after["sonar_n"])
        ends[margin] = (trace.final_mode, trace.final_t)
    assert ends[0.01][0] == "occlusion_stop" and ends[0.01][1] < 8.5
    assert ends[None][0] in ("vs", "oa", "ca") and ends[None][1] == 10.0   # under way: no stop
    assert swaps[None] * 2 < swaps[0.01]


def test_half_return_time_matches_an_exponential_decay():
    """|δ| = 0.4 e^{-t/2} after its peak halves at 2 ln 2 s; a second, smaller avoidance is ignored."""
    from vnav.study.metrics import half_return_time
    dt = 0.001
    t = np.arange(0.0, 6.0, dt)
    delta = np.r_[np.linspace(0.0, 0.4, 500), 0.4 * np.exp(-t / 2.0), np.zeros(100), np.full(50, 0.1)]
    active = np.r_[np.ones(500 + len(t), bool), np.zeros(100, bool), np.ones(50, bool)]
    assert half_return_time(delta, active, dt) == pytest.approx(2 * np.log(2), abs=2 * dt)
    assert half_return_time(delta, np.zeros(len(delta), bool), dt) is None


def test_back_on_envelope_time_matches_an_exponential_decay_and_needs_the_same_avoidance():
    """|δ| = 0.3 e^{-t/2} is back within 2 cm of ξ0 at 2 ln 15 s; cut the avoidance before that and
    it is never back (None), however close a later avoidance comes."""
    from vnav.study.metrics import back_on_envelope_time, on_envelope
    dt = 0.001
    t = np.arange(0.0, 8.0, dt)
    decay = 0.3 * np.exp(-t / 2.0)
    assert back_on_envelope_time(decay, np.ones(len(t), bool), dt, 0.02) == pytest.approx(2 * np.log(15), abs=2 * dt)
    short = t < 4.0
    delta = np.r_[decay[short], np.full(100, 0.5), np.zeros(50)]
    active = np.r_[np.ones(short.sum(), bool), np.zeros(100, bool), np.ones(50, bool)]
    assert back_on_envelope_time(delta, active, dt, 0.02) is None
    # on ξ0 means near (δ, α) = (0, 0): crossing the envelope steeply does not count
    alpha = np.where(t < 6.0, 0.5, 0.0)
    on = on_envelope(decay, alpha, np.ones(len(t), bool), 0.02, 0.1)
    assert on.sum() * dt == pytest.approx(2.0, abs=2 * dt)


def test_acceleration_jump_at_a_switch_matches_a_closed_form(tmp_path):
    """q̇ = (t², 0, 0) until t = 1, then (1 + 3 (t - 1), 0, 0): the control is continuous at the switch and
    its derivative jumps from 2 to 3, so the acceleration jump is 1 (a held run reports none)."""
    from hybrid import load_model, simulate
    path = tmp_path / "ramp.yaml"
    path.write_text(
        "name: ramp\nstates: [x]\nparams: {hold: 0.0}\n"
        "modes:\n"
        "  a: {flow: {x: '1.0'}, outputs: {qdot: '[t * t, 0.0, 0.0]'}}\n"
        "  b: {flow: {x: '1.0'}, outputs: {qdot: '[1.0 + 3.0 * (t - 1.0), 0.0, 0.0]'}}\n"
        "transitions:\n"
        "  - {name: go, from: a, to: b, guard: 'x - 1.0', direction: rising}\n"
        "initial: {mode: a, state: {x: 0.0}}\n")
    model = load_model(path)
    (row,) = switch_jumps(simulate(model, t_end=2.0))
    assert row["t"] == pytest.approx(1.0, abs=1e-9)
    assert row["jump"] == pytest.approx(0.0, abs=1e-8)
    assert row["accel_jump"] == pytest.approx(1.0, abs=1e-5)
    (held,) = switch_jumps(simulate(model, t_end=2.0, params={"hold": 0.1}))
    assert "accel_jump" not in held and row["jump"] == pytest.approx(held["jump"])


def test_the_second_order_model_has_every_transition_of_the_first_order_one():
    """vnav_dynamical_order2.yaml repeats the automaton of vnav_dynamical.yaml with eq (25) in the flows:
    the same transitions between the same modes, in the same direction (a fix to one must reach the other;
    coll_end_turn once reached only the first)."""
    from vnav.runner import STRATEGIES, load
    first, second = (load(STRATEGIES[s]) for s in ("dynamical", "dynamical2"))
    def shape(model):
        return {t.name: (t.source, t.target, t.direction, t.guard is None) for t in model.transitions}
    assert shape(first) == shape(second)


def test_after_leave_convex_combination_weights_q_ca_again_only_nearer_than_d1():
    """A low obstacle across the way (r 0.6 m, centre 0.4 m off it): with ξ0 as the floor of μ_coll after
    LEAVE the base circled it until t_end; with d1 as the floor it gets past and arrives.  While leaving,
    μ_coll is max(min(eq 19 line 3, time ramp), ramp from 0 at min(d1, d0) to 1 at ξ-), recomputed here
    from d_coll."""
    from vnav.study.design import head_on_scenario
    scenario, trace = run(head_on_scenario(0.6, 0.4), "convex", t_end=200.0)
    m = run_metrics(scenario, trace, "convex")
    assert m["status"] == "arrived" and not m["collision"]
    p = trace.params
    leaves = [e for e in trace.events if e.name in ("leave", "leave_turn")]
    assert leaves
    checked = 0
    for leave in leaves:
        ends = [e.t for e in trace.events if e.t > leave.t and e.name in ("avoid_again", "leave_end")]
        grid = np.linspace(leave.t, ends[0] if ends else trace.final_t, 300)[1:-1]
        d1, t_leave = leave.discrete_after["d1"], leave.discrete_after["t_leave"]
        d = np.array(trace.evaluate("d_coll", grid))
        eq19 = np.clip((p["d_plus"] - d) / (p["d_plus"] - d1), 0, 1)
        ramp = np.clip(1 - (grid - t_leave) / p["leave_ramp_s"], 0, 1)
        top = min(max(d1, p["d_minus"] + 0.01), p["d_0"])
        floor = np.clip((top - d) / (top - p["d_minus"]), 0, 1)
        np.testing.assert_allclose(trace.evaluate("mu_coll", grid), np.maximum(np.minimum(eq19, ramp), floor),
                                   atol=1e-9)
        checked += len(grid)
    assert checked > 0
    # and μ_coll is continuous where the leaving flags change
    for e in trace.events:
        if e.name in ("avoid_again", "leave_end"):
            before, after = trace.evaluate("mu_coll", [e.t - 1e-7, e.t + 1e-7])
            assert abs(after - before) < 1e-4
