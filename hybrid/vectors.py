"""Vector states: one name for several continuous states, with a vector flow, reset and initial value.

A model declares ``states: [x, y, {w: 3}]``; ``w`` is then three states of the solver, named ``w_0``, ``w_1``
and ``w_2`` (the columns of the trace), and one name for the expressions: ``w`` reads the vector
``array([w_0, w_1, w_2])`` (a signal the model gets), ``w[1]`` or ``w_1`` one component.  A flow, a reset
or an initial value written for ``w`` gives all of its components: the flow ``w: "-k1 * w - k2 * e"`` is
the flow of each component, ``w_i: (-k1 * w - k2 * e)[i]``, and an error names the vector where the value
has the wrong number of components.  The engine itself only ever sees scalar states.
"""

from __future__ import annotations

import ast
import math
from collections.abc import Mapping
from dataclasses import replace

from .errors import elide
from .expressions import PART, Expression, _part, compile_expression
from .model import is_number
from .yamlsource import LocatedList


def components(name: str, size: int) -> tuple:
    """The names of the states of vector ``name``: ``w_0``, ``w_1``, ..."""
    return tuple(f"{name}_{i}" for i in range(size))


def _component_expression(expression: Expression, i: int, size: int, name: str) -> Expression:
    """``expression``'s component ``i`` as an expression made from its checked tree (not from text)."""
    body = ast.Call(ast.Name(PART, ast.Load()), [expression.tree.body, ast.Constant(i), ast.Constant(size),
                                                 ast.Constant(name)], [])
    tree = ast.fix_missing_locations(ast.Expression(body))
    return Expression(source=f"({expression.source})[{i}]", names=expression.names,
                      code=compile(tree, "<expression>", "eval"), location=expression.location,
                      tree=tree)


class _Shared:
    """A Python model function whose value at a namespace is computed once for all the components that read
    it (the last namespace's value kept, with the namespace, so that its id is not reused)."""

    def __init__(self, function):
        self.function, self._last = function, (None, None)

    def __call__(self, ns):
        last, value = self._last
        if last is not ns:
            value = self.function(ns)
            self._last = (ns, value)
        return value


class _Component:
    """Component ``i`` of a Python model function's vector value (``module:function`` given for a vector)."""

    def __init__(self, function, shared: _Shared, i: int, size: int, name: str):
        self.shared, self.i, self.size, self.name = shared, i, size, name
        self.source = f"{getattr(function, 'source', function)}[{i}]"
        self.location = getattr(function, "location", None)
        self.reads = tuple(getattr(function, "names", None) or getattr(function, "reads", ()) or ())

    def __call__(self, ns):
        return _part(self.shared(ns), self.i, self.size, self.name)


def components_of(function, size: int, name: str) -> list:
    """The ``size`` components of the vector ``function`` gives: expressions stay expressions (a compiled
    program computes the vector once and splits it), a Python function is called once per namespace."""
    if isinstance(function, Expression):
        return [_component_expression(function, i, size, name) for i in range(size)]
    shared = _Shared(function)
    return [_Component(function, shared, i, size, name) for i in range(size)]


def expand(functions: Mapping, vectors: Mapping) -> dict:
    """``functions`` (name: model function, a flow or a reset) with each vector's entry replaced by one entry
    per component, in place of the vector's."""
    found = {}
    for name, function in functions.items():
        if name in vectors:
            found.update(zip(vectors[name], components_of(function, len(vectors[name]), name)))
        else:
            found[name] = function
    return found


def expand_results(values: Mapping, vectors: Mapping) -> dict:
    """What a Python reset function returned (name: value), each vector's value given to its components;
    ValueError for a vector value of the wrong length."""
    found = {}
    for name, value in values.items():
        if name in vectors:
            size = len(vectors[name])
            found.update((state, _part(value, i, size, name)) for i, state in enumerate(vectors[name]))
        else:
            found[name] = value
    return found


def expand_values(values: Mapping, vectors: Mapping, problem) -> dict:
    """Initial values (name: number, or for a vector a list of as many numbers as it has components) one per
    state; ``problem(name, message)`` is called for a vector's value of the wrong kind or length."""
    found = {}
    for name, value in values.items():
        if name not in vectors:
            found[name] = value
            continue
        size = len(vectors[name])
        if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__len__") or len(value) != size:
            problem(name, f"the vector state {name!r} takes a list of {size} numbers, got {value!r}")
            continue
        found.update(zip(vectors[name], value))
    return found


def expand_automaton(automaton) -> list:
    """Give each vector state's flows, resets and initial value of ``automaton`` (:class:`hybrid.model.Automaton`,
    as it is being made) to its components, and add its signal (the vector of them) unless the model declares
    one of that name; the problems found on the way, for its checks."""
    a = automaton
    a.vectors = {name: tuple(parts) for name, parts in a.vectors.items()}
    a.signals = dict(a.signals)
    a._vector_signals = {name for name in a.vectors if name not in a.signals}
    for name in a._vector_signals:
        a.signals[name] = signal(name, a.vectors[name])
    a.modes = {name: (replace(mode, flow=expand(mode.flow, a.vectors)) if isinstance(mode.flow, Mapping) else mode)
               for name, mode in a.modes.items()}
    a.transitions = [replace(tr, reset=expand(tr.reset, a.vectors)) if isinstance(tr.reset, Mapping) else tr
                     for tr in a.transitions]
    problems = [f"vector state {name!r}: its components {[p for p in parts if p not in a.states]} are not among "
                f"the states {list(a.states)}" for name, parts in a.vectors.items() if not set(parts) <= set(a.states)]
    a.initial_state = expand_values(a.initial_state, a.vectors,
                                    lambda name, message: problems.append(f"initial state: {message}"))
    return problems


def signal(name: str, states) -> Expression:
    """The signal ``name``: the vector of its ``states``, ``array([w_0, w_1, ...])``."""
    return compile_expression(f"array([{', '.join(states)}])")


# -- reading them from a model file (hybrid.loader): located errors through its reader ---------------------

def read_value(r, container, key, size: int) -> list | None:
    """The initial value of vector state ``key``: a list of ``size`` numbers (None, with a located error,
    otherwise)."""
    raw = container[key]
    if not isinstance(raw, list) or len(raw) != size:
        r.error(r.where(container, key), f"initial state '{key}': the vector state takes a list of {size} numbers, "
                                         f"e.g. [{', '.join(['0'] * size)}], got {elide(repr(raw), 60)}")
        return None
    values = []
    for i, value in enumerate(raw):
        try:
            finite = is_number(value) and math.isfinite(float(value))
        except OverflowError:
            finite = False
        if not finite:
            r.error(r.where(raw, i), f"initial state '{key}', component {i}: must be a finite number, got "
                                     f"{elide(value)}")
            return None
        values.append(float(value))
    return values


def read_states(r, data) -> tuple[list, dict, dict]:
    """``(state names, vector states, where each is declared)`` of the field ``states``: names, or one-entry
    mappings ``{w: 3}`` for vector states (hybrid.vectors); located errors through ``r``."""
    raw = data.get("states")
    if not isinstance(raw, list) or not raw:
        r.error(r.where(data, "states") if "states" in data else r.where(data),
                "field 'states' must be a list of names, e.g. 'states: [x, v]' (a vector state: 'states: [x, {w: 3}]')")
        return [], {}, {}
    states, vector_states, names_at = [], {}, {}
    for i, entry in enumerate(raw):
        where = raw.where(i) if isinstance(raw, LocatedList) else r.where(data, "states")
        if isinstance(entry, str) and entry.isidentifier():
            declared = {entry: None}
        elif (isinstance(entry, dict) and len(entry) == 1 and isinstance(next(iter(entry)), str)
              and next(iter(entry)).isidentifier()):
            declared = dict(entry)
        else:
            r.error(where, f"field 'states', entry {i + 1}: {elide(repr(entry), 60)} is neither a name nor a vector "
                           f"state 'name: size' ('states: [x, v]', 'states: [x, {{w: 3}}]')")
            continue
        for name, size in declared.items():
            if size is not None and (isinstance(size, bool) or not isinstance(size, int) or size < 1):
                r.error(where, f"field 'states': vector state {name!r} must give its number of components, a whole "
                               f"number >= 1, e.g. '{{{name}: 3}}', got {size!r}")
                continue
            parts = [name] if size is None else list(components(name, size))
            if size is not None:
                vector_states[name] = tuple(parts)
                names_at["vector state", name] = where
            for part in parts:
                if part in states:
                    r.error(where, f"field 'states' names the state {part!r} twice"
                                   + ("" if size is None else f" (vector state {name!r} names its components "
                                                               f"{', '.join(parts)})"))
                states.append(part)
                names_at["state", part] = where
    return states, vector_states, names_at
