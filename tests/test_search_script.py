"""scripts/manoeuvre_search.py: its families draw what their docstrings say, and one variant runs."""

import importlib.util
import json
import math

import numpy as np
import pytest

from conftest import ROOT


def script(name: str):
    """scripts/NAME.py loaded as a module (the scripts are not a package)."""
    spec = importlib.util.spec_from_file_location(name, ROOT / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def search():
    return script("manoeuvre_search")


def test_test1_like_obstacles_sit_beside_the_path_and_apart(search):
    from vnav.scenario import Obstacle, load_scenario
    test1 = load_scenario(ROOT / "vnav" / "models" / "scenarios" / "test1.yaml")
    rng = np.random.default_rng(0)
    xs, ys = search.TEST1_PATH.T
    for _ in range(50):
        v = search.draw_test1_like(rng)
        (a, b) = v["o1"], v["o2"]
        assert math.hypot(a[0] - b[0], a[1] - b[1]) - a[2] - b[2] >= 1.45
        for (x, y, r, h), (low, high) in zip((a, b), search.TEST1_RANGES):
            assert test1.goal_clearance(Obstacle("O", x, y, r, h)) >= 0.7
            assert h == 0.1
            # the obstacle lies on the path's normal at some x in the range, its surface 0.05-0.25 m
            # from the body (radius 0.25) there: find where the tangent component of (O - P(x)) vanishes
            px = np.linspace(low, high, 20001)
            py = np.interp(px, xs, ys)
            slope = (np.interp(px + 0.05, xs, ys) - np.interp(px - 0.05, xs, ys)) / 0.1
            tangent = np.stack([np.ones_like(px), slope]) / np.hypot(1.0, slope)
            along = (x - px) * tangent[0] + (y - py) * tangent[1]
            feet = np.flatnonzero(np.abs(along) < 2e-4)
            gaps = np.hypot(x - px[feet], y - py[feet]) - r - 0.25
            assert len(feet) and np.any((gaps >= 0.05 - 1e-3) & (gaps <= 0.25 + 1e-3))
        assert (v["theta_deg"], v["pan_deg"]) == (0.0, -26.0)


def test_one_given_variant_runs_and_reports(search, capsys):
    assert search.main(["--o1", "2.0", "-1.2", "0.3", "0.1", "--o2", "3.9", "0.9", "0.3", "0.1",
                        "--pan", "-26", "--t-end", "3", "--strategy", "dynamical"]) == 0
    out = capsys.readouterr().out
    assert "outcome=" in out and "obstacles_met=none" in out


def test_set_gives_the_runs_a_gain_and_a_mistyped_one_is_refused(search, capsys):
    variant = {"o1": (3.89, 0.98, 0.31, 1.5), "o2": (3.9, -1.1, 0.25, 0.3), "theta_deg": 1.0, "pan_deg": 2.3}
    soft = search.run_variant(variant, "convex", 12.0, 2.0)
    stiff = search.run_variant(variant, "convex", 12.0, 2.0, {"lambda_ca": 2.0, "k_coll": 0.2})
    assert soft["t_s"] == stiff["t_s"] == 12.0 and soft["max_mu_coll"] > 0
    assert soft["max_mu_coll"] != stiff["max_mu_coll"]     # q̇_ca's gains change where the blend takes the base
    with pytest.raises(SystemExit):
        search.main(["--set", "lamda_ca=2", "--samples", "1"])
    assert "--set 'lamda_ca' (did you mean 'lambda_ca'?): not a parameter of vnav_convex.yaml" in capsys.readouterr().err


def test_low_and_tall_puts_a_low_obstacle_inside_xi0_of_the_way_and_a_tall_one_beyond(search):
    rng = np.random.default_rng(1)
    for _ in range(100):
        v = search.draw_low_and_tall(rng)
        (x1, y1, r1, h1), (x2, y2, r2, h2) = v["o1"], v["o2"]
        assert h1 == 0.1 and h2 == 1.5 and 2.0 <= x1 <= 3.5 and 3.8 <= x2 <= 5.0
        assert 0.30 <= abs(y1) - r1 - 0.25 <= 0.55          # surface to body on the straight way y = 0
        assert 0.35 <= abs(y2) <= 0.9 and 0.2 <= r2 <= 0.4
        assert abs(v["theta_deg"]) <= 3 and abs(v["pan_deg"]) <= 3


def test_tall_across_puts_a_tall_obstacle_from_across_the_way_to_just_beside_it(search):
    rng = np.random.default_rng(11)
    clearances = []
    for _ in range(200):
        v = search.draw_tall_across(rng)
        (x1, y1, r1, h1), (x2, y2, r2, h2) = v["o1"], v["o2"]
        clearances.append(abs(y1) - r1 - 0.25)              # surface to body on the straight way y = 0
        assert h1 == 1.5 and h2 == 0.1 and 2.5 <= x1 <= 5.0 and 0.25 <= r1 <= 0.6 and -0.2 <= clearances[-1] <= 0.3
        assert np.sign(y2) == -np.sign(y1) and abs(v["theta_deg"]) <= 5 and abs(v["pan_deg"]) <= 5
    assert min(clearances) < 0 < max(clearances)            # across the way (head-on) and beside it, both drawn


def test_low_across_puts_a_low_obstacle_across_the_way_and_a_tall_one_beyond_it(search):
    rng = np.random.default_rng(21)
    crossing = 0
    for _ in range(200):
        v = search.draw_low_across(rng)
        crossing += abs(v["o1"][1]) < v["o1"][2] + 0.25
        (x1, y1, r1, h1), (x2, y2, r2, h2) = v["o1"], v["o2"]
        assert h1 == 0.1 and h2 == 1.5 and 2.5 <= x1 <= 4.0 and 0.3 <= r1 <= 0.8
        assert abs(y1) - r1 - 0.25 <= 0.05                  # the body's path crosses O1 or passes within 5 cm
        assert 1.0 <= x2 - (x1 + r1) <= 2.0 and 0.3 <= abs(y2) <= 0.9 and 0.2 <= r2 <= 0.35
        assert abs(v["theta_deg"]) <= 3 and abs(v["pan_deg"]) <= 3
    assert crossing > 190                                   # nearly always the body cannot pass straight


def test_a_run_the_engine_stops_is_reported_with_its_status(search):
    # one variant of the family whose pan blows up near the image side at stiff gains (eq 5 near-singular):
    # the engine stops it as zeno, and the row must not read as an ordinary run still under way
    variant = {"o1": (2.39, -0.93, 0.29, 0.1), "o2": (4.31, 0.41, 0.2, 1.5), "theta_deg": 0.8, "pan_deg": -0.7}
    row = search.run_variant(variant, "convex", 40.0, 2.0, {"lambda_ca": 2.0, "k_coll": 0.2, "beta_ca": 0.06})
    assert row["outcome"] == "zeno in navigate" and row["t_s"] < 40.0 and row["max_pan_rate"] > 10.0
    # how it gets there: the blend holds the base inside xi_0 of O2 and it circles the obstacle (heading through
    # more than 180 deg) while the pan turns the other way to keep the landmark, past 180 deg (docs/theory.md)
    assert row["heading_range_deg"] > 180.0 and row["max_abs_pan_deg"] > 180.0 and row["max_mu_coll"] < 1.0


def test_head_on_script_puts_the_obstacle_across_the_way_and_reports_each_run(capsys):
    module = script("head_on")
    from vnav.study.design import head_on_scenario
    (ob,) = head_on_scenario(0.6, 0.4).obstacles
    assert (ob.x, ob.y, ob.radius) == (3.5, 0.4, 0.6) and ob.height < 0.4      # low: a danger for the base only
    assert module.main(["--radius", "0.6", "--y", "0.4", "--strategy", "dynamical", "--t-end", "3", "--jobs", "1"]) == 0
    out = capsys.readouterr().out
    assert "radius_m=0.6, y_m=0.4, strategy=dynamical, status=timeout, t_final_s=3.0," in out
    assert "dynamical: 0 of 1 arrive; 0 turn the base through more than 360 deg" in out


def test_head_on_height_makes_the_obstacle_hide_the_landmark(capsys):
    """``--height 1.5``: the obstacle of radius 0.3 m centred 0.3 m off the straight way, tall now, stands
    between camera and landmark from the start, so Remark 1 stops the robot at once; at its own 0.1 m it is
    below the line of sight and the run goes on."""
    module = script("head_on")
    args = ["--radius", "0.3", "--y", "0.3", "--strategy", "dynamical", "--t-end", "2", "--jobs", "1"]
    assert module.main(args + ["--height", "1.5"]) == 0
    assert "status=occlusion_unavoidable, t_final_s=0.0," in capsys.readouterr().out
    assert module.main(args) == 0
    assert "status=timeout, t_final_s=2.0," in capsys.readouterr().out
    with pytest.raises(SystemExit):
        module.main(args + ["--height", "0"])


def test_head_on_script_set_changes_the_gains_of_every_run_and_a_mistyped_one_is_refused(capsys):
    """``--set`` reaches the runs (the stiff set takes the base round the obstacle on another path than our
    gains, as in results.md's two head-on tables), and a name the model lacks is refused before any run."""
    module = script("head_on")
    from vnav.study.design import STIFF_GAINS
    from vnav.study.runs import head_on_family
    args = ["--radius", "0.6", "--y", "0.1", "--strategy", "convex", "--t-end", "12", "--jobs", "1"]
    assert module.main(args + [f"--set={k}={v}" for k, v in STIFF_GAINS.items()]) == 0
    out = capsys.readouterr().out
    (ours,) = head_on_family([0.6], [0.1], ["convex"], 12.0, jobs=1)
    samples = {}
    (stiff,) = head_on_family([0.6], [0.1], ["convex"], 12.0, jobs=1, params=STIFF_GAINS, samples=samples)
    (key,) = samples
    assert key == (0.6, 0.1, "convex") and abs(samples[key].grid[-1] - 12.0) <= 0.05   # the run, for the figure
    kept = {}
    head_on_family([0.4, 0.6], [0.1], ["dynamical"], 3.0, jobs=1, samples=kept, drawn=[(0.6, 0.1)])
    assert list(kept) == [(0.6, 0.1, "dynamical")]                    # only the geometries drawn are sampled
    assert f"min_clearance_m={round(stiff['min_clearance_m'], 3)}," in out
    assert abs(stiff["min_clearance_m"] - ours["min_clearance_m"]) > 0.05
    with pytest.raises(SystemExit):
        module.main(args + ["--set", "lamda_ca=2"])
    assert "--set 'lamda_ca' (did you mean 'lambda_ca'?): not a parameter of vnav_convex.yaml" in capsys.readouterr().err


@pytest.fixture(scope="module")
def findings_map():
    return script("findings_map")


def _map_row(scenario, strategy, lam, back, on, manoeuvres=0, success=True, peak=0.2):
    return {"scenario": scenario, "strategy": strategy, "lambda_ca": lam, "k_coll": 0.4, "v_r": 0.25,
            "beta_ca": 0.006, "success": success, "status": "arrived" if success else "timeout",
            "peak_delta_ca_m": peak, "back_on_xi0_s": back, "time_on_xi0_s": on, "manoeuvres": manoeuvres}


def test_the_findings_map_classifies_each_setting_from_its_rows(findings_map, tmp_path):
    rows = [  # lambda_ca 2: the xi0 finding in both tests, no test-2 reversal
            _map_row("test1", "convex", 2.0, 9.0, 0.0), _map_row("test1", "dynamical", 2.0, 3.0, 3.0),
            _map_row("test3", "convex", 2.0, None, 0.0), _map_row("test3", "dynamical", 2.0, 3.0, 1.0),
            _map_row("test2", "convex", 2.0, 1.0, 0.0),
            # lambda_ca 0.6: back sooner in both, but on xi0 longer only in test 1; test 2 reverses; one fails
            _map_row("test1", "convex", 0.6, 9.0, 0.0), _map_row("test1", "dynamical", 0.6, 3.0, 3.0),
            _map_row("test3", "convex", 0.6, 8.0, 2.0), _map_row("test3", "dynamical", 0.6, 3.0, 1.0),
            _map_row("test2", "convex", 0.6, 1.0, 0.0, manoeuvres=2, success=False),
            # lambda_ca 1.2: dynamical sequencing never avoids in test 3, so the finding is not shown there
            _map_row("test1", "convex", 1.2, 9.0, 0.0), _map_row("test1", "dynamical", 1.2, 3.0, 3.0),
            _map_row("test3", "convex", 1.2, 8.0, 0.0), _map_row("test3", "dynamical", 1.2, None, 0.0, peak=None)]
    result = findings_map.findings(rows)
    assert result[(2.0, 0.4, 0.25, 0.006)] == {"xi0": True, "reversals": 0, "fails": []}
    assert result[(0.6, 0.4, 0.25, 0.006)] == {"xi0": False, "reversals": 2, "fails": ["test2/convex: timeout"]}
    assert result[(1.2, 0.4, 0.25, 0.006)] == {"xi0": False, "reversals": None, "fails": []}
    # the rows survive a CSV round trip, and the figure is drawn from them
    from vnav.study.sweep import write_csv
    write_csv(rows, tmp_path / "rows.csv")
    assert findings_map.findings(findings_map.read_rows(tmp_path / "rows.csv")) == result
    assert findings_map.main(["--from-csv", str(tmp_path / "rows.csv"), "--out", str(tmp_path / "map.png")]) == 0
    assert (tmp_path / "map.png").read_bytes()[:4] == b"\x89PNG"


def test_the_findings_map_refuses_a_figure_name_it_cannot_write_before_running(findings_map, capsys, monkeypatch):
    monkeypatch.setattr(findings_map, "run_rows", lambda *a: (_ for _ in ()).throw(AssertionError("ran")))
    with pytest.raises(SystemExit) as stop:
        findings_map.main(["--out", "map.txt"])
    assert stop.value.code == 2 and "--out map.txt: the file name must end with .png" in capsys.readouterr().err


def test_the_study_s_switching_instants_do_not_depend_on_the_solver_tolerance(tmp_path):
    """scripts/tolerance_check.py on test 1 (40 s): at the study's tolerances (DOP853, rtol 1e-9) and looser
    (1e-7) the outcome, the switches and the manoeuvres are those of a run at rtol 1e-11, and every switching
    instant is within 1e-7 s (dynamical sequencing) or 1e-4 s (convex combination, whose blends cross the
    envelopes of eqs 18-19 at a shallow angle) of the tighter run's."""
    module = script("tolerance_check")
    out = tmp_path / "tol.json"
    assert module.main(["--scenarios", "test1", "--t-end", "40", "--jobs", "2", "--quiet", "--json", str(out)]) == 0
    rows = json.loads(out.read_text())
    assert {(r["strategy"], r["setting"]) for r in rows} == {(s, g) for s in ("convex", "dynamical")
                                                           for g in ("looser", "study", "tighter")}
    for row in rows:
        a = row["agreement"]
        assert a["same_status"] and a["same_switches"] and a["same_manoeuvres"], row["setting"]
        assert row["metrics"]["switch_count"] >= 6
        bound = 1e-7 if row["strategy"] == "dynamical" else 1e-4
        assert a["max_switch_dt_s"] < bound * (10 if row["setting"] == "looser" else 1)
        if row["setting"] != "tighter":   # the solver settings took effect: not the same run again
            assert a["max_switch_dt_s"] > 0.0
        assert a["min_clearance_dm"] < 1e-5 and a["path_length_dm"] < 1e-5
    tighter = [r for r in rows if r["setting"] == "tighter"]
    assert all(r["agreement"]["max_switch_dt_s"] == 0.0 for r in tighter)   # the reference against itself


def test_the_tolerance_check_refuses_a_scenario_it_cannot_find(capsys):
    with pytest.raises(SystemExit) as stop:
        script("tolerance_check").main(["--scenarios", "test9"])
    assert stop.value.code == 2 and "test9" in capsys.readouterr().err
