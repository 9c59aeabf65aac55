"""What a Python model function is given instead of a namespace: one point of a run (:class:`Point`), or many
points of one segment at once (:class:`Points`) for a function with an array form (:func:`over_arrays`).

A compiled program (:mod:`hybrid.compiled`) calls a function marked :func:`takes_points` with the point
itself, so that no namespace is made there, and the flow and the guards evaluated at one point share what
the functions derived (``Point.memo``). These names are also importable from :mod:`hybrid.compiled`.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .expressions import model_function


def once(make):
    """A function giving ``make()``, called on its first call only (a program asks for the point's namespace
    or :class:`Point` once per Python function it reads, often not at all).

    >>> calls = []
    >>> value = once(lambda: calls.append(1) or len(calls))
    >>> value(), value(), calls
    (1, 1, [1])
    """
    made = []

    def value():
        if not made:
            made.append(make())
        return made[0]
    return value


def takes_points(function):
    """Mark a Python model function as one that may be called with a :class:`Point` instead of a namespace:
    it reads only states, parameters, discrete variables and ``t`` by name (``v["x"]``, ``"name" in v``),
    the run's cache (``v.cache``) and, on a point, its ``memo``; what it derives from other signals it
    computes itself.  A program then calls it with the point, and no namespace is made there.

    >>> @takes_points
    ... def speed(v):
    ...     return abs(v["v"])
    >>> speed.takes_points
    True
    """
    function.takes_points = True
    return model_function(function)


class Point:
    """One point of a run for the Python functions marked :func:`takes_points`: ``t``, the states (a list in
    the model's order), the parameters and discrete variables, the run's cache, and ``memo``, a dict of what
    functions derived at this point (a snapshot the flow and the guards at one point share)."""

    __slots__ = ("t", "x", "params", "discrete", "cache", "memo", "_index")

    def __init__(self, t: float, x, params: Mapping, discrete: Mapping, cache: dict, index: Mapping):
        self.t, self.x, self.params, self.discrete, self.cache = t, x, params, discrete, cache
        self.memo: dict = {}
        self._index = index   # state name -> position in x

    def __getitem__(self, name):
        i = self._index.get(name)
        if i is not None:
            return self.x[i]
        if name == "t":
            return self.t
        if name in self.discrete:
            return self.discrete[name]
        return self.params[name]   # KeyError for any other name: the program is then evaluated the other way

    def __contains__(self, name) -> bool:
        return name in self._index or name == "t" or name in self.discrete or name in self.params

    def state(self, name: str) -> float:
        """The value of state ``name`` (KeyError for a name that is no state)."""
        return self.x[self._index[name]]

    def get(self, name, default=None):
        return self[name] if name in self else default


class Points(Point):
    """Many points of one segment at once, for the Python functions that have an array form
    (:func:`over_arrays`): ``t`` an array, each state an array (``v["x"]``, :meth:`state`), the parameters and
    discrete variables as at one point, and ``states``, the array of shape (points, states)."""

    __slots__ = ("states",)

    def __init__(self, t, states, params: Mapping, discrete: Mapping, cache: dict, index: Mapping):
        states = np.asarray(states, dtype=float)
        super().__init__(np.asarray(t, dtype=float), list(states.T), params, discrete, cache, index)
        self.states = states


def over_arrays(array_form):
    """Give a Python model function marked :func:`takes_points` an array form: ``array_form(points)`` takes a
    :class:`Points` and returns one number per point (an array), the values the function gives at each of
    them.  A segment's guards that read only expressions and such functions are then evaluated at all the
    points of a solver step in one call (:meth:`Program.at_points`).

    >>> @takes_points
    ... def speed(v):
    ...     return abs(v["v"])
    >>> speed = over_arrays(lambda v: np.abs(v["v"]))(speed)
    >>> speed.over_arrays(Points([0.0, 1.0], [[2.0], [-3.0]], {}, {}, {}, {"v": 0})).tolist()
    [2.0, 3.0]
    """
    def attach(function):
        function.over_arrays = array_form
        return function
    return attach
