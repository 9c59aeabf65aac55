"""The robot's geometry at many states at once: the array form of :class:`vnav.system.Snapshot`'s sensing.

A snapshot computes each quantity of the paper at one state, in Python floats, which is what the solver's
flow needs.  Two passes read the sensing at many states of one segment, where the discrete choices are the
same: the checks of the guards inside a solver step (about ten points a step, :func:`vnav.model`'s guard
functions through their array forms) and the metrics' 10 ms grid (:mod:`vnav.study.grid`).  A :class:`Batch`
computes what they read — the occlusion candidates and the danger avoided (2.4.1, Remark 1), the distances
to the obstacles (2.5.1, exact or by the sonar ring), the path errors of eq (9), the feature error — as
numpy arrays over the states, with the snapshot's formulas and choices (``tests/test_batch.py`` checks them
against it state by state).
"""

from __future__ import annotations

import math

import numpy as np

from .sensors import NO_OBSTACLE_M, NONE, SONAR_AXES, SONAR_COUNT, wrap
from .system import ControlLaws, lazy
from .tasks import PINV_CLOSED_FORM_LIMIT

def occ_tracked(discrete) -> int | None:
    """The danger occlusion avoidance follows (Remark 1: an obstacle index, -1/-2 an image side), or None before
    one is chosen (``occ_chosen`` false) and in a model without ``occ_track``."""
    if "occ_track" not in discrete or not discrete.get("occ_chosen", True):
        return None
    return int(discrete["occ_track"])


def metres(d):
    """Distances with inf (nothing sensed) as :data:`NO_OBSTACLE_M` (:func:`vnav.sensors.metres` of each)."""
    return np.where(np.isfinite(d), d, NO_OBSTACLE_M)


class Proximities:
    """Collision data over the states (:class:`vnav.sensors.Proximity` as arrays): ``d_coll`` (inf: nothing
    sensed), ``theta_det``, ``radius``, ``index`` (the obstacle, NONE if none) and ``sensor`` (the sonar, NONE with exact geometry)."""

    __slots__ = ("d_coll", "theta_det", "radius", "index", "sensor")

    def __init__(self, d_coll, theta_det, radius, index, sensor):
        self.d_coll, self.theta_det, self.radius, self.index, self.sensor = d_coll, theta_det, radius, index, sensor


class Batch(ControlLaws):
    """The states ``states`` (one row each: x, y, θ, ϑ) of one segment with discrete values ``discrete``."""

    def __init__(self, ctx, states, discrete, t=None, l=None):
        self.ctx, self.discrete = ctx, discrete
        self.states = np.asarray(states, dtype=float)[:, :4]
        self.n = len(self.states)
        #: ``t`` and the abscissa ``l``, which e_coll reads (eq 10); only the controllers need them
        self.t, self.l = t, l
        self.tracked = occ_tracked(discrete)
        coll = int(discrete.get("coll_track", NONE))
        self.coll_tracked = coll if coll != NONE else None
        # the sonar's choices may be one per state (the metrics' grid takes the segments between the ring's
        # firings together, vnav.study.grid): the sensor tracked (NONE: the nearest) and the firing in effect
        sensor = np.asarray(discrete.get("sonar_n", NONE)).astype(int)
        if sensor.ndim == 0:
            self.sonar_n = int(sensor) if sensor != NONE else None
        else:
            self.sonar_n = sensor.reshape(-1) if (sensor != NONE).any() else None
        self.sonar_k = np.asarray(discrete.get("sonar_k", 0)).astype(int)
        if self.sonar_k.ndim:
            self.sonar_k = self.sonar_k.reshape(-1)

    # -- camera and image --------------------------------------------------------------
    @lazy
    def pose(self):
        """``(c_x, c_y, φ)`` (:func:`vnav.kernels.camera_pose`)."""
        g = self.ctx.geometry
        x, y, theta, pan = (self.states[:, i] for i in range(4))
        phi = theta + pan
        cos_phi, sin_phi = np.cos(phi), np.sin(phi)
        px, py = x + g.Dx * np.cos(theta), y + g.Dx * np.sin(theta)
        return px + g.Cx * cos_phi - g.Cy * sin_phi, py + g.Cx * sin_phi + g.Cy * cos_phi, phi

    @lazy
    def image(self):
        """``X``, ``Y``, ``z`` of the landmark points, a column each (:func:`vnav.kernels.project`)."""
        cx, cy, phi = self.pose
        points = np.asarray(self.ctx.landmark_points, dtype=float)
        c, s = np.cos(phi)[:, None], np.sin(phi)[:, None]
        dx, dy = points[:, 0] - cx[:, None], points[:, 1] - cy[:, None]
        z = dx * c + dy * s
        safe = np.where(np.abs(z) > 1e-9, z, 1e-9)
        return (self.ctx.geometry.camera_height - points[:, 2]) / safe, (dy * c - dx * s) / safe, z

    @lazy
    def feature_error_px(self):
        """The largest distance of a landmark point from its goal (px)."""
        X, Y, _ = self.image
        s_star = np.asarray(self.ctx.s_star, dtype=float)
        return np.hypot(X - s_star[0::2], Y - s_star[1::2]).max(axis=1) * self.ctx.camera.focal_px

    # -- occlusion (2.4.1, Remark 1) ---------------------------------------------------------
    @lazy
    def candidates(self):
        """``(sources, d_occ, d_bord, present, hides)`` of :func:`vnav.sensors.occlusion_candidates` in its order
        (the right side -1, the left side -2, then the tall obstacles): a row per candidate, a column per
        state; ``present`` where the candidate exists, ``hides`` where an obstacle overlaps the landmark."""
        ctx = self.ctx
        cx, cy, phi = self.pose
        _, Y, z = self.image
        y_max, n = ctx.camera.y_max, self.n
        ys_min, ys_max = Y.min(axis=1), Y.max(axis=1)
        landmark_range = np.hypot(z, Y * z).min(axis=1)
        cos_phi, sin_phi = np.cos(phi), np.sin(phi)
        limit = 0.5 * math.pi - 1e-6
        rows = np.arange(n)
        z_min, z_max = z[rows, Y.argmin(axis=1)], z[rows, Y.argmax(axis=1)]
        sources, d_occ, d_bord = [-1, -2], [ys_min + y_max, y_max - ys_max], [np.zeros(n), np.zeros(n)]
        present, hides = [np.ones(n, bool), np.ones(n, bool)], np.zeros(n, bool)
        # (Y_s, z_s, Y_occ, z_occ, eps_occ, eps_bord) of each candidate, for eq (7)-(8)
        terms = [(ys_min, z_min, np.full(n, -y_max), np.full(n, np.inf), np.ones(n), np.zeros(n)),
                 (ys_max, z_max, np.full(n, y_max), np.full(n, np.inf), -np.ones(n), np.zeros(n))]
        for index, (ox, oy, radius, height) in enumerate(ctx.obstacles):
            if height < ctx.occluder_height:
                continue
            dx, dy = ox - cx, oy - cy
            z_c, y_c = dx * cos_phi + dy * sin_phi, -dx * sin_phi + dy * cos_phi
            rho = np.hypot(z_c, y_c)
            outside = rho > radius * (1 + 1e-9)
            with np.errstate(invalid="ignore", divide="ignore"):
                beta, half = np.arctan2(y_c, z_c), np.arcsin(np.where(outside, radius / rho, 0.0))
            lo, hi = beta - half, beta + half
            valid = outside & ~((hi <= -limit) | (lo >= limit))
            lo, hi = np.maximum(lo, -limit), np.minimum(hi, limit)
            y_lo, y_hi = np.tan(lo), np.tan(hi)
            tangent = np.sqrt(np.maximum(rho * rho - radius * radius, 0.0))
            valid &= (rho - radius < landmark_range) & (y_hi > -y_max) & (y_lo < y_max)
            right, left = y_hi <= ys_min, y_lo >= ys_max
            lower = 0.5 * (y_lo + y_hi) < 0.5 * (ys_min + ys_max)   # of an overlap: leaves by the right side
            sources.append(index)
            d_occ.append(np.where(right, ys_min - y_hi, np.where(left, y_lo - ys_max, 0.0)))
            d_bord.append(np.where(right | (~left & lower), y_hi + y_max, y_max - y_lo))
            present.append(valid)
            hides |= valid & ~right & ~left
            by_right = right | (~left & lower)   # the branches that leave by the right side
            terms.append((np.where(by_right, ys_min, ys_max), np.where(by_right, z_min, z_max),
                          np.where(by_right, y_hi, y_lo),
                          np.where(by_right, tangent * np.cos(hi), tangent * np.cos(lo)),
                          np.where(by_right, 1.0, -1.0), np.where(by_right, 1.0, -1.0)))
        self._terms = np.array(terms)   # candidate x quantity x state
        return sources, np.array(d_occ), np.array(d_bord), np.array(present), hides

    def _pick(self, rows):
        """``(d_occ, d_bord, source)`` of candidate row ``rows[i]`` at each state ``i``."""
        sources, d_occ, d_bord, _, _ = self.candidates
        columns = np.arange(self.n)
        return d_occ[rows, columns], d_bord[rows, columns], np.asarray(sources)[rows]

    def _nearest_row(self, allowed):
        _, d_occ, _, _, _ = self.candidates
        return np.where(allowed, d_occ, np.inf).argmin(axis=0)   # the first of equal ones, as min() of a list

    @lazy
    def occlusion_rows(self):
        """The candidate of the danger avoided at each state: the tracked one where it is a candidate, else
        the nearest (:attr:`vnav.system.Snapshot.occlusion`)."""
        sources, _, _, present, _ = self.candidates
        rows = self._nearest_row(present)
        if self.tracked is not None and self.tracked in sources:
            row = sources.index(self.tracked)
            rows = np.where(present[row], row, rows)
        return rows

    @lazy
    def occlusion(self):
        """``(d_occ, d_bord, source)`` of the danger avoided."""
        return self._pick(self.occlusion_rows)

    @lazy
    def nearest_to_track(self):
        """The nearest danger worth tracking: no obstacle within ``eps_bord`` of the image side
        (:attr:`vnav.system.Snapshot.nearest_to_track`)."""
        sources, _, d_bord, present, _ = self.candidates
        side = (np.asarray(sources) < 0)[:, None]
        return self._pick(self._nearest_row(present & (side | (d_bord >= self.ctx.eps_bord))))

    @lazy
    def tracked_lost(self):
        """The tracked danger is no candidate (:attr:`vnav.system.Snapshot.tracked_lost`)."""
        sources, _, _, present, _ = self.candidates
        if self.tracked is None:
            return np.zeros(self.n, bool)
        return ~present[sources.index(self.tracked)] if self.tracked in sources else np.ones(self.n, bool)

    @lazy
    def occluded(self):
        return self.candidates[4]

    # -- proximity (2.5.1) ----------------------------------------------------------------------
    def _exact(self, only: int | None = None) -> Proximities:
        """The nearest obstacle (``only``: that one) from the geometry (:func:`vnav.sensors.proximity_exact`)."""
        x, y, theta = self.states[:, 0], self.states[:, 1], self.states[:, 2]
        n, body = self.n, self.ctx.geometry.body_radius
        chosen = [(i, row) for i, row in enumerate(self.ctx.obstacles) if only is None or i == only]
        if not chosen:
            return Proximities(np.full(n, np.inf), np.zeros(n), np.ones(n), np.full(n, NONE), np.full(n, NONE))
        index = np.array([i for i, _ in chosen])
        ox, oy, radius = (np.array([row[k] for _, row in chosen]) for k in range(3))
        distance = np.hypot(ox - x[:, None], oy - y[:, None]) - radius - body
        k = distance.argmin(axis=1)
        det = wrap(np.arctan2(oy[k] - y, ox[k] - x) - theta)
        return Proximities(distance[np.arange(n), k], det, radius[k] + body, index[k], np.full(n, NONE))

    @lazy
    def _ring(self):
        """The 16 readings and the obstacle behind each (:func:`vnav.sensors.sonar_ring`), a row per state."""
        x, y, theta = self.states[:, 0], self.states[:, 1], self.states[:, 2]
        body = self.ctx.geometry.body_radius
        obs = np.asarray(self.ctx.obstacles, dtype=float).reshape(-1, 4)
        if not len(obs):
            return np.full((self.n, SONAR_COUNT), 3.0), np.full((self.n, SONAR_COUNT), NONE)
        half_cone, max_range = math.radians(12.5), 3.0
        axis = theta[:, None] + SONAR_AXES
        sx, sy = x[:, None] + body * np.cos(axis), y[:, None] + body * np.sin(axis)
        radius = obs[:, 2]
        dx, dy = obs[:, 0] - sx[..., None], obs[:, 1] - sy[..., None]
        rho = np.hypot(dx, dy)
        off = np.abs(wrap(np.arctan2(dy, dx) - axis[..., None]))
        spread = np.arcsin(radius / np.maximum(rho, radius))
        perp = rho * np.sin(off - half_cone)
        edge = rho * np.cos(off - half_cone) - np.sqrt(np.maximum(0.0, radius * radius - perp * perp))
        reading = np.where(off <= half_cone, rho - radius, np.where(off - spread <= half_cone, edge, np.inf))
        reading[rho <= radius] = 0.0
        nearest = reading.argmin(axis=2)
        best = np.take_along_axis(reading, nearest[..., None], axis=2)[..., 0]
        echo = best < max_range
        readings = np.where(echo, best, max_range)
        if self.ctx.noise is not None:
            noise = self.ctx.noise[self.sonar_k % len(self.ctx.noise)]
            readings = np.where(echo, np.maximum(0.0, readings + noise), readings)
        return readings, np.where(echo, nearest, NONE)

    def _sonar(self, sensor) -> Proximities:
        """From the reading of ``sensor`` (None: the smallest echo; :func:`vnav.sensors.sonar_proximity`), or of a
        sensor per state (NONE: the smallest echo there)."""
        readings, which = self._ring
        rows = np.arange(self.n)
        nearest = np.where(which != NONE, readings, np.inf).argmin(axis=1)
        k = nearest if sensor is None else np.where(np.asarray(sensor) == NONE, nearest, sensor) + np.zeros(self.n, int)
        hit = which[rows, k]
        radius = np.asarray(self.ctx.obstacles, dtype=float).reshape(-1, 4)[:, 2] if self.ctx.obstacles else np.ones(1)
        return Proximities(np.where(hit >= 0, readings[rows, k], np.inf),
                           np.where(hit >= 0, wrap(2 * k * math.pi / SONAR_COUNT), 0.0),
                           np.where(hit >= 0, radius[np.maximum(hit, 0)] + self.ctx.geometry.body_radius, 1.0),
                           hit, k)

    @lazy
    def nearest_proximity(self) -> Proximities:
        return self._sonar(None) if self.ctx.sonar else self._exact()

    @lazy
    def proximity(self) -> Proximities:
        """What collision avoidance acts on (:attr:`vnav.system.Snapshot.proximity`)."""
        if self.ctx.sonar:
            return self._sonar(self.sonar_n) if self.sonar_n is not None else self.nearest_proximity
        return self._exact(self.coll_tracked) if self.coll_tracked is not None else self.nearest_proximity

    @lazy
    def true_clearance(self):
        """From the geometry whatever the sensing (m; inf without obstacles)."""
        return self.nearest_proximity.d_coll if not self.ctx.sonar else self._exact().d_coll

    @lazy
    def path(self):
        """``(δ, α)`` of eq (9) (:attr:`vnav.system.Snapshot.path`; 0 where nothing is sensed)."""
        prox, side = self.proximity, self._side
        finite = np.isfinite(prox.d_coll)
        alpha = np.where(finite, wrap(-prox.theta_det - side * 0.5 * math.pi), 0.0)
        delta = np.where(finite, side * (np.where(finite, prox.d_coll, 0.0) - self.ctx.d[1]), 0.0)
        return delta, alpha

    # -- the controllers of section 3.1.1 (eq 1-15) -------------------------------------------------
    @lazy
    def J_r(self):
        """Eq (1), a 3 x 3 matrix per state."""
        g, pan = self.ctx.geometry, self.states[:, 3]
        s, c = np.sin(pan), np.cos(pan)
        zero, one = np.zeros(self.n), np.ones(self.n)
        return np.stack([np.stack([-s, g.Dx * c + g.Cx, np.full(self.n, g.Cx)], -1),
                         np.stack([c, g.Dx * s - g.Cy, np.full(self.n, -g.Cy)], -1),
                         np.stack([zero, -one, -one], -1)], 1)

    @lazy
    def L(self):
        """Eq (2): the rows ``(0, X/z, XY)`` and ``(-1/z, Y/z, 1 + Y²)`` of each point, a 2P x 3 matrix per state."""
        X, Y, z = self.image
        rows_X = np.stack([np.zeros_like(X), X / z, X * Y], -1)
        rows_Y = np.stack([-1.0 / z, Y / z, 1.0 + Y * Y], -1)
        return np.stack([rows_X, rows_Y], 2).reshape(self.n, -1, 3)

    @lazy
    def _s_error(self):
        X, Y, _ = self.image
        return np.stack([X, Y], -1).reshape(self.n, -1) - np.asarray(self.ctx.s_star, dtype=float)

    @lazy
    def J_vs(self):
        """``L(s*)^+ L(s) J_r`` (eq 13)."""
        return (np.asarray(self.ctx.L_star_pinv) @ self.L) @ self.J_r   # associated as the kernels do

    @lazy
    def e_vs(self):
        """Eq (3)."""
        return self._s_error @ np.asarray(self.ctx.L_star_pinv).T

    def _row_jacobian(self, Y, z):
        """``(-1/z, Y/z, 1 + Y²) J_r`` (eq 8), zero for a fixed image side (z = inf)."""
        fixed = np.isinf(z)
        safe = np.where(fixed, 1.0, z)
        row = np.stack([-1.0 / safe, Y / safe, 1.0 + Y * Y], -1)
        return np.where(fixed[:, None], 0.0, np.einsum("nj,njk->nk", row, self.J_r))

    @lazy
    def _occ_terms(self):
        """``(d_occ, d_bord, ε_occ, ε_bord, ∂Y_s/∂q, ∂Y_occ/∂q)`` of the danger avoided."""
        d_occ, d_bord, _ = self.occlusion
        terms = self._terms[self.occlusion_rows, :, np.arange(self.n)]   # state x quantity
        Y_s, z_s, Y_occ, z_occ, eps_occ, eps_bord = terms.T
        return d_occ, d_bord, eps_occ, eps_bord, self._row_jacobian(Y_s, z_s), self._row_jacobian(Y_occ, z_occ)

    @lazy
    def e_oa(self):
        """``J_occ^+ e_occ + β_oa (I - J_occ^+ J_occ) g_s`` (eq 5-7)."""
        from .tasks import D_OCC_FLOOR
        D_plus = self.ctx.D[2]
        d_occ, d_bord, eps_occ, eps_bord, dYs, dYocc = self._occ_terms
        far = d_occ >= D_plus
        tan = np.tan(0.5 * math.pi - 0.5 * math.pi * np.maximum(d_occ, D_OCC_FLOOR * D_plus) / D_plus)
        e_occ = np.stack([np.where(far, 0.0, tan), d_bord], -1)                                   # eq (6)
        row1 = np.where(far[:, None], 0.0, (-(1.0 / D_plus) * 0.5 * math.pi * eps_occ * (1.0 + tan * tan))[:, None]
                        * (dYs - dYocc))
        J_occ = np.stack([row1, eps_bord[:, None] * dYocc], 1)                                    # eq (7)
        g_s = ((self._s_error[:, None, :] @ self.L) @ self.J_r)[:, 0, :]
        return _redundant(J_occ, e_occ, self.ctx.gains["beta_oa"], g_s, self.ctx.gains["damping_oa"])

    @lazy
    def e_ca(self):
        """``J_coll^+ e_coll + β_ca (I - J_coll^+ J_coll) g_occ`` (eq 9-12)."""
        from .tasks import G_OCC_FLOOR
        if self.t is None or self.l is None:
            raise ValueError("e_ca reads t and l (eq 10): make the Batch with them")
        k, prox = self.ctx.gains["k_coll"], self.proximity
        delta, alpha = self.path
        finite = np.isfinite(prox.d_coll)
        side = self._side
        R = -side * (prox.radius + self.ctx.d[1])
        chi = np.where(finite, (1.0 / R) / (1.0 - delta / R), 0.0)                               # eq (9)
        l_offset = self.l - self.ctx.gains["v_r"] * self.t - self.discrete["c_l"]
        e_coll = np.stack([l_offset, delta + k * alpha], -1)                                      # eq (10)
        J_coll = np.stack([np.stack([np.ones(self.n), np.zeros(self.n), np.zeros(self.n)], -1),
                           np.stack([np.sin(alpha) - k * chi * np.cos(alpha), np.full(self.n, k),
                                     np.zeros(self.n)], -1)], 1)                                  # eq (12)
        d_occ, _, eps_occ, _, dYs, dYocc = self._occ_terms
        d = np.maximum(d_occ, G_OCC_FLOOR * self.ctx.D[2])
        g_occ = (-eps_occ / (d * d))[:, None] * (dYs - dYocc)
        return _redundant(J_coll, e_coll, self.ctx.gains["beta_ca"], g_occ)                     # eq (11)

    @lazy
    def _side(self):
        side = self.discrete.get("side", 0.0)
        return (np.full(self.n, float(np.sign(side))) if side
                else np.where(self.nearest_proximity.theta_det < 0, 1.0, -1.0))

    @lazy
    def qdot_vs(self):
        """Eq (13)."""
        return np.linalg.solve(self.J_vs, (-self.ctx.gains["lambda_vs"] * self.e_vs)[..., None])[..., 0]



def _redundant(J, e1, beta, g, damping: float = 0.0):
    """``J^+ e1 + β (I - J^+ J) g`` (eq 4) for a stack of 2 x 3 Jacobians: where :func:`vnav.kernels.redundant_task`
    takes the closed form ``J^+ = J^T (J J^T)^-1`` (or a row of zeros), its arithmetic over arrays, so that each
    state gets the snapshot's value to the bit; elsewhere (rank loss nears) :func:`vnav.tasks.redundant_task`'s SVD;
    for ``damping`` ρ > 0 the damped inverse ``J^T (J J^T + ρ² I)^-1``."""
    if damping > 0.0:
        return _by_inverse(J, e1, beta, g, damping)
    W, V = J[:, 0], J[:, 1]
    (w0, w1, w2), (v0, v1, v2) = W.T, V.T
    a, b, d = w0 * w0 + w1 * w1 + w2 * w2, w0 * v0 + w1 * v1 + w2 * v2, v0 * v0 + v1 * v1 + v2 * v2
    det, trace = a * d - b * b, a + d
    closed = det > PINV_CLOSED_FORM_LIMIT * trace * trace
    with np.errstate(divide="ignore", invalid="ignore"):   # the rows of the other cases, replaced below
        i00, i01, i11 = d / det, -b / det, a / det
        P0, P1 = W * i00[:, None] + V * i01[:, None], W * i01[:, None] + V * i11[:, None]   # the columns of J^+
    svd = ~closed
    if svd.any():   # a row of zeros (r, 0) gives (r^T / |r|², 0), as in the kernel; else the SVD, below
        zero_w, zero_v = ~W.any(axis=1), ~V.any(axis=1)
        rows = svd & (zero_w | zero_v)
        for P, R, norm, zero in ((P0, W, a, zero_w), (P1, V, d, zero_v)):
            P[rows] = np.where(zero[rows, None], 0.0, R[rows] / np.where(zero[rows], 1.0, norm[rows])[:, None])
        svd &= ~rows
    g0, g1, g2 = g.T
    jg0, jg1 = (w0 * g0 + w1 * g1 + w2 * g2)[:, None], (v0 * g0 + v1 * g1 + v2 * g2)[:, None]   # J g
    out = P0 * e1[:, :1] + P1 * e1[:, 1:] + beta * (g - (P0 * jg0 + P1 * jg1))
    if svd.any():
        out[svd] = _by_inverse(J[svd], e1[svd], beta, g[svd])
    return out


def _by_inverse(J, e1, beta, g, damping: float = 0.0):
    """Eq (4) with ``J^+`` by the SVD (``damping`` 0), else the damped inverse."""
    if damping > 0.0:
        JJt = J @ np.swapaxes(J, 1, 2) + damping * damping * np.eye(J.shape[1])
        Jp = np.swapaxes(J, 1, 2) @ np.linalg.inv(JJt)
    else:
        Jp = np.linalg.pinv(J)
    projector = np.eye(J.shape[2]) - Jp @ J
    return np.einsum("nij,nj->ni", Jp, e1) + beta * np.einsum("nij,nj->ni", projector, g)
