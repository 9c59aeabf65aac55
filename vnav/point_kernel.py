"""One compiled call per point of the flow: all that a snapshot gives the flow and the guards, in numba.

:class:`vnav.system.Snapshot` computes each quantity of the paper in Python floats on first use; at the
stiff gains or with the noisy sonar the flow's three controllers, the tracked danger and the proximity cost
50-115 µs of interpreter work a point (``python benchmarks/bench_point.py``).  :func:`point` does the same
arithmetic, operation for operation and in the same order, in one call: eq (1)-(3), the image features and
every occlusion candidate with Remark 1's choices, the tracked sonar's reading or the exact proximity, eq
(9)-(12), eq (4) where :func:`vnav.kernels.redundant_task` takes its closed form, and eq (13)-(15).  No
fast-math (so no fused multiply-adds), ``max``/``min`` as Python picks between equal values, and
``math.hypot`` as CPython 3.11 computes it (:func:`py_hypot`), so that the values are those of the Python
functions to the bit (``tests/test_point_kernel.py``).  What it cannot give that way it flags, and
:class:`vnav.compiled.CompiledSnapshot` leaves that to the Python functions: a singular ``J_vs``, eq (4)
near rank loss or damped, the ε of a sonar run not chosen yet (it needs the whole ring).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .point_layout import (C_AXES, C_BCA, C_BOA, C_BODY, C_CX, C_CY, C_D0, C_DAMP, C_DET, C_DPLUS, C_DX,
                           C_EPS_BORD, C_FOCAL, C_HEIGHT, C_K, C_LCA, C_LOA, C_LVS, C_N, C_OCC_H, C_POINTS, C_SONAR, C_YMAX, HALF_CONE,
                           NO_TRACK, OCC_SIZE, O_CA_OK, O_EVS, O_EXACT, O_FEAT, O_FERR, O_JR, O_JVS, O_LOST,
                           O_NEAR, O_OA_OK, O_OCC, O_OCCLUDED, O_POSE, O_PROX, O_QCA, O_QOA, O_QVS, O_VS_OK,
                           O_XYZ, SONAR_RANGE)   # numba takes them as constants
from .sensors import NEARER_SLACK, SONAR_COUNT
from .tasks import D_OCC_FLOOR, G_OCC_FLOOR, PINV_CLOSED_FORM_LIMIT

@njit(cache=True)
def _exact_product(x, y):
    """``x * y`` and its rounding error, exactly (Veltkamp's splitting, Dekker's product)."""
    t = x * 134217729.0   # 2**27 + 1
    xh = t - (t - x)
    xl = x - xh
    t = y * 134217729.0
    yh = t - (t - y)
    yl = y - yh
    p = x * y
    return p, ((xh * yh - p) + xh * yl + xl * yh) + xl * yl


@njit(cache=True)
def py_hypot(a, b):
    """``math.hypot(a, b)`` as CPython 3.11 computes it (``vector_norm`` in mathmodule.c): the squares, scaled
    by a power of two, summed with their rounding errors carried, a square root and one correction (the C
    library's ``hypot``, numba's, differs in the last bit now and then)."""
    a, b = abs(a), abs(b)
    big = a if a > b else b
    if math.isinf(big):
        return big
    if math.isnan(a) or math.isnan(b):
        return math.nan
    if big == 0.0:
        return big
    tiny = 0.0
    if math.frexp(big)[1] < -1023:   # below 2**-1024: made normal first, as CPython does
        tiny = 2.2250738585072014e-308
        a, b, big = a / tiny, b / tiny, big / tiny
    scale = math.ldexp(1.0, -math.frexp(big)[1])
    csum, frac1, frac2 = 1.0, 0.0, 0.0
    for v in (a * scale, b * scale):
        hi, lo = _exact_product(v, v)
        total = csum + hi
        frac2 += (csum - total) + hi
        csum = total
        frac1 += lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = _exact_product(-h, h)
    total = csum + hi
    frac2 += (csum - total) + hi
    csum = total
    frac1 += lo
    h += (csum - 1.0 + (frac1 + frac2)) / (2.0 * h)
    h = h / scale
    return h * tiny if tiny else h


@njit(cache=True)
def _max(a, b):
    """Python's ``max(a, b)``: ``a`` unless ``b`` is larger."""
    return b if b > a else a


@njit(cache=True)
def _min(a, b):
    """Python's ``min(a, b)``: ``a`` unless ``b`` is smaller."""
    return b if b < a else a


@njit(cache=True)
def _wrap(angle):
    """:func:`vnav.sensors.wrap`."""
    return (angle + math.pi) % (2 * math.pi) - math.pi


@njit(cache=True)
def _times(a, b, c, out, jr):
    """The row ``(a, b, c) J_r`` (:func:`vnav.kernels._times_J_r`), ``J_r`` at ``out[jr:jr + 9]``."""
    return (a * out[jr] + b * out[jr + 3] + c * out[jr + 6], a * out[jr + 1] + b * out[jr + 4] + c * out[jr + 7],
            a * out[jr + 2] + b * out[jr + 5] + c * out[jr + 8])


@njit(cache=True)
def _redundant(w0, w1, w2, v0, v1, v2, e0, e1, beta, g0, g1, g2):
    """:func:`vnav.kernels.redundant_task` (eq 4); ``ok`` False where it gives None (rank loss nears)."""
    a, b, d = w0 * w0 + w1 * w1 + w2 * w2, w0 * v0 + w1 * v1 + w2 * v2, v0 * v0 + v1 * v1 + v2 * v2
    det, trace = a * d - b * b, a + d
    if det > PINV_CLOSED_FORM_LIMIT * trace * trace:
        i00, i01, i11 = d / det, -b / det, a / det
        a0, a1, a2 = w0 * i00 + v0 * i01, w1 * i00 + v1 * i01, w2 * i00 + v2 * i01
        b0, b1, b2 = w0 * i01 + v0 * i11, w1 * i01 + v1 * i11, w2 * i01 + v2 * i11
    else:
        zero_w, zero_v = w0 == 0.0 and w1 == 0.0 and w2 == 0.0, v0 == 0.0 and v1 == 0.0 and v2 == 0.0
        if not (zero_w or zero_v):
            return False, 0.0, 0.0, 0.0
        a0, a1, a2 = (0.0, 0.0, 0.0) if zero_w else (w0 / a, w1 / a, w2 / a)
        b0, b1, b2 = (0.0, 0.0, 0.0) if zero_v else (v0 / d, v1 / d, v2 / d)
    jg0, jg1 = w0 * g0 + w1 * g1 + w2 * g2, v0 * g0 + v1 * g1 + v2 * g2
    return (True, a0 * e0 + b0 * e1 + beta * (g0 - (a0 * jg0 + b0 * jg1)),
            a1 * e0 + b1 * e1 + beta * (g1 - (a1 * jg0 + b1 * jg1)),
            a2 * e0 + b2 * e1 + beta * (g2 - (a2 * jg0 + b2 * jg1)))


@njit(cache=True)
def _solve3(a00, a01, a02, a10, a11, a12, a20, a21, a22, b0, b1, b2):
    """:func:`hybrid.expressions.solve3`; ``ok`` False for a singular matrix (where it raises)."""
    m0, m1, m2 = abs(a00), abs(a10), abs(a20)
    if m1 > m0 and m1 >= m2:
        a00, a01, a02, b0, a10, a11, a12, b1 = a10, a11, a12, b1, a00, a01, a02, b0
    elif m2 > m0 and m2 > m1:
        a00, a01, a02, b0, a20, a21, a22, b2 = a20, a21, a22, b2, a00, a01, a02, b0
    if a00 == 0.0:
        return False, 0.0, 0.0, 0.0
    scale = 1.0 / a00
    f = a10 * scale
    a11, a12, b1 = a11 - f * a01, a12 - f * a02, b1 - f * b0
    f = a20 * scale
    a21, a22, b2 = a21 - f * a01, a22 - f * a02, b2 - f * b0
    if abs(a21) > abs(a11):
        a11, a12, b1, a21, a22, b2 = a21, a22, b2, a11, a12, b1
    if a11 == 0.0:
        return False, 0.0, 0.0, 0.0
    f = a21 * (1.0 / a11)
    a22, b2 = a22 - f * a12, b2 - f * b1
    if a22 == 0.0:
        return False, 0.0, 0.0, 0.0
    z = b2 / a22
    y = (b1 - a12 * z) / a11
    return True, (b0 - a01 * y - a02 * z) / a00, y, z


@njit(cache=True)
def _state_part(x, y, theta, pan, consts, out):
    """The camera pose, ``J_r`` (eq 1), the image (eq 2), ``J_vs`` and ``e_vs`` (eq 3), the image features and
    the feature error (:mod:`vnav.kernels`, :func:`vnav.sensors.image_features`), into ``out``."""
    Dx, Cx, Cy, height = consts[C_DX], consts[C_CX], consts[C_CY], consts[C_HEIGHT]
    n = int(consts[C_N])
    pts, prs, rws = C_POINTS, C_POINTS + 3 * n, C_POINTS + 9 * n
    star = C_POINTS + 15 * n
    phi = theta + pan
    cos_phi, sin_phi = math.cos(phi), math.sin(phi)
    px, py = x + Dx * math.cos(theta), y + Dx * math.sin(theta)
    cx, cy = px + Cx * cos_phi - Cy * sin_phi, py + Cx * sin_phi + Cy * cos_phi
    out[O_POSE], out[O_POSE + 1], out[O_POSE + 2] = cx, cy, phi
    s, c = math.sin(pan), math.cos(pan)
    j = O_JR
    out[j], out[j + 1], out[j + 2] = -s, Dx * c + Cx, Cx     # eq (1)
    out[j + 3], out[j + 4], out[j + 5] = c, Dx * s - Cy, -Cy
    out[j + 6], out[j + 7], out[j + 8] = 0.0, -1.0, -1.0
    ix, iy, iz = O_XYZ, O_XYZ + n, O_XYZ + 2 * n
    c, s = math.cos(phi), math.sin(phi)
    for i in range(n):   # eq (2)
        dx, dy = consts[pts + 3 * i] - cx, consts[pts + 3 * i + 1] - cy
        z = dx * c + dy * s
        safe = z if abs(z) > 1e-9 else 1e-9
        out[ix + i] = (height - consts[pts + 3 * i + 2]) / safe
        out[iy + i] = (dy * c - dx * s) / safe
        out[iz + i] = z
    for r in range(3):   # the rows of L(s*)^+ L(s), then times J_r
        l0 = l1 = l2 = 0.0
        for i in range(n):
            Xi, Yi, zi = out[ix + i], out[iy + i], out[iz + i]
            mx, my = consts[prs + 2 * (n * r + i)], consts[prs + 2 * (n * r + i) + 1]
            l0 += my * (-1.0 / zi)
            l1 += mx * (Xi / zi) + my * (Yi / zi)
            l2 += mx * (Xi * Yi) + my * (1.0 + Yi * Yi)
        out[O_JVS + 3 * r], out[O_JVS + 3 * r + 1], out[O_JVS + 3 * r + 2] = _times(l0, l1, l2, out, O_JR)
    for r in range(3):   # eq (3), summed in order
        acc = 0.0
        for i in range(n):
            acc += consts[rws + 2 * n * r + 2 * i] * (out[ix + i] - consts[star + 2 * i])
            acc += consts[rws + 2 * n * r + 2 * i + 1] * (out[iy + i] - consts[star + 2 * i + 1])
        out[O_EVS + r] = acc
    i_min = i_max = 0
    near = worst = 0.0
    for i in range(n):   # the first of equal values, as min, max and list.index give it
        if out[iy + i] < out[iy + i_min]:
            i_min = i
        if out[iy + i] > out[iy + i_max]:
            i_max = i
        reach = py_hypot(out[iz + i], out[iy + i] * out[iz + i])
        near = reach if i == 0 else _min(near, reach)
        error = py_hypot(out[ix + i] - consts[star + 2 * i], out[iy + i] - consts[star + 2 * i + 1])
        worst = error if i == 0 else _max(worst, error)
    f = O_FEAT
    out[f], out[f + 1], out[f + 2], out[f + 3], out[f + 4] = (out[iy + i_min], out[iy + i_max], out[iz + i_min],
                                                              out[iz + i_max], near)
    out[O_FERR] = worst * consts[C_FOCAL]


@njit(cache=True)
def _candidate(index, obstacles, consts, out, found, row):
    """Obstacle ``index``'s candidate (:func:`vnav.sensors._obstacle_candidate`) into ``found[row]``, the pose
    and the image features read in ``out``; False where it is none."""
    ox, oy, radius, height = obstacles[index, 0], obstacles[index, 1], obstacles[index, 2], obstacles[index, 3]
    if height < consts[C_OCC_H]:
        return False
    y_max = consts[C_YMAX]
    dx, dy, phi = ox - out[O_POSE], oy - out[O_POSE + 1], out[O_POSE + 2]   # vnav.sensors.obstacle_borders
    z_c = dx * math.cos(phi) + dy * math.sin(phi)
    y_c = -dx * math.sin(phi) + dy * math.cos(phi)
    rho = py_hypot(z_c, y_c)
    if rho <= radius * (1 + 1e-9):
        return False
    beta = math.atan2(y_c, z_c)
    half = math.asin(radius / rho)
    lo, hi = beta - half, beta + half
    limit = 0.5 * math.pi - 1e-6
    if hi <= -limit or lo >= limit:
        return False
    lo, hi = _max(lo, -limit), _min(hi, limit)
    tangent = math.sqrt(rho * rho - radius * radius)
    y_lo, y_hi, z_lo, z_hi = math.tan(lo), math.tan(hi), tangent * math.cos(lo), tangent * math.cos(hi)
    ys_min, ys_max, z_min, z_max = out[O_FEAT], out[O_FEAT + 1], out[O_FEAT + 2], out[O_FEAT + 3]
    if rho - radius >= out[O_FEAT + 4] or not (y_hi > -y_max and y_lo < y_max):
        return False
    right = y_hi <= ys_min or (not y_lo >= ys_max and 0.5 * (y_lo + y_hi) < 0.5 * (ys_min + ys_max))
    occluding = not (y_hi <= ys_min or y_lo >= ys_max)
    f = found[row]
    if right:   # the side the obstacle leaves by: the right (d_occ from Y_s min), or the left
        f[0], f[1], f[2], f[3], f[4], f[5] = ys_min - y_hi, y_hi + y_max, ys_min, z_min, y_hi, z_hi
        f[6], f[7], f[8] = -y_max, 1.0, 1.0
    else:
        f[0], f[1], f[2], f[3], f[4], f[5] = y_lo - ys_max, y_max - y_lo, ys_max, z_max, y_lo, z_lo
        f[6], f[7], f[8] = y_max, -1.0, -1.0
    if occluding:   # overlapping the features: an occlusion, d_occ = 0
        f[0] = 0.0
    f[9], f[10], f[11] = index, 1.0 if occluding else 0.0, 1.0
    return True


@njit(cache=True)
def _sides(out, found, y_max):
    """The image sides' candidates (:func:`vnav.sensors._side_candidate`) into ``found[0]`` and ``found[1]``."""
    for row in range(2):
        f = found[row]
        if row == 0:   # the right side, -1
            f[0], f[2], f[3], f[4], f[6], f[7], f[9] = out[O_FEAT] + y_max, out[O_FEAT], out[O_FEAT + 2], -y_max, \
                -y_max, 1.0, -1.0
        else:
            f[0], f[2], f[3], f[4], f[6], f[7], f[9] = y_max - out[O_FEAT + 1], out[O_FEAT + 1], out[O_FEAT + 3], \
                y_max, y_max, -1.0, -2.0
        f[1], f[5], f[8], f[10], f[11] = 0.0, math.inf, 0.0, 0.0, 0.0


@njit(cache=True)
def _occlusion_part(tracked, consts, obstacles, out):
    """Every candidate (:func:`vnav.sensors.candidates_of`), the danger avoided (the tracked one, else the
    nearest: :func:`vnav.sensors.select_occlusion`), the nearest worth tracking, whether the tracked one is
    lost and whether any occludes (:class:`vnav.system.Snapshot`), into ``out``."""
    m = obstacles.shape[0]
    found = np.empty((m + 2, OCC_SIZE))
    _sides(out, found, consts[C_YMAX])
    count = 2
    for index in range(m):
        if _candidate(index, obstacles, consts, out, found, count):
            count += 1
    chosen, nearest, near_track = -1, 0, -1
    occluded = False
    for k in range(count):
        if tracked != NO_TRACK and chosen < 0 and found[k, 9] == tracked:
            chosen = k
        if found[k, 0] < found[nearest, 0]:
            nearest = k
        if found[k, 9] < 0 or found[k, 1] >= consts[C_EPS_BORD]:
            if near_track < 0 or found[k, 0] < found[near_track, 0]:
                near_track = k
        occluded = occluded or found[k, 10] != 0.0
    out[O_LOST] = 1.0 if tracked != NO_TRACK and chosen < 0 else 0.0
    out[O_OCCLUDED] = 1.0 if occluded else 0.0
    chosen = chosen if chosen >= 0 else nearest
    for j in range(OCC_SIZE):   # element by element: a slice's assignment takes numba seconds to compile
        out[O_OCC + j], out[O_NEAR + j] = found[chosen, j], found[near_track, j]


@njit(cache=True)
def _exact_part(x, y, theta, only, consts, obstacles, out, at):
    """:func:`vnav.sensors.proximity_exact` (obstacle ``only`` alone when >= 0) into ``out[at:at + 5]``: the
    sensor sector is left to Python (-1), which rounds θ_det half to even."""
    body = consts[C_BODY]
    nearest, best = -1, math.inf
    first, last = (0, obstacles.shape[0]) if only == -1 else (only, only + 1)
    if only != -1 and not 0 <= only < obstacles.shape[0]:
        first, last = 0, 0
    for index in range(first, last):
        distance = py_hypot(obstacles[index, 0] - x, obstacles[index, 1] - y) - obstacles[index, 2] - body
        if distance < best:
            nearest, best = index, distance
    if nearest == -1:
        out[at], out[at + 1], out[at + 2], out[at + 3], out[at + 4] = math.inf, 0.0, -1.0, -1.0, 1.0
        return
    det = _wrap(math.atan2(obstacles[nearest, 1] - y, obstacles[nearest, 0] - x) - theta)
    out[at], out[at + 1], out[at + 2], out[at + 3], out[at + 4] = best, det, -1.0, nearest, \
        obstacles[nearest, 2] + body


@njit(cache=True)
def _sonar_part(x, y, theta, sensor, noise, consts, obstacles, out, at):
    """:func:`vnav.sensors.sonar_sensor` of ``sensor`` with ``noise`` (nan: none) into ``out[at:at + 5]``."""
    body = consts[C_BODY]
    axis = theta + consts[C_AXES + sensor]
    sx, sy = x + body * math.cos(axis), y + body * math.sin(axis)
    best, nearest = math.inf, -1
    bound = SONAR_RANGE + NEARER_SLACK
    for index in range(obstacles.shape[0]):
        dx, dy, radius = obstacles[index, 0] - sx, obstacles[index, 1] - sy, obstacles[index, 2]
        rho = py_hypot(dx, dy)
        if rho - radius > bound:
            continue
        if rho <= radius:
            value = 0.0
        else:
            off = abs((math.atan2(dy, dx) - axis + math.pi) % (2 * math.pi) - math.pi)
            if off <= HALF_CONE:
                value = rho - radius
            elif off - math.asin(radius / rho) <= HALF_CONE:
                perp = rho * math.sin(off - HALF_CONE)
                value = rho * math.cos(off - HALF_CONE) - math.sqrt(_max(0.0, radius * radius - perp * perp))
            else:
                value = math.inf
        if value < best:
            best, nearest = value, index
            bound = _min(best, SONAR_RANGE) + NEARER_SLACK
    if not best < SONAR_RANGE:
        out[at], out[at + 1], out[at + 2], out[at + 3], out[at + 4] = math.inf, 0.0, sensor, -1.0, 1.0
        return
    if not math.isnan(noise):
        best = _max(0.0, best + noise)
    out[at], out[at + 1], out[at + 2], out[at + 3], out[at + 4] = best, consts[C_DET + sensor], sensor, nearest, \
        obstacles[nearest, 2] + body


@njit(cache=True)
def _oa_part(consts, out):
    """``q̇_oa`` (eq 5-8, 14) of the danger avoided, where eq (4) takes its closed form undamped."""
    o, jr = O_OCC, O_JR
    d_occ, d_bord, Y_s, z_s, Y_occ, z_occ = out[o], out[o + 1], out[o + 2], out[o + 3], out[o + 4], out[o + 5]
    eps_occ, eps_bord, D_plus = out[o + 7], out[o + 8], consts[C_DPLUS]
    s0 = s1 = s2 = o0 = o1 = o2 = 0.0   # eq (8): ∂Y_s/∂q and ∂Y_occ/∂q, zero for a fixed side
    if not math.isinf(z_s):
        s0, s1, s2 = _times(-1.0 / z_s, Y_s / z_s, 1.0 + Y_s * Y_s, out, jr)
    if not math.isinf(z_occ):
        o0, o1, o2 = _times(-1.0 / z_occ, Y_occ / z_occ, 1.0 + Y_occ * Y_occ, out, jr)
    if d_occ >= D_plus:   # eq (6), (7)
        e0, w0, w1, w2 = 0.0, 0.0, 0.0, 0.0
    else:
        d = _max(d_occ, D_OCC_FLOOR * D_plus)
        tan = math.tan(0.5 * math.pi - 0.5 * math.pi * d / D_plus)
        e0 = tan
        scale = -(1.0 / D_plus) * (0.5 * math.pi) * eps_occ * (1.0 + tan * tan)
        w0, w1, w2 = scale * (s0 - o0), scale * (s1 - o1), scale * (s2 - o2)
    n = int(consts[C_N])
    ix, iy, iz, star = O_XYZ, O_XYZ + n, O_XYZ + 2 * n, C_POINTS + 15 * n
    a = b = c = 0.0   # g_s (section 2.4.2)
    for k in range(n):
        Xi, Yi, zi = out[ix + k], out[iy + k], out[iz + k]
        dX, dY = Xi - consts[star + 2 * k], Yi - consts[star + 2 * k + 1]
        a += dY * (-1.0 / zi)
        b += dX * (Xi / zi) + dY * (Yi / zi)
        c += dX * (Xi * Yi) + dY * (1.0 + Yi * Yi)
    g0, g1, g2 = _times(a, b, c, out, jr)
    ok, r0, r1, r2 = _redundant(w0, w1, w2, eps_bord * o0, eps_bord * o1, eps_bord * o2, e0, d_bord,
                                consts[C_BOA], g0, g1, g2)
    gain = -consts[C_LOA]
    out[O_QOA], out[O_QOA + 1], out[O_QOA + 2] = gain * r0, gain * r1, gain * r2
    out[O_OA_OK] = 1.0 if ok and not consts[C_DAMP] > 0.0 else 0.0
    # the g_occ of eq (11), from the same rows
    d = _max(d_occ, G_OCC_FLOOR * D_plus)
    scale = -eps_occ / (d * d)
    return scale * (s0 - o0), scale * (s1 - o1), scale * (s2 - o2)


@njit(cache=True)
def _ca_part(l_offset, side, consts, out, g0, g1, g2):
    """``q̇_ca`` (eq 9-12, 15) from the proximity at ``O_PROX`` and ε ``side``."""
    d_coll, theta_det, radius = out[O_PROX], out[O_PROX + 1], out[O_PROX + 4]
    k = consts[C_K]
    delta = alpha = chi = 0.0
    if math.isfinite(d_coll):   # eq (9), vnav.sensors.path_errors
        d0 = consts[C_D0]
        alpha = _wrap(-theta_det - side * 0.5 * math.pi)
        delta = side * (d_coll - d0)
        R = -side * (radius + d0)
        chi = (1.0 / R) / (1.0 - delta / R)
    ok, r0, r1, r2 = _redundant(1.0, 0.0, 0.0, math.sin(alpha) - k * chi * math.cos(alpha), k, 0.0,
                                l_offset, delta + k * alpha, consts[C_BCA], g0, g1, g2)   # eq (10)-(12), (4)
    gain = -consts[C_LCA]
    out[O_QCA], out[O_QCA + 1], out[O_QCA + 2] = gain * r0, gain * r1, gain * r2
    return ok


@njit(cache=True)
def point(x, y, theta, pan, l_offset, side, tracked, coll, sensor, noise, consts, obstacles):
    """All that :class:`vnav.compiled.CompiledSnapshot` reads of one point, in one array (the ``O_*`` offsets).

    ``side``: ε as the discrete variable holds it (0: not chosen yet); ``tracked``: the danger tracked
    (:data:`NO_TRACK`: none); ``coll``: the obstacle an avoidance tracks (-1: none); ``sensor``: the tracked
    sonar (-1: none); ``noise``: that sonar's noise at this firing (nan: none)."""
    n = int(consts[C_N])
    out = np.empty(O_XYZ + 3 * n)
    _state_part(x, y, theta, pan, consts, out)
    ok, q0, q1, q2 = _solve3(out[O_JVS], out[O_JVS + 1], out[O_JVS + 2], out[O_JVS + 3], out[O_JVS + 4],
                             out[O_JVS + 5], out[O_JVS + 6], out[O_JVS + 7], out[O_JVS + 8],
                             -consts[C_LVS] * out[O_EVS], -consts[C_LVS] * out[O_EVS + 1],
                             -consts[C_LVS] * out[O_EVS + 2])   # eq (13)
    out[O_QVS], out[O_QVS + 1], out[O_QVS + 2], out[O_VS_OK] = q0, q1, q2, 1.0 if ok else 0.0
    _occlusion_part(tracked, consts, obstacles, out)
    _exact_part(x, y, theta, -1, consts, obstacles, out, O_EXACT)
    sonar = consts[C_SONAR] != 0.0
    if sonar:
        if 0 <= sensor < SONAR_COUNT:
            _sonar_part(x, y, theta, sensor, noise, consts, obstacles, out, O_PROX)
        else:
            for j in range(5):
                out[O_PROX + j] = math.nan
    elif coll == -1:
        for j in range(5):
            out[O_PROX + j] = out[O_EXACT + j]
    else:
        _exact_part(x, y, theta, coll, consts, obstacles, out, O_PROX)
    g0, g1, g2 = _oa_part(consts, out)
    if side != 0.0:   # its sign (nan stays nan), as Snapshot.side
        eps = 1.0 if side > 0 else -1.0 if side < 0 else side
    else:
        eps = 1.0 if out[O_EXACT + 1] < 0 else -1.0
    ok = _ca_part(l_offset, eps, consts, out, g0, g1, g2)
    # the proximity of a sonar outside the ring, and ε chosen from the ring's nearest reading: Python's
    out[O_CA_OK] = 1.0 if ok and not (sonar and (side == 0.0 or not 0 <= sensor < SONAR_COUNT)) else 0.0
    return out


@njit(cache=True)
def ring(x, y, theta, consts, obstacles):
    """The ring's echoes before noise, :func:`vnav.sensors.ring_echoes` of the state: the readings, the
    obstacle behind each (-1: none in range) and where there is an echo.  numpy computes that ring with its
    own ``sin``, ``arctan2``, ``arcsin`` and ``hypot``; this one with the C library's, which are numpy's where
    numpy calls them (:func:`vnav.compiled.ring_matches` checks, and the ring is used only where it does)."""
    body, m = consts[C_BODY], obstacles.shape[0]
    readings, which, echo = np.empty(SONAR_COUNT), np.empty(SONAR_COUNT, np.int64), np.empty(SONAR_COUNT, np.bool_)
    for n in range(SONAR_COUNT):
        axis = theta + consts[C_AXES + n]
        sx, sy = x + body * math.cos(axis), y + body * math.sin(axis)
        nearest, best, nan_seen = 0, math.inf, False
        for j in range(m):
            dx, dy, radius = obstacles[j, 0] - sx, obstacles[j, 1] - sy, obstacles[j, 2]
            rho = math.hypot(dx, dy)
            off = abs(_wrap(math.atan2(dy, dx) - axis))
            if rho <= radius:
                value = 0.0
            elif off <= HALF_CONE:
                value = rho - radius
            else:   # the disc across the cone's edge: the edge ray's nearest intersection
                spread = math.asin(radius / (rho if rho >= radius else radius))
                if off - spread <= HALF_CONE:
                    perp = rho * math.sin(off - HALF_CONE)
                    value = rho * math.cos(off - HALF_CONE) - math.sqrt(_npmax(0.0, radius * radius - perp * perp))
                else:
                    value = math.inf
            if nan_seen:   # numpy's argmin: the first nan, else the first of the least values
                continue
            if math.isnan(value):
                nearest, best, nan_seen = j, value, True
            elif j == 0 or value < best:
                nearest, best = j, value
        if m == 0:
            best = math.inf
        echo[n] = best < SONAR_RANGE
        readings[n] = best if echo[n] else SONAR_RANGE
        which[n] = nearest if echo[n] else -1
    return readings, which, echo


@njit(cache=True)
def _npmax(a, b):
    """numpy's ``maximum(a, b)``: nan if either is, else the larger."""
    if math.isnan(a) or math.isnan(b):
        return math.nan
    return a if a >= b else b
