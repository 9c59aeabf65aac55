"""A trace's quantities at many instants at once: state rates from the dense output and expressions over
arrays.

:meth:`hybrid.Trace.sample` evaluates a model at one instant after another, which is what a model function
written for one point needs.  A post-processing pass over thousands of instants (a 10 ms grid over a
two-minute run) can instead take each segment's instants together: within a segment the mode and the
discrete values are fixed, so an expression whose conditions read only those is an elementwise formula of
the states and of ``t``.  Everything here either gives the value :meth:`~hybrid.Trace.sample` would give
(to rounding) or says it cannot (:class:`NotVectorized`), so that a caller falls back to the point-wise way.
"""

from __future__ import annotations

import ast
import copy
import weakref
from typing import Iterator, Mapping

import numpy as np

from .expressions import _GLOBALS, Expression

#: the step (s) of the central differences of :func:`rates`: the rounding error of the states (~1e-16 of
#: |x|) divided by it and its truncation error (~h² |x'''|) are both near 1e-10 for states of order 10
RATE_STEP = 1e-5


class NotVectorized(Exception):
    """The quantity cannot be evaluated over arrays (a model function that takes one point, a condition
    that reads a state, ``float(...)``): evaluate it point by point instead."""


def blocks(trace, times, found=None) -> Iterator[tuple]:
    """``(segment, index, t, states)`` for each segment in force at some of ``times``: the positions of its
    instants in ``times``, those instants and the states there (``found``: what :meth:`hybrid.Trace.states_at`
    returned for ``times``, when the caller has it already)."""
    times = np.asarray(times, dtype=float).reshape(-1)
    segments, states = trace.states_at(times) if found is None else found
    ids = np.fromiter((id(seg) for seg in segments), dtype=np.int64, count=len(segments))
    order = np.argsort(ids, kind="stable")
    for group in np.split(order, np.flatnonzero(np.diff(ids[order])) + 1):
        if group.size:
            group = np.sort(group)
            yield segments[group[0]], group, times[group], states[group]


def rates(segment, t: np.ndarray) -> np.ndarray:
    """``dx/dt`` at the instants ``t`` of ``segment`` by differences of its dense output, central inside it and
    one-sided (second order) within ``RATE_STEP`` of its ends, so that a rate never reads the state across an
    event; a row of nan where the segment is too short to difference (shorter than ``4 * RATE_STEP``, or an
    instant with no dense output: the last state of a run)."""
    t = np.asarray(t, dtype=float)
    width = segment.x.shape[1]
    h = RATE_STEP
    if segment.solution is None or segment.t1 - segment.t0 < 4 * h:
        return np.full((t.size, width), np.nan)
    side = np.where(t - h < segment.t0, 1.0, np.where(t + h > segment.t1, -1.0, 0.0))
    central = side == 0.0
    # central: (f(t+h) - f(t-h)) / 2h; one-sided towards the segment's inside: (-3 f0 + 4 f1 - f2) / 2h
    out = np.empty((t.size, width))
    if central.any():
        tc = t[central]
        out[central] = (segment.at_many(tc + h) - segment.at_many(tc - h)) / (2 * h)
    one = ~central
    if one.any():
        to, s = t[one], side[one][:, None]
        f0, f1, f2 = (segment.at_many(to + k * side[one] * h) for k in range(3))
        out[one] = s * (-3.0 * f0 + 4.0 * f1 - f2) / (2 * h)
    return out


def _elementwise(python, numpy_pick):
    """``min``/``max`` of an expression over arrays: Python's choice (the first argument unless a later one
    is strictly smaller/larger, nan included) made element by element."""
    def pick(*args):
        if len(args) == 1:
            return python(args[0])
        if not any(isinstance(a, np.ndarray) for a in args):
            return python(*args)
        best = args[0]
        for other in args[1:]:
            best = np.where(numpy_pick(other, best), other, best)
        return best
    return pick


def _refuse(name):
    def refuse(*args):
        if any(isinstance(a, np.ndarray) and a.ndim for a in args):
            raise NotVectorized(f"{name}() of an array")
        return _GLOBALS[name](*args)
    return refuse


def _solve(a, b):
    """``solve`` of a stack of systems (a matrix and a vector per instant), else the expressions' own."""
    if np.ndim(a) == 3:
        return np.linalg.solve(a, np.broadcast_to(b, a.shape[:2])[..., None])[..., 0]
    return _GLOBALS["solve"](a, b)


def _if(test, body, orelse):
    """``body if test else orelse`` element by element (both branches computed: a branch that fails makes the
    expression one to evaluate point by point)."""
    return np.where(test, body, orelse) if np.ndim(test) else (body if test else orelse)


def _and(*values):
    """Python's ``a and b``, element by element: the first falsy operand, else the last."""
    result = values[-1]
    for value in reversed(values[:-1]):
        result = np.where(value, result, value) if np.ndim(value) else (result if value else value)
    return result


def _or(*values):
    """Python's ``a or b``, element by element: the first truthy operand, else the last."""
    result = values[-1]
    for value in reversed(values[:-1]):
        result = np.where(value, value, result) if np.ndim(value) else (value if value else result)
    return result


class _Elementwise(ast.NodeTransformer):
    """An expression's checked tree with its branches and conditions made elementwise: ``a if c else b``,
    ``and``, ``or``, ``not`` and chained comparisons ``a < b < c`` become calls that choose per element."""

    def visit_IfExp(self, node):
        self.generic_visit(node)
        return ast.copy_location(ast.Call(ast.Name("_if", ast.Load()), [node.test, node.body, node.orelse], []), node)

    def visit_BoolOp(self, node):
        self.generic_visit(node)
        name = "_and" if isinstance(node.op, ast.And) else "_or"
        return ast.copy_location(ast.Call(ast.Name(name, ast.Load()), node.values, []), node)

    def visit_UnaryOp(self, node):
        self.generic_visit(node)
        if isinstance(node.op, ast.Not):
            return ast.copy_location(ast.Call(ast.Name("_not", ast.Load()), [node.operand], []), node)
        return node

    def visit_Compare(self, node):
        self.generic_visit(node)
        if len(node.ops) == 1:
            return node
        operands = [node.left, *node.comparators]
        pairs = [ast.Compare(a, [op], [b]) for a, op, b in zip(operands, node.ops, operands[1:])]
        return ast.copy_location(ast.Call(ast.Name("_and", ast.Load()), pairs, []), node)


#: each expression's code over arrays, kept while the expression lives (a model loaded again makes new ones)
_CODES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _code(expression: Expression):
    """The code of ``expression`` over arrays, made once from its checked tree (never from text)."""
    code = _CODES.get(expression)
    if code is None:
        tree = ast.fix_missing_locations(_Elementwise().visit(copy.deepcopy(expression.tree)))
        code = _CODES[expression] = compile(tree, "<expression over arrays>", "eval")
    return code


_ARRAY_GLOBALS = {**_GLOBALS, "min": _elementwise(min, np.less), "max": _elementwise(max, np.greater),
                  "clip": np.clip, "solve": _solve, "_if": _if, "_and": _and, "_or": _or, "_not": np.logical_not,
                  **{name: _refuse(name) for name in ("float", "int", "bool")}}


class _Columns(dict):
    """The names an expression reads within one segment: parameters, discrete values, states (columns of
    ``states``), ``t`` (an array) and ``given`` arrays; signals and the mode's outputs written as expressions
    are evaluated over the arrays on first use (the order of lookup of :class:`hybrid.namespace.Namespace`)."""

    def __init__(self, trace, segment, t, states, given: Mapping):
        automaton = trace.automaton
        self.automaton, self.mode = automaton, automaton.modes[segment.mode]
        dict.__init__(self, trace.params)
        dict.update(self, segment.discrete)
        # one row per instant, a column each: a number per instant is (n, 1), a vector (n, k), and a
        # constant keeps its own shape, so the three cannot be mistaken for one another
        dict.update(self, {name: states[:, i:i + 1] for i, name in enumerate(automaton.states)})
        dict.__setitem__(self, "t", t[:, None])
        self._given, self._n = dict(given), len(t)
        self._pending: set = set()

    def __missing__(self, name):
        if name in self._given:   # a caller's array, or a function of no arguments that makes it on first use
            value = self._given.pop(name)
            value = np.asarray(value() if callable(value) else value, dtype=float)
            if value.ndim == 1:   # a number per instant: a column
                value = value.reshape(self._n, 1)
            dict.__setitem__(self, name, value)
            return value
        function = self.mode.outputs.get(name)
        if function is None:
            function = self.automaton.signals.get(name)
        if function is None:
            raise KeyError(name)
        if not isinstance(function, Expression):
            raise NotVectorized(f"{name!r} is a model function, evaluated at one point at a time")
        if name in self._pending:
            raise NotVectorized(f"signal {name!r} depends on itself")
        self._pending.add(name)
        try:
            value = evaluate_in(self, function)
        finally:
            self._pending.discard(name)
        dict.__setitem__(self, name, value)
        return value


def evaluate_in(columns: _Columns, expression: Expression):
    try:
        with np.errstate(all="ignore"):   # a branch not taken may divide by zero where it is not taken
            return eval(_code(expression), _ARRAY_GLOBALS, columns)  # noqa: S307 - from the checked tree
    except NotVectorized:
        raise
    except (ValueError, TypeError) as exc:   # a condition on an array ('truth value ... ambiguous'), ...
        raise NotVectorized(f"{expression.source!r}: {exc}") from None


def evaluate(trace, segment, names, t, states, given: Mapping | None = None) -> dict:
    """``{name: array over t}`` for signals or outputs ``names`` of the mode of ``segment`` at its instants
    ``t`` (states ``states``), with ``given`` values (arrays over ``t``, or functions of no arguments that
    return them, called only if an expression reads the name) for names a caller computes itself (model
    functions written for one point), which take the place of the model's: a number per instant as an array of ``len(t)``, a vector as
    ``len(t)`` rows. :class:`NotVectorized` when one of them cannot be."""
    t = np.asarray(t, dtype=float).reshape(-1)
    columns = _Columns(trace, segment, t, np.asarray(states, dtype=float), given or {})
    out = {}
    for name in names:
        try:
            value = np.asarray(columns[name], dtype=float)
        except ValueError:   # a list of an array and numbers ('[t * t, 0.0]'): its parts differ in shape
            raise NotVectorized(f"{name!r} is a list whose parts differ in shape over arrays") from None
        if value.ndim == 2 and value.shape[0] == t.size:
            out[name] = value[:, 0].copy() if value.shape[1] == 1 else value.copy()
        elif value.ndim == 0:
            out[name] = np.full(t.size, float(value))
        elif value.ndim == 1:
            out[name] = np.tile(value, (t.size, 1))
        else:
            raise NotVectorized(f"{name!r} has shape {value.shape} over {t.size} instants")
    return out
