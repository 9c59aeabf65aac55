"""hybrid.picture: the layered picture of a mode graph names every mode and transition, places no label on
another, and is the same file on every machine."""

import re
import shutil
from pathlib import Path

import pytest

from hybrid import load_model
from hybrid.cli import main
from hybrid.picture import _box, _free_place, _overlaps, layers, legend_rows, positions

ROOT = Path(__file__).resolve().parents[1]
DYNAMICAL = ROOT / "vnav" / "models" / "vnav_dynamical.yaml"
THERMOSTAT = ROOT / "hybrid" / "examples" / "thermostat.yaml"


def test_the_columns_start_at_the_initial_mode_and_end_with_the_terminal_ones():
    model = load_model(DYNAMICAL)
    column = layers(model)
    assert column["start"] == 0 and column["vs"] == 1 and column["oa"] == column["ca"] == 2
    terminal = {name for name, mode in model.modes.items() if mode.terminal}
    assert {column[name] for name in terminal} == {max(column.values())}
    lone = load_model("l.yaml", text="states: [x]\nmodes: {a: {flow: {x: '1'}}, b: {}, c: {terminal: true}}\n"
                                     "transitions: [{name: go, from: a, to: c, guard: x - 1}]\n"
                                     "initial: {mode: a}\n")
    assert layers(lone) == {"a": 0, "c": 1, "b": 2}   # a mode nothing reaches comes after the terminal ones
    where = positions(model)
    assert len(set(where.values())) == len(where)   # no two modes on one spot


def test_the_legend_has_a_row_per_transition_with_its_guard_and_reset():
    model = load_model(DYNAMICAL)
    rows = legend_rows(model)
    assert [r[0] for r in rows] == [tr.name for tr in model.transitions]
    occ = next(r for r in rows if r[0] == "occ")
    assert occ[1] == "vs → oa" and "d_occ_px - D_minus = 0 ↓" in occ[2] and "when not END_OCCLU" in occ[2]
    assert occ[3] == "OCC := True; task entry (eq 27)"   # kappa and t_s set by the engine (hybrid.tasks)
    assert next(r for r in rows if r[0] == "end_occlu_clear")[3] == "END_OCCLU := False"   # no task changed


def test_a_label_is_moved_along_its_arc_off_what_is_drawn():
    taken = [_box(1.0, 0.0, "in way", 7)]
    x, y = _free_place(taken, "name", (0.0, 0.0), (2.0, 0.0), 0.08)
    assert not _overlaps(_box(x, y, "name", 7, pad=0.04), taken[0])
    assert 0.0 < x < 2.0


@pytest.mark.parametrize("model", [DYNAMICAL, THERMOSTAT])
def test_the_svg_names_every_mode_and_transition_and_is_the_same_file_each_time(tmp_path, model):
    first, second = tmp_path / "a.svg", tmp_path / "b.svg"
    assert main(["graph", str(model), "--format", "svg", "-o", str(first)]) == 0
    assert main(["graph", str(model), "--format", "svg", "-o", str(second)]) == 0
    assert first.read_bytes() == second.read_bytes()
    text = first.read_text()
    loaded = load_model(model)
    for name in [*loaded.modes, *(tr.name for tr in loaded.transitions)]:
        assert re.search(rf"[>\s,]{re.escape(name)}[<\s,]", text), name


def test_graphviz_is_asked_for_by_name_and_its_absence_is_said(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(shutil, "which", lambda name: None)
    assert main(["graph", str(THERMOSTAT), "--format", "png", "-o", str(tmp_path / "g.png"),
                 "--renderer", "graphviz"]) == 2
    assert "'dot' program is not on PATH" in capsys.readouterr().err
    assert not (tmp_path / "g.png").exists()
    assert main(["graph", str(THERMOSTAT), "--format", "dot", "-o", str(tmp_path / "g.dot"),
                 "--renderer", "graphviz"]) == 2
    assert "draws pictures" in capsys.readouterr().err
