"""Pinhole camera in the horizontal plane and the landmark (section 2.2).

Image coordinates are normalized (focal length 1, as in the paper): a point
at ``(x_C, y_C, z_C)`` in the camera frame projects to ``X = x_C / z_C``
(vertical, downward) and ``Y = y_C / z_C`` (horizontal, to the left).  The
camera's focal length in pixels and the image width turn the paper's pixel
envelopes into normalized distances (``docs/theory.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Camera:
    """Intrinsics: focal length and image width in pixels.

    Defaults are a 640-pixel-wide image with a 60° horizontal field of view
    (``f = 320 / tan(30°) ≈ 554 px``), typical of the small cameras on pan
    heads.
    """

    focal_px: float = 554.3
    width_px: float = 640.0

    @property
    def y_max(self) -> float:
        """Normalized ordinate of the left image side (``Y_max``; ``Y_min = -Y_max``)."""
        return 0.5 * self.width_px / self.focal_px

    def to_pixels(self, value):
        return np.asarray(value) * self.focal_px

    def to_normalized(self, pixels):
        return np.asarray(pixels) / self.focal_px


@dataclass(frozen=True)
class Landmark:
    """A square planar target of ``size`` metres, facing direction ``facing``.

    Its 4 corners are at heights ``height ± size/2`` and laterally
    ``± size/2`` along the target plane; ``facing`` is the world angle of
    the target's normal (the direction from which it is seen).
    """

    x: float
    y: float
    height: float = 0.4
    size: float = 0.3
    facing: float = np.pi

    @property
    def normal(self) -> np.ndarray:
        """Unit vector of the floor plane along which the target faces (towards where it is seen from)."""
        return np.array([np.cos(self.facing), np.sin(self.facing)])

    def points(self) -> np.ndarray:
        """World coordinates ``(x, y, z_up)`` of the corners, shape (4, 3)."""
        a = 0.5 * self.size
        lateral = np.array([-np.sin(self.facing), np.cos(self.facing)])
        corners = []
        for dl, dh in ((a, a), (-a, a), (-a, -a), (a, -a)):
            corners.append([self.x + dl * lateral[0], self.y + dl * lateral[1], self.height + dh])
        return np.array(corners)


def to_camera_frame(points: np.ndarray, position, phi: float, camera_height: float) -> np.ndarray:
    """Camera-frame coordinates ``(x_C, y_C, z_C)`` of world points, shape (n, 3): the height below the
    camera, and the horizontal offset turned by ``-phi`` (``y_C`` to the left of the optical axis,
    ``z_C`` along it)."""
    points = np.asarray(points)
    c, s = math.cos(phi), math.sin(phi)
    out = np.empty((len(points), 3))
    out[:, 0] = camera_height - points[:, 2]
    out[:, 1:] = (points[:, :2] - position) @ np.array([[-s, c], [c, s]])
    return out


def project(points: np.ndarray, position, phi: float, camera_height: float):
    """Normalized image coordinates ``X, Y`` and depths ``z`` of world points."""
    c = to_camera_frame(points, position, phi, camera_height)
    z = c[:, 2]
    safe = np.where(np.abs(z) > 1e-9, z, 1e-9)
    return c[:, 0] / safe, c[:, 1] / safe, z


def point_interaction(X: float, Y: float, z: float) -> np.ndarray:
    """Interaction matrix of one image point restricted to ``(V_y, V_z, Ω_x)`` (eq 2, 8).

    Rows: ``Ẋ`` and ``Ẏ``; columns: the reduced camera screw.

    Examples
    --------
    >>> point_interaction(0.0, 0.1, 2.0).round(3).tolist()
    [[0.0, 0.0, 0.0], [-0.5, 0.05, 1.01]]
    """
    return np.array([
        [0.0, X / z, X * Y],
        [-1.0 / z, Y / z, 1.0 + Y * Y],   # eq (8)
    ])


def interaction_matrix(X, Y, z) -> np.ndarray:
    """Stacked interaction matrix ``L_(s,z)`` of all points, shape (2n, 3) (eq 2): the rows of
    :func:`point_interaction` for each point in turn, filled at once.

    Examples
    --------
    >>> X, Y, z = np.array([0.0, 0.2]), np.array([0.1, -0.3]), np.array([2.0, 4.0])
    >>> bool(np.array_equal(interaction_matrix(X, Y, z),
    ...                     np.vstack([point_interaction(*p) for p in zip(X, Y, z)])))
    True
    """
    X, Y, z = (np.asarray(a, dtype=float) for a in (X, Y, z))
    L = np.zeros((2 * len(X), 3))
    L[0::2, 1], L[0::2, 2] = X / z, X * Y
    L[1::2, 0], L[1::2, 1], L[1::2, 2] = -1.0 / z, Y / z, 1.0 + Y * Y   # eq (8)
    return L


def features(X, Y) -> np.ndarray:
    """The feature vector ``s = (X_1, Y_1, ..., X_n, Y_n)``."""
    X, Y = np.asarray(X, dtype=float), np.asarray(Y, dtype=float)
    s = np.empty(2 * X.size)
    s[0::2], s[1::2] = X.reshape(-1), Y.reshape(-1)
    return s


def visible(X, Y, z, camera: Camera) -> np.ndarray:
    """Which points are in front of the camera and inside the image width."""
    return (z > 1e-6) & (np.abs(Y) <= camera.y_max)
