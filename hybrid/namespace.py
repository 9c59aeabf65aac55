"""The names a model function sees at one instant: :class:`Namespace`.

Every function of a model (flow, guard, reset, signal, output) is ``f(ns)``, where ``ns`` maps ``t``, the
states, parameters, discrete variables, signals and the current mode's outputs to their values at one point;
signals and outputs are computed there on first use.
"""

from __future__ import annotations

from collections.abc import ItemsView, KeysView, Mapping, ValuesView
from typing import TYPE_CHECKING

from .errors import ModelError

if TYPE_CHECKING:   # the types of the annotations; the automaton imports this module
    from .model import Automaton, Mode


class Namespace(dict):
    """Values visible to model functions at one instant: a read-only mapping of names to values.

    Signals and mode outputs are computed on first use and cached, so a
    quantity used by several guards and the flow is computed once per
    evaluation point.  It is a ``dict`` of the values known so far whose
    ``__missing__`` computes the others, so that an expression's names
    (looked up by ``eval``) and ``ns[name]`` in a Python function find a
    known value without a call into Python; what it shows as a mapping
    (``in``, ``get``, iteration, ``len``, ``keys``) includes every signal
    and output, computed or not, and it cannot be changed.
    """

    __slots__ = ("automaton", "mode", "t", "x", "discrete", "param_source", "cache", "_pending")

    def __init__(self, automaton: "Automaton", mode: "Mode", t: float, x, discrete: Mapping,
                 params: Mapping | None = None, cache: dict | None = None):
        self.automaton = automaton
        #: a dict shared by the namespaces of one run (and of its trace), where a model function keeps what it
        #: derives from the parameters, which stay fixed through a run (a fresh one for a namespace alone)
        self.cache = {} if cache is None else cache
        self.mode = mode
        self.t = float(t)
        self.x = x
        self.discrete = discrete
        #: the mapping the parameters came from (the same object for every point of a run), so that
        #: model functions can cache what they derive from the parameters by its identity
        self.param_source = automaton.params if params is None else params
        dict.__init__(self, self.param_source)
        dict.update(self, discrete)
        dict.update(self, zip(automaton.states, x))
        dict.__setitem__(self, "t", self.t)
        self._pending: set = set()

    @property
    def params(self) -> Mapping:
        return {k: dict.__getitem__(self, k) for k in self.automaton.params}

    def __missing__(self, name: str):
        function = self.mode.outputs.get(name) if self.mode is not None else None
        if function is None:
            function = self.automaton.signals.get(name)
        if function is None:
            raise KeyError(name)
        if name in self._pending:
            raise ModelError(f"signal {name!r} depends on itself")
        self._pending.add(name)
        try:
            value = function(self)
        finally:
            self._pending.discard(name)
        dict.__setitem__(self, name, value)
        return value

    def get(self, name, default=None):
        try:
            return self[name]
        except KeyError:
            return default

    def __contains__(self, name) -> bool:
        return (dict.__contains__(self, name) or name in self.automaton.signals
                or (self.mode is not None and name in self.mode.outputs))

    def __iter__(self):
        names = list(dict.keys(self)) + list(self.automaton.signals)
        if self.mode is not None:
            names += list(self.mode.outputs)
        return iter(dict.fromkeys(names))

    def __len__(self) -> int:
        return len(list(iter(self)))

    def keys(self):
        return KeysView(self)

    def items(self):
        return ItemsView(self)

    def values(self):
        return ValuesView(self)

    def __eq__(self, other) -> bool:   # the values of one instant: equal to itself only
        return self is other

    def __ne__(self, other) -> bool:   # dict's would compare the values computed so far
        return self is not other

    def __repr__(self) -> str:
        return f"<Namespace of mode {getattr(self.mode, 'name', None)!r} at t={self.t!r}>"

    def __copy__(self) -> "Namespace":
        """The same instant, with the values computed so far (each computes the others on its own)."""
        other = Namespace.__new__(Namespace)
        for slot in ("automaton", "mode", "t", "x", "discrete", "param_source", "cache"):
            setattr(other, slot, getattr(self, slot))
        other._pending = set()
        dict.update(other, self.known())
        return other

    copy = __copy__

    def __deepcopy__(self, memo) -> "Namespace":
        import copy
        other = self.__copy__()
        other.x = copy.deepcopy(self.x, memo)
        dict.update(other, copy.deepcopy(self.known(), memo))
        return other

    def known(self) -> dict:
        """The values known at this point without computing anything: parameters, discrete variables, states,
        ``t`` and the signals and outputs computed so far."""
        return dict(dict.items(self))

    def _read_only(self, *args, **kwargs):
        raise TypeError("a Namespace is read-only: model functions return values, they do not assign names")

    __setitem__ = __delitem__ = update = pop = popitem = setdefault = clear = __ior__ = _read_only
