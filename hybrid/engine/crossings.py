"""Where a segment's guards cross: what the solver's sign checks at its step ends cannot see.

The solver compares each event function's signs at the ends of its steps only; :class:`Crossings`, a part of
the run (:class:`~hybrid.engine.run._Run`), looks inside the steps (a guard crossing zero twice within one
step, an invariant dipping below zero and back, a re-armed guard's excursion within the first step), moves a
root past a guard's jump, tells which guards cross together at an instant and whether a clock due there
outranks them, and makes the event functions the solver watches.  The search itself is in :mod:`.search`,
as pure functions.
"""

from __future__ import annotations

import math

import numpy as np

from ..model import Transition
from . import search

#: the value an event function gives for a guard exactly on zero, on its firing side (an invariant: on its
#: holding side); the solver sees a crossing only between the two sides, never 0 -> 0 (docs/framework.md)
ON_ZERO = 1e-300


def _rank(tr: Transition) -> tuple:
    """The order in which transitions due at one instant win (:func:`search.rank`)."""
    return search.rank(tr.priority, tr.order)


class Crossings:
    """The crossing checks of a run; the run sets ``guard_tol``, ``simultaneous_tol``, ``guard_samples`` and
    ``guard_spacing`` and gives ``next_tick`` and ``_side``."""

    def _outranking_tick(self, clocks, triggered, t_start: float, t_s: float, t_stop: float, t_tick: float):
        """A clock due on the tick that ends the segment, when the guards in ``triggered`` (best first) cross
        within ``simultaneous_tol`` of it and the clock outranks them all (higher ``priority``, or the same and
        declared first); None otherwise.  Without this a guard crossing on a tick always fired first, whatever
        the priorities said."""
        if not triggered or t_stop != t_tick or t_tick - t_s > self.simultaneous_tol * max(1.0, abs(t_tick)):
            return None
        due = [c for c in clocks if self.next_tick(c, t_start) == t_tick]
        if not due:
            return None
        best = min(due, key=_rank)
        return best if _rank(best) < _rank(triggered[0]) else None

    def _past_jump(self, tr: Transition, guard, t_root: float) -> float:
        """The first instant at or after ``t_root`` where ``tr``'s guard is on its firing side.

        For a continuous guard the root finder's point already is (within
        ``guard_tol`` of zero).  A guard that jumps (a model function with a
        discontinuity, such as a sensor whose reading appears) may be located
        just before its jump; the reset would then see the value before it,
        change nothing, and the same crossing would be found again at once.
        Here the instant is moved past the jump by bisection, within
        ``simultaneous_tol``; a guard still on the far side there is left
        as located.
        """
        def side(t):
            return self._side(tr, guard(t))

        if tr.direction == 0:
            return t_root
        return search.past_jump(side, t_root, self.simultaneous_tol * max(1.0, abs(t_root)))

    def _first_step_crossing(self, guards, neutral, sol, t_start, values):
        """A crossing of a re-armed guard hidden inside the first solver step.

        A guard that starts on zero is given a value on its firing side at
        ``t_start`` (see :meth:`_event_function`), so the solver only sees a
        crossing once the guard has been on the other side at a step end.
        When the whole excursion fits in the first step, look inside it.
        """
        if not any(neutral) or len(sol.t) < 2:
            return None
        t1 = float(sol.t[1])
        samples = np.linspace(t_start, t1, 17)[1:]
        states = sol.step_states(0, samples)   # all in the first step, in one call of its interpolant
        best = None
        for index, (tr, is_neutral) in enumerate(zip(guards, neutral)):
            if not is_neutral:
                continue
            tol = self.guard_tol
            seen = [values(ti, xi)[index] for ti, xi in zip(samples.tolist(), states)]
            k = search.return_after_leaving(seen, tr.direction, tol)
            if k is not None:
                one = getattr(values, "alone", None)   # the guard alone at the search's points, where it can be
                value = ((lambda tt, i=index: one(i, tt, sol.at(tt))) if one is not None else
                         (lambda tt, i=index: values(tt, sol.at(tt))[i]))
                root = search.root(value, samples[k - 1], samples[k])
                if best is None or root < best[1]:
                    best = (index, root)
        return best

    def _crossing_inside_steps(self, events, neutral, sol, t_start: float, t_limit: float, columns_at=None,
                               cutoff: float = math.inf, exact: bool = False):
        """The first crossing, in its direction, of one of the segment's event functions (the watched
        guards, then the invariant) between two points ``guard_samples`` apart inside the solver's steps (and
        at most ``guard_spacing`` apart) up to ``t_limit``: ``(index of the event function, instant)`` or None.

        The solver compares each event function's signs at the ends of its steps only, so a guard that
        crosses zero twice within one step (it varies faster than the flow, which sets the step) is not
        seen there, nor an invariant that dips below zero and comes back; here each step is checked at
        ``guard_samples`` points between its ends.  A re-armed guard (on zero at ``t_start``) counts only
        once it has left zero.  A crossing in a bracket that starts at ``cutoff`` or later (the solver's own
        root, within ``simultaneous_tol``, which the caller keeps) is given the bracket's start, not
        searched.  ``columns_at(points, states)``: the guards' values at a step's points in one call, a list
        per guard, or None (then each event function is asked point by point); ``exact``: its finite values are
        those of the event functions to the bit (arithmetic alone), so a crossing it shows is not looked for
        again point by point."""
        if (self.guard_samples <= 0 and self.guard_spacing == math.inf) or not events:
            return None
        ends = [float(t) for t in sol.t if t < t_limit] + [t_limit]
        armed = [not n for n in neutral]   # a re-armed guard counts once it is further than guard_tol from zero
        at_end: dict = {}                  # each event function's value at the end of the step before
        for step, (a, b) in enumerate(zip(ends[:-1], ends[1:])):
            if not b > a:
                continue
            count = search.points_in_step(b - a, self.guard_samples, self.guard_spacing)
            if count == 2:   # a step within guard_spacing and no guard_samples: its ends are the solver's to check
                at_end.clear()
                continue
            times = search.sample_points(a, b, count)
            points = np.array(times)
            states = sol.step_states(step, points)   # the step's points in one call of its interpolant
            # and the guards there in one call, where they allow it: each event function's values as it gives them
            columns = columns_at(points, states) if columns_at is not None else None
            best = None
            for index, event in enumerate(events):
                column = None if columns is None else columns[event.slot]
                k, values = self._event_in_step(index, event, times, states, column, at_end, armed, t_start, exact)
                if k is not None:
                    root = self._root_before(event, sol, times[k], times[k + 1], values[k], cutoff)
                    if best is None or root < best[1]:
                        best = (index, root)
            if best is not None:
                return best
        return None

    def _event_in_step(self, index: int, event, times, states, column, at_end: dict, armed: list, t_start: float,
                       exact: bool) -> tuple:
        """Event function ``index`` at a step's points ``times`` (``states``; ``column``: its values there over
        arrays, or None): ``(k, values)``, ``k`` the first pair across which it crosses (None: none) and
        ``values`` what it gives there as the root search reads it; ``armed[index]`` and ``at_end[index]`` (its
        value at the step's end) brought up to date."""
        if column is not None:
            values = search.seen_values(event, times, column)
            if index in at_end:
                values[0] = at_end[index]
        else:
            start = at_end[index] if index in at_end else event(times[0], states[0])
            values = [start] + [event(t, x) for t, x in zip(times[1:], states[1:])]
        if index not in at_end and times[0] > t_start:   # after steps left to the solver: armed if off zero now
            armed[index] = armed[index] or abs(values[0]) > self.guard_tol
        was_armed = armed[index]
        k, armed[index] = search.first_crossing(values, event.direction, armed[index], self.guard_tol)
        if k is not None and column is not None:
            # the values over arrays only point at the crossing: the root search evaluates point by point, whose
            # values may differ in the last bits, so the crossing is found again with those (and with the step's
            # own first value, not the last one of the step before)
            if exact and all(map(math.isfinite, column)):   # those values, without evaluating again
                values = search.seen_values(event, times, column)
            else:
                values = [event(t, x) for t, x in zip(times, states)]
            k, armed[index] = search.first_crossing(values, event.direction, was_armed, self.guard_tol)
        at_end[index] = values[-1]
        return k, values

    @staticmethod
    def _root_before(event, sol, a: float, b: float, value_a: float, cutoff: float) -> float:
        """The root of ``event`` in the bracket ``[a, b]`` found by the checks inside the steps, where it is
        earlier than ``cutoff``; ``cutoff`` (or ``a`` when it is later) where it is not: from ``cutoff`` on the
        caller keeps the solver's own root, so a root there is not sought (the bracket that ends on the
        solver's root would otherwise be searched a second time at every event)."""
        if a >= cutoff:
            return a
        if b > cutoff:
            if not search.changes_sign(value_a, event(cutoff, sol.at(cutoff)), event.direction):
                return cutoff
            b = cutoff
        one = getattr(event, "alone", event)
        return search.root(lambda tt: one(tt, sol.at(tt)), a, b)

    def _event_function(self, values, index: int, direction: int, t_start: float, neutral: bool):
        """Guard ``index`` of ``values`` (:meth:`watched_values`) as the solver sees it, watched in ``direction`` (+1 rising, -1 falling; an 'either'
        guard has one of each).

        Zero counts as the firing side: the function is never exactly zero, an exact zero of the guard is
        given a tiny value on that side.  A guard that reaches zero from the other side and stays there (a
        saturation, a clipped signal, a frozen state) fires on arriving, at the first instant it is zero; one
        that sits on zero fires at no instant of it (without this the solver, which counts 0 -> 0 between its
        steps as a crossing, fired it at every step), nor on leaving zero.  A guard on zero at the start
        (re-armed) is on its firing side there too, so it fires only after really crossing back.
        """
        on_zero = direction * ON_ZERO

        def seen(value_at):   # the solver's view of a guard's value: on_zero at a re-armed start and for 0
            def view(t, y):
                if neutral and t == t_start:
                    return on_zero
                value = value_at(t, y)
                return value if value != 0.0 else on_zero
            return view

        event = seen(lambda t, y: values(t, y)[index])
        event.terminal, event.direction = True, direction
        event.slot, event.on_zero, event.neutral, event.t_start = index, on_zero, neutral, t_start
        one = getattr(values, "alone", None)
        if one is not None:   # the same function, evaluating this guard only: what the root searches call
            event.alone = seen(lambda t, y: one(index, t, y))
        return event

    @staticmethod
    def _invariant_function(values, slot: int, t_start: float):
        """The mode's invariant, value ``slot`` of ``values``, as the solver watches it: falling, zero still
        holding it."""
        def invariant(t, y):
            value = values(t, y)[slot]
            return value if value != 0.0 else ON_ZERO   # zero still holds the invariant
        invariant.terminal, invariant.direction = True, -1
        invariant.slot, invariant.on_zero, invariant.neutral, invariant.t_start = slot, ON_ZERO, False, t_start
        return invariant

    def _crosses(self, tr: Transition, guard, t_s: float, t_start: float) -> bool:
        """Does ``tr``'s guard cross zero, in its direction, within tolerance of ``t_s``?"""
        tau = self.simultaneous_tol * max(1.0, abs(t_s))
        a, b = max(t_start, t_s - tau), t_s + tau
        ga = guard(a)
        if a == t_start and abs(ga) <= self.guard_tol:
            return False  # re-armed guards do not trigger at the start instant
        gb = guard(b)
        return search.crossed(ga, gb, tr.direction)
