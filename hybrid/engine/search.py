"""Event search as pure functions: ranks, sides, crossings in sampled values, roots.

Each takes numbers (or a function of t) and returns numbers; the run (:mod:`hybrid.engine.run`) gives them
the guards' values.  The rules are those of ``docs/framework.md``: a guard fires on crossing zero in its
direction (+1 rising, -1 falling, 0 either), zero counting as the firing side; a guard re-armed on zero counts
only once it has left ``guard_tol`` of zero.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

#: brentq's tolerances for the roots the engine seeks itself (the solver's own: stepper.ROOT_TOL)
ROOT_XTOL, ROOT_RTOL = 1e-15, 4 * np.finfo(float).eps


def rank(priority: int, order: int) -> tuple:
    """The order in which transitions due at one instant win: higher ``priority`` first, then declared first.

    >>> sorted([(0, 1), (2, 3), (0, 0)], key=lambda p: rank(*p))
    [(2, 3), (0, 0), (0, 1)]
    """
    return -priority, order


def side(g: float, direction: int, tol: float) -> int:
    """+1 strictly inside the firing region of a guard watched in ``direction`` (an 'either' guard: its
    positive side), -1 strictly outside, 0 within ``tol`` of zero.

    >>> side(0.5, -1, 1e-9), side(-0.5, -1, 1e-9), side(1e-12, 1, 1e-9)
    (-1, 1, 0)
    """
    if abs(g) <= tol:
        return 0
    inside = g > 0 if direction >= 0 else g < 0
    return 1 if inside else -1


def crossed(ga: float, gb: float, direction: int) -> bool:
    """Does a guard go from ``ga`` to ``gb`` across (or onto) zero in ``direction``, and move?

    >>> crossed(-1.0, 0.0, 1), crossed(0.0, 0.0, 1), crossed(1.0, -1.0, 1), crossed(1.0, -1.0, 0)
    (True, False, False, True)
    """
    if direction > 0:
        return ga <= 0.0 <= gb and gb > ga
    if direction < 0:
        return ga >= 0.0 >= gb and gb < ga
    return (ga <= 0.0 <= gb or ga >= 0.0 >= gb) and ga != gb


def reset_jumps(directions, before, after, tol: float) -> tuple[list, dict]:
    """Guards a reset moved without any flow, from their values ``before`` and ``after`` it (each watched in its
    ``directions[i]``): ``(crossed, landed)``, the indices of those it carried from strictly outside their firing
    region to strictly inside, and ``{index: (the side it came from, +1 or -1; its value after)}`` of those it
    put on zero or within ``tol`` past it (an 'either' guard: onto zero from either side).

    >>> reset_jumps([1, -1, 0, 1], [-1.0, -1.0, 2.0, -1.0], [1.0, -3.0, -1e-12, 1e-12], 1e-9)
    ([0], {2: (1.0, -1e-12), 3: (-1.0, 1e-12)})
    """
    crossed, landed = [], {}
    for i, (direction, g0, g1) in enumerate(zip(directions, before, after)):
        if direction == 0:
            if abs(g0) > tol and abs(g1) > tol and (g0 > 0) != (g1 > 0):
                crossed.append(i)
            elif abs(g0) > tol and abs(g1) <= tol and g1 * g0 <= 0:
                landed[i] = (math.copysign(1.0, g0), g1)
        elif side(g0, direction, tol) < 0:
            now = side(g1, direction, tol)
            if now > 0:
                crossed.append(i)
            elif now == 0 and g1 * direction >= 0:
                landed[i] = (-float(direction), g1)
    return crossed, landed


def changes_sign(g0: float, g1: float, direction: int) -> bool:
    """Does an event function change sign from ``g0`` to ``g1`` in ``direction`` (a zero on either end
    counts, as the solver counts it)?

    >>> changes_sign(-1.0, 0.0, 1), changes_sign(0.0, -1.0, 1), changes_sign(0.0, -1.0, 0)
    (True, False, True)
    """
    up = (g0 < 0 <= g1) or (g0 <= 0 < g1)
    down = (g0 > 0 >= g1) or (g0 >= 0 > g1)
    return up if direction > 0 else down if direction < 0 else (up or down)


def first_crossing(values, direction: int, armed: bool, tol: float) -> tuple:
    """The first pair ``values[k], values[k + 1]`` across which an event function changes sign in
    ``direction``: ``(k or None, armed)``.  An event function not ``armed`` (a guard re-armed on zero) counts
    only from the pair after the first value further than ``tol`` from zero; ``armed`` is returned as it is
    after these values, to carry into the next ones.

    >>> first_crossing([0.0, 1e-12, -0.5, 0.5], 1, False, 1e-9)
    (2, True)
    >>> first_crossing([-1.0, -0.5, -0.1], 1, True, 1e-9)
    (None, True)
    """
    if armed and values and (min(values) > 0.0 or max(values) < 0.0):   # one strict side: no pair crosses
        return None, True
    for k in range(len(values) - 1):
        g0, g1 = values[k], values[k + 1]
        if not armed:
            armed = abs(g1) > tol
            continue
        if changes_sign(g0, g1, direction):
            return k, armed
    return None, armed


def return_after_leaving(values, direction: int, tol: float):
    """For a guard re-armed on zero: the pair ``values[k - 1], values[k]`` across which it comes back to zero
    after first leaving it on its non-firing side (``direction`` 0: on either side), or None.

    >>> return_after_leaving([0.0, -0.2, -0.1, 0.3], 1, 1e-9)
    3
    >>> return_after_leaving([0.0, 0.2, 0.3], 1, 1e-9) is None
    True
    """
    if direction == 0:
        outside = [k for k, g in enumerate(values) if abs(g) > tol]
    else:
        outside = [k for k, g in enumerate(values) if (g < -tol if direction > 0 else g > tol)]
    if not outside:
        return None
    k0 = outside[0]
    ref = values[k0]
    for k in range(k0 + 1, len(values)):
        if (values[k] >= 0 > ref) or (values[k] <= 0 < ref):
            return k
    return None


def root(f, a: float, b: float) -> float:
    """The zero of ``f(t)`` between ``a`` and ``b`` (a bracket: a sign change or a zero at an end).

    >>> round(root(lambda t: t * t - 2.0, 0.0, 2.0), 12)
    1.414213562373
    """
    return float(brentq(f, a, b, xtol=ROOT_XTOL, rtol=ROOT_RTOL))


def past_jump(side_at, t_root: float, width: float) -> float:
    """The first instant in ``[t_root, t_root + width]`` where ``side_at(t) >= 0`` (a guard on its firing side)
    by bisection, for a guard that jumps just after its located root; ``t_root`` itself where it already is on
    its firing side or is still outside at ``t_root + width``.

    >>> past_jump(lambda t: 1 if t >= 0.3 else -1, 0.0, 1.0) - 0.3 < 1e-12
    True
    """
    if side_at(t_root) >= 0:
        return t_root
    hi = t_root + width
    if side_at(hi) < 0:
        return t_root
    lo = t_root
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        if side_at(mid) < 0:
            lo = mid
        else:
            hi = mid
    return hi


def points_in_step(h: float, samples: int, spacing: float) -> int:
    """How many points a step of ``h`` seconds is checked at, its ends included: ``samples`` inside it, or as
    many as keep two of them at most ``spacing`` apart if that takes more.

    >>> points_in_step(1.0, 0, math.inf), points_in_step(1.0, 4, math.inf), points_in_step(1.0, 0, 0.3)
    (2, 6, 5)
    """
    inside = samples if spacing == math.inf else max(samples, math.ceil(h / spacing) - 1)
    return inside + 2


def sample_points(a: float, b: float, n: int) -> list:
    """``np.linspace(a, b, n)`` as a list (the same numbers: ``k (b - a) / (n - 1) + a``, then ``b`` itself)
    without its cost, at every step the checks inside the steps look into.

    >>> sample_points(0.1, 0.7, 12) == np.linspace(0.1, 0.7, 12).tolist()
    True
    """
    h = (b - a) / (n - 1)
    points = [k * h + a for k in range(n - 1)]
    points.append(b)
    return points


def seen_values(event, times, values) -> list:
    """The guard's (or invariant's) ``values`` at ``times`` (increasing) as the event function behind ``event``
    gives them, as a new list: a re-armed guard is on its firing side at the segment's start, and zero counts
    as the firing side."""
    on_zero = event.on_zero
    seen = [v if v != 0.0 else on_zero for v in values]
    if event.neutral and times[0] == event.t_start:
        seen[0] = on_zero
    return seen
