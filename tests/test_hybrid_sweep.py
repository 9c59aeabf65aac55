"""hybrid sweep: a model run for each point of a grid (hybrid.sweep.sweep_model and the command)."""

import csv
import math

import pytest

from hybrid import load_model, simulate
from hybrid.cli import main
from hybrid.rowlog import read_rows
from hybrid.sweep import TIMING, grid, sweep_model, untimed

GRID = {"a": [0.5, 1.0], "x": [19.0, 21.0, 25.0]}


def test_each_row_is_the_run_simulate_makes_alone_in_grid_order():
    rows = sweep_model("thermostat", GRID, 4.0, signals=["too_hot"], jobs=2, progress=False)
    model = load_model("thermostat")
    assert [(r["a"], r["x"]) for r in rows] == [(p["a"], p["x"]) for p in grid(GRID)]
    for row, point in zip(rows, grid(GRID)):
        trace = simulate(model, 4.0, params={"a": point["a"]}, initial={"x": point["x"]})
        assert row["status"] == trace.status and row["final_mode"] == trace.final_mode
        assert row["events"] == len(trace.events) and row["t_final_s"] == trace.final_t
        assert row["final_x"] == trace.final_state["x"]
        assert row["final_too_hot"] == pytest.approx(trace.final_state["x"] - model.params["high"], abs=1e-12)
        assert row["mode_changes"] == sum(e.source != e.target for e in trace.events)


def test_a_run_that_fails_is_a_row_with_its_message_and_the_command_exits_3(tmp_path, capsys):
    path = tmp_path / "m.yaml"
    path.write_text("states: [x]\nparams: {k: 1.0}\nmodes: {a: {flow: {x: 'log(k) * x'}}}\n"
                    "initial: {mode: a, state: {x: 1.0}}\n")
    rows = sweep_model(str(path), {"k": [2.0, -1.0]}, 1.0, jobs=1, progress=False)
    assert rows[0]["status"] == "completed" and rows[0]["final_x"] == pytest.approx(2.0, rel=1e-8)   # e^(ln 2 t)
    assert rows[1]["status"] == "error" and "non-finite" in rows[1]["message"]
    code = main(["sweep", str(path), "--t-end", "1", "--set", "k=2,-1", "--csv", str(tmp_path / "t.csv"),
                 "--quiet", "--jobs", "1"])
    assert code == 3
    assert [row["status"] for row in read_rows(tmp_path / "t.csv")] == ["completed", "error"]
    assert "2 runs: completed 1, error 1" in capsys.readouterr().out


def test_a_resumed_sweep_makes_only_the_runs_its_table_lacks(tmp_path):
    out = tmp_path / "t.csv"
    whole = sweep_model("thermostat", GRID, 3.0, out=out, jobs=2, progress=False)
    lines = out.read_text().splitlines(keepends=True)
    out.write_text("".join(lines[:3]) + lines[3][:10])   # two rows, and a third cut short as a kill leaves it
    kept = read_rows(out)
    assert [row["run"] for row in kept] == [0, 1]
    resumed = sweep_model("thermostat", GRID, 3.0, out=out, resume=True, jobs=2, progress=False)
    assert untimed(resumed) == untimed(whole)
    assert [row[TIMING] for row in resumed[:2]] == [row[TIMING] for row in kept]   # read back, not made again
    with open(out, newline="") as handle:
        assert [int(row["run"]) for row in csv.DictReader(handle)] == list(range(6))
    with pytest.raises(ValueError, match="holds a row of another sweep"):
        sweep_model("thermostat", {"a": [3.0, 4.0]}, 3.0, out=out, resume=True, progress=False)


@pytest.mark.parametrize("values, words", [
    ({"nope": [1.0]}, "not a parameter, state or discrete variable of 'thermostat'; parameters are"),
    ({"a": []}, "--set a gives no value"),
    ({}, "the sweep sets nothing"),
])
def test_what_no_run_could_take_is_refused_before_any_run(values, words):
    with pytest.raises(ValueError, match=words):
        sweep_model("thermostat", values, 1.0, progress=False)


def test_vector_states_and_constants_are_refused_with_what_to_sweep_instead(tmp_path):
    path = tmp_path / "m.yaml"
    path.write_text("constants: {C: 1.0}\nstates: [{w: 2}]\nparams: {k: 1.0}\n"
                    "modes: {a: {flow: {w: 'array([-k * w[0], C])'}}}\ninitial: {mode: a, state: {w: [1.0, 0.0]}}\n")
    with pytest.raises(ValueError, match=r"a vector state; sweep its components \(w_0, w_1\)"):
        sweep_model(str(path), {"w": [1.0]}, 1.0, progress=False)
    with pytest.raises(ValueError, match="a constant of the model"):
        sweep_model(str(path), {"C": [2.0]}, 1.0, progress=False)
    rows = sweep_model(str(path), {"w_0": [1.0, 2.0]}, 1.0, jobs=1, progress=False)
    assert [row["final_w_0"] for row in rows] == pytest.approx([math.exp(-1.0), 2 * math.exp(-1.0)], rel=1e-8)


def test_the_dask_backend_gives_the_rows_of_local_processes():
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as c:
        on_dask = sweep_model("thermostat", GRID, 2.0, dask=c.scheduler_address, progress=False)
    assert untimed(on_dask) == untimed(sweep_model("thermostat", GRID, 2.0, jobs=2, progress=False))
