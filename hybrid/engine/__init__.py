"""Event-driven simulation of a hybrid automaton (the driver and its parts).

:mod:`~hybrid.engine.run` holds the run of one automaton; :mod:`~hybrid.engine.stepper` steps scipy's
solvers and finds the roots of the event functions; :mod:`~hybrid.engine.zeno` says when the events call for
a stop; :mod:`~hybrid.engine.options` holds the settings, which check themselves.  The semantics are written out in
``docs/framework.md``.
"""

from .options import EventOptions, Options, SolverOptions  # noqa: F401
from .run import *  # noqa: F401,F403
from .run import _Run, UserFunctionError, simulate  # noqa: F401
