"""The compiled kernel of a point (vnav.point_kernel, vnav.compiled) against the Python snapshot it stands in
for: the same numbers to the bit, at the points real runs visit and at random ones, whatever the order in
which a point's quantities are read, and the same runs."""

import dataclasses
import math
import os
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from vnav import compiled, system
from vnav.compiled import recorded_snapshots
from vnav.runner import MODELS, run
from vnav.scenario import load_scenario
from vnav.study.design import STIFF_GAINS

pytest.importorskip("numba")
from vnav import point_kernel  # noqa: E402

#: CPython 3.11's math.hypot is what py_hypot ports, and its sum of floats what the kernel's sums follow;
#: elsewhere they may differ in the last bit (and the runs keep the Python functions: test below)
HYPOT_IS_311 = sys.version_info[:2] == (3, 11)
#: what CompiledSnapshot computes by the kernel (nearest_proximity too, with exact geometry)
QUANTITIES = ("_pose", "J_r_rows", "image_values", "J_vs_rows", "e_vs_values", "feature_error_px",
              "_occlusion_features", "occlusion", "nearest_to_track", "tracked_lost", "occluded", "proximity",
              "true_clearance", "qdot_vs", "qdot_oa", "qdot_ca", "nearest_proximity", "e_oa", "e_ca", "side",
              "d_occ_px", "d_coll_m")


def same(a, b) -> bool:
    """Equal to the bit (the sign of a zero too), of the same types."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.tobytes() == b.tobytes()
    if isinstance(a, (tuple, list)):
        return type(a) is type(b) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, float):
        return isinstance(b, float) and (a == b and math.copysign(1, a) == math.copysign(1, b) or a != a and b != b)
    return type(a) is type(b) and a == b


def value(snapshot, name):
    try:
        return getattr(snapshot, name)
    except Exception as exc:   # the same error either way
        return type(exc).__name__


def assert_same_snapshots(made) -> None:
    ctx = made[0][0]
    fast = dataclasses.replace(ctx, kernel=compiled.arrays(ctx))
    names = list(QUANTITIES) + (["sonar_readings"] if ctx.sonar else [])
    for args in made:
        for order in (names, names[::-1]):   # what is known already decides some of Python's branches
            slow, quick = system.Snapshot(*args), compiled.CompiledSnapshot(fast, *args[1:])
            for name in order:
                a, b = value(slow, name), value(quick, name)
                assert same(a, b), (name, args[1:], a, b)


def test_py_hypot_is_math_hypot():
    rng = np.random.default_rng(3)
    pairs = np.exp(rng.uniform(np.log(1e-5), np.log(1e5), size=(20000, 2))) * rng.choice([-1, 1], size=(20000, 2))
    got = np.array([point_kernel.py_hypot(a, b) for a, b in pairs])
    want = np.array([math.hypot(a, b) for a, b in pairs])
    if HYPOT_IS_311:
        assert got.tobytes() == want.tobytes()
    else:
        assert np.allclose(got, want, rtol=2.3e-16, atol=0)
    for a, b in ((0.0, 0.0), (3.0, 4.0), (math.inf, 1.0), (1.0, -math.inf), (1e-320, 1e-321), (1e308, 1e308)):
        assert point_kernel.py_hypot(a, b) == math.hypot(a, b)
    assert math.isnan(point_kernel.py_hypot(math.nan, 1.0))


@pytest.mark.skipif(not HYPOT_IS_311, reason="the bitwise port of math.hypot is CPython 3.11's")
@pytest.mark.parametrize("case", ["test1 convex", "test2 dynamical", "test3 stiff", "test1 sonar"])
def test_the_kernel_gives_the_snapshots_of_real_runs_to_the_bit(case):
    name, how = case.split()
    scenario = load_scenario(MODELS / "scenarios" / f"{name}.yaml")
    if how == "sonar":
        scenario = dataclasses.replace(scenario, sensing="sonar", sonar_noise=0.01)
    # at the stiff gains the tracked danger starts to chatter about t = 2 s (hundreds of retargets a second)
    options = {"params": dict(STIFF_GAINS), "t_end": 2.6} if how == "stiff" else {"t_end": 8.0}
    made = recorded_snapshots(scenario, "dynamical" if how == "dynamical" else "convex", 2000, **options)
    assert len(made) > 500
    assert_same_snapshots(made[::4])


@pytest.mark.skipif(not HYPOT_IS_311, reason="the bitwise port of math.hypot is CPython 3.11's")
@pytest.mark.parametrize("sonar", [False, True])
def test_the_kernel_gives_the_snapshots_of_random_points_to_the_bit(sonar):
    """States anywhere in test 3's room, with every kind of discrete choice: tracked dangers (sides, obstacles,
    ones that are no candidate, none), avoidances of each obstacle, ε chosen or not, sensors and firings."""
    scenario = load_scenario(MODELS / "scenarios" / "test3.yaml")
    if sonar:
        scenario = dataclasses.replace(scenario, sensing="sonar", sonar_noise=0.02)
    ctx = recorded_snapshots(scenario, "convex", limit=1, t_end=0.5)[0][0]
    m = len(ctx.obstacles)
    rng = np.random.default_rng(11 + sonar)
    made = []
    for _ in range(1500):
        state = (rng.uniform(-1, 6), rng.uniform(-3, 3), rng.uniform(-math.pi, math.pi), rng.uniform(-2, 2))
        tracked = rng.choice([None, -1, -2, *range(m), m + 3])
        coll = rng.choice([None, *range(m), m + 1])
        side = float(rng.choice([0.0, 1.0, -1.0, 0.5]))
        sensor = rng.choice([None, *range(16)]) if sonar else None
        made.append((ctx, rng.uniform(0, 100), state, rng.normal(0, 0.3), side,
                     None if tracked is None else int(tracked), None if coll is None else int(coll),
                     None if sensor is None else int(sensor), int(rng.integers(0, 5000))))
    assert_same_snapshots(made)


def test_the_kernel_ring_is_numpys_where_the_machine_says_so():
    """vnav.compiled.ring_matches decides whether snapshots take the kernel's ring; here, on states of test 3's
    room, the ring and numpy's agree to the bit exactly where it says they do, and within rounding anyway."""
    from vnav.sensors import ring_echoes
    scenario = load_scenario(MODELS / "scenarios" / "test3.yaml")
    ctx = recorded_snapshots(scenario, "convex", 1, t_end=0.5)[0][0]
    consts, obstacles = compiled.arrays(ctx)
    rng = np.random.default_rng(7)
    equal = []
    for x, y, theta in np.column_stack([rng.uniform(-1, 6, 3000), rng.uniform(-3, 3, 3000),
                                        rng.uniform(-4, 4, 3000)]):
        mine = point_kernel.ring(x, y, theta, consts, obstacles)
        numpy_ = ring_echoes(x, y, theta, ctx.obstacles, ctx.geometry.body_radius)
        assert [a.dtype for a in mine] == [b.dtype for b in numpy_]
        assert np.array_equal(mine[1], numpy_[1]) and np.array_equal(mine[2], numpy_[2])
        assert np.allclose(mine[0], numpy_[0], rtol=1e-13, atol=1e-15)
        equal.append(all(a.tobytes() == b.tobytes() for a, b in zip(mine, numpy_)))
    assert all(equal) == compiled.ring_matches()
    empty = point_kernel.ring(0.0, 0.0, 0.0, consts, np.zeros((0, 4)))
    assert [a.tolist() for a in empty] == [a.tolist() for a in ring_echoes(0.0, 0.0, 0.0, (), 0.25)]


def test_what_the_kernel_flags_is_left_to_python():
    """A damped eq (4) (damping_oa > 0): the kernel says so, and the snapshot gives Python's values."""
    made = recorded_snapshots(MODELS / "scenarios" / "test3.yaml", "convex", limit=200, t_end=5.0,
                    params={"damping_oa": 0.05})
    ctx = made[0][0]
    fast = dataclasses.replace(ctx, kernel=compiled.arrays(ctx))
    out = point_kernel.point(*made[50][2], 0.0, 1.0, -1, -1, -1, math.nan, *fast.kernel)
    assert out[point_kernel.O_OA_OK] == 0.0 and out[point_kernel.O_VS_OK] == 1.0
    assert_same_snapshots(made[::10])


def test_the_solve_and_eq_4_of_the_kernel_are_the_python_ones_and_flag_where_they_give_up():
    from hybrid.expressions import solve3
    from vnav import kernels
    rng = np.random.default_rng(5)
    flagged = 0
    for k in range(3000):
        a = rng.normal(size=(3, 3))
        if k % 4 == 0:   # singular: a row repeated, or a column of zeros
            a[2] = a[0] if k % 8 else a[2] * 0.0
        b = rng.normal(size=3)
        try:
            want = solve3(a.tolist(), b.tolist())
        except np.linalg.LinAlgError:
            want = None
        ok, *got = point_kernel._solve3(*a.reshape(-1).tolist(), *b.tolist())
        assert (want is None) == (not ok)
        assert want is None or tuple(got) == want
        J = rng.normal(size=(2, 3))
        if k % 3 == 0:   # near rank loss, or a row of zeros
            J[1] = J[0] * (1 + 1e-9) if k % 2 else 0.0 * J[1]
        e, g, beta = rng.normal(size=2), rng.normal(size=3), rng.uniform(0, 2)
        want = kernels.redundant_task(tuple(map(tuple, J.tolist())), tuple(e.tolist()), beta, tuple(g.tolist()))
        ok, *got = point_kernel._redundant(*J.reshape(-1).tolist(), *e.tolist(), beta, *g.tolist())
        assert (want is None) == (not ok)
        assert want is None or tuple(got) == want
        flagged += want is None
    assert flagged > 100


def test_a_run_is_the_same_with_the_kernel(monkeypatch):
    scenario = dataclasses.replace(load_scenario(MODELS / "scenarios" / "test1.yaml"), sensing="sonar",
                                   sonar_noise=0.01)
    traces = []
    for on in (False, True):
        monkeypatch.setitem(compiled._state, "enabled", on)
        _, trace = run(scenario, "convex", t_end=20.0)
        traces.append(trace)
    slow, quick = traces
    assert quick.t.tobytes() == slow.t.tobytes() and quick.x.tobytes() == slow.x.tobytes()
    assert [(e.t, e.name, e.source, e.target) for e in quick.events] == \
        [(e.t, e.name, e.source, e.target) for e in slow.events]
    assert len(slow.events) > 400   # the ring fired every 40 ms


def test_the_workers_of_a_study_use_the_kernel_unless_told_not_to(monkeypatch):
    for setting, expected in ((None, True), ("0", False)):
        if setting is None:
            monkeypatch.delenv(compiled.ENVIRONMENT, raising=False)
        else:
            monkeypatch.setenv(compiled.ENVIRONMENT, setting)
        with ProcessPoolExecutor(1, initializer=compiled.worker_setup, initargs=(os.getpid(),)) as pool:
            assert pool.submit(compiled.enabled).result() is expected


def test_the_kernel_is_used_only_where_this_interpreter_is_the_one_it_follows(monkeypatch):
    if HYPOT_IS_311:   # the interpreter the kernel follows
        assert compiled.interpreter_matches()
    monkeypatch.setitem(compiled._state, "interpreter", False)
    monkeypatch.setitem(compiled._state, "enabled", None)
    monkeypatch.delenv(compiled.ENVIRONMENT, raising=False)
    assert compiled.enable(warm=False) is False and compiled._state["enabled"] is None
