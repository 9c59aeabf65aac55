"""Random rooms (vnav.study.rooms) and the study over them (vnav.study.roomstudy, vnav study --rooms)."""

import math
import re

import numpy as np
import pytest

from vnav.camera import project, visible
from vnav.cli import main
from vnav.robot import camera_pose
from vnav.study.rooms import START_OCCLUSION_PX, Knobs, generate
from vnav.study.roomstudy import classify, mcnemar, summarise, wilson
from vnav.scenario import load_scenario
from vnav.sensors import occlusion_candidates
from conftest import ROOT


def rooms(count=25, seed=7, knobs=Knobs()):
    return [load_scenario(f"{name}.yaml", text=text) for name, text in generate(count, seed, knobs)]


@pytest.mark.parametrize("knobs", [Knobs(), Knobs(clear_px=150.0)], ids=["defaults", "outside every Xi+"])
def test_every_room_meets_the_papers_assumptions(knobs):
    """Checked here from the geometry, not by the loader the generator uses: obstacles more than 2 d+ apart,
    the start and the goal pose outside every ξ+, the landmark in view and hidden by nothing at the start,
    no tall obstacle within clear_px of the features in the image there (1 px by default; D+ = 150 px: outside
    every Ξ+), obstacles within lateral_m of the straight way, heights as the knobs say."""
    for scene in rooms(knobs=knobs):
        d_plus, body = scene.envelopes.d_plus, scene.geometry.body_radius
        obs = scene.obstacles
        assert len(obs) == knobs.obstacles
        for i, a in enumerate(obs):
            for b in obs[i + 1:]:
                assert math.hypot(a.x - b.x, a.y - b.y) - a.radius - b.radius > 2 * d_plus
            assert math.hypot(a.x - scene.start[0], a.y - scene.start[1]) - a.radius - body > d_plus
            assert scene.goal_clearance(a) >= d_plus
            assert knobs.radius_m[0] - 1e-3 <= a.radius <= knobs.radius_m[1] + 1e-3
            assert a.height == knobs.low_height_m or knobs.tall_height_m[0] - 1e-3 <= a.height <= knobs.tall_height_m[1]
            # within lateral_m of the line from the start (the origin) towards the landmark
            bearing = math.atan2(scene.landmark.y, scene.landmark.x)
            assert abs(-a.x * math.sin(bearing) + a.y * math.cos(bearing)) <= knobs.lateral_m + 2e-3
        position, phi = camera_pose(np.array(scene.start), scene.geometry)
        X, Y, z = project(scene.landmark.points(), position, phi, scene.geometry.camera_height)
        assert np.all(visible(X, Y, z, scene.camera))
        lowest = float(np.min(scene.landmark.points()[:, 2]))
        candidates = occlusion_candidates(Y, z, [(o.x, o.y, o.radius, o.height) for o in obs], position, phi,
                                          scene.camera.y_max, lowest)
        assert not any(c.occluded for c in candidates)
        # no tall obstacle within clear_px of the features in the image (Remark 1 stops at 0.5 px)
        assert all(c.d_occ * scene.camera.focal_px > knobs.clear_px for c in candidates if c.source >= 0)


def test_the_rooms_with_a_tall_obstacle_near_the_features_at_the_start_are_those_clear_px_refuses():
    """The default draws rooms clear_px = D+ refuses (a tall obstacle within D+ of the features); where its room
    has none, clear_px = D+ keeps the same draw (each room's draws come from its own seeded generator)."""
    near, loose = [], rooms(30, seed=3)
    for scene in loose:
        position, phi = camera_pose(np.array(scene.start), scene.geometry)
        _, Y, z = project(scene.landmark.points(), position, phi, scene.geometry.camera_height)
        found = occlusion_candidates(Y, z, [(o.x, o.y, o.radius, o.height) for o in scene.obstacles], position,
                                     phi, scene.camera.y_max, 0.15)
        near.append(any(c.source >= 0 and c.d_occ * scene.camera.focal_px <= 150.0 for c in found))
    assert any(near) and not all(near)
    for scene, strict, was_near in zip(loose, rooms(30, seed=3, knobs=Knobs(clear_px=150.0)), near):
        assert (scene.obstacles == strict.obstacles and scene.landmark == strict.landmark) is (not was_near)


def test_the_default_rooms_put_obstacles_in_the_way_of_both_kinds():
    scenes = rooms(40, seed=1)
    lowest = 0.4 - 0.25
    tall = [o.height >= lowest for s in scenes for o in s.obstacles]
    assert 0.2 < np.mean(tall) < 0.8   # knobs.tall = 0.5: tall and low ones, in a few per room
    assert any(sum(o.height >= lowest for o in s.obstacles) == 0 for s in scenes)
    assert any(sum(o.height >= lowest for o in s.obstacles) >= 2 for s in scenes)


def test_a_room_depends_on_its_seed_and_index_only():
    few, more = generate(3, seed=11), generate(6, seed=11)
    assert few == more[:3]
    assert generate(3, seed=12) != few
    assert len({text for _, text in more}) == 6


def test_a_rooms_file_reads_back_to_what_was_checked():
    name, text = generate(1, seed=2)[0]
    scene = load_scenario(f"{name}.yaml", text=text)
    again = load_scenario(f"{name}.yaml", text=text)
    assert scene == again and scene.name == name and "seed 2" in scene.description


def test_knobs_no_room_can_have_are_refused_with_each_reason():
    knobs = Knobs(radius_m=(0.5, 0.1), tall=2.0, low_height_m=0.3, distance_m=(2.0, 3.0), obstacles=-1, clear_px=0.5)
    problems = " | ".join(knobs.problems())
    for part in ("radius_m: a range", "tall: a share", "low_height_m: a low obstacle is under the landmark's lowest "
                 "corner, 0.15 m", "distance_m: the landmark must be more than 3 m away", "obstacles: a whole",
                 "clear_px: from 1 px (twice the 0.5 px at which Remark 1 stops the robot)"):
        assert part in problems
    with pytest.raises(ValueError, match="radius_m"):
        generate(1, knobs=knobs)


def test_knobs_that_leave_no_place_say_why_after_the_draws():
    with pytest.raises(ValueError, match=r"no valid room in \d+ draws \(room 0 of seed 0\): no place 2 d\+"):
        generate(1, knobs=Knobs(obstacles=12, distance_m=(4.0, 5.0)))


def test_vnav_rooms_writes_scenario_files_and_names_bad_options(tmp_path, capsys):
    assert main(["rooms", "2", "--out", str(tmp_path), "--seed", "4", "--obstacles", "2"]) == 0
    files = sorted(tmp_path.glob("*.yaml"))
    assert [f.name for f in files] == ["room_4_0000.yaml", "room_4_0001.yaml"]
    assert len(load_scenario(files[0]).obstacles) == 2
    with pytest.raises(SystemExit) as stop:
        main(["rooms", "2", "--out", str(tmp_path), "--radius", "0.5", "0.1"])
    assert stop.value.code == 2
    assert "--radius: a range 0 < low <= high, got 0.5 0.1" in capsys.readouterr().err


def test_wilson_interval_is_the_closed_form():
    for k, n in ((0, 10), (7, 10), (98, 100), (1000, 1000)):
        z, p = 1.959963984540054, k / n
        centre = (p + z * z / (2 * n)) / (1 + z * z / n)
        half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
        low, high = wilson(k, n)
        assert low == pytest.approx(centre - half, abs=1e-12) and high == pytest.approx(centre + half, abs=1e-12)


def test_mcnemar_is_the_exact_binomial_tail():
    for b, c in ((0, 5), (3, 9), (10, 10)):
        n = b + c
        tail = sum(math.comb(n, i) for i in range(0, min(b, c) + 1)) / 2 ** n
        assert mcnemar(b, c) == pytest.approx(min(1.0, 2 * tail), rel=1e-12)
    assert mcnemar(0, 0) == 1.0


def _row(room, strategy, success, status="arrived", **extra):
    return {"scenario": room, "strategy": strategy, "success": success, "status": status, **extra}


def test_a_remark_1_stop_is_avoidable_where_the_other_strategy_arrived():
    ok, stop = _row("r", "dynamical", True), _row("r", "convex", False, "occlusion_unavoidable")
    assert classify(stop, ok).endswith("avoidable (the other strategy arrived)")
    assert classify(stop, _row("r", "dynamical", False, "collision")).endswith("not shown avoidable")
    from vnav.study.visibility import KEPT, LOST
    assert classify(stop, _row("r", "dynamical", False, "collision"), LOST).endswith("unavoidable (no path "
                                                                                    "keeps the landmark in view)")
    assert classify(stop, ok, LOST).endswith("avoidable (the other strategy arrived)")   # the other's run first
    assert classify(stop, None, KEPT).endswith("avoidable (a path keeps the landmark in view)")
    assert classify(_row("r", "convex", False, "collision"), ok) == "collision"
    assert classify(ok, stop) == "arrived"


def test_the_summary_pairs_rooms_and_counts_outcomes():
    rows = [_row("a", "convex", True), _row("a", "dynamical", True),
            _row("b", "convex", False, "occlusion_unavoidable"), _row("b", "dynamical", True),
            _row("c", "convex", False, "timeout"), _row("c", "dynamical", False, "collision")]
    summary = summarise(rows, {"a": 0, "b": 1, "c": 1}, {"a": "outside Ξ+", "b": "inside Ξ-", "c": "inside Ξ-"})
    convex, dynamical = summary["strategies"]["convex"], summary["strategies"]["dynamical"]
    assert (convex["arrived"], convex["runs"], dynamical["arrived"]) == (1, 3, 2)
    assert summary["paired"] == {"rooms": 3, "both": 1, "neither": 1, "only_convex": 0, "only_dynamical": 1,
                                 "mcnemar_p": 1.0}
    assert convex["outcomes"]["Remark-1 stop, avoidable (the other strategy arrived)"] == 1
    assert convex["by_tall_obstacles"][1] == {"runs": 2, "arrived": 0, "interval": wilson(0, 2),
                                              "statuses": {"occlusion_unavoidable": 1, "timeout": 1}}
    assert list(dynamical["by_start"]) == ["inside Ξ-", "outside Ξ+"]   # START_BANDS' order, empty ones left out
    assert dynamical["by_start"]["inside Ξ-"] == {"runs": 2, "arrived": 1, "interval": wilson(1, 2),
                                                 "statuses": {"arrived": 1, "collision": 1}}
    from vnav.study.roomreport import start_table
    assert "| continuous | convex | inside Ξ- | 2 | 0 | 0.0 % |" in "\n".join(start_table(
        {"controls": {"continuous": summary}}))


def test_the_success_against_the_knobs_reads_each_rooms_draw():
    """The distance, bearing and pan offset of a room from its geometry, in the bands of the knobs' ranges, and
    the summary's success by band."""
    from vnav.study.roomstudy import PLACED_BANDS, placed_bands, placed_values, room_facts
    from vnav.study.roomreport import knob_table
    knobs = Knobs(clear_px=START_OCCLUSION_PX)
    scenes = rooms(6, seed=2, knobs=knobs)
    for scene in scenes:
        values = placed_values(scene)
        assert knobs.distance_m[0] - 1e-3 <= values["distance_m"] <= knobs.distance_m[1] + 1e-3
        assert values["bearing_deg"] <= knobs.bearing_deg + 1e-2 and values["pan_deg"] <= knobs.pan_deg + 1e-2
        x, y = scene.landmark.x, scene.landmark.y   # the start is the origin, heading 0
        assert values["distance_m"] == pytest.approx(math.hypot(x, y))
        assert values["pan_deg"] == pytest.approx(abs(math.degrees(scene.start[3] - math.atan2(y, x))))
    bands = placed_bands(knobs)
    assert [v for b in bands["distance_m"] for v in b[:2]] == pytest.approx([6, 7, 7, 8, 8, 9])
    assert len(bands["pan_deg"]) == PLACED_BANDS and bands["pan_deg"][-1][1] == knobs.pan_deg
    import tempfile
    from vnav.study.rooms import write_rooms
    with tempfile.TemporaryDirectory() as folder:
        paths = write_rooms(generate(6, 2, knobs), folder)
        _, _, placed = room_facts(paths, knobs)
    names = [s.name for s in scenes]
    for name, scene in zip(names, scenes):
        value = placed_values(scene)["distance_m"]
        low, high, label = next(b for b in bands["distance_m"] if b[2] == placed["distance_m"]["rooms"][name])
        assert low - 1e-9 <= value <= high + 1e-9
    rows = [_row(n, st, i % 2 == 0) for i, n in enumerate(names) for st in ("convex", "dynamical")]
    summary = summarise(rows, {n: 0 for n in names}, None, None, placed)
    by_distance = summary["strategies"]["convex"]["by_knob"]["distance_m"]
    assert sum(g["runs"] for g in by_distance.values()) == 6
    assert sum(g["arrived"] for g in by_distance.values()) == 3
    text = "\n".join(knob_table({"controls": {"continuous": summary}}))
    assert "| continuous | convex | the landmark's distance |" in text


def test_the_start_band_is_the_nearest_silhouette_against_the_envelopes():
    from vnav.scenario import Envelopes
    from vnav.study.roomstudy import START_BANDS, start_band
    env = Envelopes()
    assert [start_band(px) for px in (0.7, env.D_minus, 50.01, env.D_0, 149.0, env.D_plus, 150.5, math.inf)] == \
        [START_BANDS[0]] * 2 + [START_BANDS[1]] * 2 + [START_BANDS[2]] * 2 + [START_BANDS[3]] * 2
    test3 = load_scenario(ROOT / "vnav" / "models" / "scenarios" / "test3.yaml")
    from vnav.study.rooms import nearest_occluder_px
    assert start_band(nearest_occluder_px(test3)) == "inside Ξ-"   # O1 at 49 px in the first image


def test_the_failures_drawn_are_one_room_of_each_kind_first_the_collisions():
    from vnav.study.roomreport import representative_failures
    rows = [_row("r2", "dynamical", False, "collision"), _row("r1", "dynamical", False, "collision"),
            _row("r1", "convex", False, "occlusion_unavoidable"), _row("r3", "convex", False, "occlusion_unavoidable"),
            _row("r4", "dynamical", False, "timeout"), _row("r5", "convex", True)]
    assert representative_failures(rows) == [("r1", "dynamical", "collision"),
                                             ("r3", "convex", "occlusion_unavoidable"),
                                             ("r4", "dynamical", "timeout")]
    assert representative_failures([_row("r5", "convex", True)]) == []


def test_vnav_study_runs_both_strategies_in_each_room_and_resumes(tmp_path):
    """Two short rooms (20 s: most runs time out), continuous control: a row per room and strategy, the
    report's tables; run again with --resume, nothing is made again and the tables are the same."""
    args = ["study", "--rooms", "2", "--control", "continuous", "--out", str(tmp_path), "--jobs", "1", "--quiet",
            "--room-t-end", "20", "--obstacles", "1"]
    assert main(args) == 0
    table = (tmp_path / "runs_continuous.csv").read_text()
    assert len(table.strip().splitlines()) == 1 + 4
    report = (tmp_path / "rooms.md").read_text()
    assert "| continuous | convex | 2 |" in report and "McNemar" in report
    # the command that makes it again, not where it was written
    assert "`vnav study --rooms 2 --seed 0 --control continuous --obstacles 1 --room-t-end 20`" in report
    assert (tmp_path / "figures" / "rooms_clutter.png").exists()
    drawn = sorted(p.name for p in (tmp_path / "figures").glob("*_compare.png"))   # a failing room, redrawn
    assert drawn and all(f"figures/{name}" in report for name in drawn)
    assert main(args + ["--resume"]) == 0
    again = (tmp_path / "runs_continuous.csv").read_text()
    assert again == table   # the rows read back, none made again: even their wall times are the ones written


def test_vnav_study_set_runs_every_room_with_that_parameter_and_says_so(tmp_path, capsys):
    """--set tau_ca=10: each row carries the value, each run is the one vnav.runner.run gives with it, and the
    report and its command name it; a name no model has is a usage error before any run."""
    import csv
    from vnav.runner import run
    from vnav.study.metrics import run_metrics
    args = ["study", "--rooms", "1", "--control", "continuous", "--out", str(tmp_path), "--jobs", "1", "--quiet",
            "--room-t-end", "6", "--obstacles", "1"]
    with pytest.raises(SystemExit):
        main(args + ["--set", "tau_cb=10"])
    assert "did you mean 'tau_ca'" in capsys.readouterr().err
    assert not (tmp_path / "runs_continuous.csv").exists()
    assert main(args + ["--set", "tau_ca=10"]) == 0
    rows = {r["strategy"]: r for r in csv.DictReader(open(tmp_path / "runs_continuous.csv"))}
    assert {r["tau_ca"] for r in rows.values()} == {"10.0"}
    room = tmp_path / "rooms" / "room_0_0000.yaml"
    for strategy, row in rows.items():
        scenario, trace = run(room, strategy, params={"tau_ca": 10.0})
        assert float(row["min_clearance_m"]) == pytest.approx(
            run_metrics(scenario, trace, strategy)["min_clearance_m"], rel=1e-9)
    report = (tmp_path / "rooms.md").read_text()
    assert "--control continuous --set tau_ca=10 --obstacles 1" in report
    assert "both strategies and the models' gains but tau_ca = 10." in report


def test_vnav_model_reads_lists_every_parameter_its_code_subscripts():
    """vnav.model.READS, with the models' expressions, is what a run depends on: every parameter name the
    code of vnav.model and vnav.system reads by subscript is in it, and the τ of eq (26) are not."""
    import re
    from vnav.model import READS
    from vnav.runner import load, strategy_model
    params = set(load(strategy_model("dynamical")).params)
    source = "".join((ROOT / "vnav" / name).read_text() for name in ("model.py", "system.py"))
    subscripted = set(re.findall(r"""\[["']([A-Za-z_]\w*)["']\]""", source)) & params
    assert subscripted - {"tau_vs", "tau_oa", "tau_ca"} <= READS
    assert not READS & {"tau_vs", "tau_oa", "tau_ca"}
    assert READS <= params


def test_a_sweep_of_a_parameter_nothing_reads_warns_and_its_runs_are_alike(capsys):
    """`vnav sweep ... --strategy convex dynamical --set tau_ca=2,3` gave identical convex rows with no word:
    convex combination declares tau_ca and never reads it.  Now a warning says so before the runs, and the
    rows show it is true; dynamical sequencing, which reads it, gets no warning."""
    free = str(ROOT / "tests" / "scenarios" / "free.yaml")
    assert main(["sweep", free, "--strategy", "convex", "dynamical", "--set", "tau_ca=2,6", "--t-end", "3",
                 "--quiet", "--jobs", "1"]) == 0
    err = capsys.readouterr().err
    assert "--set tau_ca: vnav_convex declares it but nothing of the convex strategy reads it" in err
    assert "dynamical strategy" not in err
    assert main(["sweep", free, "--strategy", "convex", "--set", "lambda_vs=0.05,0.2", "--t-end", "3", "--quiet",
                 "--jobs", "1"]) == 0
    assert "reads it" not in capsys.readouterr().err
    from vnav.study.sweep import SweepWarning, sweep, untimed
    with pytest.warns(SweepWarning, match="tau_ca"):
        a, b = untimed(sweep([free], ["convex"], {"tau_ca": [2.0, 6.0]}, t_end=3, jobs=1, progress=False))
    assert a.pop("tau_ca") != b.pop("tau_ca") and a == b   # what the warning said: the same run twice


def test_the_room_failures_script_runs_the_failures_again_with_each_change(tmp_path, capsys):
    import importlib.util
    assert main(["study", "--rooms", "1", "--control", "continuous", "--out", str(tmp_path), "--jobs", "1",
                 "--quiet", "--room-t-end", "5", "--obstacles", "1"]) == 0
    spec = importlib.util.spec_from_file_location("room_failures", ROOT / "scripts" / "room_failures.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    capsys.readouterr()
    assert module.main([str(tmp_path), "--strategy", "dynamical", "--status", "timeout", "--rooms", "1",
                        "--set", "lambda_vs=0.2", "--t-end", "5"]) == 0
    out = capsys.readouterr().out
    assert "1 runs of dynamical ended in timeout" in out
    assert "as in the study: timeout at 5.0 s" in out and "lambda_vs=0.2: " in out


def test_a_remark_1_stop_says_what_the_features_met_and_the_controller_then(tmp_path):
    """Room 4 of seed 0: convex combination stops on Remark 1 within seconds, a tall obstacle's silhouette
    reaching lost_px of the features (the guard's instant: d_occ = lost_px there)."""
    from vnav import model as functions
    from vnav.study.metrics import run_metrics, stop_cause
    from vnav.study.rooms import generate, write_rooms
    from vnav.runner import run
    path = write_rooms(generate(5, 0), tmp_path)[4]
    scenario, trace = run(path, "convex", t_end=20.0)
    assert trace.final_mode == "occlusion_stop"
    danger, controller = stop_cause(trace)
    seg = [s for s in trace.segments if s.mode != "occlusion_stop"][-1]
    ns = trace.namespace(seg.mode, seg.t1, seg.x[-1], seg.discrete)
    assert danger == "obstacle" and functions.occluder(ns) >= 0
    assert abs(functions.d_occ_px(ns) - trace.params["lost_px"]) < 1e-6
    metrics = run_metrics(scenario, trace, "convex")
    assert (metrics["stop_danger"], metrics["stop_controller"]) == (danger, controller)
    assert controller in ("vs", "oa", "ca", "blend")
    arrived = run(path, "convex", t_end=1.0)[1]
    assert stop_cause(arrived) == (None, None)


def test_the_report_counts_the_stops_by_danger_and_controller():
    from vnav.study.roomreport import stop_table
    rows = [_row("a", "convex", False, "occlusion_unavoidable", stop_danger="obstacle", stop_controller="oa"),
            _row("b", "convex", False, "occlusion_unavoidable", stop_danger="obstacle", stop_controller="oa"),
            _row("c", "convex", False, "occlusion_unavoidable", stop_danger="image side", stop_controller="ca"),
            _row("a", "dynamical", True), _row("b", "dynamical", True), _row("c", "dynamical", True)]
    study = {"controls": {"continuous": summarise(rows, {"a": 1, "b": 1, "c": 0})}}
    table = stop_table(study)
    assert "| continuous | convex | obstacle | oa | 2 |" in table
    assert "| continuous | convex | image side | ca | 1 |" in table
    assert not any("dynamical" in line for line in table)


@pytest.mark.parametrize("variant", ["sight", "occluder", "bend", "bound"])
def test_the_method_variants_script_runs_each_room_both_ways_and_counts_every_run(tmp_path, capsys, monkeypatch,
                                                                                  variant):
    import importlib
    assert main(["study", "--rooms", "2", "--control", "continuous", "--out", str(tmp_path), "--jobs", "1",
                 "--quiet", "--room-t-end", "5", "--obstacles", "1"]) == 0
    monkeypatch.syspath_prepend(str(ROOT / "scripts"))   # importable by name in its worker processes
    module = importlib.import_module("method_variants")
    capsys.readouterr()
    assert module.main([str(tmp_path), "--variant", variant, "--rooms", "2", "--jobs", "1", "--t-end", "5"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("2 rooms from room_0_0000")
    counts = {}
    for line in lines[1:]:   # "convex    the models arrived 1, occlusion_stop 1"
        strategy, label, ends = re.match(r"(convex|dynamical)\s+(the models|sight|occluder|bend|bound)\s+(.*)",
                                         line).groups()
        counts[(strategy, label)] = sum(int(part.split()[-1]) for part in ends.split(", "))
    strategies = ("convex",) if variant == "bound" else ("convex", "dynamical")
    assert counts == {(s, l): 2 for s in strategies for l in ("the models", variant)}


def test_the_bound_variant_scales_each_controller_down_along_its_direction(monkeypatch):
    import importlib
    from vnav import system
    from vnav.runner import run
    monkeypatch.syspath_prepend(str(ROOT / "scripts"))
    for name in ("qdot_vs", "qdot_oa", "qdot_ca"):   # put back after the test
        monkeypatch.setattr(system.Snapshot, name, getattr(system.Snapshot, name))
    _, trace = run(ROOT / "vnav" / "models" / "scenarios" / "test1.yaml", "convex", t_end=0.2)
    seg = trace.segments[0]
    free = np.asarray(trace.namespace(seg.mode, seg.t[0], seg.x[0], seg.discrete)["snap"].qdot_vs, dtype=float)
    importlib.import_module("method_variants").bounded_controllers(0.05, 0.02)
    bounded = np.asarray(trace.namespace(seg.mode, seg.t[0], seg.x[0], seg.discrete)["snap"].qdot_vs, dtype=float)
    assert abs(bounded[0]) <= 0.05 + 1e-12 and np.all(np.abs(bounded[1:]) <= 0.02 + 1e-12)
    scale = bounded / free
    assert np.allclose(scale, scale[0]) and 0 < scale[0] < 1   # the same direction, shorter


def test_the_hold_pairs_count_each_room_once_by_both_outcomes():
    from vnav.study.roomreport import hold_table
    from vnav.study.roomstudy import hold_pairs
    rng = np.random.default_rng(3)
    names = [f"r{i}" for i in range(40)]
    statuses = ("arrived", "occlusion_unavoidable", "collision", "timeout")
    tables = {}
    for control in ("continuous", "100ms"):
        tables[control] = [_row(n, s, status == "arrived", status) for n in names for s in ("convex", "dynamical")
                           for status in [statuses[rng.integers(4)]]]
    tables["100ms"] = [r for r in tables["100ms"] if r["scenario"] != "r0"]   # a room held control did not run
    pairs = hold_pairs(tables["continuous"], tables["100ms"])
    for strategy in ("convex", "dynamical"):
        steady = {r["scenario"]: r for r in tables["continuous"] if r["strategy"] == strategy}
        held = {r["scenario"]: r for r in tables["100ms"] if r["strategy"] == strategy}
        p = pairs[strategy]
        assert p["rooms"] == 39 == p["both"] + p["only_continuous"] + p["only_held"] + p["neither"]
        assert p["only_held"] == sum(held[n]["success"] and not steady[n]["success"] for n in held)
        assert p["both"] == sum(held[n]["success"] and steady[n]["success"] for n in held)
        lost = [held[n]["status"] for n in held if steady[n]["success"] and not held[n]["success"]]
        assert p["lost"] == {status: lost.count(status) for status in set(lost)}
        assert sum(p["lost"].values()) == p["only_continuous"]
    line = next(row for row in hold_table({"hold_pairs": pairs}) if row.startswith("| convex |"))
    p = pairs["convex"]
    assert line.startswith(f"| convex | 39 | {p['both']} | {p['only_continuous']} | {p['only_held']} | {p['neither']} |")
    assert ("Remark-1 stop" in line) == ("occlusion_unavoidable" in p["lost"])
    assert hold_table({}) == []
