"""Smooth switching as part of the model: modes that declare a task, and the engine's κ at each switch.

A model that names its control (``control: {output: qdot, size: 3}``) may give a mode a task in the
formalism of task-function control: a task function ``e``, its Jacobian ``J`` (the identity when absent),
and the switching dynamics, first order (eq 26: ``ė = -λ e + κ e^{-τ (t - t_s)}``) or second order (eq 25:
``ë + k1 ė + k2 e = 0``).  The mode's control law is then made here, from the checked syntax trees of what
the model wrote:

- first order: ``qdot = solve(J, -λ e + κ exp(-τ (t - t_s)))`` (eq 26, 28-30 and 32), with ``κ`` and ``t_s``
  discrete variables the model need not declare;
- second order: ``qdot = solve(J, w)`` with the states ``w`` (``ė*``) the task names, their flow
  ``w' = -k1 w - k2 e``.

At every entry to a task mode, and at a transition marked ``retask: true`` (the task function changes
within the mode: another target, side or sensor), the engine (:func:`entry_values`) records ``t_s`` and
sets ``κ = J q̇(t_s-) + λ e(t_s)`` (eq 27), or ``w = J q̇(t_s-)``, from the control in force just before the
switch and the task as it is after the reset, so that ``J q̇`` — and q̇ with it — is continuous by
construction, with no reset written by hand.  ``docs/yaml-reference.md`` ("Smooth switching") documents
the fields, ``docs/framework.md`` the semantics.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass

import numpy as np

from .expressions import Expression, compile_expression

CONTROL_KEYS = {"output", "size"}
TASK_KEYS = {"e", "J", "lambda", "tau", "k1", "k2", "states"}
#: the discrete variables a model with first-order tasks gets: the last switching instant and κ (eq 27)
SWITCH_TIME, KAPPA = "t_s", "kappa"


@dataclass(frozen=True)
class Control:
    """The output a model's tasks define (``output``) and its number of components (``size``)."""

    output: str
    size: int


@dataclass(frozen=True)
class Task:
    """A mode's task: ``e``, ``J`` (None: the identity) and either ``lam``, ``tau`` (first order) or ``k1``,
    ``k2`` and the ``states`` that carry ``ė*`` (second order)."""

    e: Expression
    J: Expression | None = None
    lam: Expression | None = None
    tau: Expression | None = None
    k1: Expression | None = None
    k2: Expression | None = None
    states: tuple = ()

    @property
    def order(self) -> int:
        return 2 if self.states else 1


def read_control(r, data) -> Control | None:
    """The model's ``control:`` block (None without one); errors located through the reader ``r``."""
    raw = r.mapping(data, "control", "{output: name, size: n}")
    if raw is None:
        return None
    r.unknown_keys(raw, CONTROL_KEYS, "control")
    output, size = raw.get("output", "qdot"), raw.get("size")
    if not (isinstance(output, str) and output.isidentifier()):
        r.error(r.where(raw, "output") if "output" in raw else r.where(data, "control"),
                f"control: 'output' must be the name of the output the tasks define, e.g. qdot, got {output!r}")
        return None
    if isinstance(size, bool) or not isinstance(size, int) or size < 1:
        r.error(r.where(raw, "size") if "size" in raw else r.where(data, "control"),
                f"control: 'size' must be the number of components of {output!r}, a whole number >= 1, "
                f"got {size!r}")
        return None
    return Control(output, size)


def declare(r, data, control: Control | None, discrete: dict, tasks: dict) -> None:
    """Add ``t_s`` and ``κ`` to ``discrete`` when a mode has a first-order task (an error where the model
    declares them itself: the engine sets them)."""
    if not any(task.order == 1 for task in tasks.values()):
        return
    raw = data.get("discrete") or {}
    for name, value in ((SWITCH_TIME, 0.0), (KAPPA, [0.0] * control.size)):
        if name in discrete:
            r.error(r.where_key(raw, name), f"discrete variable {name!r} is set by the engine at every switch "
                                            f"into a task mode (eq 27); remove it from 'discrete'")
        discrete[name] = value


def read_task(r, body, mode: str, control: Control | None, states, vectors=None) -> Task | None:
    """Mode ``mode``'s ``task:`` (None without one), checked: located errors through the reader ``r``."""
    raw = r.mapping(body, "task", "{e: ..., J: ..., lambda: ..., tau: ...}")
    if raw is None:
        return None
    what = f"mode '{mode}' task"
    if control is None:
        r.error(r.where(body, "task"), f"{what}: a task defines the model's control, which the model names "
                                       f"first: add 'control: {{output: qdot, size: 3}}' at the top")
        return None
    r.unknown_keys(raw, TASK_KEYS, what)
    parts = {}
    for key in ("e", "J", "lambda", "tau", "k1", "k2"):
        if key in raw:
            fn = r.function(raw, key, f"{what} '{key}'")
            if fn is not None and not isinstance(fn, Expression):
                r.error(r.where(raw, key), f"{what}: '{key}' must be an expression (a signal's name will do: "
                                           f"put a module:function reference under 'signals' and name it here)")
                return None
            parts[key] = fn
    if "e" not in raw:
        r.error(r.where(body, "task"), f"{what}: missing 'e', the task function")
        return None
    first, second = {"lambda", "tau"} & set(raw), {"k1", "k2", "states"} & set(raw)
    if first and second or not (first == {"lambda", "tau"} or second == {"k1", "k2", "states"}):
        r.error(r.where(body, "task"), f"{what}: give 'lambda' and 'tau' (first order, eq 26) or 'k1', 'k2' and "
                                       f"'states' (second order, eq 25), not {sorted(first | second) or 'neither'}")
        return None
    carried = raw.get("states", [])
    if isinstance(carried, str) and carried in (vectors or {}):   # a vector state: its components
        carried = list(vectors[carried])
    if second and not (isinstance(carried, list) and len(carried) == control.size
                       and all(isinstance(s, str) and s in states for s in carried)):
        r.error(r.where(raw, "states"), f"{what}: 'states' must list {control.size} of the model's states (they "
                                        f"carry e_dot*) or name a vector state of as many, got {carried!r}")
        return None
    if None in parts.values():   # an expression that did not compile: its error is reported already
        return None
    return Task(parts["e"], parts.get("J"), parts.get("lambda"), parts.get("tau"), parts.get("k1"),
                parts.get("k2"), tuple(carried))


def _tree(expression: Expression) -> ast.expr:
    return ast.parse(expression.source, mode="eval").body


def _name(name: str) -> ast.expr:
    return ast.Name(name, ast.Load())


def _call(function: str, *arguments) -> ast.expr:
    return ast.Call(_name(function), list(arguments), [])


def _made(tree: ast.expr, location) -> Expression:
    # the tree is made of the model's own checked expressions; its text is checked again like any expression
    return compile_expression(ast.unparse(ast.fix_missing_locations(ast.Expression(tree))), location)


def laws(task: Task, control: Control, location) -> tuple[dict, dict]:
    """``({output: expression}, {state: expression})``: the control law and the flows a task gives its mode."""
    if task.order == 1:
        decay = _call("exp", ast.BinOp(ast.UnaryOp(ast.USub(), _tree(task.tau)), ast.Mult(),
                                       ast.BinOp(_name("t"), ast.Sub(), _name(SWITCH_TIME))))
        rate = ast.BinOp(ast.BinOp(ast.UnaryOp(ast.USub(), _tree(task.lam)), ast.Mult(), _tree(task.e)), ast.Add(),
                         ast.BinOp(_name(KAPPA), ast.Mult(), decay))                           # eq (26)
        flows = {}
    else:
        rate = _call("array", ast.List([_name(s) for s in task.states], ast.Load()))
        flows = {state: _made(ast.BinOp(                                                      # eq (25)
            ast.BinOp(ast.UnaryOp(ast.USub(), _tree(task.k1)), ast.Mult(), _name(state)), ast.Sub(),
            ast.BinOp(_tree(task.k2), ast.Mult(), ast.Subscript(_tree(task.e), ast.Constant(i), ast.Load()))),
            location) for i, state in enumerate(task.states)}
    law = rate if task.J is None else _call("solve", _tree(task.J), rate)                  # eq (28)-(30)
    return {control.output: _made(law, location)}, flows


def entry_values(task: Task, q_minus: np.ndarray, ns, t: float) -> dict:
    """What a switch into ``task`` sets, from the control ``q_minus`` in force at ``t_s-`` and the namespace
    ``ns`` after the reset: ``t_s`` and ``κ = J q̇(t_s-) + λ e(t_s)`` (eq 27), or ``w = J q̇(t_s-)`` (eq 25)."""
    jq = q_minus if task.J is None else np.asarray(task.J(ns), dtype=float) @ q_minus
    if task.order == 2:
        return dict(zip(task.states, np.asarray(jq, dtype=float).reshape(-1).tolist()))
    kappa = jq + task.lam(ns) * np.asarray(task.e(ns), dtype=float)
    return {SWITCH_TIME: t, KAPPA: kappa}


def check_switches(r, modes: dict, transitions, control: Control | None) -> None:
    """Every switch into a task mode comes from a mode that has the control (its value at ``t_s-`` sets κ)."""
    for tr in transitions:
        source = modes.get(tr.source)
        if source is not None and _enters(modes, tr) and control.output not in source.outputs:
            r.error(tr.location, f"transition '{tr.name}' enters task mode '{tr.target}' from mode '{tr.source}', "
                                 f"which has no output '{control.output}': the control in force before the switch "
                                 f"sets kappa (eq 27); give '{tr.source}' that output (zeros for a robot at rest)")


def enters_task(automaton, tr) -> bool:
    """Does ``tr`` set its target's task (κ and ``t_s``, or ``ė*``) when it fires?"""
    return _enters(automaton.modes, tr)


def _enters(modes: dict, tr) -> bool:
    target = modes.get(tr.target)
    return target is not None and target.task is not None and (tr.source != tr.target or tr.retask)


#: how pictures and diagrams write what the engine does at such a switch, after the reset
ENTRY_NOTE = "task entry (eq 27)"
