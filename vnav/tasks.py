"""Task functions and their Jacobians (sections 2.3-2.5), as pure functions.

Every function takes arrays and returns arrays; the equation it implements
is named next to it.  ``q̇ = (v, ω, ϖ)`` throughout.
"""

from __future__ import annotations

import math

import numpy as np

#: d_occ is floored at this fraction of D+ in eq (6)-(7): tan(pi/2 (1 - 1e-3)) ~ 637,
#: a finite value, while J_occ^+ e_occ stays bounded (it behaves as sin*cos).
D_OCC_FLOOR = 1e-3
#: in g_occ = -ε/d_occ² ∂d_occ/∂q the floor is 0.1 D+ (15 px for D+ = 150 px): the
#: gradient of 1/d_occ grows as 1/d², and below that it would spin the pan at
#: hundreds of rad/s in the last pixels before an occlusion
G_OCC_FLOOR = 0.1


#: a task Jacobian of two rows is inverted as ``W^T (W W^T)^-1`` while ``det(W W^T) / tr(W W^T)²``, about
#: 1/cond(W)², is above this (the error then stays below ~1e-12 relative); with a row of zeros (eq 7's
#: first row past D+, an image side's second row) as the other row's pseudo-inverse; nearer rank loss
#: otherwise by the SVD
PINV_CLOSED_FORM_LIMIT = 1e-4


def pinv(matrix: np.ndarray, damping: float = 0.0) -> np.ndarray:
    """Moore-Penrose pseudo-inverse (``W+ = W^T (W W^T)^-1`` for full row rank), or with
    ``damping`` ρ > 0 the damped least-squares inverse ``W^T (W W^T + ρ² I)^-1``, which stays
    bounded (by 1/(2ρ)) where ``W`` loses rank.

    The task Jacobians of eq (7) and (12) have two rows: far from rank loss their ``W W^T`` is
    inverted in closed form (an SVD costs ten times as much, at every point the solver evaluates)."""
    if damping > 0.0:
        rows = matrix.shape[0]
        return matrix.T @ np.linalg.inv(matrix @ matrix.T + damping * damping * np.eye(rows))
    if matrix.shape[0] == 2 and matrix.shape[1] >= 2:
        (a, b), (c, d) = (matrix @ matrix.T).tolist()
        det, trace = a * d - b * c, a + d
        if det > PINV_CLOSED_FORM_LIMIT * trace * trace:
            return matrix.T @ np.array([[d / det, -b / det], [-c / det, a / det]])
        zero = [not row.any() for row in matrix]
        if any(zero) and all(z or norm > 0.0 for z, norm in zip(zero, (a, d))):
            out = np.zeros((matrix.shape[1], 2))   # W+ of rows (0, r) is (0, r^T / |r|²)
            for k, norm in ((0, a), (1, d)):
                if not zero[k]:
                    out[:, k] = matrix[k] / norm
            return out
    return np.linalg.pinv(matrix)


def image_row_jacobian(Y: float, z: float, J_r: np.ndarray) -> np.ndarray:
    """``∂Y/∂q = (-1/z, Y/z, 1 + Y²) J_r`` (eq 8); zero for a fixed image side (z = inf)."""
    if math.isinf(z):
        return np.zeros(3)
    return np.array([-1.0 / z, Y / z, 1.0 + Y * Y]) @ J_r


# -- visual servoing -----------------------------------------------------------
def e_vs(s: np.ndarray, s_star: np.ndarray, L_star_pinv: np.ndarray) -> np.ndarray:
    """``e_vs = L(s*)^+ (s - s*)`` (eq 3)."""
    return L_star_pinv @ (s - s_star)


def J_vs(L_star_pinv: np.ndarray, L: np.ndarray, J_r: np.ndarray) -> np.ndarray:
    """``∂e_vs/∂q = L(s*)^+ L(s) J_r`` (the matrix inverted in eq 13)."""
    return L_star_pinv @ L @ J_r


def g_s(s: np.ndarray, s_star: np.ndarray, L: np.ndarray, J_r: np.ndarray) -> np.ndarray:
    """Gradient of ``h_s = ½ |s - s*|²``: ``((s - s*)^T L(s) J_r)^T`` (section 2.4.2)."""
    return ((s - s_star) @ L @ J_r).T


# -- occlusion avoidance ---------------------------------------------------------
def _d_occ_used(d_occ: float, D_plus: float) -> float:
    return max(d_occ, D_OCC_FLOOR * D_plus)


def e_occ(d_occ: float, d_bord: float, D_plus: float) -> np.ndarray:
    """``e_occ = (tan(π/2 - π/2 d_occ/D+), d_bord)`` (eq 6).

    Eq (6) prints a product, but its Jacobian (eq 7) has two rows, one per
    factor: the task is the 2-vector.  The first component is 0 for
    ``d_occ >= D+``; ``d_occ`` is floored at ``D_OCC_FLOOR * D+``.
    """
    if d_occ >= D_plus:
        return np.array([0.0, d_bord])
    d = _d_occ_used(d_occ, D_plus)
    return np.array([math.tan(0.5 * math.pi - 0.5 * math.pi * d / D_plus), d_bord])


def J_occ(d_occ: float, D_plus: float, eps_occ: float, eps_bord: float, dYs_dq: np.ndarray,
          dYocc_dq: np.ndarray) -> np.ndarray:
    """``J_occ = ∂e_occ/∂q`` (eq 7)."""
    if d_occ >= D_plus:
        row1 = np.zeros(3)
    else:
        d = _d_occ_used(d_occ, D_plus)
        tan = math.tan(0.5 * math.pi - 0.5 * math.pi * d / D_plus)
        row1 = -(1.0 / D_plus) * (0.5 * math.pi) * eps_occ * (1.0 + tan * tan) * (dYs_dq - dYocc_dq)
    return np.vstack([row1, eps_bord * dYocc_dq])


def redundant_task(J: np.ndarray, e1: np.ndarray, beta: float, g: np.ndarray, damping: float = 0.0) -> np.ndarray:
    """``e = J^+ e1 + β (I - J^+ J) g`` (eq 4), the form of eq (5) and (11); ``damping`` > 0 uses the
    damped inverse of :func:`pinv` for ``J^+``."""
    Jp = pinv(J, damping)
    return Jp @ e1 + beta * (_identity(J.shape[1]) - Jp @ J) @ g


_IDENTITIES: dict = {}


def _identity(n: int) -> np.ndarray:
    """``np.eye(n)``, made once (read only)."""
    eye = _IDENTITIES.get(n)
    if eye is None:
        eye = _IDENTITIES[n] = np.eye(n)
        eye.setflags(write=False)
    return eye


def e_oa(J_occ_: np.ndarray, e_occ_: np.ndarray, beta_oa: float, g_s_: np.ndarray,
         damping: float = 0.0) -> np.ndarray:
    """``e_oa = J_occ^+ e_occ + β_oa (I - J_occ^+ J_occ) g_s`` (eq 5); ``damping`` ρ > 0 replaces
    ``J_occ^+`` by its damped least-squares inverse (not in the paper; 0 by default)."""
    return redundant_task(J_occ_, e_occ_, beta_oa, g_s_, damping)


# -- collision avoidance -----------------------------------------------------------
def delta_alpha_rates(v: float, w: float, alpha: float, chi: float) -> tuple[float, float]:
    """``δ̇ = v sin α``, ``α̇ = ω - v χ cos α`` (eq 9)."""
    return v * math.sin(alpha), w - v * chi * math.cos(alpha)


def e_coll(l_offset: float, delta: float, alpha: float, k: float) -> np.ndarray:
    """``e_coll = (l - v_r t, δ + k α)`` (eq 10); ``l_offset`` is ``l - v_r t`` as kept by the model."""
    return np.array([l_offset, delta + k * alpha])


def J_coll(alpha: float, chi: float, k: float) -> np.ndarray:
    """``J_coll = ∂e_coll/∂q`` (eq 12)."""
    return np.array([[1.0, 0.0, 0.0],
                     [math.sin(alpha) - k * chi * math.cos(alpha), k, 0.0]])


def g_occ(d_occ: float, eps_occ: float, dYs_dq: np.ndarray, dYocc_dq: np.ndarray, D_plus: float) -> np.ndarray:
    """Gradient of ``h_occ = 1/d_occ``: ``-ε_occ / d_occ² (∂Y_s/∂q - ∂Y_occ/∂q)^T`` (section 2.5.2)."""
    d = max(d_occ, G_OCC_FLOOR * D_plus)
    return -eps_occ / (d * d) * (dYs_dq - dYocc_dq)


def e_ca(J_coll_: np.ndarray, e_coll_: np.ndarray, beta_ca: float, g_occ_: np.ndarray) -> np.ndarray:
    """``e_ca = J_coll^+ e_coll + β_ca (I - J_coll^+ J_coll) g_occ`` (eq 11)."""
    return redundant_task(J_coll_, e_coll_, beta_ca, g_occ_)
