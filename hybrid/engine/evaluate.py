"""How the run evaluates the model at a point: namespaces, compiled programs and their points, the flow,
the guards and the invariant.

:class:`Evaluation` is the part of a run (:class:`~hybrid.engine.run._Run`) that evaluates: the flow and the
watched guards by the mode's compiled programs (:mod:`hybrid.compiled`), the rest, and any point where a
program fails, the interpreted way with a namespace, whose errors name the function that failed
(:class:`UserFunctionError`).  The last few namespaces and points are kept, so that the flow and the guards
evaluated at one point share what was computed there.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ..points import Point, once
from ..model import Transition

#: namespaces (and points) kept for the points evaluated again (a step's end after DOP853's dense output)
KEPT_NAMESPACES = 8


class UserFunctionError(Exception):
    """An exception raised inside a model function, with where it happened and the instant of the evaluation
    (``t``: often a trial point of the solver's step, after the last accepted state)."""

    def __init__(self, where: str, error: Exception, t: float | None = None):
        self.where, self.error, self.t = where, error, t
        at = "" if t is None else f" (evaluated at t={t:.10g})"
        super().__init__(f"{where}: {type(error).__name__}: {error}{at}")


def _vector(value) -> np.ndarray:
    return np.asarray(value, dtype=float).reshape(-1)


def _call(function, ns, where: str, convert=None):
    """``function(ns)``, then ``convert`` of its value; any error of either is a :class:`UserFunctionError`
    naming ``where`` (a flow that returns an integer too large for a float, or a vector for a scalar, must
    end the run with a status, not a traceback)."""
    try:
        value = function(ns)
        return value if convert is None else convert(value)
    except UserFunctionError:
        raise
    except Exception as exc:  # a user's function may raise anything
        raise UserFunctionError(where, exc, getattr(ns, "t", None)) from exc


def _sign_value(value) -> float:
    """A guard's or an invariant's value as a float; a truth value (a Python function's condition, x > 1) is
    an error: true and false are 1 and 0, on one side of zero, and the solver sees no crossing between them."""
    if isinstance(value, (bool, np.bool_)):
        raise TypeError(f"gave {bool(value)}, a truth value; it must be a number whose sign the solver watches "
                        f"(x - 1, not x > 1)")
    return float(value)


def _signed(function, ns, where: str, what: str) -> float:
    """A guard's or an invariant's value, whose sign the solver watches: nan has no sign, so the solver would
    see no crossing there and lose the event (or the violation); it is an error."""
    value = _call(function, ns, where, _sign_value)
    if value != value:
        raise UserFunctionError(where, FloatingPointError(
            f"the {what} is nan: it must be a number wherever the solver evaluates it, in every state the "
            f"mode can reach within a step (±inf is allowed: it has a side)"), ns.t)
    return value


def _signs(values):
    """A program's guard values as floats, or None where the interpreted way must say what is wrong: a truth
    value (no sign to watch) or nan."""
    found = []
    for v in values:
        if type(v) is bool or isinstance(v, np.bool_):
            return None
        v = float(v)
        if v != v:
            return None
        found.append(v)
    return found


def _truths(values) -> list[bool]:
    """A program's conditions as truth values (an error for what has none, an array of several values: the
    interpreted way then says so)."""
    return [bool(v) for v in values]


def _kept(store: dict, key, d, make, *args):
    """``store[key]``'s value, else ``make(*args)`` kept there (the oldest dropped beyond KEPT_NAMESPACES);
    ``d``, the discrete values whose ``id`` is in ``key``, is held with it so that the id is not reused."""
    kept = store.get(key)
    if kept is not None and kept[0] is d:
        return kept[1]
    value = make(*args)
    if len(store) >= KEPT_NAMESPACES:
        del store[next(iter(store))]
    store[key] = (d, value)
    return value


class Evaluation:
    """The evaluation of the model at points of a run; the run sets ``model``, ``params``, ``mode``, ``d``,
    ``trace`` (for its cache), ``_kept_ns``, ``_kept_points``, ``_flow_programs`` and ``_state_index``."""

    # -- evaluation ----------------------------------------------------------
    def ns(self, t, x, mode=None, d=None):
        """The namespace at ``(t, x)`` in ``mode`` with discrete values ``d`` (the current ones by default).

        The last few are kept: the solver evaluates the flow at the end of each step and then every guard
        there (DOP853 evaluates the flow at three more points for its dense output in between), and the
        root checks evaluate several guards at one point, so these share one namespace, and each signal is
        computed once per point (the namespace caches what it computes)."""
        mode = mode or self.mode
        d = self.d if d is None else d
        x = np.asarray(x, dtype=float)
        return _kept(self._kept_ns, (mode, float(t), x.tobytes(), id(d)), d,
                     lambda: self.model.namespace(mode, t, x.copy(), d, self.params, self.trace.cache))   # its own x

    def _run_program(self, program, t: float, y, d=None, ns=None, namespace=None):
        """``program``'s values at ``(t, y)`` (discrete values ``d``, the current ones by default), giving it
        the point's namespace (``ns`` when the caller has it, or ``namespace()`` makes it, on the program's
        first request) and :class:`~hybrid.points.Point` (made for a program that may read it, and kept like
        the namespaces, so that the flow and the guards at one point share what was computed there)."""
        d = self.d if d is None else d
        x = y.tolist()
        if program.pure:
            return program.function(t, x, self.params, d, None, None)
        mode = self.mode if ns is None else ns.mode.name
        point = None
        if program.reads_point:   # made now rather than on request: fewer functions made per evaluation
            found = _kept(self._kept_points, (mode, t, y.tobytes(), id(d)), d, Point, t, x, self.params, d,
                          self.trace.cache, self._state_index)
            point = (lambda: found)
        if not program.reads_namespace:
            namespace = None
        elif ns is not None:
            namespace = (lambda: ns)
        else:
            namespace = once(namespace or (lambda: self.ns(t, y, d=d)))
        return program.function(t, x, self.params, d, namespace, point)

    def flow(self, t, y):
        """The derivative at ``(t, y)`` in the current mode: by the mode's compiled program, or the interpreted
        way (:meth:`flow_interpreted`) where the program raises or gives a value that is not a finite number,
        so that errors are reported as the interpreted way reports them."""
        program = self._flow_programs.get(self.mode, False)
        if program is False:
            program = self._flow_programs[self.mode] = self.model.program(("flow", self.mode), self.mode, None)
        if program is not None:
            t = float(t)
            try:
                values = [float(v) for v in self._run_program(program, t, y)]
            except Exception:   # noqa: BLE001 - the interpreted way says what it was
                values = None
            if values is not None and all(map(math.isfinite, values)):
                return np.array(values)
        return self.flow_interpreted(t, y)

    def flow_interpreted(self, t, y):
        mode = self.model.modes[self.mode]
        ns = self.ns(t, y)
        if isinstance(mode.flow, Mapping):
            out = np.zeros(len(self.model.states))
            for i, state in enumerate(self.model.states):
                fn = mode.flow.get(state)
                if fn is not None:
                    out[i] = _call(fn, ns, f"mode {mode.name!r} flow of {state!r}", float)
        else:
            out = _call(mode.flow, ns, f"mode {mode.name!r} flow", _vector)
            if out.shape != (len(self.model.states),):
                raise UserFunctionError(f"mode {mode.name!r} flow",
                                        ValueError(f"returned {out.size} values for {len(self.model.states)} states"), t)
        if not np.isfinite(out).all():   # the method: np.all dispatches through Python at every evaluation
            bad = [s for s, v in zip(self.model.states, out) if not np.isfinite(v)]
            raise UserFunctionError(f"mode {mode.name!r} flow", FloatingPointError(f"non-finite derivative of {bad}"), t)
        return out

    def watched_values(self, guards, invariant: bool):
        """A function ``values(t, y)``: the values of ``guards`` (then of the mode's invariant when
        ``invariant``) at a point, each a float whose sign the solver watches, by the mode's compiled program
        (evaluated once per point, however many event functions ask), or the interpreted way where it fails."""
        mode = self.model.modes[self.mode]
        key = ("watched", self.mode, tuple(tr.name for tr in guards), invariant)
        targets = [tr.guard for tr in guards] + ([mode.invariant] if invariant else [])
        program = self.model.program(key, self.mode, targets)
        memo: dict = {}   # {(t, y's bytes): values} of the last point (the event functions ask in turn)

        def interpreted(t, y):
            ns = self.ns(t, y)
            values = [self._guard_interpreted(tr, ns) for tr in guards]
            return values + ([self.invariant(mode, ns)] if invariant else [])

        def values(t, y):
            t = float(t)
            key = (t, y.tobytes())
            found = memo.get(key)
            if found is not None:
                return found
            found = self._program_signs(program, t, y)
            if found is None:
                found = interpreted(t, y)
            memo.clear()
            memo[key] = found
            return found

        def columns_at(ts, states):
            """The values at the points ``ts`` (states one row each) in one call, a list per guard (then the
            invariant), where the program allows it; None otherwise, or where one is nan (the interpreted way
            then reports it)."""
            columns = (None if program is None else
                       program.columns_at(ts, states, self.params, self.d, self.trace.cache, self._state_index))
            if columns is None or any(any(map(math.isnan, column)) for column in columns):
                return None
            return columns

        values.columns_at = columns_at
        values.exact = program is not None and program.exact   # columns_at gives the values to the bit
        values.alone = self._alone(guards, targets, values)
        return values

    def _program_signs(self, program, t: float, y):
        """``program``'s values at ``(t, y)`` as :func:`_signs` gives them: None where there is no program, it
        raises, or a value has no sign (the interpreted way then says what it was)."""
        if program is None:
            return None
        try:
            return _signs(self._run_program(program, t, y))
        except Exception:   # noqa: BLE001 - the interpreted way says what it was
            return None

    def _alone(self, guards, targets, values):
        """A function ``alone(index, t, y)``: value ``index`` of ``values`` (:meth:`watched_values`) alone, by a
        program of that guard (or invariant) only, made on first use: a root search asks for one value at a
        dozen points where no other is needed; where that program gives no sign, ``values`` says what it is."""
        singles: dict = {}   # {index: the program of that value alone}
        mode = self.mode

        def alone(index: int, t, y):
            single = singles.get(index, False)
            if single is False:
                name = guards[index].name if index < len(guards) else None
                single = singles[index] = self.model.program(("watched one", mode, name), mode, [targets[index]])
            found = self._program_signs(single, float(t), y)
            return found[0] if found is not None else values(t, y)[index]
        return alone

    def _program_at(self, program, ns):
        """``program``'s values at the point of namespace ``ns`` (:meth:`_run_program` given that namespace)."""
        return self._run_program(program, ns.t, np.asarray(ns.x, dtype=float), ns.discrete, ns)

    def _of_mode(self, kind: str, ns, convert):
        """``{id(transition): value}`` of the ``kind`` (``"when"`` or ``"guard"``) of every transition out of
        ``ns``'s mode that has one, at ``ns``, in one call of a compiled program (kept for the last namespace
        asked); None where it cannot be made or fails there (the caller then evaluates the interpreted way,
        which reports the error of the transition it asks for, not another's)."""
        kept = self._at_namespace.get((kind, id(ns)))
        if kept is not None and kept[0] is ns:
            return kept[1]
        found = None
        if ns.mode is not None:
            transitions, program = self._mode_program(kind, ns.mode.name)
            if program is not None:
                try:
                    values = convert(self._program_at(program, ns))
                except Exception:   # noqa: BLE001 - the interpreted way says what it was
                    values = None
                if values is not None:
                    found = dict(zip(transitions, values))
        if len(self._at_namespace) >= 2 * KEPT_NAMESPACES:
            del self._at_namespace[next(iter(self._at_namespace))]
        self._at_namespace[(kind, id(ns))] = (ns, found)   # ns held with it, so that its id is not reused
        return found

    def _mode_program(self, kind: str, mode: str) -> tuple:
        """``(ids of the transitions out of mode with a kind, their program)``, made once."""
        key = (kind, mode)
        made = self._mode_programs.get(key)
        if made is None:
            transitions = [tr for tr in self.model.outgoing(mode) if getattr(tr, kind) is not None]
            program = self.model.program(key, mode, [getattr(tr, kind) for tr in transitions])
            made = self._mode_programs[key] = ([id(tr) for tr in transitions], program)
        return made

    def reset_values(self, tr: Transition, ns, t: float, x) -> dict:
        """The values ``tr``'s reset (a mapping of expressions) assigns at ``(t, x)`` in the current mode, ``ns()``
        giving the namespace there: by one compiled program, or the interpreted way where it fails, which names
        the assignment that failed."""
        program = self.model.program(("reset", id(tr)), tr.source, list(tr.reset.values()))
        if program is not None:
            try:
                return dict(zip(tr.reset, self._run_program(program, float(t), np.asarray(x, dtype=float),
                                                            namespace=ns)))
            except Exception:   # noqa: BLE001 - the interpreted way says what it was
                pass
        point = ns()
        return {name: _call(fn, point, f"transition {tr.name!r} reset of {name!r}")
                for name, fn in tr.reset.items()}

    def guards_at(self, guards, t: float, x, d) -> list[float]:
        """The values of ``guards`` (transitions of the current mode) at ``(t, x)`` with discrete values ``d``, in
        one call of the mode's compiled program (a Python function's work at the point done once for all), or
        the interpreted way where it fails, which reports the error."""
        t, x = float(t), np.asarray(x, dtype=float)
        key = ("watched", self.mode, tuple(tr.name for tr in guards), False)
        program = self.model.program(key, self.mode, [tr.guard for tr in guards])
        if program is not None:
            try:
                found = _signs(self._run_program(program, t, x, d))   # the point shared with the root's
            except Exception:   # noqa: BLE001 - the interpreted way says what it was
                found = None
            if found is not None:
                return found
        ns = self.ns(t, x, d=d)
        return [self._guard_interpreted(tr, ns) for tr in guards]

    def guard(self, tr: Transition, ns) -> float:
        """``tr``'s guard at ``ns``, from the values of all the guards of its mode at that point (one compiled
        program), or the interpreted way."""
        found = self._of_mode("guard", ns, _signs)
        value = None if found is None else found.get(id(tr))
        return self._guard_interpreted(tr, ns) if value is None else value

    def _guard_interpreted(self, tr: Transition, ns) -> float:
        return _signed(tr.guard, ns, f"transition {tr.name!r} guard", "guard")

    def invariant(self, mode, ns) -> float:
        return _signed(mode.invariant, ns, f"mode {mode.name!r} invariant", "invariant")

    def enabled_among(self, transitions, ns) -> list[Transition]:
        """Those of ``transitions`` (out of ``ns``'s mode) whose ``when`` holds at ``ns``, in their order: what
        :meth:`enabled` says of each, with the mode's conditions looked up once (a clock's tick asks this of
        every transition of its mode, two or three times)."""
        found = self._of_mode("when", ns, _truths)
        kept = []
        for tr in transitions:
            if tr.when is not None:
                value = None if found is None else found.get(id(tr))
                if value is None:
                    value = _call(tr.when, ns, f"transition {tr.name!r} when", bool)
                if not value:
                    continue
            kept.append(tr)
        return kept

    def enabled(self, tr: Transition, ns) -> bool:
        """Does ``tr``'s ``when`` hold at ``ns`` (from the conditions of all the transitions of its mode at that
        point, one compiled program, or the interpreted way)?"""
        return bool(self.enabled_among([tr], ns))
