"""Where :func:`vnav.point_kernel.point` finds the run's constants and puts a point's values: the offsets the
kernel and :class:`vnav.compiled.CompiledSnapshot` share, in a module without numba (the snapshot reads
them at every point; the kernel takes them as constants when it compiles)."""

from __future__ import annotations

import math

import numpy as np

from .sensors import _AXES, _DETECTED, SONAR_COUNT

#: a snapshot's ``tracked`` when it is None, for the kernel's integer argument (sources are >= -2)
NO_TRACK = -99
#: the sonar's range and half cone, as :func:`vnav.sensors.sonar_sensor` takes them by default
SONAR_RANGE, HALF_CONE = 3.0, math.radians(12.5)

# -- where each value sits: the constants' array (consts) and the result (out) ----------------------------------
C_DX, C_CX, C_CY, C_HEIGHT, C_BODY, C_YMAX, C_OCC_H, C_EPS_BORD, C_DPLUS, C_D0 = range(10)
C_LVS, C_LOA, C_LCA, C_BOA, C_BCA, C_K, C_DAMP, C_SONAR, C_N, C_FOCAL = range(10, 20)
C_AXES = 20                      # the 16 sensors' axes, then their θ_det
C_DET = C_AXES + SONAR_COUNT
C_POINTS = C_DET + SONAR_COUNT   # the landmark points (n × 3), L(s*)^+ as pairs (3 × n × 2) and as rows (3 × 2n), s*

#: an Occlusion's twelve fields, in its order (vnav.sensors.Occlusion)
OCC_SIZE = 12
O_POSE, O_JR, O_JVS, O_EVS, O_FEAT, O_FERR = 0, 3, 12, 21, 24, 29
O_QVS, O_VS_OK = 30, 33
O_OCC, O_NEAR = 34, 34 + OCC_SIZE   # the danger avoided, and the nearest worth tracking (Remark 1)
O_LOST, O_OCCLUDED = 58, 59
O_PROX = 60      # what collision avoidance acts on: d_coll, θ_det, sensor (sonar) or -1, obstacle, radius + body
O_EXACT = 65     # the exact nearest obstacle: d_coll, θ_det, -1, obstacle, radius + body
O_QOA, O_OA_OK, O_QCA, O_CA_OK = 70, 73, 74, 77
O_XYZ = 78       # X (n), Y (n), z (n)


def constants(ctx) -> np.ndarray:
    """The run's constants as :func:`point` reads them, from a :class:`vnav.system.Context`."""
    g, gains, n = ctx.geometry, ctx.gains, len(ctx.points_rows)
    head = [g.Dx, g.Cx, g.Cy, g.camera_height, g.body_radius, ctx.camera.y_max, ctx.occluder_height, ctx.eps_bord,
            ctx.D[2], ctx.d[1], gains["lambda_vs"], gains["lambda_oa"], gains["lambda_ca"], gains["beta_oa"],
            gains["beta_ca"], gains["k_coll"], gains["damping_oa"], 1.0 if ctx.sonar else 0.0, float(n),
            ctx.camera.focal_px]
    parts = [head, _AXES, _DETECTED, ctx.points_rows, ctx.L_star_pinv_pairs, ctx.L_star_pinv_rows, ctx.s_star_values]
    return np.concatenate([np.asarray(part, dtype=float).reshape(-1) for part in parts])


def obstacle_array(ctx) -> np.ndarray:
    """The obstacles as an array of rows ``(x, y, radius, height)``."""
    return np.ascontiguousarray(np.array(ctx.obstacles, dtype=float).reshape(-1, 4))


