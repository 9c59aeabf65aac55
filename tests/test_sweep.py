"""Sweeps keep what they have computed: a run that raises is a row, Ctrl-C keeps the finished rows."""

import csv
import math

import pytest

import vnav.study.sweep
from vnav.cli import main
from vnav.study.sweep import SweepInterrupted, sweep, untimed
from conftest import ROOT

FREE = str(ROOT / "tests" / "scenarios" / "free.yaml")
GAINS = [0.1, 0.3, 0.5]
RUN_ONE = vnav.study.sweep.run_one   # the tests patch vnav.study.sweep.run_one with the two below


def broken_at_03(scenario, strategy, params, hold, t_end):
    """run_one, except that the run with lambda_vs = 0.3 raises (the worker processes import this)."""
    if params["lambda_vs"] == 0.3:
        raise RuntimeError("the model function failed")
    return RUN_ONE(scenario, strategy, params, hold, t_end)


def interrupted_at_03(scenario, strategy, params, hold, t_end):
    """run_one, except that Ctrl-C arrives during the run with lambda_vs = 0.3."""
    if params["lambda_vs"] == 0.3:
        raise KeyboardInterrupt
    return RUN_ONE(scenario, strategy, params, hold, t_end)


def test_a_run_that_raises_is_a_row_with_its_message_and_the_other_runs_are_kept(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(vnav.study.sweep, "run_one", broken_at_03)
    out = tmp_path / "sweep.csv"
    code = main(["sweep", FREE, "--strategy", "vs", "--set", "lambda_vs=0.1,0.3,0.5", "--t-end", "3",
                 "--jobs", "2", "--csv", str(out), "--quiet"])
    assert code == 3   # a failed run fails the sweep, after the table is written
    rows = list(csv.DictReader(out.open()))
    assert [float(r["lambda_vs"]) for r in rows] == GAINS
    assert [r["status"] for r in rows] == ["timeout", "error", "timeout"]
    assert rows[1]["message"] == "RuntimeError: the model function failed" and rows[1]["t_final_s"] == ""
    assert rows[0]["message"] == "" and float(rows[2]["t_final_s"]) == 3.0
    # e_vs decays as exp(-lambda t): the rows kept are real runs of their own gains
    assert float(rows[2]["final_feature_error_px"]) < float(rows[0]["final_feature_error_px"])
    captured = capsys.readouterr()
    assert "error: free vs lambda_vs=0.3: RuntimeError: the model function failed" in captured.err
    # the summary counts the rows as the table has them
    assert "free vs: 0 of 3 succeed (timeout 2; error 1)" in captured.out.splitlines()


def test_ctrl_c_keeps_the_runs_that_had_finished_in_grid_order():
    with pytest.raises(SweepInterrupted) as stop:
        sweep([FREE], ["vs"], {"lambda_vs": GAINS}, t_end=3, jobs=1, progress=False, function=interrupted_at_03)
    # one worker runs the grid in order: 0.1 had finished when 0.3 was stopped; 0.5 may have run or not
    kept = [row["lambda_vs"] for row in stop.value.rows]
    assert kept in ([0.1], [0.1, 0.5]) and stop.value.total == 3
    assert all(row["status"] == "timeout" and row["t_final_s"] == 3.0 for row in stop.value.rows)
    assert str(stop.value) == f"interrupted: {len(kept)} of 3 runs had finished"


def test_ctrl_c_in_the_cli_writes_the_finished_rows_and_exits_130(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(vnav.study.sweep, "run_one", interrupted_at_03)
    out = tmp_path / "sweep.csv"
    code = main(["sweep", FREE, "--strategy", "vs", "--set", "lambda_vs=0.1,0.3,0.5", "--t-end", "3",
                 "--jobs", "1", "--csv", str(out), "--quiet"])
    assert code == 130
    rows = list(csv.DictReader(out.open()))
    assert [float(r["lambda_vs"]) for r in rows][:1] == [0.1] and "0.3" not in [r["lambda_vs"] for r in rows]
    assert "runs had finished; their rows are written" in capsys.readouterr().err


def test_a_bad_scenario_among_good_ones_stops_the_sweep_before_any_run(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(vnav.study.sweep, "run_one", lambda *a: (_ for _ in ()).throw(AssertionError("ran")))
    bad = tmp_path / "bad.yaml"
    bad.write_text(open(FREE).read().replace("distance: 2.0", "distance: far"))
    assert main(["sweep", FREE, str(bad), "--strategy", "vs", "--quiet"]) == 1
    err = capsys.readouterr().err
    assert f"{bad}:" in err and "distance" in err


def test_the_dask_backend_gives_the_rows_of_local_processes():
    distributed = pytest.importorskip("distributed")
    values = {"lambda_vs": [0.1, 0.3]}
    local = sweep([FREE], ["vs"], values, t_end=3, jobs=2, progress=False)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster:
        remote = sweep([FREE], ["vs"], values, t_end=3, dask=cluster.scheduler_address, progress=False,
                       function=broken_at_03)
    assert untimed(remote)[0] == untimed(local)[0]   # how long each took is the one field that may differ
    assert remote[0]["wall_s"] > 0 and local[0]["wall_s"] > 0
    assert remote[1]["status"] == "error" and remote[1]["message"] == "RuntimeError: the model function failed"
    assert math.isclose(local[1]["t_final_s"], 3.0)


def test_ctrl_c_from_the_terminal_exits_130_quietly_and_writes_what_had_finished(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    out = tmp_path / "sweep.csv"
    command = [sys.executable, "-m", "vnav.cli", "sweep", str(ROOT / "vnav" / "models" / "scenarios" / "test1.yaml"),
               "--strategy", "dynamical", "--set", "lambda_ca=0.6,1,2", "--t-end", "40", "--jobs", "1",
               "--csv", str(out)]
    # Ctrl-C reaches the whole foreground process group: the sweep and its worker processes
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT,
                               start_new_session=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    progress = b""
    while b"1/3" not in progress:   # the progress bar: the first run has finished
        chunk = os.read(process.stderr.fileno(), 4096)
        assert chunk, f"the sweep ended before its first run finished: {progress!r}"
        progress += chunk
    os.killpg(process.pid, signal.SIGINT)
    _, err = process.communicate(timeout=120)
    err = err.decode()
    assert process.returncode == 130, err
    assert "Traceback" not in err and "runs had finished; their rows are written" in err
    rows = list(csv.DictReader(out.open()))
    assert 1 <= len(rows) < 3 and float(rows[0]["lambda_ca"]) == 0.6
    assert all(r["status"] == "timeout" and float(r["t_final_s"]) == 40.0 for r in rows)


def test_the_rows_do_not_depend_on_the_number_of_worker_processes():
    values = {"lambda_vs": GAINS}
    one = sweep([FREE], ["vs", "dynamical"], values, t_end=3, jobs=1, progress=False)
    default = sweep([FREE], ["vs", "dynamical"], values, t_end=3, progress=False)   # every processor
    assert untimed(one) == untimed(default) and [r["lambda_vs"] for r in one] == GAINS * 2


@pytest.mark.parametrize("jobs", ["0", "-2", "two"])
def test_a_jobs_count_that_is_not_a_whole_number_above_0_is_a_usage_error(jobs, capsys):
    with pytest.raises(SystemExit) as stop:
        main(["sweep", FREE, "--jobs", jobs])
    assert stop.value.code == 2
    assert f"--jobs expects a whole number of processes >= 1, got '{jobs}'" in capsys.readouterr().err


def test_a_sweep_with_the_sonar_ring_over_seeds_repeats_a_seed_exactly_and_varies_with_it(tmp_path, capsys):
    """`vnav sweep --sonar 0.01 --set seed=0,1,0`: the noise draws follow the seed (the same seed gives the
    same row, to the last digit; another seed another run), and the rows say they used the ring."""
    out = tmp_path / "seeds.csv"
    assert main(["sweep", str(ROOT / "vnav" / "models" / "scenarios" / "test1.yaml"), "--sonar", "0.01", "--set", "seed=0,1,0",
                 "--t-end", "15", "--quiet", "--jobs", "2", "--csv", str(out)]) == 0
    first, other, again = list(csv.DictReader(out.open()))
    assert "test1 dynamical: 0 of 3 succeed (timeout 3)" in capsys.readouterr().out
    assert [first.pop("run"), other["run"], again.pop("run")] == ["0", "1", "2"]   # the grid's order
    first.pop("wall_s"), again.pop("wall_s")   # how long each took: the one field that may differ
    assert first == again and first["sensing"] == "sonar" and float(first["sonar_noise_m"]) == 0.01
    assert float(first["sonar_margin_m"]) == 0.03   # 3 sigma (vnav.runner.sonar_margin)
    assert first["min_clearance_m"] != other["min_clearance_m"]


def test_a_sweep_of_more_runs_than_max_runs_is_refused_before_its_values_are_made(monkeypatch, capsys):
    """--set lambda_vs=1e-9:1:1e-9 built a billion values (all the memory) before anything said no."""
    monkeypatch.setattr(vnav.study.sweep, "run_one", lambda *a: (_ for _ in ()).throw(AssertionError("ran")))
    with pytest.raises(SystemExit) as usage:
        main(["sweep", FREE, "--strategy", "vs", "--set", "lambda_vs=1e-9:1:1e-9", "--quiet"])
    assert usage.value.code == 2 and "the range '1e-9:1:1e-9' holds 999,999,999 values" in capsys.readouterr().err
    # each range allowed, their product not: 2 strategies x 1000 x 100 runs
    assert main(["sweep", FREE, "--strategy", "vs", "oa", "--set", "lambda_vs=0:1:0.001",
                 "--set", "tau_vs=1:101", "--quiet"]) == 2
    assert (f"the sweep would make 200,000 runs (1 scenarios x 2 strategies x 1000 lambda_vs x 100 tau_vs), "
            f"more than {vnav.study.sweep.MAX_RUNS:,}") in capsys.readouterr().err
    with pytest.raises(ValueError, match="would make 200,000 runs"):
        sweep([FREE], ["vs", "oa"], {"lambda_vs": [0.1] * 1000, "tau_vs": [1.0] * 100}, progress=False)


def test_a_sweep_of_no_run_is_refused(monkeypatch, capsys):
    """--set lambda_vs= (no value) made a sweep of 0 runs that exited 0 and wrote an empty table; sweep() with no
    scenario, strategy or value likewise."""
    monkeypatch.setattr(vnav.study.sweep, "run_one", lambda *a: (_ for _ in ()).throw(AssertionError("ran")))
    with pytest.raises(SystemExit) as usage:
        main(["sweep", FREE, "--strategy", "vs", "--set", "lambda_vs=", "--quiet"])
    assert usage.value.code == 2 and "--set lambda_vs= gives no value" in capsys.readouterr().err
    for scenarios, strategies, values, what in (([], ["vs"], {}, "scenario"), ([FREE], [], {}, "strategy"),
                                                ([FREE], ["vs"], {"tau_vs": []}, "value of 'tau_vs'")):
        with pytest.raises(ValueError, match=f"the sweep has no {what}: give at least one"):
            sweep(scenarios, strategies, values, progress=False)


def test_a_sweep_writes_its_table_as_parquet_with_the_rows_of_its_csv(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    from hybrid.rowlog import read_rows
    csv_out, parquet_out = tmp_path / "t.csv", tmp_path / "t.parquet"
    assert main(["sweep", FREE, "--strategy", "vs", "--set", "lambda_vs=0.1,0.3", "--t-end", "3", "--quiet",
                 "--jobs", "1", "--csv", str(csv_out), "--parquet", str(parquet_out)]) == 0
    table = pq.read_table(parquet_out).to_pylist()
    rows = read_rows(csv_out)
    assert len(table) == len(rows) == 2
    for got, expected in zip(table, rows):
        expected.pop("run")
        assert {k: got[k] for k in expected} == expected   # every column, to the last digit
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_parquet_without_pyarrow_is_refused_before_any_run(monkeypatch):
    import vnav.study.sweep as module
    monkeypatch.setattr(module, "parquet_problem", lambda: "Parquet tables need pyarrow")
    monkeypatch.setattr(module, "check", lambda *a: (_ for _ in ()).throw(AssertionError("went on")))
    with pytest.raises(ValueError, match="parquet=t.parquet: Parquet tables need pyarrow"):
        sweep([FREE], ["vs"], {}, parquet="t.parquet", progress=False)
