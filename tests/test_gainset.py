"""vnav gainset: one gain set for section 4, searched; each setting judged by the study's claims code."""

import json
import warnings

import pytest

from vnav.runner import MODELS, run
from vnav.study.design import STIFF_GAINS
from vnav.study.gainreport import report
from vnav.study.gainset import JUDGED, SPACE, SPREAD, _rank, around, holds, points, search, summary
from vnav.study.metrics import run_metrics
from vnav.system import DEFAULT_GAINS


def test_the_settings_are_the_defaults_the_stiff_set_then_points_of_the_space_with_tau_above_lambda():
    chosen = points(12, seed=3)
    assert len(chosen) == 12
    assert chosen[0] == {name: DEFAULT_GAINS[name] for name in SPACE}
    assert chosen[1] == {**chosen[0], **STIFF_GAINS}
    for setting in chosen[2:]:
        assert all(SPACE[n][0] <= v <= SPACE[n][1] for n, v in setting.items())
        assert all(setting[f"tau_{c}"] > setting[f"lambda_{c}"] for c in ("vs", "oa", "ca"))
    assert len({json.dumps(s, sort_keys=True) for s in chosen}) == 12
    assert points(1, seed=3) == chosen[:1] and points(2, seed=3) == chosen[:2]


def test_settings_around_the_anchors_stay_in_the_space_keep_tau_above_lambda_and_repeat_with_the_seed():
    anchors = points(3, seed=0)[1:]
    near = around(anchors, 40, seed=7, space=SPACE)
    assert len(near) == 40 and near == around(anchors, 40, seed=7, space=SPACE) != around(anchors, 40, 8, SPACE)
    for setting in near:
        assert all(SPACE[n][0] <= v <= SPACE[n][1] for n, v in setting.items())
        assert all(setting[f"tau_{c}"] > setting[f"lambda_{c}"] for c in ("vs", "oa", "ca"))
    only = around(anchors, 4, seed=7, space={"beta_oa": (0.0, 6.0)})   # the stiff set's other gains stay
    assert all(s["lambda_ca"] == anchors[i % 2]["lambda_ca"] and 0 <= s["beta_oa"] <= 6 for i, s in enumerate(only))
    import numpy as np   # the spread: log-ratios to the anchor of about SPREAD, centred on 0
    ratios = np.log([s["k_coll"] / anchors[i % 2]["k_coll"] for i, s in enumerate(near)])
    assert abs(np.mean(ratios)) < 0.2 and 0.5 * SPREAD < np.std(ratios) < 1.5 * SPREAD


def test_a_search_judges_each_setting_as_the_runs_made_directly_say_and_resumes_from_its_kept_runs(tmp_path):
    result = search(2, tmp_path, refine=1, scenarios=("test2",), controls=("continuous",), jobs=1, progress=False)
    assert result["runs"] == 6 and result["runs_reused"] == 0
    assert [s["stage"] for s in result["settings"]] == ["space", "space", "around"]
    assert len(result["anchors"]) == 2   # both of the first stage, the best first
    assert result["anchors"][0] == min(result["settings"][:2], key=_rank)["setting"]
    warnings.simplefilter("ignore")
    for setting in result["settings"]:
        direct = {}
        for strategy in ("convex", "dynamical"):   # the same runs, made here with the setting's gains
            scene, trace = run(MODELS / "scenarios" / "test2.yaml", strategy, params=setting["setting"])
            direct[strategy] = run_metrics(scene, trace, strategy)
        c, d = direct["convex"], direct["dynamical"]
        assert holds(setting["verdicts"]["test2_manoeuvre"]) == (c["manoeuvres"] > 0 and d["manoeuvres"] == 0)
        assert holds(setting["verdicts"]["convex_succeeds"]) == c["success"]
        assert setting["statuses"] == {"test2_convex_continuous": c["status"],
                                       "test2_dynamical_continuous": d["status"]}
    again = search(2, tmp_path, refine=1, scenarios=("test2",), controls=("continuous",), jobs=1, progress=False,
                   resume=True)
    assert again["runs_reused"] == 6 and again["settings"] == result["settings"]


def _result(held_sets):
    """A search result whose settings hold exactly the claims of each set of ``held_sets``."""
    settings = [{"setting": {"lambda_ca": 0.1 * (i + 1)},
                 "verdicts": {k: "holds" if k in held else "does not hold" for k in JUDGED}}
                for i, held in enumerate(held_sets)]
    return {"samples": len(settings), "seed": 0, "space": {"lambda_ca": (0.1, 1.0)}, "scenarios": ["test1"],
            "controls": ["continuous"], "runs": 6 * len(settings), "runs_reused": 0,
            "headlines": {k: k.replace("_", " ") for k in JUDGED}, "settings": settings}


def test_the_summary_counts_each_claim_and_each_pair_over_the_settings():
    a, b, c = JUDGED[:3]
    result = _result([{a, b}, {a}, {b, c}, set()])
    s = summary(result)
    assert s["per"][a] == 2 and s["per"][b] == 2 and s["per"][c] == 1
    for x in s["claims"]:
        assert s["pairs"][(x, x)] == s["per"][x]
        for y in s["claims"]:
            assert s["pairs"][(x, y)] == s["pairs"][(y, x)] <= min(s["per"][x], s["per"][y])
    assert s["pairs"][(a, b)] == 1 and s["pairs"][(a, c)] == 0
    assert s["most"] == 2 and s["best"] == [0, 2] and s["all_hold"] == []
    assert set(s["never"]) == set(JUDGED) - {a, b, c}
    text = report(result, "vnav gainset --samples 4", map_path=None)
    assert f"`{a}` (2) and `{c}` (1)" in " ".join(text.splitlines())   # each holds somewhere, never together
    for key in JUDGED:   # the report's count of each claim is the summary's
        (row,) = [line for line in text.splitlines() if f"| `{key}` |" in line]
        assert row.split(" | ")[2] == str(s["per"][key])
    assert f"No setting gives all {len(JUDGED)} claims together: the most any gives is 2, in 2 settings." in text
    every = summary(_result([set(JUDGED), {a}]))
    assert every["all_hold"] == [0] and every["most"] == len(JUDGED)
    assert "hold together in 1 setting;" in report(_result([set(JUDGED), {a}]), "cmd", map_path=None)


@pytest.mark.parametrize("args, message", [
    (["--samples", "0"], "--samples: at least 1 setting (the defaults), got 0"),
    (["--space", "lambda_cx=0.1:1"], "--space lambda_cx: not a gain of the models (did you mean lambda_ca?)"),
    (["--space", "lambda_ca=0:1"], "--space lambda_ca=0:1: the gain must be > 0, got 0.0 at the low end"),
    (["--space", "lambda_ca=1:0.5"], "write NAME=LOW:HIGH with finite LOW <= HIGH"),
    (["--refine", "-1"], "--refine: a number of settings >= 0, got -1"),
    (["--docs", "/dev/null/docs"], "--docs /dev/null/docs: cannot make the folder /dev/null/docs/figures"),
])
def test_bad_arguments_are_refused_before_any_run(args, message, tmp_path, capsys):
    from vnav.cli import main
    out = tmp_path / "search"
    with pytest.raises(SystemExit) as stop:
        main(["gainset", "--out", str(out), "--quiet", *args])
    assert stop.value.code == 2 and message in capsys.readouterr().err
    assert not out.exists()
