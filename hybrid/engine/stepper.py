"""One segment of a run: scipy's solvers stepped by hand, with terminal event functions.

:func:`integrate` does what :func:`scipy.integrate.solve_ivp` does with dense output and terminal
events — the same solver classes, the same sign test at step ends (``find_active_events``), the same
Brent root on the step's interpolant (``xtol = rtol = 4 eps``) — without its per-call set-up, and it
keeps what the checks inside the steps need: each step's own interpolant, so that a step's sample
points are evaluated in one call (:meth:`Integration.step_states`), not one search of the whole solution each.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import BDF, DOP853, LSODA, RK23, RK45, OdeSolution, Radau
from scipy.optimize import brentq

from .dense import Steps, at_instant, at_instants

METHODS = {"RK23": RK23, "RK45": RK45, "DOP853": DOP853, "Radau": Radau, "BDF": BDF, "LSODA": LSODA}
#: the tolerances solve_ivp gives brentq for an event's root
ROOT_TOL = 4 * np.finfo(float).eps
#: Integration.status of a segment that took the most steps it was allowed, and of one Ctrl-C stopped
STEP_LIMIT, INTERRUPTED = 2, 3


@dataclass
class Integration:
    """What :func:`integrate` returns, with the fields of solve_ivp's result that the engine reads.

    Attributes
    ----------
    t : ndarray
        The step ends, from ``t0`` to the last point (an event's root when one ended it).
    y : ndarray, shape (n, len(t))
    status : int
        0 reached ``t_stop``, 1 a terminal event, -1 the solver failed, :data:`STEP_LIMIT` ``max_steps`` steps
        taken, :data:`INTERRUPTED` a KeyboardInterrupt (Ctrl-C) came: the steps completed before it are kept.
    message : str
    event : (int, float, ndarray) or None
        The event function that ended the segment, its root and the state there.
    interpolants : list
        One dense output per step, ``interpolants[k]`` between ``t[k]`` and ``t[k + 1]``.
    """

    t: np.ndarray
    y: np.ndarray
    status: int
    message: str
    event: tuple | None
    interpolants: list = field(repr=False)
    alt_segment: bool = False
    #: the step the solver proposed after its last one (None for a solver that keeps none, or none taken)
    h_next: float | None = None

    def __post_init__(self):
        self._steps = self.t.copy()   # the step ends, which the engine's cuts of t leave as they were
        self._sol = None
        self._at = Steps(self._steps, self.interpolants, self.alt_segment)

    @property
    def sol(self) -> OdeSolution:
        """The dense output over all the steps taken (scipy's :class:`OdeSolution`), made on first use."""
        if self._sol is None:
            self._sol = OdeSolution(self._steps, self.interpolants, alt_segment=self.alt_segment)
        return self._sol

    @property
    def dense(self):
        """What a trace keeps of the segment's dense output: :attr:`sol`, or for a segment of one step that
        step's interpolant itself, which is all :attr:`sol` would call (the same values at any instant,
        without building an OdeSolution for each segment of a run with many events)."""
        return self.interpolants[0] if len(self.interpolants) == 1 else self.sol

    def at(self, t: float) -> np.ndarray:
        """The state at the instant ``t``, bit for bit as :attr:`sol` gives it, in fewer operations."""
        return self._at(t)

    def step_states(self, k: int, points) -> np.ndarray:
        """The states at the instants ``points`` of step ``k`` (from ``t[k]``), shape (len(points), n), in one
        call of that step's interpolant."""
        k = min(k, len(self.interpolants) - 1)
        return at_instants(self.interpolants[k], np.asarray(points, dtype=float))


def solver_class(method):
    """The OdeSolver class of a method name (or the class itself)."""
    return METHODS[method] if isinstance(method, str) else method


def integrate(fun, t0: float, y0, t_stop: float, events, options: dict, max_steps: int | None = None) -> Integration:
    """Integrate ``y' = fun(t, y)`` from ``t0`` to ``t_stop``, ending at the first root of a terminal event.

    Parameters
    ----------
    fun : callable ``fun(t, y)``
    events : list of callables ``event(t, y)``, each with ``direction`` (+1, -1, 0)
        All terminal: the segment ends at the earliest root in the first step where one changes sign.
    options : dict
        ``method`` and the solver's own options (rtol, atol, max_step, first_step).
    max_steps : int, optional
        Steps the segment may take: past them it ends where it is, with status :data:`STEP_LIMIT`.

    A KeyboardInterrupt during a step ends the segment at the last completed step (status
    :data:`INTERRUPTED`): a long segment keeps its progress, and the caller decides what to do.

    Returns
    -------
    Integration
    """
    options = dict(options)
    method = solver_class(options.pop("method", "RK45"))
    solver = method(fun, t0, y0, t_stop, vectorized=False, **options)
    ts, ys, interpolants = [t0], [solver.y.copy()], []
    direction = np.array([getattr(e, "direction", 0) for e in events], dtype=float)
    g = [event(t0, solver.y) for event in events]
    status, message, ended = None, "", None
    try:
        while status is None:
            if max_steps is not None and len(interpolants) >= max_steps:
                status, message = STEP_LIMIT, f"took max_steps={max_steps} steps"
                break
            message = solver.step()
            if solver.status == "failed":
                status = -1
                break
            t, y, dense, g, ended = _take_step(solver, events, direction, g)
            status = 1 if ended is not None else (0 if solver.status == "finished" else None)
            interpolants.append(dense)
            if len(ts) > 1 and ts[-1] == t:   # a root on the step's start: the step adds no point
                interpolants.pop()
            else:
                ts.append(t)
                ys.append(y)
    except KeyboardInterrupt:   # the steps taken so far are kept (the one under way is not)
        status, message, ended = INTERRUPTED, "interrupted (Ctrl-C)", None
        kept = min(len(ts), len(ys))   # the lists as they were after the last whole step
        del ts[kept:], ys[kept:], interpolants[kept - 1:]
    messages = {0: "The solver successfully reached the end of the integration interval.",
                1: "A termination event occurred."}
    h_next = getattr(solver, "h_abs", None) if interpolants else None
    return Integration(np.array(ts), np.vstack(ys).T, status, messages.get(status, message), ended, interpolants,
                       alt_segment=method in (BDF, LSODA), h_next=None if h_next is None else float(h_next))


def _take_step(solver, events, direction, g):
    """After ``solver.step()``: the step's end (an event's root when one ends it), its interpolant, the event
    functions' values there and ``(event, root, state)`` of the event that ended it (None if none)."""
    t_old, t, y = solver.t_old, solver.t, solver.y
    dense = solver.dense_output()
    if not events:
        return t, y, dense, g, None
    g_new = [event(t, y) for event in events]
    active = _active(g, g_new, direction)
    if not active:
        return t, y, dense, g_new, None
    at = at_instant(dense)
    # each root by its own event function alone (``alone``, where it has one: the others are not needed there)
    roots = [float(brentq(lambda tt, ev=getattr(events[i], "alone", events[i]): ev(tt, at(tt)), t_old, t,
                          xtol=ROOT_TOL, rtol=ROOT_TOL))
             for i in active]
    first = int(np.argsort(roots)[0]) if t > t_old else int(np.argsort(-np.asarray(roots))[0])
    t = roots[first]
    y = at(t)
    return t, y, dense, g_new, (active[first], t, np.asarray(y, dtype=float))


def _active(g, g_new, direction) -> list:
    """Indices of the event functions that change sign between ``g`` and ``g_new`` in their direction
    (solve_ivp's ``find_active_events``: a value reaching zero counts)."""
    found = []
    for i, (a, b) in enumerate(zip(g, g_new)):
        up, down = a <= 0 <= b, a >= 0 >= b
        d = direction[i]
        if (up and d > 0) or (down and d < 0) or ((up or down) and d == 0):
            found.append(i)
    return found
