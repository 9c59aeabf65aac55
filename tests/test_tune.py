"""vnav tune: the sampled search keeps τ > λ, picks the best setting by its rows and measures it on rooms it did
not see."""

import math
import re

import pytest

from vnav.cli import main
from vnav.scenario import load_scenario
from vnav.system import DEFAULT_GAINS
from vnav.study.tune import best, parse_space, settings, tune


def room_index(scenario) -> int:
    return int(re.search(r"room_\d+_(\d+)", str(scenario)).group(1))


def rule(index: int, strategy: str, params: dict) -> bool:
    """The outcome the stand-in run gives: a stiff collision avoidance, or an even room for convex."""
    return params["lambda_ca"] > 1.0 or (strategy == "convex" and index % 2 == 0)


def fake_run(scenario, strategy, params, hold, t_end):
    """A stand-in for vnav.study.sweep.run_one whose outcome is :func:`rule` (the worker processes import this)."""
    success = rule(room_index(scenario), strategy, params)
    return {"scenario": load_scenario(scenario).name, "strategy": strategy, "hold_s": hold or 0.0, **params,
            "success": success, "status": "arrived" if success else "collision",
            "peak_linear_acceleration": params["k_coll"], "t_final_s": 100.0}


def test_the_settings_start_from_the_defaults_and_keep_tau_above_lambda():
    space = {"lambda_ca": (0.2, 3.0), "tau_ca": (0.5, 3.5), "k_coll": (0.1, 1.0)}
    points = settings(space, 12, seed=3)
    assert len(points) == 12 and points == settings(space, 12, seed=3)
    assert points[0] == {name: DEFAULT_GAINS[name] for name in space}
    for point in points:
        assert point["tau_ca"] > point["lambda_ca"]
        assert all(low <= point[name] <= high for name, (low, high) in space.items())
    assert points != settings(space, 12, seed=4)
    with pytest.raises(ValueError, match="tau > lambda"):
        settings({"lambda_vs": (1.0, 2.0), "tau_vs": (0.1, 0.2)}, 4)


@pytest.mark.parametrize("item", ["lambda_ca", "lambda_ca=1", "lambda_ca=2:1", "=0:1", "k=a:b", "k=0:inf"])
def test_a_badly_written_range_is_refused_with_the_form_to_write(item):
    with pytest.raises(ValueError, match="NAME=LOW:HIGH"):
        parse_space([item])


def test_the_best_is_the_highest_rate_then_the_smallest_objective_then_the_first():
    assert best([(0.5, 1.0), (0.75, 9.0), (0.75, 3.0), (0.75, 3.0)]) == 2
    assert best([(0.0, math.inf), (0.0, math.inf)]) == 0


def test_tuning_chooses_by_its_rows_and_measures_on_other_rooms(tmp_path):
    space = {"lambda_ca": (0.2, 2.0), "k_coll": (0.1, 1.0)}
    result = tune(4, 3, tmp_path, space=space, samples=6, seed=0, jobs=1, progress=False, function=fake_run)
    points = settings(space, 6, seed=0)
    # the training rates, computed from the rule alone
    expected = [sum(rule(i, s, p) for i in range(4) for s in ("convex", "dynamical")) / 8 for p in points]
    assert [s["rate"] for s in result["settings"]] == expected
    top = max(expected)
    winners = [i for i, rate in enumerate(expected) if rate == top]
    assert result["chosen"] == min(winners, key=lambda i: (points[i]["k_coll"], i))
    chosen = points[result["chosen"]]
    tested = result["test"][0]
    assert tested["setting"] == chosen and tested["runs"] == 6
    assert tested["arrived"] == sum(rule(i, s, chosen) for i in range(4, 7) for s in ("convex", "dynamical"))
    assert result["test"][-1]["setting"] == points[0]     # the defaults, on the same test rooms
    assert (tmp_path / "train.csv").exists() and (tmp_path / "test.csv").exists()


def test_the_command_writes_its_report_and_refuses_a_bad_space(tmp_path, capsys, monkeypatch):
    import vnav.study.sweep
    monkeypatch.setattr(vnav.study.sweep, "run_one", fake_run)
    code = main(["tune", "--rooms", "2", "--test-rooms", "2", "--samples", "3", "--space", "lambda_ca=0.2:2",
                 "k_coll=0.1:1", "--clear", "120", "--jobs", "1", "--quiet", "--out", str(tmp_path)])
    assert code == 0
    text = (tmp_path / "tuning.md").read_text()
    assert "vnav tune --rooms 2 --test-rooms 2 --samples 3" in text and "## On the test rooms" in text
    # the command makes the same rooms again: a knob that is not the default is in it
    made_by = re.search(r"Made by `([^`]*)`", text).group(1)
    assert made_by.endswith("--clear 120") and "--obstacles" not in made_by
    assert "arrived" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["tune", "--space", "lambda_ca=2:1", "--out", str(tmp_path / "x")])
    assert "NAME=LOW:HIGH" in capsys.readouterr().err
