"""Event-driven simulation of a hybrid automaton (the driver and its parts).

:mod:`~hybrid.engine.driver` is ``simulate``: its arguments checked, the run started;
:mod:`~hybrid.engine.run` holds the run of one automaton, :mod:`~hybrid.engine.evaluate` how it evaluates the
model at a point, :mod:`~hybrid.engine.search` the event search as pure functions; :mod:`~hybrid.engine.stepper` steps scipy's
solvers and finds the roots of the event functions; :mod:`~hybrid.engine.zeno` says when the events call for
a stop; :mod:`~hybrid.engine.options` holds the settings, which check themselves.  The semantics are written out in
``docs/framework.md``.
"""

from .options import GUARD_SAMPLES, MAX_STEPS, EventOptions, Options, SolverOptions  # noqa: F401

#: where each name of the package comes from; imported on first use (PEP 562), since the run needs scipy (half
#: a second to import) and the settings above, which the command lines' help reads, do not
_LAZY = {"simulate": "driver", "UserFunctionError": "evaluate"}


def __getattr__(name):
    import importlib
    module = importlib.import_module(f".{_LAZY.get(name, 'run')}", __name__)
    try:
        value = getattr(module, name)
    except AttributeError:
        raise AttributeError(f"module 'hybrid.engine' has no attribute {name!r}") from None
    globals()[name] = value
    return value
