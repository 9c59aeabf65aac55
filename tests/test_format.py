"""The model format's shared transitions (``from:`` lists, ``"*"``, ``{from}``) and tags."""

import pytest

from hybrid import ModelError, SimulationError, load_model, simulate
from conftest import MODELS

BASE = """
states: [x]
modes:
  a: {flow: {x: "1"}}
  b: {flow: {x: "1"}}
  c: {flow: {x: "1"}, terminal: true}
transitions:
%s
initial: {mode: a, state: {x: 0}}
"""


def test_one_transition_from_several_modes_is_one_per_mode_named_after_each():
    m = load_model("m.yaml", text=BASE % "  - {name: 'stop_{from}', from: [a, b], to: c, guard: 'x - 1', "
                                         "direction: rising, tags: [end]}")
    assert [(t.name, t.source, t.target) for t in m.transitions] == [("stop_a", "a", "c"), ("stop_b", "b", "c")]
    assert all(t.tags == frozenset({"end"}) for t in m.transitions)
    trace = simulate(m, 5.0)
    assert [(e.name, e.t, e.tags) for e in trace.events] == [("stop_a", pytest.approx(1.0), frozenset({"end"}))]
    assert trace.to_dict()["events"][0]["tags"] == ["end"]


def test_every_mode_and_a_self_loop_of_each():
    m = load_model("m.yaml", text=BASE % ("  - {name: 'tick_{from}', from: '*', to: '{from}', every: 0.5, tags: tick}\n"
                                          "  - {name: go, from: a, to: b, guard: 'x - 1', direction: rising}"))
    assert [(t.name, t.source, t.target) for t in m.transitions if t.is_clock] == [
        ("tick_a", "a", "a"), ("tick_b", "b", "b")]   # c is terminal: not in '*'
    names = [e.name for e in simulate(m, 2.0).events]
    assert names[:2] == ["tick_a", "go"] or names[:3] == ["tick_a", "tick_a", "go"]
    assert set(names) == {"tick_a", "go", "tick_b"}


@pytest.mark.parametrize("entry, message", [
    ("{name: stop, from: [a, b], to: c, guard: 'x - 1'}", "transition 'stop' leaves 2 modes: its name must hold {from}"),
    ("{name: 's_{from}', from: [a, a], to: c, guard: 'x - 1'}", "'from' lists no mode or one twice"),
    ("{name: 's_{from}', from: [], to: c, guard: 'x - 1'}", "'from' lists no mode or one twice"),
    ("{name: 's_{from}', from: [a, z], to: c, guard: 'x - 1'}", "'from: z' is not a mode"),
    ("{name: s, from: a, to: c, guard: 'x - 1', tags: [1, 2]}", "'tags' is a list of names"),
])
def test_shared_transitions_and_tags_are_checked_where_written(entry, message):
    with pytest.raises(ModelError, match=message.replace("{", r"\{").replace("[", r"\[")) as info:
        load_model("m.yaml", text=BASE % f"  - {entry}")
    assert all(line.startswith("m.yaml:") for line in info.value.lines)


def test_the_switch_tags_of_the_vnav_models_are_the_rule_the_metrics_used():
    """Before the tags, vnav.study.metrics told a switch of the control law by its name; the tags in the models give
    exactly those transitions: a change of mode not from start, or a self-loop of the old list."""
    from vnav.runner import CONTROLLERS, STRATEGIES, load
    flags = {"occlu_on", "occlu_leave_bord", "occlu_leave_D0", "occlu_again", "occlu_end", "coll_zone",
             "coll_zone_leaving", "avoid_on", "leave", "avoid_again", "leave_end", "leave_done", "retarget"}
    prefixes = ("retarget", "coll_retarget", "sonar_retrack", "sonar_vs", "sonar_oa", "sonar_ca")
    for path in {**STRATEGIES, **CONTROLLERS}.values():
        for t in load(path).transitions:
            old = t.source != "start" if t.source != t.target else (t.name in flags or t.name.startswith(prefixes))
            assert ("switch" in t.tags) == old, (path.name, t.name)


def test_the_dynamical_automata_write_each_shared_transition_once():
    """No two entries of the file are copies of each other for other sources: whatever differs between
    entries besides their name and sources (guard, target, reset, ...) differs in every pair."""
    import yaml
    entries = yaml.safe_load((MODELS / "vnav_dynamical.yaml").read_text())["transitions"]
    bodies = [{k: v for k, v in e.items() if k not in ("name", "from")} for e in entries]
    for i, a in enumerate(bodies):
        assert all(a != b for b in bodies[i + 1:]), entries[i]["name"]
    families = {e["name"].split("{")[0] for e in entries if isinstance(e.get("from"), list)}
    assert {"sample_", "collide_", "lost_", "sonar_fire_", "retarget_", "sonar_"} <= families


# -- extends ----------------------------------------------------------------------------------------------------------

PARENT = """name: parent
states: [x]
params: {k: 1.0, j: 2.0}
modes:
  a: {flow: {x: "-k*x"}, outputs: {y: "2*x"}}
  b: {flow: {x: "j"}}
transitions:
  - {name: go, from: a, to: b, guard: "x - 0.5", direction: falling, reset: {x: "x + 1"}}
initial: {mode: a, state: {x: 1}}
"""


def test_a_child_changes_what_it_says_and_inherits_the_rest(tmp_path):
    (tmp_path / "parent.yaml").write_text(PARENT)
    (tmp_path / "child.yaml").write_text(
        "extends: parent.yaml\nname: child\nparams: {k: 2.0}\nmodes: {a: {outputs: {y: null}}}\n"
        "transitions:\n  - {name: go, reset: {x: 'x + 2'}}\n  - {name: back, from: b, to: a, guard: 'x - 3', "
        "direction: rising}\n")
    child, parent = load_model(tmp_path / "child.yaml"), load_model(tmp_path / "parent.yaml")
    assert child.name == "child" and child.params == {"k": 2.0, "j": 2.0}
    assert child.modes["a"].outputs == {} and child.modes["a"].flow["x"].source == "-k*x"
    assert [t.name for t in child.transitions] == ["go", "back"]
    assert child.transitions[0].reset["x"].source == "x + 2" and child.transitions[0].guard.source == "x - 0.5"
    # the child's run: x = exp(-2t) reaches 0.5 at ln(2)/2, jumps to 2.5, then rises at j = 2 to 3
    trace = simulate(child, 2.0)
    assert [e.name for e in trace.events][:2] == ["go", "back"]
    assert trace.events[0].t == pytest.approx(0.5 * __import__("math").log(2), abs=1e-9)
    assert trace.events[1].t - trace.events[0].t == pytest.approx(0.25, abs=1e-9)
    assert parent.params == {"k": 1.0, "j": 2.0}   # the parent file is left as it is


def test_an_error_in_an_inherited_part_names_the_parents_file_and_line(tmp_path):
    (tmp_path / "parent.yaml").write_text(PARENT.replace('flow: {x: "j"}', 'flow: {x: "jj"}'))
    (tmp_path / "child.yaml").write_text("extends: parent.yaml\nparams: {k: 2.0}\n")
    with pytest.raises(ModelError) as info:
        load_model(tmp_path / "child.yaml")
    assert any(line.startswith(f"{tmp_path / 'parent.yaml'}:6:") and "'jj'" in line for line in info.value.lines), \
        info.value.lines


@pytest.mark.parametrize("text, message", [
    ("extends: nowhere.yaml\n", "'extends': nowhere.yaml: no such file"),
    ("extends: child.yaml\n", "'extends' makes a cycle"),
    ("extends: 3\n", "'extends' names the model this one changes"),
])
def test_a_bad_extends_is_located(tmp_path, text, message):
    (tmp_path / "child.yaml").write_text(text)
    with pytest.raises(ModelError, match=message) as info:
        load_model(tmp_path / "child.yaml")
    assert info.value.lines[0].startswith(f"{tmp_path / 'child.yaml'}:1:")


def test_the_order2_automaton_is_a_short_child_of_the_dynamical_one():
    text = (MODELS / "vnav_dynamical_order2.yaml").read_text()
    assert "extends: vnav_dynamical.yaml" in text and len(text.splitlines()) <= 40
    order2, first = load_model(MODELS / "vnav_dynamical_order2.yaml"), load_model(MODELS / "vnav_dynamical.yaml")
    assert order2.states == (*first.states, "w_0", "w_1", "w_2") and order2.vectors == {"w": ("w_0", "w_1", "w_2")}
    assert [t.name for t in order2.transitions] == [t.name for t in first.transitions]
    assert all("kappa" not in t.reset for t in order2.transitions if isinstance(t.reset, dict))


def test_an_extends_no_file_system_can_name_is_a_located_error(tmp_path):
    """A name too long for a path raised OSError out of the loader (found by the fuzz test of the vnav
    models, whose `extends` line a mutation lengthened)."""
    from hybrid import load_model
    from hybrid.errors import ModelError
    with pytest.raises(ModelError, match=r"m\.yaml:2:10: 'extends': .*names no file"):
        load_model(str(tmp_path / "m.yaml"), text="name: m\nextends: " + "x" * 5000 + ".yaml\nmodes: {}\n")


CONSTANT = """
constants: {NONE: -1}
states: [x]
params: {k: 2.0}
discrete: {track: NONE}
modes:
  a: {flow: {x: "k * (track == NONE)"}}
transitions:
  - {name: pick, from: a, to: a, guard: "x - 1", direction: rising, when: "track == NONE", reset: {track: 3}}
initial: {mode: a, state: {x: 0.0}}
"""


def test_a_constant_names_a_value_in_expressions_and_initial_values_and_no_run_changes_it():
    model = load_model("m.yaml", text=CONSTANT)
    assert model.constants == {"NONE"} and model.discrete["track"] == -1 and type(model.discrete["track"]) is int
    trace = simulate(model, 2.0)
    assert [e.name for e in trace.events] == ["pick"] and trace.events[0].t == pytest.approx(0.5, abs=1e-9)
    assert trace.final_state["x"] == pytest.approx(1.0)   # the flow stops once track is no longer NONE
    with pytest.raises(SimulationError, match="'NONE' is a constant of the model"):
        simulate(model, 1.0, params={"NONE": 3})


@pytest.mark.parametrize("old, new, line, message", [
    ("discrete: {track: NONE}", "discrete: {track: NOTHING}", 5, "'NOTHING' is not a constant of the model; "
                                                                 "constants are NONE"),
    ("params: {k: 2.0}", "params: {k: 2.0, NONE: 1}", 4, "parameter 'NONE' is declared under 'constants' too"),
    ("states: [x]", "states: [x, NONE]", 2, "is already declared as a"),
])
def test_constant_mistakes_are_located(old, new, line, message):
    with pytest.raises(ModelError) as caught:
        load_model("m.yaml", text=CONSTANT.replace(old, new))
    assert message in str(caught.value) and f"m.yaml:{line}:" in str(caught.value), str(caught.value)


def test_the_vnav_models_name_no_index_by_a_number():
    from vnav.sensors import NONE
    for name in ("vnav_convex", "vnav_dynamical", "vnav_dynamical_order2"):
        model = load_model(MODELS / f"{name}.yaml")
        assert model.constants == {"NONE"} and model.params["NONE"] == NONE
        assert all(model.discrete[v] == NONE for v in ("coll_track", "sonar_n"))
    texts = [p.read_text() for p in [*MODELS.glob("*.yaml"), *MODELS.glob("parts/*.yaml")]]
    for variable in ("coll_track", "sonar_n", "coll_obstacle"):
        assert not any(f"{variable}: -1" in text or f"{variable} >= 0" in text for text in texts)
