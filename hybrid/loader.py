"""Building an :class:`~hybrid.model.Automaton` from a YAML model file.

The schema is documented in ``docs/yaml-reference.md``.  Every problem is
reported with ``FILE:LINE:COL``, the field, and what would be right; all the
problems found in one pass are reported together (:class:`hybrid.reader.Reader`
reads and checks each value).
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any

from .errors import Location, ModelError
from .model import DIRECTIONS, Automaton, Mode, Transition, solver_option_problem
from . import tasks, vectors
from .extends import resolve_extends
from .reader import Reader
from .yamlsource import LocatedDict, kind_of, load_yaml

TOP_KEYS = {"name", "description", "states", "constants", "params", "discrete", "signals", "modes", "transitions",
            "initial", "options", "control"}
MODE_KEYS = {"flow", "invariant", "outputs", "terminal", "description", "tags", "task"}
TRANSITION_KEYS = {"name", "from", "to", "guard", "direction", "when", "reset", "priority", "every", "offset",
                   "description", "tags", "retask"}
INITIAL_KEYS = {"mode", "state", "discrete"}
OPTION_KEYS = {"method", "rtol", "atol", "max_step", "first_step", "guard_samples", "guard_spacing"}


def load_model(path: str | Path, *, text: str | None = None, allow_modules=()) -> Automaton:
    """Load and check a YAML model.

    Parameters
    ----------
    path : str or Path
        The model file (or only its name, when ``text`` is given), or the name of one of hybrid's examples
        (``"thermostat"``: :func:`examples`) when no such file exists.
    text : str, optional
        The YAML text, if it is not to be read from ``path``.
    allow_modules : iterable of str
        Module prefixes whose ``module:function`` references may be imported,
        besides those trusted by default (see
        :func:`hybrid.expressions.trusted_modules`).

    Returns
    -------
    Automaton

    Raises
    ------
    ModelError
        With one ``FILE:LINE:COL: message`` line per problem.

    Examples
    --------
    >>> m = load_model("m.yaml", text="states: [x]\\nmodes: {a: {flow: {x: '-x'}}}\\n"
    ...                "initial: {mode: a, state: {x: 1}}")
    >>> m.states
    ('x',)
    """
    if text is None:
        path = builtin_path(path, examples, "model")
    source = str(path)
    data = resolve_extends(load_yaml(source, text), source)
    return build_automaton(data, source, allow_modules=allow_modules)


#: hybrid's example models, package data (``hybrid examples`` lists them)
EXAMPLES = Path(__file__).resolve().parent / "examples"


def model_folders() -> list[Path]:
    """Where models named without a path are found: hybrid's examples, then the folders installed packages
    register under the entry-point group ``hybrid.models`` (vnav registers its automata)."""
    folders = [EXAMPLES]
    try:
        from importlib.metadata import entry_points
        for point in entry_points(group="hybrid.models"):
            folders.append(Path(point.load()))
    except Exception:  # pragma: no cover - broken metadata must not stop a load
        pass
    return folders


def examples() -> dict[str, Path]:
    """The models that can be named without a path (``hybrid examples`` lists them), by name: hybrid's
    examples and those of the packages in :func:`model_folders`."""
    found: dict[str, Path] = {}
    for folder in model_folders():
        for path in sorted(Path(folder).rglob("*.yaml")):
            if not {"scenarios", "parts"} & set(path.relative_to(folder).parts):   # no scenario, no part
                found.setdefault(path.stem, path)
    return found


def builtin_path(path, known, what: str) -> Path:
    """``path`` itself when it names a file (or looks like a path), else the built-in file of that name in
    ``known`` (a dict of name -> path, or a callable that makes it, called only then); a missing one is a
    FileNotFoundError that lists the built-in names."""
    path = Path(path)
    if path.exists() or path.suffix or len(path.parts) > 1:
        return path
    known = known() if callable(known) else known
    if path.name in known:
        return known[path.name]
    raise FileNotFoundError(f"{path}: no such file, nor a built-in {what} of that name (built-in: "
                            f"{', '.join(known)})")


def _add_task_laws(r, body, mode: str, task, control, outputs: dict, flow) -> None:
    """Put the control law and the flows a mode's task gives it (hybrid.tasks.laws) among its outputs and
    flows; an error where the mode writes one of them itself."""
    made, flows = tasks.laws(task, control, r.where(body, "task"))
    for name, fn in made.items():
        if name in outputs:
            r.error(r.where(body, "task"), f"mode '{mode}': its task defines output '{name}' (the control), which "
                                           f"'outputs' also writes; remove it from 'outputs'")
        outputs[name] = fn
    for state, fn in flows.items():
        if not isinstance(flow, dict) or state in flow:
            r.error(r.where(body, "task"), f"mode '{mode}': its task defines the flow of '{state}', which 'flow' "
                                           f"also writes; remove it from 'flow'")
            continue
        flow[state] = fn


def _read_modes(r, raw_modes, control, states, vector_states) -> list:
    """The modes of ``raw_modes`` (name: body), each checked; errors located through the reader ``r``."""
    modes = []
    for name, body in raw_modes.items():
        where = raw_modes.where_key(name)
        if body is None:
            body = LocatedDict(location=where)
        if not isinstance(body, dict):
            r.error(raw_modes.where(name), f"mode '{name}' must be a mapping with 'flow'")
            continue
        r.unknown_keys(body, MODE_KEYS, f"mode '{name}'")
        r.description(body, f"mode '{name}'")
        flow = r.functions(body, "flow", f"mode '{name}' flow", f"mode '{name}': 'flow' must map each state to "
                                                                 f"an expression, or be a 'module:function' reference")
        invariant = r.function(body, "invariant", f"mode '{name}' invariant") if "invariant" in body else None
        if getattr(invariant, "truth", False):
            r.error(r.where(body, "invariant"), f"mode '{name}': invariant {invariant.source!r} is a condition "
                                                f"(true or false, 1 or 0: both hold); an invariant is a quantity "
                                                f"that must stay >= 0, e.g. '2 - x' for x <= 2")
        outputs = {}
        raw_outputs = r.mapping(body, "outputs", "output name: expression") or {}
        for out in raw_outputs:
            r.identifier(raw_outputs, out)
            fn = r.function(raw_outputs, out, f"mode '{name}' output '{out}'")
            if fn is not None:
                outputs[out] = fn
        terminal = body.get("terminal", False)
        if not isinstance(terminal, bool):
            r.error(r.where(body, "terminal"), f"mode '{name}': 'terminal' must be true or false")
            terminal = False
        task = tasks.read_task(r, body, str(name), control, states, vector_states) if "task" in body else None
        if task is not None:
            _add_task_laws(r, body, str(name), task, control, outputs, flow)
        modes.append(Mode(str(name), flow, invariant, outputs, terminal, location=where,
                          tags=r.tags(body, f"mode '{name}'"), task=task))
    return modes


def _read_transitions(r, data, modes) -> list:
    """The transitions of the model's ``transitions`` list, each checked; one per source mode of an entry."""
    transitions = []
    raw_transitions = data.get("transitions")
    if raw_transitions is None:   # absent, or 'transitions:' with nothing after it
        raw_transitions = []
    if not isinstance(raw_transitions, list):
        r.error(r.where(data, "transitions"), f"field 'transitions' must be a list of mappings, got "
                                              f"{kind_of(raw_transitions)}")
        raw_transitions = []
    for index, body in enumerate(raw_transitions):
        transitions += _read_entry(r, index, body, raw_transitions.where(index), modes)
    return transitions




def _read_entry(r, index: int, body, where, modes) -> list:
    """The transitions of entry ``index`` of the list (one per source mode), checked."""
    transitions = []
    if not isinstance(body, dict):
        r.error(where, "each transition must be a mapping with 'from', 'to' and a 'guard', 'when' or 'every'")
        return []
    r.unknown_keys(body, TRANSITION_KEYS, f"transition {index + 1}")
    r.description(body, f"transition {index + 1}")
    for key in ("from", "to"):
        if key not in body:
            r.error(where, f"transition {index + 1}: missing field '{key}' (a mode name)")
    name = r.name(body, f"{{from}}->{body.get('to')}#{index + 1}", f"transition {index + 1}")
    sources = r.sources(body, name, modes)
    if len(sources) == 1:   # one transition: its messages name it as the trace will
        name = name.replace("{from}", sources[0])
    guard = r.function(body, "guard", f"transition '{name}' guard") if "guard" in body else None
    if getattr(guard, "truth", False):
        r.error(r.where(body, "guard"), f"transition '{name}': guard {guard.source!r} is a condition (true or "
                                        f"false, 1 or 0: it jumps onto zero, never through it, so its "
                                        f"instant is not located and a rising one never fires); a guard is "
                                        f"a quantity whose zero crossing is the event, e.g. 'x - 1' with "
                                        f"direction: rising for x reaching 1; a condition belongs in 'when'")
    when = r.function(body, "when", f"transition '{name}' when") if "when" in body else None
    direction = body.get("direction", "either")
    if not isinstance(direction, str) or direction not in DIRECTIONS:
        r.error(r.where(body, "direction"), f"transition '{name}': direction must be rising, falling or "
                                            f"either, got {direction!r}")
        direction = "either"
    reset = r.functions(body, "reset", f"transition '{name}' reset", f"transition '{name}': 'reset' must map names "
                                                                      f"to expressions or be a 'module:function' "
                                                                      f"reference")
    priority = body.get("priority", 0)
    if isinstance(priority, bool) or not isinstance(priority, int):
        r.error(r.where(body, "priority"), f"transition '{name}': priority must be an integer")
        priority = 0
    if isinstance(body.get("every"), str) and str(body["every"]).isidentifier():
        period = str(body["every"])
    else:
        period = r.number(body, "every", f"transition '{name}': 'every' (seconds or a parameter name)")
    offset = r.number(body, "offset", f"transition '{name}': 'offset'")
    tags = r.tags(body, f"transition '{name}'")
    retask = body.get("retask", False)
    if not isinstance(retask, bool):
        r.error(r.where(body, "retask"), f"transition '{name}': 'retask' must be true or false (true: the "
                                         f"task of its target changes here, kappa is set again)")
        retask = False
    for mode_from in sources:   # one transition per source mode, named after it when there are several
        target = str(body.get("to")).replace("{from}", mode_from)   # to: "{from}", a self-loop of each
        transitions.append(Transition(name.replace("{from}", mode_from), mode_from, target, guard,
                                      DIRECTIONS[direction], when, reset, priority, period, offset,
                                      order=index, location=where, tags=tags, retask=retask,
                                      field_locations={key: r.where(body, key) for key in
                                                       ("from", "to", "every") if key in body}))

    return transitions


def _read_options(r, data) -> dict:
    """The model's solver options, each checked where it is written."""
    options = {}
    raw_options = r.mapping(data, "options", "solver options") or {}
    r.unknown_keys(raw_options, OPTION_KEYS, "options")
    for key in raw_options:
        if key == "method":
            value = raw_options[key]
        elif key in OPTION_KEYS:
            value = r.number(raw_options, key, f"option '{key}'", infinite=True)
            if value is None:
                continue
            if key == "guard_samples":
                if value < 0 or math.isinf(value) or value != int(value):
                    r.error(r.where(raw_options, key),
                            f"option 'guard_samples' must be a whole number >= 0, got {value:g}")
                    continue
                value = int(value)
            elif key == "guard_spacing" and not value > 0:
                r.error(r.where(raw_options, key),
                        f"option 'guard_spacing' must be a number of seconds > 0 (.inf: no bound), got {value:g}")
                continue
        else:
            continue
        problem = (None if key in ("guard_samples", "guard_spacing")
                   else solver_option_problem(key, value, classes=False))
        if problem:
            r.error(r.where(raw_options, key), f"option '{key}' {problem}")
            continue
        options[key] = value
    return options


def _discrete_value(r, container, key, constants, values):
    """A discrete variable's initial value: a literal, or the name of one of the model's ``constants``
    (``coll_track: NONE``), whose value it takes."""
    raw = container[key]
    if isinstance(raw, str) and raw in constants:
        return values[raw]
    if isinstance(raw, str) and raw.isidentifier() and constants:
        r.error(r.where(container, key), f"discrete variable '{key}': {raw!r} is not a constant of the model; "
                                         f"constants are {', '.join(constants)} (or give a number, a bool or a list)")
        return 0.0
    return r.value(container, key, "discrete variable")


def build_automaton(data: Any, source: str, allow_modules=()) -> Automaton:
    """Turn located YAML data into an :class:`Automaton` (see :func:`load_model`)."""
    r = Reader(source, allow_modules)
    if not isinstance(data, dict):
        raise ModelError("a model must be a YAML mapping with 'states', 'modes' and 'initial'",
                         Location(source, 1, 1))
    r.unknown_keys(data, TOP_KEYS, "the model")
    r.description(data, "the model")

    # where each name is declared, for the checks of the whole model (a name taken twice, or reserved)
    states, vector_states, names_at = vectors.read_states(r, data)
    params, discrete, raw_constants = _read_values(r, data, names_at)
    control = tasks.read_control(r, data)
    signals = _read_signals(r, data, names_at)
    options = _read_options(r, data)

    raw_modes = r.mapping(data, "modes", "mode name: {flow: ...}", required=True) or {}
    modes = _read_modes(r, raw_modes, control, states, vector_states)
    tasks.declare(r, data, control, discrete, {mode.name: mode.task for mode in modes if mode.task is not None})

    transitions = _read_transitions(r, data, modes)
    if control is not None:
        tasks.check_switches(r, {mode.name: mode for mode in modes}, transitions, control)
    initial, initial_mode, initial_state = _read_initial(r, data, discrete, vector_states)

    model_name = r.name(data, Path(source).stem, "the model")
    if r.errors and not (states and raw_modes):
        raise ModelError(diagnostics=r.errors)   # the checks of the whole model would only repeat these
    where_initial = initial.where("mode") if isinstance(initial, LocatedDict) else Location(source, 0, 0)
    try:
        with warnings.catch_warnings():
            if r.errors:   # rejected anyway: its warnings are noise
                warnings.simplefilter("ignore")
            automaton = Automaton(name=model_name, states=states, modes=modes,
                                  transitions=transitions, initial_mode=initial_mode, initial_state=initial_state,
                                  params=params, discrete=discrete, signals=signals, source=source, options=options,
                                  initial_location=initial.where() if isinstance(initial, LocatedDict) else None,
                                  name_locations=names_at, control=control,
                                  vectors=vector_states, constants=frozenset(raw_constants))
    except ModelError as exc:
        raise _with_reading_errors(r, exc, where_initial, source) from None
    except Exception:
        if r.errors:   # what could be read did not make a model: the reading errors say why
            raise ModelError(diagnostics=r.errors) from None
        raise
    if r.errors:
        raise ModelError(diagnostics=r.errors)
    return automaton


def _read_values(r: Reader, data, names_at: dict) -> tuple[dict, dict, dict]:
    """``constants``, ``params`` and ``discrete``: the parameters (constants among them), the discrete
    variables' initial values, and the constants as written; each name's place recorded in ``names_at``."""
    params = {}
    raw_constants = r.mapping(data, "constants", "name: value, fixed for every run") or {}
    for key in raw_constants:
        params[key] = r.value(raw_constants, key, "constant")
    raw_params = r.mapping(data, "params", "parameter values") or {}
    for key in raw_params:
        if key in raw_constants:
            r.error(r.where_key(raw_params, key), f"parameter {key!r} is declared under 'constants' too; a name is "
                                                  f"one or the other")
        params[key] = r.value(raw_params, key, "parameter")
    discrete = {}
    raw_discrete = r.mapping(data, "discrete", "discrete variables and their initial values") or {}
    for key in raw_discrete:
        discrete[key] = _discrete_value(r, raw_discrete, key, raw_constants, params)
    for kind, raw in (("constant", raw_constants), ("parameter", raw_params), ("discrete variable", raw_discrete)):
        for key in raw:
            names_at[kind, key] = r.where_key(raw, key)
            r.identifier(raw, key)
    return params, discrete, raw_constants


def _read_signals(r: Reader, data, names_at: dict) -> dict:
    """``signals``: derived quantities, name: expression (or ``module:function``)."""
    signals = {}
    raw_signals = r.mapping(data, "signals", "derived quantities, name: expression") or {}
    for key in raw_signals:
        names_at["signal", key] = r.where_key(raw_signals, key)
        r.identifier(raw_signals, key)
        fn = r.function(raw_signals, key, f"signal '{key}'")
        if fn is not None:
            signals[key] = fn
    return signals


def _read_initial(r: Reader, data, discrete: dict, vector_states: dict) -> tuple:
    """``initial``: its mapping, the initial mode, the initial states; the initial discrete values it gives
    replace those of ``discrete``."""
    initial = (r.mapping(data, "initial", "{mode: ..., state: {...}}", required=True)
               or LocatedDict(location=r.where(data, "initial")))
    if isinstance(initial, LocatedDict):
        r.unknown_keys(initial, INITIAL_KEYS, "initial")
    initial_mode = str(initial.get("mode", ""))
    if "mode" not in initial and isinstance(data.get("initial"), dict):
        r.error(r.where(data, "initial"), "initial: missing field 'mode'")
    initial_state = {}
    raw_state = r.mapping(initial, "state", "state name: value") or {}
    for key in raw_state:
        if key in vector_states:
            value = vectors.read_value(r, raw_state, key, len(vector_states[key]))
        else:
            value = r.number(raw_state, key, f"initial state '{key}'")
        if value is not None:
            initial_state[key] = value
    raw_initial_discrete = r.mapping(initial, "discrete", "discrete name: value") or {}
    for key in raw_initial_discrete:
        if key not in discrete:
            r.error(raw_initial_discrete.where_key(key), f"initial discrete value for {key!r}, which is not declared "
                                                         f"under 'discrete'")
        else:
            discrete[key] = r.value(raw_initial_discrete, key, "discrete variable")
    return initial, initial_mode, initial_state


def _with_reading_errors(r: Reader, exc: ModelError, where_initial: Location, source: str) -> ModelError:
    """The checks of the whole model (names, modes, references) with what could be read: every problem at
    once, in the order of the file."""
    fixed = [(where_initial if loc.line == 0 and "initial" in msg else
              (loc if loc.line else Location(source, 1, 1)), msg) for loc, msg in exc.diagnostics]
    # one found where a reading error is (a transition without 'from' has 'from: None') follows from it
    read = {(loc.line, loc.col) for loc, _ in r.errors}
    fixed = [(loc, msg) for loc, msg in fixed if (loc.line, loc.col) not in read]
    return ModelError(diagnostics=sorted(r.errors + fixed, key=lambda d: (d[0].line, d[0].col)))
