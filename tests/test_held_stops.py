"""scripts/held_stops.py: the last sample of the hold before a held Remark-1 stop, checked against the run."""

from __future__ import annotations

import csv
import importlib
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from vnav.study.rooms import Knobs, generate, write_rooms

ROOT = Path(__file__).resolve().parents[1]
#: a room of the rooms outside every envelope (seed 0, --clear 150) where the held convex run stops at 0.48 s
ROOM = 2


@pytest.fixture
def script(monkeypatch):
    monkeypatch.syspath_prepend(str(ROOT / "scripts"))   # importable by name in its worker processes
    return importlib.import_module("held_stops")


@pytest.fixture
def study(tmp_path):
    """A study folder with one room and a held row of it that ended on Remark 1."""
    name, text = generate(ROOM + 1, 0, Knobs(clear_px=150.0))[ROOM]
    write_rooms([(name, text)], tmp_path / "rooms")
    (tmp_path / "rooms.json").write_text(json.dumps({"params": {"tau_ca": 10.0}}), encoding="utf-8")
    with (tmp_path / "runs_100ms.csv").open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, ["scenario", "strategy", "hold_s", "status"])
        writer.writeheader()
        writer.writerow({"scenario": name, "strategy": "convex", "hold_s": 0.1, "status": "occlusion_unavoidable"})
        writer.writerow({"scenario": name, "strategy": "dynamical", "hold_s": 0.1, "status": "arrived"})
    return tmp_path, name


def test_the_last_sample_is_the_hold_s_last_and_holds_the_law_there(script, study):
    from vnav.runner import run
    folder, name = study
    path = str(folder / "rooms" / f"{name}.yaml")
    stop = script.last_sample(path, "convex", 0.1, {"tau_ca": 10.0})
    assert stop["ending"] == "occlusion_stop"
    after = stop["t_stop"] - stop["t_sample"]
    assert 0 < after <= 0.1 + 1e-12                                   # the last sample before the stop
    assert stop["t_sample"] == pytest.approx(round(stop["t_sample"] / 0.1) * 0.1, abs=1e-12)   # a tick of the hold
    _, trace = run(path, "convex", hold=0.1, params={"tau_ca": 10.0})
    assert float(trace.evaluate("d_occ_px", [stop["t_stop"]])[0]) == pytest.approx(0.5, abs=1e-6)   # lost_px: the guard
    assert stop["d_occ_px"] > 0.5                                       # not lost at the sample
    law_at_sample = np.asarray(trace.evaluate("qdot", [stop["t_sample"]])[0], dtype=float)
    assert np.allclose(stop["u"], law_at_sample, rtol=1e-9, atol=1e-12)   # the reset u := qdot at the sample
    qa = np.asarray(trace.evaluate("qa", [0.5 * (stop["t_sample"] + stop["t_stop"])])[0], dtype=float)
    assert np.array_equal(qa, np.asarray(stop["u"]))                   # and the flow runs on it until the stop
    just_before = np.asarray(trace.evaluate("qdot", [stop["t_stop"] - 1e-7])[0], dtype=float)
    assert np.allclose(stop["law"], just_before, rtol=1e-4, atol=1e-4)   # the law of the navigating mode, not the stop's 0
    assert abs(stop["law"][2]) > 1.0


def test_the_script_prints_each_stop_and_the_medians(script, study, capsys):
    folder, name = study
    assert script.main([str(folder), "--rooms", "5", "--holds", "--jobs", "1"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("1 held Remark-1 stops of convex")       # the dynamical row arrived: not taken
    row = next(line for line in lines if line.startswith(name))
    t_stop, after, d_occ = map(float, row.split()[1:4])
    assert 0 < after <= 0.1 and d_occ > 0.5 and math.isclose(t_stop, 0.477, abs_tol=0.01)
    assert re.match(r"1 stops: after the last sample 0\.0\d\d s \(median\), d_occ there \d+\.\d px", lines[-1])


def test_the_report_gives_medians_and_counts_the_endings_of_the_shorter_holds(script):
    stops = [{"ending": "occlusion_stop", "t_stop": 1.08, "t_sample": 1.0, "d_occ_px": d, "u": [0.2, w, p],
              "law": [0.2, w, 6.0 * s]}
             for d, w, p, s in ((40.0, 1.2, -0.2, -1), (60.0, -1.5, 0.5, 1), (80.0, 1.0, -0.4, -1))]
    stops.append({"ending": "arrived"})   # this run no longer stops: left out of the medians
    lines = script.report(stops, {0.05: ["arrived", "arrived", "occlusion_stop", "arrived"]})
    assert lines[0] == ("3 stops: after the last sample 0.080 s (median), d_occ there 60.0 px, held |ω + ϖ| "
                        "1.00 rad/s, held |ϖ| 0.40 rad/s, the law's |ϖ| at the stop 6.00 rad/s")
    assert lines[1] == "the same 4 rooms under a 0.05 s hold: arrived 3, occlusion_stop 1"
    assert script.report([{"ending": "arrived"}], {}) == ["no run stopped on Remark 1 again"]


def test_a_folder_without_the_table_is_named(script, tmp_path, capsys):
    with pytest.raises(SystemExit, match="runs_100ms.csv: no such table"):
        script.main([str(tmp_path)])
    (tmp_path / "runs_100ms.csv").write_text("scenario,strategy,hold_s,status\n", encoding="utf-8")
    for bad, said in (("tau_ca=fast", "--set expects NAME=NUMBER, got 'tau_ca=fast'"), ("tau_cb=3", "tau_ca")):
        with pytest.raises(SystemExit):
            script.main([str(tmp_path), "--set", bad])
        assert said in capsys.readouterr().err   # argparse's message: the value, or the nearest parameter's name
    (tmp_path / "rooms.json").write_text(json.dumps({"params": {"tau_ca": 10.0}}), encoding="utf-8")
    assert script.study_params(tmp_path, [("beta_ca", 0.02), ("tau_ca", 8.0)]) == {"tau_ca": 8.0, "beta_ca": 0.02}
