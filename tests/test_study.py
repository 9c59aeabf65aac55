"""Findings of the study (docs/results.md), pinned so that a regression is caught.

These are full runs of the paper's tests; each takes a few seconds.
"""

import pytest

from vnav.metrics import run_metrics
from vnav.runner import run
from conftest import MODELS


def metrics(test, strategy, sampled=None):
    scenario, trace = run(MODELS / "scenarios" / f"{test}.yaml", strategy, sampled=sampled)
    return run_metrics(scenario, trace, strategy)


@pytest.mark.parametrize("test", ["test1", "test2", "test3"])
def test_dynamical_sequencing_succeeds_with_continuous_control(test):
    m = metrics(test, "dynamical")
    assert m["success"], m["status"]
    assert not m["collision"] and not m["occlusion"]
    assert m["final_feature_error_px"] < 1.0
    assert m["max_control_jump"] < 1e-6
    assert any(s["to"] == "ca" for s in m["switches"])   # collision avoidance was needed


def test_convex_combination_jumps_when_the_danger_changes():
    m = metrics("test2", "convex")
    assert m["success"], m["status"]
    jumps = [s for s in m["switches"] if "jump" in s]
    flag_jumps = [s["jump"] for s in jumps if not s["name"].startswith("retarget")]
    retarget_jumps = [s["jump"] for s in jumps if s["name"].startswith("retarget")]
    # the flags of eq (18)-(19) switch continuously: mu is continuous at each of them
    assert max(flag_jumps) < 1e-6
    # re-selecting the nearest danger (Remark 1) changes q_oa / q_ca, and eq (17) passes the jump on
    assert max(retarget_jumps) > 1e-3


@pytest.mark.parametrize("test", ["test1", "test3"])
def test_convex_combination_succeeds_after_leave_with_the_time_ramp(test):
    m = metrics(test, "convex")
    assert m["success"], m["status"]
    names = [s["name"] for s in m["switches"]]
    assert "avoid_on" in names and "leave" in names   # mu_coll reached 1 and came back down


def test_convex_combination_with_eq19_alone_circles_after_leave():
    """With eq (19) alone, mu_coll stays near 1 on xi0 after LEAVE: a limit cycle (docs/theory.md)."""
    scenario, trace = run(MODELS / "scenarios" / "test1.yaml", "convex", params={"leave_ramp_s": float("inf")})
    m = run_metrics(scenario, trace, "convex")
    assert m["status"] == "timeout" and not m["collision"]
    assert any(s["name"] == "leave" for s in m["switches"])
    assert m["path_length_m"] > 20.0
