"""The two sequencing automata: continuity, eq (25)/(26), sampling, Remark 1."""

import numpy as np
import pytest

from vnav.metrics import run_metrics, switch_jumps
from vnav.runner import run
from conftest import MODELS, ROOT

SCENARIOS = ROOT / "tests" / "scenarios"


def test_dynamical_sequencing_is_continuous_at_every_switch():
    scenario, trace = run(MODELS / "scenarios" / "test2.yaml", "dynamical", t_end=16.0)
    jumps = [s for s in switch_jumps(trace) if "jump" in s]
    kinds = {s["to"] for s in jumps}
    assert {"ca", "vs"} <= kinds and len(jumps) >= 3
    assert max(s["jump"] for s in jumps) < 1e-6
    # and the control does move: the switches are not between zero controls
    q = trace.evaluate("qdot")
    assert np.max(np.abs(q[:, 0])) > 0.1


def test_second_order_dynamics_eq25_matches_eq26_with_k1_k2():
    """k1 = λ + τ, k2 = λτ: eq (25) and (26) give the same motion in visual servoing."""
    _, first = run(SCENARIOS / "free.yaml", "dynamical", t_end=30.0, rtol=1e-10, atol=1e-12)
    _, second = run(SCENARIOS / "free.yaml", "dynamical2", t_end=30.0, rtol=1e-10, atol=1e-12)
    assert [e.name for e in first.events] == [e.name for e in second.events] == ["begin"]
    for t in (2.0, 5.0, 10.0, 20.0, 30.0):
        np.testing.assert_allclose(first.at(t)[:4], second.at(t)[:4], atol=1e-6)
    moved = np.linalg.norm(first.at(30.0)[:2] - first.at(0.0)[:2])
    assert moved > 1.0


def test_sampled_control_is_held_between_exact_ticks():
    _, trace = run(SCENARIOS / "free.yaml", "dynamical", sampled=0.1, t_end=3.0)
    ticks = [e for e in trace.events if e.name == "sample_vs"]
    assert [e.t for e in ticks] == [k * 0.1 for k in range(len(ticks))]
    assert len(ticks) == 31
    held = trace.discrete("u")
    for seg in trace.segments:
        if len(seg.t) > 1:
            # inside a segment the applied control is the held value: v = dl/dt is constant
            v = np.diff(seg.x[:, 4]) / np.diff(seg.t)
            np.testing.assert_allclose(v, seg.discrete["u"][0], atol=1e-7)
    assert held.shape[1] == 3


def test_unavoidable_occlusion_stops_the_robot_with_a_status():
    scenario, trace = run(SCENARIOS / "hidden.yaml", "dynamical")
    metrics = run_metrics(scenario, trace, "dynamical")
    assert metrics["status"] == "occlusion_unavoidable"
    assert metrics["success"] is False
    assert trace.final_mode == "occlusion_stop"
    assert trace.status == "terminal"


@pytest.mark.parametrize("strategy", ["convex", "dynamical"])
def test_metrics_have_the_guide_fields(strategy):
    scenario, trace = run(MODELS / "scenarios" / "test1.yaml", strategy, t_end=8.0)
    m = run_metrics(scenario, trace, strategy)
    for key in ("success", "status", "collision", "occlusion", "min_clearance_m", "final_feature_error_px",
                "t_final_s", "switches", "max_control_jump", "path_length_m"):
        assert key in m
    assert m["status"] == "timeout" and m["t_final_s"] == pytest.approx(8.0)
    assert all({"t", "from", "to"} <= set(s) for s in m["switches"])
    # path length against the integral of |v| on the same samples
    assert m["path_length_m"] == pytest.approx(np.sum(np.abs(np.diff(trace.state("l")))), rel=0.02)


def test_manoeuvres_count_reversals_between_real_motions():
    from vnav.metrics import count_manoeuvres
    t = np.linspace(0, 10, 1001)
    assert count_manoeuvres(0.3 * np.sin(2 * np.pi * t / 4)) == 4        # sign changes at 2, 4, 6, 8 s
    assert count_manoeuvres(np.r_[-0.005, np.full(50, 0.2)]) == 0         # a creep at the start
    assert count_manoeuvres(np.r_[np.full(5, 0.2), np.full(5, -0.2), np.full(5, 0.2)]) == 2
