"""The 16-sensor sonar ring and the proximity data of section 2.5.1."""

import math

import numpy as np
import pytest

from vnav.sensors import SONAR_COUNT, proximity_exact, proximity_sonar, sonar_proximity, sonar_ring, sonar_sensor

BODY = 0.25


def test_an_obstacle_on_a_sensor_axis_reads_its_surface_distance():
    """Obstacle centred on the axis of sensor 3: reading = centre distance - body - radius."""
    theta, n = 0.3, 3
    axis = theta + 2 * n * math.pi / SONAR_COUNT
    obstacle = (1.0 + 2.0 * math.cos(axis), -0.5 + 2.0 * math.sin(axis), 0.4, 1.0)
    readings, which = sonar_ring(1.0, -0.5, theta, [obstacle], BODY)
    assert readings[n] == pytest.approx(2.0 - BODY - 0.4, abs=1e-12) and which[n] == 0
    prox = proximity_sonar(1.0, -0.5, theta, [obstacle], BODY)
    assert prox.sensor == n and prox.d_coll == pytest.approx(1.35, abs=1e-12)
    assert prox.theta_det == pytest.approx(2 * n * math.pi / SONAR_COUNT)


def test_a_cone_edge_reading_is_the_intersection_of_the_edge_ray_with_the_disc():
    """Off the axis by more than the half cone, the disc is hit by the cone's edge ray first."""
    half = math.radians(12.5)
    off = math.radians(20.0)
    rho, radius = 1.5, 0.4                       # from sensor 0's position, which is (BODY, 0)
    centre = np.array([BODY + rho * math.cos(off), rho * math.sin(off)])
    readings, which = sonar_ring(0.0, 0.0, 0.0, [(*centre, radius, 1.0)], BODY)
    # independent: solve |s + t u - c| = r for the edge ray u at +12.5 deg from sensor 0
    s, u = np.array([BODY, 0.0]), np.array([math.cos(half), math.sin(half)])
    b = u @ (s - centre)
    t = -b - math.sqrt(b * b - ((s - centre) @ (s - centre) - radius ** 2))
    assert which[0] == 0 and readings[0] == pytest.approx(t, abs=1e-12)


def test_nothing_in_range_reads_max_range_and_no_obstacle():
    readings, which = sonar_ring(0.0, 0.0, 0.0, [(10.0, 0.0, 0.3, 1.0)], BODY, max_range=3.0)
    assert np.all(readings == 3.0) and np.all(which == -1)
    assert math.isinf(proximity_sonar(0.0, 0.0, 0.0, [(10.0, 0.0, 0.3, 1.0)], BODY).d_coll)


def test_the_sonar_never_reads_less_than_the_true_distance_from_the_body():
    """The sensors sit on the body circle, so their smallest reading bounds the exact d_coll from above."""
    rng = np.random.default_rng(3)
    obstacles = [(2.0, 0.5, 0.3, 1.0), (-1.0, 1.5, 0.5, 0.1), (0.5, -2.0, 0.25, 1.0)]
    for _ in range(200):
        x, y, theta = rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-math.pi, math.pi)
        exact = proximity_exact(x, y, theta, obstacles, BODY)
        sonar = proximity_sonar(x, y, theta, obstacles, BODY)
        assert sonar.d_coll >= exact.d_coll - 1e-12
        # the sector of the detected direction lies within one sensor spacing of the true direction
        if sonar.index == exact.index:
            error = abs((sonar.theta_det - exact.theta_det + math.pi) % (2 * math.pi) - math.pi)
            assert error <= math.asin(min(1.0, obstacles[exact.index][2] / (exact.d_coll + BODY + obstacles[exact.index][2]))) + math.pi / 8


def test_only_restricts_exact_proximity_to_the_tracked_obstacle():
    """An avoidance tracks one obstacle (vnav.model.coll_switch): ``only`` ignores a nearer one."""
    near, far = (1.0, 0.2, 0.3, 0.1), (0.0, 1.6, 0.3, 0.1)
    both = proximity_exact(0.0, 0.0, 0.0, [near, far], BODY)
    tracked = proximity_exact(0.0, 0.0, 0.0, [near, far], BODY, only=1)
    alone = proximity_exact(0.0, 0.0, 0.0, [far], BODY)
    assert both.index == 0 and tracked.index == 1
    assert tracked.d_coll == pytest.approx(alone.d_coll) and tracked.theta_det == pytest.approx(alone.theta_det)
    assert tracked.d_coll == pytest.approx(math.hypot(0.0, 1.6) - 0.3 - BODY) and tracked.d_coll > both.d_coll


def test_a_tracked_sensor_reports_its_own_reading_and_direction():
    """With the sensor tracked (vnav.model.sonar_switch) θ_det stays 2nπ/16 of that sensor even
    when a neighbour reads less; without, the smallest reading wins (section 2.5.1)."""
    obstacle = (2.0, 0.4, 0.3, 0.1)            # between the axes of sensors 0 and 1
    readings, which = sonar_ring(0.0, 0.0, 0.0, [obstacle], BODY)
    n = int(np.argmin(readings))
    other = (n + 1) % SONAR_COUNT if which[(n + 1) % SONAR_COUNT] == 0 else (n - 1) % SONAR_COUNT
    assert which[other] == 0 and readings[other] > readings[n]
    best = sonar_proximity(readings, which, [obstacle], BODY)
    held = sonar_proximity(readings, which, [obstacle], BODY, sensor=other)
    assert best.sensor == n and best.d_coll == readings[n]
    assert held.sensor == other and held.d_coll == readings[other]
    assert held.theta_det == pytest.approx(2 * other * math.pi / SONAR_COUNT - (2 * math.pi if other > 8 else 0))


def test_noise_applies_to_echoes_and_the_nearest_reading_is_an_echo():
    """A sensor with nothing in range reads max_range whatever the noise; with noise a silent
    sensor could otherwise read less than a real echo and be taken for the nearest obstacle."""
    obstacle = (2.7, 0.0, 0.2, 0.1)              # 2.25 m from sensor 0, out of range of most others
    noise = np.full(SONAR_COUNT, -0.5)
    readings, which = sonar_ring(0.0, 0.0, 0.0, [obstacle], BODY, noise=noise)
    silent = which < 0
    assert silent.any() and np.all(readings[silent] == 3.0)
    assert readings[0] == pytest.approx(2.7 - 0.2 - BODY - 0.5)
    prox = sonar_proximity(readings, which, [obstacle], BODY)
    assert prox.index == 0 and which[prox.sensor] == 0


def _ray_cast(sx, sy, axis, obstacles, half_cone, rays=4001):
    """Nearest surface point inside a sensor's cone by casting ``rays`` rays across it, and the
    obstacle it belongs to: an independent computation of one reading (from above, to the rays'
    resolution)."""
    angles = axis + np.linspace(-half_cone, half_cone, rays)
    u = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    best, which = math.inf, -1
    for index, (ox, oy, radius, _h) in enumerate(obstacles):
        w = np.array([sx - ox, sy - oy])
        c = w @ w - radius * radius
        if c <= 0:
            return 0.0, index
        b = u @ w
        disc = b * b - c
        hit = disc >= 0
        t = -b[hit] - np.sqrt(disc[hit])
        t = t[t > 0]
        if len(t) and t.min() < best:
            best, which = float(t.min()), index
    return best, which


def test_each_reading_is_the_nearest_surface_in_its_cone_found_by_ray_casting():
    """Random rooms of 0-6 discs around random poses: each of the 16 readings against rays cast across
    its cone; nothing within max_range reads max_range and no obstacle."""
    rng = np.random.default_rng(11)
    half, max_range = math.radians(12.5), 3.0
    checked = 0
    for _ in range(60):
        obstacles = [(rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(0.05, 0.8), 1.0)
                     for _ in range(rng.integers(0, 7))]
        x, y, theta = rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-4, 4)
        readings, which = sonar_ring(x, y, theta, obstacles, BODY, half_cone=half, max_range=max_range)
        assert readings.shape == which.shape == (SONAR_COUNT,)
        for n in range(SONAR_COUNT):
            axis = theta + 2 * n * math.pi / SONAR_COUNT
            cast, index = _ray_cast(x + BODY * math.cos(axis), y + BODY * math.sin(axis), axis, obstacles, half)
            if cast >= max_range + 1e-3:
                assert readings[n] == max_range and which[n] == -1
                continue
            if cast <= max_range - 1e-3:
                # the rays miss the exact nearest point by at most their spacing's worth of arc
                assert readings[n] <= cast + 1e-12 and cast - readings[n] < 2e-3
                assert which[n] == index
                checked += 1
    assert checked > 100


def test_a_sensor_inside_an_obstacle_reads_zero_and_a_ring_without_obstacles_reads_max_range():
    readings, which = sonar_ring(0.0, 0.0, 0.0, [(BODY + 0.1, 0.0, 0.2, 1.0)], BODY)
    assert readings[0] == 0.0 and which[0] == 0
    readings, which = sonar_ring(0.0, 0.0, 0.0, [], BODY, max_range=2.5)
    assert np.all(readings == 2.5) and np.all(which == -1)


def test_one_sensor_in_floats_reads_what_the_whole_ring_reads():
    """vnav.sensors.sonar_sensor (the tracked sensor, in Python floats) against the ring in numpy, over random
    poses among obstacles: on the axis, across a cone's edge, out of range, inside a disc, with noise."""
    rng = np.random.default_rng(11)
    obstacles = [(1.2, 0.3, 0.4, 1.0), (-0.6, 1.1, 0.3, 0.1), (0.4, -1.4, 0.5, 1.0), (3.9, 0.0, 0.3, 1.0)]
    kinds = set()
    for trial in range(400):
        x, y, theta = rng.uniform(-1.0, 1.5), rng.uniform(-1.5, 1.5), rng.uniform(-4.0, 4.0)
        noise = None if trial % 2 else rng.normal(0.0, 0.05, SONAR_COUNT)
        readings, which = sonar_ring(x, y, theta, obstacles, BODY, noise=noise)
        for n in range(SONAR_COUNT):
            ring, alone = sonar_proximity(readings, which, obstacles, BODY, n), sonar_sensor(
                x, y, theta, obstacles, BODY, n, noise)
            assert (alone.sensor, alone.index, alone.radius) == (ring.sensor, ring.index, ring.radius)
            assert alone.theta_det == ring.theta_det
            assert alone.d_coll == pytest.approx(ring.d_coll, rel=1e-13, abs=1e-13) or ring.d_coll == alone.d_coll
            kinds.add("none" if ring.index < 0 else "contact" if ring.d_coll == 0.0 else "echo")
    assert kinds == {"none", "contact", "echo"}


def test_the_discs_one_sensor_skips_change_nothing_it_reads(monkeypatch):
    """``sonar_sensor`` skips a disc whose nearest point lies beyond the best echo so far or beyond the range
    (``NEARER_SLACK``): among many discs, at random poses, with noise or without, every sensor reads the same
    to the bit as with no disc skipped."""
    import vnav.sensors as sensors
    rng = np.random.default_rng(17)
    obstacles = [(float(x), float(y), float(r), 1.0) for x, y, r in
                 zip(rng.uniform(-4, 4, 14), rng.uniform(-4, 4, 14), rng.uniform(0.1, 0.6, 14))]
    poses = [(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-4, 4)) for _ in range(150)]
    noises = [None if k % 2 else rng.normal(0.0, 0.05, SONAR_COUNT) for k in range(len(poses))]

    def readings():
        return [sonar_sensor(x, y, theta, obstacles, BODY, n, noise)
                for (x, y, theta), noise in zip(poses, noises) for n in range(SONAR_COUNT)]
    skipping = readings()
    monkeypatch.setattr(sensors, "NEARER_SLACK", math.inf)   # no disc is ever beyond the bound
    everything = readings()
    assert skipping == everything
    assert {p.index for p in skipping} >= {-1} and len({p.index for p in skipping}) > 5


def test_exact_proximity_is_the_nearest_surface_and_its_bearing_written_out_plainly():
    """``proximity_exact`` (the bearing computed for the nearest obstacle alone) against the plain
    computation of every obstacle's distance and bearing, to the bit, with ``only`` and without."""
    from vnav.sensors import wrap
    rng = np.random.default_rng(19)
    obstacles = [(float(x), float(y), float(r), 1.0) for x, y, r in
                 zip(rng.uniform(-4, 4, 9), rng.uniform(-4, 4, 9), rng.uniform(0.1, 0.6, 9))]
    for _ in range(300):
        x, y, theta = rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-4, 4)
        only = int(rng.integers(-1, len(obstacles) + 1)) if rng.random() < 0.3 else None
        rows = [(math.hypot(ox - x, oy - y) - r - BODY, k) for k, (ox, oy, r, _) in enumerate(obstacles)
                if only is None or k == only]
        found = proximity_exact(x, y, theta, obstacles, BODY, only=only)
        if not rows:
            assert found.index == -1 and found.d_coll == math.inf
            continue
        distance, k = min(rows)
        det = float(wrap(math.atan2(obstacles[k][1] - y, obstacles[k][0] - x) - theta))
        assert found == (distance, det, int(round(det / (2 * math.pi / 16))) % 16, k, obstacles[k][2] + BODY)
