"""The scalar kernels of the per-point geometry against the array forms they replace, and the other pieces
that make a run fast: the 3x3 solve, the run's cache, models loaded once, the C YAML parser."""

import glob
import math

import numpy as np
import pytest
import yaml

from hybrid.expressions import solve
from vnav import kernels, tasks
from vnav.camera import Landmark, features, interaction_matrix, project
from vnav.robot import Geometry, camera_pose, jacobian


def random_view(rng):
    """A pose, a geometry and a landmark in front of the camera."""
    geometry = Geometry(rng.uniform(0.05, 0.2), rng.uniform(0.0, 0.1), rng.uniform(-0.05, 0.05), 0.4, 0.25)
    state = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5)])
    (cx, cy), phi = camera_pose(state, geometry)
    distance = rng.uniform(1.0, 6.0)
    landmark = Landmark(cx + distance * math.cos(phi), cy + distance * math.sin(phi), 0.4, 0.3, phi + math.pi)
    return state, geometry, landmark.points()


def test_the_kernels_give_the_array_forms_pose_jacobian_projection():
    rng = np.random.default_rng(1)
    for _ in range(200):
        state, g, points = random_view(rng)
        (cx, cy), phi = camera_pose(state, g)
        kx, ky, kphi = kernels.camera_pose(*state, g.Dx, g.Cx, g.Cy)
        assert (kx, ky, kphi) == pytest.approx((cx, cy, phi), abs=1e-15)
        assert np.allclose(kernels.jacobian(state[3], g.Dx, g.Cx, g.Cy), jacobian(state[3], g.Dx, g.Cx, g.Cy),
                           rtol=0, atol=1e-15)   # eq (1)
        X, Y, z = project(points, np.array([cx, cy]), phi, g.camera_height)
        kX, kY, kz = kernels.project(tuple(map(tuple, points)), cx, cy, phi, g.camera_height)
        assert np.allclose(kX, X, rtol=1e-14, atol=0) and np.allclose(kY, Y, rtol=1e-14, atol=1e-16)
        assert np.allclose(kz, z, rtol=1e-14, atol=0)


def test_J_vs_and_e_vs_of_the_kernels_are_those_of_eq_2_3_and_13():
    rng = np.random.default_rng(2)
    for _ in range(200):
        state, g, points = random_view(rng)
        (cx, cy), phi = camera_pose(state, g)
        X, Y, z = project(points, np.array([cx, cy]), phi, g.camera_height)
        # desired features from another view, as a scenario computes them
        s_star = features(X + rng.normal(0, 0.05, 4), Y + rng.normal(0, 0.05, 4))
        L_star_pinv = np.linalg.pinv(interaction_matrix(s_star[0::2], s_star[1::2], z + 0.3))
        J_r = jacobian(state[3], g.Dx, g.Cx, g.Cy)
        expected = tasks.J_vs(L_star_pinv, interaction_matrix(X, Y, z), J_r)
        got = np.array(kernels.J_vs(kernels.pairs(L_star_pinv.tolist()), X.tolist(), Y.tolist(), z.tolist(),
                                    kernels.jacobian(state[3], g.Dx, g.Cx, g.Cy)))
        assert np.allclose(got, expected, rtol=1e-12, atol=1e-13 * np.abs(expected).max())
        e = kernels.e_vs(L_star_pinv.tolist(), X.tolist(), Y.tolist(), s_star.tolist())
        assert np.allclose(e, tasks.e_vs(features(X, Y), s_star, L_star_pinv), rtol=1e-12, atol=1e-15)
        error = kernels.feature_error(X.tolist(), Y.tolist(), s_star.tolist())
        diff = (features(X, Y) - s_star).reshape(-1, 2)
        assert error == pytest.approx(float(np.max(np.hypot(diff[:, 0], diff[:, 1]))), rel=1e-15)


def test_the_3x3_solve_agrees_with_lapack_to_the_condition_number_and_refuses_a_singular_matrix():
    rng = np.random.default_rng(3)
    for _ in range(2000):
        a, b = rng.normal(size=(3, 3)), rng.normal(size=3)
        x, expected = solve(a, b), np.linalg.solve(a, b)
        assert np.max(np.abs(x - expected)) <= 1e-14 * np.linalg.cond(a) * np.max(np.abs(expected))
        assert np.allclose(a @ x, b, rtol=0, atol=1e-12 * np.linalg.cond(a))
    for singular in (np.zeros((3, 3)), np.array([[1.0, 2, 3], [2, 4, 6], [1, 0, 1]])):
        with pytest.raises(np.linalg.LinAlgError, match="Singular matrix"):
            solve(singular, np.ones(3))
    # other shapes and types: numpy's own
    assert np.allclose(solve(np.eye(4) * 2, np.ones(4)), 0.5)
    assert np.allclose(solve(np.eye(3, dtype=int) * 2, np.ones(3)), 0.5)


def test_a_run_builds_its_context_once_and_its_trace_reuses_it(monkeypatch):
    import vnav.system
    from vnav.study.metrics import run_metrics
    from vnav.runner import run
    built = []
    original = vnav.system.Context.from_params.__func__
    monkeypatch.setattr(vnav.system.Context, "from_params",
                        classmethod(lambda cls, p: built.append(1) or original(cls, p)))
    scenario, trace = run("vnav/models/scenarios/test2.yaml", "dynamical", t_end=5.0)
    assert len(built) == 1
    run_metrics(scenario, trace, "dynamical")   # thousands of namespaces made from the trace
    assert len(built) == 1
    scenario, other = run("vnav/models/scenarios/test2.yaml", "dynamical", t_end=5.0, params={"lambda_vs": 0.1})
    assert len(built) == 2 and other.cache is not trace.cache


def test_a_model_file_is_loaded_once_while_it_is_unchanged(tmp_path):
    from vnav.runner import load
    path = tmp_path / "m.yaml"
    path.write_text("states: [x]\nmodes: {m: {flow: {x: '1'}}}\ninitial: {mode: m}\n")
    first = load(path)
    assert load(path) is first
    path.write_text("states: [x, y]\nmodes: {m: {flow: {x: '1'}}}\ninitial: {mode: m}\n")
    assert load(path).states == ("x", "y")


@pytest.mark.skipif(not getattr(yaml, "__with_libyaml__", False), reason="PyYAML without libyaml")
def test_the_c_parser_gives_the_located_data_of_the_python_parser():
    from hybrid.yamlsource import _make_loader, load_yaml

    def same(a, b):
        if isinstance(a, dict):
            assert (a.location, a.key_locations, a.value_locations) == (b.location, b.key_locations,
                                                                        b.value_locations)
            assert list(a) == list(b)
            for key in a:
                same(a[key], b[key])
        elif isinstance(a, list):
            assert getattr(a, "locations", None) == getattr(b, "locations", None) and len(a) == len(b)
            for x, y in zip(a, b):
                same(x, y)
        else:
            assert a == b and type(a) is type(b)

    files = glob.glob("vnav/models/**/*.yaml", recursive=True) + glob.glob("tests/**/*.yaml", recursive=True)
    assert len(files) > 10
    for name in files:
        with open(name, encoding="utf-8") as f:
            same(load_yaml(name), yaml.load(f.read(), Loader=_make_loader(name)))  # noqa: S506 - safe loader


def test_the_avoidance_kernels_give_eq_4_to_12_as_the_array_forms_do():
    rng = np.random.default_rng(5)
    D_plus = 150 / 554.3
    closed = 0
    for _ in range(300):
        state, g, points = random_view(rng)
        rows = kernels.jacobian(state[3], g.Dx, g.Cx, g.Cy)
        J_r = np.array(rows)
        Y, z = rng.uniform(-0.5, 0.5), rng.uniform(0.5, 6.0)
        for depth in (z, math.inf):   # an obstacle's border, and a fixed image side
            assert np.allclose(kernels.image_row(Y, depth, rows), tasks.image_row_jacobian(Y, depth, J_r),
                               rtol=1e-13, atol=1e-15)   # eq (8)
        dYs, dYo = tuple(rng.normal(size=3)), tuple(rng.normal(size=3))
        d_occ, d_bord = rng.uniform(0, 1.2 * D_plus), rng.uniform(0, 0.5)
        eps_occ, eps_bord = rng.choice([-1.0, 1.0]), rng.choice([-1.0, 0.0, 1.0])
        J = kernels.J_occ(d_occ, D_plus, eps_occ, eps_bord, dYs, dYo)
        assert np.allclose(J, tasks.J_occ(d_occ, D_plus, eps_occ, eps_bord, np.array(dYs), np.array(dYo)),
                           rtol=1e-13, atol=1e-15)   # eq (7)
        assert np.allclose(kernels.e_occ(d_occ, d_bord, D_plus), tasks.e_occ(d_occ, d_bord, D_plus), rtol=1e-15)
        assert np.allclose(kernels.g_occ(d_occ, eps_occ, dYs, dYo, D_plus),
                           tasks.g_occ(d_occ, eps_occ, np.array(dYs), np.array(dYo), D_plus), rtol=1e-14, atol=0)
        (cx, cy), phi = camera_pose(state, g)
        X, Yp, Z = project(points, np.array([cx, cy]), phi, g.camera_height)
        s_star = features(X, Yp) + rng.normal(0, 0.05, 8)
        expected = tasks.g_s(features(X, Yp), s_star, interaction_matrix(X, Yp, Z), J_r)
        got = kernels.g_s(X.tolist(), Yp.tolist(), Z.tolist(), s_star.tolist(), rows)
        assert np.allclose(got, expected, rtol=1e-12, atol=1e-14 * np.abs(expected).max())
        e1, grad, beta = tuple(rng.normal(size=2)), tuple(rng.normal(size=3)), rng.uniform(0, 0.1)
        for W in (J, (J[0], (0.0, 0.0, 0.0)), ((0.0, 0.0, 0.0), J[1]), ((1.0, 0.0, 0.0), (0.3, 0.4, 0.0))):
            got = kernels.redundant_task(W, e1, beta, grad)
            if not any(W[0]) and not any(W[1]):
                continue
            if got is None:   # left to the array form exactly where vnav.tasks.pinv takes the SVD
                (a, b), (_, d) = (np.array(W) @ np.array(W).T).tolist()
                assert a * d - b * b <= tasks.PINV_CLOSED_FORM_LIMIT * (a + d) ** 2 and any(W[0]) and any(W[1])
                continue
            expected = tasks.redundant_task(np.array(W), np.array(e1), beta, np.array(grad))   # eq (4)
            assert np.allclose(got, expected, rtol=1e-10, atol=1e-12 * np.abs(expected).max())
            closed += 1
    assert closed > 900   # of the 1200 Jacobians, most in the closed form


def test_the_scalar_redundant_task_leaves_rank_loss_to_the_svd():
    row = (0.2, -0.1, 0.3)
    nearly = (0.2 * (1 + 1e-4), -0.1, 0.3)   # det / tr² ~ 1e-9: below tasks.PINV_CLOSED_FORM_LIMIT
    assert kernels.redundant_task((row, nearly), (1.0, 0.5), 0.1, (0.0, 1.0, 0.0)) is None
    both_zero = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert kernels.redundant_task(both_zero, (1.0, 0.5), 0.1, (0.1, 0.2, 0.3)) == pytest.approx((0.01, 0.02, 0.03))
