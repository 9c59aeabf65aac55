"""The snapshot of a point from one compiled call (:func:`vnav.point_kernel.point`), where a process makes
many runs.

:class:`CompiledSnapshot` is a :class:`vnav.system.Snapshot` whose flow quantities — the image, eq (1)-(3),
the danger avoided and the tracked one's state (Remark 1), the proximity, eq (13)-(15) — come from one numba
call at the point's first use, the same numbers to the bit as the Python functions give.  Each override takes
the kernel's value only where the Python one would read the same inputs (a sonar run whose ring is already
known at that point reads the ring, as Python does), and leaves to the Python functions what the kernel
flags (a singular ``J_vs``, eq (4) near rank loss or damped, ε of a sonar run not chosen yet).

Whether runs use it is the process's choice (:func:`enable`): numba's import and the kernel's loading from
its cache take about a second, which a study's worker pays once for dozens of runs and a single ``vnav run``
(a mission of a third of a second) would pay for one.  ``VNAV_NUMBA=0`` keeps the Python functions
everywhere; ``VNAV_NUMBA=1`` asks for the kernel in every process.
"""

from __future__ import annotations

import math
import os

import numpy as np

from .point_layout import (C_AXES, C_BODY, C_POINTS, NO_TRACK, O_CA_OK, O_EVS, O_EXACT, O_FEAT, O_FERR, O_JR, O_JVS,
                           O_LOST, O_NEAR, O_OA_OK, O_OCC, O_OCCLUDED, O_POSE, O_PROX, O_QCA, O_QOA, O_QVS, O_VS_OK,
                           O_XYZ)
from .sensors import _AXES, NO_OBSTACLE_M, NONE, SONAR_COUNT, Occlusion, Proximity, metres, ring_echoes, sector
from .system import Snapshot, lazy

#: the environment variable that chooses: "0" the Python functions everywhere, "1" the kernel everywhere;
#: unset, the kernel where a process asks for it (:func:`enable`: a study's workers)
ENVIRONMENT = "VNAV_NUMBA"
_state = {"enabled": None}
#: the kernel (vnav.point_kernel.point), once arrays() has made what it reads
_point = None


def enable(warm: bool = True) -> bool:
    """Use the kernel for the runs made in this process from now on, unless ``VNAV_NUMBA=0`` or numba is not
    installed; ``warm``: load (or compile) it now.  Whether it is used."""
    if os.environ.get(ENVIRONMENT) == "0":
        return False
    try:
        from . import point_kernel
    except ImportError:   # numba missing: the Python functions, the same numbers
        return False
    if not interpreter_matches():   # this Python's hypot or sum is not the one the kernel follows
        return False
    _state["enabled"] = True
    if warm:   # and whether its ring may stand for numpy's, so that no run pays for either
        warm_up(point_kernel)
        ring_matches()
    return True


def enabled() -> bool:
    """Whether a run made now uses :class:`CompiledSnapshot` (:func:`enable`, ``VNAV_NUMBA``)."""
    if _state["enabled"] is None:
        _state["enabled"] = os.environ.get(ENVIRONMENT) == "1" and enable(warm=False)
    return bool(_state["enabled"])


def worker_setup(parent: int) -> None:
    """Initializer of the worker processes of vnav's studies and sweeps: :func:`hybrid.sweep.worker_setup`, and
    the kernel for the runs to come (loaded from numba's cache; compiled there on the first use after an
    install, about 8 s)."""
    from hybrid.sweep import worker_setup as setup
    setup(parent)
    enable()


def warm_up(point_kernel) -> None:
    """Compile the kernel (or load it from numba's cache) on a point of no consequence."""
    n = 3
    consts = np.ones(point_kernel.C_POINTS + 17 * n)
    consts[point_kernel.C_N], consts[point_kernel.C_SONAR] = n, 0.0
    consts[point_kernel.C_POINTS:point_kernel.C_POINTS + 3 * n] = [3.0, 0.0, 0.0, 3.0, 1.0, 0.0, 3.0, 0.0, 1.0]
    point_kernel.point(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, point_kernel.NO_TRACK, -1, -1, math.nan, consts,
                       np.zeros((0, 4)))


def arrays(ctx) -> tuple:
    """What the kernel reads of a run's :class:`vnav.system.Context`: its constants and its obstacles (and the
    kernel imported, for the snapshots that read them)."""
    global _point
    from .point_kernel import point
    from .point_layout import constants, obstacle_array
    _point = point
    return constants(ctx), obstacle_array(ctx)


def interpreter_matches() -> bool:
    """Whether this interpreter's ``math.hypot`` and ``sum`` of floats are the ones the kernel follows (CPython
    3.11's: :func:`vnav.point_kernel.py_hypot`, and a sum added in order, where 3.12 compensates its
    rounding), checked on random numbers once per process: elsewhere the kernel's values could differ from
    the Python functions' in the last bit, so the runs keep the Python functions."""
    if _state.get("interpreter") is None:
        from operator import mul
        from .point_kernel import py_hypot
        rng = np.random.default_rng(3)
        pairs = np.exp(rng.uniform(-12, 12, (2000, 2))).tolist()
        same = all(py_hypot(a, b) == math.hypot(a, b) for a, b in pairs)
        for row, diff in rng.normal(size=(300, 2, 8)).tolist():
            total = 0.0
            for a, b in zip(row, diff):
                total += a * b
            same = same and total == sum(map(mul, row, diff))
        _state["interpreter"] = same
    return _state["interpreter"]


def ring_matches() -> bool:
    """Whether :func:`vnav.point_kernel.ring` gives :func:`vnav.sensors.ring_echoes`'s echoes to the bit on this
    machine: numpy takes the C library's ``sin``, ``cos``, ``arctan2``, ``arcsin`` and ``hypot`` on some
    processors and vectorized ones of its own on others (AVX-512), and the kernel the C library's.  Checked
    once per process on 400 states of a random room of eight obstacles."""
    if _state.get("ring") is None:
        from .point_kernel import ring
        rng = np.random.default_rng(20261224)
        obstacles = np.column_stack([rng.uniform(-3, 3, (8, 2)), rng.uniform(0.05, 0.8, 8), np.ones(8)])
        consts = np.zeros(C_POINTS)
        consts[C_BODY], consts[C_AXES:C_AXES + SONAR_COUNT] = 0.25, _AXES
        rows = tuple(map(tuple, obstacles.tolist()))
        same = True
        for x, y, theta in rng.uniform(-3, 3, (400, 3)):
            mine, numpy_ = ring(x, y, theta, consts, obstacles), ring_echoes(x, y, theta, rows, 0.25)
            same = same and all(a.dtype == b.dtype and a.tobytes() == b.tobytes() for a, b in zip(mine, numpy_))
        _state["ring"] = same
    return _state["ring"]


def _occlusion(k: list, at: int) -> Occlusion:
    """The Occlusion whose twelve fields are at ``k[at:]``."""
    v = k[at:at + 12]
    return Occlusion(*v[:9], int(v[9]), v[10] != 0.0, int(v[11]))


class CompiledSnapshot(Snapshot):
    """A :class:`~vnav.system.Snapshot` whose flow quantities come from :func:`vnav.point_kernel.point`."""

    @lazy
    def _k(self) -> list:
        """The kernel's values as a list of floats: each quantity below reads a few of them, and a list's
        items and slices are read faster than an array's."""
        ctx, sensor = self.ctx, self.sonar_n
        noise = math.nan
        if sensor is None:
            sensor = -1
        elif ctx.noise is not None and 0 <= sensor < SONAR_COUNT:   # Snapshot._noise_row's, at the sensor
            noise = float(ctx.noise[self.sonar_k % len(ctx.noise), sensor])
        x, y, theta, pan = self.__dict__["_values"] = tuple(map(float, self._state[:4]))   # Snapshot._values
        tracked, coll = self.tracked, self.coll_tracked
        return _point(x, y, theta, pan, float(self.l_offset), float(self._side),
                      NO_TRACK if tracked is None else int(tracked), -1 if coll is None else int(coll), int(sensor),
                      noise, *ctx.kernel).tolist()

    def _ring(self, x: float, y: float, theta: float) -> tuple:
        if not ring_matches():   # numpy's sin, arctan2, ... are not the C library's here: numpy's ring
            return Snapshot._ring(self, x, y, theta)
        from .point_kernel import ring
        return ring(x, y, theta, *self.ctx.kernel)

    def _python(self, name: str):
        """The quantity ``name`` as :class:`~vnav.system.Snapshot` computes it."""
        return getattr(Snapshot, name).function(self)

    # -- the state's own ------------------------------------------------------------------
    @lazy
    def _pose(self):
        return tuple(self._k[O_POSE:O_POSE + 3])

    @lazy
    def J_r_rows(self):
        k = self._k[O_JR:O_JR + 9]
        return tuple(k[0:3]), tuple(k[3:6]), tuple(k[6:9])

    @lazy
    def image_values(self):
        k, n = self._k[O_XYZ:], len(self.ctx.points_rows)
        return k[:n], k[n:2 * n], k[2 * n:3 * n]

    @lazy
    def J_vs_rows(self):
        k = self._k[O_JVS:O_JVS + 9]
        return [tuple(k[0:3]), tuple(k[3:6]), tuple(k[6:9])]

    @lazy
    def e_vs_values(self):
        return tuple(self._k[O_EVS:O_EVS + 3])

    @lazy
    def feature_error_px(self) -> float:
        return self._k[O_FERR]

    @lazy
    def _occlusion_features(self) -> tuple:
        return tuple(self._k[O_FEAT:O_FEAT + 5])

    @lazy
    def qdot_vs(self):
        k = self._k
        return np.array(k[O_QVS:O_QVS + 3]) if k[O_VS_OK] else self._python("qdot_vs")   # singular: it raises

    # -- occlusion (Remark 1) -------------------------------------------------------------------
    @lazy
    def occlusion(self) -> Occlusion:
        return _occlusion(self._k, O_OCC)   # the tracked candidate is that of all candidates: one branch

    @lazy
    def nearest_to_track(self) -> Occlusion:
        return _occlusion(self._k, O_NEAR)

    @lazy
    def tracked_lost(self) -> bool:
        return bool(self._k[O_LOST])

    @lazy
    def occluded(self) -> bool:
        return bool(self._k[O_OCCLUDED])

    # -- proximity ---------------------------------------------------------------------------
    def _exact(self, at: int) -> Proximity:
        d_coll, det, _, index, radius = self._k[at:at + 5]
        if index < 0:
            return Proximity(math.inf, 0.0, 0, NONE, 1.0)
        return Proximity(d_coll, det, sector(det), int(index), radius)

    @lazy
    def nearest_proximity(self) -> Proximity:
        if self.ctx.sonar:   # the smallest reading of the whole ring
            return self._python("nearest_proximity")
        return self._exact(O_EXACT)

    @lazy
    def true_clearance(self) -> float:
        if not self.ctx.sonar:
            return self.nearest_proximity.d_coll
        return self._k[O_EXACT]

    @lazy
    def proximity(self) -> Proximity:
        if not self.ctx.sonar:
            return self.nearest_proximity if self.coll_tracked is None else self._exact(O_PROX)
        sensor = self.sonar_n
        # the tracked sensor alone, unless the ring is known here (Snapshot._sonar): then the ring's reading
        if sensor is None or "sonar_readings" in self.__dict__ or not 0 <= sensor < SONAR_COUNT:
            return self._python("proximity")
        self.__dict__["_prox_compiled"] = True
        d_coll, det, _, index, radius = self._k[O_PROX:O_PROX + 5]
        if index < 0:
            return Proximity(math.inf, 0.0, sensor, NONE, 1.0)
        return Proximity(d_coll, det, sensor, int(index), radius)

    @lazy
    def d_occ_px(self) -> float:
        return self._k[O_OCC] * self.ctx.camera.focal_px   # the danger avoided's d_occ (occlusion)

    @lazy
    def d_coll_m(self) -> float:
        if self.ctx.sonar:   # which reading proximity takes depends on what is known already: its own choice
            return metres(self.proximity.d_coll)
        at = O_EXACT if self.coll_tracked is None else O_PROX   # as proximity chooses, without its tuple
        k = self._k   # at: d_coll, θ_det, sensor, obstacle (< 0: none sensed), radius + body
        return metres(k[at]) if k[at + 3] >= 0 else NO_OBSTACLE_M

    # -- the avoidance controllers ---------------------------------------------------------------
    @lazy
    def qdot_oa(self):
        k = self._k
        return np.array(k[O_QOA:O_QOA + 3]) if k[O_OA_OK] else self._python("qdot_oa")

    @lazy
    def qdot_ca(self):
        k = self._k
        if k[O_CA_OK] and (not self.ctx.sonar or self._proximity_compiled()):
            return np.array(k[O_QCA:O_QCA + 3])
        return self._python("qdot_ca")

    def _proximity_compiled(self) -> bool:
        """Whether :attr:`proximity` (computed now if it is not yet) is the kernel's, which its q̇_ca reads."""
        self.proximity   # noqa: B018 - the lazy property decides its branch on first use
        return "_prox_compiled" in self.__dict__


def recorded_snapshots(scenario, strategy: str, limit: int, **options) -> list:
    """The arguments of the first ``limit`` snapshots a run makes (:func:`vnav.runner.run` of ``scenario`` by
    ``strategy`` with ``options``), each ``(ctx, t, state, ...)`` as :class:`~vnav.system.Snapshot` takes
    them: the points real runs visit, to check and time the kernel on (tests/test_point_kernel.py,
    benchmarks/bench_point.py)."""
    from .runner import run
    made, original = [], Snapshot.__init__

    def record(self, ctx, t, state, *args, **kwargs):
        if len(made) < limit:
            made.append((ctx, t, tuple(map(float, state[:4])), *args))
        original(self, ctx, t, state, *args, **kwargs)
    Snapshot.__init__ = record
    try:
        run(scenario, strategy, **options)
    finally:
        Snapshot.__init__ = original
    return made
