"""Time events: a clock transition's period checked against the run, and its ticks ``offset + k*period``.

A tick is a float; the engine stops a segment on it exactly and fires the clock there.  These are pure
functions of the offset, the period and an instant, so that the arithmetic of ticks is tested alone.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import SimulationError

#: a clock's period must span at least this many floats near the end of the run (its ticks, offset + k*period,
#: are rounded to floats; finer, they collapse onto each other)
TICK_SPACINGS = 100


def periods(automaton, params, t0: float, t_end: float, max_events: int) -> dict:
    """``{transition name: period}`` of every clock transition of ``automaton`` (a parameter's value where the
    period names one); a SimulationError for a period the floats of the run cannot keep apart, or one that
    would tick more than ``max_events`` times over the run (found at once, not after minutes of ticks)."""
    found = {}
    for tr in automaton.transitions:
        if tr.period is None:
            continue
        value = params[tr.period] if isinstance(tr.period, str) else tr.period
        found[tr.name] = period = float(value)
        # ticks closer than the spacing of floats near the end of the run cannot be told apart there,
        # nor near the offset the ticks offset + k*period are counted from
        offset = 0.0 if tr.offset is None else abs(tr.offset)
        spacing = np.spacing(max(1.0, abs(t0), abs(t_end), offset))
        if period != period or period == math.inf or 0 < period < TICK_SPACINGS * spacing:
            far = offset > max(abs(t0), abs(t_end))   # the offset, not the run, limits it
            raise SimulationError(
                f"transition {tr.name!r}: a period of {period!r} s cannot be kept "
                + (f"from its offset {tr.offset!r}" if far else f"up to t={t_end!r}")
                + f", where floats are {spacing:.2g} s apart: give a period of at least "
                  f"{TICK_SPACINGS * spacing:.2g} s (<= 0 disables it)"
                + (" or an offset nearer the run" if far else ""))
        ticks = (t_end - t0) / period if period > 0 else 0.0
        if ticks > max_events:
            raise SimulationError(
                f"transition {tr.name!r}: every {period:g} s over a run of {t_end - t0:g} s ticks "
                f"{ticks:,.0f} times while its mode lasts, more than max_events={max_events:,} (each event is "
                f"kept in the trace): give a longer period, a shorter run or a larger max_events")
    return found


def next_tick(offset: float, period: float, t: float) -> float:
    """The first tick ``offset + k*period`` (k >= 0) strictly after ``t``."""
    k = max(0, math.floor((t - offset) / period) + 1)
    while k > 0 and offset + (k - 1) * period > t:
        k -= 1
    while offset + k * period <= t:
        k += 1
    return offset + k * period


def is_tick(offset: float, period: float, t: float) -> bool:
    """Is ``t`` itself a tick ``offset + k*period`` (k >= 0), to the float?"""
    if t < offset:
        return False
    k = round((t - offset) / period)
    return offset + k * period == t
