"""The cart with a pan platform (section 2.1): kinematics, eq (1), camera pose.

Frames.  The robot reference point M is at ``(x, y)`` with heading ``theta``;
the pan axis P is ``Dx`` ahead of M; the pan angle ``pan`` (the paper's ϑ)
is measured from the robot's x axis.  The camera centre C has coordinates
``(Cx, Cy)`` in the pan frame.  The camera frame has z_C along the optical
axis (horizontal, heading ``theta + pan``), y_C horizontal to the left and
x_C pointing down, which is the orientation for which eq (1) holds (derived
in ``docs/theory.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Geometry:
    """Mechanical constants of the platform (metres).

    Defaults: ``Dx = 0.103`` is the pan-axis offset of ViSP's Pioneer with a
    pan head; the camera sits ``Cx = 0.05`` ahead of the pan axis, centred
    (``Cy = 0``), 0.4 m above the floor; the body radius 0.25 m is that of a
    Pioneer 3-DX.
    """

    Dx: float = 0.103
    Cx: float = 0.05
    Cy: float = 0.0
    camera_height: float = 0.4
    body_radius: float = 0.25


def jacobian(pan: float, Dx: float, Cx: float, Cy: float) -> np.ndarray:
    """The reduced robot Jacobian ``J_r`` of eq (1).

    Maps ``q̇ = (v, ω, ϖ)`` to the reduced camera screw
    ``T_r = (V_y, V_z, Ω_x)`` expressed in the camera frame.

    Examples
    --------
    >>> float(np.linalg.det(jacobian(0.3, 0.103, 0.05, 0.0)))  # det J_r = Dx
    0.103
    """
    s, c = np.sin(pan), np.cos(pan)
    return np.array([
        [-s, Dx * c + Cx, Cx],   # eq (1)
        [c, Dx * s - Cy, -Cy],
        [0.0, -1.0, -1.0],
    ])


def kinematics(state: np.ndarray, qdot: np.ndarray) -> np.ndarray:
    """Time derivative of ``(x, y, theta, pan)`` under ``q̇ = (v, ω, ϖ)``."""
    v, w, varpi = qdot
    theta = state[2]
    return np.array([v * np.cos(theta), v * np.sin(theta), w, varpi])


def camera_pose(state, geometry: Geometry) -> tuple[np.ndarray, float]:
    """World position of the camera centre C and its heading ``theta + pan``."""
    x, y, theta, pan = state[:4]
    phi = theta + pan
    cos_phi, sin_phi = np.cos(phi), np.sin(phi)
    px, py = x + geometry.Dx * np.cos(theta), y + geometry.Dx * np.sin(theta)
    cx = px + geometry.Cx * cos_phi - geometry.Cy * sin_phi
    cy = py + geometry.Cx * sin_phi + geometry.Cy * cos_phi
    return np.array([cx, cy]), float(phi)


def camera_screw(state, qdot, geometry: Geometry) -> np.ndarray:
    """``(V_y, V_z, Ω_x)`` of the camera computed from the pose derivative.

    Independent of eq (1): differentiates :func:`camera_pose` along the
    kinematics and projects on the camera axes (used to test ``J_r``).
    """
    h = 1e-6
    rate = kinematics(np.asarray(state, float), np.asarray(qdot, float))
    (p1, phi1), (p0, phi0) = (camera_pose(np.asarray(state) + h * rate, geometry),
                              camera_pose(np.asarray(state) - h * rate, geometry))
    velocity = (p1 - p0) / (2 * h)
    heading_rate = (phi1 - phi0) / (2 * h)
    _, phi = camera_pose(state, geometry)
    z_axis = np.array([np.cos(phi), np.sin(phi)])
    y_axis = np.array([-np.sin(phi), np.cos(phi)])
    return np.array([velocity @ y_axis, velocity @ z_axis, -heading_rate])
