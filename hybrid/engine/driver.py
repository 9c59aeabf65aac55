"""``hybrid.simulate``: the arguments checked, the settings resolved, the run started."""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ..errors import SimulationError, elide
from ..model import Automaton, cast_like, is_number
from ..trace import Trace, check_grid
from .options import GUARD_SAMPLES, GUARD_SPACING, MAX_STEPS, EventOptions, Options, SolverOptions
from .run import _Run


#: guard checks a run may make per step of its max_steps, at most, through guard_spacing
GUARD_POINTS_PER_STEP = 10


def _keyword_options(model: Automaton, span: float, solver: dict, scan: dict, events: dict, dt_out,
                     progress) -> Options:
    """The :class:`Options` of simulate's keywords: the solver's over the model's ``options`` and the defaults,
    ``guard_samples`` and ``guard_spacing`` (``scan``) over the model's and :data:`GUARD_SAMPLES`,
    :data:`GUARD_SPACING`."""
    resolved = SolverOptions.resolve(model.options, solver)
    defaults = {"guard_samples": GUARD_SAMPLES, "guard_spacing": GUARD_SPACING}
    scan = {key: model.options.get(key, defaults[key]) if value is None else value for key, value in scan.items()}
    options = Options(resolved, EventOptions(**scan, **events), dt_out, progress)
    _check_steps(options, span, resolved.origins.get("max_step", "model option"))
    return options


def _check_steps(options: Options, span: float, where: str) -> None:
    """Refuse, before the run, a max_step that forces more than the run's ``max_steps`` steps over ``span``
    seconds (each step's dense output is kept: max_step=1e-300 over 1e-9 s ran for ever, its memory growing)."""
    solver, limit = options.solver, options.events.max_steps
    fewest_steps = span / solver.max_step
    if fewest_steps > limit:
        raise SimulationError(f"{where} max_step={solver.max_step:g} s over a run of t_end - t0 = {span:g} s takes "
                              f"at least {fewest_steps:.3g} solver steps, more than max_steps={limit:,}; give a "
                              f"max_step of at least {span / limit:.3g} s, a shorter run (t_end at most "
                              f"{limit * solver.max_step:.3g} s after t0), or a larger max_steps")
    spacing = options.events.guard_spacing
    if span / spacing > GUARD_POINTS_PER_STEP * limit:   # each point is evaluated, and a long step's are held at once
        raise SimulationError(f"guard_spacing={spacing:g} s over a run of t_end - t0 = {span:g} s checks the guards "
                              f"at {span / spacing:.3g} points, more than {GUARD_POINTS_PER_STEP} per step of "
                              f"max_steps={limit:,}; give a guard_spacing of at least "
                              f"{span / (GUARD_POINTS_PER_STEP * limit):.3g} s or a shorter run")


def _initial_values(model: Automaton, initial: Mapping | None):
    mode = model.initial_mode
    state = dict(model.initial_state)
    discrete = dict(model.discrete)
    for key, value in (initial or {}).items():
        if key in ("state", "discrete") and not isinstance(value, Mapping):
            raise SimulationError(f"initial {key!r} must map names to values, got {value!r}")
        if key == "mode":
            if not isinstance(value, str) or value not in model.modes:
                raise SimulationError(f"initial mode {value!r} is not a mode; choose one of {sorted(model.modes)}")
            mode = value
        elif key == "state":
            for name, v in value.items():
                if name in model.vectors:
                    state.update(_initial_vector(model, name, v))
                    continue
                if name not in model.states:
                    raise SimulationError(f"initial state {name!r} is not a state; states are {list(model.states)}")
                state[name] = _initial_number(name, v)
        elif key == "discrete":
            for name, v in value.items():
                if name not in model.discrete:
                    raise SimulationError(f"initial discrete {name!r} is not declared; discrete variables are "
                                          f"{list(model.discrete)}")
                discrete[name] = _initial_discrete(model, name, v)
        elif key in model.states:
            state[key] = _initial_number(key, value)
        elif key in model.vectors:
            state.update(_initial_vector(model, key, value))
        elif key in model.discrete:
            discrete[key] = _initial_discrete(model, key, value)
        else:
            raise SimulationError(f"initial value for {key!r}, which is neither 'mode', a state nor a discrete "
                                  f"variable")
    x0 = np.array([state.get(name, 0.0) for name in model.states], dtype=float)
    return mode, x0, discrete


def _initial_vector(model: Automaton, name: str, value) -> dict:
    """The initial values of vector state ``name``'s components from ``value``, a sequence of as many numbers."""
    parts = model.vectors[name]
    if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__len__") or len(value) != len(parts):
        raise SimulationError(f"initial value of vector state {name!r} must be a list of {len(parts)} numbers, got "
                              f"{value!r}")
    return {part: _initial_number(part, v) for part, v in zip(parts, value)}


def _initial_number(name: str, value) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.number)):
        raise SimulationError(f"initial value of state {name!r} must be a number, got {value!r}")
    try:
        number = float(value)
    except OverflowError:   # an int too large for a float is a number, not finite
        raise SimulationError(f"initial value of state {name!r} must be a finite number, got {value!r}") from None
    if not math.isfinite(number):
        raise SimulationError(f"initial value of state {name!r} must be a finite number, got {value!r}")
    return number


def _initial_discrete(model, name: str, value):
    try:
        return cast_like(model.discrete[name], value, name)
    except (TypeError, ValueError, OverflowError) as exc:
        raise SimulationError(f"initial value of discrete variable {name!r}: {exc}") from None


def _param_value(template, value, name: str):
    """``value`` for parameter ``name`` in the kind of its declared value (number, bool or vector)."""
    if isinstance(template, bool):
        if not isinstance(value, (bool, np.bool_)):
            raise SimulationError(f"parameter {name!r} is a bool (true/false), got {value!r}")
        return bool(value)
    if isinstance(template, (int, float)):
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.number)):
            raise SimulationError(f"parameter {name!r} must be a number, got {value!r}")
        try:
            number = float(value)
        except OverflowError:
            raise SimulationError(f"parameter {name!r} is too large for a float") from None
        if number != number:
            raise SimulationError(f"parameter {name!r} cannot be nan (no comparison holds for it); inf is allowed")
        return number
    try:
        vector = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise SimulationError(f"parameter {name!r} must be a list of numbers, got {elide(value)}") from None
    if vector.ndim > 1:   # [[1], [2]] is a list of lists, which reshape(-1) took for [1, 2]
        raise SimulationError(f"parameter {name!r} is a flat list of numbers, got a nested list {elide(value)}")
    vector = vector.reshape(-1)
    if len(template) and len(vector) != len(template):   # a list declared empty is one to be given, any length
        raise SimulationError(f"parameter {name!r} is a list of {len(template)} numbers, got {len(vector)}")
    if np.isnan(vector).any():
        raise SimulationError(f"parameter {name!r} cannot hold nan; inf is allowed")
    return list(vector)


def simulate(model, t_end: float, *, params: Mapping | None = None, initial: Mapping | None = None,
             t0: float = 0.0, method: str | None = None, rtol: float | None = None, atol: float | None = None,
             max_step: float | None = None, first_step: float | None = None, dt_out: float | None = None,
             max_events: int = 100_000, max_steps: int = MAX_STEPS, zeno_events: int = 50, zeno_window: float = 1e-6, max_chain: int = 100,
             guard_tol: float = 1e-9, simultaneous_tol: float = 1e-9, guard_samples: int | None = None,
             guard_spacing: float | None = None, progress: bool = False, allow_modules=(), options: Options | None = None) -> Trace:
    """Simulate a hybrid automaton from ``t0`` to ``t_end``.

    Parameters
    ----------
    model : Automaton or path
        A model, or the path of a YAML model to load.
    t_end : float
        End time (s).
    params : dict, optional
        Parameter values overriding the model's.
    initial : dict, optional
        ``{"mode": ..., "state": {...}, "discrete": {...}}``, or flat
        ``{name: value}`` for states and discrete variables.
    method, rtol, atol, max_step, first_step
        Passed to :func:`scipy.integrate.solve_ivp`; defaults come from the
        model's ``options`` and then ``DOP853``, ``1e-10``, ``1e-12``.
    dt_out : float, optional
        Record samples on a uniform grid (plus event instants) instead of the
        solver's steps.
    max_events, zeno_events, zeno_window, max_chain, guard_tol, simultaneous_tol
        Limits and tolerances of the event semantics (``docs/framework.md``).
    max_steps : int
        Solver steps the whole run may take; past them it ends with status ``step_limit`` (the trace kept).
    guard_samples : int, optional
        Points inside each solver step at which every guard is also checked, so that a guard crossing zero
        twice within one step is not lost (the solver itself compares signs at step ends only); default the
        model's ``options`` and then ``GUARD_SAMPLES``; 0 checks step ends only.
    guard_spacing : float, optional
        The longest time (s) between two of those checks: a step longer than ``guard_spacing`` times
        ``guard_samples + 1`` gets more points, so that what the guards do is seen at this resolution whatever
        steps the solver takes (cheaper than a ``max_step``, which makes the solver evaluate the flow more
        often); default the model's ``options``, then none (``inf``).
    progress : bool
        Show a tqdm progress bar over simulated time.
    options : Options, optional
        All the settings above at once (:class:`hybrid.engine.Options`); the keywords of the solver, the
        events, ``dt_out`` and ``progress`` are then not read.

    Returns
    -------
    Trace

    Raises
    ------
    SimulationError
        Arguments no run can take (checked before it starts).
    Interrupted
        Ctrl-C during the run: a KeyboardInterrupt whose ``trace`` holds the run up to it.

    Examples
    --------
    >>> from hybrid import load_model
    >>> m = load_model("m.yaml", text="states: [x]\\nmodes: {a: {flow: {x: '-x'}}}\\n"
    ...                "initial: {mode: a, state: {x: 1}}")
    >>> tr = simulate(m, 1.0)
    >>> round(float(tr.final_state["x"]), 9) == round(float(np.exp(-1.0)), 9)
    True
    """
    if isinstance(model, (str, Path)):
        from ..loader import load_model
        model = load_model(model, allow_modules=allow_modules)
    if not isinstance(model, Automaton):
        raise SimulationError(f"model must be an Automaton or a path, got {type(model).__name__}")
    if not (is_number(t0) and math.isfinite(t0)):
        # nan passed every comparison's 'else': the run 'completed' at t = nan with no event
        raise SimulationError(f"t0 must be a finite number of seconds, got {t0!r}")
    if not (is_number(t_end) and math.isfinite(t_end)) or t_end < t0:
        raise SimulationError(f"t_end must be a finite number >= t0={t0}, got {t_end!r}")
    merged = dict(model.params)
    for key, value in (params or {}).items():
        if key in model.constants:
            raise SimulationError(f"{key!r} is a constant of the model ('constants:'), which no run changes; "
                                  f"declare it under 'params' to set it per run")
        if key not in model.params:
            raise SimulationError(f"unknown parameter {key!r}; parameters are "
                                  f"{sorted(set(model.params) - set(model.constants))}")
        merged[key] = _param_value(model.params[key], value, key)
    if options is None:
        options = _keyword_options(model, t_end - t0, dict(method=method, rtol=rtol, atol=atol, max_step=max_step,
                                                           first_step=first_step), dict(
            guard_samples=guard_samples, guard_spacing=guard_spacing), dict(
            max_events=max_events, max_steps=max_steps, zeno_events=zeno_events, zeno_window=zeno_window, max_chain=max_chain,
            guard_tol=guard_tol, simultaneous_tol=simultaneous_tol), dt_out, progress)
    elif not isinstance(options, Options):
        raise SimulationError(f"options must be a hybrid.engine.Options, got {type(options).__name__}")
    else:
        _check_steps(options, t_end - t0, "option")
    if options.dt_out is not None:
        try:
            check_grid(t_end - t0, options.dt_out, "dt_out")
        except ValueError as exc:
            raise SimulationError(str(exc)) from None
    mode, x0, discrete = _initial_values(model, initial)
    run = _Run(model, t_end, merged, options, t0=t0, mode=mode, x0=x0, discrete=discrete)
    return run.run()
