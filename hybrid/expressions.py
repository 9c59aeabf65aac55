"""Safe compilation of the expressions written in model files.

An expression is parsed once with :mod:`ast`, every node is checked against
an allow-list, and the result is compiled to a code object that is later
evaluated with empty builtins against a :class:`~hybrid.namespace.Namespace`.
Attribute access, dunder names, comprehensions, lambdas, imports and calls to
anything but the math functions below are refused before anything runs.

A value may also be a reference ``module:function`` to a Python callable of
one argument (the namespace).  Importing a module runs its code, so only
modules the caller trusts are resolved (see :func:`resolve_callable`).
"""

from __future__ import annotations

import ast
import importlib
import os
import re
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from .errors import elide

_SCALARS = frozenset({float, int, np.float64})


def _clip(x, lo, hi):
    """``np.clip``; three numbers, none of them nan, are clipped by ``min``/``max``: the same value without
    the dispatch numpy's wrapper costs on a scalar (a blend weight is clipped at every point the solver
    evaluates)."""
    if (type(x) in _SCALARS and type(lo) in _SCALARS and type(hi) in _SCALARS
            and x == x and lo == lo and hi == hi):
        return min(max(x, lo), hi)
    return np.clip(x, lo, hi)


def solve(a, b):
    """``np.linalg.solve(a, b)``; a system of 3 equations in floats is solved in Python floats by Gaussian
    elimination with partial pivoting, LAPACK's algorithm, without the cost numpy's dispatch adds on so small a
    matrix (a controller's ``solve(J, e)`` runs at every point the solver evaluates: 4.6 against 10.3 µs)."""
    if (type(a) is np.ndarray and type(b) is np.ndarray and a.shape == (3, 3) and b.shape == (3,)
            and a.dtype == np.float64 and b.dtype == np.float64):
        return np.array(solve3(a.tolist(), b.tolist()))
    return np.linalg.solve(a, b)


def solve3(a, b) -> tuple:
    """``a^-1 b`` for 3×3 ``a`` (rows): rows swapped to put the first of the largest ``|a_i0|``, then of
    ``|a_i1|``, on the diagonal; LinAlgError for a singular matrix, as numpy's."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = a
    b0, b1, b2 = b
    m0, m1, m2 = abs(a00), abs(a10), abs(a20)
    if m1 > m0 and m1 >= m2:
        a00, a01, a02, b0, a10, a11, a12, b1 = a10, a11, a12, b1, a00, a01, a02, b0
    elif m2 > m0 and m2 > m1:
        a00, a01, a02, b0, a20, a21, a22, b2 = a20, a21, a22, b2, a00, a01, a02, b0
    if a00 == 0.0:
        raise np.linalg.LinAlgError("Singular matrix")
    scale = 1.0 / a00
    f = a10 * scale
    a11, a12, b1 = a11 - f * a01, a12 - f * a02, b1 - f * b0
    f = a20 * scale
    a21, a22, b2 = a21 - f * a01, a22 - f * a02, b2 - f * b0
    if abs(a21) > abs(a11):
        a11, a12, b1, a21, a22, b2 = a21, a22, b2, a11, a12, b1
    if a11 == 0.0:
        raise np.linalg.LinAlgError("Singular matrix")
    f = a21 * (1.0 / a11)
    a22, b2 = a22 - f * a12, b2 - f * b1
    if a22 == 0.0:
        raise np.linalg.LinAlgError("Singular matrix")
    z = b2 / a22
    y = (b1 - a12 * z) / a11
    return (b0 - a01 * y - a02 * z) / a00, y, z


def _array(values):
    """``array([...])`` of an expression: numpy's array, in floats where numpy would keep Python objects (an
    integer past 64 bits, ``array(10**20)``, whose powers would then be exact integers of any size)."""
    result = np.asarray(values)
    if result.dtype == object:
        try:
            return result.astype(float)
        except (TypeError, ValueError, OverflowError) as exc:
            raise ValueError(f"array() holds numbers only: {exc}") from None
    return result


#: Functions and constants an expression may use.
FUNCTIONS: dict[str, Any] = {
    name: getattr(np, name)
    for name in (
        "sin", "cos", "tan", "arcsin", "arccos", "arctan", "arctan2", "sinh", "cosh",
        "tanh", "exp", "log", "log10", "sqrt", "abs", "sign", "floor", "ceil",
        "hypot", "minimum", "maximum", "where", "dot", "cross", "mod",
    )
}
FUNCTIONS.update({
    "clip": _clip, "asin": np.arcsin, "acos": np.arccos, "atan": np.arctan, "atan2": np.arctan2,
    "min": min, "max": max, "norm": np.linalg.norm, "float": float, "int": int,
    "bool": bool, "array": _array, "solve": solve, "inv": np.linalg.inv, "pinv": np.linalg.pinv,
})
CONSTANTS: dict[str, Any] = {"pi": np.pi, "e": np.e, "inf": np.inf, "True": True, "False": False}

#: Largest exact integer power, in bits; past it ``a ** b`` of two integers is
#: computed in floating point (so ``9**9**9**9`` overflows at once instead of
#: building an integer of billions of digits).
MAX_INT_POWER_BITS = 4096


def _pow(base, exponent):
    if getattr(base, "dtype", None) == object or getattr(exponent, "dtype", None) == object:
        # numpy arrays of Python ints (made by a function, not array()) power exactly, without bound: floats
        base, exponent = np.asarray(base, dtype=float), np.asarray(exponent, dtype=float)
    if (type(base) is int and type(exponent) is int and exponent > 0
            and base.bit_length() * exponent > MAX_INT_POWER_BITS):
        try:
            return float(base) ** exponent
        except OverflowError:
            raise OverflowError(f"{base} ** {exponent} is too large for a float") from None
    return base ** exponent


class _PowerToCall(ast.NodeTransformer):
    """``a ** b`` becomes ``_pow(a, b)`` (the name is out of users' reach)."""

    def visit_BinOp(self, node):
        self.generic_visit(node)
        if isinstance(node.op, ast.Pow) and not (isinstance(node.right, ast.Constant)
                                                 and type(node.right.value) is float):
            return ast.copy_location(ast.Call(ast.Name("_pow", ast.Load()), [node.left, node.right], []), node)
        return node


def _part(value, i: int, size: int, name: str) -> float:
    """Component ``i`` of ``value``, which must have ``size`` numbers: the value a flow or a reset gives for the
    vector state ``name`` (:mod:`hybrid.vectors`; the name is out of users' reach)."""
    if type(value) is np.ndarray and value.shape == (size,):
        return float(value[i])
    array = np.asarray(value, dtype=float).reshape(-1)
    if array.size != size:
        raise ValueError(f"the vector state {name!r} has {size} components; the value given for it has "
                         f"{array.size}")
    return float(array[i])


#: the name :func:`_part` has in the expressions' globals (hybrid.vectors, hybrid.compiled)
PART = "_part"
_GLOBALS = {"__builtins__": {}, **FUNCTIONS, **CONSTANTS, "_pow": _pow, PART: _part}

_ALLOWED_NODES = (
    ast.Expression, ast.BinOp, ast.UnaryOp, ast.BoolOp, ast.Compare, ast.IfExp,
    ast.Call, ast.Name, ast.Load, ast.Constant, ast.Subscript, ast.Slice, ast.Tuple,
    ast.List, ast.keyword,
    ast.Add, ast.Sub, ast.Mult, ast.Div, ast.FloorDiv, ast.Mod, ast.Pow, ast.USub,
    ast.UAdd, ast.Not, ast.And, ast.Or, ast.Eq, ast.NotEq, ast.Lt, ast.LtE, ast.Gt,
    ast.GtE, ast.MatMult,
)

_REFERENCE = re.compile(r"^\s*([A-Za-z_][\w]*(?:\.[A-Za-z_]\w*)*):([A-Za-z_]\w*)\s*$")


class ExpressionError(ValueError):
    """An expression that is not allowed or does not parse (no location yet)."""


@dataclass(frozen=True)
class Expression:
    """A compiled, checked expression.

    Attributes
    ----------
    source : str
        The text as written.
    names : frozenset of str
        The free names it reads, functions excluded; ``pi``, ``e`` and ``inf`` included: a name the
        model declares (the bouncing ball's restitution ``e``) takes the place of the constant.
    """

    source: str
    names: frozenset
    code: Any = field(repr=False, compare=False)
    location: Any = field(default=None, repr=False, compare=False)
    #: its value is a truth value (a comparison, ``and``/``or``/``not`` of them, True/False, ``bool(...)``):
    #: a condition, which a guard or an invariant cannot be (true and false are 1 and 0, both on one side)
    truth: bool = field(default=False, compare=False)
    #: the checked syntax tree (``a ** b`` already turned into ``_pow(a, b)``), from which
    #: :mod:`hybrid.compiled` builds a model's functions
    tree: Any = field(default=None, repr=False, compare=False)

    def __call__(self, ns) -> Any:
        return eval(self.code, _GLOBALS, ns)  # noqa: S307 - code checked by compile_expression


def _is_truth(node) -> bool:
    """Is the value of ``node`` always a truth value?"""
    if isinstance(node, ast.Compare):
        return True
    if isinstance(node, ast.UnaryOp):
        return isinstance(node.op, ast.Not)
    if isinstance(node, ast.BoolOp):   # 'a or b' is one of its operands: a truth value when both are
        return all(_is_truth(value) for value in node.values)
    if isinstance(node, ast.IfExp):
        return _is_truth(node.body) and _is_truth(node.orelse)
    if isinstance(node, ast.Constant):
        return isinstance(node.value, bool)
    return isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "bool"


@dataclass(frozen=True)
class CallableRef:
    """A reference ``module:function`` to a Python callable ``f(ns)``."""

    source: str
    function: Callable = field(repr=False, compare=False)
    names: frozenset = frozenset()
    location: Any = field(default=None, repr=False, compare=False)

    def __call__(self, ns) -> Any:
        return self.function(ns)


def is_reference(text: str) -> bool:
    """True when ``text`` has the form ``module:function``."""
    return isinstance(text, str) and _REFERENCE.match(text) is not None


def compile_expression(text: Any, location=None) -> Expression:
    """Parse and check ``text``; return a compiled :class:`Expression`.

    Numbers and booleans are accepted and become constant expressions.

    Examples
    --------
    >>> compile_expression("-a*x + heat").names == {"a", "x", "heat"}
    True
    """
    if isinstance(text, bool) or isinstance(text, (int, float)):
        text = repr(text)
    if not isinstance(text, str):
        raise ExpressionError(f"expected an expression (a string or a number), got {type(text).__name__}")
    source = text.strip()
    if not source:
        raise ExpressionError("empty expression")
    try:
        return _compile(source, location)
    except (RecursionError, MemoryError):   # Python's parser and compiler recurse once per level of nesting
        raise ExpressionError(f"expression {_quoted(source)} nests too deeply for Python to read; split it into "
                              f"signals") from None


def _quoted(text, limit: int = 100) -> str:
    """``text`` quoted for a message, cut past ``limit`` characters (:func:`hybrid.errors.elide`)."""
    return elide(str(text), limit)


#: the longest expression text, in characters, and the most syntax-tree nodes one may have: past them loading
#: took minutes and gigabytes (a 2-million-element list: 41 s, 2 GB); the longest in this project's models is
#: under 500 characters.  Module attributes: a user with larger expressions sets them before loading.
MAX_EXPRESSION_CHARS = 20_000
MAX_EXPRESSION_NODES = 5_000


def _compile(source: str, location) -> Expression:
    if len(source) > MAX_EXPRESSION_CHARS:
        raise ExpressionError(f"the expression is {len(source):,} characters long, more than "
                              f"MAX_EXPRESSION_CHARS = {MAX_EXPRESSION_CHARS:,} (hybrid.expressions): "
                              f"{_quoted(source, 60)}")
    try:
        tree = ast.parse(source, mode="eval")
    except SyntaxError as exc:
        # the parser gives a 1-based column, or 0 when the text ends before the expression does
        place = f"at column {exc.offset}" if exc.offset and exc.offset <= len(source) else "at its end"
        raise ExpressionError(f"invalid expression {_quoted(source)}: {exc.msg} {place}") from None
    names: set[str] = set()
    for count, node in enumerate(ast.walk(tree)):
        if count >= MAX_EXPRESSION_NODES:
            raise ExpressionError(f"the expression has more than MAX_EXPRESSION_NODES = {MAX_EXPRESSION_NODES:,} "
                                  f"terms and operators (hybrid.expressions): {_quoted(source, 60)}")
        if not isinstance(node, _ALLOWED_NODES):
            what = type(node).__name__
            hint = " (attribute access is not allowed)" if isinstance(node, ast.Attribute) else ""
            raise ExpressionError(f"{what} is not allowed in an expression{hint}: {_quoted(source)}")
        if isinstance(node, ast.Name):
            if node.id.startswith("_"):
                raise ExpressionError(f"name {node.id!r} is not allowed (names may not start with '_'): "
                                      f"{_quoted(source)}")
            if node.id not in FUNCTIONS:   # a constant's name too: a name the model declares stands for it
                names.add(node.id)
        elif isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
                called = node.func.id if isinstance(node.func, ast.Name) else ast.unparse(node.func)
                raise ExpressionError(
                    f"call to {called!r} is not allowed; allowed functions: {', '.join(sorted(FUNCTIONS))}")
        elif isinstance(node, ast.Constant) and not isinstance(node.value, (int, float, bool)):
            raise ExpressionError(f"only numeric constants are allowed, got {_quoted(node.value)}: {_quoted(source)}")
        elif isinstance(node, ast.BinOp) and any(isinstance(side, (ast.List, ast.Tuple))
                                                 for side in (node.left, node.right)):
            raise ExpressionError(
                f"arithmetic on a list repeats or joins it instead of computing with its numbers; "
                f"write array([...]) for a vector: {_quoted(source)}")
    truth = _is_truth(tree.body)
    tree = ast.fix_missing_locations(_PowerToCall().visit(tree))
    code = compile(tree, "<expression>", "eval")
    return Expression(source=source, names=frozenset(names), code=code, location=location, truth=truth, tree=tree)


def trusted_modules(extra=()) -> set[str]:
    """Module prefixes whose callables a model may reference.

    The set is the union of ``extra``, the comma-separated environment
    variable ``HYBRID_ALLOW_MODULES`` and the names installed packages
    register under the entry-point group ``hybrid.modules``.
    """
    if isinstance(extra, str):   # one name, or several as in HYBRID_ALLOW_MODULES (not its letters)
        extra = extra.split(",")
    allowed = {m.strip() for m in extra if m and m.strip()}
    allowed |= {m.strip() for m in os.environ.get("HYBRID_ALLOW_MODULES", "").split(",") if m.strip()}
    try:
        from importlib.metadata import entry_points
        allowed |= {ep.value.split(":")[0].strip() for ep in entry_points(group="hybrid.modules")}
    except Exception:  # pragma: no cover - broken metadata must not stop a load
        pass
    return allowed


def model_function(function):
    """Register a Python function as one a model may reference (``module:function`` in YAML).

    A trusted module is not trusted whole: only the functions its author marks so can be named from a
    file, so that a model cannot call the rest of the package (``vnav.cli:main`` ran the command line with
    an argv made of the model's names, and its SystemExit ended the run).  :func:`hybrid.points.takes_points`
    registers the functions it marks too.

    >>> @model_function
    ... def speed(ns):
    ...     return abs(ns["v"])
    >>> is_model_function(speed)
    True
    """
    function.model_function = True
    return function


def is_model_function(function) -> bool:
    """Whether ``function`` was registered with :func:`model_function` (its own attribute, so that an object
    answering every attribute, a mock, is not taken for one)."""
    return getattr(function, "__dict__", {}).get("model_function") is True


def resolve_callable(text: str, allowed: set[str], location=None) -> CallableRef:
    """Import ``module:function`` if its module is trusted and the function is registered as a model function
    (:func:`model_function`).

    Raises
    ------
    ExpressionError
        When the module is not trusted, cannot be imported, has no such callable, or does not register it.
    """
    match = _REFERENCE.match(text)
    if match is None:
        raise ExpressionError(f"{text!r} is not a 'module:function' reference")
    module_name, function_name = match.groups()
    if not any(module_name == m or module_name.startswith(m + ".") for m in allowed):
        raise ExpressionError(
            f"module {module_name!r} is not trusted; allow it with --allow-module {module_name.split('.')[0]} "
            f"(or allow_modules=[...], or HYBRID_ALLOW_MODULES)")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ExpressionError(f"cannot import module {module_name!r}: {exc}") from None
    function = getattr(module, function_name, None)
    if function is None or not callable(function):
        raise ExpressionError(f"module {module_name!r} has no callable {function_name!r}")
    if not is_model_function(function):
        raise ExpressionError(f"{module_name}:{function_name} is not a model function: a model may call only the "
                              f"functions their module registers with @hybrid.model_function")
    names = frozenset(getattr(function, "reads", ()))
    return CallableRef(source=text.strip(), function=function, names=names, location=location)
