"""A solver step's dense output at one instant, without scipy's per-call array set-up.

The root searches and the guard checks ask a step's interpolant for one instant at a time, a dozen times
per event. scipy's :class:`~scipy.integrate._ivp.base.DenseOutput` builds several small arrays per call
(``np.tile``, ``np.cumprod``, ``np.zeros_like``), which costs more than the polynomial itself; here the
same polynomial is evaluated with the same floating-point operations in the same order, so the values
are bit for bit scipy's (``tests/test_engine_dense.py`` checks it). An interpolant of another kind is
called as it is.
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right

import numpy as np
from scipy.integrate._ivp.rk import Dop853DenseOutput, RkDenseOutput

#: up to this many states DOP853's polynomial is evaluated with Python floats, beyond it by scipy (numpy's
#: in-place operations on a longer vector cost less than the Python arithmetic over its components): one
#: instant took scipy about 20 µs at any size here, the floats 6 µs at 5 states, 16 at 12 and 22 at 16
SCALAR_STATES = 12


def at_instant(interpolant):
    """``f(t) -> ndarray``: ``interpolant`` at the instant ``t`` (a float), bit for bit as ``interpolant(t)``."""
    kind = type(interpolant)
    if kind is RkDenseOutput:
        return _rk(interpolant)
    if kind is Dop853DenseOutput and len(interpolant.y_old) <= SCALAR_STATES:
        return _dop853(interpolant)
    return interpolant


def at_instants(interpolant, points) -> np.ndarray:
    """``interpolant`` at the instants ``points`` (an array), shape (len(points), states), bit for bit as
    ``interpolant(points).T``."""
    kind = type(interpolant)
    if kind is Dop853DenseOutput:
        return _dop853_at(interpolant, points)
    if kind is not RkDenseOutput:
        return np.asarray(interpolant(points), dtype=float).T
    x = (points - interpolant.t_old) / interpolant.h
    powers = np.empty((interpolant.order + 1, len(x)))
    powers[:] = x
    np.multiply.accumulate(powers, axis=0, out=powers)   # row k = row k-1 times x: np.cumprod's products
    y = interpolant.h * interpolant.Q.dot(powers)
    y += interpolant.y_old[:, None]
    return y.T


def _dop853_at(dense, points) -> np.ndarray:
    """scipy's Dop853DenseOutput at many instants, its operations in its order, with ``x`` and ``1 - x`` formed
    once instead of at every row."""
    x = ((points - dense.t_old) / dense.h)[:, None]
    factors = (x, 1 - x)
    y = np.zeros((len(points), len(dense.y_old)))
    for i, row in enumerate(dense.F[::-1]):
        y += row
        y *= factors[i & 1]
    y += dense.y_old
    return y


def _rk(dense):
    # RkDenseOutput: y = y_old + h Q [x, x^2, ..., x^(order+1)], x = (t - t_old) / h; the powers by
    # successive products, as np.cumprod forms them
    t_old, h, q, y_old, order = dense.t_old, dense.h, dense.Q, dense.y_old, dense.order

    def at(t):
        x = (t - t_old) / h
        powers = [x]
        for _ in range(order):
            powers.append(powers[-1] * x)
        y = h * q.dot(powers)
        y += y_old
        return y
    return at


def _dop853(dense):
    # Dop853DenseOutput: from the last row of F on, add the row and multiply by x and (1 - x) in turn
    t_old, h, y_old = dense.t_old, dense.h, dense.y_old
    if len(dense.F) != 7:   # scipy's DOP853 has 7 rows: another scipy's is called as it is
        return dense
    columns = dense.F[::-1].T.tolist()

    def at(t):
        x = (t - t_old) / h
        x1 = 1 - x
        # the 7 rows unrolled, from 0.0 as scipy's zeros: x, 1 - x, x, ... in turn
        return np.array([(((((((0.0 + a) * x + b) * x1 + c) * x + d) * x1 + e) * x + f) * x1 + g) * x
                         for a, b, c, d, e, f, g in columns]) + y_old
    return at


class Steps:
    """The dense output over consecutive steps at one instant: the step holding ``t`` chosen as
    :class:`scipy.integrate.OdeSolution` chooses it (the lower one at a shared end, the upper one for BDF and
    LSODA, whose interpolants look back), then that step's :func:`at_instant` form."""

    def __init__(self, ends, interpolants, alt_segment: bool = False):
        self.ends = [float(t) for t in ends]
        self.forms = [None] * len(interpolants)
        self.interpolants = interpolants
        self.find = bisect_right if alt_segment else bisect_left

    def __call__(self, t) -> np.ndarray:
        t = float(t)
        k = min(max(self.find(self.ends, t) - 1, 0), len(self.interpolants) - 1)
        form = self.forms[k]
        if form is None:
            form = self.forms[k] = at_instant(self.interpolants[k])
        return form(t)
