"""Hostile and impatient input: nothing escapes the output folder, nothing half-written, nothing unbounded,
no traceback, and exit codes that say what happened (issue "Reliability")."""

import json
import os
import signal
import threading

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from hybrid import Interrupted, ModelError, load_model, simulate
from hybrid.errors import MESSAGE_CHARS, elide
from hybrid.outputs import atomic_path, in_folder, is_file_name, write_or_rescue, write_text
from conftest import MODELS, ROOT, untimed_csv

TEST1 = MODELS / "scenarios" / "test1.yaml"
OSCILLATOR = "states: [x, v]\nmodes: {a: {flow: {x: v, v: -x}}}\ninitial: {mode: a, state: {x: 1, v: 0}}\n"


# -- files: atomic, and never outside the folder given ------------------------------------------------------------

def test_an_atomic_write_that_fails_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "out.json"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as temporary:
            temporary.write_text("half of the new")
            raise RuntimeError("disk full, or Ctrl-C")
    assert target.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["out.json"]
    write_text(target, "new")
    assert target.read_text() == "new" and sorted(p.name for p in tmp_path.iterdir()) == ["out.json"]


def test_an_atomic_write_gives_the_permissions_of_a_plain_one(tmp_path):
    (tmp_path / "plain").write_text("x")
    write_text(tmp_path / "atomic", "x")
    assert (tmp_path / "atomic").stat().st_mode == (tmp_path / "plain").stat().st_mode


def test_a_writer_interrupted_half_way_leaves_the_previous_output(tmp_path):
    target = tmp_path / "m.json"
    target.write_text('{"complete": true}')

    def half(path):
        path.write_text('{"compl')
        raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        write_or_rescue("--json", target, half)
    assert json.loads(target.read_text()) == {"complete": True}


@pytest.mark.parametrize("name", ["/elsewhere/escape", "../up", "a/b", ".hidden", "", "x" * 200, "a\nb"])
def test_a_name_that_would_leave_the_output_folder_is_refused(tmp_path, name):
    assert not is_file_name(name)
    with pytest.raises(ValueError, match="cannot name a file"):
        in_folder(tmp_path, f"{name}")


def test_a_scenario_named_like_a_path_is_located_at_its_name(tmp_path, capsys):
    from vnav.cli import main
    bad = tmp_path / "s.yaml"
    bad.write_text(TEST1.read_text().replace("name: test1", "name: '/elsewhere/escape'"))
    assert main(["run", str(bad), "--plots", str(tmp_path / "figs"), "--t-end", "0.5"]) == 1
    err = capsys.readouterr().err
    assert f"{bad}:1:7: the scenario: 'name' '/elsewhere/escape' names its figure files" in err
    assert not (tmp_path / "figs").exists()


# -- numbers past the floats, long values, degenerate geometry -----------------------------------------------------

BIG = "1" + "0" * 400


def test_an_integer_past_the_floats_is_located_in_a_scenario_and_in_a_model(tmp_path):
    from vnav.scenario import load_scenario
    with pytest.raises(ModelError, match=r"s\.yaml:\d+:\d+: scenario: 't_end' must be a number, got 1000"):
        load_scenario("s.yaml", TEST1.read_text().replace("t_end: 200", f"t_end: {BIG}"))
    text = f"states: [x]\nparams: {{k: [1, {BIG}]}}\nmodes: {{a: {{flow: {{x: -x}}}}}}\ninitial: {{mode: a, state: {{x: 1}}}}\n"
    with pytest.raises(ModelError, match=r"m\.yaml:2:\d+: parameter 'k': an integer past the range of floats"):
        load_model("m.yaml", text=text)


def test_a_long_value_is_elided_in_the_message():
    text = ("states: [x]\nparams: {k: [" + ", ".join(["'a'"] * 100_000) + "]}\n"
            "modes: {a: {flow: {x: -x}}}\ninitial: {mode: a, state: {x: 1}}\n")
    with pytest.raises(ModelError) as info:
        load_model("m.yaml", text=text)
    assert all(len(line) <= MESSAGE_CHARS + 100 for line in info.value.lines)
    assert "characters)" in str(info.value)
    assert elide("x" * 10) == "'xxxxxxxxxx'" and elide(list(range(1000))).endswith("(4,890 characters)")


@pytest.mark.parametrize("setting, message", [
    ("focal_px=0", "'focal_px' is the focal length in pixels: at least 1"),
    ("focal_px=1e-300", "'focal_px' is the focal length in pixels: at least 1"),
    ("body_radius=-5", "'body_radius' must be >= 0"),
    ("d_plus=-1", "'d_plus' must be positive"),
    ("d_minus=0.6", "need d_minus < d_0 < d_plus"),
    ("Dx=0", "Dx must not be 0"),
    ("D_plus=400", "must be less than half the image width"),
    ("body_radius=2", "starts inside or touching obstacle 'O1'"),
    ("obstacles=1", "'obstacles': made from the scenario"),
])
def test_set_goes_through_the_scenarios_checks(setting, message, capsys):
    assert exit_of(["run", str(TEST1), "--t-end", "0.5", "--set", setting]) == 2
    assert message in capsys.readouterr().err


def exit_of(argv) -> int:
    """The exit code of ``vnav ARGV``, returned or raised by argparse (SystemExit)."""
    from vnav.cli import main
    try:
        return main(argv)
    except SystemExit as stop:
        return stop.code


def test_set_of_a_scenario_setting_is_checked_in_the_api_and_in_a_sweep():
    from vnav.runner import run
    from vnav.study.sweep import check
    with pytest.raises(ValueError, match="'camera_height' is the camera's height above the floor"):
        run(TEST1, "dynamical", t_end=0.1, params={"camera_height": -1})
    with pytest.raises(ValueError, match=r"test1\.yaml: --set d_minus=0\.6: envelopes\.distance_m"):
        check([TEST1], ["dynamical"], {"d_minus": [0.1, 0.6]})


def test_a_camera_that_sees_nothing_is_refused_at_load():
    from vnav.scenario import load_scenario
    with pytest.raises(ModelError, match="camera: 'focal_px' is the focal length in pixels: at least 1"):
        load_scenario("s.yaml", TEST1.read_text() + "camera: {focal_px: 1e-300}\n")


def test_a_set_geometry_reaches_the_metrics():
    """--set body_radius moves the clearance the metrics report by the change of radius."""
    from vnav.study.metrics import run_metrics
    from vnav.runner import run
    clearances = []
    for radius in (0.25, 0.2):
        scenario, trace = run(TEST1, "dynamical", t_end=1.0, params={"body_radius": radius})
        assert scenario.geometry.body_radius == radius
        clearances.append(run_metrics(scenario, trace, "dynamical")["min_clearance_m"])
    assert clearances[1] - clearances[0] == pytest.approx(0.05, abs=2e-3)


def test_a_room_without_obstacles_has_no_clearance_not_a_stand_in(tmp_path):
    from vnav.study.metrics import run_metrics
    from vnav.runner import run
    text = TEST1.read_text().split("obstacles:")[0] + "envelopes:" + TEST1.read_text().split("envelopes:")[1]
    (tmp_path / "empty.yaml").write_text(text)
    scenario, trace = run(tmp_path / "empty.yaml", "dynamical", t_end=1.0)
    metrics = run_metrics(scenario, trace, "dynamical")
    assert metrics["min_clearance_m"] is None and metrics["collision"] is False


# -- bounded runs: steps, and Ctrl-C keeps the segment under way ---------------------------------------------------

def test_a_run_with_no_end_stops_at_max_steps_with_its_trace():
    m = load_model("osc.yaml", text=OSCILLATOR)
    trace = simulate(m, 1e300, max_steps=500)
    assert trace.status == "step_limit" and "max_steps=500" in trace.message
    assert len(trace.t) == 501 and trace.final_t > 10
    # the kept trace is the oscillator's: x = cos t
    assert trace.final_state["x"] == pytest.approx(np.cos(trace.final_t), abs=1e-6)


def test_a_stiff_flow_under_an_explicit_method_stops_at_max_steps_and_says_what_to_try():
    m = load_model("stiff.yaml", text="states: [x]\nmodes: {a: {flow: {x: '-1e9*(x - cos(t))'}}}\n"
                                      "initial: {mode: a, state: {x: 1}}\n")
    trace = simulate(m, 10.0, max_steps=300)
    assert trace.status == "step_limit" and "Radau" in trace.message and trace.final_t < 10.0
    assert simulate(m, 10.0, method="Radau", max_steps=300).status == "completed"


def test_max_steps_is_checked():
    from hybrid import SimulationError
    m = load_model("osc.yaml", text=OSCILLATOR)
    with pytest.raises(SimulationError, match="max_steps must be a whole number >= 1"):
        simulate(m, 1.0, max_steps=0)


def test_ctrl_c_in_a_long_single_segment_keeps_it_up_to_the_last_step(monkeypatch):
    """A one-mode run is one segment: Ctrl-C after half a second kept only t = 0; now it keeps every step."""
    m = load_model("osc.yaml", text=OSCILLATOR)
    # Ctrl-C raises KeyboardInterrupt here whatever this process inherited (a background job ignores SIGINT)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(Interrupted) as info:
            simulate(m, 1e300, max_steps=2_000_000)
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    trace = info.value.trace
    assert trace.status == "interrupted" and len(trace.t) > 10 and trace.final_t > 1.0
    assert np.allclose(trace.x[:, 0], np.cos(trace.t), atol=1e-6)


def test_hybrid_simulate_exits_3_for_a_fault_and_0_for_an_outcome(tmp_path):
    from hybrid.cli import main
    path = tmp_path / "osc.yaml"
    path.write_text(OSCILLATOR)
    assert main(["simulate", str(path), "--t-end", "1e300", "--max-steps", "50", "--json", str(tmp_path / "r.json")]) == 3
    assert json.loads((tmp_path / "r.json").read_text())["status"] == "step_limit"
    assert main(["simulate", str(path), "--t-end", "1"]) == 0


def test_vnav_run_exits_4_for_a_mission_that_did_not_succeed(tmp_path):
    from vnav.cli import main
    out = tmp_path / "m.json"
    assert main(["run", str(TEST1), "--t-end", "1", "--json", str(out)]) == 4
    assert json.loads(out.read_text())["status"] == "timeout"


# -- sweeps: rows streamed, SIGKILL loses only the runs under way, --resume completes the same table --------------

SWEEP = [str(ROOT / "tests" / "scenarios" / "free.yaml"), "--strategy", "vs", "--set",
         "lambda_vs=0.1:1.1:0.01", "--t-end", "0.5", "--jobs", "2", "--quiet"]


def _default_signals() -> None:
    """In a child: SIGINT as a terminal gives it (a background job's children inherit it ignored, and Python
    then installs no KeyboardInterrupt for it)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _sweep_process(csv_path, *extra):
    import subprocess
    import sys
    return subprocess.Popen([sys.executable, "-m", "vnav.cli", "sweep", *SWEEP, "--csv", str(csv_path), *extra],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, preexec_fn=_default_signals)


def _children(pid: int) -> list[int]:
    try:
        return [int(c) for c in open(f"/proc/{pid}/task/{pid}/children").read().split()]
    except OSError:   # not Linux: the orphan check is skipped
        return []


def _alive(pid: int) -> bool:
    try:
        return "State:\tZ" not in open(f"/proc/{pid}/status").read()
    except OSError:
        return False


def test_a_sweep_killed_at_a_random_point_and_resumed_gives_the_uninterrupted_table(tmp_path):
    import random
    import time
    whole = tmp_path / "whole.csv"
    assert _sweep_process(whole).wait(timeout=120) == 0
    expected = whole.read_text()
    assert len(expected.splitlines()) == 101
    point = random.randint(1, 90)   # rows written when the sweep is killed
    cut = tmp_path / "cut.csv"
    process = _sweep_process(cut)
    workers, deadline = [], time.monotonic() + 120
    while process.poll() is None and time.monotonic() < deadline:
        workers = _children(process.pid) or workers
        if cut.exists() and len(cut.read_text().splitlines()) > point:
            break
        time.sleep(0.005)
    process.kill()
    process.wait()
    kept = cut.read_text()
    assert kept.splitlines()[0] == expected.splitlines()[0], point   # a header, then whole rows
    # no worker outlives its parent by more than a second or so
    deadline = time.monotonic() + 5
    while any(_alive(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(_alive(w) for w in workers), (point, workers)
    resumed = _sweep_process(cut, "--resume")
    assert resumed.wait(timeout=120) == 0, resumed.stderr.read().decode()
    assert untimed_csv(cut.read_text()) == untimed_csv(expected), point
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]   # no temporary left


def test_a_resume_of_another_sweeps_table_is_refused_naming_the_row(tmp_path, capsys):
    from vnav.cli import main
    out = tmp_path / "t.csv"
    base = [str(ROOT / "tests" / "scenarios" / "free.yaml"), "--strategy", "vs", "--t-end", "0.3",
            "--jobs", "1", "--quiet", "--csv", str(out)]
    assert main(["sweep", *base, "--set", "lambda_vs=0.1,0.2"]) == 0
    assert main(["sweep", *base, "--set", "lambda_vs=0.3,0.2", "--resume"]) == 2
    assert "holds a row of another sweep (run 0" in capsys.readouterr().err
    assert exit_of(["sweep", *base[:-2], "--set", "lambda_vs=0.1", "--resume"]) == 2


def test_a_row_cut_short_by_a_kill_is_dropped_when_read_back(tmp_path):
    from hybrid.rowlog import RowLog, read_rows
    log = RowLog(tmp_path / "t.csv", ["a", "b"])
    log.add(0, {"a": 1.5, "b": "x"})
    log.add(1, {"a": 2.0, "b": None})
    log.close()
    text = (tmp_path / "t.csv").read_text()
    (tmp_path / "t.csv").write_text(text + "2,3.2")   # a kill while the third row was written
    assert read_rows(tmp_path / "t.csv") == [{"run": 0, "a": 1.5, "b": "x"}, {"run": 1, "a": 2.0, "b": None}]


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_sweep_stopped_by_a_signal_exits_130_promptly_with_its_rows_in_grid_order(tmp_path, signum):
    import time
    out = tmp_path / "t.csv"
    process = _sweep_process(out)
    deadline = time.monotonic() + 120
    while not (out.exists() and len(out.read_text().splitlines()) > 5) and time.monotonic() < deadline:
        time.sleep(0.005)
    sent = time.monotonic()
    process.send_signal(signum)
    assert process.wait(timeout=10) == 130
    assert time.monotonic() - sent < 2.0
    err = process.stderr.read().decode()
    assert "Traceback" not in err and "--resume makes the others" in err
    runs = [int(line.split(",")[0]) for line in out.read_text().splitlines()[1:]]
    assert runs == sorted(runs) and len(runs) >= 5


def test_ctrl_c_during_the_metrics_keeps_the_runs_events_and_exits_130(tmp_path, monkeypatch, capsys):
    import vnav.study.metrics
    from vnav.cli import main

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt
    monkeypatch.setattr(vnav.study.metrics, "run_metrics", interrupted)
    events = tmp_path / "e.json"
    assert main(["run", str(TEST1), "--t-end", "1", "--json", str(tmp_path / "m.json"), "--events", str(events)]) == 130
    assert json.loads(events.read_text())["final"]["t"] == 1.0 and not (tmp_path / "m.json").exists()
    assert "interrupted while computing the metrics" in capsys.readouterr().err


def test_a_study_pool_keeps_each_finished_run_and_resumes_from_them(tmp_path):
    from vnav.study.pool import StudyPool, finished_runs
    with StudyPool(1, store=tmp_path / "runs") as pool:
        first = list(pool.results(os.getpid, [(), ()]))   # one call, asked twice, made once
    assert pool.submitted == 1 and finished_runs(tmp_path) == 1 and first[0] == first[1] != os.getpid()
    with StudyPool(1, store=tmp_path / "runs", resume=True) as pool:
        again = list(pool.results(os.getpid, [()]))
    assert pool.submitted == 0 and pool.reused == 1 and again == first[:1]   # read back, not made: the old pid
    with StudyPool(1, store=tmp_path / "runs") as pool:   # without resume the old runs are dropped
        assert pool.submitted == 0 and finished_runs(tmp_path) == 0
        assert list(pool.results(os.getpid, [()])) != first[:1]


def test_vnav_reproduce_stopped_by_ctrl_c_exits_promptly_and_says_how_to_resume(tmp_path):
    import subprocess
    import sys
    import time
    from vnav.study.pool import finished_runs
    process = subprocess.Popen([sys.executable, "-m", "vnav.cli", "reproduce", "--out", str(tmp_path), "--quiet",
                                "--jobs", "2"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                               preexec_fn=_default_signals)
    deadline = time.monotonic() + 120
    while finished_runs(tmp_path) < 1 and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.05)
    sent = time.monotonic()
    process.send_signal(signal.SIGINT)
    assert process.wait(timeout=30) == 130
    assert time.monotonic() - sent < 3.0
    err = process.stderr.read().decode()
    assert "Traceback" not in err and f"vnav reproduce --out {tmp_path} --resume" in err, err
    kept = finished_runs(tmp_path)
    time.sleep(1.0)   # no worker goes on writing once the command has exited
    assert finished_runs(tmp_path) == kept >= 1
    assert not list(tmp_path.glob("**/.*part*"))


# -- the trust boundary: registered model functions only, names that are identifiers ------------------------------

def _model(flow: str, extra: str = "") -> str:
    return (f"states: [x]\n{extra}modes:\n  a:\n    flow: {flow}\ninitial: {{mode: a, state: {{x: 1}}}}\n")


def test_a_function_of_a_trusted_package_that_is_not_a_model_function_is_refused():
    """``flow: 'vnav.cli:main'`` ran vnav's command line from a model, and its SystemExit ended the run."""
    with pytest.raises(ModelError, match=r"m\.yaml:4:11: mode 'a' flow: vnav\.cli:main is not a model function"):
        load_model("m.yaml", text=_model("'vnav.cli:main'"))
    with pytest.raises(ModelError, match="os:system"):
        load_model("m.yaml", text=_model("'os:system'"), allow_modules=["os"])
    load_model("m.yaml", text=_model("{x: -x}", "signals: {s: 'vnav.model:clearance'}\n"))   # registered


def test_a_mock_that_answers_every_attribute_is_not_a_model_function():
    from unittest.mock import MagicMock
    from hybrid.expressions import is_model_function
    assert not is_model_function(MagicMock()) and not is_model_function(print)


@pytest.mark.parametrize("name", ["'--csv=out.csv'", "'a b'", "class", "_hidden", "'1x'"])
def test_signal_and_output_names_are_identifiers(name):
    with pytest.raises(ModelError, match="is not a valid name"):
        load_model("m.yaml", text=_model("{x: -x}", f"signals: {{{name}: x}}\n"))
    text = "states: [x]\nmodes:\n  a:\n    flow: {x: -x}\n    outputs: {" + name + ": x}\ninitial: {mode: a, state: {x: 1}}\n"
    with pytest.raises(ModelError, match="is not a valid name"):
        load_model("m.yaml", text=text)


# -- bounded resources: powers of any type, expression sizes, aliases of long texts --------------------------------

@pytest.mark.filterwarnings("ignore:overflow encountered in power:RuntimeWarning")   # the overflow is the point
def test_an_integer_power_of_an_array_of_python_integers_overflows_at_once_instead_of_growing():
    """``array(int(1e20))`` was an array of Python integers, and its power an exact integer growing without end."""
    import time
    from hybrid.expressions import _array
    assert _array(int(1e20)).dtype == float and _array([1, 2]).dtype.kind == "i"
    m = load_model("m.yaml", text=_model("{x: 'float(array(int(1e20)) ** (10**9)) * 0'}"))
    start = time.perf_counter()
    trace = simulate(m, 1.0)
    assert trace.status == "error" and "non-finite" in trace.message   # inf * 0, at once
    assert time.perf_counter() - start < 5


def test_an_expression_too_long_or_too_large_is_refused_naming_the_limit():
    import time
    big = "[" + ", ".join(["1"] * 200_000) + "][0]"
    start = time.perf_counter()
    with pytest.raises(ModelError, match="MAX_EXPRESSION_CHARS = 20,000"):
        load_model("m.yaml", text=_model(f"{{x: '{big}'}}"))
    assert time.perf_counter() - start < 5
    many = "max(" + ", ".join(["x"] * 3000) + ")"   # 9k characters, more than 5,000 nodes
    with pytest.raises(ModelError, match="MAX_EXPRESSION_NODES = 5,000"):
        load_model("m.yaml", text=_model(f"{{x: '{many}'}}"))


def test_aliases_of_a_long_expression_cost_its_length_at_each_use():
    import time
    long = " + ".join(["x"] * 1000)   # 4k characters, allowed alone
    uses = ", ".join(f"s{i}: *e" for i in range(600))
    text = (f"states: [x]\ndescription: {{e: &e '{long}'}}\nsignals: {{{uses}}}\n"
            f"modes: {{a: {{flow: {{x: -x}}}}}}\ninitial: {{mode: a, state: {{x: 1}}}}\n")
    start = time.perf_counter()
    with pytest.raises(ModelError, match="field 'signals' stands, through YAML aliases"):
        load_model("m.yaml", text=text)
    assert time.perf_counter() - start < 5


# -- floods: a repeated warning or error is counted, not repeated --------------------------------------------------

def test_a_thousand_close_obstacles_give_a_few_warnings_and_a_count():
    import warnings as w
    from vnav.scenario import SHOWN_WARNINGS, ScenarioWarning, load_scenario
    n = 200
    obstacles = "".join(f"  - {{x: {3 + 0.005 * i}, y: {3 + 0.01 * (i % 7)}, radius: 0.001, height: 0.1}}\n"
                        for i in range(n))
    text = TEST1.read_text().split("obstacles:")[0] + "obstacles:\n" + obstacles + "t_end: 10\n"
    with w.catch_warnings(record=True) as caught:
        w.simplefilter("always")
        load_scenario("s.yaml", text)
    close = [str(c.message) for c in caught if issubclass(c.category, ScenarioWarning)]
    pairs = n * (n - 1) // 2   # every pair is closer than 2 d+
    assert len(close) == SHOWN_WARNINGS + 1
    assert close[-1] == f"... and {pairs - SHOWN_WARNINGS:,} more pairs of obstacles closer than 2 d+ ({pairs:,} in all)"


def test_a_model_with_hundreds_of_errors_shows_fifty_and_counts_the_rest():
    from hybrid.errors import SHOWN_PROBLEMS
    signals = ", ".join(f"s{i}: 'y{i}'" for i in range(300))   # each reads an undefined name
    with pytest.raises(ModelError) as info:
        load_model("m.yaml", text=_model("{x: -x}", f"signals: {{{signals}}}\n"))
    lines = info.value.lines
    assert len(lines) == SHOWN_PROBLEMS + 1 and lines[-1] == "m.yaml: ... and 250 more problems (300 in all)"
    assert len(info.value.diagnostics) == 300   # all of them kept for code that reads them


# -- minor: merge keys, nested lists, a far t_end ------------------------------------------------------------------

def test_a_merge_key_is_overridden_by_the_mappings_own_key_and_a_true_duplicate_is_still_refused():
    text = ("states: [x]\nparams:\n  <<: {k: 1, j: 2}\n  k: 3\n"
            "modes: {a: {flow: {x: -k*x}}}\ninitial: {mode: a, state: {x: 1}}\n")
    assert load_model("m.yaml", text=text).params == {"k": 3.0, "j": 2.0}   # YAML: the mapping's own key wins
    with pytest.raises(ModelError, match=r"m\.yaml:3:16: duplicate key 'k' \(first at line 3\)"):
        load_model("m.yaml", text="states: [x]\nmodes: {a: {flow: {x: -x}}}\nparams: {k: 1, k: 2}\n"
                                  "initial: {mode: a, state: {x: 1}}\n")


def test_a_nested_list_for_a_list_parameter_is_refused():
    from hybrid import SimulationError
    m = load_model("m.yaml", text=_model("{x: -x}", "params: {E: [1, 2]}\n"))
    with pytest.raises(SimulationError, match="'E' is a flat list of numbers, got a nested list"):
        simulate(m, 1.0, params={"E": [[1], [2]]})


def test_a_scenarios_far_t_end_is_located_at_its_field_and_the_engines_message_names_t_end():
    from hybrid import SimulationError
    from vnav.scenario import load_scenario
    with pytest.raises(ModelError, match=r"s\.yaml:\d+:8: scenario: 't_end' is 1e\+300 s, more than 36,000 s"):
        load_scenario("s.yaml", TEST1.read_text().replace("t_end: 200", "t_end: 1e300"))
    m = load_model("osc.yaml", text=OSCILLATOR)
    with pytest.raises(SimulationError, match=r"a shorter run \(t_end at most 1e\+06 s after t0\)"):
        simulate(m, 1e300, max_step=1.0)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_hybrid_simulate_stopped_by_a_signal_at_a_random_point_writes_the_run_up_to_it(tmp_path, signum):
    import random
    import subprocess
    import sys
    import time
    (tmp_path / "osc.yaml").write_text(OSCILLATOR)
    out = tmp_path / "run.json"
    process = subprocess.Popen([sys.executable, "-m", "hybrid.cli", "simulate", str(tmp_path / "osc.yaml"),
                                "--t-end", "1e300", "--json", str(out), "--csv",
                                str(tmp_path / "run.csv"), "--progress"], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, preexec_fn=_default_signals)
    seen = b""
    while b"osc" not in seen:   # the progress bar: past the start-up (slow on a loaded machine), the run under way
        seen += process.stderr.read1(1024)
    time.sleep(1.0 + random.random())   # somewhere in the run
    process.send_signal(signum)
    assert process.wait(timeout=10) == 130, process.stderr.read().decode()
    run = json.loads(out.read_text())
    assert run["status"] == "interrupted" and run["final"]["t"] > 1.0 and run["samples"] > 10
    x = run["final"]["state"]["x"]
    assert x == pytest.approx(np.cos(run["final"]["t"]), abs=1e-6)   # the run kept is the oscillator's
    rows = (tmp_path / "run.csv").read_text().splitlines()
    assert len(rows) == run["samples"] + 1 and "Traceback" not in (seen + process.stderr.read()).decode()


def test_vnav_run_stopped_by_sigterm_writes_the_metrics_of_the_run_up_to_it(tmp_path):
    import random
    import subprocess
    import sys
    import time
    out = tmp_path / "m.json"
    # the 100 ms hold: a mission of about two seconds here (continuous control took 0.6 s, and the signal then
    # came during the metrics: see the test below)
    process = subprocess.Popen([sys.executable, "-m", "vnav.cli", "run", str(TEST1), "--json", str(out),
                                "--hold", "0.1", "--progress"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               preexec_fn=_default_signals)
    seen = b""
    while b"vnav_dynamical" not in seen:   # the progress bar: the run is under way
        seen += process.stderr.read1(1024)
    time.sleep(0.1 + 0.5 * random.random())
    process.send_signal(signal.SIGTERM)
    assert process.wait(timeout=20) == 130
    metrics = json.loads(out.read_text())
    assert metrics["status"] == "interrupted" and metrics["success"] is False and metrics["t_final_s"] > 0


def test_a_worker_stopped_with_sigterm_while_writing_leaves_no_half_file(tmp_path):
    """A study's Ctrl-C terminates its workers; one that was writing a figure left its temporary beside the
    finished files (SIGTERM killed it before atomic_path could remove it).  Now the worker removes what it is
    writing and ends at once."""
    import subprocess
    import sys
    code = ("import os, sys, time\nfrom pathlib import Path\nfrom hybrid.sweep import worker_setup\n"
            "from hybrid.outputs import atomic_path\nworker_setup(os.getppid())\n"
            "with atomic_path(Path(sys.argv[1])) as tmp:\n    tmp.write_text('half')\n"
            "    print('writing', flush=True)\n    time.sleep(60)\n")
    process = subprocess.Popen([sys.executable, "-c", code, str(tmp_path / "figure.png")], stdout=subprocess.PIPE,
                               preexec_fn=_default_signals)
    assert process.stdout.readline() == b"writing\n"
    assert [p.name.startswith(".figure.") for p in tmp_path.iterdir()] == [True]   # the temporary, being written
    process.send_signal(signal.SIGTERM)
    assert process.wait(timeout=10) == 128 + signal.SIGTERM
    assert list(tmp_path.iterdir()) == []


def test_an_interrupt_after_the_run_still_writes_its_metrics(tmp_path, monkeypatch, capsys):
    """Ctrl-C or SIGTERM once the mission was over, while its metrics were computed, lost them (the JSON was
    not written).  The metrics are finished all the same and written, the exit code is 130; a second
    interrupt stops without them."""
    import vnav.study.metrics
    from vnav.cli import main
    real, calls = vnav.study.metrics.run_metrics, []

    def interrupted_once(*args):
        calls.append(1)
        if len(calls) == 1:
            raise KeyboardInterrupt
        return real(*args)
    monkeypatch.setattr(vnav.study.metrics, "run_metrics", interrupted_once)
    out = tmp_path / "m.json"
    assert main(["run", str(TEST1), "--t-end", "3", "--json", str(out), "--plots", str(tmp_path / "f")]) == 130
    metrics = json.loads(out.read_text())
    assert metrics["status"] == "timeout" and metrics["t_final_s"] == 3.0 and len(calls) == 2
    assert "finishing its metrics" in capsys.readouterr().err and not (tmp_path / "f").exists()
    monkeypatch.setattr(vnav.study.metrics, "run_metrics", lambda *a: (_ for _ in ()).throw(KeyboardInterrupt))
    out.unlink()
    assert main(["run", str(TEST1), "--t-end", "3", "--json", str(out)]) == 130
    assert not out.exists() and "interrupted while computing the metrics" in capsys.readouterr().err


def test_a_clock_that_would_tick_past_max_events_is_refused_before_the_run():
    """``every: 1e-6`` over 3 s took 137 s and 751 MB before max_events stopped it."""
    import time
    from hybrid import SimulationError
    text = ("states: [x]\ndiscrete: {n: 0}\nmodes: {a: {flow: {x: '1'}}}\n"
            "transitions: [{name: tick, from: a, to: a, every: 1.0e-6, reset: {n: n + 1}}]\n"
            "initial: {mode: a, state: {x: 0}}\n")
    m = load_model("m.yaml", text=text)
    start = time.perf_counter()
    with pytest.raises(SimulationError, match=r"'tick': every 1e-06 s over a run of 3 s ticks 3,000,000 times"):
        simulate(m, 3.0)
    assert time.perf_counter() - start < 1.0
    assert simulate(m, 1e-3).final_discrete["n"] in (999, 1000)   # a run within the limit ticks as before


def test_the_limits_table_is_the_codes():
    """docs/framework.md quotes each limit: the numbers there are the ones the code holds."""
    import importlib
    import re
    text = (ROOT / "docs" / "framework.md").read_text()
    rows = re.findall(r"^\| `([\w.]+)` \| (\d+) \|", text, flags=re.M)
    assert len(rows) >= 10
    for dotted, value in rows:
        parts = dotted.split(".")
        for split in range(len(parts) - 1, 0, -1):   # the longest importable prefix, then attributes
            try:
                target = importlib.import_module(".".join(parts[:split]))
                break
            except ImportError:
                continue
        for attribute in parts[split:]:   # a dataclass's field: its default, a class attribute
            target = getattr(target, attribute)
        assert target == int(value), (dotted, target, value)


def test_a_new_sweep_replaces_an_old_table_at_its_start_not_at_its_end(tmp_path):
    """An old out.csv stood, with nothing to say it was stale, until the new sweep ended (or for good)."""
    from hybrid.rowlog import RUN, RowLog, read_rows
    out = tmp_path / "t.csv"
    out.write_text("run,scenario\n0,an old sweep\n")
    log = RowLog(out, ["scenario"])
    assert read_rows(out) == [] and out.read_text().splitlines() == [f"{RUN},scenario"]
    log.close()


def test_an_obstacle_hiding_the_landmark_at_the_start_is_located_naming_the_corners():
    """A 0.2 m crate hiding the lowest corner at the start: both strategies stopped at t = 0 with no word."""
    from vnav.scenario import load_scenario
    text = TEST1.read_text().replace("{name: O1, x: 2.0, y: 0.55, radius: 0.3, height: 0.1}",
                                     "{name: crate, x: 3.0, y: 0.0, radius: 0.2, height: 0.2}")
    with pytest.raises(ModelError) as info:
        load_scenario("s.yaml", text)
    (line,) = [line for line in info.value.lines if "crate" in line]
    assert line.startswith("s.yaml:12:5: obstacle 'crate' (0.2 m tall) stands between the camera and the landmark")
    assert "hides corner" in line and "allow_hidden_start" in line
    load_scenario("s.yaml", text + "allow_hidden_start: true\n")   # asked for: it loads


def test_a_run_through_an_obstacle_says_collision_in_its_status_as_in_its_flag():
    """`vnav run ... --strategy vs` printed 'timeout ... clearance=-0.231m' while its JSON said collision: true."""
    from vnav.study.metrics import run_metrics
    from vnav.runner import run
    scenario, trace = run("test1", "vs", t_end=30)
    metrics = run_metrics(scenario, trace, "vs")
    assert metrics["min_clearance_m"] < 0 and metrics["collision"] is True
    assert metrics["status"] == "collision" and metrics["engine_status"] == "completed"
    assert exit_of(["run", "test1", "--strategy", "vs", "--t-end", "30"]) == 4


def test_the_figure_of_a_run_that_ended_at_t0_says_so():
    """A stop at t = 0 drew empty time axes from -0.04 to 0.04 s."""
    import matplotlib
    matplotlib.use("Agg")
    from vnav.study.plots import RunSamples, figure_run
    from vnav.runner import run
    scenario, trace = run(ROOT / "tests" / "scenarios" / "hidden.yaml", "dynamical")
    assert trace.final_t == 0.0 and trace.final_mode == "occlusion_stop"
    fig = figure_run(scenario, RunSamples.of(trace), "dynamical")
    for ax in fig.axes[1:]:
        assert [t.get_text() for t in ax.texts] == ["the run ended at t = 0 s\n(final mode: occlusion_stop)"]
        assert ax.get_xlim() == (-1.0, 1.0)
    __import__("matplotlib.pyplot").pyplot.close(fig)


# -- geometry by name: --set O1.x=..., landmark.y=... ------------------------------------------------------------

def test_an_obstacle_and_the_landmark_are_set_by_name_and_checked_as_the_file_is():
    from vnav.runner import run
    from vnav.scenario import load_scenario, with_settings
    base = load_scenario("test1")
    moved = with_settings(base, {"O1.x": 2.5, "O2.radius": 0.2, "landmark.y": 0.1})
    assert [(o.name, o.x, o.radius) for o in moved.obstacles] == [("O1", 2.5, 0.3), ("O2", 3.7, 0.2)]
    assert moved.landmark.y == 0.1 and base.obstacles[0].x == 2.0
    scenario, trace = run("test1", "dynamical", t_end=0.5, params={"O1.x": 2.5})
    assert scenario.obstacles[0].x == 2.5 and trace.params["obstacles"][0] == 2.5   # the model sees the move
    for values, message in (({"O9.x": 1.0}, "has no obstacle 'O9' (its obstacles: O1, O2"),
                            ({"O1.z": 1.0}, "an obstacle's fields are x, y, radius, height"),
                            ({"O1.radius": -1.0}, "'radius' must be positive"),
                            ({"O1.x": 0.0, "O1.y": 0.0}, "starts inside or touching obstacle 'O1'")):
        with pytest.raises(ValueError, match=message.replace("(", r"\(")):
            with_settings(base, values)


def test_a_sweep_over_an_obstacles_place_and_a_compare_with_it(tmp_path, capsys):
    import csv
    out = tmp_path / "t.csv"
    assert exit_of(["sweep", "test1", "--set", "O1.y=0.55,0.8", "--t-end", "1", "--jobs", "1", "--quiet",
                    "--csv", str(out)]) == 0
    rows = list(csv.DictReader(out.open()))
    assert [float(r["O1.y"]) for r in rows] == [0.55, 0.8]
    assert float(rows[1]["min_clearance_m"]) > float(rows[0]["min_clearance_m"])   # farther from the path
    assert exit_of(["compare", "test1", "--t-end", "1", "--set", "O1.y=0.8", "--json", str(tmp_path / "c.json")]) == 4
    assert all(row["set"] == {"O1.y": 0.8} for row in json.loads((tmp_path / "c.json").read_text()))
    assert exit_of(["sweep", "test1", "--set", "O7.y=1,2", "--t-end", "1", "--quiet"]) == 2
    assert "has no obstacle 'O7'" in capsys.readouterr().err


# -- JSON written an item per line -------------------------------------------------------------
_JSON_LEAVES = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(), st.booleans(), st.none(),
                         st.text(max_size=5))
_JSON_VALUES = st.recursive(_JSON_LEAVES, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.tuples(inner, inner),
    st.dictionaries(st.one_of(st.text(max_size=4), st.integers(), st.booleans()), inner, max_size=4)), max_leaves=20)


@settings(max_examples=300, deadline=None)
@given(_JSON_VALUES)
def test_json_with_lines_inline_reads_as_the_indented_json_and_is_it_when_nothing_is_inline(value):
    import math
    from hybrid.outputs import json_text

    def expected(v):   # what the plain indented writer gives: non-finite numbers as strings, tuples as lists
        if isinstance(v, float) and not math.isfinite(v):
            return "nan" if v != v else ("inf" if v > 0 else "-inf")
        if isinstance(v, dict):
            return {next(iter(json.loads(json.dumps({k: 0})))): expected(x) for k, x in v.items()}   # json's key
        return [expected(x) for x in v] if isinstance(v, (list, tuple)) else v

    full = json_text({"data": value})
    assert json.loads(full) == {"data": expected(value)}
    assert json_text({"data": value}, inline=50) == full
    for inline in (0, 1, 2):
        assert json.loads(json_text({"data": value}, inline=inline)) == json.loads(full)
