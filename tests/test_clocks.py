"""hybrid.engine.clocks: the ticks offset + k*period of a clock transition, as floats."""

import numpy as np
import pytest

from hybrid import SimulationError, load_model
from hybrid.engine import clocks


def test_the_next_tick_is_the_first_float_tick_after_the_instant_and_is_a_tick():
    rng = np.random.default_rng(3)
    for _ in range(2000):
        offset, period = float(rng.uniform(-5, 5)), float(10 ** rng.uniform(-3, 1))
        t = float(rng.uniform(-10, 50))
        tick = clocks.next_tick(offset, period, t)
        k = round((tick - offset) / period)
        assert tick > t and k >= 0 and tick == offset + k * period
        assert clocks.is_tick(offset, period, tick)
        # no tick between t and it: the one before is at or before t, or before the offset
        assert k == 0 or offset + (k - 1) * period <= t
    # on a tick itself, the next is one period on; before the offset, the offset
    assert clocks.next_tick(0.0, 0.1, 0.30000000000000004) == 0.1 * 4
    assert clocks.next_tick(2.0, 0.5, -1.0) == 2.0 and not clocks.is_tick(2.0, 0.5, 1.5)


def test_a_period_the_floats_of_the_run_cannot_keep_apart_or_that_ticks_too_often_is_refused():
    model = load_model("c.yaml", text="states: [x]\nparams: {p: 0.1}\nmodes: {a: {flow: {x: '1'}}}\n"
                                      "transitions: [{name: tick, from: a, to: a, every: p}]\n"
                                      "initial: {mode: a, state: {x: 0}}\n")
    assert clocks.periods(model, {"p": 0.1}, 0.0, 10.0, 1000) == {"tick": 0.1}
    with pytest.raises(SimulationError, match="more than max_events=50"):
        clocks.periods(model, {"p": 0.1}, 0.0, 10.0, 50)
    with pytest.raises(SimulationError, match="where floats are"):
        clocks.periods(model, {"p": 1e-20}, 0.0, 1e6, 10 ** 9)
    assert clocks.periods(model, {"p": -1.0}, 0.0, 10.0, 10) == {"tick": -1.0}   # <= 0: disabled
