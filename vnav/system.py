"""Everything the controllers need at one instant, computed lazily.

A :class:`Context` holds the constants of a run (robot, camera, landmark,
desired features, obstacles, envelopes, gains); a :class:`Snapshot` is the
robot at one state, with each quantity of the paper computed on first use:
``J_r`` (eq 1), the features (eq 2; ``L(s)`` only inside the products that
read it, :mod:`vnav.kernels`), ``e_vs`` (eq 3), occlusion data
(2.4.1), ``e_occ``/``J_occ`` (eq 6-8), ``e_oa`` (eq 5), the path errors
(eq 9), ``e_coll``/``J_coll`` (eq 10, 12), ``e_ca`` (eq 11) and the three
controllers (eq 13-15).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hybrid.expressions import solve3

from . import kernels, tasks
from .camera import Camera, interaction_matrix
from .robot import Geometry
from .sensors import (Occlusion, Proximity, candidates_of, image_features, metres, path_errors, proximity_exact,
                      ring_echoes, select_occlusion, sonar_proximity, sonar_sensor, tracked_candidate, with_noise)


class lazy:
    """A property computed on first use and kept in the instance, like :func:`functools.cached_property`
    without its lock: Python 3.11's takes an ``RLock`` on every first use, and a snapshot computes a few
    dozen quantities once each, at every point the solver evaluates (3.12 dropped the lock)."""

    def __init__(self, function):
        self.function, self.name = function, function.__name__
        self.__doc__ = function.__doc__

    def __set_name__(self, owner, name):
        self.name = name

    def __get__(self, instance, owner=None):
        if instance is None:
            return self
        value = instance.__dict__[self.name] = self.function(instance)
        return value


#: states whose sonar echoes a run keeps (Context.echoes)
KEPT_ECHOES = 4
#: the names of the gains (eq 5, 10, 11, 13-15, 26, and v_r); their values are the models' defaults
GAIN_NAMES = ("lambda_vs", "lambda_oa", "lambda_ca", "tau_vs", "tau_oa", "tau_ca", "beta_oa", "beta_ca", "k_coll",
              "v_r", "damping_oa")
#: where every vnav model's parameters and their defaults are written (each model extends it)
BASE_MODEL = Path(__file__).resolve().parent / "models" / "parts" / "vnav_base.yaml"


def _default_gains() -> dict:
    """The gains as the models' base file sets them: the one place they are written."""
    import yaml
    params = yaml.load(BASE_MODEL.read_text(encoding="utf-8"), Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    return {name: float(params["params"][name]) for name in GAIN_NAMES}


#: the gains of the vnav models, the same for both strategies and every test (section 4)
DEFAULT_GAINS = _default_gains()
#: the switching dynamics' rates of eq (26): the dynamical models' expressions read them, no function here does
SWITCHING_RATES = frozenset({"tau_vs", "tau_oa", "tau_ca"})
#: gains that may be 0 (no secondary task, no damping); every other gain must be positive (λ, τ > 0, eq 26;
#: k > 0, eq 10; v_r > 0, so that v never vanishes on ξ0)
NON_NEGATIVE_GAINS = {"beta_oa", "beta_ca", "damping_oa"}


def gain_problem(name: str, value: float) -> str | None:
    """What is wrong with ``value`` for the gain ``name`` (None if nothing): the one rule a scenario's
    ``gains``, ``--set`` and :func:`vnav.runner.run`'s ``params`` all go through.  A gain is finite and > 0
    (λ, τ, k, v_r), or >= 0 for the secondary-task gains and the damping (:data:`NON_NEGATIVE_GAINS`)."""
    if value != value or value in (float("inf"), float("-inf")):
        return f"must be a finite number, got {value!r}"
    if value < 0 if name in NON_NEGATIVE_GAINS else value <= 0:
        return f"the gain must be {'>= 0' if name in NON_NEGATIVE_GAINS else '> 0'}, got {value!r}"
    return None


@dataclass(frozen=True)
class Context:
    geometry: Geometry
    camera: Camera
    landmark_points: np.ndarray
    s_star: np.ndarray
    z_star: np.ndarray
    L_star_pinv: np.ndarray
    obstacles: tuple
    occluder_height: float
    D: tuple          # (D-, D0, D+) normalized
    d: tuple          # (d-, d0, d+) metres
    gains: dict
    sonar: bool
    noise: np.ndarray | None   # one row of 16 per firing of the ring (discrete sonar_k)
    eps_bord: float   # normalized: an obstacle this near the image side is leaving it
    sonar_margin: float  # m: hysteresis of the tracked sonar
    #: the same numbers as tuples of floats, for the scalar kernels (vnav.kernels)
    points_rows: tuple = ()
    L_star_pinv_rows: tuple = ()
    L_star_pinv_pairs: tuple = ()
    s_star_values: tuple = ()
    #: the sonar ring's echoes at the last few states, {(x, y, θ): ring_echoes(...)}: this run's, as the
    #: Context is (made once per run, vnav.model.context)
    echoes: dict = field(default_factory=dict, compare=False, repr=False)
    #: what the compiled kernel of a point reads (vnav.compiled.arrays), where this process's runs use it
    #: (vnav.compiled.enabled): their snapshots are then vnav.compiled.CompiledSnapshot; None: Snapshot
    kernel: tuple | None = field(default=None, compare=False, repr=False)

    @classmethod
    def from_params(cls, p) -> "Context":
        geometry = Geometry(p["Dx"], p["Cx"], p["Cy"], p["camera_height"], p["body_radius"])
        camera = Camera(p["focal_px"], p["width_px"])
        points = np.asarray(p["landmark"], dtype=float).reshape(-1, 3)
        s_star = np.asarray(p["s_star"], dtype=float)
        z_star = np.asarray(p["z_star"], dtype=float)
        if len(points) < 3 or s_star.size != 2 * len(points) or z_star.size != len(points):
            raise ValueError(
                f"the world parameters are not set (landmark: {np.size(p['landmark'])} values, s_star: "
                f"{s_star.size}, z_star: {z_star.size}; need 3 per corner, 2 per corner, 1 per corner): the vnav "
                f"models take them from a scenario file, so run 'vnav run vnav/models/scenarios/test1.yaml --strategy "
                f"...' (or vnav.runner.run) rather than 'hybrid simulate' on the model alone")
        X, Y = s_star[0::2], s_star[1::2]
        L_star = interaction_matrix(X, Y, z_star)
        obstacles = tuple(tuple(row) for row in np.asarray(p["obstacles"], dtype=float).reshape(-1, 4))
        f = camera.focal_px
        noise = None
        if p["sonar"] and p["sonar_noise"] > 0:
            rng = np.random.default_rng(int(p["seed"]))
            noise = rng.normal(0.0, p["sonar_noise"], size=(4096, 16))
        L_star_pinv = np.linalg.pinv(L_star)
        ctx = cls(geometry, camera, points, s_star, z_star, L_star_pinv, obstacles,
                   float(np.min(points[:, 2])), (p["D_minus"] / f, p["D_0"] / f, p["D_plus"] / f),
                   (p["d_minus"], p["d_0"], p["d_plus"]), {k: float(p[k]) for k in DEFAULT_GAINS if k not in SWITCHING_RATES},
                   bool(p["sonar"]), noise, p["eps_bord_px"] / f, float(p["sonar_margin_m"]),
                   tuple(map(tuple, points.tolist())), tuple(map(tuple, L_star_pinv.tolist())),
                   kernels.pairs(L_star_pinv.tolist()), tuple(s_star.tolist()))
        from . import compiled
        return dataclasses.replace(ctx, kernel=compiled.arrays(ctx)) if compiled.enabled() else ctx


class ControlLaws:
    """Eq (14) and (15) from the task vectors, the same at one state (:class:`Snapshot`) and over many
    (:class:`vnav.batch.Batch`)."""

    @lazy
    def qdot_oa(self):
        """``q̇_oa = -γ_oa e_oa`` (eq 14)."""
        return -self.ctx.gains["lambda_oa"] * self.e_oa

    @lazy
    def qdot_ca(self):
        """``q̇_ca = -γ_ca e_ca`` (eq 15)."""
        return -self.ctx.gains["lambda_ca"] * self.e_ca


class Snapshot(ControlLaws):
    """The robot at state ``(x, y, θ, ϑ)`` with curvilinear abscissa offset.

    Parameters
    ----------
    ctx : Context
    t : float
    state : array (x, y, theta, pan)
    l_offset : float
        ``l - v_r t`` of eq (10) as the model keeps it.
    side : float
        ε of the avoidance motion (+1 obstacle on the right, -1 left, 0 not
        chosen yet: chosen from the obstacle's side).
    """

    def __init__(self, ctx: Context, t: float, state, l_offset: float = 0.0, side: float = 0.0,
                 tracked: int | None = None, coll_tracked: int | None = None, sonar_n: int | None = None,
                 sonar_k: int = 0):
        self.ctx, self.t = ctx, t
        self._state = state
        self.l_offset, self._side = l_offset, side
        self.tracked = tracked
        self.coll_tracked = coll_tracked
        self.sonar_n = sonar_n
        self.sonar_k = sonar_k

    def but(self, **changes) -> "Snapshot":
        """The same instant with some discrete choices changed (what a reset would make them):
        ``l_offset``, ``side``, ``tracked``, ``coll_tracked``, ``sonar_n``, ``sonar_k``."""
        fields = {"l_offset": self.l_offset, "side": self._side, "tracked": self.tracked,
                  "coll_tracked": self.coll_tracked, "sonar_n": self.sonar_n, "sonar_k": self.sonar_k}
        unknown = set(changes) - set(fields)
        if unknown:
            raise TypeError(f"Snapshot.but: unknown field(s) {sorted(unknown)}; choose from {sorted(fields)}")
        fields.update(changes)
        return type(self)(self.ctx, self.t, self._state, **fields)

    # -- robot and camera -----------------------------------------------------
    @lazy
    def state(self) -> np.ndarray:
        """``(x, y, θ, ϑ)`` as an array."""
        return np.array(self._values)

    @lazy
    def _values(self):
        """The state as Python floats (the kernels' arguments)."""
        x, y, theta, pan = map(float, self._state[:4])
        return x, y, theta, pan

    @lazy
    def J_r_rows(self):
        g = self.ctx.geometry
        return kernels.jacobian(self._values[3], g.Dx, g.Cx, g.Cy)   # eq (1)

    @lazy
    def J_r(self):
        return np.array(self.J_r_rows)

    @lazy
    def _pose(self):
        g = self.ctx.geometry
        return kernels.camera_pose(*self._values, g.Dx, g.Cx, g.Cy)

    @lazy
    def camera_pose(self):
        cx, cy, phi = self._pose
        return np.array([cx, cy]), phi

    @lazy
    def image_values(self):
        """``X``, ``Y``, ``z`` of the landmark points as lists of floats."""
        cx, cy, phi = self._pose
        return kernels.project(self.ctx.points_rows, cx, cy, phi, self.ctx.geometry.camera_height)

    @lazy
    def feature_error_px(self) -> float:
        """Largest distance between a landmark point and its desired position (px)."""
        X, Y, _ = self.image_values
        return kernels.feature_error(X, Y, self.ctx.s_star_values) * self.ctx.camera.focal_px

    @lazy
    def in_view(self) -> bool:
        X, Y, z = self.image_values
        y_max = self.ctx.camera.y_max
        return all(zi > 1e-6 for zi in z) and all(abs(Yi) <= y_max for Yi in Y)

    # -- occlusion ------------------------------------------------------------------
    @lazy
    def _occlusion_features(self) -> tuple:
        _, Y, z = self.image_values
        return image_features(Y, z)

    @lazy
    def occlusion_candidates(self) -> list:
        cx, cy, phi = self._pose   # the camera's position in floats (camera_pose: the same numbers as an array)
        return candidates_of(self._occlusion_features, self.ctx.obstacles, (cx, cy), phi, self.ctx.camera.y_max,
                             self.ctx.occluder_height)

    @lazy
    def nearest_to_track(self) -> Occlusion:
        """The nearest danger worth tracking (Remark 1): an obstacle whose border is within
        ``eps_bord`` of the image side is leaving the image and is skipped, so that a
        re-selection when the tracked obstacle leaves picks what remains."""
        eps = self.ctx.eps_bord
        return select_occlusion([c for c in self.occlusion_candidates if c.source < 0 or c.d_bord >= eps])

    @lazy
    def occlusion(self) -> Occlusion:
        """The danger avoided: the tracked candidate, or the nearest (Remark 1).  Where the candidates are
        not known yet, the tracked one alone is made (what the flow reads); all of them only if it is gone."""
        if self.tracked is not None and "occlusion_candidates" not in self.__dict__:
            cx, cy, phi = self._pose
            found = tracked_candidate(self._occlusion_features, self.ctx.obstacles, (cx, cy), phi,
                                      self.ctx.camera.y_max, self.ctx.occluder_height, self.tracked)
            if found is not None:
                return found
        return select_occlusion(self.occlusion_candidates, self.tracked)

    @lazy
    def tracked_lost(self) -> bool:
        """The tracked danger is no longer a candidate (it left the image, or went behind the landmark)."""
        return self.tracked is not None and all(c.source != self.tracked for c in self.occlusion_candidates)

    @lazy
    def occluded(self) -> bool:
        """An obstacle in the image overlaps the landmark."""
        return any(c.occluded for c in self.occlusion_candidates)

    @lazy
    def dYs_dq(self):
        o = self.occlusion
        return kernels.image_row(o.Y_s, o.z_s, self.J_r_rows)      # eq (8)

    @lazy
    def dYocc_dq(self):
        o = self.occlusion
        return kernels.image_row(o.Y_occ, o.z_occ, self.J_r_rows)  # eq (8)

    # -- proximity ---------------------------------------------------------------------
    @lazy
    def sonar_readings(self):
        """The 16 readings and the obstacle behind each (section 2.5.1): the echoes of this state (kept for the
        last few states: a firing reads the ring before and after its new noise, at one state) with the
        noise of the firing in effect."""
        x, y, theta = self._values[:3]
        echoes = self.ctx.echoes.get((x, y, theta))
        if echoes is None:
            echoes = self._ring(x, y, theta)
            for array in echoes:   # shared by the snapshots of this state: read, never written
                array.flags.writeable = False
            if len(self.ctx.echoes) >= KEPT_ECHOES:
                del self.ctx.echoes[next(iter(self.ctx.echoes))]
            self.ctx.echoes[(x, y, theta)] = echoes
        return with_noise(echoes, self._noise_row)

    def _ring(self, x: float, y: float, theta: float) -> tuple:
        """The ring's echoes at a state (:func:`vnav.sensors.ring_echoes`)."""
        return ring_echoes(x, y, theta, self.ctx.obstacles, self.ctx.geometry.body_radius)

    @lazy
    def _noise_row(self):
        """The 16 noise values of the firing in effect (row ``sonar_k`` of the run's draws), or None."""
        return None if self.ctx.noise is None else self.ctx.noise[self.sonar_k % len(self.ctx.noise)]

    def _sonar(self, sensor: int | None) -> Proximity:
        if sensor is not None and "sonar_readings" not in self.__dict__:
            # the tracked sensor alone (what the flow reads), unless the whole ring is already known here
            x, y, theta = self._values[:3]
            return sonar_sensor(x, y, theta, self.ctx.obstacles, self.ctx.geometry.body_radius, sensor,
                                self._noise_row)
        readings, which = self.sonar_readings
        return sonar_proximity(readings, which, self.ctx.obstacles, self.ctx.geometry.body_radius, sensor)

    @lazy
    def true_clearance(self) -> float:
        """Distance from the body to the nearest obstacle surface from the geometry, whatever the
        sensing: contact is a fact of the world, not a sensor reading."""
        if not self.ctx.sonar:
            return self.nearest_proximity.d_coll
        x, y, theta = self._values[:3]
        return proximity_exact(x, y, theta, self.ctx.obstacles, self.ctx.geometry.body_radius).d_coll

    @lazy
    def nearest_proximity(self) -> Proximity:
        """The nearest obstacle (sonar: the smallest reading): what the zone entries and a new
        avoidance use."""
        if self.ctx.sonar:
            return self._sonar(None)
        x, y, theta = self._values[:3]
        return proximity_exact(x, y, theta, self.ctx.obstacles, self.ctx.geometry.body_radius)

    @lazy
    def proximity(self) -> Proximity:
        """What collision avoidance acts on; it changes only at events, like the avoided danger of
        Remark 1.  Exact geometry: the obstacle tracked during an avoidance (``coll_track``), else
        the nearest.  Sonar: the tracked sensor (``sonar_n``; the ring cannot tell obstacles apart)."""
        if self.ctx.sonar:
            return self._sonar(self.sonar_n)
        if self.coll_tracked is None:
            return self.nearest_proximity
        x, y, theta = self._values[:3]
        return proximity_exact(x, y, theta, self.ctx.obstacles, self.ctx.geometry.body_radius,
                               only=self.coll_tracked)

    # -- the two distances the weights of eq (17)-(19) read at every point ------------------------
    @lazy
    def d_occ_px(self) -> float:
        """``d_occ`` of the danger avoided, in pixels (section 2.4.1)."""
        return float(self.occlusion.d_occ) * self.ctx.camera.focal_px

    @lazy
    def d_coll_m(self) -> float:
        """``d_coll`` of what collision avoidance acts on (m), NO_OBSTACLE_M where nothing is sensed."""
        return metres(self.proximity.d_coll)

    @lazy
    def side(self) -> float:
        side = self._side
        if side:   # its sign, as np.sign gives it (nan stays nan), without a numpy call at every point
            return 1.0 if side > 0 else -1.0 if side < 0 else float(np.sign(side))
        return 1.0 if self.nearest_proximity.theta_det < 0 else -1.0

    @lazy
    def path(self):
        """(δ, α, χ) of eq (9)."""
        prox = self.proximity
        if not math.isfinite(prox.d_coll):
            return 0.0, 0.0, 0.0
        return path_errors(prox, self.ctx.d[1], self.side)

    # -- task functions ---------------------------------------------------------------
    @lazy
    def J_vs_rows(self):
        """``L(s*)^+ L(s) J_r`` (eq 13; :func:`vnav.tasks.J_vs`, here in scalar arithmetic) as rows of floats."""
        return kernels.J_vs(self.ctx.L_star_pinv_pairs, *self.image_values, self.J_r_rows)  # eq (1), (2)

    @lazy
    def J_vs(self):
        return np.array(self.J_vs_rows)

    @lazy
    def e_vs_values(self):
        X, Y, _ = self.image_values
        return kernels.e_vs(self.ctx.L_star_pinv_rows, X, Y, self.ctx.s_star_values)   # eq (3)

    @lazy
    def e_vs(self):
        return np.array(self.e_vs_values)

    @lazy
    def e_occ(self):
        o = self.occlusion
        return kernels.e_occ(o.d_occ, o.d_bord, self.ctx.D[2])                      # eq (6)

    @lazy
    def J_occ(self):
        o = self.occlusion
        return kernels.J_occ(o.d_occ, self.ctx.D[2], o.eps_occ, o.eps_bord, self.dYs_dq, self.dYocc_dq)  # eq (7)

    @lazy
    def g_s(self):
        return kernels.g_s(*self.image_values, self.ctx.s_star_values, self.J_r_rows)

    @lazy
    def e_oa(self):
        return self._redundant(self.J_occ, self.e_occ, "beta_oa", self.g_s, self.ctx.gains["damping_oa"])  # eq (5)

    @lazy
    def e_coll(self):
        delta, alpha, _ = self.path
        return self.l_offset, delta + self.ctx.gains["k_coll"] * alpha   # eq (10), as vnav.tasks.e_coll

    @lazy
    def J_coll(self):
        _, alpha, chi = self.path
        k = self.ctx.gains["k_coll"]
        return (1.0, 0.0, 0.0), (math.sin(alpha) - k * chi * math.cos(alpha), k, 0.0)   # eq (12), as vnav.tasks.J_coll

    @lazy
    def g_occ(self):
        o = self.occlusion
        return kernels.g_occ(o.d_occ, o.eps_occ, self.dYs_dq, self.dYocc_dq, self.ctx.D[2])

    @lazy
    def e_ca(self):
        return self._redundant(self.J_coll, self.e_coll, "beta_ca", self.g_occ)   # eq (11)

    def _redundant(self, J, e1, beta: str, g, damping: float = 0.0) -> np.ndarray:
        """Eq (4) with the gain ``beta``: in scalar arithmetic where :func:`vnav.kernels.redundant_task` takes
        it, else by :func:`vnav.tasks.redundant_task` (near rank loss, or a damped inverse)."""
        found = None if damping > 0.0 else kernels.redundant_task(J, e1, self.ctx.gains[beta], g)
        if found is None:
            found = tasks.redundant_task(np.array(J), np.array(e1), self.ctx.gains[beta], np.array(g), damping)
        return np.array(found)

    # -- controllers of section 3.1.1 ---------------------------------------------------
    @lazy
    def qdot_vs(self):
        """``q̇_vs = (L(s*)^+ L(s) J_r)^-1 (-γ_vs) e_vs`` (eq 13)."""
        gain = -self.ctx.gains["lambda_vs"]   # LAPACK's elimination, in floats (hybrid.expressions.solve)
        return np.array(solve3(self.J_vs_rows, [gain * e for e in self.e_vs_values]))
