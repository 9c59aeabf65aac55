"""hybrid: hybrid automata with event-driven integration.

>>> from hybrid import load_model, simulate
"""

from .engine import EventOptions, Options, SolverOptions, simulate
from .errors import HybridError, Interrupted, Location, ModelError, SimulationError
from .expressions import model_function
from .loader import build_automaton, load_model
from .model import Automaton, Mode, ModelWarning, Namespace, Transition, as_function
from .trace import Event, Segment, Trace

__all__ = ["model_function", "Automaton", "Event", "EventOptions", "HybridError", "Interrupted", "Location", "Mode", "ModelError", "ModelWarning",
           "Namespace", "Options", "Segment", "SimulationError", "SolverOptions", "Trace", "Transition", "as_function", "build_automaton",
           "load_model", "simulate"]
__version__ = "0.1.0"
