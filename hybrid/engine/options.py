"""The settings of a run, as frozen dataclasses that check themselves.

:class:`SolverOptions` is what the solver gets (method, tolerances, steps), :class:`EventOptions` the limits
and tolerances of the event semantics (``docs/framework.md``), :class:`Options` both with the output grid and
the progress bar.  Each refuses a value no run can take when it is made, with the message
:func:`hybrid.simulate` gives for it; :func:`hybrid.simulate` takes ``options=Options(...)`` or the same
settings as keywords.

>>> Options(solver=SolverOptions(method="RK45", rtol=1e-8), events=EventOptions(guard_samples=0)).solver.rtol
1e-08
>>> EventOptions(max_events=0)
Traceback (most recent call last):
...
hybrid.errors.SimulationError: max_events must be a whole number >= 1, got 0
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

from ..errors import SimulationError
from ..model import is_number, solver_option_problem

#: the solver's settings when neither the model nor the caller gives them
SOLVER_DEFAULTS = {"method": "DOP853", "rtol": 1e-10, "atol": 1e-12, "max_step": math.inf, "first_step": None}
#: points inside each solver step at which every guard (and the invariant) is checked as well as at the step's
#: ends: a guard that crosses zero twice within one step is found when the two crossings are further apart
#: than the step over GUARD_SAMPLES + 1 (docs/framework.md)
GUARD_SAMPLES = 10
#: the longest time between two of those checks (s): a long step gets as many more points as it needs, so that
#: an excursion of a guard longer than this is found whatever the solver's steps (inf: GUARD_SAMPLES alone)
GUARD_SPACING = math.inf
#: solver steps a run may take by default: a vnav mission takes about 200 (2600 under its 100 ms hold), and
#: each step keeps its interpolant (1 to 8 kB, docs/framework.md "Memory"), so a million is a few GB at most
MAX_STEPS = 1_000_000


@dataclass(frozen=True)
class SolverOptions:
    """The solver of a run: a method of :func:`scipy.integrate.solve_ivp` (or an OdeSolver class) and its
    tolerances and step bounds."""

    method: object = SOLVER_DEFAULTS["method"]
    rtol: float = SOLVER_DEFAULTS["rtol"]
    atol: object = SOLVER_DEFAULTS["atol"]
    max_step: float = SOLVER_DEFAULTS["max_step"]
    first_step: float | None = None
    #: where each value came from ('argument', 'model option'), for the messages
    origins: dict = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self):
        for item in fields(self):
            if item.name == "origins":
                continue
            value = getattr(self, item.name)
            problem = None if value is None else solver_option_problem(item.name, value)
            if problem:
                raise SimulationError(f"{self.origins.get(item.name, 'option')} {item.name} {problem}")

    @classmethod
    def resolve(cls, model_options: dict, given: dict) -> "SolverOptions":
        """The defaults, then the model's ``options``, then the caller's values (None: not given)."""
        values, origins = dict(SOLVER_DEFAULTS), {}
        for source, label in ((model_options, "model option"), (given, "argument")):
            for key, value in source.items():
                if key in SOLVER_DEFAULTS and value is not None:
                    values[key], origins[key] = value, label
        return cls(**values, origins=origins)

    def for_solver(self) -> dict:
        """The keywords of scipy's solver classes, with the method."""
        return {k: getattr(self, k) for k in SOLVER_DEFAULTS if getattr(self, k) is not None}


def _whole(name: str, value, minimum: int) -> None:
    if not is_number(value) or not math.isfinite(value) or value < minimum or value != int(value):
        raise SimulationError(f"{name} must be a whole number >= {minimum}, got {value!r}")


@dataclass(frozen=True)
class EventOptions:
    """Limits and tolerances of the event semantics (``docs/framework.md``), and the run's limit on solver
    steps: ``max_steps`` steps in all end the run with status ``step_limit``, the trace kept (a stiff flow
    under an explicit method, or an oscillator to t_end = 1e300, would otherwise run with no end, its memory
    growing)."""

    max_events: int = 100_000
    max_steps: int = MAX_STEPS
    zeno_events: int = 50
    zeno_window: float = 1e-6
    max_chain: int = 100
    guard_tol: float = 1e-9
    simultaneous_tol: float = 1e-9
    guard_samples: int = GUARD_SAMPLES
    guard_spacing: float = GUARD_SPACING

    def __post_init__(self):
        _whole("guard_samples", self.guard_samples, 0)
        if not is_number(self.guard_spacing) or not self.guard_spacing > 0:
            raise SimulationError(f"guard_spacing must be a number of seconds > 0 (inf: no bound), got "
                                  f"{self.guard_spacing!r}")
        object.__setattr__(self, "guard_spacing", float(self.guard_spacing))
        for name in ("max_events", "max_steps", "zeno_events", "max_chain"):
            _whole(name, getattr(self, name), 1)
        for name in ("zeno_window", "guard_tol", "simultaneous_tol"):
            value = getattr(self, name)
            if not is_number(value) or not 0 <= value < math.inf:
                raise SimulationError(f"{name} must be a finite number >= 0, got {value!r}")
        object.__setattr__(self, "guard_samples", int(self.guard_samples))


@dataclass(frozen=True)
class Options:
    """All the settings of a run: the solver's, the events', the output grid (``dt_out``, None: the solver's
    steps) and a progress bar."""

    solver: SolverOptions = field(default_factory=SolverOptions)
    events: EventOptions = field(default_factory=EventOptions)
    dt_out: float | None = None
    progress: bool = False

    def __post_init__(self):
        if not isinstance(self.solver, SolverOptions) or not isinstance(self.events, EventOptions):
            raise SimulationError("Options takes solver=SolverOptions(...) and events=EventOptions(...), got "
                                  f"{type(self.solver).__name__} and {type(self.events).__name__}")
        if self.dt_out is not None and (not is_number(self.dt_out) or not 0 < self.dt_out < math.inf):
            raise SimulationError(f"dt_out must be a finite number > 0 (or None: the solver's steps), got "
                                  f"{self.dt_out!r}")
