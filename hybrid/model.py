"""The automaton as plain data: modes, transitions and their checks.

A model knows nothing of files (see :mod:`hybrid.loader` for YAML).  The
mode graph is a :class:`networkx.MultiDiGraph` whose nodes are mode names
(attribute ``mode``) and whose edges carry a :class:`Transition` (attribute
``transition``), keyed by transition name.

Every function in a model (flow, guard, reset, signal, output) has one
signature: ``f(ns)``, where ``ns`` is a :class:`Namespace` that maps the
names of ``t``, the states, parameters, discrete variables, signals and the
current mode's outputs to their values.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from .errors import Location, ModelError, elide
from .expressions import CONSTANTS, compile_expression
from .namespace import Namespace

DIRECTIONS = {"rising": 1, "falling": -1, "either": 0}
def is_number(value) -> bool:
    """An int or a float, Python's or numpy's (``np.int64(2)``, ``np.float32(0.5)``: what a value computed
    with numpy is), not a bool (which Python counts as an int)."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)


#: the methods of scipy.integrate.solve_ivp, by name
SOLVER_METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")
#: the smallest rtol solve_ivp uses (100 machine epsilons): it raises a smaller one to this, with a warning
RTOL_FLOOR = 100 * float(np.finfo(float).eps)


def solver_option_problem(key: str, value, classes: bool = True) -> str | None:
    """What is wrong with the value of a solver option (``method``, ``rtol``, ``atol``, ``max_step``,
    ``first_step``), or None; solve_ivp itself would fail with a long message on a bad method and
    quietly raise an rtol below 2.2e-14 (a negative one too) to that floor.  ``classes``: a method may be an
    OdeSolver class (from Python; a model file names one)."""
    if key == "method":
        if isinstance(value, str) or not classes:
            return None if value in SOLVER_METHODS else f"must be one of {', '.join(SOLVER_METHODS)}, got {elide(value)}"
        return None if isinstance(value, type) else f"must be a method name or an OdeSolver class, got {elide(value)}"
    if key == "atol" and isinstance(value, (list, tuple, np.ndarray)):   # one per state
        values = np.asarray(value, dtype=float) if all(
            is_number(v) for v in np.ravel(value)) else None
        ok = values is not None and values.ndim == 1 and np.all(np.isfinite(values)) and np.all(values > 0)
        return None if ok else f"must be a number > 0 or one per state, got {elide(value)}"
    if not is_number(value):
        return f"must be a number, got {elide(value)}"
    if key == "atol" and value == 0:   # solve_ivp takes it, then divides by the error scale of a state at zero
        return ("must be > 0: with 0 the error of a state that is zero is divided by zero (solve_ivp's first "
                "step is then nan)")
    infinite_ok = key == "max_step"
    if not value > 0 or (value == float("inf") and not infinite_ok):
        return f"must be a {'number' if infinite_ok else 'finite number'} > 0, got {elide(value)}"
    if key == "rtol" and value < RTOL_FLOOR:
        return f"must be at least {RTOL_FLOOR:.3g} (solve_ivp would raise it to that), got {elide(value)}"
    return None


class ModelWarning(UserWarning):
    """Something legal but suspicious in a model (e.g. an unreachable mode)."""


def as_function(value: Any) -> Callable:
    """A model function from a Python callable or an expression string."""
    if callable(value):
        return value
    return compile_expression(value)


def names_read(function: Callable) -> frozenset:
    """The free names a model function reads, when it declares them."""
    return frozenset(getattr(function, "names", None) or getattr(function, "reads", ()) or ())


@dataclass(frozen=True)
class Mode:
    """A mode: continuous dynamics and what the run does inside it.

    Attributes
    ----------
    name : str
    flow : dict of str -> callable, or callable
        One function per state (missing states have zero derivative), or a
        single function returning the whole derivative vector.
    invariant : callable or None
        Must stay >= 0 in the mode; the run stops when it crosses below.
    outputs : dict of str -> callable
        Named quantities of this mode, usable by name in its flow and in the
        resets of transitions leaving it (evaluated at ``t_s-``).
    terminal : bool
        The run ends on entering this mode.
    tags : frozenset of str
        Labels code asks about instead of matching names (``"avoidance" in mode.tags``).
    task : hybrid.tasks.Task or None
        Its task (``docs/yaml-reference.md``, "Smooth switching"): the engine sets κ or ``ė*`` at every switch
        into the mode.
    """

    name: str
    flow: Any = field(default_factory=dict)
    invariant: Callable | None = None
    outputs: dict = field(default_factory=dict)
    terminal: bool = False
    location: Location | None = field(default=None, compare=False, repr=False)
    tags: frozenset = frozenset()
    #: its task (hybrid.tasks.Task): the engine keeps the control continuous at every switch into the mode
    task: Any = None


@dataclass(frozen=True)
class Transition:
    """A transition: a guard and a reset, plus when and how it may fire.

    Attributes
    ----------
    name, source, target : str
    guard : callable or None
        Fires when it crosses zero in ``direction``.
    direction : int
        +1 rising, -1 falling, 0 either.
    when : callable or None
        Enabling condition over discrete variables and parameters.
    reset : dict of str -> callable, or callable
        New values of states / discrete variables, all computed from the
        values at ``t_s-`` (a callable returns such a dict).
    priority : int
        Higher wins among simultaneous triggers; ties go to declaration order.
    period, offset : float or None
        A time event: fires at ``offset + k*period`` (``offset`` defaults to
        ``period``), exactly, with no root finding.  ``period`` may name a
        parameter; a period <= 0 disables the time event for that run.
    order : int
        Declaration order.
    tags : frozenset of str
        Labels the trace's events carry (``Event.tags``), so that code asks "which events switched the control
        law" (``"switch" in event.tags``) instead of matching names.
    retask : bool
        The task of its target changes here although the mode does not (a self-loop with a new target,
        side or sensor): the engine sets κ again as at an entry.
    """

    name: str
    source: str
    target: str
    guard: Callable | None = None
    direction: int = 0
    when: Callable | None = None
    reset: Any = field(default_factory=dict)
    priority: int = 0
    period: float | str | None = None
    offset: float | None = None
    order: int = 0
    location: Location | None = field(default=None, compare=False, repr=False)
    #: where each field's value is written (``from``, ``to``, ``every``), for errors that concern one
    field_locations: dict = field(default_factory=dict, compare=False, repr=False)
    tags: frozenset = frozenset()
    retask: bool = False

    @property
    def is_clock(self) -> bool:
        return self.period is not None


def _cycles(edges) -> list:
    """The simple cycles of the directed graph of ``edges``: none where the standard library's topological
    sort finds an order (every model that loads: networkx, 0.15 s to import, is then not imported by a run),
    else networkx's list of them."""
    if not edges:
        return []
    from graphlib import CycleError, TopologicalSorter
    following: dict = {}
    for a, b in edges:
        following.setdefault(a, set()).add(b)
    try:
        TopologicalSorter(following).prepare()
        return []
    except CycleError:
        import networkx as nx
        return list(nx.simple_cycles(nx.DiGraph(edges)))


def _reachable(following: dict, start) -> set:
    """``start`` and every node reachable from it along ``following`` ({node: its successors})."""
    seen, stack = {start}, [start]
    while stack:
        for other in following.get(stack.pop(), ()):
            if other not in seen:
                seen.add(other)
                stack.append(other)
    return seen


def _coerce_discrete(name: str, value: Any):
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    if isinstance(value, (list, tuple, np.ndarray)):
        array = np.asarray(value, dtype=float)
        if array.ndim != 1:
            raise ModelError(f"discrete variable {name!r} must be a scalar or a flat vector")
        return array
    raise ModelError(f"discrete variable {name!r} must be bool, int, float or a list of numbers, "
                     f"got {type(value).__name__}")


def cast_like(template: Any, value: Any, name: str):
    """Give a new value of a discrete variable the type of its initial value: a bool takes true, false, 0 or 1
    (0.5 is no truth value); an int a whole number; a float any number but nan (which no guard can compare);
    a vector as many numbers as it has, none nan."""
    if isinstance(template, np.ndarray):
        array = np.array(value, dtype=float).reshape(-1)
        if array.shape != template.shape:
            raise ValueError(f"vector {name!r} has length {template.size}, got {array.size} "
                             f"value{'' if array.size == 1 else 's'}")
        if np.isnan(array).any():
            raise ValueError(f"vector {name!r} cannot take nan (element {int(np.flatnonzero(np.isnan(array))[0])})")
        return array
    if np.ndim(value) != 0:
        raise ValueError(f"variable {name!r} holds one number, got a list of {np.size(value)}: {elide(value)}")
    if isinstance(value, np.ndarray):
        value = value.item()
    if isinstance(template, bool):
        if isinstance(value, (bool, np.bool_)):
            return bool(value)
        if isinstance(value, (int, float, np.integer, np.floating)) and value in (0, 1):
            return value == 1
        raise ValueError(f"boolean variable {name!r} takes true, false, 0 or 1, got {elide(value)}")
    if isinstance(template, int):
        if isinstance(value, (int, np.integer)):
            number = int(value)
        else:
            number = float(value)
            if not np.isfinite(number) or number != round(number):
                raise ValueError(f"integer variable {name!r} cannot take {elide(value)}")
            number = int(round(number))
        # an integer grows without bound in Python (c*c at every event would soon take all the memory)
        if not -2 ** 63 <= number < 2 ** 63:
            raise ValueError(f"integer variable {name!r} left the 64-bit range (a value of {number.bit_length()} bits)")
        return number
    number = float(value)
    if number != number:
        raise ValueError(f"variable {name!r} cannot take nan")
    return number


@dataclass
class Automaton:
    """A hybrid automaton, checked on construction.

    Parameters
    ----------
    name : str
    states : sequence of str
        Continuous states, in order (the columns of ``Trace.x``).
    modes : sequence of Mode
    transitions : sequence of Transition
    initial_mode : str
    initial_state : dict of str -> float
    params, discrete : dict
        Parameters and discrete variables with their (initial) values.
    signals : dict of str -> callable
        Derived quantities usable by name.
    source : str
        The file the model came from, for messages.

    Examples
    --------
    >>> a = Automaton("decay", ["x"], [Mode("m", {"x": as_function("-x")})], [],
    ...               initial_mode="m", initial_state={"x": 1.0})
    >>> sorted(a.graph.nodes)
    ['m']
    """

    name: str
    states: tuple
    modes: Any
    transitions: Any
    initial_mode: str
    initial_state: dict = field(default_factory=dict)
    params: dict = field(default_factory=dict)
    discrete: dict = field(default_factory=dict)
    signals: dict = field(default_factory=dict)
    source: str = "<model>"
    options: dict = field(default_factory=dict)
    initial_location: Location | None = field(default=None, repr=False, compare=False)
    #: where each name is declared, by ``(kind, name)`` (kind: state, parameter, discrete variable, signal)
    name_locations: dict = field(default_factory=dict, repr=False, compare=False)
    #: the output its task modes define and keep continuous (hybrid.tasks.Control), or None
    control: Any = None
    #: vector states by name, each the names of its component states (``{"w": ("w_0", "w_1")}``,
    #: :mod:`hybrid.vectors`): a flow, reset or initial value of the vector is one of each component
    vectors: dict = field(default_factory=dict)
    #: the parameters that are the model's constants (``constants:``): fixed, a run cannot set them
    constants: frozenset = frozenset()
    warnings: list = field(default_factory=list, init=False)
    #: the compiled programs made so far (hybrid.compiled), by what they evaluate
    programs: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self):
        self.states = tuple(self.states)
        if isinstance(self.modes, Mapping):
            self.modes = dict(self.modes)
        else:
            self.modes = {mode.name: mode for mode in self.modes}
        self.transitions = list(self.transitions)
        self.constants = frozenset(self.constants)
        self._vector_signals: set = set()
        if self.vectors:
            from .vectors import expand_automaton
            self._vector_problems = expand_automaton(self)
        else:
            self._vector_problems = []
        self.params = {k: (float(v) if is_number(v) else v)
                       for k, v in self.params.items()}
        self.discrete = {k: _coerce_discrete(k, v) for k, v in self.discrete.items()}
        self.initial_state = {k: float(v) for k, v in self.initial_state.items()}
        self.warnings = self.check()
        for message in self.warnings:
            warnings.warn(message, ModelWarning, stacklevel=3)
        self._outgoing = {name: [tr for tr in self.transitions if tr.source == name] for name in self.modes}

    def vector_signal(self, name: str) -> bool:
        """Is signal ``name`` the vector of a vector state's components (made by the model, not declared)?"""
        return name in self._vector_signals

    # -- structure -------------------------------------------------------
    def steady_signals(self) -> set:
        """The signals that read only parameters, discrete variables, constants and other such signals: they
        keep their value between events, so an enabling condition ('when') may read them.  A Python signal
        counts only when it declares what it reads (``reads = (...)``)."""
        fixed = set(self.params) | set(self.discrete) | set(CONSTANTS)
        steady: set = set()
        grew = True
        while grew:
            grew = False
            for name, fn in self.signals.items():
                declared = hasattr(fn, "code") or hasattr(getattr(fn, "function", None), "reads")
                if name not in steady and declared and names_read(fn) <= fixed | steady:
                    steady.add(name)
                    grew = True
        return steady

    def unknown_signals(self, names) -> str | None:
        """What is wrong with ``names`` as signals or mode outputs to record (None: each is one)."""
        known = set(self.signals).union(*(m.outputs for m in self.modes.values()))
        unknown = [name for name in names if name not in known]
        if not unknown:
            return None
        return (f"no signal or mode output named {', '.join(map(repr, unknown))}; the model has "
                f"{', '.join(sorted(known)) or 'none'}")

    def expression_names(self) -> frozenset:
        """Every name the model's functions read, as far as they say: the free names of its expressions and
        what its Python functions declare (``reads = (...)``); a Python function that declares nothing adds
        nothing, so a parameter missing here may still be read by one."""
        functions = list(self.signals.values())
        for mode in self.modes.values():
            functions += list(mode.flow.values()) if isinstance(mode.flow, Mapping) else [mode.flow]
            functions += [mode.invariant, *mode.outputs.values()]
        for tr in self.transitions:
            functions += [tr.guard, tr.when]
            functions += list(tr.reset.values()) if isinstance(tr.reset, Mapping) else [tr.reset]
        found = {tr.period for tr in self.transitions if isinstance(tr.period, str)}
        for function in functions:
            if function is not None:
                found |= names_read(function)
        return frozenset(found)

    @property
    def graph(self):
        """The mode graph, a :class:`networkx.MultiDiGraph` (made on first use: networkx is imported only by the
        code that asks for it)."""
        graph = self.__dict__.get("_graph")
        if graph is None:
            graph = self.__dict__["_graph"] = self._build_graph()
        return graph

    def _build_graph(self):
        import networkx as nx
        graph = nx.MultiDiGraph(name=self.name)
        for mode in self.modes.values():
            graph.add_node(mode.name, mode=mode)
        for tr in self.transitions:
            graph.add_edge(tr.source, tr.target, key=tr.name, transition=tr)
        return graph

    def outgoing(self, mode: str) -> list:
        """Transitions leaving ``mode``, in declaration order."""
        return self._outgoing[mode]

    def state_index(self, name: str) -> int:
        return self.states.index(name)

    # -- checks ----------------------------------------------------------
    def _loc(self, element, function=None) -> Location:
        return (getattr(function, "location", None) or getattr(element, "location", None)
                or Location(self.source, 0, 0))

    def check(self) -> list[str]:
        """Raise :class:`ModelError` listing every error (:func:`hybrid.checks.errors`); return the warnings."""
        from . import checks
        found = checks.errors(self)
        if found:
            raise ModelError(diagnostics=found)
        return checks.warnings(self)

    def program(self, key, mode: str, targets):
        """The :class:`~hybrid.compiled.Program` of ``targets`` (model functions) in ``mode``, made once and kept
        under ``key``; ``targets`` None: the mode's flow, one target per state.  None when they cannot be
        compiled (a flow written as one Python function of the whole vector), so that the caller evaluates
        them the interpreted way."""
        if key in self.programs:
            return self.programs[key]
        from .compiled import Program
        if targets is None:
            flow = self.modes[mode].flow
            targets = [flow.get(state) for state in self.states] if isinstance(flow, Mapping) else None
        program = None
        if targets is not None:
            try:
                program = Program(self, self.modes[mode], targets)
            except Exception:   # noqa: BLE001 - what cannot be compiled is evaluated the interpreted way
                program = None
        self.programs[key] = program
        return program

    def namespace(self, mode: str, t: float, x, discrete: Mapping, params: Mapping | None = None,
                  cache: dict | None = None) -> Namespace:
        return Namespace(self, self.modes[mode], t, x, discrete, params, cache)
