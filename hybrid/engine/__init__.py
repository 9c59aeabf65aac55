"""Event-driven simulation of a hybrid automaton (the driver and its parts).

:mod:`~hybrid.engine.driver` is ``simulate``: its arguments checked, the run started;
:mod:`~hybrid.engine.run` holds the run of one automaton, :mod:`~hybrid.engine.evaluate` how it evaluates the
model at a point, :mod:`~hybrid.engine.search` the event search as pure functions; :mod:`~hybrid.engine.stepper` steps scipy's
solvers and finds the roots of the event functions; :mod:`~hybrid.engine.zeno` says when the events call for
a stop; :mod:`~hybrid.engine.options` holds the settings, which check themselves.  The semantics are written out in
``docs/framework.md``.
"""

from .driver import simulate  # noqa: F401
from .evaluate import UserFunctionError  # noqa: F401
from .options import GUARD_SAMPLES, MAX_STEPS, EventOptions, Options, SolverOptions  # noqa: F401
from .run import *  # noqa: F401,F403
from .run import _Run  # noqa: F401
