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


def J_vs(L_star_pinv_pairs, X, Y, Z, J_r) -> list:
    """``L(s*)^+ L(s) J_r`` (the matrix of eq 13), associated as ``(L(s*)^+ L(s)) J_r``, with the rows of
    ``L(s, z)`` for each point ``(0, X/z, XY)`` and ``(-1/z, Y/z, 1 + Y²)`` (eq 2, 8) never built.
    ``L_star_pinv_pairs``: :func:`pairs` of the rows of ``L(s*)^+``."""
    (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = J_r
    columns = [(-1.0 / zi, Xi / zi, Yi / zi, Xi * Yi, 1.0 + Yi * Yi) for Xi, Yi, zi in zip(X, Y, Z)]   # eq (2)
    out = []
    for row in L_star_pinv_pairs:
        l0 = l1 = l2 = 0.0     # the row of L(s*)^+ L(s)
        for (mx, my), (inv, xz, yz, xy, yy) in zip(row, columns):
            l0 += my * inv
            l1 += mx * xz + my * yz
            l2 += mx * xy + my * yy
        out.append((l0 * a0 + l1 * b0 + l2 * c0, l0 * a1 + l1 * b1 + l2 * c1, l0 * a2 + l1 * b2 + l2 * c2))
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
