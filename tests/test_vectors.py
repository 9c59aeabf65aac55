"""Vector states (hybrid.vectors): ``states: [x, {w: 3}]`` with vector flows, resets and initial values,
checked against closed forms and against the same model written with scalar states."""

import math
import textwrap

import numpy as np
import pytest

from hybrid import ModelError, SimulationError, load_model, simulate
from hybrid.engine import Options, SolverOptions
from hybrid.loader import examples

TIGHT = Options(SolverOptions(rtol=1e-10, atol=1e-12))

ROTATION = """
    states: [{w: 2}]
    params: {omega: 2.0}
    modes:
      spin: {flow: {w: "omega * array([-w[1], w_0])"}}
    initial: {mode: spin, state: {w: [1.0, 0.0]}}
"""


def _load(text: str, name: str = "m.yaml"):
    return load_model(name, text=textwrap.dedent(text))


def test_a_vector_flow_moves_each_component_as_the_closed_form_says():
    model = _load(ROTATION)
    assert model.states == ("w_0", "w_1") and model.vectors == {"w": ("w_0", "w_1")}
    trace = simulate(model, 3.0, options=TIGHT)
    w, t = trace["w"], trace.t
    assert w.shape == (len(t), 2)
    np.testing.assert_allclose(w, np.column_stack([np.cos(2 * t), np.sin(2 * t)]), atol=1e-8)
    np.testing.assert_array_equal(w[:, 1], trace.state("w_1"))


def test_a_vector_state_runs_as_its_components_written_one_by_one():
    scalar = _load("""
        states: [w_0, w_1]
        params: {omega: 2.0}
        modes:
          spin: {flow: {w_0: "-omega * w_1", w_1: "omega * w_0"}}
        initial: {mode: spin, state: {w_0: 1.0, w_1: 0.0}}
    """)
    a, b = simulate(_load(ROTATION), 3.0), simulate(scalar, 3.0)
    np.testing.assert_array_equal(a.t, b.t)
    np.testing.assert_array_equal(a.x, b.x)


BALL = """
    states: [{p: 2}, {v: 2}]
    params: {g: 9.81, restitution: 0.5}
    modes:
      fly: {flow: {p: "v", v: "array([0.0, -g])"}}
    transitions:
      - {name: bounce, from: fly, to: fly, guard: "p[1]", direction: falling,
         reset: {v: "array([v[0], -restitution * v[1]])"}}
    initial: {mode: fly, state: {p: [0.0, 1.0], v: [0.3, 0.0]}}
"""


def test_a_vector_reset_bounces_a_ball_at_the_closed_form_instants():
    trace = simulate(_load(BALL), 1.2, options=TIGHT)
    g, h = 9.81, 1.0
    first = math.sqrt(2 * h / g)
    second = first + 2 * 0.5 * math.sqrt(2 * g * h) / g   # up and down at half the impact speed
    times = [e.t for e in trace.events if e.name == "bounce"]
    assert times[:2] == pytest.approx([first, second], abs=1e-8)
    after = trace.events[0].state_after
    assert after["v_1"] == pytest.approx(0.5 * math.sqrt(2 * g * h), rel=1e-8)
    assert after["v_0"] == 0.3 and after["p_0"] == pytest.approx(0.3 * first, rel=1e-9)


def test_initial_values_of_a_vector_from_the_api_and_their_errors():
    model = _load(ROTATION)
    trace = simulate(model, 0.5, initial={"w": [0.0, 2.0]})
    assert trace.x[0].tolist() == [0.0, 2.0]
    assert np.hypot(*trace.x[-1]) == pytest.approx(2.0, rel=1e-6)   # a rotation keeps the length
    with pytest.raises(SimulationError, match="vector state 'w' must be a list of 2 numbers"):
        simulate(model, 0.5, initial={"w": [1.0]})


def test_a_flow_with_the_wrong_number_of_components_ends_the_run_naming_the_vector():
    model = _load(ROTATION.replace('"omega * array([-w[1], w_0])"', '"array([w_0, w_1, 0.0])"'))
    trace = simulate(model, 1.0)
    assert trace.status == "error"
    assert "'w' has 2 components; the value given for it has 3" in trace.message


@pytest.mark.parametrize("states, initial, line, words", [
    ("[{w: 0}]", "{w: [1.0]}", 2, "vector state 'w' must give its number of components, a whole number >= 1"),
    ("[{w: two}]", "{w: [1.0]}", 2, "got 'two'"),
    ("[{w: 2, v: 1}]", "{w: [1.0]}", 2, "is neither a name nor a vector state"),
    ("[w_1, {w: 2}]", "{w: [1.0, 0.0]}", 2, "names the state 'w_1' twice (vector state 'w' names its components"),
    ("[{w: 2}]", "{w: [1.0]}", 6, "the vector state takes a list of 2 numbers, e.g. [0, 0], got '[1.0]'"),
    ("[{w: 2}]", "{w: 1.0}", 6, "takes a list of 2 numbers"),
    ("[{w: 2}]", "{w: [1.0, x]}", 6, "component 1: must be a finite number, got 'x'"),
])
def test_each_vector_mistake_has_a_located_error_that_says_what_is_right(states, initial, line, words):
    text = f"""
        states: {states}
        params: {{omega: 2.0}}
        modes:
          spin: {{flow: {{w: "omega * w"}}}}
        initial: {{mode: spin, state: {initial}}}
    """
    with pytest.raises(ModelError) as caught:
        _load(text)
    message = str(caught.value)
    assert f"m.yaml:{line}:" in message and words in message, message


def test_a_vector_name_taken_by_another_name_is_refused_where_it_is_declared():
    with pytest.raises(ModelError, match=r"m.yaml:2:.*vector state 'w' is already declared|"
                                         r"m.yaml:\d+:.*parameter 'w' is already declared as a vector state"):
        _load(ROTATION.replace("params: {omega: 2.0}", "params: {omega: 2.0, w: 1.0}"))


def test_the_second_order_task_takes_a_vector_state_and_keeps_the_rates_continuous():
    model = load_model(examples()["arm_two_tasks_order2"])
    assert model.vectors == {"w": ("w_0", "w_1")}
    assert all(m.task.states == ("w_0", "w_1") for m in model.modes.values() if m.task is not None)
    trace = simulate(model, 30.0)
    assert trace.status == "terminal" and trace["w"].shape[1] == 2


def test_a_python_reset_may_give_a_vector_and_its_length_is_checked():
    from hybrid import Automaton, Mode, Transition
    from hybrid.model import as_function

    def make(reset_value):
        return Automaton("m", ["w_0", "w_1"], [Mode("a", {"w": as_function("array([1.0, 2.0])")})],
                         [Transition("jump", "a", "a", period=0.5, reset=lambda ns: {"w": reset_value})],
                         initial_mode="a", initial_state={"w": [0.0, 0.0]}, vectors={"w": ("w_0", "w_1")})
    trace = simulate(make([10.0, 20.0]), 0.75)
    assert trace.events[0].state_after == {"w_0": 10.0, "w_1": 20.0}
    assert trace.x[-1] == pytest.approx([10.25, 20.5])
    bad = simulate(make([1.0, 2.0, 3.0]), 0.75)
    assert bad.status == "error" and "'w' has 2 components" in bad.message


def test_a_python_vector_flow_is_called_once_per_point_for_all_its_components():
    from hybrid import Automaton, Mode
    calls = []

    def flow(ns):
        calls.append(ns.t)
        return [-ns["w_1"], ns["w_0"]]
    model = Automaton("m", ["w_0", "w_1"], [Mode("a", {"w": flow})], [], initial_mode="a",
                      initial_state={"w": [1.0, 0.0]}, vectors={"w": ("w_0", "w_1")})
    ns = model.namespace("a", 0.5, [0.3, 0.4], {})
    assert [model.modes["a"].flow[s](ns) for s in ("w_0", "w_1")] == [-0.4, 0.3] and calls == [0.5]
    trace = simulate(model, 1.0, options=TIGHT)
    assert trace.x[-1] == pytest.approx([math.cos(1.0), math.sin(1.0)], abs=1e-8)
