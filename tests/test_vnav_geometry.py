"""Jacobians of the paper against finite differences of what they differentiate."""

import math

import numpy as np
import pytest

from vnav import tasks
from vnav.camera import Camera, Landmark, interaction_matrix, point_interaction, project
from vnav.robot import Geometry, camera_pose, camera_screw, jacobian, kinematics
from vnav.sensors import obstacle_borders, occlusion, path_errors, proximity_exact

GEO = Geometry(Dx=0.103, Cx=0.05, Cy=0.02, camera_height=0.4)
RNG = np.random.default_rng(7)


def moved(state, qdot, h):
    """Exact pose after moving with constant q̇ for time h (circular arc)."""
    x, y, theta, pan = state
    v, w, varpi = qdot
    if abs(w) < 1e-12:
        return np.array([x + v * h * math.cos(theta), y + v * h * math.sin(theta), theta, pan + varpi * h])
    return np.array([x + v / w * (math.sin(theta + w * h) - math.sin(theta)),
                     y - v / w * (math.cos(theta + w * h) - math.cos(theta)), theta + w * h, pan + varpi * h])


@pytest.mark.parametrize("pan", [-1.2, -0.3, 0.0, 0.7, 2.0])
def test_det_J_r_equals_Dx(pan):
    assert np.linalg.det(jacobian(pan, GEO.Dx, GEO.Cx, GEO.Cy)) == pytest.approx(GEO.Dx, rel=1e-12)


def test_J_r_matches_camera_screw_from_pose():
    for _ in range(20):
        state = np.array([*RNG.uniform(-3, 3, 2), *RNG.uniform(-math.pi, math.pi, 2)])
        qdot = RNG.uniform(-1, 1, 3)
        screw = camera_screw(state, qdot, GEO)
        np.testing.assert_allclose(jacobian(state[3], GEO.Dx, GEO.Cx, GEO.Cy) @ qdot, screw, atol=1e-8)


def test_point_interaction_matches_projection_under_small_motion():
    landmark = Landmark(4.0, 0.5, 0.55, 0.4, math.pi)
    for _ in range(10):
        state = np.array([RNG.uniform(0, 2), RNG.uniform(-0.5, 0.5), RNG.uniform(-0.3, 0.3), RNG.uniform(-0.3, 0.3)])
        qdot = RNG.uniform(-1, 1, 3)
        h = 1e-6
        images = []
        for sign in (1, -1):
            position, phi = camera_pose(moved(state, qdot, sign * h), GEO)
            X, Y, _ = project(landmark.points(), position, phi, GEO.camera_height)
            images.append(np.column_stack([X, Y]).reshape(-1))
        numeric = (images[0] - images[1]) / (2 * h)
        position, phi = camera_pose(state, GEO)
        X, Y, z = project(landmark.points(), position, phi, GEO.camera_height)
        analytic = interaction_matrix(X, Y, z) @ jacobian(state[3], GEO.Dx, GEO.Cx, GEO.Cy) @ qdot
        np.testing.assert_allclose(analytic, numeric, atol=1e-6)
        assert point_interaction(X[0], Y[0], z[0]).shape == (2, 3)


def occlusion_at(state, obstacles, landmark, camera):
    position, phi = camera_pose(state, GEO)
    X, Y, z = project(landmark.points(), position, phi, GEO.camera_height)
    return occlusion(Y, z, obstacles, position, phi, camera.y_max, 0.0), X, Y, z


def test_J_occ_matches_finite_difference_of_e_occ():
    """eq (7)-(8) for a thin pole (eq 8 treats the occluder's border as a point)."""
    landmark = Landmark(5.0, 0.0, 0.4, 0.4, math.pi)
    camera = Camera()
    obstacles = [(2.5, -0.45, 1e-4, 2.0)]
    state = np.array([0.0, 0.0, 0.05, -0.05])
    D_plus = 150 / camera.focal_px
    base, *_ = occlusion_at(state, obstacles, landmark, camera)
    assert base.source == 0 and 0 < base.d_occ < D_plus
    J_r = jacobian(state[3], GEO.Dx, GEO.Cx, GEO.Cy)
    dYs = tasks.image_row_jacobian(base.Y_s, base.z_s, J_r)
    dYo = tasks.image_row_jacobian(base.Y_occ, base.z_occ, J_r)
    J = tasks.J_occ(base.d_occ, D_plus, base.eps_occ, base.eps_bord, dYs, dYo)
    for k in range(3):
        qdot = np.eye(3)[k]
        h = 1e-6
        values = []
        for sign in (1, -1):
            o, *_ = occlusion_at(moved(state, qdot, sign * h), obstacles, landmark, camera)
            values.append(tasks.e_occ(o.d_occ, o.d_bord, D_plus))
        np.testing.assert_allclose(J[:, k], (values[0] - values[1]) / (2 * h), rtol=1e-4, atol=1e-7)


def test_e_occ_is_finite_when_d_occ_vanishes():
    e = tasks.e_occ(0.0, 0.1, 0.27)
    J = tasks.J_occ(0.0, 0.27, 1.0, 1.0, np.array([0.1, 0.2, 0.3]), np.array([0.0, 0.1, 0.5]))
    assert np.all(np.isfinite(e)) and np.all(np.isfinite(J))
    e_oa = tasks.e_oa(J, e, 0.1, np.array([0.1, 0.0, 0.0]))
    assert np.all(np.isfinite(e_oa)) and np.linalg.norm(e_oa) < 10


def test_path_error_rates_match_circle_geometry():
    """δ̇ = v sin α and α̇ = ω - v χ cos α (eq 9) against the motion near a disc."""
    obstacle = (0.0, 0.0, 0.4, 0.2)
    d0 = 0.5
    for side in (1.0, -1.0):
        for _ in range(10):
            bearing = RNG.uniform(-math.pi, math.pi)
            distance = RNG.uniform(0.6, 1.3)
            x, y = (0.4 + distance) * math.cos(bearing), (0.4 + distance) * math.sin(bearing)
            theta = bearing + side * math.pi / 2 + RNG.uniform(-0.6, 0.6) + math.pi  # roughly tangent
            v, w = RNG.uniform(0.1, 0.5), RNG.uniform(-0.5, 0.5)
            state = np.array([x, y, theta, 0.0])

            def errors(s):
                return path_errors(proximity_exact(s[0], s[1], s[2], [obstacle]), d0, side)

            delta, alpha, chi = errors(state)
            h = 1e-6
            plus, minus = errors(moved(state, (v, w, 0), h)), errors(moved(state, (v, w, 0), -h))
            rate_delta = (plus[0] - minus[0]) / (2 * h)
            rate_alpha = (plus[1] - minus[1]) / (2 * h)
            expect_delta, expect_alpha = tasks.delta_alpha_rates(v, w, alpha, chi)
            assert rate_delta == pytest.approx(expect_delta, abs=1e-6)
            assert rate_alpha == pytest.approx(expect_alpha, abs=1e-6)


def test_J_coll_matches_finite_difference_of_e_coll():
    obstacle = (0.0, 0.0, 0.4, 0.2)
    d0, k, side = 0.5, 0.6, 1.0
    state = np.array([1.1, 0.2, 1.9, 0.3])
    x0 = proximity_exact(*state[:3], [obstacle])
    _, alpha, chi = path_errors(x0, d0, side)
    J = tasks.J_coll(alpha, chi, k)
    for j in range(3):
        qdot = np.eye(3)[j]
        h = 1e-6

        def e_at(s, l):
            delta, a, _ = path_errors(proximity_exact(*s[:3], [obstacle]), d0, side)
            return tasks.e_coll(l, delta, a, k)

        # l advances with v (l̇ = v); the time term -v_r t is not a function of q
        numeric = (e_at(moved(state, qdot, h), qdot[0] * h) - e_at(moved(state, qdot, -h), -qdot[0] * h)) / (2 * h)
        np.testing.assert_allclose(J[:, j], numeric, atol=1e-6)


def test_collision_controller_speed_is_minus_lambda_times_the_abscissa_error():
    """Eq (11)-(12): the first row of J_coll is (1, 0, 0) and its null space is the pan axis, so the
    linear velocity of q̇_ca = -λ e_ca is exactly -λ (l - v_r t): the closed form that decides when a
    convex blend can reverse (docs/theory.md)."""
    for _ in range(20):
        alpha, chi, k = RNG.uniform(-1.2, 1.2), RNG.uniform(-2.0, 2.0), RNG.uniform(0.1, 1.0)
        e = RNG.normal(size=2)
        g = RNG.normal(size=3)
        J = tasks.J_coll(alpha, chi, k)
        e_ca = tasks.e_ca(J, e, RNG.uniform(0.0, 0.1), g)
        assert e_ca[0] == pytest.approx(e[0], abs=1e-12)
        assert e_ca[1] == pytest.approx((e[1] - (math.sin(alpha) - k * chi * math.cos(alpha)) * e[0]) / k,
                                        abs=1e-10)
        np.testing.assert_allclose(J @ e_ca, e, atol=1e-12)


def test_damped_inverse_matches_its_svd_form_and_stays_bounded():
    """``W^T (W W^T + ρ² I)^-1`` has singular values σ/(σ² + ρ²) (at most 1/(2ρ)); ρ = 0 is W^+."""
    for rho in (0.1, 0.5):
        for smallest in (1.0, 1e-3, 0.0):
            U, _, Vt = np.linalg.svd(RNG.normal(size=(2, 3)))
            sigma = np.array([2.0, smallest])
            W = U @ np.diag(sigma) @ Vt[:2]
            damped = tasks.pinv(W, rho)
            expected = Vt[:2].T @ np.diag(sigma / (sigma ** 2 + rho ** 2)) @ U.T
            np.testing.assert_allclose(damped, expected, atol=1e-12)
            assert np.linalg.norm(damped, 2) <= 1.0 / (2.0 * rho) + 1e-12
    W = RNG.normal(size=(2, 3))
    np.testing.assert_allclose(tasks.pinv(W, 0.0), np.linalg.pinv(W), atol=1e-14)


def test_the_pseudo_inverse_of_two_rows_is_the_moore_penrose_one_at_every_conditioning():
    """The closed form for two rows against the SVD, with the four Moore-Penrose conditions, from
    well-conditioned matrices through the switch to the SVD (PINV_CLOSED_FORM_LIMIT) to a zero row
    (eq 7's first row past D+) and rank 1."""
    for smallest in (1.0, 0.3, 0.05, 0.011, 0.009, 1e-3, 1e-9, 0.0):
        for scale in (1e-3, 1.0, 1e3):
            U, _, Vt = np.linalg.svd(RNG.normal(size=(2, 3)))
            W = scale * (U @ np.diag([1.0, smallest]) @ Vt[:2])
            P = tasks.pinv(W)
            np.testing.assert_allclose(P, np.linalg.pinv(W), rtol=0, atol=1e-11 * np.abs(P).max())
            if smallest < 1e-6:   # the conditions themselves lose cond(W) * eps of accuracy
                continue
            for left, right in ((W @ P @ W, W), (P @ W @ P, P), ((W @ P).T, W @ P), ((P @ W).T, P @ W)):
                np.testing.assert_allclose(left, right, rtol=0, atol=1e-10 * max(1.0, np.abs(right).max()))
    for rows in ([np.zeros(3), RNG.normal(size=3)], [RNG.normal(size=3) * 1e-3, np.zeros(3)], [np.zeros(3)] * 2):
        W = np.vstack(rows)
        P = tasks.pinv(W)
        np.testing.assert_allclose(P, np.linalg.pinv(W), rtol=0, atol=1e-14 * max(1.0, np.abs(P).max()))
        np.testing.assert_allclose(W @ P @ W, W, atol=1e-15)


def test_obstacle_borders_bracket_the_centre():
    lo, hi, z_lo, z_hi, rho = obstacle_borders((3.0, 0.2), 0.3, (0.0, 0.0), 0.0)
    assert lo < 0.2 / 3.0 < hi
    assert z_lo > 0 and z_hi > 0 and rho == pytest.approx(math.hypot(3.0, 0.2))


def test_kinematics_is_unicycle_plus_pan():
    np.testing.assert_allclose(kinematics(np.array([0, 0, math.pi / 2, 0.1]), np.array([2.0, 0.5, -0.3])),
                               [0.0, 2.0, 0.5, -0.3], atol=1e-15)


def test_the_stacked_interaction_matrix_is_the_rows_of_each_point_exactly():
    rng = np.random.default_rng(4)
    for n in (1, 4, 9):
        X, Y = rng.uniform(-0.6, 0.6, n), rng.uniform(-0.6, 0.6, n)
        z = rng.uniform(0.3, 8.0, n)
        stacked = np.vstack([point_interaction(x, y, d) for x, y, d in zip(X, Y, z)])
        assert np.array_equal(interaction_matrix(X, Y, z), stacked)


def test_camera_frame_and_features_of_random_points_match_a_rotation_written_out():
    """to_camera_frame and features fill their arrays in place (no column_stack at every evaluation): the
    camera frame is the world offset turned by -φ (depth z along the optical axis, y to its left), x the
    height below the camera; s interleaves X and Y."""
    from vnav.camera import features, to_camera_frame
    rng = np.random.default_rng(7)
    for n in (1, 4, 6):
        points = rng.uniform([-5, -5, 0], [5, 5, 1.5], (n, 3))
        position, phi, h = rng.uniform(-2, 2, 2), rng.uniform(-math.pi, math.pi), 0.4
        frame = to_camera_frame(points, position, phi, h)
        for p, (x, y, z) in zip(points, frame):
            dx, dy = p[0] - position[0], p[1] - position[1]
            assert z == pytest.approx(math.cos(phi) * dx + math.sin(phi) * dy, abs=1e-12)
            assert y == pytest.approx(-math.sin(phi) * dx + math.cos(phi) * dy, abs=1e-12)
            assert x == h - p[2]
        X, Y = rng.normal(size=n), rng.normal(size=n)
        assert features(X, Y).tolist() == [v for pair in zip(X, Y) for v in pair]


def test_a_snapshot_computes_each_quantity_once_and_keeps_it_per_instant():
    """Snapshot quantities are computed on first use and kept (``vnav.system.lazy``, cached_property without
    its lock): a second read is the same object, another snapshot computes its own."""
    from vnav.system import Snapshot, lazy
    calls = []

    class Probe:
        @lazy
        def value(self):
            """doc of value"""
            calls.append(self)
            return [len(calls)]

    a, b = Probe(), Probe()
    assert a.value is a.value and a.value == [1] and b.value == [2] and calls == [a, b]
    assert Probe.value.__doc__ == "doc of value" and isinstance(Snapshot.J_vs, lazy)


def test_the_tracked_candidate_alone_is_the_one_among_all_the_candidates_to_the_bit():
    """``vnav.sensors.tracked_candidate`` (what the flow reads, without the other obstacles' geometry) against
    ``occlusion_candidates``: for every source, at random poses in test 3's room, the same numbers to the bit,
    and None exactly where that obstacle is no candidate; a snapshot's danger avoided is then the same either
    way."""
    from vnav import model
    from vnav.runner import MODELS, run
    from vnav.sensors import image_features, occlusion_candidates, select_occlusion, tracked_candidate
    from vnav.system import Snapshot
    _, trace = run(MODELS / "scenarios" / "test3.yaml", "convex", t_end=0.01)
    ctx = model.context(trace, trace.params)
    rng = np.random.default_rng(23)
    kinds = set()
    for _ in range(300):
        state = (rng.uniform(-0.5, 4.0), rng.uniform(-1.5, 1.5), rng.uniform(-1.0, 1.0), rng.uniform(-1.2, 1.2))
        snap = Snapshot(ctx, 0.0, state)
        _, Y, z = snap.image_values
        cx, cy, phi = snap._pose
        args = (Y, z, ctx.obstacles, (cx, cy), phi, ctx.camera.y_max, ctx.occluder_height)
        candidates = {c.source: c for c in occlusion_candidates(*args)}
        for source in range(-3, len(ctx.obstacles) + 1):   # and two sources no candidate has
            alone = tracked_candidate(image_features(Y, z), *args[2:], source)
            assert alone == candidates.get(source)
            kinds.add("side" if source in (-1, -2) else "absent" if alone is None else "obstacle")
            tracked = Snapshot(ctx, 0.0, state, tracked=source)
            assert tracked.occlusion == select_occlusion(list(candidates.values()), source)
    assert kinds == {"side", "absent", "obstacle"}


def test_the_image_features_pick_the_first_of_equal_extremes_as_argmin_and_argmax_do():
    """``vnav.sensors.image_features`` finds the extreme points by ``list.index`` of ``min``/``max``: the same
    points as ``np.argmin``/``np.argmax`` (the first of equal values), with ties and signed zeros."""
    from vnav.sensors import image_features
    rng = np.random.default_rng(29)
    for _ in range(2000):
        n = int(rng.integers(1, 7))
        Y = [float(v) for v in rng.choice([0.0, -0.0, 0.25, -0.5, 0.25], n)] if rng.random() < 0.5 \
            else rng.uniform(-1, 1, n).tolist()
        z = rng.uniform(0.5, 4.0, n).tolist()
        ys_min, ys_max, z_min, z_max, reach = image_features(Y, z)
        lo, hi = int(np.argmin(Y)), int(np.argmax(Y))
        assert (ys_min, ys_max, z_min, z_max) == (Y[lo], Y[hi], z[lo], z[hi])
        assert reach == min(math.hypot(zi, yi * zi) for yi, zi in zip(Y, z))
