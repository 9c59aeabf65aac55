"""The vnav command on short runs."""

import json
import math

import numpy as np
import pytest

from PIL import Image

from vnav.cli import ANIMATION_FPS, ANIMATION_SPEEDUP, main
from vnav.runner import run as vnav_run
from conftest import MODELS, ROOT


def test_run_writes_metrics_figures_and_animation(tmp_path, capsys):
    out = tmp_path / "m.json"
    code = main(["run", str(MODELS / "scenarios" / "test2.yaml"), "--strategy", "dynamical", "--t-end", "6",
                 "--json", str(out), "--plots", str(tmp_path / "figs"), "--animate", str(tmp_path / "a.gif"),
                 "--events", str(tmp_path / "events.json")])
    assert code == 4   # the mission did not succeed: it timed out
    m = json.loads(out.read_text())
    assert m["status"] == "timeout" and m["t_final_s"] == 6.0
    assert (tmp_path / "figs" / "test2_dynamical.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "figs" / "test2_dynamical.svg").exists()
    gif = Image.open(tmp_path / "a.gif")
    step = ANIMATION_SPEEDUP / ANIMATION_FPS   # s of the run between two frames
    assert gif.n_frames == math.ceil(6 / step) + 1   # a frame every step, the end too
    assert gif.info["duration"] == 10 * round(100 / ANIMATION_FPS)   # to the hundredth of a second, the GIF's unit
    err = capsys.readouterr().err   # a bar over the frames: drawing them is the slow part of --animate
    assert "animation a.gif: 100%" in err and f"{gif.n_frames}/{gif.n_frames}" in err
    events = json.loads((tmp_path / "events.json").read_text())
    assert events["events"][0]["name"] == "begin" and events["final"]["mode"] in ("vs", "oa", "ca")


def test_the_animation_takes_its_frame_rate_and_speed_up_and_draws_each_controller_in_its_colour(tmp_path):
    from vnav.study.plots import COLORS
    gif_path = tmp_path / "a.gif"
    assert main(["run", "test1", "--strategy", "dynamical", "--t-end", "60", "--animate", str(gif_path),
                 "--fps", "5", "--speedup", "10", "--json", str(tmp_path / "m.json")]) == 4
    gif = Image.open(gif_path)
    assert gif.n_frames == 60 * 5 / 10 + 1 and gif.info["duration"] == 200
    seen = set()
    for k in range(gif.n_frames):   # the camera's cone is tinted with the colour of the controller in force
        gif.seek(k)
        pixels = np.asarray(gif.convert("RGB")).reshape(-1, 3).astype(int)
        for name in ("vs", "ca"):
            tint = 0.25 * np.array([int(COLORS[name][i:i + 2], 16) for i in (1, 3, 5)]) + 0.75 * 255
            if (np.abs(pixels - tint).max(axis=1) <= 12).sum() > 100:
                seen.add(name)
    switches = json.loads((tmp_path / "m.json").read_text())["switches"]
    assert "ca" in {s["to"] for s in switches} and seen == {"vs", "ca"}


def test_a_frame_rate_that_is_no_positive_number_is_a_usage_error(capsys):
    for bad in ("0", "-2", "nan", "x"):
        with pytest.raises(SystemExit) as stop:
            main(["run", "test1", "--animate", "a.gif", "--fps", bad])
        assert stop.value.code == 2 and "--fps must be a number > 0" in capsys.readouterr().err


def test_bad_scenario_exits_1_with_location(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text((MODELS / "scenarios" / "test1.yaml").read_text().replace("radius: 0.3", "radius: -0.3"))
    assert main(["run", str(bad)]) == 1
    err = capsys.readouterr().err
    assert f"{bad}:" in err and "'radius' must be positive" in err


def test_sweep_runs_the_grid_in_order(tmp_path):
    import csv
    out = tmp_path / "sweep.csv"
    scenario = str(ROOT / "tests" / "scenarios" / "free.yaml")
    assert main(["sweep", scenario, "--strategy", "vs", "--set", "lambda_vs=0.1,0.3", "--t-end", "10",
                 "--jobs", "2", "--csv", str(out), "--quiet"]) == 0
    rows = list(csv.DictReader(out.open()))
    assert [float(r["lambda_vs"]) for r in rows] == [0.1, 0.3]
    errors = [float(r["final_feature_error_px"]) for r in rows]
    # e_vs decays as exp(-lambda t): the faster gain ends closer to the goal
    assert errors[1] < errors[0]


def test_compare_runs_both_strategies(tmp_path):
    out = tmp_path / "both.json"
    assert main(["compare", str(MODELS / "scenarios" / "test1.yaml"), "--t-end", "5", "--json", str(out),
                 "--plots", str(tmp_path)]) == 4  # a short run: timeout, exit 4
    table = json.loads(out.read_text())
    assert [m["strategy"] for m in table] == ["convex", "dynamical"]
    assert all(m["t_final_s"] == 5.0 for m in table)
    assert (tmp_path / "test1_compare.png").exists()


def test_run_with_the_sonar_ring_fires_it_every_40_ms(tmp_path):
    out, events = tmp_path / "m.json", tmp_path / "events.json"
    assert main(["run", str(MODELS / "scenarios" / "test1.yaml"), "--sonar", "0.01", "--t-end", "2",
                 "--json", str(out), "--events", str(events)]) == 4  # a short run: timeout, exit 4
    m = json.loads(out.read_text())
    assert m["sensing"] == "sonar" and m["sonar_noise_m"] == 0.01 and m["sonar_margin_m"] == pytest.approx(0.03)
    fired = [e["t"] for e in json.loads(events.read_text())["events"] if e["name"].startswith("sonar_fire")]
    assert len(fired) == 50 and abs(fired[-1] - 2.0) < 1e-9


def test_negative_sonar_noise_is_a_usage_error_naming_the_option(capsys):
    assert main(["run", str(MODELS / "scenarios" / "test1.yaml"), "--sonar", "-0.1"]) == 2
    assert "--sonar: the noise is a standard deviation" in capsys.readouterr().err


def test_sweep_refuses_an_unwritable_table_before_running_anything(tmp_path, capsys, monkeypatch):
    import vnav.study.sweep
    monkeypatch.setattr(vnav.study.sweep, "sweep", lambda *a, **k: (_ for _ in ()).throw(AssertionError("ran")))
    blocker = tmp_path / "f"
    blocker.write_text("")
    code = main(["sweep", str(MODELS / "scenarios" / "test1.yaml"), "--csv", str(blocker / "t.csv")])
    assert code == 2 and f"--csv {blocker / 't.csv'}: {blocker} is a file" in capsys.readouterr().err


def test_a_vnav_model_simulated_without_a_scenario_says_where_its_world_comes_from():
    from hybrid import load_model, simulate
    trace = simulate(load_model(MODELS / "vnav_convex.yaml"), t_end=1.0)
    assert trace.status == "error" and "world parameters are not set" in trace.message
    assert "vnav run vnav/models/scenarios/test1.yaml" in trace.message


def test_a_mistyped_parameter_is_an_error_with_the_nearest_name_not_silently_ignored(capsys):
    code = main(["sweep", str(MODELS / "scenarios" / "test1.yaml"), "--set", "lamda_ca=2", "--t-end", "1",
                 "--quiet", "--jobs", "1"])
    assert code == 2
    assert "'lamda_ca' (did you mean 'lambda_ca'?): not a parameter of vnav_dynamical.yaml" in capsys.readouterr().err


def test_a_sweep_over_a_parameter_of_one_strategy_only_says_which_strategy_has_it(capsys):
    code = main(["sweep", str(MODELS / "scenarios" / "test1.yaml"), "--strategy", "convex", "dynamical",
                 "--set", "leave_ramp_s=2,3", "--t-end", "1", "--quiet", "--jobs", "1"])
    assert code == 2
    assert ("'leave_ramp_s': not a parameter of vnav_dynamical.yaml; a parameter of convex: sweep it with "
            "--strategy convex") in capsys.readouterr().err


@pytest.mark.parametrize("command", ["run", "compare", "sweep"])
@pytest.mark.parametrize("option, value", [("--hold", "-0.1"), ("--hold", "nan"), ("--t-end", "0"),
                                           ("--t-end", "-5")])
def test_hold_periods_and_end_times_that_are_not_positive_are_usage_errors(command, option, value, capsys):
    # --t-end 0 used to run the scenario's whole t_end, --hold -0.1 continuous control, --t-end -5 a traceback
    assert main([command, str(MODELS / "scenarios" / "test2.yaml"), option, value]) == 2
    assert f"{option} must be a positive number of seconds" in capsys.readouterr().err


def test_run_refuses_a_negative_hold_period_and_a_zero_end_time():
    from vnav.runner import run
    with pytest.raises(ValueError, match="hold period"):
        run(MODELS / "scenarios" / "test2.yaml", "dynamical", hold=-0.1)
    with pytest.raises(ValueError, match="t_end must be a positive"):
        run(MODELS / "scenarios" / "test2.yaml", "dynamical", t_end=0.0)
    with pytest.raises(ValueError, match="t_end must be a positive"):   # True ran for 1 s
        run(MODELS / "scenarios" / "test2.yaml", "dynamical", t_end=True)


def test_the_metrics_grid_step_must_be_a_positive_number_of_seconds():
    """dt=0 raised ZeroDivisionError, dt=-1 gave metrics of one sample (a path of length 0), nan a numpy
    error."""
    from vnav.study.metrics import run_metrics
    from vnav.runner import run
    scenario, trace = run(MODELS / "scenarios" / "test2.yaml", "dynamical", t_end=0.5)
    for dt in (0, -1, math.nan, True):
        with pytest.raises(ValueError, match="dt: the grid step must be a number of seconds > 0"):
            run_metrics(scenario, trace, "dynamical", dt=dt)
    with pytest.raises(ValueError, match=r"dt=1e-09 s over 0.5 s makes 5e\+08 samples"):   # a grid the memory
        run_metrics(scenario, trace, "dynamical", dt=1e-9)                             # cannot hold
    fine, coarse = (run_metrics(scenario, trace, "dynamical", dt=dt)["path_length_m"] for dt in (0.01, 0.1))
    assert fine == pytest.approx(coarse, rel=1e-3) and fine > 0


def test_an_animation_that_is_not_a_gif_is_refused_before_the_run(tmp_path, capsys, monkeypatch):
    import vnav.runner
    monkeypatch.setattr(vnav.runner, "run", lambda *a, **k: (_ for _ in ()).throw(AssertionError("ran")))
    assert main(["run", str(MODELS / "scenarios" / "test2.yaml"), "--animate", str(tmp_path / "a.txt")]) == 2
    assert f"--animate {tmp_path / 'a.txt'}: the file name must end with .gif" in capsys.readouterr().err


def test_run_set_and_solver_options_reach_the_run_and_are_recorded(tmp_path):
    """`vnav run --set lambda_vs=0.3 --rtol 1e-9`: the metrics are those of vnav.runner.run with the same
    parameter and solver option, and the JSON says what was changed."""
    from vnav.study.metrics import run_metrics
    from vnav.runner import run
    scenario = str(ROOT / "tests" / "scenarios" / "free.yaml")
    out = tmp_path / "m.json"
    assert main(["run", scenario, "--strategy", "vs", "--t-end", "10", "--set", "lambda_vs=0.3", "--rtol", "1e-9",
                 "--json", str(out)]) == 4  # a short run: timeout, exit 4
    m = json.loads(out.read_text())
    assert m["set"] == {"lambda_vs": 0.3} and m["solver"] == {"rtol": 1e-9}
    scene, trace = run(scenario, "vs", t_end=10.0, params={"lambda_vs": 0.3}, rtol=1e-9)
    direct = run_metrics(scene, trace, "vs")
    assert m["final_feature_error_px"] == pytest.approx(direct["final_feature_error_px"], rel=1e-12)
    scene, trace = run(scenario, "vs", t_end=10.0)   # the model's own gain is slower: further from the goal
    assert run_metrics(scene, trace, "vs")["final_feature_error_px"] > 1.5 * m["final_feature_error_px"]


@pytest.mark.parametrize("args, message", [
    (["--set", "lamda_vs=0.3"], "did you mean 'lambda_vs'"),
    (["--set", "lambda_vs"], "NAME=NUMBER"),
    (["--rtol", "0"], "--rtol must be a positive number"),
    (["--max-step", "-1"], "--max-step must be a positive number"),
])
@pytest.mark.parametrize("command", ["run", "compare"])
def test_run_and_compare_refuse_bad_changes_before_running(command, args, message, capsys):
    scenario = str(MODELS / "scenarios" / "test1.yaml")
    with pytest.raises(SystemExit) as stop:
        main([command, scenario, "--t-end", "1"] + args)
    assert stop.value.code == 2 and message in capsys.readouterr().err


def test_compare_applies_a_parameter_of_one_strategy_to_that_strategy_only(tmp_path):
    """``leave_ramp_s`` is a parameter of the convex model only: `vnav compare --set leave_ramp_s=3` runs
    convex combination with it and dynamical sequencing as it is, and each row says what it was given."""
    out = tmp_path / "c.json"
    assert main(["compare", str(MODELS / "scenarios" / "test1.yaml"), "--t-end", "2", "--set", "leave_ramp_s=3",
                 "--json", str(out)]) == 4  # a short run: timeout, exit 4
    convex, dynamical = json.loads(out.read_text())
    assert (convex["strategy"], convex["set"]) == ("convex", {"leave_ramp_s": 3.0})
    assert (dynamical["strategy"], dynamical["set"]) == ("dynamical", {})


def test_the_switches_are_marked_across_each_time_plot_without_changing_its_scale():
    """One collection of vertical lines, at each switch of the run, from the bottom of the axes to its top,
    whatever its values: the y scale is the curves' alone, the x scale takes in every switch."""
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.collections import LineCollection
    from vnav.study.plots import RunSamples, figure_run
    from vnav.runner import run
    scenario, trace = run(MODELS / "scenarios" / "test1.yaml", "convex", t_end=12.0)
    samples = RunSamples.of(trace)
    assert len(samples.switch_times) >= 3
    fig = figure_run(scenario, samples, "convex")
    for ax in [ax for ax in fig.axes if ax.get_xlabel() == "t [s]"]:
        marks = [c for c in ax.collections if isinstance(c, LineCollection) and c.get_transform() != ax.transData]
        assert len(marks) == 1
        segments = marks[0].get_segments()
        assert sorted(s[0, 0] for s in segments) == sorted(samples.switch_times)
        assert all(s[0, 0] == s[1, 0] and (s[0, 1], s[1, 1]) == (0.0, 1.0) for s in segments)
        curves = np.concatenate([np.ravel(line.get_ydata()) for line in ax.get_lines()])
        low, high = ax.get_ylim()
        span = curves.max() - curves.min()   # matplotlib's margins, 5 % of the data's span each side
        assert low == pytest.approx(curves.min() - 0.05 * span) and high == pytest.approx(curves.max() + 0.05 * span)
        assert ax.get_xlim()[0] <= min(samples.switch_times) and ax.get_xlim()[1] >= max(samples.switch_times)


def test_a_time_window_limits_the_time_plots_and_keeps_the_whole_trajectory(tmp_path):
    import matplotlib
    matplotlib.use("Agg")
    from vnav.study.plots import RunSamples, figure_compare, figure_run
    from vnav.runner import run
    scenario, trace = run(MODELS / "scenarios" / "test1.yaml", "dynamical", t_end=12.0)
    whole = RunSamples.of(trace)
    part = whole.within((2.0, 6.0))
    inside = (whole.grid >= 2.0) & (whole.grid <= 6.0)
    assert list(part.grid) == list(whole.grid[inside]) and len(part.modes) == inside.sum()
    assert part.controls.tolist() == whole.controls[inside].tolist()
    assert set(part.switch_times) == {t for t in whole.switch_times if 2.0 <= t <= 6.0} and part.switch_times
    fig = figure_run(scenario, whole, "dynamical", time_window=(2, 6))
    trajectory, *timed = fig.axes
    assert all(ax.get_xlim() == (2.0, 6.0) for ax in timed)
    for ax in timed:
        for line in ax.get_lines():
            x = line.get_xdata()
            if len(x) > 2:   # a curve, not a switch marker
                assert min(x) >= 2.0 and max(x) <= 6.0
    # the trajectory is the whole run's: its path (a piece per sample, coloured by controller) ends where the
    # run does, after the window
    ends = [line.get_xydata()[-1] for line in trajectory.get_lines() if len(line.get_xdata())]
    assert any(abs(x - whole.states[-1, 0]) < 1e-9 and abs(y - whole.states[-1, 1]) < 1e-9 for x, y in ends)
    fig = figure_compare(scenario, {"dynamical": whole}, time_window=(2, 6))
    assert fig.axes[1].get_xlim() == (2.0, 6.0)
    with pytest.raises(ValueError, match="holds no sample of the run"):
        whole.within((20.0, 30.0))


def test_vnav_run_and_compare_take_a_time_window_for_their_figures(tmp_path, capsys):
    scenario = str(MODELS / "scenarios" / "test1.yaml")
    assert main(["run", scenario, "--t-end", "6", "--plots", str(tmp_path), "--time-window", "1", "5"]) == 4  # timeout
    assert (tmp_path / "test1_dynamical.png").exists() and (tmp_path / "test1_dynamical.svg").exists()
    assert main(["compare", scenario, "--t-end", "4", "--plots", str(tmp_path), "--time-window", "0", "3"]) == 4
    assert (tmp_path / "test1_compare.png").exists()
    # after the run's end: the metrics are kept, no figure, exit 2
    out = tmp_path / "late"
    code = main(["run", scenario, "--t-end", "3", "--plots", str(out), "--time-window", "10", "20",
                 "--json", str(tmp_path / "m.json")])
    assert code == 2 and json.loads((tmp_path / "m.json").read_text())["t_final_s"] == 3.0
    assert "--time-window: the time window 10-20 s holds no sample of the run (0-3 s)" in capsys.readouterr().err
    assert not list(out.glob("*.png"))


@pytest.mark.parametrize("args, message", [
    (["--plots", "DIR", "--time-window", "5", "1"], "--time-window: a time window needs T0 < T1 (s), got 5 1"),
    (["--plots", "DIR", "--time-window", "0", "inf"], "--time-window: a time window needs T0 < T1 (s), got 0 inf"),
    (["--time-window", "0", "5"], "--time-window shapes the figures of --plots: give --plots DIR too"),
])
def test_a_time_window_that_cannot_be_right_is_a_usage_error_before_the_run(args, message, tmp_path, capsys,
                                                                             monkeypatch):
    import vnav.runner
    monkeypatch.setattr(vnav.runner, "run", lambda *a, **k: pytest.fail("ran"))
    args = [str(tmp_path / "figs") if a == "DIR" else a for a in args]
    for command in ("run", "compare"):
        with pytest.raises(SystemExit) as stop:
            main([command, str(MODELS / "scenarios" / "test1.yaml"), *args])
        assert stop.value.code == 2 and message in capsys.readouterr().err


@pytest.mark.parametrize("text, values", [
    ("seed=0:4", [0.0, 1.0, 2.0, 3.0]),
    ("tau_ca=1:2:0.25", [1.0, 1.25, 1.5, 1.75]),
    ("seed=0:3,10", [0.0, 1.0, 2.0, 10.0]),
    ("lambda_ca=0.5:0.8:0.1", [0.5, 0.6, 0.7]),    # STOP excluded, 0.5 + k 0.1 each (no drift)
    ("tau_ca=2,3", [2.0, 3.0]),
])
def test_sweep_values_take_ranges(text, values):
    from hybrid.cli_sweep import values_argument
    name, got = values_argument(text)
    assert name == text.split("=")[0] and got == pytest.approx(values, abs=1e-12) and len(got) == len(values)


@pytest.mark.parametrize("text, message", [
    ("seed=3:1", "--set seed: the range '3:1' holds no value (STOP is excluded)"),
    ("seed=0:5:0", "--set seed: a range needs finite bounds and a STEP > 0, got '0:5:0'"),
    ("seed=a:3", "--set seed: a range is START:STOP[:STEP] in numbers, got 'a:3'"),
    ("seed=1:2:3:4", "--set seed: a range is START:STOP[:STEP], got '1:2:3:4'"),
    ("seed=b", "--set seed: values must be numbers or ranges START:STOP[:STEP], got 'b'"),
])
def test_a_bad_range_is_a_usage_error_naming_the_parameter(text, message, capsys):
    with pytest.raises(SystemExit) as stop:
        main(["sweep", str(MODELS / "scenarios" / "test1.yaml"), "--set", text])
    assert stop.value.code == 2 and message in capsys.readouterr().err


def test_a_gain_set_out_of_its_range_is_a_usage_error_before_any_run(capsys):
    """--set lambda_ca=-1 (an unstable law, eq 15) or tau_ca=nan ran: a scenario's own gains were checked,
    those given on the command line were not.  Every command refuses them, naming the parameter; the
    secondary-task gains may be 0."""
    test1 = str(MODELS / "scenarios" / "test1.yaml")
    cases = [(["run", test1, "--strategy", "dynamical", "--set", "lambda_ca=-1"], "'lambda_ca': the gain must be > 0"),
             (["run", test1, "--set", "tau_ca=nan"], "'tau_ca': must be a finite number, got nan"),
             (["compare", test1, "--set", "k_coll=0"], "'k_coll': the gain must be > 0, got 0.0"),
             (["sweep", test1, "--set", "lambda_ca=0.6,-2", "--quiet", "--jobs", "1"],
              "'lambda_ca': the gain must be > 0, got -2.0")]
    for argv, message in cases:
        try:
            code = main(argv + ["--t-end", "1"])
        except SystemExit as exc:   # argparse's usage error
            code = exc.code
        assert code == 2, argv
        assert message in capsys.readouterr().err, argv
    from vnav.runner import run
    with pytest.raises(ValueError, match="'beta_oa': the gain must be >= 0"):
        run(test1, "dynamical", t_end=0.5, params={"beta_oa": -0.1})
    assert run(test1, "dynamical", t_end=0.5, params={"beta_ca": 0.0})[1].status == "completed"


@pytest.mark.parametrize("setting, message", [
    ("sonar=2", "'sonar': a flag, 1 (the sonar ring) or 0 (exact distances), got 2.0"),
    ("seed=1.5", "'seed': the noise's seed, a whole number >= 0, got 1.5"),
    ("seed=inf", "'seed': the noise's seed, a whole number >= 0, got inf"),
    ("sonar_noise=-0.01", "'sonar_noise': a standard deviation, >= 0 m, got -0.01"),
    ("hold=-0.1", "'hold': the hold period, >= 0 s (0: continuous control), got -0.1"),
])
def test_a_setting_out_of_its_range_is_a_usage_error(setting, message, capsys):
    """sonar=2 switched the ring on, seed=1.5 drew the noise of seed 1, hold=-0.1 ran with continuous
    control (a period <= 0 disables a clock): each is refused like a gain, by every command."""
    test1 = str(MODELS / "scenarios" / "test1.yaml")
    for argv in (["run", test1, "--set", setting], ["sweep", test1, "--set", setting, "--quiet", "--jobs", "1"]):
        try:
            code = main(argv + ["--t-end", "1"])
        except SystemExit as exc:
            code = exc.code
        assert code == 2 and message in capsys.readouterr().err, argv


def test_the_path_is_one_line_per_stretch_under_one_controller_joined_and_coloured_as_each_piece():
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.colors import to_hex
    from vnav.study.metrics import active_controller
    import matplotlib.pyplot as plt
    from vnav.study.plots import COLORS, RunSamples, _path_by_controller
    from vnav.runner import run
    _, trace = run(MODELS / "scenarios" / "test1.yaml", "convex", t_end=25.0)
    samples = RunSamples.of(trace)
    fig, ax = plt.subplots()
    active = _path_by_controller(ax, samples, origin=(1.0, -2.0))
    assert active == [active_controller(m, *mu) for m, mu in zip(samples.modes, samples.mus)]
    changes = sum(a != b for a, b in zip(active, active[1:]))
    assert changes >= 3 and len(ax.get_lines()) == changes + 1
    # every pair of neighbouring samples is drawn once, in order, in the colour of the controller at its start
    drawn = [(tuple(a), tuple(b), to_hex(line.get_color()))
             for line in ax.get_lines() for a, b in zip(line.get_xydata(), line.get_xydata()[1:])]
    xy = samples.states[:, :2] - (1.0, -2.0)
    assert drawn == [(tuple(xy[k]), tuple(xy[k + 1]), to_hex(COLORS[active[k]])) for k in range(len(xy) - 1)]
    plt.close(fig)


def test_the_compare_figure_shows_both_strategies_on_one_span_of_time_and_one_scale_of_values():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from vnav.study.plots import RunSamples, figure_compare
    from vnav.runner import run
    runs = {}
    for strategy, t_end in (("convex", 6.0), ("dynamical", 14.0)):
        scenario, trace = run(MODELS / "scenarios" / "test1.yaml", strategy, t_end=t_end)
        runs[strategy] = RunSamples.of(trace)
    fig = figure_compare(scenario, runs)
    timed = [ax for ax in fig.axes if ax.get_xlabel() == "t [s]"]
    assert len(timed) == 2 and timed[0].get_xlim() == timed[1].get_xlim()
    assert timed[0].get_ylim() == timed[1].get_ylim()
    lo, hi = timed[0].get_xlim()
    assert lo <= 0.0 and hi >= 14.0
    # each panel's curves fit the common scale, and it is no wider than the two runs' own data need
    values = np.concatenate([np.ravel(line.get_ydata()) for ax in timed for line in ax.get_lines()
                             if len(line.get_xdata()) > 2])
    low, high = timed[0].get_ylim()
    assert low <= values.min() and values.max() <= high
    span = values.max() - values.min()
    assert values.min() - low < 0.1 * span and high - values.max() < 0.1 * span
    # the dynamical panel shades the time under occlusion and collision avoidance in their colours
    from matplotlib.colors import to_hex
    from vnav.study.plots import COLORS
    dyn = runs["dynamical"]
    spans = []
    for patch in timed[1].patches:
        x = timed[1].transData.inverted().transform(patch.get_verts())[:, 0]
        spans.append(((x.min(), x.max()), to_hex(patch.get_facecolor()[:3])))
    mid = (dyn.grid[:-1] + dyn.grid[1:]) / 2
    for k, t in enumerate(mid):
        covering = [c for (a, b), c in spans if a < t < b]
        mode = dyn.modes[k]
        assert covering == ([to_hex(COLORS[mode])] if mode in ("oa", "ca") else []), (t, mode, covering)
    assert {dyn.modes[k] for k in range(len(mid))} >= {"oa", "ca"}
    # a time window is kept as given
    fig2 = figure_compare(scenario, runs, time_window=(1, 5))
    assert all(ax.get_xlim() == (1.0, 5.0) for ax in fig2.axes if ax.get_xlabel() == "t [s]")
    plt.close(fig)
    plt.close(fig2)


def _ctrl_c_at(monkeypatch, t_stop: float, model_name: str) -> None:
    """Runs of the model ``model_name`` get a KeyboardInterrupt from their flow once the solver passes
    ``t_stop``, as a Ctrl-C arriving then would (the others run as usual)."""
    import hybrid.engine
    flow = hybrid.engine._Run.flow

    def interrupted_flow(self, t, x):
        if t > t_stop and self.model.name == model_name:
            raise KeyboardInterrupt
        return flow(self, t, x)
    monkeypatch.setattr(hybrid.engine._Run, "flow", interrupted_flow)


def test_vnav_run_stopped_by_ctrl_c_writes_the_metrics_and_figures_of_the_run_up_to_it(tmp_path, monkeypatch, capsys):
    """Ctrl-C in `vnav run` printed a traceback and wrote nothing; it now writes the metrics (status
    interrupted, not a success) and the figures of the run up to it, and exits with 130."""
    _, whole = vnav_run("test1", "dynamical")
    ends = np.concatenate([segment.t for segment in whole.segments])
    _ctrl_c_at(monkeypatch, 6.0, "vnav_dynamical")
    out = tmp_path / "m.json"
    code = main(["run", str(MODELS / "scenarios" / "test1.yaml"), "--strategy", "dynamical", "--json", str(out),
                 "--plots", str(tmp_path / "figs")])
    assert code == 130
    metrics = json.loads(out.read_text())
    assert metrics["status"] == "interrupted" and metrics["success"] is False
    # the run up to the last completed solver step: the occlusion avoidance of 0-3.8 s, then the visual
    # servoing under way at t = 6 s (until collision avoidance at 11.5 s) up to its last step before 6 s
    assert [s["name"] for s in metrics["switches"]] == ["occ", "occ_end_D0"]
    assert metrics["switches"][-1]["t"] < metrics["t_final_s"] <= 6.0
    # the end of the last step the same run, uninterrupted, completes before 6 s
    assert metrics["t_final_s"] == pytest.approx(float(np.max(ends[ends < 6.0])), abs=1e-9)
    assert (tmp_path / "figs" / "test1_dynamical.png").exists()
    assert "interrupted" in capsys.readouterr().out


def test_vnav_compare_stopped_by_ctrl_c_keeps_the_runs_made_and_the_one_under_way(tmp_path, monkeypatch):
    """Ctrl-C during the second strategy of `vnav compare` lost the first's finished run: the table holds
    it and the interrupted one, the figure both, and the exit code is 130."""
    _ctrl_c_at(monkeypatch, 6.0, "vnav_dynamical")
    out = tmp_path / "c.json"
    code = main(["compare", str(MODELS / "scenarios" / "test1.yaml"), "--t-end", "8", "--json", str(out),
                 "--plots", str(tmp_path)])
    assert code == 130
    convex, dynamical = json.loads(out.read_text())
    assert (convex["strategy"], convex["status"], convex["t_final_s"]) == ("convex", "timeout", 8.0)
    assert (dynamical["strategy"], dynamical["status"]) == ("dynamical", "interrupted")
    assert dynamical["t_final_s"] < 6.0 and (tmp_path / "test1_compare.png").exists()


def test_a_hold_period_the_engine_cannot_keep_is_a_usage_error_not_a_traceback(capsys):
    """`vnav run --hold 1e-300` raised SimulationError out of main (a traceback): the engine's reason,
    exit 2."""
    code = main(["run", str(MODELS / "scenarios" / "test1.yaml"), "--t-end", "1", "--hold", "1e-300"])
    assert code == 2
    err = capsys.readouterr().err
    assert err.startswith("vnav: error: transition 'sample_vs': a period of 1e-300 s cannot be kept up to t=1.0")


@pytest.mark.parametrize("command", ["run", "compare", "sweep", "reproduce", "scenarios"])
def test_every_option_of_every_command_says_what_it_does(command):
    """`vnav compare --help` left --hold, --json and --plots undescribed, the strategies unexplained."""
    from vnav.cli import build_parser
    parser = build_parser()
    (sub,) = [a for a in parser._actions if a.dest == "command"]
    for action in sub.choices[command]._actions:
        if action.dest not in ("help", "parser", "run"):
            assert action.help, (command, action.option_strings or action.dest)
    if command in ("run", "sweep"):
        text = sub.choices[command].format_help()
        assert "dynamical2" in text and "eq (25)" in text and "default dynamical" in text


def test_a_run_with_its_metrics_imports_no_plotting_no_graphs_no_cluster(tmp_path):
    """`vnav run --json` reaches the mission without matplotlib, networkx, dask or numba (docs/performance.md:
    the process's imports); each is imported by the code that draws, checks cycles, distributes or compiles the
    kernel of a point for a study's workers."""
    import subprocess
    import sys
    code = ("import sys\nfrom vnav.cli import main\n"
            f"main(['run', {str(MODELS / 'scenarios' / 'test1.yaml')!r}, '--strategy', 'dynamical', '--t-end', '5', "
            f"'--json', {str(tmp_path / 'm.json')!r}])\n"
            "print(sorted(m for m in ('matplotlib', 'networkx', 'dask', 'numba') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert done.stdout.strip().splitlines()[-1] == "[]"
    assert json.loads((tmp_path / "m.json").read_text())["scenario"] == "test1"
