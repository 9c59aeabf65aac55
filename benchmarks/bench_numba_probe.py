"""What a numba kernel of vnav's per-point geometry would cost and give: one kernel measured, before a port.

Run:  pip install numba && python benchmarks/bench_numba_probe.py [--points 20000]

numba is not a dependency of the project; this probe measures, for the one-sensor sonar reading the flow
makes at every point (:func:`vnav.sensors.sonar_sensor`, here ported line by line with ``njit``):
numba's import, the kernel's compile time (what a fresh clone pays once per process before its cache is
written), the time of a call from Python against the Python function's, at random states of test 3's room,
and how many of the kernel's readings equal the Python function's to the bit, with ``math.hypot`` (numba
takes the C library's, CPython 3.11 its own), with ``math.sqrt(dx * dx + dy * dy)`` and with CPython's
algorithm ported (:func:`cpython_hypot`), which is also checked alone against ``math.hypot``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def kernels(njit):
    """The one-sensor reading as three numba kernels: the distance by numba's ``math.hypot``, by a square root
    of the sum of squares, and by :func:`cpython_hypot`."""
    def make(distance):
        @njit(cache=False)
        def reading(x, y, theta, obstacles, body_radius, axis_n, max_range, half_cone, slack):
            axis = theta + axis_n
            sx, sy = x + body_radius * math.cos(axis), y + body_radius * math.sin(axis)
            best, nearest = math.inf, -1
            bound = max_range + slack
            for index in range(obstacles.shape[0]):
                dx, dy, radius = obstacles[index, 0] - sx, obstacles[index, 1] - sy, obstacles[index, 2]
                rho = distance(dx, dy)
                if rho - radius > bound:
                    continue
                if rho <= radius:
                    value = 0.0
                else:
                    off = abs((math.atan2(dy, dx) - axis + math.pi) % (2 * math.pi) - math.pi)
                    if off <= half_cone:
                        value = rho - radius
                    elif off - math.asin(radius / rho) <= half_cone:
                        perp = rho * math.sin(off - half_cone)
                        value = rho * math.cos(off - half_cone) - math.sqrt(max(0.0, radius * radius - perp * perp))
                    else:
                        value = math.inf
                if value < best:
                    best, nearest = value, index
                    bound = min(best, max_range) + slack
            return best, nearest
        return reading

    hypot = njit(lambda dx, dy: math.hypot(dx, dy))
    root = njit(lambda dx, dy: math.sqrt(dx * dx + dy * dy))
    return make(hypot), make(root), make(cpython_hypot(njit))


def cpython_hypot(njit):
    """``math.hypot`` of two finite numbers as CPython 3.11 computes it (``vector_norm`` in its mathmodule.c),
    written for numba: the squares scaled by a power of two, added exactly with their rounding errors carried
    (the error of a product by Veltkamp's splitting, which gives the same bits as an FMA), a square root, and
    one differential correction."""
    @njit
    def exact_product(x, y):
        def split(v):
            t = v * 134217729.0   # 2**27 + 1
            hi = t - (t - v)
            return hi, v - hi
        xh, xl = split(x)
        yh, yl = split(y)
        p = x * y
        return p, ((xh * yh - p) + xh * yl + xl * yh) + xl * yl

    @njit
    def norm(a, b):
        a, b = abs(a), abs(b)
        big = a if a > b else b
        if math.isinf(big) or big == 0.0:
            return big
        if math.isnan(a) or math.isnan(b):
            return math.nan
        scale = math.ldexp(1.0, -math.frexp(big)[1])
        csum, frac1, frac2 = 1.0, 0.0, 0.0
        for v in (a * scale, b * scale):
            hi, lo = exact_product(v, v)
            total = csum + hi
            frac2 += (csum - total) + hi
            csum = total
            frac1 += lo
        h = math.sqrt(csum - 1.0 + (frac1 + frac2))
        hi, lo = exact_product(-h, h)
        total = csum + hi
        frac2 += (csum - total) + hi
        csum = total
        frac1 += lo
        h += (csum - 1.0 + (frac1 + frac2)) / (2.0 * h)
        return h / scale
    return norm


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--points", type=int, default=20000, help="random states (default 20000)")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    try:
        from numba import __version__, njit
    except ImportError:
        print("bench_numba_probe.py: numba is not installed (it is no dependency of the project): "
              "'pip install numba' first", file=sys.stderr)
        return 2
    imported = time.perf_counter() - start
    from vnav.runner import MODELS
    from vnav.scenario import load_scenario
    from vnav.sensors import _AXES, NEARER_SLACK, sonar_sensor
    scenario = load_scenario(MODELS / "scenarios" / "test3.yaml")
    obstacles = tuple((float(ob.x), float(ob.y), float(ob.radius), float(ob.height)) for ob in scenario.obstacles)
    array = np.array(obstacles, dtype=float).reshape(-1, 4)
    radius, max_range, half_cone = 0.25, 3.0, math.radians(12.5)   # the models' body radius, sonar_sensor's defaults
    by_hypot, by_root, by_cpython = kernels(njit)
    start = time.perf_counter()
    by_hypot(0.0, 0.0, 0.0, array, radius, 0.0, max_range, half_cone, NEARER_SLACK)
    compiled = time.perf_counter() - start
    by_root(0.0, 0.0, 0.0, array, radius, 0.0, max_range, half_cone, NEARER_SLACK)
    rng = np.random.default_rng(3)
    states = [(float(rng.uniform(-0.5, 4.0)), float(rng.uniform(-1.5, 1.5)), float(rng.uniform(-3.0, 3.0)),
               int(rng.integers(0, 16))) for _ in range(args.points)]
    start = time.perf_counter()
    python = [sonar_sensor(x, y, theta, obstacles, radius, n).d_coll for x, y, theta, n in states]
    python_time = time.perf_counter() - start
    start = time.perf_counter()
    hypot = [by_hypot(x, y, theta, array, radius, _AXES[n], max_range, half_cone, NEARER_SLACK)
             for x, y, theta, n in states]
    numba_time = time.perf_counter() - start
    root = [by_root(x, y, theta, array, radius, _AXES[n], max_range, half_cone, NEARER_SLACK)
            for x, y, theta, n in states]
    ported = [by_cpython(x, y, theta, array, radius, _AXES[n], max_range, half_cone, NEARER_SLACK)
              for x, y, theta, n in states]
    norm = cpython_hypot(njit)
    pairs = rng.standard_normal((args.points, 2)) * 10.0 ** rng.integers(-5, 6, size=(args.points, 1))
    same_norm = sum(norm(a, b) == math.hypot(a, b) for a, b in pairs.tolist())

    def reading(found):   # the Proximity's d_coll: inf where nothing is in range
        best, nearest = found
        return best if nearest >= 0 and best < max_range else math.inf
    same_hypot = sum(reading(k) == p for k, p in zip(hypot, python))
    same_root = sum(reading(k) == p for k, p in zip(root, python))
    print(f"numba {__version__}: import {imported:.2f} s, the kernel's compile {compiled:.2f} s")
    print(f"a call: Python {1e6 * python_time / args.points:.2f} µs, numba {1e6 * numba_time / args.points:.2f} µs "
          f"({args.points} states of test 3's room, {len(obstacles)} obstacles)")
    same_ported = sum(reading(k) == p for k, p in zip(ported, python))
    print(f"readings equal to the bit: by numba's hypot {same_hypot}/{args.points}, by sqrt "
          f"{same_root}/{args.points}, by CPython's hypot ported {same_ported}/{args.points}")
    print(f"CPython's hypot ported, against math.hypot on {args.points} random pairs from 1e-5 to 1e5: "
          f"{same_norm} equal to the bit")
    return 0


if __name__ == "__main__":
    sys.exit(main())
