"""Reading YAML models: the canonical form, located errors, and safety."""

import math
import re
import textwrap
import warnings

import numpy as np
import pytest

from hybrid import ModelError, ModelWarning, SimulationError, load_model, simulate
from hybrid.yamlsource import load_yaml
from conftest import EXAMPLES, MODELS

GUIDE_FORM = textwrap.dedent("""\
    name: thermostat
    states: [x]                      # continuous states, in order
    params: {a: 1.0, high: 22.0, low: 18.0, heat: 30.0}
    discrete: {count: 0}             # discrete variables and their initial values
    signals: {too_hot: "x - high"}   # derived quantities, usable by name
    modes:
      on:
        flow: {x: "-a*x + heat"}     # one expression per state
      off:
        flow: {x: "-a*x"}
      done:
        flow: {x: "0"}
        terminal: true               # the run ends on entering it
    transitions:
      - name: switch_off
        from: on
        to: off
        guard: too_hot               # fires when it crosses zero ...
        direction: rising            # ... this way: rising | falling | either
        reset: {count: "count + 1"}  # new values of states / discrete variables
        priority: 0                  # higher wins among simultaneous triggers
      - name: switch_on
        from: off
        to: on
        guard: "x - low"
        direction: falling
        when: "count < 100"          # enabling condition
      - name: tick
        from: on
        to: on
        every: 0.5                   # a time event: fires at t = 0.5, 1.0, ...
    initial:
      mode: on
      state: {x: 20.0}
    """)


def errors_of(text, name="bad.yaml"):
    with pytest.raises(ModelError) as info:
        load_model(name, text=text)
    return info.value.lines


def test_guide_canonical_form_loads_and_runs():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelWarning)  # 'done' is unreachable in this form
        model = load_model("guide.yaml", text=GUIDE_FORM)
    assert set(model.modes) == {"on", "off", "done"} and model.initial_mode == "on"
    trace = simulate(model, 2.0)
    assert trace.status == "completed"
    assert trace.events[0].name == "switch_off"
    assert [e.t for e in trace.events if e.name == "tick"] == [0.5, 1.5] or all(
        e.source == "on" for e in trace.events if e.name == "tick")


def test_unreachable_mode_is_a_warning_with_location():
    with pytest.warns(ModelWarning, match=r"guide.yaml:11:3: mode 'done' is unreachable"):
        load_model("guide.yaml", text=GUIDE_FORM)


def test_typo_in_field_name_gives_file_line_col_and_suggestion():
    lines = errors_of(GUIDE_FORM.replace("    guard: too_hot", "    gaurd: too_hot"))
    assert any(line.startswith("bad.yaml:18:5: unknown field 'gaurd'") and "did you mean 'guard'" in line
               for line in lines), lines


def test_undefined_name_in_expression_points_at_the_value():
    lines = errors_of(GUIDE_FORM.replace('"-a*x + heat"', '"-a*x + haet"'))
    assert lines == ["bad.yaml:8:15: mode 'on': flow of x reads undefined name 'haet'"]


def test_unknown_mode_in_transition():
    lines = errors_of(GUIDE_FORM.replace("to: off", "to: of"))
    assert any("'to: of' is not a mode" in line and line.startswith("bad.yaml:17:9:") for line in lines), lines


def test_every_problem_of_a_file_is_reported_at_once_syntax_and_references_together():
    """An expression that does not parse, a field of the wrong kind, a transition to no mode and a reset of
    no state: one `hybrid check` lists all four, in file order (the references were only checked once the
    file had parsed, so fixing the first two revealed the others)."""
    text = (GUIDE_FORM.replace('"-a*x + heat"', '"-a*x +"').replace("direction: rising", "direction: up")
            .replace("to: off", "to: of").replace('reset: {count: "count + 1"}', 'reset: {cnt: "count + 1"}'))
    lines = errors_of(text)
    assert len(lines) == 4, lines
    assert lines[0].startswith("bad.yaml:8:15:") and "invalid expression '-a*x +': invalid syntax at its end" in lines[0]
    assert lines[1].startswith("bad.yaml:17:9:") and "'to: of' is not a mode" in lines[1]
    assert lines[2].startswith("bad.yaml:19:16:") and "direction must be rising, falling or either" in lines[2]
    assert lines[3].startswith("bad.yaml:20:18:") and "reset of 'cnt', which is neither" in lines[3]


def test_an_expression_that_does_not_parse_adds_no_cascade_of_its_own():
    """A guard that does not compile is reported once: not also as a transition with no guard, nor as
    reading nothing defined."""
    lines = errors_of(GUIDE_FORM.replace("guard: too_hot ", 'guard: "x -* high"'))
    assert len(lines) == 1 and "guard: invalid expression 'x -* high': invalid syntax at column 4" in lines[0], lines
    # a transition without 'from': missing, and not also "'from: None' is not a mode"
    lines = errors_of(GUIDE_FORM.replace("    from: on\n    to: off", "    to: off", 1))
    assert len(lines) == 1 and "missing field 'from'" in lines[0], lines


def test_transition_without_guard_or_when_is_an_error():
    text = GUIDE_FORM.replace('    guard: "x - low"\n', "").replace('    when: "count < 100"          # enabling condition\n', "")
    lines = errors_of(text)
    assert any("has neither 'guard', 'when' nor 'every'" in line for line in lines), lines


def test_missing_initial_mode():
    lines = errors_of(GUIDE_FORM.replace("  mode: on\n", "  mode: standby\n"))
    assert any("initial mode 'standby' is not a mode" in line and line.startswith("bad.yaml:33:9:") for line in lines)


@pytest.mark.parametrize("expression, reason", [
    ("__import__('os').system('true')", "not allowed"),
    ("x.__class__", "Attribute is not allowed"),
    ("open('/etc/passwd')", "call to 'open' is not allowed"),
    ("[y for y in (1, 2)]", "ListComp is not allowed"),
    ("lambda: 1", "Lambda is not allowed"),
    ("'text'", "only numeric constants"),
    ("[x] * 1000000000", "write array([...]) for a vector"),
    ("(x, x) + (x,)", "write array([...]) for a vector"),
])
def test_unsafe_expressions_are_refused(expression, reason):
    lines = errors_of(GUIDE_FORM.replace('"x - high"', repr(expression).replace("'", '"') if "'" not in expression
                                         else '"' + expression + '"'))
    assert any(reason in line and line.startswith("bad.yaml:5:") for line in lines), lines


def test_integer_power_too_large_to_hold_ends_the_run_with_an_error_at_once():
    # 9**9**9**9 as Python integers would take hours and all the memory; past
    # MAX_INT_POWER_BITS it is a float power, which overflows at once.
    from hybrid.expressions import MAX_INT_POWER_BITS, compile_expression
    model = load_model("p.yaml", text=GUIDE_FORM.replace('"-a*x + heat"', '"9**9**9**9"'))
    trace = simulate(model, t_end=1.0)
    assert trace.status == "error" and "too large for a float" in trace.message
    # below the bound the power stays exact, and floats and negatives are untouched
    assert compile_expression("3**40")({}) == 3 ** 40 and type(compile_expression("3**40")({})) is int
    assert compile_expression("2**-1")({}) == 0.5
    assert compile_expression("x**0.5")({"x": 2.25}) == 1.5
    exact = MAX_INT_POWER_BITS // 2           # 2 has bit_length 2
    assert compile_expression(f"2**{exact}")({}) == 2 ** exact
    with pytest.raises(OverflowError, match="too large for a float"):
        compile_expression(f"2**{exact + 1}")({})


def test_an_integer_discrete_variable_squared_at_every_event_stops_at_64_bits_with_an_error():
    # 3, 9, 81, ... : 3**(2**n) has 2**n * log2(3) bits, past 63 at the 6th squaring (t = 0.06)
    model = load_model("g.yaml", text=textwrap.dedent("""\
        states: [x]
        discrete: {c: 3, n: 0}
        modes: {a: {flow: {x: "1"}}}
        transitions:
          - {name: sq, from: a, to: a, every: 0.01, reset: {c: "c*c", n: "n + 1"}}
        initial: {mode: a, state: {x: 0}}
        """))
    trace = simulate(model, t_end=1.0)
    assert trace.status == "error" and "integer variable 'c' left the 64-bit range" in trace.message
    assert [e.discrete_after["c"] for e in trace.events if e.name == "sq"] == [3 ** 2 ** k for k in range(1, 6)]
    assert trace.final_t == pytest.approx(0.06)


@pytest.mark.parametrize("flow, guard, error", [
    ("2**2000", "x - 2", "flow of 'x': OverflowError"),             # an exact integer no float can hold
    ("array([1, 2])", "x - 2", "flow of 'x': TypeError"),             # a vector for a scalar state
    ("1", "array([x, x])", "guard: TypeError"),                        # a vector for a zero-crossing function
])
def test_a_value_that_is_not_a_number_ends_the_run_with_an_error_status_not_a_traceback(flow, guard, error):
    model = load_model("n.yaml", text=textwrap.dedent(f"""\
        states: [x]
        modes: {{a: {{flow: {{x: "{flow}"}}}}, b: {{flow: {{x: "0"}}}}}}
        transitions: [{{name: up, from: a, to: b, guard: "{guard}", direction: rising}}]
        initial: {{mode: a, state: {{x: 1}}}}
        """))
    trace = simulate(model, t_end=1.0)
    assert trace.status == "error" and error in trace.message, trace.message


def test_anchors_aliases_and_merge_keys_share_a_reset():
    text = textwrap.dedent("""\
        states: [x]
        discrete: {n: 0, hits: 0}
        modes: {a: {flow: {x: "1"}}}
        transitions:
          - {name: one, from: a, to: a, guard: "x - 1", direction: rising, reset: &count {n: "n + 1", x: "0"}}
          - {name: two, from: a, to: a, guard: "x - 0.5", direction: rising, reset: *count}
          - {name: three, from: a, to: a, guard: "x - 0.25", direction: rising, reset: {<<: *count, hits: "hits + 1"}}
        initial: {mode: a, state: {x: 0}}
        """)
    model = load_model("a.yaml", text=text)
    resets = {t.name: {k: v.source for k, v in t.reset.items()} for t in model.transitions}
    assert resets["one"] == resets["two"] == {"n": "n + 1", "x": "0"}
    assert resets["three"] == {"n": "n + 1", "x": "0", "hits": "hits + 1"}
    # x climbs 0 -> 0.25 (three: back to 0), over and over: only 'three' ever fires, 4 times a second
    trace = simulate(model, t_end=1.1)
    assert {e.name for e in trace.events} == {"three"} and trace.final_discrete["hits"] == 4
    # an error inside the anchored mapping is reported where it is written
    lines = errors_of(text.replace('n: "n + 1"', 'n: "n + nope"'))
    assert any(line.startswith("bad.yaml:5:") and "'nope'" in line for line in lines), lines


def test_python_tags_are_refused_and_nothing_runs(tmp_path):
    marker = tmp_path / "pwned"
    text = f"states: !!python/object/apply:os.system ['touch {marker}']\nmodes: {{}}\n"
    lines = errors_of(text)
    assert lines[0].startswith("bad.yaml:1:9:") and "!!python" in lines[0]
    assert not marker.exists()


def test_a_file_whose_aliases_stand_for_a_billion_values_is_refused_at_once():
    """Nine lines of aliases of aliases ('billion laughs') stand for 1.1e9 values: 'name: *a8' hung hybrid
    check (str() of the name); any field so large is refused, at its place, in time linear in the file."""
    lines = ['a0: &a0 ["x", "x", "x", "x", "x", "x", "x", "x", "x", "x"]']
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, 9)]
    text = ("states: [x]\ndescription: {" + ", ".join(lines) + "}\nname: *a8\n"
            "modes: {a: {flow: {x: '1'}}}\ninitial: {mode: a, state: {x: 0}}\n")
    (line,) = errors_of(text)
    costs = [1 + 10 * 2]   # a0: the list and ten texts of one character (a value and its character each)
    for _ in range(8):
        costs.append(1 + 10 * costs[-1])   # a_i: the list and ten copies of a_(i-1)
    size = 1 + sum(costs)   # the mapping
    assert line.startswith(f"bad.yaml:2:14: field 'description' stands, through YAML aliases, for {size:,} "
                           f"values and characters, more than MAX_EXPANDED_VALUES = 2,000,000")
    # the count is the one of the values written out: an independent count on a small case
    from hybrid.yamlsource import expanded_size
    assert expanded_size([[1, 2], [1, 2]]) == 7
    assert expanded_size(["abc", ["abc"]]) == 1 + 4 + (1 + 4)   # a text costs its length at each use
    shared = [1, 2]
    assert expanded_size({"a": shared, "b": [shared, shared]}) == 1 + 3 + (1 + 3 + 3)
    # the models' own anchors are far below the limit
    for path in sorted(MODELS.glob("*.yaml")):
        assert expanded_size(load_yaml(path)) < 10_000


def test_nesting_deeper_than_python_reads_is_an_error_not_a_traceback():
    """A description of 2000 nested lists, or an expression of 1000 unary minuses, raised RecursionError out
    of hybrid check; a 100 000-character expression quoted itself whole in its error."""
    nested = "[" * 2000 + "]" * 2000
    assert errors_of(f"states: [x]\ndescription: {nested}\nmodes: {{a: {{flow: {{x: '1'}}}}}}\n"
                     f"initial: {{mode: a, state: {{x: 0}}}}\n") == [
        "bad.yaml: the file nests lists or mappings too deeply to be read (a model needs a few levels)"]
    for text, message in (("-" * 1000 + "x", "nests too deeply for Python to read; split it into signals"),
                          ("(" * 5_000 + "x" + ")" * 5_000, "too many nested parentheses"),
                          ("(" * 100_000 + "x" + ")" * 100_000, "more than MAX_EXPRESSION_CHARS = 20,000")):
        (line,) = errors_of(f"states: [x]\nmodes: {{a: {{flow: {{x: '{text}'}}}}}}\n"
                            f"initial: {{mode: a, state: {{x: 0}}}}\n")
        assert line.startswith("bad.yaml:2:23: mode 'a' flow of 'x': ") and message in line
        assert len(line) < 400 and f"({len(text):,} characters)" in line
    assert load_yaml("ok.yaml", text="a: " + "-" * 150 + "x\n")["a"].count("-") == 150


def test_a_file_that_is_not_utf8_is_an_error_at_its_first_bad_byte(tmp_path):
    """A Latin-1 description raised UnicodeDecodeError out of hybrid check (and vnav run for a scenario)."""
    path = tmp_path / "latin.yaml"
    path.write_bytes(b'states: [x]\ndescription: "caf\xe9"\nmodes: {a: {flow: {x: "1"}}}\n'
                     b'initial: {mode: a, state: {x: 0}}\n')
    with pytest.raises(ModelError) as info:
        load_model(path)
    assert info.value.lines == [f"{path}:2:18: the file is not UTF-8 text (byte 0xe9 here); save it as UTF-8"]
    path.write_bytes("states: [x]\ndescription: \"café\"\nmodes: {a: {flow: {x: '1'}}}\n"
                     "initial: {mode: a, state: {x: 0}}\n".encode("utf-8"))
    assert load_yaml(path)["description"] == "café" and load_model(path).name == "latin"


def test_numbers_in_exponent_form_are_numbers_as_in_yaml_1_2():
    """YAML 1.1 wants a dot and a signed exponent (1.0e-3): 'rtol: 1e-9' and 'k: 1e-3' were read as text and
    refused ("must be a number, got '1e-9'")."""
    model = load_model("sci.yaml", text="states: [x]\nparams: {k: 1e-3, j: 2E5, n: -1e+2}\noptions: {rtol: 1e-9}\n"
                                        "modes: {a: {flow: {x: 'k'}}}\ninitial: {mode: a, state: {x: 0}}\n")
    assert model.params == {"k": 0.001, "j": 200000.0, "n": -100.0} and model.options["rtol"] == 1e-9
    assert simulate(model, 2.0).final_state["x"] == pytest.approx(0.002)
    values = load_yaml("v.yaml", text="v: [1.5, .5, 1., 1.0e-3, 1, 0x1F, .inf, abc, 1e, e5, '1e3', 1.2.3]\n")["v"]
    assert values[:7] == [1.5, 0.5, 1.0, 0.001, 1, 31, math.inf] and values[7:] == ["abc", "1e", "e5", "1e3", "1.2.3"]


def test_untrusted_module_reference_is_refused():
    lines = errors_of(GUIDE_FORM.replace('"-a*x"', '"os:system"'))
    assert any("module 'os' is not trusted" in line for line in lines), lines


def test_yaml_syntax_error_is_located():
    lines = errors_of("states: [x\nmodes: {}\n")
    assert lines[0].startswith("bad.yaml:2:")


def test_duplicate_key_is_an_error():
    lines = errors_of("states: [x]\nstates: [y]\nmodes: {a: {}}\ninitial: {mode: a}\n")
    assert lines == ["bad.yaml:2:1: duplicate key 'states' (first at line 1)"]


def test_vector_discrete_and_reset_type_checks():
    model = load_model("v.yaml", text=textwrap.dedent("""\
        states: [x]
        discrete: {kappa: [0, 0, 0], t_s: 0.0, flag: false}
        modes: {a: {flow: {x: "1"}}}
        transitions:
          - {name: go, from: a, to: a, guard: "x - 1", direction: rising,
             reset: {kappa: "[x, 2*x, 3*x]", t_s: "t", flag: "True"}}
        initial: {mode: a}
        """))
    trace = simulate(model, 2.0)
    final = trace.final_discrete
    assert final["flag"] is True and abs(final["t_s"] - 1.0) < 1e-9
    assert list(final["kappa"]) == pytest.approx([1, 2, 3], abs=1e-9)


def test_a_discrete_variable_takes_only_values_of_its_kind_on_reset():
    """A bool took any number (0.5 became True), a float nan (sqrt(-1): no guard can compare it), a float or
    an int a list (scipy's 'float() argument must be ...'): each is an error naming the variable."""
    text = textwrap.dedent("""\
        states: [x]
        discrete: {n: %s}
        modes: {a: {flow: {x: "1"}}}
        transitions: [{name: go, from: a, to: a, guard: "x - 0.5", direction: rising, reset: {n: "%s"}}]
        initial: {mode: a, state: {x: 0}}
        """)
    for init, value, final in (("false", "1", True), ("false", "x > 0", True), ("true", "0", False),
                               ("0.0", "inf", math.inf), ("0", "2.0", 2), ("[0, 0]", "[1, inf]", [1, math.inf])):
        trace = simulate(load_model("ok.yaml", text=text % (init, value)), 1.0)
        assert trace.status == "completed" and np.all(trace.final_discrete["n"] == final)
    for init, value, message in (("false", "0.5", "boolean variable 'n' takes true, false, 0 or 1, got 0.5"),
                                 ("false", "2", "boolean variable 'n' takes true, false, 0 or 1, got 2"),
                                 ("0.0", "sqrt(-1)", "variable 'n' cannot take nan"),
                                 ("[0, 0]", "[1, sqrt(-1)]", "vector 'n' cannot take nan (element 1)"),
                                 ("0", "[1]", "variable 'n' holds one number, got a list of 1"),
                                 ("0.0", "[1, 2]", "variable 'n' holds one number, got a list of 2")):
        with np.errstate(invalid="ignore"):
            trace = simulate(load_model("bad.yaml", text=text % (init, value)), 1.0)
        assert trace.status == "error" and "transition 'go' reset of 'n'" in trace.message
        assert message in trace.message and abs(trace.final_t - 0.5) < 1e-12


def test_parameters_and_discrete_variables_are_never_nan():
    """The reference says numbers are never .nan, but parameters and discrete variables took it at load
    and through simulate (the run then failed in a flow, or a guard reading it never fired)."""
    assert errors_of("states: [x]\nparams: {p: .nan, q: [1, .nan], r: .inf}\ndiscrete: {n: .nan}\n"
                     "modes: {a: {flow: {x: '1'}}}\ninitial: {mode: a, state: {x: 0}}\n") == [
        "bad.yaml:2:13: parameter 'p' cannot be .nan (no comparison holds for it); .inf is allowed",
        "bad.yaml:2:22: parameter 'q' cannot be .nan (no comparison holds for it); .inf is allowed",
        "bad.yaml:3:15: discrete variable 'n' cannot be .nan (no comparison holds for it); .inf is allowed"]
    model = load_model("ok.yaml", text="states: [x]\nparams: {p: 1, q: [1, 2]}\ndiscrete: {n: 0.0}\n"
                                       "modes: {a: {flow: {x: 'p + q[1]'}}}\ninitial: {mode: a, state: {x: 0}}\n")
    for kwargs, message in ((dict(params={"p": math.nan}), "parameter 'p' cannot be nan"),
                            (dict(params={"q": [1, math.nan]}), "parameter 'q' cannot hold nan"),
                            (dict(params={"q": [1, 2, 3]}), "parameter 'q' is a list of 2 numbers, got 3"),
                            (dict(initial={"n": math.nan}), "discrete variable 'n': variable 'n' cannot take nan")):
        with pytest.raises(SimulationError, match=re.escape(message)):
            simulate(model, 1.0, **kwargs)
    assert simulate(model, 1.0, params={"p": math.inf}).status == "error"   # inf is a value: x' = inf is not


def test_a_guard_or_an_invariant_written_as_a_condition_is_an_error_at_its_place():
    """'x > 1' as a guard is 1 or 0: it jumps onto zero and never through it, so a rising one never fired
    (the run completed in mode a, silently); 'x < 2' as an invariant is 1 or 0, both >= 0: never violated."""
    head = "states: [x]\nmodes:\n  a: {flow: {x: '1'}%s}\n  b: {}\n"
    tail = "initial: {mode: a, state: {x: 0}}\n"
    for guard in ("x > 1", "x > 1 and x < 3", "not x", "True", "bool(x)", "x > 1 if x > 0 else x < -1"):
        lines = errors_of(head % "" + f"transitions: [{{from: a, to: b, guard: '{guard}', direction: rising}}]\n"
                          + tail)
        assert len(lines) == 1 and lines[0].startswith(f"bad.yaml:5:39: transition 'a->b#1': guard {guard!r} "
                                                       f"is a condition")
        assert "a condition belongs in 'when'" in lines[0]
    assert errors_of(head % ", invariant: 'x < 2'" + tail) == [
        "bad.yaml:3:34: mode 'a': invariant 'x < 2' is a condition (true or false, 1 or 0: both hold); an "
        "invariant is a quantity that must stay >= 0, e.g. '2 - x' for x <= 2"]
    # quantities that use conditions inside are guards
    for guard in ("x - 1 if x > 0 else x + 1", "where(x > 1, 1.0, -1.0) * (x - 1)", "(x > 1) - 0.5"):
        model = load_model("ok.yaml", text=head % "" + f"transitions: [{{from: a, to: b, guard: '{guard}', "
                                                         f"direction: rising}}]\n" + tail)
        assert simulate(model, 2.0).final_mode == "b"


def test_when_may_read_signals_of_parameters_and_discrete_variables_but_not_of_the_state():
    """'when' is checked at events only, so it may not read what changes between them (a state, t, a signal
    of those); a signal of parameters alone was refused like a state."""
    text = textwrap.dedent("""\
        states: [x]
        params: {k: 2}
        discrete: {n: 1}
        signals: {s: "k * n", s2: "s + 1", u: "x + s", w: "t * k"}
        modes: {a: {flow: {x: "1"}}, b: {}}
        transitions: [{from: a, to: b, when: "%s"}]
        initial: {mode: a, state: {x: 0}}
        """)
    model = load_model("ok.yaml", text=text % "s2 > 2.5")
    assert model.steady_signals() == {"s", "s2"}
    assert simulate(model, 1.0).final_mode == "b" and simulate(model, 1.0, params={"k": 1}).final_mode == "a"
    for bad in ("u", "w"):
        assert errors_of(text % f"{bad} > 0") == [
            f"bad.yaml:6:38: transition 'a->b#1': 'when' may read only discrete variables, parameters and signals "
            f"of those alone, not {bad!r} (it is checked at events only, so it must not change between them)"]


def test_a_clock_period_named_by_a_parameter_must_name_a_number():
    """'every: T' with T true ticked every second (True is 1); with T a list the run failed in float()."""
    for value in ("true", "[1, 2]"):
        assert errors_of(f"states: [x]\nparams: {{T: {value}}}\nmodes: {{a: {{flow: {{x: '1'}}}}}}\n"
                         f"transitions: [{{from: a, to: a, every: T}}]\ninitial: {{mode: a, state: {{x: 0}}}}\n") == [
            f"bad.yaml:4:39: transition 'a->a#1': 'every: T' names a parameter that is not a number "
            f"({'True' if value == 'true' else value}); a period is a number of seconds"]


def test_missing_initial_state_warning_points_at_initial():
    with pytest.warns(ModelWarning, match=r"m.yaml:3:10: no initial value for states \['x'\]"):
        load_model("m.yaml", text="states: [x]\nmodes: {a: {flow: {x: '1'}}}\ninitial: {mode: a}\n")


def test_guard_samples_in_options_is_a_whole_number_and_reaches_the_engine():
    fast = textwrap.dedent("""\
        states: [x]
        modes: {a: {flow: {x: "1"}}, b: {flow: {x: "0"}, terminal: true}}
        transitions: [{name: g, from: a, to: b, guard: "sin(29.3*x + 3.8) - 0.5", direction: rising}]
        initial: {mode: a, state: {x: 0}}
        options: {guard_samples: %s}
        """)
    assert errors_of(fast % "-2") == ["bad.yaml:5:26: option 'guard_samples' must be a whole number >= 0, got -2"]
    assert errors_of(fast % "2.5") == ["bad.yaml:5:26: option 'guard_samples' must be a whole number >= 0, got 2.5"]
    # the first rising crossing, (2 pi + asin 0.5 - 3.8) / 29.3, is inside a solver step: the model's 0 checks
    # the step ends only and passes over it; the argument of simulate overrides the model's option
    exact = (2 * math.pi + math.asin(0.5) - 3.8) / 29.3
    model = load_model("fast.yaml", text=fast % "0")
    assert not simulate(model, 10.0).events or abs(simulate(model, 10.0).events[0].t - exact) > 1e-3
    assert abs(simulate(model, 10.0, guard_samples=10).events[0].t - exact) < 1e-9


def test_numbers_of_a_model_that_are_nan_or_infinite_are_errors_at_their_place():
    """YAML writes .nan and .inf as numbers: an initial state that is not finite reached solve_ivp, whose
    ValueError came out as a traceback; an 'every' or 'offset' that is not finite, or a nan solver option,
    would break the clock or the solver.  Each is an error at its line and column (max_step may be .inf)."""
    head = "states: [h]\nmodes:\n  a: {flow: {h: \"1\"}}\n"
    assert errors_of(head + "initial: {mode: a, state: {h: .nan}}\n") == [
        "bad.yaml:4:31: initial state 'h' must be a finite number, got nan"]
    assert errors_of(head + "initial: {mode: a, state: {h: -.inf}}\n") == [
        "bad.yaml:4:31: initial state 'h' must be a finite number, got -inf"]
    start = "initial: {mode: a, state: {h: 1}}\n"
    assert errors_of(head + start + "options: {max_step: .inf, rtol: .nan}\n") == [
        "bad.yaml:5:33: option 'rtol' must be a number, got nan"]
    assert errors_of(head + start + "options: {guard_samples: .inf}\n") == [
        "bad.yaml:5:26: option 'guard_samples' must be a whole number >= 0, got inf"]
    assert "bad.yaml:6:49: transition 't': 'offset' must be a finite number, got nan" in errors_of(
        head + start + "transitions:\n  - {name: t, from: a, to: a, every: 1, offset: .nan}\n")
    assert "bad.yaml:6:38: transition 't': 'every' (seconds or a parameter name) must be a finite number, got inf" \
        in errors_of(head + start + "transitions:\n  - {name: t, from: a, to: a, every: .inf}\n")
    model = load_model("ok.yaml", text=head + start + "options: {max_step: .inf}\n")
    assert simulate(model, 1.0).final_state["h"] == pytest.approx(2.0)


def test_an_initial_state_given_to_simulate_must_be_a_finite_number():
    model = load_model(EXAMPLES / "bouncing_ball.yaml")
    for bad in (math.nan, math.inf, 10 ** 400):
        with pytest.raises(SimulationError, match="initial value of state 'h' must be a finite number"):
            simulate(model, 1.0, initial={"h": bad})
    for bad in ("1", True, None, [1.0]):   # the text "1" and True were taken as 1.0
        with pytest.raises(SimulationError, match="initial value of state 'h' must be a number, got"):
            simulate(model, 1.0, initial={"state": {"h": bad}})
    assert simulate(model, 0.1, initial={"h": np.float32(2.0)}).at(0.0)[0] == 2.0


def test_solver_options_are_checked_where_they_are_given():
    """A method solve_ivp does not know failed at the first segment with scipy's long message; an rtol
    below 2.2e-14 (a negative one too) was raised to it with only a warning.  In a model each is an error
    at its place; as an argument of simulate, a SimulationError naming it."""
    head = "states: [h]\nmodes:\n  a: {flow: {h: \"1\"}}\ninitial: {mode: a, state: {h: 1}}\n"
    assert errors_of(head + "options: {method: Euler, rtol: -1, first_step: 0}\n") == [
        "bad.yaml:5:19: option 'method' must be one of RK45, RK23, DOP853, Radau, BDF, LSODA, got 'Euler'",
        "bad.yaml:5:32: option 'rtol' must be a finite number > 0, got -1.0",
        "bad.yaml:5:48: option 'first_step' must be a finite number > 0, got 0.0"]
    assert errors_of(head + "options: {rtol: 1.0e-15}\n") == [
        "bad.yaml:5:17: option 'rtol' must be at least 2.22e-14 (solve_ivp would raise it to that), got 1e-15"]
    model = load_model("ball.yaml", text=head + "options: {method: LSODA, rtol: 3.0e-14, atol: 1.0e-20}\n")
    assert model.options["method"] == "LSODA"
    ball = load_model(EXAMPLES / "bouncing_ball.yaml")
    for kw, message in [({"method": "Euler"}, "argument method must be one of RK45"),
                        ({"rtol": -1.0}, "argument rtol must be a finite number > 0"),
                        ({"max_step": 0.0}, "argument max_step must be a number > 0"),
                        ({"atol": [1e-9, -1.0]}, "argument atol must be a number > 0 or one per state")]:
        with pytest.raises(SimulationError, match=message):
            simulate(ball, 1.0, **kw)
    assert simulate(ball, 1.0, atol=[1e-12, 1e-10], max_step=math.inf).status == "completed"


def test_a_transition_leaving_a_terminal_mode_is_a_warning_and_leads_nowhere():
    """The run ends on entering a terminal mode, so a transition out of it never fires, and a mode reached
    only through it is unreachable (it counted as reachable)."""
    text = textwrap.dedent("""\
        states: [x]
        modes:
          a: {flow: {x: "1"}}
          b: {flow: {x: "1"}, terminal: true}
          c: {flow: {x: "1"}}
        transitions:
          - {name: ab, from: a, to: b, guard: "x - 1", direction: rising}
          - {name: bc, from: b, to: c, when: "True"}
        initial: {mode: a, state: {x: 0}}
        """)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ModelWarning)
        model = load_model("t.yaml", text=text)
    messages = [str(w.message) for w in caught]
    assert "t.yaml:8:5: transition 'bc' leaves the terminal mode 'b', where the run ends: it never fires" in messages
    assert "t.yaml:5:3: mode 'c' is unreachable from the initial mode 'a'" in messages
    trace = simulate(model, 3.0)
    assert trace.final_mode == "b" and trace.status == "terminal" and [e.name for e in trace.events] == ["ab"]


def test_signals_that_depend_on_themselves_are_errors_at_load():
    """A cycle among signals has no value: it was found at the first evaluation, as an error of the run
    ('hybrid check' said ok); it is an error of the model, at the first signal of the cycle, naming it."""
    text = textwrap.dedent("""\
        states: [x]
        signals: {a: "b + 1", b: "2 * a", c: "c", d: "x", e: "f", f: "g", g: "e + d"}
        modes:
          m: {flow: {x: "a + c + d + e"}}
        initial: {mode: m, state: {x: 0}}
        """)
    assert errors_of(text) == ["bad.yaml:2:14: signal 'a' depends on itself: a -> b -> a",
                               "bad.yaml:2:38: signal 'c' depends on itself: c -> c",
                               "bad.yaml:2:54: signal 'e' depends on itself: e -> f -> g -> e"]


def test_a_declared_name_may_stand_for_a_constant_but_not_for_a_function():
    """A parameter called max hid the function from every expression (the run failed at t = 0 with
    "'float' object is not callable"): an error at load.  A name the model declares takes the place of a
    constant (the ball's restitution e); undeclared, e is Euler's number, and inf may be read by a when."""
    lines = errors_of("states: [x]\nparams: {max: 1.0, pi: 3.0}\nmodes:\n  m: {flow: {x: \"max(x, pi)\"}}\n"
                      "initial: {mode: m, state: {x: 0}}\n")
    assert lines == ["bad.yaml:2:10: parameter may not be called 'max': expressions call the function max(); "
                     "rename it"]
    declared = load_model("p.yaml", text="states: [x]\nparams: {pi: 3.0}\nmodes:\n  m: {flow: {x: \"pi\"}}\n"
                                         "initial: {mode: m, state: {x: 0}}\n")
    assert simulate(declared, 1.0).final_state["x"] == pytest.approx(3.0)
    constant = load_model("c.yaml", text=textwrap.dedent("""\
        states: [x]
        discrete: {n: 0}
        modes:
          m: {flow: {x: "e"}}
        transitions:
          - {name: tick, from: m, to: m, every: 0.5, when: "n < inf", reset: {n: "n + 1"}}
        initial: {mode: m, state: {x: 0}}
        """))
    trace = simulate(constant, 1.0)
    assert trace.final_state["x"] == pytest.approx(math.e) and trace.final_discrete["n"] == 2


def test_an_atol_of_zero_is_refused_with_the_reason():
    """solve_ivp takes atol = 0, then divides by the error scale of a state that is zero: the ball (v = 0 at
    the start) ended with an error blaming its flow ('non-finite derivative')."""
    head = "states: [h]\nmodes:\n  a: {flow: {h: \"1\"}}\ninitial: {mode: a, state: {h: 1}}\n"
    assert errors_of(head + "options: {atol: 0}\n") == [
        "bad.yaml:5:17: option 'atol' must be > 0: with 0 the error of a state that is zero is divided by zero "
        "(solve_ivp's first step is then nan)"]
    with pytest.raises(SimulationError, match="argument atol must be > 0"):
        simulate(load_model(EXAMPLES / "bouncing_ball.yaml"), 1.0, atol=0.0)


BODY = "modes:\n  a: {flow: {x: '1'}}\n"


def test_a_model_without_initial_or_with_initial_not_a_mapping_is_one_error_at_its_place():
    """A model without 'initial' raised AttributeError ('LocatedDict' object has no attribute 'value_locations')
    out of hybrid check; 'initial: 5' is its own error, not also 'initial mode None is not a mode'."""
    assert errors_of("states: [x]\n" + BODY) == ["bad.yaml:1:1: missing field 'initial' ({mode: ..., state: {...}})"]
    assert errors_of("states: [x]\n" + BODY + "initial: 5\n") == [
        "bad.yaml:4:10: field 'initial' must be a mapping ({mode: ..., state: {...}}), got int"]
    assert errors_of("states: [x]\nmodes: [a]\ninitial: {mode: a}\n") == [
        "bad.yaml:2:8: field 'modes' must be a mapping (mode name: {flow: ...}), got a list"]


def test_a_name_that_is_reserved_taken_twice_or_invalid_is_an_error_where_it_is_declared():
    """These were all at line 1, column 1 of the file, whatever line declared the name."""
    assert errors_of("states: [y, t]\n" + BODY.replace("x", "y") + "initial: {mode: a}\n") == [
        "bad.yaml:1:13: state may not be called 't' (reserved for time)"]
    assert errors_of("states: [x]\nparams:\n  k: 1.0\n  x: 2.0\n" + BODY + "initial: {mode: a}\n") == [
        "bad.yaml:4:3: parameter 'x' is already declared as a state; use distinct names"]
    assert errors_of("states: [x]\ndiscrete: {n: 0}\nsignals:\n  cos: 'x'\n" + BODY + "initial: {mode: a}\n") == [
        "bad.yaml:4:3: signal may not be called 'cos': expressions call the function cos(); rename it"]
    assert errors_of("states: [x]\nparams: {k: 1.0, _k: 2.0}\n" + BODY + "initial: {mode: a}\n") == [
        "bad.yaml:2:18: '_k' is not a valid name (letters, digits, '_', not starting with '_', not a Python "
        "keyword)"]


def test_a_name_that_is_not_text_is_an_error():
    """'name: [1, 2]' made a model called "[1, 2]" (str of the list), a transition's likewise."""
    assert errors_of("name: [1, 2]\nstates: [x]\n" + BODY + "initial: {mode: a}\n") == [
        "bad.yaml:1:7: field 'name' of the model must be text, got a list"]
    assert errors_of("states: [x]\n" + BODY + "initial: {mode: a}\ntransitions:\n"
                     "  - {name: {a: 1}, from: a, to: a, guard: x - 1}\n") == [
        "bad.yaml:6:12: field 'name' of transition 1 must be text, got a mapping"]
    named = load_model("ok.yaml", text="name: 7\nstates: [x]\n" + BODY + "initial: {mode: a, state: {x: 0}}\n")
    assert named.name == "7"


def test_clip_in_an_expression_gives_numpy_clip_for_numbers_and_arrays():
    """``clip`` clips plain numbers without numpy's dispatch: the value must be numpy's for every case,
    bounds crossed (lo > hi), infinities, nan anywhere, signed zeros, integers and numpy floats."""
    from hybrid.expressions import compile_expression
    clip = compile_expression("clip(x, lo, hi)")
    values = [-2.5, -0.0, 0.0, 0.3, 1.0, 7, np.float64(0.5), math.inf, -math.inf, math.nan]
    for x in values:
        for lo in (0.0, -1, 0.5, -math.inf, math.nan):
            for hi in (1.0, 0.2, 2, math.inf, math.nan):
                got, expected = clip({"x": x, "lo": lo, "hi": hi}), np.clip(x, lo, hi)
                assert (math.isnan(got) and math.isnan(expected)) or got == expected, (x, lo, hi, got)
    array = np.array([-1.0, 0.5, 2.0])
    assert np.array_equal(clip({"x": array, "lo": 0.0, "hi": 1.0}), [0.0, 0.5, 1.0])


def test_a_file_that_cannot_be_read_is_named_without_a_line_zero(tmp_path):
    """An error about the file as a whole read 'x.yaml:0:0: ...', a place no editor can jump to: the file's
    name alone."""
    missing = tmp_path / "missing.yaml"
    with pytest.raises(ModelError) as error:
        load_model(missing)
    assert str(error.value) == f"{missing}: cannot read the file: No such file or directory"
    from hybrid.errors import Location
    assert str(Location("m.yaml", 3, 7)) == "m.yaml:3:7" and str(Location("m.yaml")) == "m.yaml"


SMALL = """\
states: [x]
modes:
  a:
    flow: {x: "1"}
transitions:
  - {name: go, from: a, to: a, guard: "x - 1", direction: rising}
initial: {mode: a}
"""


@pytest.mark.parametrize("old, new, message", [
    ("transitions:\n  - {name: go, from: a, to: a, guard: \"x - 1\", direction: rising}\n", f"transitions: {value}\n",
     f"bad.yaml:5:14: field 'transitions' must be a list of mappings, got {kind}")
    for value, kind in (("0", "int"), ("''", "text"), ("false", "bool"), ("{}", "a mapping"), ("-0.0", "float"))
] + [
    ("direction: rising", f"direction: {value}", f"bad.yaml:6:59: transition 'go': direction must be rising, falling "
                                                 f"or either, got {shown}")
    for value, shown in (("[rising]", "['rising']"), ("{up: 1}", "{'up': 1}"), ("1", "1"))
] + [
    ("states: [x]\n", "states: [x]\ndescription: {modes: 1}\n",
     "bad.yaml:2:14: the model: 'description' is free text, got a mapping (fields indented under it?)"),
    ("    flow: {x: \"1\"}\n", "    flow: {x: \"1\"}\n    description: [1, 2]\n",
     "bad.yaml:5:18: mode 'a': 'description' is free text, got a list (fields indented under it?)"),
    ("direction: rising}", "direction: rising, description: 3}",
     "bad.yaml:6:80: transition 1: 'description' is free text, got int (fields indented under it?)"),
])
def test_a_field_of_the_wrong_kind_is_an_error_at_its_place_not_taken_as_empty_or_a_crash(old, new, message):
    """`transitions: 0`, `''`, `false` or `{}` were read as no transitions; a direction that is a list or a
    mapping raised TypeError (unhashable) out of load_model; a description that is not text was ignored."""
    assert old in SMALL
    assert message in errors_of(SMALL.replace(old, new))


def test_transitions_with_nothing_after_them_are_none_and_a_text_description_is_free():
    model = load_model("ok.yaml", text=SMALL.replace(
        "transitions:\n  - {name: go, from: a, to: a, guard: \"x - 1\", direction: rising}\n",
        "transitions:\ndescription: a clock\n"))
    assert model.transitions == [] and simulate(model, 1.0).status == "completed"
