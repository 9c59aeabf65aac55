"""Each controller of section 3.1.1 alone, in closed loop on the engine."""

import dataclasses
import math
import warnings

import numpy as np
import pytest

from vnav.runner import run
from vnav.scenario import load_scenario
from conftest import ROOT

SCENARIOS = ROOT / "tests" / "scenarios"


def along(trace, function):
    return trace.evaluate(lambda ns: function(ns["snap"]))


@pytest.mark.parametrize("start", [(0.0, 0.0, 0, 0), (0.5, 0.6, -10, 5), (1.0, -0.7, 15, -20), (-0.5, 0.3, 5, -15),
                                   (1.5, 0.0, -5, 10)])
def test_visual_servoing_alone_converges_from_free_space_starts(start):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        base = load_scenario(SCENARIOS / "occluder.yaml")
    x, y, theta, pan = start
    scenario = dataclasses.replace(base, obstacles=(), start=(x, y, math.radians(theta), math.radians(pan)))
    # a faster gain than the study's keeps the test short; the law is eq (13) all the same
    _, trace = run(scenario, "vs", t_end=60.0, params={"lambda_vs": 0.2})
    assert trace.status == "completed"
    error = along(trace, lambda s: s.feature_error_px)
    assert error[-1] < 1.0
    assert np.all(along(trace, lambda s: s.in_view))
    # eq (13) imposes e_vs(t) = e_vs(0) exp(-γ t) exactly
    e0 = np.linalg.norm(along(trace, lambda s: s.e_vs)[0])
    e_end = np.linalg.norm(trace.evaluate(lambda ns: ns["snap"].e_vs, t=[20.0])[0])
    assert e_end == pytest.approx(e0 * math.exp(-0.2 * 20.0), rel=1e-4)


def test_collision_avoidance_alone_settles_on_xi0_at_reference_speed():
    _, trace = run(SCENARIOS / "ring.yaml", "ca", t_end=40.0)
    delta = along(trace, lambda s: s.path[0])
    clearance = trace.evaluate("clearance")
    v = trace.evaluate("qdot")[:, 0]
    assert abs(delta[-1]) < 0.01
    assert np.min(clearance) > 0.0
    assert v[-1] == pytest.approx(0.25, abs=1e-3)   # v_r
    # the robot went round the obstacle on xi0: its distance to the centre is r + body + d0
    x, y = trace.final_state["x"], trace.final_state["y"]
    assert math.hypot(x, y) == pytest.approx(0.4 + 0.25 + 0.5, abs=0.01)


def test_occlusion_avoidance_alone_pushes_the_occluder_out_keeping_the_landmark():
    _, trace = run(SCENARIOS / "occluder.yaml", "oa", t_end=30.0)
    d_bord = along(trace, lambda s: s.occlusion.d_bord if s.occlusion.source >= 0 else 0.0) * 554.3
    assert d_bord[0] > 200
    # pushed onto the image side; once within 0.5 px it is let go and the image side is avoided instead,
    # until it comes back 2 px into the image (the re-selection hysteresis, docs/theory.md)
    assert d_bord[-1] < 2.0
    assert np.min(d_bord[len(d_bord) // 2:]) < 0.5 + 1e-6
    assert np.all(along(trace, lambda s: s.in_view))
    assert not np.any(trace.evaluate("occluded"))


@pytest.mark.parametrize("kwargs, message", [
    ({"strategy": "foo"}, "unknown strategy 'foo'; choose one of ['ca', 'convex', 'dynamical', 'dynamical2', 'oa', 'vs']"),
    ({"strategy": ["convex"]}, "unknown strategy ['convex']; choose one of"),   # was TypeError: unhashable
    ({"params": [1]}, "params: a mapping of parameter names to values, got [1]"),   # was TypeError
    ({"params": {"lamda_ca": 1.0}}, "'lamda_ca' (did you mean 'lambda_ca'?): not a parameter of vnav_convex.yaml"),
    ({"hold": "0.1"}, "hold: the hold period must be a number of seconds >= 0"),
])
def test_run_names_what_is_wrong_with_its_arguments_before_the_run(kwargs, message):
    args = {"strategy": "convex", **kwargs}
    with pytest.raises(ValueError) as info:
        run(ROOT / "vnav" / "models" / "scenarios" / "test1.yaml", args.pop("strategy"), t_end=0.5, **args)
    assert str(info.value).startswith(message)
