"""The hybrid command and mode-graph exports."""

import io
import json
import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import networkx as nx
import pytest

from hybrid import load_model, simulate
from hybrid.cli import main
from hybrid.graph import export, to_dot, to_mermaid
from conftest import EXAMPLES, MODELS

THERMOSTAT = str(EXAMPLES / "thermostat.yaml")


def test_check_ok_and_typo_exit_codes(tmp_path, capsys):
    assert main(["check", THERMOSTAT]) == 0
    bad = tmp_path / "bad.yaml"
    bad.write_text((EXAMPLES / "thermostat.yaml").read_text().replace("direction: rising", "direction: up"))
    assert main(["check", str(bad)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err and err[0].startswith(f"{bad}:23:16: transition 'switch_off': direction must be rising")


def test_usage_error_exit_code_2():
    with pytest.raises(SystemExit) as info:
        main(["simulate", THERMOSTAT])  # --t-end missing
    assert info.value.code == 2
    assert main(["simulate", THERMOSTAT, "--t-end", "1", "--set", "nope=1"]) == 2


def test_simulate_json_has_guide_fields(tmp_path):
    out = tmp_path / "run.json"
    assert main(["simulate", str(EXAMPLES / "bouncing_ball.yaml"), "--t-end", "2", "--set", "e=0.5",
                 "--set", "h=2.0", "--json", str(out), "--csv", str(tmp_path / "r.csv"),
                 "--plot", str(tmp_path / "r.png")]) == 0
    data = json.loads(out.read_text())
    assert {"t", "source", "target", "name"} <= set(data["events"][0])
    # h0 = 2 m: first bounce at t1 = sqrt(2 h0 / g), the bounces accumulate at t1 (1 + e) / (1 - e) = 1.916 s,
    # before t_end (the ball used to fall through the floor there and the run 'completed')
    t1 = (2 * 2.0 / 9.81) ** 0.5
    assert abs(data["events"][0]["t"] - t1) < 1e-9
    assert data["status"] == "zeno" and 0 <= 3 * t1 - data["events"][-1]["t"] < 1e-6
    assert data["final"]["mode"] == "flying" and set(data["final"]["state"]) == {"h", "v"}
    assert data["params"]["e"] == 0.5


def test_dot_and_mermaid_list_every_transition():
    model = load_model(THERMOSTAT)
    dot, mermaid = to_dot(model), to_mermaid(model)
    for tr in model.transitions:
        assert tr.name in dot and tr.name in mermaid
    assert "[too_hot ↑]" in dot and "#lt; 100" in mermaid
    assert mermaid.startswith("stateDiagram-v2\n    [*] --> on")


def test_graph_annotated_with_run(tmp_path):
    trace = simulate(THERMOSTAT, 3.0)
    trace.to_json(tmp_path / "run.json")
    assert main(["graph", THERMOSTAT, "--format", "dot", "-o", str(tmp_path / "g.dot"),
                 "--trace", str(tmp_path / "run.json")]) == 0
    dot = (tmp_path / "g.dot").read_text()
    fired = sum(1 for e in trace.events if e.name == "switch_off")
    assert f"×{fired}" in dot
    visits = sum(1 for m, _, _ in trace.timeline() if m == "on")
    assert f"visits {visits}" in dot


@pytest.mark.parametrize("fmt, magic", [("svg", b"<"), ("png", b"\x89PNG")])
def test_graph_pictures(tmp_path, fmt, magic):
    path = tmp_path / f"g.{fmt}"
    assert main(["graph", THERMOSTAT, "--format", fmt, "-o", str(path)]) == 0
    assert path.read_bytes().lstrip()[: len(magic)] == magic
    if fmt == "svg":
        ET.parse(path)  # well-formed XML


def test_graphml_round_trip(tmp_path):
    path = tmp_path / "g.graphml"
    assert main(["graph", THERMOSTAT, "--format", "graphml", "-o", str(path)]) == 0
    graph = nx.read_graphml(path)
    model = load_model(THERMOSTAT)
    assert set(graph.nodes) == set(model.modes)
    assert graph.number_of_edges() == len(model.transitions)


def test_an_output_that_cannot_be_written_is_refused_before_the_run(tmp_path, capsys, monkeypatch):
    import hybrid.engine
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    ran = []
    monkeypatch.setattr(hybrid.engine, "simulate", lambda *a, **k: ran.append(1))
    assert main(["simulate", THERMOSTAT, "--t-end", "1", "--csv", str(blocker / "x.csv")]) == 2
    assert main(["simulate", THERMOSTAT, "--t-end", "1", "--json", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert f"--csv {blocker / 'x.csv'}: {blocker} is a file, not a directory" in err
    assert f"--json {tmp_path}: is a directory" in err
    assert not ran


def test_two_outputs_of_one_file_and_an_npz_not_named_so_are_refused_before_the_run(tmp_path, capsys, monkeypatch):
    """--csv X --json X wrote the CSV over the JSON (or the reverse) without a word; --npz out.csv wrote
    out.csv.npz (numpy adds the suffix). Both are usage errors before the run; vnav's outputs likewise."""
    import hybrid.engine
    from vnav.cli import main as vnav_main
    ran = []
    monkeypatch.setattr(hybrid.engine, "simulate", lambda *a, **k: ran.append(1))
    same = tmp_path / "run.out"
    assert main(["simulate", THERMOSTAT, "--t-end", "1", "--json", str(same), "--csv",
                 str(tmp_path / "." / "run.out")]) == 2
    assert "--json and --csv both write" in capsys.readouterr().err
    assert main(["simulate", THERMOSTAT, "--t-end", "1", "--npz", str(tmp_path / "x.csv")]) == 2
    assert f"--npz {tmp_path / 'x.csv'}: the file name must end with .npz" in capsys.readouterr().err
    scene = str(MODELS / "scenarios" / "test1.yaml")
    assert vnav_main(["run", scene, "--strategy", "convex", "--json", str(tmp_path / "a.gif"),
                      "--animate", str(tmp_path / "a.gif")]) == 2
    assert "--json and --animate both write" in capsys.readouterr().err
    assert not ran and not list(tmp_path.iterdir())


def test_a_write_that_fails_after_the_run_keeps_the_results_in_a_rescue_file(tmp_path, capsys, monkeypatch):
    import hybrid.trace
    real = hybrid.trace.Trace.to_json

    def flaky(self, path):              # the disk fills up between the check and the write
        if str(path).startswith(str(tmp_path)):
            raise OSError(28, "No space left on device")
        real(self, path)

    monkeypatch.setattr(hybrid.trace.Trace, "to_json", flaky)
    out = tmp_path / "run.json"
    code = main(["simulate", THERMOSTAT, "--t-end", "3", "--json", str(out), "--csv", str(tmp_path / "run.csv")])
    err = capsys.readouterr().err
    assert code == 2 and not out.exists() and (tmp_path / "run.csv").exists()
    rescue = err.split("the results are in ")[1].strip()
    assert "No space left on device" in err
    saved = json.loads(Path(rescue).read_text())
    direct = simulate(load_model(THERMOSTAT), 3.0)
    assert [e["t"] for e in saved["events"]] == pytest.approx([e.t for e in direct.events], abs=1e-12)


def test_a_bad_trace_or_figure_name_is_a_usage_error_naming_the_option(tmp_path, capsys):
    broken = tmp_path / "run.json"
    broken.write_text("{not json")
    out = str(tmp_path / "g.svg")
    assert main(["graph", THERMOSTAT, "--format", "svg", "-o", out, "--trace", str(broken)]) == 2
    assert f"--trace {broken}:1:2: not JSON" in capsys.readouterr().err
    broken.write_text('{"status": "completed"}')
    assert main(["graph", THERMOSTAT, "--format", "svg", "-o", out, "--trace", str(broken)]) == 2
    assert "no 'events' list" in capsys.readouterr().err
    assert main(["simulate", THERMOSTAT, "--t-end", "1", "--plot", str(tmp_path / "p.txt")]) == 2
    assert "--plot" in capsys.readouterr().err and not (tmp_path / "p.txt").exists()


def test_the_figure_suffixes_accepted_are_ones_matplotlib_writes():
    from matplotlib.backend_bases import FigureCanvasBase
    from hybrid.outputs import FIGURE_SUFFIXES
    assert {s.lstrip(".") for s in FIGURE_SUFFIXES} <= set(FigureCanvasBase.get_supported_filetypes())


@pytest.mark.filterwarnings("ignore:invalid value encountered in log:RuntimeWarning")   # log(-1), the error wanted
def test_a_run_that_stops_with_an_error_exits_3_and_still_writes_its_outputs(tmp_path, capsys):
    model = tmp_path / "bad.yaml"
    model.write_text("states: [x]\nmodes: {a: {flow: {x: \"log(x - 2)\"}}}\ninitial: {mode: a, state: {x: 1}}\n")
    out = tmp_path / "run.json"
    assert main(["simulate", str(model), "--t-end", "1", "--json", str(out)]) == 3
    assert json.loads(out.read_text())["status"] == "error"
    assert "status: error" in capsys.readouterr().out
    assert main(["simulate", THERMOSTAT, "--t-end", "1"]) == 0


def test_simulate_guard_samples_option(tmp_path, capsys):
    # sin(29.3 x + 3.8) - 0.5 rising under x' = 1: first crossing at (2 pi + asin 0.5 - 3.8) / 29.3; the steps
    # of the solver (seconds long) pass over it when only their ends are checked
    import math
    model = tmp_path / "fast.yaml"
    model.write_text("""
states: [x]
modes: {a: {flow: {x: "1"}}, b: {flow: {x: "0"}, terminal: true}}
transitions: [{name: g, from: a, to: b, guard: "sin(29.3*x + 3.8) - 0.5", direction: rising}]
initial: {mode: a, state: {x: 0}}
""")
    exact = (2 * math.pi + math.asin(0.5) - 3.8) / 29.3
    firsts = {}
    for option in ([], ["--guard-samples", "0"]):
        out = tmp_path / "run.json"
        assert main(["simulate", str(model), "--t-end", "10", "--json", str(out), *option]) == 0
        events = json.loads(out.read_text())["events"]
        firsts[tuple(option)] = events[0]["t"] if events else None
    assert abs(firsts[()] - exact) < 1e-9
    assert firsts[("--guard-samples", "0")] is None or abs(firsts[("--guard-samples", "0")] - exact) > 1e-3
    with pytest.raises(SystemExit) as stop:
        main(["simulate", str(model), "--t-end", "1", "--guard-samples", "-1"])
    assert stop.value.code == 2 and "--guard-samples: expects a whole number >= 0, got '-1'" in capsys.readouterr().err


def test_graph_to_standard_output_with_dash(tmp_path, monkeypatch, capsys):
    """-o - wrote a file named '-' in the working directory; it is standard output for the text formats."""
    monkeypatch.chdir(tmp_path)
    model = load_model(THERMOSTAT)
    assert main(["graph", THERMOSTAT, "--format", "mermaid", "-o", "-"]) == 0
    assert capsys.readouterr().out == to_mermaid(model)
    assert main(["graph", THERMOSTAT, "--format", "dot", "-o", "-"]) == 0
    assert capsys.readouterr().out == to_dot(model)
    assert main(["graph", THERMOSTAT, "--format", "graphml", "-o", "-"]) == 0
    graph = nx.read_graphml(io.BytesIO(capsys.readouterr().out.encode("utf-8")))
    assert set(graph.nodes) == set(model.modes) and graph.number_of_edges() == model.graph.number_of_edges()
    assert main(["graph", THERMOSTAT, "--format", "svg", "-o", "-"]) == 2
    assert "svg is an image; give a file name" in capsys.readouterr().err
    assert not (tmp_path / "-").exists()
    with pytest.raises(ValueError, match="svg is an image"):
        export(model, io.BytesIO(), "svg")


def test_json_of_a_run_is_strict_json_with_numbers_that_are_not_finite_as_strings(tmp_path):
    """Python's json wrote an infinite parameter as the bare word Infinity, which JSON has not (jq and
    JavaScript refuse it); it is the string "inf" now, and every other number stays a number."""
    model = tmp_path / "inf.yaml"
    model.write_text('states: [x]\nparams: {big: .inf, k: 2.0}\nmodes:\n  a: {flow: {x: "k"}}\n'
                     'initial: {mode: a, state: {x: 0}}\n')
    out = tmp_path / "run.json"
    assert main(["simulate", str(model), "--t-end", "1", "--json", str(out)]) == 0

    def refuse(word):
        raise ValueError(word)
    data = json.loads(out.read_text(), parse_constant=refuse)
    assert data["params"] == {"big": "inf", "k": 2.0} and data["final"]["state"]["x"] == pytest.approx(2.0)


def test_set_chooses_the_initial_mode_by_name(tmp_path, capsys):
    """--set mode=off was refused as 'not a number', although the error for an unknown name offers 'mode'."""
    out = tmp_path / "run.json"
    assert main(["simulate", THERMOSTAT, "--t-end", "1", "--set", "mode=off", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["events"][0]["source"] == "off"   # started in off, it switches on first
    assert main(["simulate", THERMOSTAT, "--t-end", "1", "--set", "mode=nope"]) == 2
    assert "initial mode 'nope' is not a mode" in capsys.readouterr().err


def test_show_events_is_a_whole_number_of_events(capsys):
    """--show-events -1 printed all but the last event and then '5 more' of a run with 4."""
    assert main(["simulate", THERMOSTAT, "--t-end", "1", "--show-events", "2"]) == 0
    out = capsys.readouterr().out
    assert out.count("  t=") == 2 and "... 2 more" in out
    with pytest.raises(SystemExit) as info:
        main(["simulate", THERMOSTAT, "--t-end", "1", "--show-events", "-1"])
    assert info.value.code == 2 and "--show-events expects a whole number of events >= 0" in capsys.readouterr().err


def test_mode_names_that_mermaid_or_dot_would_misread_get_ids_of_their_own():
    """Mermaid's state-diagram lexer (case-insensitive) reads ``state``/``note``/``class``/... followed by a
    space as keywords, and ``default``/``click``/``href`` at the start of any word (``defaultMode``); a mode
    with a name that is no identifier got the id ``m<i>``, which could be another mode's name (``a b`` and
    ``m0`` merged into one state). In DOT a mode called ``__start`` was the initial arrow's point node."""
    names = ["__start", "state", "Note", "defaultMode", "clicked", "hrefs", "a b", "m0", "mode_6", "ok"]
    modes = ", ".join(f'"{n}": {{flow: {{x: "1"}}}}' for n in names)
    chain = ", ".join(f'{{from: "{a}", to: "{b}", guard: "x - {i + 1}", direction: rising}}'
                      for i, (a, b) in enumerate(zip(names, names[1:])))
    model = load_model("m.yaml", text=f"states: [x]\nmodes: {{{modes}}}\ntransitions: [{chain}]\n"
                                      f"initial: {{mode: __start, state: {{x: 0}}}}\n")
    lines = to_mermaid(model).splitlines()
    declared = dict(re.fullmatch(r'    state "(.*)" as (\w+)', line).groups() for line in lines if "state \"" in line)
    ids = {name: declared.get(name, name) for name in names}
    assert len(set(ids.values())) == len(names)           # one state per mode
    for ident in ids.values():                             # none lexes as a keyword (mermaid's stateDiagram.jison)
        low = ident.lower()
        assert low not in ("state", "note", "class", "classdef", "style", "scale", "statediagram", "direction")
        assert not low.startswith(("default", "click", "href")) and re.fullmatch(r"[^:\s\-{]+", ident)
    edges = [re.fullmatch(r"    (\S+) --> (\S+) : .*", line).groups() for line in lines if " : " in line]
    assert edges == [(ids[a], ids[b]) for a, b in zip(names, names[1:])]
    assert lines[1] == f"    [*] --> {ids['__start']}"
    dot = to_dot(model)
    point = re.search(r'  "(\w+)" \[shape=point', dot).group(1)
    assert point not in names and f'"{point}" -> "__start";' in dot
    assert f'"__start" [label="__start"];' in dot and '"__start" [shape=point' not in dot


def test_set_takes_an_infinite_parameter_as_a_model_file_may_and_refuses_nan(tmp_path, capsys):
    """A parameter may be .inf in YAML, but --set p=inf was 'not a number' (only JSON's Infinity passed)."""
    model = tmp_path / "m.yaml"
    model.write_text("states: [x]\nparams: {p: 1}\nmodes: {a: {flow: {x: 'min(p, 2)'}}}\n"
                     "initial: {mode: a, state: {x: 0}}\n")
    for text, rate in (("inf", 2.0), ("-inf", -math.inf), ("3", 2.0), ("0.5", 0.5)):
        out = tmp_path / "run.json"
        code = main(["simulate", str(model), "--t-end", "1", "--set", f"p={text}", "--json", str(out)])
        if math.isfinite(rate):
            assert code == 0 and json.loads(out.read_text())["final"]["state"]["x"] == pytest.approx(rate)
        else:   # x' = -inf is a result the flow check refuses: an error of the run
            assert code == 3
    assert main(["simulate", str(model), "--t-end", "1", "--set", "p=NaN"]) == 2
    assert "parameter 'p' cannot be nan" in capsys.readouterr().err


def test_a_trace_of_another_model_or_not_of_a_run_is_refused_naming_what_is_wrong(tmp_path, capsys):
    """The run's events, timeline and times were taken as they came: a bouncing ball's run annotated the
    thermostat with nothing, a time given as text raised ValueError from a format, 100 000 nested lists
    RecursionError from json."""
    simulate(EXAMPLES / "bouncing_ball.yaml", 2.0).to_json(tmp_path / "ball.json")
    simulate(THERMOSTAT, 3.0).to_json(tmp_path / "ok.json")
    good = json.loads((tmp_path / "ok.json").read_text())
    cases = {
        "ball": (None, "event 0 is 'bounce', not a transition of model 'thermostat'"),
        "deep": ("[" * 100_000 + "]" * 100_000, "nests too deeply"),
        "time": (json.dumps({**good, "time_in_modes": {"on": "1 s"}}), "'time_in_modes' is not a number"),
        "mode": (json.dumps({**good, "timeline": [{"mode": "nowhere", "t0": 0, "t1": 1}]}),
                 "timeline entry 0 is not a stay in a mode of model 'thermostat'"),
        # a name, a mode or a timeline of the wrong kind raised TypeError (unhashable, not iterable)
        "name list": (json.dumps({**good, "events": [{**good["events"][0], "name": ["switch_off"]}]}),
                      "event 0 is ['switch_off'], not a transition of model 'thermostat'"),
        "mode dict": (json.dumps({**good, "timeline": [{"mode": {"on": 1}, "t0": 0, "t1": 1}]}),
                      "timeline entry 0 is not a stay in a mode of model 'thermostat'"),
        "timeline": (json.dumps({**good, "timeline": 0.5}), "'timeline' is not a list of stays in modes"),
    }
    for name, (text, message) in cases.items():
        path = tmp_path / ("ball.json" if text is None else f"{name.replace(' ', '_')}.json")
        if text is not None:
            path.write_text(text)
        assert main(["graph", THERMOSTAT, "--format", "dot", "-o", "-", "--trace", str(path)]) == 2
        assert message in capsys.readouterr().err
    assert main(["graph", THERMOSTAT, "--format", "dot", "-o", "-", "--trace", str(tmp_path / "ok.json")]) == 0


def test_the_events_left_unprinted_are_counted_and_point_to_the_json_written(tmp_path, capsys):
    """--show-events 0 (none) still printed '... N more (use --json for all)', and with --json given pointed
    to the option rather than to the file written."""
    total = len(simulate(load_model(THERMOSTAT), 3.0).events)
    assert total > 2
    assert main(["simulate", THERMOSTAT, "--t-end", "3", "--show-events", "2"]) == 0
    assert f"  ... {total - 2} more (--json for all)" in capsys.readouterr().out
    out = tmp_path / "run.json"
    assert main(["simulate", THERMOSTAT, "--t-end", "3", "--show-events", "2", "--json", str(out)]) == 0
    assert f"  ... {total - 2} more (all in {out})" in capsys.readouterr().out
    assert len(json.loads(out.read_text())["events"]) == total
    assert main(["simulate", THERMOSTAT, "--t-end", "3", "--show-events", "0"]) == 0
    printed = capsys.readouterr().out
    assert "more" not in printed and f"events: {total}," in printed


def test_mermaid_shows_every_mode_and_escapes_what_would_end_a_label():
    """A quote in a mode's name ended its Mermaid label early (``state "a"b" as mode_1``), a '#' could be
    read as the start of an entity code, a mode no transition touches was left out of the diagram, and
    ``end`` (a keyword of the lexer) was used as an id."""
    model = load_model("odd.yaml", text=r'''
states: [x]
modes:
  "a\"b": {flow: {x: "1"}}
  "alone": {flow: {x: "0"}}
  "end": {flow: {x: "0"}}
transitions:
  - {name: "go #1", from: "a\"b", to: "end", guard: "x - 1", direction: rising}
initial: {mode: "a\"b", state: {x: 0}}
''')
    lines = to_mermaid(model).splitlines()
    declared = dict(re.fullmatch(r'    state "([^"]*)" as (\w+)', line).groups() for line in lines
                    if line.startswith("    state "))
    assert declared == {"a#quot;b": "mode_0", "end": "mode_2"}
    assert "    alone" in lines                              # declared by its id alone
    assert "    mode_0 --> mode_2 : go #35;1 [x - 1 ↑]" in lines
    assert lines[1] == "    [*] --> mode_0"


@pytest.mark.parametrize("command", ["check", "simulate", "graph", "examples"])
def test_every_option_of_every_hybrid_command_says_what_it_does(command):
    """`hybrid simulate --help` left --rtol, --atol and --max-step undescribed."""
    from hybrid.cli import build_parser
    (sub,) = [a for a in build_parser()._actions if a.dest == "command"]
    for action in sub.choices[command]._actions:
        if action.dest not in ("help", "run"):
            assert action.help, (command, action.option_strings or action.dest)
