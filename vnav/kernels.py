"""The per-point geometry of visual servoing in scalar arithmetic: eq (1), (2), (3) and ``J_vs``.

The solver evaluates these at every point it visits (about six per step, thousands per mission), on
arrays of three to eight numbers, where each numpy call costs more than the arithmetic it does.  Here
they are written with Python floats over tuples; :mod:`vnav.robot`, :mod:`vnav.camera` and
:mod:`vnav.tasks` keep the array forms, which the tests use as the reference these must agree with
(``tests/test_kernels.py``).
"""

from __future__ import annotations

import math
from operator import mul

from . import tasks


def camera_pose(x: float, y: float, theta: float, pan: float, Dx: float, Cx: float, Cy: float):
    """``(c_x, c_y, φ)``: the camera centre in the world and its heading ``φ = θ + ϑ``
    (:func:`vnav.robot.camera_pose`)."""
    phi = theta + pan
    cos_phi, sin_phi = math.cos(phi), math.sin(phi)
    px, py = x + Dx * math.cos(theta), y + Dx * math.sin(theta)
    return px + Cx * cos_phi - Cy * sin_phi, py + Cx * sin_phi + Cy * cos_phi, phi


def jacobian(pan: float, Dx: float, Cx: float, Cy: float) -> tuple:
    """The rows of ``J_r`` (eq 1), as :func:`vnav.robot.jacobian`."""
    s, c = math.sin(pan), math.cos(pan)
    return ((-s, Dx * c + Cx, Cx),    # eq (1)
            (c, Dx * s - Cy, -Cy),
            (0.0, -1.0, -1.0))


def project(points, cx: float, cy: float, phi: float, camera_height: float):
    """Normalized ``X``, ``Y`` and depths ``z`` of world points ``((x, y, height), ...)`` seen from a camera
    at ``(cx, cy)`` heading ``phi`` (:func:`vnav.camera.project`: a depth within 1e-9 of 0 divides as 1e-9)."""
    c, s = math.cos(phi), math.sin(phi)
    X, Y, Z = [], [], []
    for wx, wy, wz in points:
        dx, dy = wx - cx, wy - cy
        z = dx * c + dy * s
        safe = z if abs(z) > 1e-9 else 1e-9
        X.append((camera_height - wz) / safe)
        Y.append((dy * c - dx * s) / safe)
        Z.append(z)
    return X, Y, Z


def pairs(L_star_pinv_rows) -> tuple:
    """The rows of ``L(s*)^+`` as pairs ``(m_X, m_Y)``, one per point: the form :func:`J_vs` reads."""
    return tuple(tuple(zip(row[0::2], row[1::2])) for row in L_star_pinv_rows)


def _times_J_r(a: float, b: float, c: float, J_r) -> tuple:
    """The row ``(a, b, c) J_r``; ``J_r``: the rows of :func:`jacobian`."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = J_r
    return a * r00 + b * r10 + c * r20, a * r01 + b * r11 + c * r21, a * r02 + b * r12 + c * r22


def J_vs(L_star_pinv_pairs, X, Y, Z, J_r) -> list:
    """``L(s*)^+ L(s) J_r`` (the matrix of eq 13), associated as ``(L(s*)^+ L(s)) J_r``, with the rows of
    ``L(s, z)`` for each point ``(0, X/z, XY)`` and ``(-1/z, Y/z, 1 + Y²)`` (eq 2, 8) never built.
    ``L_star_pinv_pairs``: :func:`pairs` of the rows of ``L(s*)^+``."""
    columns = [(-1.0 / zi, Xi / zi, Yi / zi, Xi * Yi, 1.0 + Yi * Yi) for Xi, Yi, zi in zip(X, Y, Z)]   # eq (2)
    out = []
    for row in L_star_pinv_pairs:
        l0 = l1 = l2 = 0.0     # the row of L(s*)^+ L(s)
        for (mx, my), (inv, xz, yz, xy, yy) in zip(row, columns):
            l0 += my * inv
            l1 += mx * xz + my * yz
            l2 += mx * xy + my * yy
        out.append(_times_J_r(l0, l1, l2, J_r))
    return out


def e_vs(L_star_pinv_rows, X, Y, s_star) -> tuple:
    """``L(s*)^+ (s - s*)`` (eq 3) with ``s = (X_1, Y_1, ..., X_n, Y_n)``."""
    diff = []
    for k, (Xi, Yi) in enumerate(zip(X, Y)):
        diff.append(Xi - s_star[2 * k])
        diff.append(Yi - s_star[2 * k + 1])
    return tuple(sum(map(mul, row, diff)) for row in L_star_pinv_rows)


def feature_error(X, Y, s_star) -> float:
    """The largest distance between an image point and its desired position (normalized)."""
    return max(math.hypot(Xi - s_star[2 * k], Yi - s_star[2 * k + 1]) for k, (Xi, Yi) in enumerate(zip(X, Y)))


# -- occlusion and collision avoidance (eq 4-12), as vnav.tasks computes them over arrays ------------------
def image_row(Y: float, z: float, J_r) -> tuple:
    """``∂Y/∂q = (-1/z, Y/z, 1 + Y²) J_r`` (eq 8), zero for a fixed image side (z = inf)
    (:func:`vnav.tasks.image_row_jacobian`); ``J_r``: the rows of :func:`jacobian`."""
    if math.isinf(z):
        return 0.0, 0.0, 0.0
    return _times_J_r(-1.0 / z, Y / z, 1.0 + Y * Y, J_r)


def J_occ(d_occ: float, D_plus: float, eps_occ: float, eps_bord: float, dYs, dYocc) -> tuple:
    """The two rows of ``J_occ`` (eq 7, :func:`vnav.tasks.J_occ`)."""
    if d_occ >= D_plus:
        first = (0.0, 0.0, 0.0)
    else:
        d = max(d_occ, tasks.D_OCC_FLOOR * D_plus)
        tan = math.tan(0.5 * math.pi - 0.5 * math.pi * d / D_plus)
        scale = -(1.0 / D_plus) * (0.5 * math.pi) * eps_occ * (1.0 + tan * tan)
        first = _scaled_difference(scale, dYs, dYocc)
    o0, o1, o2 = dYocc
    return first, (eps_bord * o0, eps_bord * o1, eps_bord * o2)


def e_occ(d_occ: float, d_bord: float, D_plus: float) -> tuple:
    """``(tan(π/2 - π/2 d_occ/D+), d_bord)`` (eq 6, :func:`vnav.tasks.e_occ`): 0 first for ``d_occ >= D+``."""
    if d_occ >= D_plus:
        return 0.0, d_bord
    d = max(d_occ, tasks.D_OCC_FLOOR * D_plus)
    return math.tan(0.5 * math.pi - 0.5 * math.pi * d / D_plus), d_bord


def g_s(X, Y, Z, s_star, J_r) -> tuple:
    """``((s - s*)^T L(s) J_r)^T`` (section 2.4.2, :func:`vnav.tasks.g_s`), the rows of ``L`` of eq (2)
    ``(0, X/z, XY)`` and ``(-1/z, Y/z, 1 + Y²)`` never built."""
    a = b = c = 0.0   # (s - s*)^T L
    for k, (Xi, Yi, zi) in enumerate(zip(X, Y, Z)):
        dX, dY = Xi - s_star[2 * k], Yi - s_star[2 * k + 1]
        a += dY * (-1.0 / zi)
        b += dX * (Xi / zi) + dY * (Yi / zi)
        c += dX * (Xi * Yi) + dY * (1.0 + Yi * Yi)
    return _times_J_r(a, b, c, J_r)


def g_occ(d_occ: float, eps_occ: float, dYs, dYocc, D_plus: float) -> tuple:
    """``-ε_occ / d_occ² (∂Y_s/∂q - ∂Y_occ/∂q)`` with d floored (:func:`vnav.tasks.g_occ`)."""
    d = max(d_occ, tasks.G_OCC_FLOOR * D_plus)
    return _scaled_difference(-eps_occ / (d * d), dYs, dYocc)


def _scaled_difference(scale: float, a, b) -> tuple:
    """``scale (a - b)`` for two rows of three."""
    a0, a1, a2 = a
    b0, b1, b2 = b
    return scale * (a0 - b0), scale * (a1 - b1), scale * (a2 - b2)


def redundant_task(J, e1, beta: float, g):
    """``J^+ e1 + β (I - J^+ J) g`` (eq 4) for a task Jacobian of two rows of three, with ``J^+ = J^T (J J^T)^-1``
    where :func:`vnav.tasks.pinv` takes that closed form; None elsewhere (rank loss nears: the caller takes the
    array form, :func:`vnav.tasks.redundant_task`)."""
    (w0, w1, w2), (v0, v1, v2) = J
    a, b, d = w0 * w0 + w1 * w1 + w2 * w2, w0 * v0 + w1 * v1 + w2 * v2, v0 * v0 + v1 * v1 + v2 * v2
    det, trace = a * d - b * b, a + d
    if det > tasks.PINV_CLOSED_FORM_LIMIT * trace * trace:
        i00, i01, i11 = d / det, -b / det, a / det   # (J J^T)^-1, symmetric
        # J^+ = J^T (J J^T)^-1: its column k is w * i0k + v * i1k
        p0 = (w0 * i00 + v0 * i01, w1 * i00 + v1 * i01, w2 * i00 + v2 * i01)
        p1 = (w0 * i01 + v0 * i11, w1 * i01 + v1 * i11, w2 * i01 + v2 * i11)
    else:
        zero_w, zero_v = not (w0 or w1 or w2), not (v0 or v1 or v2)
        if not (zero_w or zero_v):
            return None
        # a row of zeros (eq 7's first row past D+, an image side's second row): J^+ of rows (r, 0) is (r^T/|r|², 0)
        p0 = (0.0, 0.0, 0.0) if zero_w else (w0 / a, w1 / a, w2 / a)
        p1 = (0.0, 0.0, 0.0) if zero_v else (v0 / d, v1 / d, v2 / d)
    g0, g1, g2 = g
    jg0, jg1 = w0 * g0 + w1 * g1 + w2 * g2, v0 * g0 + v1 * g1 + v2 * g2   # J g
    e0, e1_ = e1
    (a0, a1, a2), (b0, b1, b2) = p0, p1   # the columns of J^+; then J^+ e1 + β (I - J^+ J) g, row by row
    return (a0 * e0 + b0 * e1_ + beta * (g0 - (a0 * jg0 + b0 * jg1)),
            a1 * e0 + b1 * e1_ + beta * (g1 - (a1 * jg0 + b1 * jg1)),
            a2 * e0 + b2 * e1_ + beta * (g2 - (a2 * jg0 + b2 * jg1)))

