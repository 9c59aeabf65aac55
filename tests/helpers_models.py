"""Python callables referenced by test models (module 'helpers_models')."""

from hybrid import model_function


@model_function
def exploding_flow(ns):
    if ns["t"] > 0.5:
        raise RuntimeError("sensor unplugged")
    return [1.0]


@model_function
def doubling_reset(ns):
    return {"x": 2 * ns["x"], "n": ns["n"] + 1}


#: how many times ``counted_signal`` was computed at each evaluation point (t, x)
COUNTS: dict = {}


@model_function
def counted_signal(ns):
    key = (ns["t"], ns["x"])
    COUNTS[key] = COUNTS.get(key, 0) + 1
    return ns["x"] - 0.5


@model_function
def truth_guard(ns):
    """A guard written as a condition (x > 1 instead of x - 1)."""
    return ns["x"] > 1


@model_function
def interrupted_flow(ns):
    """x' = 1 until t = 2.5, where a Ctrl-C arrives (a KeyboardInterrupt raised inside the solver's step)."""
    if ns["t"] > 2.5:
        raise KeyboardInterrupt
    return [1.0]


@model_function
def point_signal(v):
    """x + t, counted at each point it is computed at (COUNTS), through the point's memo when it has one."""
    memo = getattr(v, "memo", None)
    if memo is not None and "s" in memo:
        return memo["s"]
    key = ("point", v["t"], v["x"])
    COUNTS[key] = COUNTS.get(key, 0) + 1
    value = v["x"] + v["t"]
    if memo is not None:
        memo["s"] = value
    return value


point_signal.takes_points = True


def _x_plus_t_over_arrays(points):
    """x + t at many points at once (the array form of array_signal)."""
    return points["x"] + points.t


@model_function
def array_signal(v):
    """x + t, at one point or, through its array form, at many."""
    return v["x"] + v["t"]


array_signal.takes_points = True
array_signal.over_arrays = _x_plus_t_over_arrays
