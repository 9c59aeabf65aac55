"""The models, the paper's scenarios and hybrid's examples are package data, named without a path."""

import subprocess
import sys
import zipfile

import pytest

from hybrid import load_model
from vnav.scenario import builtin_scenarios, load_scenario
from conftest import EXAMPLES, MODELS, ROOT


def test_a_built_in_scenario_and_example_are_found_by_name_from_any_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert load_scenario("test1").source == str(MODELS / "scenarios" / "test1.yaml")
    assert load_model("thermostat").name == load_model(EXAMPLES / "thermostat.yaml").name
    assert sorted(builtin_scenarios()) == ["approach", "test1", "test2", "test3"]
    (tmp_path / "test1").write_text("name: mine\n")   # a file of that name is the user's, not the built-in
    with pytest.raises(Exception, match="test1"):
        load_scenario("test1")


def test_an_unknown_name_lists_the_built_in_ones(tmp_path, monkeypatch, capsys):
    from vnav.cli import main
    monkeypatch.chdir(tmp_path)
    assert main(["run", "tset1"]) == 2
    assert "tset1: no such file, nor a built-in scenario of that name (built-in: approach, test1, test2, test3)" \
        in capsys.readouterr().err


def test_vnav_scenarios_and_hybrid_examples_list_them(capsys):
    from hybrid.cli import main as hybrid_main
    from vnav.cli import main
    assert main(["scenarios"]) == 0
    names = [line.split()[0] for line in capsys.readouterr().out.splitlines()[:-1]]
    assert names == sorted(builtin_scenarios())
    assert hybrid_main(["examples"]) == 0
    listed = [line.split()[0] for line in capsys.readouterr().out.splitlines()[:-1]]
    ours = sorted(p.stem for p in EXAMPLES.glob("*.yaml"))
    assert listed[:len(ours)] == ours   # hybrid's own, then vnav's automata
    assert {"vnav_dynamical", "vnav_convex", "vs"} <= set(listed[len(ours):]) and "test1" not in listed


def test_the_wheel_holds_every_model_scenario_and_example(tmp_path):
    """Built from the checkout, as pip builds it for a non-editable install."""
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w",
                    str(tmp_path), str(ROOT)], check=True, capture_output=True)
    (wheel,) = tmp_path.glob("*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    wanted = {f"vnav/models/{p.relative_to(MODELS)}" for p in MODELS.rglob("*.yaml")}
    wanted |= {f"hybrid/examples/{p.name}" for p in EXAMPLES.glob("*.yaml")}
    assert len(wanted) >= 14 and wanted <= names, sorted(wanted - names)
