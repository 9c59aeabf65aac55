"""Event semantics of the engine, each pinned on a small model."""

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

import hybrid

from hybrid import SimulationError, load_model, simulate
from conftest import EXAMPLES, MODELS, tick_and_crossing


def model(text, **kw):
    return load_model("test.yaml", text=text, **kw)


RAMP = """
states: [x]
modes:
  a: {flow: {x: "1"}}
  b: {flow: {x: "1"}}
  c: {flow: {x: "0"}, terminal: true}
"""


def test_guard_zero_after_reset_does_not_fire_again():
    m = model(tick_and_crossing("x - 1", 0.25))
    trace = simulate(m, 5.0)
    assert [e.name for e in trace.events if e.name == "cross"] == ["cross"]
    assert abs(trace.events[3].t - 1.0) < 1e-12 and trace.events[3].name == "cross"
    assert trace.final_discrete["n"] == 1
    assert trace.status == "completed"


def _offset_clock(step):
    """g = x + c - 0.5 with x(t) = 0.01 t, and a clock that adds ``step`` to c every second."""
    return model(f"""
states: [x]
discrete: {{c: 1.0}}
modes:
  a: {{flow: {{x: "0.01"}}}}
  b: {{flow: {{x: "0"}}, terminal: true}}
transitions:
  - {{name: tick, from: a, to: a, every: 1.0, reset: {{c: "c + {step}"}}}}
  - {{name: cross, from: a, to: b, guard: "x + c - 0.5", direction: falling}}
initial: {{mode: a, state: {{x: 0}}}}
""")


def test_a_reset_that_carries_a_guard_across_zero_fires_it_at_that_instant():
    """c lowered by 0.3 at each tick: the reset at t = 2 takes g from +0.22 to -0.08 with no flow
    in between; that is a crossing, and it fires at t = 2."""
    trace = simulate(_offset_clock(-0.3), 10.0)
    # g = 0.01 t + 0.5 - 0.3 k after k ticks: 0.21 just after t = 1, 0.22 -> -0.08 at t = 2
    assert [e.name for e in trace.events] == ["tick", "tick", "cross"]
    assert trace.events[-1].t == 2.0 and trace.final_mode == "b"
    assert trace.events[-1].discrete_before["c"] == pytest.approx(0.4)


def test_a_guard_that_jumps_fires_once_with_the_reset_past_the_jump():
    """A step guard (-1 before x = 1, +1 from there): the root finder may land just before the step;
    the event is moved past it, so the reset sees x >= 1 and the crossing is not found again at once."""
    m = model("""
states: [x]
discrete: {n: 0, seen: 0.0}
modes: {a: {flow: {x: "1"}}}
transitions:
  - {name: step, from: a, to: a, guard: "1.0 if x >= 1.0 else -1.0", direction: rising,
     reset: {n: "n + 1", seen: "x"}}
initial: {mode: a, state: {x: 0.5}}
""")
    trace = simulate(m, 3.0)
    assert trace.status == "completed" and [e.name for e in trace.events] == ["step"]
    assert trace.final_discrete["seen"] >= 1.0 and trace.events[0].t == pytest.approx(0.5, abs=1e-9)
    assert trace.segments[0].t1 == trace.events[0].t == trace.segments[1].t0   # no gap in the trace


def test_a_reset_that_moves_a_guard_away_from_zero_is_not_a_crossing():
    """The same model with c raised instead: the guard jumps further from zero and never fires."""
    trace = simulate(_offset_clock(0.3), 5.0)
    assert {e.name for e in trace.events} == {"tick"} and trace.final_mode == "a"


_RESET_ONTO = """
states: [x]
params: {r: 1.0, s: 1.0}
discrete: {n: 0}
modes:
  a: {flow: {x: "s*cos(t)"}}
  b: {flow: {x: "0"}, terminal: true}
transitions:
  - {name: tick, from: a, to: a, every: 0.5, reset: {x: "r", n: "n + 1"}, when: "n < 1"}
  - {name: up, from: a, to: b, guard: "x - 1", direction: DIRECTION}
initial: {mode: a, state: {x: 0.0}}
"""


@pytest.mark.parametrize("r", [1.0, 1.0 + 1e-12, 1.0 + 5e-10])
@pytest.mark.parametrize("direction", ["rising", "either"])
def test_a_reset_onto_the_threshold_fires_the_guard_when_the_flow_carries_it_inwards(direction, r):
    """x = sin t < 1 until the tick at t = 0.5 resets it to the threshold itself (or within guard_tol past
    it) while x' = cos t > 0: the guard has come from below and goes on rising, a crossing at t = 0.5.
    (It was missed: on zero, it counted as re-armed and never fired.)"""
    trace = simulate(model(_RESET_ONTO.replace("DIRECTION", direction)), 6.0, params={"r": r})
    assert [(e.name, e.t) for e in trace.events] == [("tick", 0.5), ("up", 0.5)]
    assert trace.final_mode == "b"


@pytest.mark.parametrize("direction", ["rising", "either"])
def test_a_reset_onto_the_threshold_moving_back_waits_for_the_crossing(direction):
    """The same reset with x' = -cos t < 0 at t = 0.5: x leaves the threshold downwards and comes back up
    through it where 1 - sin t + sin 0.5 = 1 rises, at t = pi - 0.5, and fires there."""
    trace = simulate(model(_RESET_ONTO.replace("DIRECTION", direction)), 6.0, params={"s": -1.0})
    assert [e.name for e in trace.events] == ["tick", "up"]
    assert trace.events[1].t == pytest.approx(math.pi - 0.5, abs=1e-9)


def test_guard_on_zero_at_entry_waits_for_a_real_crossing():
    m = model("""
states: [x]
modes:
  a: {flow: {x: "1"}}
  b: {flow: {x: "2 - t"}}
  c: {flow: {x: "0"}, terminal: true}
transitions:
  - {name: ab, from: a, to: b, guard: "x - 1", direction: rising}
  - {name: bc, from: b, to: c, guard: "x - 1", direction: falling}
initial: {mode: a, state: {x: 0}}
""")
    # in b, x = 1 + (t-1) - (t-1)^2/2 starts on the guard moving up, and falls
    # back through 1 at t = 3: only that crossing counts
    trace = simulate(m, 5.0)
    assert [e.name for e in trace.events] == ["ab", "bc"]
    assert abs(trace.events[1].t - 3.0) < 1e-9
    assert trace.final_mode == "c"


def test_guard_already_inside_region_at_start_fires_immediately():
    m = model(RAMP + """
transitions:
  - {name: ab, from: a, to: b, guard: "x - 1", direction: rising}
initial: {mode: a, state: {x: 3}}
""")
    trace = simulate(m, 1.0)
    assert trace.events[0].t == 0.0 and trace.events[0].kind == "instant"
    assert trace.final_mode == "b"


@pytest.mark.parametrize("direction, expected", [("falling", 2 * math.pi), ("rising", math.pi),
                                                 ("either", math.pi)])
def test_direction_is_respected(direction, expected):
    m = model(f"""
states: [x]
modes: {{a: {{flow: {{x: "-cos(t)"}}}}, b: {{flow: {{x: "0"}}}}}}
transitions:
  - {{name: go, from: a, to: b, guard: "x", direction: {direction}}}
initial: {{mode: a, state: {{x: 0}}}}
""")
    # x = -sin t starts on the guard, goes negative, rises through 0 at pi and
    # falls through it at 2 pi
    trace = simulate(m, 10.0)
    assert abs(trace.events[0].t - expected) < 1e-9


def test_endless_instantaneous_chain_stops_and_names_the_cycle():
    m = model(RAMP + """
transitions:
  - {name: ping, from: a, to: b, when: "True"}
  - {name: pong, from: b, to: a, when: "True"}
initial: {mode: a, state: {x: 0}}
""")
    trace = simulate(m, 1.0, max_chain=20)
    assert trace.status == "chain"
    assert "ping (a -> b)" in trace.message and "pong (b -> a)" in trace.message
    assert len(trace.events) == 21


def test_reset_sees_state_and_source_outputs_before_the_switch():
    m = model("""
states: [x]
discrete: {captured: 0.0, kappa: [0.0, 0.0]}
modes:
  a:
    flow: {x: "2*t"}
    outputs: {y: "3*x + 1"}
  b: {flow: {x: "0"}}
transitions:
  - name: go
    from: a
    to: b
    guard: "x - 4"
    direction: rising
    reset: {captured: "y", kappa: "[x, t]", x: "0"}
initial: {mode: a, state: {x: 0}}
""")
    trace = simulate(m, 5.0)
    (event,) = trace.events
    assert abs(event.t - 2.0) < 1e-10  # x = t^2
    assert abs(trace.final_discrete["captured"] - 13.0) < 1e-9
    np.testing.assert_allclose(trace.final_discrete["kappa"], [4.0, 2.0], atol=1e-9)
    assert trace.final_state["x"] == 0.0


def test_exception_in_user_function_stops_with_status_and_keeps_trace():
    m = model("""
states: [x]
modes: {a: {flow: "helpers_models:exploding_flow"}}
initial: {mode: a, state: {x: 0}}
""", allow_modules=["helpers_models"])
    trace = simulate(m, 2.0, max_step=0.1)
    assert trace.status == "error"
    assert "sensor unplugged" in trace.message and "mode 'a' flow" in trace.message
    assert len(trace.t) >= 1


def test_callable_reset_returns_new_values():
    m = model("""
states: [x]
discrete: {n: 0}
modes: {a: {flow: {x: "x"}}}
transitions:
  - {name: double, from: a, to: a, every: 1.0, reset: "helpers_models:doubling_reset"}
initial: {mode: a, state: {x: 1}}
""", allow_modules=["helpers_models"])
    trace = simulate(m, 3.0)
    assert trace.final_discrete["n"] == 3
    # x grows by e on each second and doubles at each tick
    assert abs(trace.final_state["x"] - (2 * math.e) ** 3) < 1e-6


def test_invariant_violation_stops_run():
    m = model("""
states: [x]
modes: {a: {flow: {x: "-1"}, invariant: "x"}}
initial: {mode: a, state: {x: 1}}
""")
    trace = simulate(m, 5.0)
    assert trace.status == "invariant_violated"
    assert abs(trace.final_t - 1.0) < 1e-9


def test_dense_output_and_uniform_grid():
    trace = simulate(EXAMPLES / "thermostat.yaml", 2.0, dt_out=0.01)
    t = 0.1  # first stay 'on': x = 30 - 10 exp(-t)
    assert abs(trace.at(t)[0] - (30 - 10 * math.exp(-t))) < 1e-9
    inner = trace.t[(trace.t > 0.01) & (trace.t < 0.2)]
    assert np.allclose(np.diff(inner), 0.01)
    assert trace.mode_at(0.3) == "off"


def test_params_override_and_unknown_param():
    fast = simulate(EXAMPLES / "bouncing_ball.yaml", 0.5, params={"g": 19.62})
    assert abs(fast.events[0].t - math.sqrt(2 / 19.62)) < 1e-10
    with pytest.raises(SimulationError, match="unknown parameter 'gravity'"):
        simulate(EXAMPLES / "bouncing_ball.yaml", 1.0, params={"gravity": 1})


def test_exports_round_trip(tmp_path):
    trace = simulate(EXAMPLES / "thermostat.yaml", 1.0)
    trace.to_json(tmp_path / "run.json")
    trace.to_csv(tmp_path / "run.csv")
    trace.to_npz(tmp_path / "run.npz")
    data = json.loads((tmp_path / "run.json").read_text())
    assert data["status"] == "completed"
    assert [e["name"] for e in data["events"]] == [e.name for e in trace.events]
    assert data["final"]["mode"] == trace.final_mode
    rows = (tmp_path / "run.csv").read_text().splitlines()
    assert rows[0].split(",") == ["t", "mode", "x", "count"] and len(rows) == len(trace.t) + 1
    npz = np.load(tmp_path / "run.npz")
    np.testing.assert_array_equal(npz["t"], trace.t)
    assert list(npz["event_name"]) == [e.name for e in trace.events]


def test_plot_writes_png(tmp_path):
    trace = simulate(EXAMPLES / "thermostat.yaml", 2.0)
    trace.plot(tmp_path / "p.png")
    assert (tmp_path / "p.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_self_loop_enabled_inside_its_region_fires_once():
    m = model("""
states: [x]
discrete: {armed: false, n: 0}
modes: {a: {flow: {x: "1"}}}
transitions:
  - {name: arm, from: a, to: a, every: 1.0, reset: {armed: "True"}}
  - {name: count, from: a, to: a, guard: "0.5 - x", direction: falling, when: "armed", reset: {n: "n + 1"}}
initial: {mode: a, state: {x: 0}}
""")
    # at t = 1 'arm' enables 'count' whose guard is already inside (x = 1 > 0.5): it fires at once, once
    trace = simulate(m, 3.5)
    assert trace.status == "completed"
    counts = [e for e in trace.events if e.name == "count"]
    assert len(counts) == 1 and counts[0].t == 1.0
    assert trace.final_discrete["n"] == 1


@pytest.mark.parametrize("kwargs, message", [
    ({"params": {"a": "fast"}}, "parameter 'a' must be a number, got 'fast'"),
    ({"params": {"a": True}}, "parameter 'a' must be a number, got True"),
    ({"initial": {"x": [1, 2]}}, "initial value of state 'x' must be a number, got [1, 2]"),
    ({"initial": {"count": 1.5}}, "initial value of discrete variable 'count': integer variable 'count' cannot take 1.5"),
    # a mode that is a list or a mapping raised TypeError (unhashable); 'state' or 'discrete' given as
    # anything but a mapping AttributeError
    ({"initial": {"mode": ["on"]}}, "initial mode ['on'] is not a mode; choose one of ['done', 'off', 'on']"),
    ({"initial": {"mode": {"on": 1}}}, "initial mode {'on': 1} is not a mode; choose one of ['done', 'off', 'on']"),
    ({"initial": {"state": 20.0}}, "initial 'state' must map names to values, got 20.0"),
    ({"initial": {"discrete": [1]}}, "initial 'discrete' must map names to values, got [1]"),
])
def test_parameters_and_initial_values_of_the_wrong_kind_are_refused_before_the_run(kwargs, message):
    model = load_model(EXAMPLES / "thermostat.yaml")
    with pytest.raises(SimulationError) as info:
        simulate(model, t_end=1.0, **kwargs)
    assert str(info.value) == message


_SAWTOOTH = """
states: [x]
params: {th: 1.0, drop: 0.5, p: 0.37, jump: 0.2, land: 3, past: 0.0}
discrete: {n: 0}
modes:
  a: {flow: {x: "1"}}
transitions:
  - {name: up, from: a, to: a, guard: "x - th", direction: rising, reset: {x: "x - drop"}}
  - {name: tick, from: a, to: a, every: p,
     reset: {x: "th + past if n % land == land - 1 else x + jump", n: "n + 1"}}
initial: {mode: a, state: {x: 0.0}}
"""


def _sawtooth_events(x0, th, drop, p, jump, land, past, t_end):
    """The sawtooth's events by an independent loop with exact crossing times (x' = 1): ``up`` where x
    reaches th, a tick every p that raises x by ``jump`` or (every ``land``-th tick) puts it on th + past;
    a tick that takes x to th or beyond is followed by ``up`` at the same instant."""
    t, x, n, k, events = 0.0, x0, 0, 1, []
    while True:
        t_cross, t_tick = t + (th - x), k * p
        if min(t_cross, t_tick) > t_end:
            return events
        if t_cross < t_tick:
            t, x = t_cross, th - drop
            events.append(("up", t))
            continue
        x += t_tick - t
        t, k = t_tick, k + 1
        x = th + past if n % land == land - 1 else x + jump
        n += 1
        events.append(("tick", t))
        if x >= th:
            events.append(("up", t))
            x -= drop


@pytest.mark.parametrize("seed", range(20))
def test_random_sawtooths_give_the_events_of_an_independent_loop(seed):
    """Random thresholds, drops, periods, jumps and landings (a tick resetting x onto the threshold, or
    within guard_tol past it): every event of the engine, in order, at the independent loop's time. The
    draws keep crossings and ticks at least 1e-6 s apart, where the order would be a matter of tolerance."""
    rng = np.random.default_rng(seed)
    while True:
        values = dict(th=float(rng.uniform(0.5, 1.5)), drop=float(rng.uniform(0.3, 0.9)),
                      p=float(rng.uniform(0.1, 0.6)), jump=float(rng.uniform(0.02, 0.25)),
                      land=int(rng.integers(2, 5)), past=float(rng.choice([0.0, 0.0, 1e-12, 5e-10])))
        x0 = float(rng.uniform(0.0, 0.4))
        expected = _sawtooth_events(x0, t_end=12.0, **values)
        times = sorted({t for _, t in expected})
        ticks = [t for name, t in expected if name == "tick"]
        if all(min(abs(t - s) for s in ticks) > 1e-6 for name, t in expected if name == "up" and t not in ticks):
            break
    trace = simulate(model(_SAWTOOTH), 12.0, params=values, initial={"x": x0})
    got = [(e.name, e.t) for e in trace.events]
    assert trace.status == "completed" and len(times) > 20
    assert [name for name, _ in got] == [name for name, _ in expected]
    np.testing.assert_allclose([t for _, t in got], [t for _, t in expected], rtol=0, atol=1e-9)


@pytest.mark.parametrize("method", ["RK45", "DOP853"])
def test_the_flow_and_the_guards_at_one_point_share_its_signals(method):
    # the solver evaluates the flow at the end of each step and then every guard there: one namespace
    # serves them all, so a signal read by the flow and three guards is computed once per point
    # (DOP853 evaluates three more points for its dense output in between; the engine keeps a few)
    import helpers_models
    helpers_models.COUNTS.clear()
    m = model("""
states: [x]
signals: {s: "helpers_models:counted_signal"}
modes:
  a: {flow: {x: "1 - 0.1 * s"}}
  b: {flow: {x: "0"}, terminal: true}
transitions:
  - {name: up, from: a, to: b, guard: "s - 1", direction: rising}
  - {name: down, from: a, to: b, guard: "s + 1", direction: falling}
  - {name: near, from: a, to: b, guard: "s * s - 4", direction: rising}
initial: {mode: a, state: {x: 0}}
""", allow_modules=["helpers_models"])
    # the solver's own evaluations (guard_samples=0: no scan inside the steps, which evaluates other points)
    trace = simulate(m, 5.0, max_step=0.1, method=method, guard_samples=0)
    assert trace.final_mode == "b" and trace.events[0].name == "up"
    # x' = 1 - 0.1 (x - 0.5) from 0: s = 1 where x = 1.5
    t_up = -10 * math.log((10.5 - 1.5) / 10.5)
    assert abs(trace.events[0].t - t_up) < 1e-9
    points, computed = len(helpers_models.COUNTS), sum(helpers_models.COUNTS.values())
    assert points > 50
    # RK45 needs no extra points for its dense output: every point once; DOP853: one point twice here, at
    # the root search (without the kept namespaces: 191 computations for 123 points, 363 for 294)
    assert computed - points <= (0 if method == "RK45" else 0.02 * points)


def nan_guard_run(guard: str, **options):
    """x' = 1 from 0 in mode a, leaving for b when ``guard`` (nan past x = 1.5) falls through zero."""
    m = model(f"""
states: [x]
modes: {{a: {{flow: {{x: "1"}}}}, b: {{flow: {{x: "0"}}}}}}
transitions: [{{name: g, from: a, to: b, guard: "{guard}", direction: falling}}]
initial: {{mode: a, state: {{x: 0}}}}
""")
    with np.errstate(invalid="ignore"):
        return simulate(m, 3.0, **options)


def test_a_guard_that_is_nan_past_a_step_end_still_fires_at_its_crossing():
    # sqrt(1.5 - x) - 0.5 falls through zero at x = 1.25, but a step that reaches past x = 1.5 sees nan
    # there, which has no sign: solve_ivp found no crossing and the run "completed" in mode a; the engine
    # integrates again to halfway to the failing point, as often as needed, and finds the crossing
    trace = nan_guard_run("sqrt(1.5 - x) - 0.5")
    assert trace.status == "completed" and trace.final_mode == "b"
    assert abs(trace.events[0].t - 1.25) < 1e-12
    # with steps short enough never to pass x = 1.5 the crossing is found at the same instant
    ok = nan_guard_run("sqrt(1.5 - x) - 0.5", max_step=0.1)
    assert ok.final_mode == "b" and abs(ok.events[0].t - trace.events[0].t) < 1e-12


def test_a_guard_that_is_nan_on_the_path_ends_the_run_with_an_error_there_keeping_the_trace():
    # sqrt(1.5 - x) + 1 never crosses zero, and is nan once x = t passes 1.5: the run ends with the error
    # at x = 1.5 (to the resolution of t), everything before it kept
    trace = nan_guard_run("sqrt(1.5 - x) + 1")
    assert trace.status == "error" and trace.final_mode == "a"
    assert "transition 'g' guard: FloatingPointError: the guard is nan" in trace.message
    t = float(trace.message.split("(evaluated at t=")[1].rstrip(")"))
    assert 1.5 <= t <= 3.0   # printed to 10 digits: a point past 1.5
    assert 1.5 - 1e-9 < trace.final_t <= 1.5 and f"at t={trace.final_t!r} in mode 'a'" in trace.message
    assert abs(trace.at(1.2)[0] - 1.2) < 1e-12


def test_a_guard_before_the_edge_of_the_flows_domain_fires_although_a_solver_stage_passes_the_edge():
    # x' = sqrt(1 - x) from 0: x = 1 - (1 - t/2)^2 reaches 1 at t = 2, and the guard x - (1 - 1e-8) crosses
    # at t = 2 (1 - 1e-4); a stage of the step across it evaluated the flow past x = 1 (nan), which ended the
    # run with an error at t = 0 and nothing computed
    m = model("""
states: [x]
modes: {a: {flow: {x: "sqrt(1 - x)"}}, b: {flow: {x: "0"}}}
transitions: [{name: near, from: a, to: b, guard: "x - (1 - 1e-8)", direction: rising}]
initial: {mode: a, state: {x: 0}}
""")
    with np.errstate(invalid="ignore"):
        trace = simulate(m, 5.0)
    assert trace.status == "completed" and trace.final_mode == "b"
    assert abs(trace.events[0].t - 2 * (1 - 1e-4)) < 1e-8
    for t in (0.5, 1.0, 1.9):
        assert abs(trace.at(t)[0] - (1 - (1 - t / 2) ** 2)) < 1e-9


def test_a_flow_that_fails_on_the_path_keeps_what_was_computed_before_it():
    # x' = sqrt(0.5 - t) is nan past t = 0.5: the run ends there with the error, and the trace holds the
    # solution up to it, x = (2/3) (0.5^1.5 - (0.5 - t)^1.5) (it ended at t = 0, x = 0, all of it lost)
    m = model("""
states: [x]
modes: {a: {flow: {x: "sqrt(0.5 - t)"}}}
initial: {mode: a, state: {x: 0}}
""")
    with np.errstate(invalid="ignore"):
        trace = simulate(m, 2.0)
    assert trace.status == "error" and "non-finite derivative of ['x']" in trace.message
    assert 0.5 - 1e-9 < trace.final_t <= 0.5 and f"at t={trace.final_t!r} in mode 'a'" in trace.message
    exact = lambda t: 2 / 3 * (0.5 ** 1.5 - (0.5 - t) ** 1.5)
    for t in (0.1, 0.3, 0.45, trace.final_t):
        assert abs(trace.at(t)[0] - exact(t)) < 1e-9


def test_a_python_guard_that_returns_a_truth_value_is_an_error_naming_it():
    m = model("""
states: [x]
modes: {a: {flow: {x: "1"}}, b: {}}
transitions: [{name: over, from: a, to: b, guard: "helpers_models:truth_guard", direction: rising}]
initial: {mode: a, state: {x: 0}}
""", allow_modules=["helpers_models"])
    trace = simulate(m, 2.0)
    assert trace.status == "error" and "transition 'over' guard" in trace.message
    assert "TypeError: gave False, a truth value; it must be a number whose sign the solver watches" in trace.message


def test_an_error_in_a_reset_names_the_instant_of_the_event():
    m = model("""
states: [x]
params: {p: -1}
modes: {a: {flow: {x: "1"}}}
transitions: [{name: half, from: a, to: a, guard: "x - 0.5", direction: rising, reset: {x: "sqrt(p)"}}]
initial: {mode: a, state: {x: 0}}
""")
    with np.errstate(invalid="ignore"):
        trace = simulate(m, 1.0)
    assert trace.status == "error" and "transition 'half' reset" in trace.message
    assert abs(trace.final_t - 0.5) < 1e-12 and f"at t={trace.final_t!r}" in trace.message


def test_a_first_step_longer_than_a_clocks_period_is_cut_to_the_segment():
    # solve_ivp refuses a first_step longer than its span: every segment between ticks 0.1 apart raised
    # "first_step exceeds bounds" out of simulate
    m = model("""
states: [x]
modes: {a: {flow: {x: "1"}}}
transitions: [{name: tick, from: a, to: a, every: 0.1}]
initial: {mode: a, state: {x: 0}}
""")
    trace = simulate(m, 1.0, first_step=0.5)
    assert trace.status == "completed" and len(trace.events) == 10
    assert abs(trace.final_state["x"] - 1.0) < 1e-12


def test_an_error_in_a_model_function_says_when_it_was_evaluated():
    # log(1 - t) is defined up to t = 1: the first failing evaluation is past 1, after the last accepted state
    m = model("""
states: [x]
modes: {a: {flow: {x: "log(1 - t)"}}}
initial: {mode: a, state: {x: 0}}
""")
    with np.errstate(invalid="ignore", divide="ignore"):
        trace = simulate(m, 2.0, max_step=0.01)
    assert trace.status == "error" and "non-finite derivative of ['x']" in trace.message
    t = float(trace.message.split("(evaluated at t=")[1].rstrip(")"))
    assert t >= 1.0 and trace.final_t <= 1.0


def fast_guard_case(rng, c_max=0.8):
    """A model whose guard sin(w x + phi) - c varies faster than its flow x' = 1 (which lets the solver take
    steps of seconds), and the instant of its first crossing in its direction (0 when it starts inside).
    With w <= 30 and |c| <= c_max each excursion of the guard to either side lasts at least
    2 acos(c_max) / 30 s (0.043 s for c_max = 0.8)."""
    w, phi, c = rng.uniform(1, 30), rng.uniform(0, 2 * math.pi), rng.uniform(-c_max, c_max)
    direction = str(rng.choice(["rising", "falling"]))
    text = f"""
states: [x]
modes: {{a: {{flow: {{x: "1"}}}}, b: {{flow: {{x: "0"}}, terminal: true}}}}
transitions: [{{name: g, from: a, to: b, guard: "sin({w!r}*x + {phi!r}) - {c!r}", direction: {direction}}}]
initial: {{mode: a, state: {{x: 0.0}}}}
"""
    g0 = math.sin(phi) - c
    if (g0 > 0) if direction == "rising" else (g0 < 0):
        return text, 0.0   # inside its firing region when the mode is entered: fires at once
    # sin u = c rising at asin(c) + 2 pi n, falling at pi - asin(c) + 2 pi n; the first such u after phi
    target = math.asin(c) if direction == "rising" else math.pi - math.asin(c)
    u = target + 2 * math.pi * math.ceil((phi - target) / (2 * math.pi))
    if u <= phi:
        u += 2 * math.pi
    return text, (u - phi) / w


@pytest.mark.parametrize("method", ["DOP853", "RK45", "LSODA"])
def test_a_guard_crossing_twice_within_one_solver_step_is_found(method):
    # the solver compares a guard's signs at its step ends only; the engine also checks guard_samples points
    # inside each step (default 10), so two crossings further apart than step / 11 are both seen and the
    # first one fires: here steps are at most 0.4 s (0.036 s between points) and the guard's excursions
    # last at least 0.043 s
    rng = np.random.default_rng(2)
    cases = [fast_guard_case(rng) for _ in range(40)]
    wrong = {}
    for samples in (0, None):
        wrong[samples] = 0
        for text, expected in cases:
            trace = simulate(model(text), 10.0, method=method, guard_samples=samples, max_step=0.4)
            if not trace.events or abs(trace.events[0].t - expected) > 1e-9:
                wrong[samples] += 1
    assert wrong[None] == 0
    assert wrong[0] >= 2   # lost with the step ends alone (DOP853 4, RK45 9, LSODA 2 of these 40)


@pytest.mark.parametrize("method", ["DOP853", "RK45"])
def test_guard_spacing_finds_the_crossings_of_long_steps_without_a_bound_on_the_step(method):
    # the same 40 draws with no max_step: under x' = 1 the steps grow to seconds and the step ends alone lose
    # crossings; guard_spacing=0.036 s (the spacing of the test above) checks every 0.036 s of each step and
    # finds the first crossing of every draw, with the solver's own steps
    rng = np.random.default_rng(2)
    cases = [fast_guard_case(rng) for _ in range(40)]
    wrong = {}
    for samples, spacing in ((0, None), (0, 0.036)):
        wrong[spacing] = 0
        for text, expected in cases:
            trace = simulate(model(text), 10.0, method=method, guard_samples=samples, guard_spacing=spacing)
            if not trace.events or abs(trace.events[0].t - expected) > 1e-9:
                wrong[spacing] += 1
    assert wrong[0.036] == 0
    assert wrong[None] >= 2


def test_guard_spacing_is_checked_in_arguments_models_and_against_the_run():
    m = model("""
states: [x]
modes: {a: {flow: {x: "1"}}}
initial: {mode: a, state: {x: 0}}
""")
    for bad in (0, -1.0, math.nan, "0.1"):
        with pytest.raises(SimulationError, match="guard_spacing must be a number of seconds > 0"):
            simulate(m, 1.0, guard_spacing=bad)
    with pytest.raises(SimulationError, match=r"guard_spacing=1e-09 s over a run of t_end - t0 = 10 s checks "
                                              r"the guards at 1e\+10 points"):
        simulate(m, 10.0, guard_spacing=1e-9)
    with pytest.raises(hybrid.ModelError, match=r"option 'guard_spacing' must be a number of seconds > 0"):
        model("""
states: [x]
options: {guard_spacing: 0}
modes: {a: {flow: {x: "1"}}}
initial: {mode: a, state: {x: 0}}
""")


def test_guard_samples_must_be_a_whole_number():
    m = model("""
states: [x]
modes: {a: {flow: {x: "1"}}}
initial: {mode: a, state: {x: 0}}
""")
    for bad in (-1, 2.5, True, "3", math.inf, math.nan):
        with pytest.raises(SimulationError, match="guard_samples must be a whole number >= 0"):
            simulate(m, 1.0, guard_samples=bad)


def test_an_invariant_that_dips_below_zero_within_one_step_is_violated_at_the_first_dip():
    # sin(20 x) + 0.9 < 0 first for 20 x in (pi + asin 0.9, 2 pi - asin 0.9): x from 0.2131 to 0.2582 s,
    # wider than a 0.4 s step over 11; with step ends only (and no bound on the step, which grows to
    # seconds under x' = 1) the run went through every dip and completed
    m = model("""
states: [x]
modes: {a: {flow: {x: "1"}, invariant: "sin(20*x) + 0.9"}}
initial: {mode: a, state: {x: 0}}
""")
    trace = simulate(m, 10.0, max_step=0.4)
    assert trace.status == "invariant_violated"
    assert abs(trace.final_t - (math.pi + math.asin(0.9)) / 20) < 1e-9
    assert simulate(m, 10.0, guard_samples=0).status == "completed"


def _plateau(guard, direction, invariant=None, method="DOP853", guard_samples=10):
    """``x' = 1`` from 0 in mode a; ``guard`` (a function of x that is exactly zero on intervals) leads to b."""
    inv = f', invariant: "{invariant}"' if invariant else ""
    m = model(f"""
states: [x]
modes:
  a: {{flow: {{x: "1"}}{inv}}}
  b: {{flow: {{x: "1"}}}}
transitions:
  - {{name: go, from: a, to: b, guard: "{guard}", direction: {direction}}}
initial: {{mode: a, state: {{x: 0}}}}
""")
    return simulate(m, 4.0, method=method, guard_samples=guard_samples)


@pytest.mark.parametrize("method", ["DOP853", "RK45", "LSODA"])
@pytest.mark.parametrize("samples", [0, 10])
def test_a_guard_that_reaches_zero_and_stays_there_fires_when_it_arrives(method, samples):
    """min(x - 1, 0) is -1 at the start, rises to 0 at t = 1 and stays 0: zero counts as the firing side of a
    rising guard, so it fires on arriving, at t = 1 (it fired somewhere on the plateau, t = 1.23, when the
    solver's root finder took any zero for the crossing)."""
    for direction in ("rising", "either"):
        trace = _plateau("min(x - 1, 0)", direction, method=method, guard_samples=samples)
        assert [e.name for e in trace.events] == ["go"]
        assert trace.events[0].t == pytest.approx(1.0, abs=1e-12)
    # the mirror image, falling onto zero from above
    trace = _plateau("max(1 - x, 0)", "falling", method=method, guard_samples=samples)
    assert [e.name for e in trace.events] == ["go"] and trace.events[0].t == pytest.approx(1.0, abs=1e-12)
    trace = _plateau("max(1 - x, 0)", "either", method=method, guard_samples=samples)
    assert trace.events[0].t == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("direction", ["rising", "falling", "either"])
def test_a_guard_that_sits_on_zero_or_leaves_it_fires_at_no_instant_of_it(direction):
    """A guard on zero at the start is re-armed; staying on zero, or leaving it, is no crossing (the solver
    counts 0 -> 0 between two steps as one, and the engine fired every such guard at the first step's end,
    t = 1e-4, before zero counted as the firing side)."""
    for guard in ("0", "max(x - 1, 0)", "-max(x - 1, 0)", "max(x - 1, 0) - max(x - 2, 0)"):
        trace = _plateau(guard, direction)
        assert trace.events == [] and trace.status == "completed" and trace.final_mode == "a", guard
    # on zero until t = 1, below it until t = 3: leaving zero downwards re-arms a rising guard, which then
    # fires at its crossing at t = 3; a falling one stays on its firing side and never fires
    expected = {"rising": [3.0], "either": [3.0], "falling": []}[direction]
    trace = _plateau("max(x - 1, 0) * (x - 3)", direction)
    assert [e.t for e in trace.events] == pytest.approx(expected, abs=1e-12)


def test_guards_of_a_frozen_state_on_zero_do_not_fire_at_every_step():
    """Two modes whose guards sit on zero, a frozen state (x' = 0 at x = 1) and a discrete variable on its
    threshold (n = 3): nothing crosses.  Before zero counted as the firing side the two guards fired in
    turn at every solver step, 100000 events by t = 0.1 and the run stopped with max_events."""
    m = model("""
states: [x]
discrete: {n: 3}
modes:
  a: {flow: {x: "0"}}
  b: {flow: {x: "0"}}
transitions:
  - {name: ab, from: a, to: b, guard: "x - 1", direction: rising}
  - {name: ba, from: b, to: a, guard: "n - 3", direction: rising}
initial: {mode: a, state: {x: 1}}
""")
    trace = simulate(m, 5.0)
    assert trace.events == [] and trace.status == "completed" and trace.final_t == 5.0


def test_an_invariant_that_is_zero_holds_and_is_violated_when_it_goes_below():
    """The invariant holds while it is >= 0: "0" holds for the whole run (it was reported violated at t = 0),
    and -max(x - 1, 0), zero until t = 1, is violated on going negative there."""
    trace = _plateau("x - 10", "rising", invariant="0")
    assert trace.status == "completed" and trace.final_t == 4.0
    trace = _plateau("x - 10", "rising", invariant="-max(x - 1, 0)")
    assert trace.status == "invariant_violated" and trace.final_t == pytest.approx(1.0, abs=1e-12)


def _tick_beside_crossing(tick_priority, cross_priority, tick_first=True, tick_to="c", tick_reset=""):
    """x' = 1 from 0; ``cross`` (a -> b) on x - 0.5 rising and a clock ``tick`` every 0.5 s (to ``tick_to``)
    are due at the same instant, t = 0.5."""
    tick = (f'  - {{name: tick, from: a, to: {tick_to}, every: 0.5, priority: {tick_priority}'
            f'{", reset: {" + tick_reset + "}" if tick_reset else ""}}}')
    cross = f'  - {{name: cross, from: a, to: b, guard: "x - 0.5", direction: rising, priority: {cross_priority}}}'
    lines = [tick, cross] if tick_first else [cross, tick]
    return simulate(model(f"""
states: [x]
discrete: {{n: 0}}
modes:
  a: {{flow: {{x: "1"}}}}
  b: {{flow: {{x: "1"}}}}
  c: {{flow: {{x: "1"}}}}
transitions:
{chr(10).join(lines)}
initial: {{mode: a, state: {{x: 0}}}}
"""), 1.2)


def test_a_tick_and_a_guard_due_at_one_instant_fire_in_the_order_of_their_priorities():
    """The guard crossing on the tick fired first whatever the priorities said (the solver's root ends the
    segment before the tick is looked at); priorities, then declaration order, decide as among guards."""
    for tick_priority, cross_priority, tick_first, winner in [(2, 1, True, "tick"), (2, 1, False, "tick"),
                                                               (1, 2, True, "cross"), (1, 2, False, "cross"),
                                                               (0, 0, True, "tick"), (0, 0, False, "cross")]:
        trace = _tick_beside_crossing(tick_priority, cross_priority, tick_first)
        first = trace.events[0]
        assert first.t == 0.5 and first.name == winner, (tick_priority, cross_priority, tick_first)
        assert trace.final_mode == {"tick": "c", "cross": "b"}[winner]
        assert len(trace.events) == 1   # the loser's source mode is left at that instant
        if winner == "tick":
            assert first.skipped == ["cross"] and first.kind == "clock"
            assert trace.at(0.5 + 1e-9)[0] == pytest.approx(0.5, abs=1e-8)   # the segment ended on the tick


def test_a_guard_outranked_by_a_self_loop_tick_fires_after_it_at_that_instant_unless_the_tick_moved_it_back():
    trace = _tick_beside_crossing(2, 1, tick_to="a", tick_reset='n: "n + 1"')
    assert [(e.t, e.name) for e in trace.events[:2]] == [(0.5, "tick"), (0.5, "cross")]
    assert trace.final_mode == "b" and trace.events[1].discrete_before["n"] == 1
    # the tick's reset takes x back to 0: the guard is on its non-firing side after it, and does not fire
    trace = _tick_beside_crossing(2, 1, tick_to="a", tick_reset='x: "0"')
    assert [e.name for e in trace.events] == ["tick", "tick"] and trace.final_mode == "a"
    assert trace.events[0].skipped == ["cross"]


def test_a_mode_entered_outside_its_invariant_stops_the_run_there():
    """The invariant x - 1 is -1 when the run starts in it: violated at t = 0 (the solver, which looks for the
    invariant going negative, saw it rise to zero and the run completed).  Entered by a transition at t = 2
    with x = 0.5 after the reset: violated at t = 2.  Left at once by an urgent transition: no stop."""
    base = """
states: [x]
modes:
  a: {flow: {x: "1"}%s}
  b: {flow: {x: "1"}, invariant: "x - 1"}
transitions:
%s
initial: {mode: a, state: {x: 0}}
"""
    trace = simulate(model(base % (', invariant: "x - 1"', "  []")), 3.0)
    assert trace.status == "invariant_violated" and trace.final_t == 0.0 and "is -1.0 < 0 at t=0.0" in trace.message
    trace = simulate(model(base % ("", '  - {name: go, from: a, to: b, guard: "x - 2", direction: rising, '
                                   'reset: {x: "0.5"}}')), 5.0)
    assert trace.status == "invariant_violated" and trace.final_t == pytest.approx(2.0, abs=1e-12)
    assert [e.name for e in trace.events] == ["go"] and trace.final_mode == "b"
    trace = simulate(model(base % (', invariant: "x - 1"', '  - {name: leave, from: a, to: b, when: "True", '
                                   'reset: {x: "1.5"}}')), 1.0)
    assert trace.status == "completed" and trace.final_mode == "b" and trace.final_state["x"] == pytest.approx(2.5)


def test_an_invariant_that_is_nan_where_the_solver_evaluates_it_ends_the_run_with_an_error():
    """sqrt(1.5 - x) is nan past x = 1.5: the solver saw no sign there and the run completed at x = 3,
    through the invariant's boundary; it is an error, as for a guard."""
    m = model("""
states: [x]
modes:
  a: {flow: {x: "1"}, invariant: "sqrt(1.5 - x)"}
initial: {mode: a, state: {x: 0}}
""")
    with np.errstate(invalid="ignore"):
        trace = simulate(m, 3.0)
    assert trace.status == "error" and "invariant is nan" in trace.message
    assert 1.5 - 1e-9 < trace.final_t <= 1.5   # at the edge of its domain, the path up to it kept


def test_the_state_of_a_trace_is_asked_for_only_within_the_run():
    trace = simulate(load_model(EXAMPLES / "bouncing_ball.yaml"), 1.0)
    assert trace.at(0.3)[0] == pytest.approx(1.0 - 9.81 * 0.3 ** 2 / 2, rel=1e-9)   # free fall before the bounce
    for t in (-0.1, 1.5, math.nan):   # nan was answered with a state of nans
        with pytest.raises(ValueError, match="outside the run"):
            trace.at(t)


def test_the_limits_and_tolerances_given_to_simulate_are_checked():
    """dt_out = -1 gave a grid of its own, nan a raw ValueError of numpy; each limit or tolerance out of its
    range is a SimulationError naming it and what it must be."""
    thermostat = EXAMPLES / "thermostat.yaml"
    for kw, message in [({"dt_out": -1.0}, "dt_out must be a finite number > 0"),
                        ({"dt_out": math.nan}, "dt_out must be a finite number > 0"),
                        ({"max_events": 0}, "max_events must be a whole number >= 1"),
                        ({"zeno_events": 2.5}, "zeno_events must be a whole number >= 1"),
                        ({"max_chain": True}, "max_chain must be a whole number >= 1"),
                        ({"zeno_window": -1.0}, "zeno_window must be a finite number >= 0"),
                        ({"guard_tol": math.nan}, "guard_tol must be a finite number >= 0"),
                        ({"simultaneous_tol": math.inf}, "simultaneous_tol must be a finite number >= 0")]:
        with pytest.raises(SimulationError, match=message):
            simulate(thermostat, 1.0, **kw)
    grid = simulate(thermostat, 1.0, dt_out=0.25).t
    assert set(np.round([0.25, 0.5, 0.75], 12)) <= set(np.round(grid, 12))


def test_a_max_step_that_forces_more_steps_than_the_memory_holds_is_refused_before_the_run():
    """max_step=1e-300 over 1e-9 s ran for ever, its steps' dense output growing (found by a fuzz of the
    CLI); a max_step whose span / max_step exceeds MAX_STEPS is an error naming it and the smallest that
    works, from the arguments or from the model's options; at that smallest one the run goes."""
    from hybrid.engine import MAX_STEPS
    ball = EXAMPLES / "bouncing_ball.yaml"
    with pytest.raises(SimulationError, match=r"argument max_step=1e-300 s over a run of t_end - t0 = 1e-09 s takes "
                                              r"at least 1e\+291 solver steps, more than max_steps=1,000,000; give "
                                              r"a max_step of at least 1e-15 s"):
        simulate(ball, 1e-9, max_step=1e-300)
    m = model("""
states: [x]
modes: {a: {flow: {x: "1"}}}
initial: {mode: a, state: {x: 0}}
options: {max_step: 1.0e-9}
""")
    with pytest.raises(SimulationError, match=r"model option max_step=1e-09 s over a run of t_end - t0 = 1 s takes "
                                              r"at least 1e\+09"):
        simulate(m, 1.0)
    trace = simulate(m, 1e-9 * MAX_STEPS / 1000)   # a thousandth of the steps allowed, of 1e-9 s
    assert trace.status == "completed" and trace.final_state["x"] == pytest.approx(1e-12 * MAX_STEPS, rel=1e-9)


def test_the_csv_of_a_run_has_a_column_for_each_element_of_a_vector_discrete_variable(tmp_path):
    """A vector discrete variable (vnav's kappa) was left out of the CSV; it has one column per element."""
    m = model("""
states: [x]
discrete: {v: [1.0, -2.0], n: 0}
modes: {a: {flow: {x: "1"}}}
transitions:
  - {name: tick, from: a, to: a, every: 0.5, reset: {v: "v * 2", n: "n + 1"}}
initial: {mode: a, state: {x: 0}}
""")
    trace = simulate(m, 1.2)
    trace.to_csv(tmp_path / "run.csv")
    rows = [line.split(",") for line in (tmp_path / "run.csv").read_text().splitlines()]
    assert rows[0] == ["t", "mode", "x", "v[0]", "v[1]", "n"]
    last = rows[-1]   # after the ticks at 0.5 and 1.0: v = (1, -2) * 4, n = 2
    assert float(last[0]) == pytest.approx(1.2) and [float(c) for c in last[3:5]] == [4.0, -8.0] and last[5] == "2"


def test_the_csv_of_a_run_holds_the_signals_and_outputs_asked_for_at_each_sample(tmp_path, capsys):
    """The trace CSV held states and discrete variables only: `--signals` (to_csv(signals=)) adds signals and
    mode outputs, each computed at each sample (here closed forms of x), a vector one column per element,
    empty in a mode without the output; an unknown name is a usage error before the run."""
    from hybrid.cli import main
    text = """
states: [x]
signals: {sq: "x * x"}
modes:
  a: {flow: {x: "1"}, outputs: {u: "[x, 2 * x]"}}
  b: {flow: {x: "-1"}}
transitions:
  - {name: go, from: a, to: b, guard: "x - 1", direction: rising}
initial: {mode: a, state: {x: 0}}
"""
    (tmp_path / "m.yaml").write_text(text)
    out = tmp_path / "run.csv"
    assert main(["simulate", str(tmp_path / "m.yaml"), "--t-end", "1.5", "--csv", str(out), "--signals", "sq,u"]) == 0
    rows = [line.split(",") for line in out.read_text().splitlines()]
    assert rows[0] == ["t", "mode", "x", "sq", "u[0]", "u[1]"]
    for row in rows[1:]:
        x = float(row[2])
        assert float(row[3]) == pytest.approx(x * x, rel=1e-12, abs=1e-15)
        if row[1] == "a":
            assert [float(row[4]), float(row[5])] == pytest.approx([x, 2 * x])
        else:
            assert row[4:] == ["", ""]
    assert {row[1] for row in rows[1:]} == {"a", "b"}
    with pytest.raises(SystemExit):
        main(["simulate", str(tmp_path / "m.yaml"), "--t-end", "1", "--csv", str(out), "--signals", "sq,v"])
    assert "--signals: no signal or mode output named 'v'; the model has sq, u" in capsys.readouterr().err


def test_the_npz_of_a_run_holds_every_discrete_variable_at_every_sample(tmp_path):
    """The NPZ file had the states and events but no discrete variable (vnav's flags and kappa)."""
    m = model("""
states: [x]
discrete: {v: [1.0, -2.0], n: 0, up: false}
modes: {a: {flow: {x: "1"}}}
transitions:
  - {name: tick, from: a, to: a, every: 0.5, reset: {v: "v * 2", n: "n + 1", up: "not up"}}
initial: {mode: a, state: {x: 0}}
""")
    trace = simulate(m, 1.2, dt_out=0.1)
    trace.to_npz(tmp_path / "run.npz")
    data = np.load(tmp_path / "run.npz", allow_pickle=False)
    assert list(data["discrete_names"]) == ["v", "n", "up"]
    t = data["t"]
    first = {ti: j for j, ti in reversed(list(enumerate(t)))}   # an event's instant has a sample before it and one after
    steps = np.array([sum(e.t < ti or (e.t == ti and j > first[ti]) for e in trace.events) for j, ti in enumerate(t)])
    assert data["discrete_v"].shape == (len(t), 2) and data["discrete_up"].dtype == bool
    assert np.array_equal(data["discrete_n"], steps)   # the ticks before each sample (the one at an event: after)
    assert np.array_equal(data["discrete_v"], np.column_stack([2.0 ** steps, -2.0 * 2.0 ** steps]))
    assert np.array_equal(data["discrete_up"], steps % 2 == 1)


def test_resample_and_evaluate_name_what_is_wrong_with_their_argument():
    """resample(0) raised ZeroDivisionError, resample(-1) gave no samples, resample(nan) numpy's ValueError;
    evaluate('nope') a bare KeyError."""
    trace = simulate(EXAMPLES / "thermostat.yaml", 2.0)
    grid, states = trace.resample(0.5)
    assert grid.tolist() == [0.0, 0.5, 1.0, 1.5, 2.0] and states.shape == (5, 1)
    for dt in (0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="dt must be a finite number of seconds > 0"):
            trace.resample(dt)
    assert len(trace.evaluate("too_hot")) == len(trace.t)
    with pytest.raises(KeyError, match="'nope' is not a state, parameter, discrete variable, signal or output"):
        trace.evaluate("nope")


def test_a_clock_finer_than_the_floats_near_the_end_of_the_run_is_refused():
    """Ticks every 1e-10 s from t0 = 1e7, where floats are 1.9e-9 s apart, collapsed onto each other and the
    run ended as zeno; the period is an error naming the transition and the smallest period that works."""
    m = model("""
states: [x]
discrete: {n: 0}
modes: {a: {flow: {x: "1"}}}
transitions:
  - {name: tick, from: a, to: a, every: 1.0e-10, reset: {n: "n + 1"}}
initial: {mode: a, state: {x: 0}}
""")
    with pytest.raises(SimulationError, match=r"transition 'tick': a period of 1e-10 s cannot be kept up to "
                                              r"t=10000000.000001, where floats are 1.9e-09 s apart"):
        simulate(m, 1e7 + 1e-6, t0=1e7)
    trace = simulate(m, 1e-8 + 1e-12, zeno_window=0.0)   # near t = 0 the same period is fine: 100 ticks
    assert trace.final_discrete["n"] == 100 and trace.events[-1].t == pytest.approx(1e-8, rel=1e-12)


def test_a_clock_counted_from_an_offset_too_far_for_its_period_is_refused_and_a_far_one_that_fits_keeps_time():
    """Ticks offset + k*period from offset -1e308 overflowed the count k (an OverflowError out of simulate):
    where floats near the offset are farther apart than the period allows, the period is an error naming the
    offset; from offset -1e6 the ticks of 0.5 s still fall on the grid to the floats' resolution there."""
    text = """
states: [x]
discrete: {n: 0}
modes: {a: {flow: {x: "1"}}}
transitions:
  - {name: tick, from: a, to: a, every: 0.5, offset: OFFSET, reset: {n: "n + 1"}}
initial: {mode: a, state: {x: 0}}
"""
    for offset, spacing in (("-1.0e+308", "2e+292"), ("-1.0e+17", "16")):
        with pytest.raises(SimulationError, match=rf"transition 'tick': a period of 0.5 s cannot be kept from its "
                                                  rf"offset {re.escape(repr(float(offset)))}, where floats are {re.escape(spacing)} s apart"):
            simulate(model(text.replace("OFFSET", offset)), 2.0)
    trace = simulate(model(text.replace("OFFSET", "-1.0e+6")), 2.0)
    ticks = [e.t for e in trace.events]
    assert len(ticks) == 5 and ticks == pytest.approx([0.0, 0.5, 1.0, 1.5, 2.0], abs=np.spacing(1e6))


@pytest.mark.parametrize("example, t_end", [("bouncing_ball.yaml", 3.0), ("thermostat.yaml", 30.0)])
def test_states_at_many_instants_are_those_of_each_instant_in_turn(example, t_end):
    """``Trace.states_at`` calls each segment's dense output once on its instants (the metrics' grid, resample,
    evaluate): the segments and states of ``segment_at`` and ``at``, event instants included (right-continuous),
    in any order."""
    trace = simulate(EXAMPLES / example, t_end)
    assert len(trace.events) >= 3
    times = np.concatenate([np.linspace(0.0, trace.final_t, 397), [e.t for e in trace.events]])
    times = np.random.default_rng(0).permutation(times)
    segments, states = trace.states_at(times)
    assert [seg is trace.segment_at(t) for seg, t in zip(segments, times)] == [True] * len(times)
    one_by_one = np.array([trace.at(t) for t in times])
    assert states.shape == one_by_one.shape
    np.testing.assert_allclose(states, one_by_one, rtol=1e-14, atol=1e-14)
    grid, resampled = trace.resample(0.1)
    np.testing.assert_allclose(resampled, [trace.at(t) for t in grid], rtol=1e-14, atol=1e-14)
    for bad in ([-1.0], [trace.final_t + 1.0], [math.nan]):
        with pytest.raises(ValueError, match="outside the run"):
            trace.states_at(bad)


@pytest.mark.parametrize("t0", [math.nan, math.inf, -math.inf, True, "0"])
def test_a_start_time_that_is_not_a_finite_number_is_refused(t0):
    """simulate(t0=nan) 'completed' at t = nan with no event (every comparison with nan is false)."""
    with pytest.raises(SimulationError, match="t0 must be a finite number of seconds, got"):
        simulate(EXAMPLES / "bouncing_ball.yaml", 3.0, t0=t0)


def test_allow_modules_given_as_one_name_is_that_module_not_its_letters():
    """allow_modules="helpers_models" was iterated letter by letter, so the module stayed refused."""
    text = "states: [x]\nmodes:\n  m: {flow: 'helpers_models:exploding_flow'}\ninitial: {mode: m, state: {x: 1}}\n"
    for allowed in ("helpers_models", "numpy, helpers_models", ["helpers_models"]):
        trace = simulate(model(text, allow_modules=allowed), 0.4)   # x' = 1 up to t = 0.5
        assert trace.status == "completed" and trace.x[-1, 0] == pytest.approx(1.4, abs=1e-12)


def test_trace_queries_name_what_is_wrong_with_their_argument():
    """at('1') raised "'<=' not supported between float and str", at(True) gave the state at t = 1,
    state('nope') "tuple.index(x): x not in tuple", discrete('nope') a bare KeyError."""
    trace = simulate(EXAMPLES / "thermostat.yaml", 3.0)
    for bad in ("1", True, None):
        with pytest.raises(TypeError, match="t must be a number of seconds"):
            trace.at(bad)
    with pytest.raises(TypeError, match="states_at"):
        trace.mode_at([1.0, 2.0])
    assert trace.at(np.int64(1))[0] == trace.at(1.0)[0]
    with pytest.raises(KeyError, match=r"'nope' is not a state of model 'thermostat'; states are \['x'\]"):
        trace.state("nope")
    with pytest.raises(KeyError, match=r"'nope' is not a discrete variable of model 'thermostat'; they are \['count'\]"):
        trace.discrete("nope")


def test_a_grid_of_more_samples_than_the_memory_holds_is_refused_before_it_is_made(monkeypatch):
    """dt_out=1e-9 over 1 s (a billion samples, 70 bytes each) filled the memory: dt_out=1e-7 already took
    0.7 GB and 5.5 s.  A grid of more than MAX_GRID_SAMPLES is an error naming the step that would do."""
    import hybrid.trace
    ball = EXAMPLES / "bouncing_ball.yaml"
    with pytest.raises(SimulationError, match=r"dt_out=1e-09 s over 1 s makes 1e\+09 samples, more than "
                                              r"10,000,000; give a step of at least 1e-07 s"):
        simulate(ball, 1.0, dt_out=1e-9)
    trace = simulate(ball, 1.0)
    with pytest.raises(ValueError, match="dt=1e-08 s over 1 s makes 1e"):
        trace.resample(1e-8)
    monkeypatch.setattr(hybrid.trace, "MAX_GRID_SAMPLES", 1000)
    assert len(trace.resample(1e-3)[0]) == 1001   # the limit itself is a grid
    with pytest.raises(ValueError, match="more than 1,000; give a step of at least 0.001 s"):
        trace.resample(5e-4)


def test_a_namespace_shows_every_name_computes_a_signal_once_and_cannot_be_changed():
    """ns[name] finds params, discrete values, states and t, and computes a signal or a mode output on
    first use (once); ``in``, ``get``, iteration and ``len`` include the signals not computed yet; an
    assignment is refused."""
    import helpers_models
    helpers_models.COUNTS.clear()
    m = model("""
states: [x]
params: {a: 2.0}
discrete: {n: 3}
signals: {s: "helpers_models:counted_signal", double: "2 * s"}
modes:
  m: {flow: {x: "1"}, outputs: {out: "double + a"}}
initial: {mode: m, state: {x: 0}}
""", allow_modules=["helpers_models"])
    ns = m.namespace("m", 0.25, np.array([1.5]), {"n": 3})
    names = {"a", "n", "x", "t", "s", "double", "out"}
    assert set(ns) == names and len(ns) == len(names) and set(ns.keys()) == names
    assert all(name in ns for name in names) and "nope" not in ns and ns.get("nope", 7) == 7
    assert ns["t"] == 0.25 and ns["x"] == 1.5 and ns["n"] == 3 and ns["a"] == 2.0
    assert helpers_models.COUNTS == {}                 # nothing computed by the questions above
    assert ns.get("out") == 2 * (1.5 - 0.5) + 2.0      # counted_signal is x - 0.5
    assert ns["double"] == 2.0 and ns["s"] == 1.0 and sum(helpers_models.COUNTS.values()) == 1
    assert dict(ns.items())["out"] == 4.0 and len(list(ns.values())) == len(names)
    with pytest.raises(KeyError):
        ns["nope"]
    for change in (lambda: ns.__setitem__("x", 0.0), lambda: ns.update(x=0.0), lambda: ns.pop("x"),
                   lambda: ns.setdefault("y", 1.0), lambda: ns.clear(), lambda: ns.__delitem__("x")):
        with pytest.raises(TypeError, match="read-only"):
            change()
    assert ns["x"] == 1.5 and ns == ns and ns != m.namespace("m", 0.25, np.array([1.5]), {"n": 3})
    # a copy is the same instant with what is known so far; it computes the rest on its own
    import copy
    fresh = m.namespace("m", 0.25, np.array([1.5]), {"n": 3})
    assert fresh.known() == {"a": 2.0, "n": 3, "x": 1.5, "t": 0.25}
    fresh["s"]
    for other in (copy.copy(fresh), copy.deepcopy(fresh), fresh.copy()):
        assert type(other) is type(fresh) and other.known() == fresh.known() and other["out"] == 4.0
        assert "out" not in fresh.known() and other.t == 0.25
        assert other != fresh and not other == fresh
    twin, twin2 = (m.namespace("m", 0.25, np.array([1.5]), {"n": 3}) for _ in range(2))
    assert twin != twin2 and not twin == twin2


def test_numpy_numbers_are_numbers_for_every_argument_and_a_bool_is_not_a_time():
    """A value computed with numpy (np.int64, np.float32) is taken wherever a number is, with the same result
    as the Python number; a bool (True == 1 for Python) is refused as t_end, as it is elsewhere."""
    m = model("""
states: [x]
params: {a: 1.0}
discrete: {k: 0}
modes: {m: {flow: {x: "a"}}}
transitions: [{name: tick, from: m, to: m, every: 0.5, reset: {k: "k + 1"}}]
initial: {mode: m, state: {x: 0}}
""")
    plain = simulate(m, 2.0, t0=0, params={"a": 3}, max_step=1, rtol=1e-6, guard_samples=2, dt_out=0.25)
    numpy = simulate(m, np.int64(2), t0=np.int32(0), params={"a": np.int64(3)}, max_step=np.int64(1),
                     rtol=np.float32(1e-6), guard_samples=np.int64(2), dt_out=np.float64(0.25))
    assert numpy.status == plain.status == "completed" and numpy.final_discrete == plain.final_discrete == {"k": 4}
    assert numpy.final_state == plain.final_state and plain.final_state["x"] == pytest.approx(6.0, abs=1e-9)
    assert [(e.name, e.t) for e in numpy.events] == [(e.name, e.t) for e in plain.events]
    for bad in (True, np.float64("nan")):
        with pytest.raises(SimulationError, match="t_end must be a finite number"):
            simulate(m, bad)
    with pytest.raises(SimulationError, match="guard_samples must be a whole number"):
        simulate(m, 1.0, guard_samples=np.bool_(True))


INTERRUPTED_MODEL = """
states: [x]
discrete: {n: 0}
modes: {a: {flow: "helpers_models:interrupted_flow"}}
transitions:
  - {name: tick, from: a, to: a, every: 1.0, reset: {n: "n + 1"}}
initial: {mode: a, state: {x: 0}}
"""


def test_ctrl_c_stops_a_script_as_a_keyboard_interrupt_that_carries_the_run_up_to_it():
    """A KeyboardInterrupt inside the solver's step (t > 2.5) left the caller with nothing; it is now
    Interrupted (a KeyboardInterrupt) whose trace holds the segments and ticks completed before it, and the
    segment under way up to its last completed step (past the tick at 2, before 2.5: steps of 0.1 s at most,
    so that some complete there)."""
    from hybrid import Interrupted
    m = model(INTERRUPTED_MODEL, allow_modules=["helpers_models"])
    with pytest.raises(KeyboardInterrupt) as info:
        simulate(m, 10.0, max_step=0.1)
    assert isinstance(info.value, Interrupted)
    trace = info.value.trace
    assert trace.status == "interrupted" and 2.0 < trace.final_t <= 2.5, (trace.status, trace.final_t)
    assert [e.t for e in trace.events] == [1.0, 2.0] and trace.final_discrete["n"] == 2
    assert trace.at(1.5)[0] == pytest.approx(1.5, abs=1e-12)
    assert trace.final_state["x"] == pytest.approx(trace.final_t, abs=1e-12)   # x' = 1 from x(0) = 0
    assert f"interrupted (Ctrl-C) in mode 'a'; the trace holds the run up to t={trace.final_t!r}" == trace.message


def test_hybrid_simulate_writes_the_outputs_of_an_interrupted_run_and_exits_130(tmp_path, monkeypatch, capsys):
    from hybrid.cli import main
    monkeypatch.syspath_prepend(str(Path(__file__).parent))
    path = tmp_path / "ctrl_c.yaml"
    path.write_text(INTERRUPTED_MODEL)
    out = tmp_path / "run.json"
    code = main(["--allow-module", "helpers_models", "simulate", str(path), "--t-end", "10", "--max-step", "0.1",
                 "--json", str(out), "--csv", str(tmp_path / "run.csv")])
    assert code == 130
    run = json.loads(out.read_text())
    assert run["status"] == "interrupted" and [e["t"] for e in run["events"]] == [1.0, 2.0]
    rows = (tmp_path / "run.csv").read_text().splitlines()
    assert float(rows[-1].split(",")[0]) == run["final"]["t"] and 2.0 < run["final"]["t"] <= 2.5
    assert "status: interrupted — interrupted (Ctrl-C)" in capsys.readouterr().out


TICKING_MODEL = """
states: [x]
discrete: {n: 0}
params: {halve: 0.0}
modes: {a: {flow: {x: "-x"}}}
transitions:
  - {name: tick, from: a, to: a, every: 0.1, reset: {n: "n + 1", x: "x * 0.5 if halve > 0 else x"}}
initial: {mode: a, state: {x: 1.0}}
"""


@pytest.mark.parametrize("halve", [False, True])
def test_after_a_tick_that_moves_no_state_the_solver_goes_on_with_the_step_it_proposed(halve, monkeypatch):
    """A clock's self-loop that changes only discrete values (a hold's sample, a sensor's firing) ends a segment
    every period; the next one starts with the step the solver proposed at the end of the last, as one solver
    going on would, instead of a new initial-step search (a flow evaluation each tick).  A tick that resets
    the state is a new start: the search again.  Either way x follows its closed form."""
    from hybrid.engine import run as engine_run
    starts = []
    integrate = engine_run.integrate

    def spy(fun, t0, y0, t_stop, events, options, max_steps=None):
        sol = integrate(fun, t0, y0, t_stop, events, options, max_steps)
        starts.append((t0, t_stop, options.get("first_step"), sol.h_next))
        return sol
    monkeypatch.setattr(engine_run, "integrate", spy)
    trace = simulate(model(TICKING_MODEL), 2.0, params={"halve": 1.0 if halve else 0.0})
    assert np.allclose([e.t for e in trace.events], np.arange(1, 21) * 0.1, rtol=0, atol=1e-15)   # 2.0 = t_end too
    assert trace.final_state["x"] == pytest.approx(math.exp(-2.0) * (0.5 ** 20 if halve else 1.0), rel=1e-8)
    assert starts[0][2] is None   # the run's first segment: the solver's own search
    for (_, _, _, proposed), (t0, t_stop, first, _) in zip(starts, starts[1:]):
        if halve:
            assert first is None
        else:
            assert first == min(proposed, t_stop - t0) and proposed > 0


def test_a_root_search_evaluates_the_crossing_guard_alone_and_finds_the_same_instant(monkeypatch):
    """The solver's root search asks one guard at a dozen points: it evaluates that guard alone (the other
    guard, a counted Python signal, is not computed there), and finds the instant the whole vector of guards
    finds, to the bit."""
    import helpers_models
    from hybrid.engine import evaluate
    text = """
states: [x]
signals: {s: "helpers_models:counted_signal"}
modes:
  a: {flow: {x: "1"}}
  b: {flow: {x: "0"}, terminal: true}
transitions:
  - {name: far, from: a, to: b, guard: "s - 10", direction: rising}
  - {name: cross, from: a, to: b, guard: "exp(x) - 2", direction: rising}
initial: {mode: a, state: {x: 0}}
"""
    runs = {}
    for alone in (True, False):
        if not alone:   # the vector of every guard at each point of the search, as before
            watched = evaluate.Evaluation.watched_values

            def whole(self, guards, invariant):
                values = watched(self, guards, invariant)
                del values.alone
                return values
            monkeypatch.setattr(evaluate.Evaluation, "watched_values", whole)
        helpers_models.COUNTS.clear()
        trace = simulate(model(text, allow_modules=["helpers_models"]), 5.0, max_step=0.5, guard_samples=0)
        runs[alone] = (trace.events[0].t, trace.events[0].state_before["x"], len(helpers_models.COUNTS))
    (t_alone, x_alone, counted_alone), (t_whole, x_whole, counted_whole) = runs[True], runs[False]
    assert t_alone == t_whole and x_alone == x_whole
    assert abs(t_alone - math.log(2.0)) < 1e-12   # x = t, exp(x) = 2
    assert counted_whole - counted_alone >= 3      # the search's points, where s was not needed
