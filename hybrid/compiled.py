"""A model's expressions fused into one Python function per use, built from their checked syntax trees.

The interpreted way (:class:`~hybrid.namespace.Namespace`) builds a mapping of every name at each point the
solver visits and evaluates each expression with ``eval`` against it, each signal through a lookup that
misses.  A :class:`Program` evaluates a list of model functions at one point in a single call of a function
made once per mode: its states, parameters and discrete variables are local variables read from plain
arguments, each expression signal or mode output it needs is computed once, in the order they depend on each
other, and the targets are returned as a tuple::

    def _program(t, _x, _P, _D, _N):
        x = _x[0]
        high = _P['high']
        too_hot = x - high          # a signal, once for every target that reads it
        return (too_hot, x - 18.0)

Two things stay with the namespace, which ``_N()`` gives for the point (the engine keeps the last few, so a
Python function's value is shared by the flow and the guards there): the signals and outputs written as
Python functions (``module:function``), which take a namespace, and a derived name an expression reads only
on one branch (``u if hold > 0 else qdot``, ``a or b``), which is computed only when that branch is taken,
as it was.  Targets that are Python functions are called with the namespace.

The function is made from the syntax trees :func:`~hybrid.expressions.compile_expression` has checked
against its allow-list — names, numbers, arithmetic, comparisons and calls to the allowed functions — and
from a fixed frame of assignments and subscripts, never from text; it runs with no builtins, as the
expressions do.  A program computes with Python floats where the namespace held numpy's, so the engine
evaluates a point again the interpreted way whenever a program raises or gives a value that is not a finite
number, and reports what that gives: errors and their messages are those of the interpreted path.
"""

from __future__ import annotations

import ast
import copy
from collections.abc import Mapping

import numpy as np

from .expressions import _GLOBALS, PART, Expression
# what a Python model function is given at a point, which this module's interface has always named
from .points import Point, Points, once, over_arrays, takes_points  # noqa: F401


def _reads(node: ast.AST, conditional: bool, found: dict) -> None:
    """Record in ``found`` each name ``node`` reads: True when it is read on every evaluation, False when only
    on a branch (an ``if``/``else`` arm, an ``and``/``or`` operand after the first)."""
    if isinstance(node, ast.Name):
        found[node.id] = found.get(node.id, False) or not conditional
        return
    if isinstance(node, ast.IfExp):
        _reads(node.test, conditional, found)
        _reads(node.body, True, found)
        _reads(node.orelse, True, found)
        return
    if isinstance(node, ast.BoolOp):
        _reads(node.values[0], conditional, found)
        for value in node.values[1:]:
            _reads(value, True, found)
        return
    for child in ast.iter_child_nodes(node):
        _reads(child, conditional, found)


#: the functions that act on each element of an array as they act on a number: a program made of these
#: alone can be evaluated at many points in one call, its states given as arrays
ELEMENTWISE = frozenset({
    "sin", "cos", "tan", "arcsin", "arccos", "arctan", "arctan2", "sinh", "cosh", "tanh", "exp", "log", "log10",
    "sqrt", "abs", "sign", "floor", "ceil", "hypot", "minimum", "maximum", "where", "mod", "asin", "acos", "atan",
    "atan2", "_pow"})
_ELEMENTWISE_NODES = (ast.BinOp, ast.UnaryOp, ast.Name, ast.Load, ast.Constant, ast.Call, ast.Add, ast.Sub,
                      ast.Mult, ast.Div, ast.FloorDiv, ast.Mod, ast.Pow, ast.USub, ast.UAdd)
#: the nodes of a program whose values over arrays are its values point by point to the bit: IEEE 754 rounds
#: + - * / correctly in numpy's loops as in Python's floats (no call: numpy's sin or pow may differ in the last
#: bit from the math module's)
_EXACT_NODES = (ast.Module, ast.FunctionDef, ast.arguments, ast.arg, ast.Assign, ast.Return, ast.Tuple, ast.Name,
                ast.Load, ast.Store, ast.Constant, ast.Subscript, ast.BinOp, ast.UnaryOp, ast.Add, ast.Sub, ast.Mult,
                ast.Div, ast.USub, ast.UAdd)
#: the dtype of the arrays a program's array form gives in the usual case (Program.columns_at)
_FLOAT = np.dtype(float)


def elementwise(tree: ast.AST, constants=frozenset()) -> bool:
    """Does ``tree`` compute each point of arrays as it computes one number (arithmetic, names, numbers and
    the functions of :data:`ELEMENTWISE`)?  Not a comparison, a branch, a subscript or a reduction (``norm``
    of arrays of points is not the norm at each point) — except in a part whose every variable is one of
    ``constants`` (parameters and discrete variables, the same at every point of a segment:
    ``min(D1, D_minus)``), which is one number whatever it does."""
    if constants and _variables(tree) <= constants:
        return True
    if not isinstance(tree, _ELEMENTWISE_NODES):
        return False
    if isinstance(tree, ast.Call) and not (isinstance(tree.func, ast.Name) and tree.func.id in ELEMENTWISE
                                           and not tree.keywords):
        return False
    return all(elementwise(child, constants) for child in ast.iter_child_nodes(tree))


def _variables(tree: ast.AST) -> set:
    """The names ``tree`` reads as values (not the functions it calls)."""
    called = {id(node.func) for node in ast.walk(tree) if isinstance(node, ast.Call)}
    return {node.id for node in ast.walk(tree) if isinstance(node, ast.Name) and id(node) not in called}


#: a program whose derived names read on a branch, written out where they are read, would pass this many
#: nodes keeps them as functions instead (each place repeats the expression: the size can grow fast)
MAX_INLINED_NODES = 4_000
#: what a derived name read on a branch holds until it is computed (``_U`` in a program)
_UNSET = object()


class _Lazy(ast.NodeTransformer):
    """Derived names read on a branch only: an expression's becomes, where ``inline`` gives their trees,
    ``(_V_name if _V_name is not _U else (_V_name := <its expression>))`` (computed where first read, kept in a
    local variable), else a call of its function ``_L_name()``; a Python function's ``_N()['name']`` (the
    namespace computes it), or its call with the point."""

    def __init__(self, functions, from_namespace, by_point=(), inline=None):
        self.functions, self.from_namespace, self.by_point = functions, from_namespace, by_point
        self.inline = inline

    def visit_Name(self, node):
        if node.id in self.functions and self.inline is not None:
            kept = f"_V_{node.id}"
            value = self.visit(_body(self.inline[node.id]))
            first = ast.NamedExpr(ast.Name(kept, ast.Store()), value)
            test = ast.Compare(ast.Name(kept, ast.Load()), [ast.IsNot()], [ast.Name("_U", ast.Load())])
            return ast.copy_location(ast.IfExp(test, ast.Name(kept, ast.Load()), first), node)
        if node.id in self.functions:
            return ast.copy_location(ast.Call(ast.Name(f"_L_{node.id}", ast.Load()), [], []), node)
        if node.id in self.from_namespace and node.id in self.by_point:
            return ast.copy_location(_point_call(f"_C_{node.id}"), node)
        if node.id in self.from_namespace:
            return ast.copy_location(_item(_namespace_call(), ast.Constant(node.id)), node)
        return node


def _derived_reads(expressions, derived) -> tuple[set, set]:
    """The derived names (signals, outputs) that ``expressions`` read on every evaluation, directly or through
    others read so, and all those they may read."""
    always, needed = set(), set()
    pending = [(f, True) for f in expressions]
    while pending:
        function, every_time = pending.pop()
        found: dict = {}
        _reads(function.tree.body, False, found)
        for name, each in found.items():
            if name not in derived:
                continue
            now_always = every_time and each
            if (name in always) or (name in needed and not now_always):
                continue
            needed.add(name)
            if now_always:
                always.add(name)
            if isinstance(derived[name], Expression):
                pending.append((derived[name], now_always))
    return always, needed


def _in_order(always, derived, lazy) -> list:
    """``always`` ordered so that each comes after the names computed up front that it reads, directly or in
    the functions of the branch names it calls (they run where it is computed)."""
    order, placed = [], set()

    def reads(name, trail):
        function = derived[name]
        if not isinstance(function, Expression):
            return set()
        found = set()
        for other in function.names & set(derived):
            if other in always:
                found.add(other)
            elif other in lazy and other not in trail:
                found |= reads(other, trail | {other})
        return found

    def place(name, trail=frozenset()):
        if name in placed or name in trail:
            return
        for other in sorted(reads(name, frozenset({name}))):
            place(other, trail | {name})
        placed.add(name)
        order.append(name)

    for name in sorted(always):
        place(name)
    return order


def _loads(automaton, base) -> list:
    """The assignments that read the states, parameters and discrete variables in ``base`` from the program's
    arguments (``t`` is one; a constant such as ``pi`` is in the globals)."""
    states = {name: i for i, name in enumerate(automaton.states)}
    lines = []
    for name in sorted(base):
        if name in states:
            lines.append(_assign(name, _item("_x", ast.Constant(states[name]))))
        elif name in automaton.params:
            lines.append(_assign(name, _item("_P", ast.Constant(name))))
        elif name in automaton.discrete:
            lines.append(_assign(name, _item("_D", ast.Constant(name))))
    return lines


def _derived_lines(derived, lazy, order, rename) -> list:
    """A function per derived name read on a branch only (called where the branch is taken; its value kept for
    the other places that read it), then an assignment per derived name read on every evaluation, in
    ``order``."""
    lines = []
    branch_names = [name for name in sorted(lazy) if isinstance(derived[name], Expression)]
    if branch_names and rename.inline is not None:   # written out where read: _V_a = _V_b = ... = _U
        lines.append(ast.Assign([ast.Name(f"_V_{name}", ast.Store()) for name in branch_names],
                                ast.Name("_U", ast.Load())))
        branch_names = []
    if branch_names:   # their values once computed, for the other places that read them: _M = {}
        lines.append(_assign("_M", ast.Dict([], [])))
    for name in branch_names:
        # if 'name' not in _M: _M['name'] = <expression>
        # return _M['name']
        kept = ast.Subscript(ast.Name("_M", ast.Load()), ast.Constant(name), ast.Store())
        body = [ast.If(ast.Compare(ast.Constant(name), [ast.NotIn()], [ast.Name("_M", ast.Load())]),
                       [ast.Assign([kept], rename.visit(_body(derived[name])))], []),
                ast.Return(_item("_M", ast.Constant(name)))]
        lines.append(ast.FunctionDef(f"_L_{name}", _arguments(()), body, [], None))
    for name in order:
        function = derived[name]
        if isinstance(function, Expression):
            value = rename.visit(_body(function))
        elif _by_point(function):
            value = _point_call(f"_C_{name}")
        else:
            value = _item(_namespace_call(), ast.Constant(name))
        lines.append(_assign(name, value))
    return lines


def _by_point(function) -> bool:
    """Is ``function`` a Python model function that takes a :class:`Point` (:func:`takes_points`)?"""
    return not isinstance(function, Expression) and getattr(_point_function(function), "takes_points", False)


def _point_function(function):
    """The Python function itself behind a ``module:function`` reference."""
    return getattr(function, "function", function)


def _point_call(name: str) -> ast.expr:
    return ast.Call(ast.Name(name, ast.Load()), [ast.Call(ast.Name("_Pt", ast.Load()), [], [])], [])


def _namespace_call() -> ast.expr:
    return ast.Call(ast.Name("_N", ast.Load()), [], [])


def _arguments(names) -> ast.arguments:
    return ast.arguments(posonlyargs=[], args=[ast.arg(a) for a in names], kwonlyargs=[], kw_defaults=[],
                         defaults=[])


def _body(function: Expression) -> ast.expr:
    """A copy of an expression's checked tree, to be rewritten into a program."""
    return copy.deepcopy(function.tree.body)


def _has_array_form(function) -> bool:
    return _by_point(function) and callable(getattr(_point_function(function), "over_arrays", None))


class Program:
    """Model functions of one mode evaluated together at one point: ``program(t, x, params, discrete, ns)``
    returns a tuple with one value per target (``ns()`` gives the point's namespace when a Python function
    needs it).

    Parameters
    ----------
    automaton : Automaton
    mode : Mode or None
        Its outputs are visible to the targets (None: signals only).
    targets : sequence of callables
        Expressions, or Python functions ``f(ns)``; None gives 0.0 (a state without a flow).
    """

    def __init__(self, automaton, mode, targets):
        self.targets = list(targets)
        derived = dict(automaton.signals)
        if mode is not None:
            derived.update(mode.outputs)
        expressions = [f for f in self.targets if isinstance(f, Expression)]
        always, needed = _derived_reads(expressions, derived)
        lazy = needed - always
        order = _in_order(always, derived, lazy)
        inlined = [*expressions, *(derived[n] for n in needed if isinstance(derived[n], Expression))]
        base = set().union(*(f.names for f in inlined)) - set(derived) if inlined else set()
        glb = dict(_GLOBALS)
        for name in needed:
            if _by_point(derived[name]):
                glb[f"_C_{name}"] = _point_function(derived[name])
        branch = {n: derived[n] for n in lazy if isinstance(derived[n], Expression)}
        glb["_U"] = _UNSET
        self.tree = self._tree(automaton, derived, lazy, needed, order, base, glb, branch, inline=True)
        if sum(1 for _ in ast.walk(self.tree)) > MAX_INLINED_NODES:
            self.tree = self._tree(automaton, derived, lazy, needed, order, base, glb, branch, inline=False)
        code = compile(self.tree, "<model program>", "exec")
        exec(code, glb)  # noqa: S102 - the expressions' checked trees in a fixed frame, no builtins
        self.function = glb["_program"]
        #: it reads neither the point's namespace nor its Point: the caller need not offer them
        read = {node.id for node in ast.walk(self.tree) if isinstance(node, ast.Name) and node.id in ("_N", "_Pt")}
        self.pure = not read
        #: it may ask for the point's namespace (``_N()``): without it the caller need not offer one
        self.reads_namespace = "_N" in read
        #: it may ask for the point's :class:`~hybrid.points.Point` (``_Pt()``)
        self.reads_point = "_Pt" in read
        # the same code over arrays of points: each Python function replaced by its array form, if it has one
        arrays = {name: getattr(value, "over_arrays", None) for name, value in glb.items()
                  if name.startswith(("_C_", "_T")) and callable(value)}
        self._array_function = self.function if not arrays else None   # no Python function: the same code
        if arrays and all(arrays.values()):
            glb_arrays = {**glb, **arrays}
            exec(code, glb_arrays)  # noqa: S102 - as above
            self._array_function = glb_arrays["_program"]
        #: the parameters and discrete variables it reads, which must be numbers for an evaluation at many
        #: points (a list would be broadcast against the points)
        self.scalars = tuple(sorted(n for n in base if n in automaton.params or n in automaton.discrete))
        constants = (frozenset(automaton.params) | frozenset(automaton.discrete)) - set(derived) - {"t"} \
            - set(automaton.states)
        #: it can be evaluated at many points at once (:meth:`at_points`)
        self.vectorizable = (not lazy and self._array_function is not None
                             and all(isinstance(f, Expression) or _has_array_form(f) for f in self.targets)
                             and all(isinstance(derived[n], Expression) or _has_array_form(derived[n])
                                     for n in order)
                             and all(elementwise(f.tree.body, constants) for f in inlined))
        #: its finite values over arrays are those it gives point by point, bit for bit (arithmetic alone)
        self.exact = (self.vectorizable and self._array_function is self.function
                      and all(isinstance(node, _EXACT_NODES) for node in ast.walk(self.tree)))

    def _tree(self, automaton, derived, lazy, needed, order, base, glb, branch, inline: bool) -> ast.Module:
        """The program's syntax tree; the derived names read on a branch (``branch``: their expressions)
        written out where they are read (``inline``) or kept as functions."""
        rename = _Lazy(set(branch), lazy - set(branch), {n for n in needed if _by_point(derived[n])},
                       branch if inline else None)
        shared, results = self._results(rename, glb)
        lines = (_loads(automaton, base) + _derived_lines(derived, lazy, order, rename) + shared
                 + [ast.Return(ast.Tuple(results, ast.Load()))])
        arguments = _arguments(("t", "_x", "_P", "_D", "_N", "_Pt"))
        return ast.fix_missing_locations(ast.Module([ast.FunctionDef("_program", arguments, lines, [], None)], []))

    def _results(self, rename, glb) -> tuple[list, list]:
        """``(assignments, the expression of each target's value)``; the Python functions among them put in
        ``glb``.  The components of one vector's value (hybrid.vectors) share one assignment of the vector."""
        results, shared, vectors = [], [], {}
        for k, target in enumerate(self.targets):
            if target is None:
                results.append(ast.Constant(0.0))
            elif isinstance(target, Expression) and _vector_part(target) is not None:
                call = _vector_part(target)
                name = vectors.get(id(call.args[0]))
                if name is None:
                    name = vectors[id(call.args[0])] = f"_V{len(vectors)}"
                    shared.append(_assign(name, rename.visit(copy.deepcopy(call.args[0]))))
                results.append(ast.Call(call.func, [ast.Name(name, ast.Load()), *call.args[1:]], []))
            elif isinstance(target, Expression):
                results.append(rename.visit(_body(target)))
            elif _by_point(target):
                glb[f"_T{k}"] = _point_function(target)
                results.append(_point_call(f"_T{k}"))
            else:
                glb[f"_T{k}"] = target
                results.append(ast.Call(ast.Name(f"_T{k}", ast.Load()), [_namespace_call()], []))
        return shared, results

    @property
    def source(self) -> str:
        """The function as Python text (for reading it: the program is compiled from its tree, not this)."""
        return ast.unparse(self.tree)

    def __call__(self, t, x, params: Mapping, discrete: Mapping, ns, point=None):
        """The targets' values at ``t``, states ``x`` (a list), with ``ns()`` giving the point's namespace and
        ``point()`` its :class:`Point` when a Python function needs one."""
        return self.function(t, x, params, discrete, ns, point)

    def at_points(self, t, states, params: Mapping, discrete: Mapping, cache: dict | None = None,
                  index: Mapping | None = None):
        """The targets at many points in one call: ``t`` an array of instants, ``states`` an array of shape
        (len(t), number of states); a list per point of its values, or None when the program is not
        :attr:`vectorizable`, reads a parameter or discrete variable that is not a number, or gives a value
        that is not one number per point (the caller then evaluates the points one by one).  The Python
        functions among them are called with a :class:`Points` (the run's ``cache``, the states' ``index``)."""
        columns = self.columns_at(t, states, params, discrete, cache, index)
        return None if columns is None else [list(values) for values in zip(*columns)]

    def columns_at(self, t, states, params: Mapping, discrete: Mapping, cache: dict | None = None,
                   index: Mapping | None = None):
        """:meth:`at_points` a list per target (its values at the points in turn) instead of per point."""
        if not self.vectorizable:
            return None
        for name in self.scalars:
            value = params[name] if name in params else discrete[name]
            if not isinstance(value, (int, float)):
                return None
        n = len(t)
        try:
            points = once(lambda: Points(t, states, params, discrete, {} if cache is None else cache,
                                         index or {}))
            with np.errstate(all="ignore"):
                columns = self._array_function(np.asarray(t, dtype=float), np.asarray(states, dtype=float).T,
                                               params, discrete, None, points)
            found = []
            for value in columns:
                if type(value) is np.ndarray and value.dtype == _FLOAT and value.shape == (n,):   # the usual case
                    found.append(value.tolist())
                    continue
                value = np.asarray(value)
                if value.dtype.kind not in "fiu" or value.shape not in ((), (n,)):
                    return None
                found.append(value.astype(float).tolist() if value.shape else [float(value)] * n)
        except Exception:   # noqa: BLE001 - evaluated one by one, where the error is reported as it should be
            return None
        return found


def _vector_part(target: Expression):
    """The call ``_part(vector, i, size, name)`` that is ``target``'s tree when it is a component of a vector's
    value (hybrid.vectors; the components of one value share the vector's tree), else None."""
    body = target.tree.body
    if isinstance(body, ast.Call) and isinstance(body.func, ast.Name) and body.func.id == PART:
        return body
    return None


def _item(value, key):
    if isinstance(value, str):
        value = ast.Name(value, ast.Load())
    return ast.Subscript(value, key, ast.Load())


def _assign(name: str, value: ast.expr) -> ast.stmt:
    return ast.Assign([ast.Name(name, ast.Store())], value)


def compilable(function) -> bool:
    """Can a program evaluate this model function (an expression, a Python function or nothing)?"""
    return function is None or isinstance(function, Expression) or callable(function)
