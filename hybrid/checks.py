"""The checks of a loaded model: every error at once, each at its place in the YAML, then the warnings.

:meth:`hybrid.model.Automaton.check` raises :class:`~hybrid.errors.ModelError` with :func:`errors` and returns
:func:`warnings`.  Each function below checks one part of the model and returns ``(location, message)`` pairs,
in the order a reader meets them: declarations, the initial condition, signals, modes, transitions.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .errors import Location
from .expressions import CONSTANTS, FUNCTIONS
from .model import _cycles, _reachable, is_number, names_read   # model imports this module only when checking


def errors(model) -> list[tuple[Location, str]]:
    """Every error of ``model`` (an :class:`~hybrid.model.Automaton`)."""
    top = Location(model.source, 0, 0)
    # names an expression may read: a constant (pi, e, inf) unless the model declares that name
    base = {"t", *CONSTANTS, *model.states, *model.params, *model.discrete, *model.signals}
    return (_declarations(model, top) + _initial(model, top) + _signals(model, base) + _modes(model, base)
            + _transitions(model, base))


def _declarations(model, top) -> list:
    """No states, bad vectors, constants without a value, reserved, function and doubly declared names."""
    errors: list = []
    if not model.states:
        errors.append((top, "the model declares no continuous states; add 'states: [x, ...]'"))
    seen: dict[str, str] = {}
    errors += [(model.initial_location or top, message) for message in model._vector_problems]
    declared_signals = [name for name in model.signals if not model.vector_signal(name)]
    errors += [(top, f"constant {name!r} is not among the parameters, which hold the constants' values")
               for name in sorted(set(model.constants) - set(model.params))]
    variable = [name for name in model.params if name not in model.constants]
    for kind, names in (("state", model.states), ("vector state", model.vectors),
                        ("constant", sorted(model.constants)), ("parameter", variable),
                        ("discrete variable", model.discrete), ("signal", declared_signals)):
        for n in names:
            where = model.name_locations.get((kind, n), top)
            if n == "t":
                errors.append((where, f"{kind} may not be called 't' (reserved for time)"))
            if n in FUNCTIONS:   # it would hide the function from every expression
                errors.append((where, f"{kind} may not be called {n!r}: expressions call the function {n}(); "
                                      f"rename it"))
            if n in seen:
                errors.append((where, f"{kind} {n!r} is already declared as a {seen[n]}; use distinct names"))
            seen[n] = kind
    return errors


def _initial(model, top) -> list:
    """No modes, an initial mode or initial states that do not exist."""
    errors: list = []
    if not model.modes:
        errors.append((top, "the model has no modes; add 'modes:'"))
    if model.initial_mode not in model.modes:
        errors.append((top, f"initial mode {model.initial_mode!r} is not a mode; choose one of "
                            f"{sorted(model.modes)}"))
    for n in model.initial_state:
        if n not in model.states:
            errors.append((top, f"initial state names {n!r}, which is not a state; states are {list(model.states)}"))
    return errors


def _signals(model, base) -> list:
    """Signals reading undefined names or themselves."""
    errors: list = []
    for name, fn in model.signals.items():
        for missing in sorted(names_read(fn) - base):
            errors.append((model._loc(None, fn), f"signal {name!r} reads undefined name {missing!r}"))
    # a signal that reads itself, directly or through others, has no value (found at the first evaluation
    # otherwise, as an error of the run)
    edges = [(name, other) for name, fn in model.signals.items() for other in names_read(fn)
             if other in model.signals]
    loops = []
    for cycle in _cycles(edges):   # in the order of reading, from its first name in sorted order
        start = cycle.index(min(cycle))
        loops.append(cycle[start:] + cycle[:start] + [cycle[start]])
    for loop in sorted(loops):
        errors.append((model._loc(None, model.signals[loop[0]]),
                       f"signal {loop[0]!r} depends on itself: {' -> '.join(loop)}"))
    return errors


def _modes(model, base) -> list:
    """Outputs that shadow a name, flows of what is not a state, and names a mode's functions cannot read."""
    errors: list = []
    for mode in model.modes.values():
        visible = base | set(mode.outputs)
        for out in mode.outputs:
            if out in base:
                errors.append((model._loc(mode), f"output {out!r} of mode {mode.name!r} shadows a "
                                                f"declared name; rename it"))
        functions = list(mode.outputs.items())
        if isinstance(mode.flow, Mapping):
            for st in mode.flow:
                if st not in model.states:
                    errors.append((model._loc(mode), f"mode {mode.name!r}: flow of {st!r}, which is not a state; "
                                                    f"states are {list(model.states)}"))
            functions += [(f"flow of {st}", fn) for st, fn in mode.flow.items()]
        elif callable(mode.flow):
            functions.append(("flow", mode.flow))
        if mode.invariant is not None:
            functions.append(("invariant", mode.invariant))
        for what, fn in functions:
            for missing in sorted(names_read(fn) - visible):
                errors.append((model._loc(mode, fn), f"mode {mode.name!r}: {what} reads undefined name "
                                                        f"{missing!r}"))
    return errors


def _transitions(model, base) -> list:
    """Each transition: its name, its ends, its trigger and period (:func:`_trigger`), and the names its
    functions read (:func:`_reads`)."""
    errors: list = []
    steady = model.steady_signals()
    names = set()
    for tr in model.transitions:
        where = model._loc(tr)
        if tr.name in names:
            errors.append((where, f"transition name {tr.name!r} is used twice; names must be unique"))
        names.add(tr.name)
        for end, mode in (("from", tr.source), ("to", tr.target)):
            if mode not in model.modes:
                errors.append((tr.field_locations.get(end, where),
                               f"transition {tr.name!r}: '{end}: {mode}' is not a mode; modes are "
                               f"{sorted(model.modes)}"))
        errors += _trigger(model, tr, where) + _reads(model, tr, base, steady)
    return errors


def _trigger(model, tr, where) -> list:
    """A transition with no trigger, a period that is no positive number or no numeric parameter, a period
    with a guard."""
    errors: list = []
    if tr.guard is None and tr.when is None and tr.period is None:
        errors.append((where, f"transition {tr.name!r} has neither 'guard', 'when' nor 'every'; "
                              f"it could never fire"))
    where_every = tr.field_locations.get("every", where)
    if isinstance(tr.period, str):
        if tr.period not in model.params:
            errors.append((where_every, f"transition {tr.name!r}: 'every: {tr.period}' names no parameter; "
                                        f"give a number of seconds or a parameter name"))
        elif not is_number(model.params[tr.period]):
            errors.append((where_every, f"transition {tr.name!r}: 'every: {tr.period}' names a parameter "
                                        f"that is not a number ({model.params[tr.period]!r}); a period is a "
                                        f"number of seconds"))
    elif tr.period is not None and (not np.isfinite(tr.period) or tr.period <= 0):
        errors.append((where_every, f"transition {tr.name!r}: 'every' must be a positive number of seconds"))
    if tr.period is not None and tr.guard is not None:
        errors.append((where, f"transition {tr.name!r}: a time event ('every') cannot also have a guard"))
    return errors


def _reads(model, tr, base, steady) -> list:
    """Names a transition's guard, enabling condition and resets cannot read, and resets of what is neither a
    state nor a discrete variable."""
    errors: list = []
    source_outputs = set(model.modes[tr.source].outputs) if tr.source in model.modes else set()
    if tr.guard is not None:
        for missing in sorted(names_read(tr.guard) - base - source_outputs):
            errors.append((model._loc(tr, tr.guard), f"transition {tr.name!r}: guard reads undefined name "
                                                    f"{missing!r}"))
    if tr.when is not None:
        for bad in sorted(names_read(tr.when) - set(model.discrete) - set(model.params) - set(CONSTANTS) - steady):
            errors.append((model._loc(tr, tr.when), f"transition {tr.name!r}: 'when' may read only discrete "
                                                   f"variables, parameters and signals of those alone, not "
                                                   f"{bad!r} (it is checked at events only, so it must not "
                                                   f"change between them)"))
    if isinstance(tr.reset, Mapping):
        for target, fn in tr.reset.items():
            if target not in model.states and target not in model.discrete:
                errors.append((model._loc(tr, fn), f"transition {tr.name!r}: reset of {target!r}, which is "
                                                  f"neither a state nor a discrete variable"))
            for missing in sorted(names_read(fn) - base - source_outputs):
                errors.append((model._loc(tr, fn), f"transition {tr.name!r}: reset of {target!r} reads "
                                                  f"undefined name {missing!r}"))
    return errors


def warnings(model) -> list[str]:
    """What loads but is likely a mistake: transitions out of a terminal mode, unreachable modes, states with no
    initial value."""
    top = Location(model.source, 0, 0)
    found = []
    following: dict = {name: set() for name in model.modes}
    for tr in model.transitions:
        if model.modes[tr.source].terminal:   # the run ends on entering it: nothing leaves it
            found.append(f"{model._loc(tr)}: transition {tr.name!r} leaves the terminal mode {tr.source!r}, "
                         f"where the run ends: it never fires")
        else:
            following[tr.source].add(tr.target)
    reachable = _reachable(following, model.initial_mode)
    for mode in model.modes.values():
        if mode.name not in reachable:
            found.append(f"{model._loc(mode)}: mode {mode.name!r} is unreachable from the initial mode "
                         f"{model.initial_mode!r}")
    missing = [s for s in model.states if s not in model.initial_state]
    if missing:
        found.append(f"{model.initial_location or top}: no initial value for states {missing}; they start at 0")
    return found

