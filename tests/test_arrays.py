"""hybrid.arrays: a trace's state rates from the dense output and its expressions over arrays give what the
model gives point by point."""

import math

import numpy as np
import pytest

from hybrid import arrays, load_model, simulate

MODEL = """
states: [x]
params: {a: 1.0, high: 22.0, low: 18.0, heat: 30.0}
discrete: {count: 0}
signals:
  w: "clip((x - low) / (high - low), 0.0, 1.0)"
  pick: "min(w, 0.5, 0.75) if count > 2 else max(w, 0.25)"
  blend: "pick * exp(-a * t) + (1 - pick) * hypot(x, t)"
  flat: "2.5 if count > 3 else -1.0"
  by_state: "1.0 if x > 20 else (0.5 if not x > 19 < 30 and count >= 0 or t < 1 else 0.0)"
  cast: "float(x) * 2"
  fn: "helpers_models:counted_signal"
  made: "fn * 2"
modes:
  on:
    flow: {x: "-a*x + heat"}
  off:
    flow: {x: "-a*x"}
transitions:
  - {name: switch_off, from: on, to: off, guard: "x - high", direction: rising, reset: {count: "count + 1"}}
  - {name: switch_on, from: off, to: on, guard: "x - low", direction: falling}
  - {name: tick, from: on, to: on, every: 0.3}
initial: {mode: on, state: {x: 20.0}}
"""


@pytest.fixture(scope="module")
def trace():
    return simulate(load_model("arrays.yaml", text=MODEL, allow_modules=["helpers_models"]), 6.0, rtol=1e-10,
                    atol=1e-12)


def test_rates_are_the_flow_everywhere_including_next_to_events(trace):
    grid = np.linspace(0.0, trace.final_t, 2001)
    checked = 0
    for segment, _, t, x in arrays.blocks(trace, grid):
        rate = arrays.rates(segment, t)[:, 0]
        if segment.t1 == segment.t0:    # the run's last instant: no duration to difference over
            assert np.isnan(rate).all()
            continue
        flow = -x[:, 0] + (30.0 if segment.mode == "on" else 0.0)   # the flow's closed form at the state
        near_end = (t - segment.t0 < arrays.RATE_STEP) | (segment.t1 - t < arrays.RATE_STEP)
        assert np.allclose(rate, flow, rtol=0, atol=1e-6), segment.mode
        checked += int(near_end.sum())
    assert checked > 0   # the one-sided differences were exercised (grid points at segment ends)


def test_a_segment_too_short_to_difference_has_no_rate(trace):
    segment = trace.segments[0]
    short = type(segment)(segment.mode, np.array([0.0, 1e-6]), segment.x[:2], segment.discrete, segment.solution)
    assert np.isnan(arrays.rates(short, np.array([0.0]))).all()


@pytest.mark.parametrize("names", [["w", "pick", "blend"], ["flat"], ["by_state"]])
def test_expressions_over_arrays_equal_the_point_by_point_values(trace, names):
    grid = np.linspace(0.0, trace.final_t, 400)
    _, _, columns = trace.sample(names, grid)
    expected = {name: np.array(column, dtype=float) for name, column in zip(names, columns)}
    for segment, index, t, x in arrays.blocks(trace, grid):
        got = arrays.evaluate(trace, segment, names, t, x)
        for name in names:
            assert np.array_equal(got[name], expected[name][index]), name
    assert {seg.discrete["count"] for seg in trace.segments} >= {0, 3, 4}   # both branches of pick and flat


def test_what_needs_one_point_at_a_time_says_so(trace):
    segment, _, t, x = next(iter(arrays.blocks(trace, np.linspace(0.0, 1.0, 50))))
    with pytest.raises(arrays.NotVectorized, match="float"):
        arrays.evaluate(trace, segment, ["cast"], t, x)
    with pytest.raises(arrays.NotVectorized, match="model function"):
        arrays.evaluate(trace, segment, ["made"], t, x)


def test_a_given_array_takes_the_place_of_a_model_function_and_is_made_only_when_read(trace):
    segment, _, t, x = next(iter(arrays.blocks(trace, np.linspace(0.0, 1.0, 50))))
    calls = []

    def fn():
        calls.append(1)
        return x[:, 0] - 0.5    # what counted_signal computes

    arrays.evaluate(trace, segment, ["w"], t, x, {"fn": fn})
    assert calls == []
    got = arrays.evaluate(trace, segment, ["made"], t, x, {"fn": fn})["made"]
    assert calls == [1] and np.array_equal(got, 2 * (x[:, 0] - 0.5))


def test_min_and_max_over_arrays_choose_as_python_does_nan_included():
    pick_min, pick_max = arrays._ARRAY_GLOBALS["min"], arrays._ARRAY_GLOBALS["max"]
    a = np.array([1.0, math.nan, 2.0, 3.0])
    b = np.array([math.nan, 1.0, 2.0, -1.0])
    for i in range(len(a)):
        for pick, python in ((pick_min, min), (pick_max, max)):
            got, want = pick(a, b)[i], python(a[i], b[i])
            assert (math.isnan(got) and math.isnan(want)) or got == want
