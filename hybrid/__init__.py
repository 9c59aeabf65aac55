"""hybrid: hybrid automata with event-driven integration.

>>> from hybrid import load_model, simulate
"""

from .errors import HybridError, Interrupted, Location, ModelError, SimulationError
from .expressions import model_function
from .loader import build_automaton, load_model
from .model import Automaton, Mode, ModelWarning, Namespace, Transition, as_function
from .trace import Event, Segment, Trace

__all__ = ["model_function", "Automaton", "Event", "EventOptions", "HybridError", "Interrupted", "Location", "Mode", "ModelError", "ModelWarning",
           "Namespace", "Options", "Segment", "SimulationError", "SolverOptions", "Trace", "Transition", "as_function", "build_automaton",
           "load_model", "simulate"]
__version__ = "0.1.0"

#: what comes from the engine, imported on first use (PEP 562): the engine needs scipy, half a second to
#: import, which a command's --help or a usage error need not wait for
_ENGINE = ("EventOptions", "Options", "SolverOptions", "simulate")


def __getattr__(name):
    if name in _ENGINE:
        from . import engine
        return getattr(engine, name)
    raise AttributeError(f"module 'hybrid' has no attribute {name!r}")
