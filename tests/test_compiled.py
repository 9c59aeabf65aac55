"""Compiled programs (hybrid.compiled) give the values of the interpreted namespace, and the engine's stepper
(hybrid.engine.stepper) those of solve_ivp."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hybrid import Options, load_model, simulate
from hybrid.compiled import Program
from hybrid.engine.stepper import integrate

MODEL = """
states: [x, y]
params: {a: 1.5, b: -0.25, k: 3}
discrete: {n: 2, v: [0.5, -1.0, 2.0], on: true}
signals:
  s1: "a * x - b * y"
  s2: "s1 * s1 + sin(y)"
  ps: "helpers_models:counted_signal"
modes:
  m:
    outputs: {o1: "s2 - n * x", o2: "v[0] * s1 if on else v[2] * ps"}
    flow: {x: "o1", y: "o2"}
initial: {mode: m, state: {x: 0.3, y: -0.7}}
"""

#: expressions over the model's names: arithmetic, functions, branches, comparisons, subscripts, signals
EXPRESSIONS = [
    "a * x + b", "x ** 2 - y ** 3", "x ** k", "sin(x) * cos(y) - tan(a)", "exp(-a * x) + log(abs(y) + 1)",
    "hypot(x, y) - sqrt(a)", "arctan2(y, x) + atan(b)", "where(x > y, x, y)", "maximum(x, y) - minimum(a, b)",
    "clip(x, -0.1, 0.2)", "min(x, y, a)", "max(s1, s2)", "x if x > 0 else -x", "(x > 0) and (y < 0)",
    "x // 0.3 + x % 0.3", "s1 + s2 - o1", "o2 * 2", "v[1] * x + v[2]", "n * x - k", "float(n) + int(a)",
    "1.0 if on else 0.0", "ps * x", "norm(array([x, y]))", "dot(v, v) * x", "sign(y) * floor(a) + ceil(b)",
    "-(x - y) / (a + 2)", "e * x", "pi * y",
]


@pytest.fixture
def automaton():
    return load_model("t.yaml", text=MODEL, allow_modules=["helpers_models"])


def namespace_value(automaton, text, t, x):
    from hybrid.expressions import compile_expression
    ns = automaton.namespace("m", t, np.array(x), dict(automaton.discrete), automaton.params)
    return compile_expression(text)(ns), ns


@pytest.mark.parametrize("text", EXPRESSIONS)
def test_a_program_gives_the_value_of_the_interpreted_expression(automaton, text):
    from hybrid.expressions import compile_expression
    program = Program(automaton, automaton.modes["m"], [compile_expression(text)])
    rng = np.random.default_rng(len(text))
    for _ in range(25):
        t, x = float(rng.uniform(0, 5)), rng.uniform(-2, 2, size=2)
        expected, ns = namespace_value(automaton, text, t, x)
        (value,) = program(t, x.tolist(), automaton.params, dict(automaton.discrete), lambda: ns)
        assert np.array_equal(np.asarray(value, dtype=float), np.asarray(expected, dtype=float)), text


def test_a_flow_program_gives_the_interpreted_derivative(automaton):
    program = automaton.program(("flow", "m"), "m", None)
    from hybrid.engine.run import _Run
    run = _Run(automaton, 1.0, dict(automaton.params), Options(), t0=0.0, mode="m", x0=np.array([0.3, -0.7]),
               discrete=dict(automaton.discrete))
    for x in ([0.3, -0.7], [-1.2, 0.4], [2.0, 2.0]):
        y = np.array(x)
        compiled = run.flow(0.5, y)
        assert program is not None and np.array_equal(compiled, run.flow_interpreted(0.5, y))


def test_a_python_signal_read_only_on_a_branch_not_taken_is_not_computed(automaton):
    # o2 reads the Python signal ps only when 'on' is false: as in the namespace, it is not computed otherwise
    import helpers_models
    program = automaton.program(("flow", "m"), "m", None)
    helpers_models.COUNTS.clear()
    asked = []
    program(0.0, [0.3, -0.7], automaton.params, {**automaton.discrete, "on": True}, lambda: asked.append(1))
    assert not asked and not helpers_models.COUNTS
    ns = automaton.namespace("m", 0.0, np.array([0.3, -0.7]), {**automaton.discrete, "on": False})
    (_, o2) = program(0.0, [0.3, -0.7], automaton.params, {**automaton.discrete, "on": False}, lambda: ns)
    assert o2 == pytest.approx(2.0 * (0.3 - 0.5)) and sum(helpers_models.COUNTS.values()) == 1


def test_at_points_gives_the_values_point_by_point_and_refuses_what_is_not_elementwise(automaton):
    from hybrid.expressions import compile_expression
    elementwise = [compile_expression(text) for text in ("a * x - exp(y)", "s2 - hypot(x, y)", "x ** k")]
    program = Program(automaton, automaton.modes["m"], elementwise)
    assert program.vectorizable
    t = np.linspace(0.0, 1.0, 7)
    states = np.column_stack([np.sin(t), np.cos(3 * t)])
    rows = program.at_points(t, states, automaton.params, automaton.discrete)
    for ti, xi, row in zip(t, states, rows):
        assert row == list(program(float(ti), xi.tolist(), automaton.params, automaton.discrete, None))
    for text in ("x if x > 0 else y", "norm(array([x, y]))", "v[x > 0] * x", "ps * x", "min(x, y)"):
        assert not Program(automaton, automaton.modes["m"], [compile_expression(text)]).vectorizable, text
    # a part that reads parameters and discrete variables only is one number at every point, whatever it does
    constant = Program(automaton, automaton.modes["m"], [compile_expression("x * min(a, b) + (1.0 if on else k)")])
    assert constant.vectorizable
    rows = constant.at_points(t, states, automaton.params, automaton.discrete)
    for ti, xi, row in zip(t, states, rows):
        assert row == list(constant(float(ti), xi.tolist(), automaton.params, automaton.discrete, None))
    # a parameter that is a list would be broadcast against the points: evaluated one by one instead
    with_list = load_model("l.yaml", text="states: [x]\nparams: {w: [1.0, 2.0, 3.0]}\nmodes: {m: {flow: {x: '1'}}}\n"
                                          "initial: {mode: m}")
    listed = Program(with_list, with_list.modes["m"], [compile_expression("w * x")])
    assert listed.at_points(np.zeros(3), np.zeros((3, 1)), with_list.params, {}) is None


def test_a_program_runs_with_no_builtins_and_names_only_what_the_model_declares(automaton):
    program = automaton.program(("flow", "m"), "m", None)
    assert program.function.__globals__["__builtins__"] == {}
    assert "import" not in program.source and "__" not in program.source.replace("__builtins__", "")


def test_a_model_function_that_fails_in_a_program_is_reported_as_the_interpreted_way_reports_it():
    # 1/x at x = 0: Python floats raise where numpy gives inf; the engine evaluates again the interpreted way,
    # which says the derivative is not finite, naming the state
    m = load_model("z.yaml", text="states: [x]\nmodes: {m: {flow: {x: '1 / (x - 1)'}}}\n"
                                  "initial: {mode: m, state: {x: 1.0}}")
    with np.errstate(divide="ignore"):
        trace = simulate(m, 1.0)
    assert trace.status == "error" and "non-finite derivative of ['x']" in trace.message


# -- the stepper -------------------------------------------------------------------------------------------
def _oscillator(t, y):
    return [y[1], -4.0 * y[0] - 0.1 * y[1]]


def _crossing(t, y):
    return y[0] - 0.3


_crossing.terminal, _crossing.direction = True, -1


@pytest.mark.parametrize("method", ["RK45", "DOP853", "RK23", "LSODA", "BDF", "Radau"])
def test_integrate_gives_what_solve_ivp_gives(method):
    options = {"method": method, "rtol": 1e-8, "atol": 1e-10}
    ours = integrate(_oscillator, 0.0, np.array([1.0, 0.0]), 20.0, [_crossing], options)
    theirs = solve_ivp(_oscillator, (0.0, 20.0), [1.0, 0.0], events=[_crossing], dense_output=True, **options)
    assert ours.status == theirs.status == 1
    assert np.array_equal(ours.t, theirs.t) and np.array_equal(ours.y, theirs.y)
    index, t_root, y_root = ours.event
    assert index == 0 and t_root == theirs.t_events[0][0] and np.array_equal(y_root, theirs.y_events[0][0])
    grid = np.linspace(0.0, t_root, 50)
    assert np.array_equal(ours.sol(grid), theirs.sol(grid))


def test_a_steps_states_in_one_call_are_those_of_the_dense_output_point_by_point():
    ours = integrate(_oscillator, 0.0, np.array([1.0, 0.0]), 5.0, [], {"method": "DOP853", "rtol": 1e-9,
                                                                          "atol": 1e-12})
    assert ours.status == 0 and math.isclose(ours.t[-1], 5.0)
    for k in range(len(ours.t) - 1):
        points = np.linspace(ours.t[k], ours.t[k + 1], 12)
        states = ours.step_states(k, points)
        for p, row in zip(points[1:], states[1:]):   # inside and at the end of step k: its own interpolant
            assert np.array_equal(row, ours.sol(p))


def test_a_python_function_that_takes_points_is_called_without_a_namespace_and_shares_the_point():
    import helpers_models
    helpers_models.COUNTS.clear()
    m = load_model("p.yaml", text="""
states: [x]
params: {k: 2.0}
signals: {s: "helpers_models:point_signal"}
modes:
  a: {flow: {x: "k - s"}}
  b: {flow: {x: "0"}, terminal: true}
transitions:
  - {name: up, from: a, to: b, guard: "s - 1.5", direction: rising}
initial: {mode: a, state: {x: 0}}
""", allow_modules=["helpers_models"])
    made = []
    program = m.program(("flow", "a"), "a", None)
    from hybrid.points import Point
    point = Point(0.5, [0.25], m.params, m.discrete, {}, {"x": 0})
    (dx,) = program(0.5, [0.25], m.params, m.discrete, lambda: made.append(1), lambda: point)
    assert not made and dx == 2.0 - (0.25 + 0.5)
    # x' = 2 - (x + t) from 0: x = 3 - t - 3 exp(-t), so s = x + t = 3 - 3 exp(-t) reaches 1.5 at t = ln 2
    trace = simulate(m, 5.0, max_step=0.1, method="RK45", guard_samples=0)
    assert trace.events[0].name == "up" and abs(trace.events[0].t - math.log(2.0)) < 1e-9
    # the flow and the guard at the end of each step share one point: its value computed once there, but for
    # the instants the engine checks again the interpreted way, with a namespace (around the event)
    points, computed = len(helpers_models.COUNTS), sum(helpers_models.COUNTS.values())
    assert points > 100 and computed - points <= 2


def test_trace_sample_gives_what_evaluate_gives_for_names_and_functions(automaton):
    trace = simulate(automaton, 2.0, max_step=0.1)
    times = np.linspace(0.0, 2.0, 41)
    quantities = ["s1", "s2", "o1", "o2", "x", "a", "n", "t", lambda ns: ns["s1"] * ns["x"]]
    segments, states, columns = trace.sample(quantities, times)
    assert len(segments) == len(times) and states.shape == (len(times), 2)
    for quantity, column in zip(quantities, columns):
        assert np.allclose(np.asarray(column, dtype=float), trace.evaluate(quantity, times), rtol=1e-15, atol=0)
    with pytest.raises(KeyError):   # a name the model lacks: the interpreted way's error
        trace.sample(["nothing"], times[:2])


def test_a_python_function_with_an_array_form_is_evaluated_at_all_points_in_one_call():
    text = MODEL.replace('ps: "helpers_models:counted_signal"',
                         'ps: "helpers_models:counted_signal"\n  ar: "helpers_models:array_signal"\n'
                         '  pt: "helpers_models:point_signal"')
    automaton = load_model("t.yaml", text=text, allow_modules=["helpers_models"])
    from hybrid.expressions import compile_expression
    program = Program(automaton, automaton.modes["m"], [compile_expression("ar * a - x"), automaton.signals["ar"]])
    assert program.vectorizable
    t = np.linspace(0.0, 1.0, 9)
    states = np.column_stack([np.sin(t), np.cos(3 * t)])
    rows = program.at_points(t, states, automaton.params, automaton.discrete, {}, {"x": 0, "y": 1})
    for ti, xi, row in zip(t, states, rows):
        assert row == pytest.approx([(xi[0] + ti) * 1.5 - xi[0], xi[0] + ti], rel=1e-15)
    # a function of one point only (no array form): point by point
    assert not Program(automaton, automaton.modes["m"], [compile_expression("pt * a")]).vectorizable


def test_an_exact_program_gives_over_arrays_its_values_point_by_point_to_the_bit(automaton):
    # + - * / are rounded correctly in numpy's loops as in Python's floats: the checks inside the steps then take
    # the values over arrays as the event functions' own (hybrid.engine.crossings)
    from hybrid.expressions import compile_expression
    exact = ["a * x - b / y + s1", "-(x - y) / (a + 2) * k", "x * x * x - n * y", "s1 * s1 - 0.1 * (x + 3)"]
    program = Program(automaton, automaton.modes["m"], [compile_expression(text) for text in exact])
    assert program.exact
    rng = np.random.default_rng(3)
    t = rng.uniform(0, 5, 400)
    states = rng.uniform(-1, 1, (400, 2)) * 10.0 ** rng.integers(-8, 8, (400, 2))
    columns = program.columns_at(t, states, automaton.params, automaton.discrete)
    for k, (ti, xi) in enumerate(zip(t.tolist(), states)):
        point = program(ti, xi.tolist(), automaton.params, automaton.discrete, None)
        assert [column[k] for column in columns] == [float(v) for v in point]
    for text in ("sin(x) - a", "x ** 2 - a", "abs(x) - a", "ps * x", "x if x > 0 else y"):
        assert not Program(automaton, automaton.modes["m"], [compile_expression(text)]).exact, text


def test_a_run_whose_guards_are_exact_finds_the_crossings_inside_steps_it_finds_point_by_point(monkeypatch):
    # bumps of a guard that the solver's long steps (its flow is constant) step over: only the checks inside
    # the steps find them; taking the values over arrays as they are (exact arithmetic) must give the run that
    # evaluates them again point by point
    import hybrid.compiled
    text = """
states: [c]
discrete: {n: 0}
modes:
  m: {flow: {c: "1.0"}}
transitions:
  - {name: bump, from: m, to: m, guard: "(c - 0.1 - 0.3 * n) * (0.2 + 0.3 * n - c)", direction: rising,
     reset: {n: "n + 1"}}
initial: {mode: m, state: {c: 0.0}}
"""
    def events():
        trace = simulate(load_model("e.yaml", text=text), 3.0, method="RK45", max_step=0.5)
        return [(e.t, e.discrete_after["n"]) for e in trace.events]
    fast = events()
    monkeypatch.setattr(hybrid.compiled, "_EXACT_NODES", ())   # no program exact: every crossing looked at again
    assert fast == events() and len(fast) == 10
    assert all(abs(t - (0.1 + 0.3 * k)) < 1e-9 for k, (t, _) in enumerate(fast))


BRANCHES = """
states: [x, y]
params: {a: 1.5, b: -0.25}
discrete: {on: true, k: 2}
signals:
  s1: "a * x - b * y"
  s2: "s1 * s1 - y"
  s3: "s2 / (1 + s1 * s1) + s1"
  ps: "helpers_models:counted_signal"
modes:
  m:
    outputs: {o: "s3 if on else (s2 if x > 0 else s1 * ps)", w: "clip(s1, -1.0, 1.0) if k > 1 else 0.0"}
    flow: {x: "o * (1 - w) + w * s2 if x < y else s1", y: "o if on else -o"}
initial: {mode: m, state: {x: 0.3, y: -0.7}}
"""


def test_names_read_on_a_branch_give_the_same_values_written_out_where_read_as_kept_in_functions(monkeypatch):
    """A signal read on a branch only is written out where it is read and kept in a local variable once
    computed (``hybrid.compiled.MAX_INLINED_NODES``); past that size it stays a function of its own. Both give
    the interpreted values, to the bit, at random points with the branches taken either way."""
    import hybrid.compiled as compiled
    automaton = load_model("b.yaml", text=BRANCHES, allow_modules=["helpers_models"])
    mode = automaton.modes["m"]
    targets = [mode.flow["x"], mode.flow["y"]]
    inline = Program(automaton, mode, targets)
    monkeypatch.setattr(compiled, "MAX_INLINED_NODES", 10)
    kept = Program(automaton, mode, targets)
    assert "_L_" not in inline.source and ":=" in inline.source and "def _L_s2" in kept.source
    rng = np.random.default_rng(5)
    for k in range(60):
        x = rng.uniform(-2, 2, size=2)
        discrete = {"on": bool(k % 2), "k": int(k % 3)}
        ns = automaton.namespace("m", 0.0, x, discrete, automaton.params)
        expected = [fn(ns) for fn in targets]
        for program in (inline, kept):
            found = program(0.0, x.tolist(), automaton.params, discrete, lambda: ns)
            assert np.array_equal(np.asarray(found, dtype=float), np.asarray(expected, dtype=float))
