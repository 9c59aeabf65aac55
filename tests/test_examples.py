"""The example models against their closed forms."""

import math

import pytest

import numpy as np

from hybrid import load_model, simulate
from conftest import EXAMPLES, MODELS, tick_and_crossing


def bounce_times(h0, g, e, n):
    t1 = math.sqrt(2 * h0 / g)
    v1 = math.sqrt(2 * g * h0)
    times, t = [], t1
    for k in range(n):
        times.append(t)
        t += 2 * v1 * e ** (k + 1) / g
    return times


def test_first_ten_bounces_match_closed_form():
    model = load_model(EXAMPLES / "bouncing_ball.yaml")
    trace = simulate(model, 3.8)
    exact = bounce_times(1.0, 9.81, 0.8, 10)
    got = [e.t for e in trace.events[:10]]
    assert len(got) == 10
    assert np.max(np.abs(np.array(got) - exact)) < 1e-8
    # the speed after each bounce is e times the speed before it
    for event in trace.events[:10]:
        assert math.isclose(event.state_after["v"], -0.8 * event.state_before["v"], rel_tol=1e-12)
        assert event.discrete_after["bounces"] == event.discrete_before["bounces"] + 1


def test_bouncing_ball_stops_as_zeno_near_accumulation_time():
    g, e, h0 = 9.81, 0.8, 1.0
    t_inf = math.sqrt(2 * h0 / g) * (1 + 2 * e / (1 - e))
    trace = simulate(EXAMPLES / "bouncing_ball.yaml", 100.0)
    assert trace.status == "zeno"
    assert abs(trace.final_t - t_inf) < 1e-5
    assert trace.final_t < t_inf + 1e-9
    # the whole trace so far is kept
    assert len(trace.events) > 50 and trace.t[0] == 0.0


@pytest.mark.parametrize("e", [0.01, 0.1, 0.3, 0.5, 0.7, 0.95])
def test_a_ball_of_any_restitution_stops_as_zeno_on_the_floor_and_never_falls_through(e):
    # with fast accumulations (small e) the bounces reach the resolution of t with fewer than zeno_events
    # events in zeno_window, and the next crossing used to be lost: the ball fell through the floor to -400 m
    # and the run 'completed' at t_end
    g, h0 = 9.81, 1.0
    t_inf = math.sqrt(2 * h0 / g) * (1 + 2 * e / (1 - e))
    trace = simulate(EXAMPLES / "bouncing_ball.yaml", 30.0, params={"e": e})
    assert trace.status == "zeno", trace.message
    assert t_inf - 1e-6 < trace.final_t <= t_inf + 1e-12
    assert np.min(trace.x[:, 0]) >= -1e-9           # h never below the floor
    assert all(abs(ev.state_before["h"]) <= 1e-9 and ev.state_before["v"] <= 0 for ev in trace.events)


HALVING = """
states: [x]
discrete: {n: 0}
modes: {a: {flow: {x: "1"}}}
transitions:
  - {name: cross, from: a, to: a, guard: "x - (2 - 0.5**n)", direction: rising, reset: {n: "n + 1"}%s}
initial: {mode: a, state: {x: 0}}
"""


def test_crossings_whose_gaps_halve_accumulate_at_their_closed_form_and_stop_as_zeno():
    # x = 1, 1.5, 1.75, ...: the gaps halve and the crossings accumulate at t = 2.  At that rate the gaps
    # still to come add up to the last one: the run stops once that is below zeno_window (1e-6 s)
    trace = simulate(load_model("halving.yaml", text=HALVING % ""), 5.0)
    assert trace.status == "zeno" and "each at most 0.5 times the one before" in trace.message
    assert 2.0 - 1e-6 < trace.final_t <= 2.0 and 2.0 - trace.final_t == pytest.approx(np.diff(
        [ev.t for ev in trace.events])[-1], rel=1e-6)
    # with a zeno_window too small for that, 50 of them within it never happens before the gaps reach the
    # resolution of t.  From n = 30 each reset leaves the guard closer to zero than guard_tol (9.3e-10 below
    # it): it is approaching, not on a root, and still fires (the run used to complete at t_end with n = 30)
    trace = simulate(load_model("halving.yaml", text=HALVING % ""), 5.0, zeno_window=1e-300)
    assert trace.status == "zeno" and "finer than the solver resolves" in trace.message
    assert 2.0 - 1e-12 < trace.final_t <= 2.0
    gaps = np.diff([ev.t for ev in trace.events])
    assert trace.events[0].t == pytest.approx(1.0) and np.allclose(gaps[:20], 0.5 ** np.arange(1, 21), rtol=1e-9)


@pytest.mark.parametrize("method", ["DOP853", "RK45", "Radau", "BDF", "LSODA"])
def test_under_every_method_the_ball_stops_as_zeno_and_never_falls_through(method):
    # BDF and LSODA resolve the state less finely than DOP853: near the accumulation point a bounce was
    # located where the ball still rose (v = +5.8e-7 m/s under BDF), the reset sent it down through the floor
    # and the run completed at t_end with h = -173 m.  The gaps shrink at least geometrically by then, and at
    # that rate the bounces to come add up to less than zeno_window: the run stops there as zeno
    g, h0, e = 9.81, 1.0, 0.8
    t_inf = math.sqrt(2 * h0 / g) * (1 + 2 * e / (1 - e))
    trace = simulate(EXAMPLES / "bouncing_ball.yaml", 10.0, method=method)
    assert trace.status == "zeno", trace.message
    assert np.min(trace.x[:, 0]) >= -1e-9 and trace.final_t <= t_inf + 1e-9
    # how near the closed form the stop is depends on how finely the method resolves the bounces
    assert t_inf - trace.final_t < (1e-6 if method in ("DOP853", "RK45", "Radau") else 2e-5)


def test_a_crossing_a_hair_after_a_clock_tick_is_not_lost():
    # the tick ends a segment 1e-14 before the crossing: the guard starts the next one within guard_tol of
    # zero, on its non-firing side, watched before and no root: it fires when it crosses
    trace = simulate(load_model("near.yaml", text=tick_and_crossing("x - 0.3 - 1e-14", 0.1)), 1.0)
    assert trace.status == "completed" and trace.final_discrete["n"] == 1
    (cross,) = [ev.t for ev in trace.events if ev.name == "cross"]
    (tick,) = [ev.t for ev in trace.events if ev.name == "tick" and abs(ev.t - 0.3) < 1e-6]
    assert 0 < cross - tick < 1e-13


def test_a_few_crossings_with_shrinking_gaps_are_not_zeno():
    trace = simulate(load_model("halving.yaml", text=HALVING % ", when: n < 6"), 5.0)
    assert trace.status == "completed" and trace.final_discrete["n"] == 6
    assert np.allclose([ev.t for ev in trace.events], 2 - 0.5 ** np.arange(6), rtol=1e-12)


def thermostat_switch_times(x0, a, heat, high, low, n):
    """Closed-form switching instants of the thermostat, starting 'on'."""
    times, t, x, on = [], 0.0, x0, True
    for _ in range(n):
        if on:  # x -> heat/a exponentially until x = high
            t += math.log((x - heat / a) / (high - heat / a)) / a
            x = high
        else:
            t += math.log(x / low) / a
            x = low
        on = not on
        times.append(t)
    return times


def test_first_twenty_thermostat_switches_match_closed_form():
    trace = simulate(EXAMPLES / "thermostat.yaml", 20.0)
    switches = [e for e in trace.events if e.name in ("switch_on", "switch_off")][:20]
    exact = thermostat_switch_times(20.0, 1.0, 30.0, 22.0, 18.0, 20)
    assert len(switches) == 20
    assert np.max(np.abs(np.array([e.t for e in switches]) - exact)) < 1e-8
    assert [e.name for e in switches[:2]] == ["switch_off", "switch_on"]


def test_thermostat_counter_ends_in_terminal_mode():
    trace = simulate(EXAMPLES / "thermostat.yaml", 1000.0)
    assert trace.status == "terminal" and trace.final_mode == "done"
    assert trace.final_discrete["count"] == 100
    assert trace.events[-1].name == "stop"


def test_thermostat_ticks_only_in_on_mode_at_exact_half_seconds():
    trace = simulate(EXAMPLES / "thermostat.yaml", 10.0)
    ticks = [e for e in trace.events if e.name == "tick"]
    assert ticks
    for e in ticks:
        k = round(e.t / 0.5)
        assert e.t == k * 0.5
        assert e.source == "on"


def test_sampled_controller_clock_exact_and_recurrence():
    model = load_model(EXAMPLES / "sampled_p_control.yaml")
    a, b, kp, r, T = 0.5, 2.0, 1.5, 1.0, 0.1
    trace = simulate(model, 2.0)
    samples = [e for e in trace.events if e.name == "sample"]
    assert [e.t for e in samples] == [k * T for k in range(21)]
    x = 0.0
    for event in samples:
        assert abs(event.state_before["x"] - x) < 1e-10
        u = kp * (r - x)
        assert abs(event.discrete_after["u"] - u) < 1e-12
        x = x * math.exp(-a * T) + b * u / a * (1 - math.exp(-a * T))


def test_simultaneous_guards_resolved_by_priority_and_recorded():
    trace = simulate(EXAMPLES / "priorities.yaml", 3.0)
    assert trace.status == "terminal"
    (event,) = trace.events
    assert event.name == "escalate" and abs(event.t - 1.0) < 1e-9
    assert event.skipped == ["alarm", "log"]


def test_equal_priority_goes_to_declaration_order():
    text = (EXAMPLES / "priorities.yaml").read_text().replace("priority: 2", "priority: 0")
    model = load_model("priorities.yaml", text=text)
    (event,) = simulate(model, 3.0).events
    assert event.name == "alarm" and event.skipped == ["log", "escalate"]
