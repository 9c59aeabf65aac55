"""Scenario files: located errors and warnings."""

import pytest

from hybrid import ModelError
from vnav.scenario import ScenarioWarning, load_scenario
from conftest import MODELS

GOOD = """\
name: t
robot:
  start: {x: 0.0, y: 0.0, theta_deg: 0.0, pan_deg: 0.0}
landmark: {x: 6.0, y: 0.0, height: 0.4, size: 0.5, facing_deg: 180}
goal: {distance: 2.0}
obstacles:
  - {name: A, x: 2.0, y: 1.0, radius: 0.3, height: 0.2}
  - {name: B, x: 4.0, y: -1.0, radius: 0.3, height: 0.2}
"""


def errors(text):
    with pytest.raises(ModelError) as info:
        load_scenario("s.yaml", text=text)
    return info.value.lines


def test_good_scenario_loads():
    s = load_scenario("s.yaml", text=GOOD)
    assert len(s.obstacles) == 2 and s.goal_distance == 2.0


@pytest.mark.parametrize("name", ["test1", "test2", "test3"])
def test_paper_scenarios_load(name):
    s = load_scenario(MODELS / "scenarios" / f"{name}.yaml")
    assert s.envelopes.D_minus == 50 and s.envelopes.d_plus == 0.7


def test_robot_inside_obstacle_is_located():
    lines = errors(GOOD.replace("x: 2.0, y: 1.0", "x: 0.3, y: 0.2"))
    assert lines[0].startswith("s.yaml:3:10: robot.start: the robot") and "obstacle 'A'" in lines[0]


def test_obstacles_closer_than_two_d_plus_warn_naming_both():
    with pytest.warns(ScenarioWarning, match=r"s.yaml:8:5: obstacles 'A' and 'B' are 0.\d+ m apart"):
        # B moved near A, lowered below the landmark's lowest corner so that it hides none of it
        load_scenario("s.yaml", text=GOOD.replace("x: 4.0, y: -1.0, radius: 0.3, height: 0.2",
                                                  "x: 2.5, y: 0.3, radius: 0.3, height: 0.1"))


def test_landmark_out_of_view_is_an_error():
    lines = errors(GOOD.replace("pan_deg: 0.0", "pan_deg: 90.0"))
    assert any(line.startswith("s.yaml:4:11: landmark: not entirely in view") for line in lines), lines


def test_landmark_facing_away_from_the_robot_is_an_error_at_its_field():
    # Seen from behind, the landmark's image is mirrored and the goal is on its far side: such a run
    # went 37 m at 8.5 m/s before this check.
    lines = errors(GOOD.replace("facing_deg: 180", "facing_deg: 10"))
    assert any(line.startswith("s.yaml:4:64: landmark: the camera starts") and "e.g. facing_deg 180" in line
               for line in lines), lines
    # edge-on but still in front (the plane's normal 95° off the line of sight): accepted
    assert load_scenario("s.yaml", text=GOOD.replace("facing_deg: 180", "facing_deg: 95")).landmark


def test_mistyped_and_missing_fields():
    lines = errors(GOOD.replace("radius: 0.3, height: 0.2}\n  - {name: B", "raduis: 0.3, height: 0.2}\n  - {name: B")
                   .replace("goal: {distance: 2.0}\n", ""))
    assert any("unknown field 'raduis' in obstacle 1; did you mean 'radius'?" in l and l.startswith("s.yaml:6:")
               for l in lines), lines
    assert any("missing section 'goal'" in l for l in lines)
    assert any("obstacle 1: missing field 'radius'" in l for l in lines)


def test_number_with_wrong_type():
    lines = errors(GOOD.replace("size: 0.5", "size: big"))
    assert lines == ["s.yaml:4:47: landmark: 'size' must be a number, got 'big'"]


def test_test3_is_a_cluttered_room_with_occluding_and_non_occluding_obstacles():
    """Issue 4: at least 5 obstacles, some able to hide the landmark and some not."""
    s = load_scenario(MODELS / "scenarios" / "test3.yaml")
    lowest = min(p[2] for p in s.landmark.points())
    tall = [ob.name for ob in s.obstacles if ob.height >= lowest]
    short = [ob.name for ob in s.obstacles if ob.height < lowest]
    assert len(s.obstacles) >= 5 and tall and short, (tall, short)


def test_negative_sonar_noise_is_located():
    lines = errors(GOOD + "sensing: {collision: sonar, noise_m: -0.01}\n")
    assert any(l.startswith("s.yaml:9:") and "'noise_m' is a standard deviation" in l for l in lines), lines


@pytest.mark.parametrize("seed", ["1.5", "-1", ".inf"])
def test_a_seed_that_no_generator_takes_is_located_not_cut_to_a_whole_number_or_left_to_the_run(seed):
    """A seed of 1.5 was cut to 1 without a word, and -1 loaded and ended the run in an error at t = 0."""
    lines = errors(GOOD + f"sensing: {{collision: sonar, noise_m: 0.01, seed: {seed}}}\n")
    assert len(lines) == 1 and lines[0].startswith("s.yaml:9:50: sensing: 'seed' "), lines
    assert "whole number >= 0" in lines[0] or "must be a number" in lines[0]
    assert load_scenario("s.yaml", text=GOOD + "sensing: {collision: sonar, noise_m: 0.01, seed: 7}\n").seed == 7


def test_a_description_is_free_text_and_fields_indented_under_it_are_an_error():
    assert load_scenario("s.yaml", text=GOOD + "description: a room\n").description == "a room"
    assert load_scenario("s.yaml", text=GOOD).description == ""
    lines = errors(GOOD + "description:\n  t_end: 50\n")
    assert lines == ["s.yaml:10:3: 'description' is free text, got a mapping (fields indented under it?)"]


def test_the_example_of_docs_scenarios_md_loads_and_runs():
    """The documented example stays a valid scenario (and the sonar section in it works)."""
    import re
    from conftest import ROOT
    from vnav.runner import run
    text = (ROOT / "docs" / "scenarios.md").read_text()
    example = re.search(r"## Example\n\n```yaml\n(.*?)```", text, re.S).group(1)
    s = load_scenario("example.yaml", text=example)
    assert s.sensing == "sonar" and s.sonar_noise == 0.01 and [o.name for o in s.obstacles] == ["pole", "box"]
    _, trace = run(s, "dynamical", t_end=3.0)
    assert trace.status == "completed"
    ticks = [e.t for e in trace.events if e.name.startswith("sonar_fire")]
    assert ticks[:3] == pytest.approx([0.04, 0.08, 0.12], abs=1e-12)


def test_gains_are_checked_at_load_naming_the_field():
    lines = errors(GOOD + "gains: {lamda_ca: 2.0, tau_ca: -3, beta_ca: -0.1, damping_oa: 0}\n")
    assert any(l.startswith("s.yaml:9:9: unknown field 'lamda_ca' in gains; did you mean 'lambda_ca'?") for l in lines)
    assert any(l.startswith("s.yaml:9:" ) and "'tau_ca': the gain must be > 0, got -3.0" in l for l in lines), lines
    assert any("'beta_ca': the gain must be >= 0, got -0.1" in l for l in lines), lines
    assert not any("damping_oa" in l for l in lines)           # 0 is allowed: no damping
    s = load_scenario("s.yaml", text=GOOD + "gains: {lambda_ca: 2.0, beta_ca: 0}\n")
    assert s.gains == {"lambda_ca": 2.0, "beta_ca": 0.0}


def test_every_vnav_model_carries_the_same_gains():
    """The paper's tests use one set of gains for both strategies: each model file must hold DEFAULT_GAINS."""
    from hybrid import load_model
    from vnav.system import DEFAULT_GAINS
    files = sorted(MODELS.glob("vnav_*.yaml")) + sorted((MODELS / "controllers").glob("*.yaml"))
    assert len(files) >= 6
    for path in files:
        params = load_model(path).params
        assert {k: params[k] for k in DEFAULT_GAINS} == DEFAULT_GAINS, path.name


def test_a_world_that_cannot_be_is_an_error_at_its_field():
    """A landmark below the floor, a camera below it, a body of negative radius, two obstacles of one name and
    a name that is a list were all taken, and ran (the landmark at height -1 m gave a 440 px error at the start,
    the negative body a clearance of 1000 m)."""
    assert errors(GOOD.replace("height: 0.4, size: 0.5", "height: 0.2, size: 0.5")) == [
        "s.yaml:4:36: landmark: its lower edge (height - size/2 = -0.05 m) is below the floor; 'height' is the "
        "height of its centre"]
    geometry = GOOD.replace("pan_deg: 0.0}\n", "pan_deg: 0.0}\n  geometry: {body_radius: -0.1, camera_height: 0}\n")
    assert errors(geometry) == [
        "s.yaml:4:27: robot.geometry: 'body_radius' must be >= 0 (0: a point robot), got -0.1",
        "s.yaml:4:48: robot.geometry: 'camera_height' is the camera's height above the floor and must be positive, "
        "got 0"]
    assert errors(GOOD.replace("name: B", "name: A")) == [
        "s.yaml:8:12: obstacle 2: name 'A' is obstacle 1's already; give each obstacle its own"]
    assert errors(GOOD.replace("name: t", "name: [t]")) == ["s.yaml:1:7: the scenario: 'name' must be text, got a list"]
    # on the floor exactly, a point robot, and obstacles named by number or not at all
    edge = GOOD.replace("height: 0.4, size: 0.5", "height: 0.25, size: 0.5").replace("name: A", "name: 7")
    s = load_scenario("s.yaml", text=edge.replace("name: B, ", "").replace(
        "pan_deg: 0.0}\n", "pan_deg: 0.0}\n  geometry: {body_radius: 0}\n"))
    assert [ob.name for ob in s.obstacles] == ["7", "O2"] and s.geometry.body_radius == 0.0
