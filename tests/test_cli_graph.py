"""The hybrid command and mode-graph exports."""

import json
import xml.etree.ElementTree as ET

import networkx as nx
import pytest

from hybrid import load_model, simulate
from hybrid.cli import main
from hybrid.graph import to_dot, to_mermaid
from conftest import MODELS

THERMOSTAT = str(MODELS / "examples/thermostat.yaml")


def test_check_ok_and_typo_exit_codes(tmp_path, capsys):
    assert main(["check", THERMOSTAT]) == 0
    bad = tmp_path / "bad.yaml"
    bad.write_text((MODELS / "examples/thermostat.yaml").read_text().replace("direction: rising", "direction: up"))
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
    assert main(["simulate", str(MODELS / "examples/bouncing_ball.yaml"), "--t-end", "2", "--set", "e=0.5",
                 "--set", "h=2.0", "--json", str(out), "--csv", str(tmp_path / "r.csv"),
                 "--plot", str(tmp_path / "r.png")]) == 0
    data = json.loads(out.read_text())
    assert data["status"] == "completed"
    assert {"t", "source", "target", "name"} <= set(data["events"][0])
    # h0 = 2 m: first bounce at sqrt(2 h0 / g)
    assert abs(data["events"][0]["t"] - (2 * 2.0 / 9.81) ** 0.5) < 1e-9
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
