"""vnav.batch and vnav.study.grid: the metrics' pass over arrays gives what the snapshot gives point by point."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from hybrid.points import Point
from vnav import model
from vnav.study import grid
from vnav.batch import Batch
from vnav.study.metrics import run_metrics
from vnav.runner import run
from vnav.scenario import load_scenario
from vnav.system import Snapshot

SCENARIOS = Path(__file__).resolve().parents[1] / "vnav" / "models" / "scenarios"


def _scenario(name, sensing="exact", noise=0.0):
    scenario = load_scenario(SCENARIOS / f"{name}.yaml")
    return dataclasses.replace(scenario, sensing=sensing, sonar_noise=noise) if sensing != "exact" else scenario


def _point(trace, state, discrete):
    """A point of the run at ``state`` (x, y, θ, ϑ; l = 0) with the discrete values ``discrete``."""
    automaton = trace.automaton
    values = {**automaton.discrete, "c_l": 0.0, **discrete}
    x = [dict(zip(("x", "y", "theta", "pan"), state)).get(name, 0.0) for name in automaton.states]
    return Point(0.0, x, trace.params, values, trace.cache, {n: i for i, n in enumerate(automaton.states)})


def _states_near(trace, rng, n=300):
    """States around the run's path (the pan and heading spread so that obstacles enter and leave the image)."""
    times = rng.uniform(trace.segments[0].t0, trace.final_t, n)
    states = trace.states_at(times)[1][:, :4].copy()
    states[:, :2] += rng.normal(0.0, 0.3, (n, 2))
    states[:, 2:] += rng.normal(0.0, 0.6, (n, 2))
    return states


@pytest.mark.parametrize("name,sensing,noise", [("test1", "exact", 0.0), ("test3", "exact", 0.0),
                                                ("test1", "sonar", 0.0), ("test3", "sonar", 0.02)])
def test_the_array_geometry_is_the_snapshots_at_every_state(name, sensing, noise):
    scenario, trace = run(_scenario(name, sensing, noise), "convex", t_end=30.0)
    ctx = model.context(trace, trace.params)
    rng = np.random.default_rng(7)
    states = _states_near(trace, rng, 150)
    n_obstacles = len(ctx.obstacles)
    cases = [{"side": 0.0, "occ_chosen": False, "occ_track": -1, "coll_track": -1, "sonar_n": -1, "sonar_k": 0,
              "c_l": 0.0},
             {"side": 1.0, "occ_chosen": True, "occ_track": -1, "coll_track": 0, "sonar_n": 3, "sonar_k": 5, "c_l": 0.3},
             {"side": -1.0, "occ_chosen": True, "occ_track": n_obstacles - 1, "coll_track": n_obstacles - 1,
              "sonar_n": 9, "sonar_k": 11, "c_l": -0.2}]
    t, l = rng.uniform(0.0, 30.0, len(states)), rng.uniform(0.0, 8.0, len(states))
    hidden = obstacle_danger = in_view = 0
    for discrete in cases:
        tracked = discrete["occ_track"] if discrete["occ_chosen"] else None
        b = Batch(ctx, states, discrete, t, l)
        controllers = {name: getattr(b, name) for name in ("J_vs", "e_vs", "e_oa", "e_ca", "qdot_vs", "qdot_oa",
                                                            "qdot_ca")}
        d_occ, d_bord, source = b.occlusion
        delta, alpha = b.path
        nearest, prox = b.nearest_proximity, b.proximity
        params = trace.params
        switches = {name: getattr(model, name).over_batch(b, params)
                    for name in ("occ_switch", "coll_switch", "sonar_switch", "d_bord_px", "nearest_obstacle",
                                 "feature_error_px")}
        for i, state in enumerate(states):
            l_offset = l[i] - ctx.gains["v_r"] * t[i] - discrete["c_l"]
            snap = Snapshot(ctx, t[i], tuple(state), l_offset, discrete["side"], tracked,
                            discrete["coll_track"] if discrete["coll_track"] >= 0 else None,
                            discrete["sonar_n"] if discrete["sonar_n"] >= 0 else None, discrete["sonar_k"])
            o = snap.occlusion
            assert (d_occ[i], d_bord[i], source[i]) == pytest.approx((o.d_occ, o.d_bord, o.source), rel=1e-12,
                                                                     abs=1e-13)
            assert b.nearest_to_track[0][i] == pytest.approx(snap.nearest_to_track.d_occ, rel=1e-12, abs=1e-13)
            assert b.tracked_lost[i] == snap.tracked_lost and b.occluded[i] == snap.occluded
            assert (delta[i], alpha[i]) == pytest.approx(snap.path[:2], rel=1e-12, abs=1e-13)
            for mine, theirs in ((nearest, snap.nearest_proximity), (prox, snap.proximity)):
                assert mine.d_coll[i] == pytest.approx(theirs.d_coll, rel=1e-12, abs=1e-13)
                assert mine.index[i] == theirs.index
                if math.isfinite(theirs.d_coll):
                    assert mine.theta_det[i] == pytest.approx(theirs.theta_det, rel=1e-12, abs=1e-13)
            assert b.true_clearance[i] == pytest.approx(snap.true_clearance, rel=1e-12, abs=1e-13)
            # the guards' array forms against the functions at one point
            point = _point(trace, state, discrete)
            for name, values in switches.items():
                assert values[i] == pytest.approx(getattr(model, name)(point), rel=1e-12, abs=1e-12), name
            # eq (1)-(15), the pseudo-inverses by SVD here, where the controllers act: the landmark in view (away
            # from it the Jacobians reach 1e13 and the results are rounding of their cancellation)
            for name, values in controllers.items() if snap.in_view else ():
                expected = np.asarray(getattr(snap, name))
                assert np.allclose(values[i], expected, rtol=1e-9, atol=1e-12 * (1 + np.abs(expected).max())), name
            in_view += snap.in_view
            hidden += bool(b.occluded[i])
            obstacle_danger += o.source >= 0
    assert in_view > 20
    if name == "test3":   # test 1's obstacles are low: only test 3's can hide the landmark
        assert obstacle_danger > 0 and hidden > 0   # dangers that are obstacles, some across the landmark


@pytest.mark.parametrize("strategy,hold,law,noise", [("convex", None, True, 0), ("dynamical", None, True, 0),
                                                        ("convex", 0.1, True, 0), ("convex", None, False, 0),
                                                        ("convex", None, True, 0.02), ("dynamical", None, True, 0.02)])
def test_the_grid_over_arrays_is_the_grid_point_by_point(strategy, hold, law, noise, monkeypatch):
    """q̇ is the law over arrays; where that cannot be (``law`` False: refused here), under continuous
    control the state's rate, which is off the law by ~1e-5 at most next to a kink.  With a noisy sonar the
    ring fires every 40 ms: the segments between firings are taken together, a sensor and a noise row each."""
    scene = _scenario("test1", "sonar", noise) if noise else _scenario("test1")
    scenario, trace = run(scene, strategy, hold=hold, t_end=40.0)
    if noise:   # firings that changed the sensor tracked, inside stays that were taken together
        merged = grid._merged(arrays_blocks(trace))
        assert len(merged) < len(trace.segments) / 10
        assert any(len(np.unique(b[0].discrete["sonar_n"])) > 1 for b in merged if isinstance(b[0], grid._Stay))
    wanted = ("qdot", "mu", "clearance", "occluded", "path")
    if not law:
        from hybrid import arrays
        evaluate = arrays.evaluate

        def no_law(trace, segment, names, *args, **kwargs):
            if names == ["qdot"]:
                raise arrays.NotVectorized("refused by the test")
            return evaluate(trace, segment, names, *args, **kwargs)
        monkeypatch.setattr(arrays, "evaluate", no_law)
    g, states, modes, fast = grid.grid_values(trace, 0.01, wanted)
    g2, states2, modes2, slow = grid.grid_values(trace, 0.01, wanted, vectorized=False)
    assert np.array_equal(g, g2) and np.array_equal(states, states2) and modes == modes2
    for name in wanted:
        assert np.array_equal(np.isnan(fast[name]), np.isnan(slow[name])), name
        tolerance = 1e-5 if name == "qdot" and not law else 1e-12
        assert np.allclose(fast[name], slow[name], rtol=0, atol=tolerance, equal_nan=True), name
    if strategy == "convex":
        assert np.nanmax(fast["mu"]) > 0    # the blend weights were exercised


def test_the_stays_a_chattering_choice_returns_to_are_one_block_and_the_grid_is_the_point_by_point_one():
    """At the stiff gains the tracked danger switches between two obstacles every few ms (Remark 1): the stays
    with one danger tracked, apart in time, are evaluated together, and each instant gets its point's values."""
    from vnav.study.design import STIFF_GAINS, head_on_scenario
    scenario, trace = run(head_on_scenario(0.8, 0.1), "convex", params=STIFF_GAINS, t_end=20.0)
    blocks = arrays_blocks(trace)
    merged = grid._merged(blocks)
    assert len(trace.events) > 100 and len(merged) < len(blocks) / 10
    assert sorted(np.concatenate([b[1] for b in merged]).tolist()) == list(range(sum(len(b[1]) for b in blocks)))
    for segment, index, t, x in merged:   # each in time order, and one choice of danger
        assert np.all(np.diff(t) > 0) and np.all(np.diff(index) > 0)
        if isinstance(segment, grid._Stay):
            parts = [b for b in blocks if b[1][0] in set(index.tolist())]
            assert len(parts) > 1 and len({b[0].discrete["occ_track"] for b in parts}) == 1
    wanted = ("qdot", "mu", "clearance", "occluded", "path")
    _, _, _, fast = grid.grid_values(trace, 0.01, wanted)
    _, _, _, slow = grid.grid_values(trace, 0.01, wanted, vectorized=False)
    for name in wanted:
        assert np.allclose(fast[name], slow[name], rtol=0, atol=1e-12, equal_nan=True), name


def arrays_blocks(trace):
    from hybrid import arrays
    return list(arrays.blocks(trace, grid.uniform_grid(trace, 0.01)))


def test_the_metrics_over_arrays_are_the_point_by_point_metrics():
    scenario, trace = run(_scenario("test2"), "convex", t_end=60.0)
    fast, slow = run_metrics(scenario, trace, "convex"), run_metrics(scenario, trace, "convex", vectorized=False)
    assert fast.keys() == slow.keys()
    for key, value in slow.items():
        if isinstance(value, float):
            assert fast[key] == pytest.approx(value, rel=1e-5, abs=1e-9), key
        elif key == "switches":   # the jumps of q̇ and q̈ at each: over arrays, the same to rounding
            assert [row.keys() for row in fast[key]] == [row.keys() for row in value]
            for got, row in zip(fast[key], value):
                assert got == {k: pytest.approx(v, rel=1e-5, abs=1e-9) if isinstance(v, float) else v
                               for k, v in row.items()}
            assert any("accel_jump" in row and row["accel_jump"] > 1e-3 for row in value)
        else:
            assert fast[key] == value, key


@pytest.mark.parametrize("strategy", ["convex", "dynamical"])
def test_a_held_control_is_the_law_not_the_states_rate(strategy):
    """Under a zero-order hold the state moves with the held u, not with the law's q̇: the grid's q̇ is the
    law, the model's expression evaluated over arrays (the controllers of vnav.batch), segments that differ
    only in u taken together."""
    scenario, trace = run(_scenario("test3"), strategy, hold=0.1, t_end=30.0)
    _, states, _, fast = grid.grid_values(trace, 0.01, ("qdot",))
    _, _, (law,) = trace.sample(["qdot"], grid.uniform_grid(trace, 0.01))
    law = np.array([np.asarray(v, float) for v in law])
    assert np.allclose(fast["qdot"], law, rtol=1e-11, atol=1e-13)
    modes = {seg.mode for seg in trace.segments}
    assert strategy == "convex" or {"vs", "oa"} <= modes   # the controllers of more than one mode exercised


def test_the_controller_in_force_over_arrays_is_the_one_at_each_sample():
    import itertools
    from vnav.study.metrics import active_controller, active_controllers
    grid_mu = [0.0, 1e-9, 0.5, 1.0 - 1e-9, 1.0, math.nan]
    mus = list(itertools.product(grid_mu, grid_mu))
    modes = ["navigate"] * len(mus) + ["vs", "oa", "ca", "arrived", "collided"]
    mus += [(math.nan, math.nan)] * 5
    assert list(active_controllers(modes, mus)) == [active_controller(m, *mu) for m, mu in zip(modes, mus)]


def test_eq4_over_arrays_is_the_scalar_kernel_to_the_bit_and_the_svd_near_rank_loss():
    from vnav import kernels, tasks
    from vnav.batch import _by_inverse, _redundant
    rng = np.random.default_rng(7)
    n = 3000
    J = rng.normal(size=(n, 2, 3))
    J[::7, 1] = 0.0                                # eq (7)'s first row past D+: a row of zeros
    J[::11, 0] = 0.0
    J[::13, 1] = J[::13, 0] * (1 + 1e-5)           # rank loss nears: det / tr² below the closed form's limit
    J[::17] = 0.0
    J[::19, 1] = -0.0
    e1, g, beta = rng.normal(size=(n, 2)), rng.normal(size=(n, 3)), 0.07
    got = _redundant(J, e1, beta, g)
    cases = {"kernel": 0, "svd": 0}
    for k in range(n):
        scalar = kernels.redundant_task(tuple(map(tuple, J[k])), tuple(e1[k]), beta, tuple(g[k]))
        if scalar is None:   # the snapshot then takes the array form (vnav.system.Snapshot._redundant)
            cases["svd"] += 1
            assert np.allclose(got[k], tasks.redundant_task(J[k], e1[k], beta, g[k]), rtol=1e-9, atol=1e-12)
        else:
            cases["kernel"] += 1
            assert tuple(got[k]) == scalar
    assert cases["svd"] > 100 and cases["kernel"] > 2000
    # the closed form and the SVD give one pseudo-inverse (to rounding)
    assert np.allclose(got, _by_inverse(J, e1, beta, g), rtol=1e-8, atol=1e-10)
    damped = _redundant(J, e1, beta, g, damping=0.05)
    expected = [tasks.redundant_task(J[k], e1[k], beta, g[k], 0.05) for k in range(0, n, 97)]
    assert np.allclose(damped[::97], expected, rtol=1e-12, atol=1e-14)
