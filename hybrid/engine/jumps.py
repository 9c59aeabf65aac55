"""What a firing does to the state: a transition's reset, the entry into a task mode (κ, ė*), and the
guards a self-loop's reset carries across or onto their boundary (docs/framework.md, "Jumps").

A mixin of the run (:class:`hybrid.engine.run._Run`), which gives ``model``, ``d``, ``watched``,
``guard_tol``, ``ns``, ``flow``, ``guard``, ``guards_at``, ``enabled`` and ``reset_values``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .. import tasks, vectors
from ..model import Transition, cast_like
from . import search
from .evaluate import UserFunctionError, _call


class Jumps:
    """A transition's reset and task entry, and what a self-loop's reset does to the mode's other guards."""

    def apply_reset(self, tr: Transition, t: float, x_minus: np.ndarray):
        def ns():   # made only where the reset reads it (a reset of expressions alone does not)
            return self.ns(t, x_minus, mode=tr.source)
        if isinstance(tr.reset, Mapping):
            values = self.reset_values(tr, ns, t, x_minus)
        else:
            values = _call(tr.reset, ns(), f"transition {tr.name!r} reset")
            if not isinstance(values, Mapping):
                raise UserFunctionError(f"transition {tr.name!r} reset",
                                        TypeError("a reset function must return a dict of new values"))
        if self.model.vectors and any(name in self.model.vectors for name in values):
            try:
                values = vectors.expand_results(values, self.model.vectors)
            except (TypeError, ValueError) as exc:
                raise UserFunctionError(f"transition {tr.name!r} reset", exc) from exc
        for name in values:
            if name not in self.model.states and name not in self.model.discrete:
                raise UserFunctionError(f"transition {tr.name!r} reset",
                                        KeyError(f"{name!r} is neither a state nor a discrete variable"))
        return self._assigned(values, x_minus, dict(self.d), f"transition {tr.name!r} reset")

    def _assigned(self, values: Mapping, x, d: dict, where: str):
        """``(x, d)`` with ``values`` assigned (each given its variable's type, ``cast_like``), as new objects;
        an error names ``where`` and the variable, or the state that is not finite."""
        x, d = x.copy(), dict(d)
        for name, value in values.items():
            try:
                if name in self.model.states:
                    x[self.model.state_index(name)] = float(value)
                else:
                    d[name] = cast_like(self.model.discrete[name], value, name)
            except (TypeError, ValueError, OverflowError) as exc:
                raise UserFunctionError(f"{where} of {name!r}", exc) from exc
        if not np.isfinite(x).all():   # the method: np.all dispatches through Python
            raise UserFunctionError(where, FloatingPointError("non-finite state"))
        return x, d

    def control_at(self, ns, where: str) -> np.ndarray:
        """The control (the output the model's tasks define) at ``ns``: q̇(t_s-) of a switch."""
        return _call(lambda n: np.asarray(n[self.model.control.output], dtype=float).reshape(-1), ns,
                     f"{where}: the control {self.model.control.output!r} before the switch")

    def enter_task(self, mode: str, t: float, q_minus: np.ndarray, x_plus: np.ndarray, d_plus: dict):
        """The state and discrete values after a switch into task mode ``mode`` at ``t``: ``t_s`` and κ (eq 27),
        or ``ė*`` (eq 25), set from ``q_minus`` and the task after the reset (:func:`hybrid.tasks.entry_values`)."""
        ns = self.ns(t, x_plus, mode=mode, d=d_plus)
        where = f"mode {mode!r} task"
        values = _call(lambda n: tasks.entry_values(self.model.modes[mode].task, q_minus, n, t), ns, where)
        return self._assigned(values, x_plus, d_plus, where)

    def _jumped(self, tr: Transition, before, after) -> tuple[set[str], dict]:
        """Watched guards of a self-loop's mode that the reset carried from strictly outside their firing
        region: (the names of those it carried strictly inside, {name: (transition, the guard's sign before, its
        value after)} of those it put onto zero or within ``guard_tol`` past it) — :func:`search.reset_jumps`
        on the guards' values at ``before`` and ``after``.  A jump inside is a crossing like any other: the
        guard is then no longer watched, and the urgency rule fires it at this instant; a jump onto the boundary
        (a state reset to the threshold itself) is half a crossing, which :meth:`fire` completes when the flow
        then moves the guard inwards."""
        if not self.watched:
            return set(), {}
        others = [other for other in self.model.outgoing(tr.source)
                  if other.name != tr.name and other.name in self.watched and other.guard is not None]
        others = self.enabled_among(self.enabled_among(others, before), after)
        if not others:
            return set(), {}
        g0 = self.guards_at(others, before.t, before.x, before.discrete)
        g1 = self.guards_at(others, after.t, after.x, after.discrete)
        crossed, landed = search.reset_jumps([other.direction for other in others], g0, g1, self.guard_tol)
        return ({others[i].name for i in crossed},
                {others[i].name: (others[i], came_from, g) for i, (came_from, g) in landed.items()})

    def _ahead(self, tr: Transition, t: float, x) -> float:
        """``tr``'s guard one short Euler step of the current mode's flow after ``(t, x)``."""
        h = 1e-7 * max(1.0, abs(t))
        return self.guard(tr, self.ns(t + h, x + h * self.flow(t, x)))

    def _moved_off_by_reset(self, tr: Transition, before, after) -> bool:
        """Did a self-loop's reset move its own guard off its root, strictly to the non-firing side (a
        threshold raised, as in x - (2 - 0.5**n) with n + 1)?  Its value is then no residual of the root."""
        if tr.guard is None or tr.direction == 0:
            return False
        g0, g1 = self.guard(tr, before), self.guard(tr, after)
        return g1 * tr.direction < 0 and abs(g1) > 2 * abs(g0)
