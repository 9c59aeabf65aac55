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
from collections.abc import Mapping

from .compiled import PART
from .expressions import Expression, _part, compile_expression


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


class _Component:
    """Component ``i`` of a Python model function's vector value (``module:function`` given for a vector)."""

    def __init__(self, function, i: int, size: int, name: str):
        self.function, self.i, self.size, self.name = function, i, size, name
        self.source = f"{getattr(function, 'source', function)}[{i}]"
        self.location = getattr(function, "location", None)
        self.reads = tuple(getattr(function, "names", None) or getattr(function, "reads", ()) or ())

    def __call__(self, ns):
        return _part(self.function(ns), self.i, self.size, self.name)


def component(function, i: int, size: int, name: str):
    """Component ``i`` of the vector ``function`` gives (an expression stays an expression, so that a compiled
    program computes it with the rest)."""
    if isinstance(function, Expression):
        return _component_expression(function, i, size, name)
    return _Component(function, i, size, name)


def expand(functions: Mapping, vectors: Mapping) -> dict:
    """``functions`` (name: model function, a flow or a reset) with each vector's entry replaced by one entry
    per component, in place of the vector's."""
    found = {}
    for name, function in functions.items():
        if name in vectors:
            size = len(vectors[name])
            for i, state in enumerate(vectors[name]):
                found[state] = component(function, i, size, name)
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


def signal(name: str, states) -> Expression:
    """The signal ``name``: the vector of its ``states``, ``array([w_0, w_1, ...])``."""
    return compile_expression(f"array([{', '.join(states)}])")
