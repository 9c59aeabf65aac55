"""The run's settings as dataclasses (hybrid.engine.options) and the event history's stops
(hybrid.engine.zeno)."""

import dataclasses
import math

import pytest

from hybrid import EventOptions, Options, SimulationError, SolverOptions, load_model, simulate
from hybrid.engine.zeno import EventHistory
from test_examples import bounce_times

BALL = "hybrid/examples/bouncing_ball.yaml"


def test_options_give_the_run_the_keywords_give():
    model = load_model(BALL)
    by_keywords = simulate(model, 10.0, method="RK45", rtol=1e-9, atol=1e-11, guard_samples=4, max_events=7)
    options = Options(SolverOptions(method="RK45", rtol=1e-9, atol=1e-11), EventOptions(guard_samples=4,
                                                                                       max_events=7))
    by_options = simulate(model, 10.0, options=options)
    assert by_options.status == by_keywords.status == "max_events"
    assert [e.t for e in by_options.events] == [e.t for e in by_keywords.events]
    h0, g, e = model.initial_state["h"], model.params["g"], model.params["e"]
    assert [ev.t for ev in by_options.events] == pytest.approx(bounce_times(h0, g, e, 7), abs=1e-7)


@pytest.mark.parametrize("make, message", [
    (lambda: SolverOptions(rtol=0.0), "option rtol must be"),
    (lambda: SolverOptions(method="Euler"), "option method must be one of"),
    (lambda: SolverOptions(atol=0), "option atol must be > 0"),
    (lambda: EventOptions(guard_samples=-1), "guard_samples must be a whole number >= 0"),
    (lambda: EventOptions(max_chain=1.5), "max_chain must be a whole number >= 1"),
    (lambda: EventOptions(zeno_window=math.nan), "zeno_window must be a finite number >= 0"),
    (lambda: Options(dt_out=0.0), "dt_out must be a finite number > 0"),
    (lambda: Options(solver={"rtol": 1e-3}), "Options takes solver=SolverOptions"),
])
def test_settings_refuse_what_no_run_can_take_when_they_are_made(make, message):
    with pytest.raises(SimulationError, match=message):
        make()


def test_settings_are_frozen_and_the_keywords_say_where_a_bad_value_came_from():
    with pytest.raises(dataclasses.FrozenInstanceError):
        SolverOptions().rtol = 1.0
    model = load_model("m.yaml", text="states: [x]\noptions: {rtol: 1.0e-3}\nmodes: {m: {flow: {x: '1'}}}\n"
                                      "initial: {mode: m}")
    with pytest.raises(SimulationError, match="argument rtol must be"):
        simulate(model, 1.0, rtol=-1.0)
    with pytest.raises(SimulationError, match="argument max_step=1e-300 s over a run of t_end - t0 = 1 s"):
        simulate(model, 1.0, max_step=1e-300)
    with pytest.raises(SimulationError, match="option max_step=1e-300 s over a run of t_end - t0 = 1 s"):
        simulate(model, 1.0, options=Options(SolverOptions(max_step=1e-300)))
    with pytest.raises(SimulationError, match="options must be a hybrid.engine.Options"):
        simulate(model, 1.0, options={"rtol": 1e-6})


def test_the_event_history_stops_a_chain_an_accumulation_and_too_many_events():
    chain = EventHistory(max_events=100, zeno_events=50, zeno_window=1e-6, max_chain=3)
    stops = [chain.fired(1.0, "loop", "a", "a") for _ in range(4)]
    assert stops[:3] == [None, None, None] and stops[3][0] == "chain" and "loop (a -> a)" in stops[3][1]
    # gaps halving: 1, 0.5, 0.25, ... accumulate at t = 2; five shrinking gaps of which the next add up to
    # less than 1e-6 s stop the run as Zeno (the slowest ratio 0.5: ahead = last gap)
    ball = EventHistory(max_events=100, zeno_events=50, zeno_window=1.0, max_chain=3)
    t, gap, stop = 0.0, 1.0, None
    while stop is None:
        stop = ball.fired(t, "bounce", "fall", "fall")
        t, gap = t + gap, gap / 2
    assert stop[0] == "zeno" and 2.0 - t < 1e-5
    many = EventHistory(max_events=5, zeno_events=50, zeno_window=1e-6, max_chain=3)
    assert [many.fired(float(k), "tick", "a", "a") for k in range(5)][-1] == ("max_events",
                                                                              "reached max_events=5 at t=4.0")
