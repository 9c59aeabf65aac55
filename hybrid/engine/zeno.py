"""When the events of a run must stop it: chains at one instant, Zeno accumulations, too many events.

:class:`EventHistory` is told of each event as it fires and answers with the stop it calls for, as a pair
``(status, message)``, or None.  The rules (``docs/framework.md``, "Stops"):

* ``chain``: more than ``max_chain`` transitions at one instant;
* ``zeno``: ``zeno_events`` events (at distinct instants) within ``zeno_window`` seconds; or gaps between
  events that shrink ``SHRINKING_GAPS`` times in a row down to the resolution of t, or at a rate that puts
  the accumulation point within ``ACCUMULATION_AHEAD`` and ``zeno_window``;
* ``max_events``: ``max_events`` events in all.
"""

from __future__ import annotations

from collections import deque

import numpy as np

#: two events closer than this many units in the last place of t are at the resolution of the solver: if the
#: gaps between the events before them were shrinking too, the events accumulate (Zeno), whatever zeno_window
#: says (fast accumulations, a bouncing ball with e = 0.1, reach the resolution of t with few events in the
#: window, and the next crossing is then lost)
UNRESOLVED_ULPS, SHRINKING_GAPS = 1000, 5
#: ... or if, at the slowest ratio of those shrinking gaps, the events still to come add up to less than this
#: (s) and than zeno_window: the accumulation point is reached for the solver (BDF and LSODA lose the next
#: crossing of a bouncing ball long before the resolution of t)
ACCUMULATION_AHEAD = 1e-6


class EventHistory:
    """The recent events of a run, as far as its stops need them.

    >>> history = EventHistory(max_events=10, zeno_events=3, zeno_window=1e-3, max_chain=5)
    >>> [history.fired(t, "tick", "a", "a") for t in (0.0, 1e-4, 2e-4)][-1][0]
    'zeno'
    """

    def __init__(self, max_events: int, zeno_events: int, zeno_window: float, max_chain: int):
        self.max_events, self.max_chain, self.zeno_window = max_events, max_chain, zeno_window
        self.recent: deque = deque(maxlen=max(2, zeno_events))   # instants of the last events at distinct instants
        self.gaps: deque = deque(maxlen=SHRINKING_GAPS + 1)      # between those
        self.count, self.last_t = 0, None
        self.same_instant = 0
        self.chain: list[str] = []

    def fired(self, t: float, name: str, source: str, target: str):
        """Record an event at ``t``; the stop it calls for, ``(status, message)``, or None."""
        self.count += 1
        step = f"{name} ({source} -> {target})"
        if self.count > 1 and self.last_t == t:
            self.same_instant += 1
            self.chain.append(step)
        else:
            self.same_instant, self.chain = 0, [step]
        self.last_t = t
        if self.same_instant >= self.max_chain:
            cycle = " ; ".join(dict.fromkeys(self.chain[-8:]))
            return "chain", (f"more than {self.max_chain} transitions fired at t={t!r} without time passing; the "
                             f"chain repeats: {cycle}")
        if self.same_instant == 0:
            stop = self._accumulating(t)
            if stop is not None:
                return "zeno", stop
        if self.count >= self.max_events:
            return "max_events", f"reached max_events={self.max_events} at t={t!r}"
        return None

    def _accumulating(self, t: float) -> str | None:
        """Why the events accumulate at ``t`` (a new instant), or None."""
        if self.recent:
            self.gaps.append(t - self.recent[-1])
        self.recent.append(t)
        recent = self.recent
        if len(recent) == recent.maxlen and recent[-1] - recent[0] < self.zeno_window:
            return (f"{recent.maxlen} events within {recent[-1] - recent[0]:.3g} s (zeno_window={self.zeno_window:g}); "
                    f"stopped at t={t!r}, near the accumulation point")
        gaps = list(self.gaps)
        if len(gaps) < self.gaps.maxlen or not all(later < earlier for earlier, later in zip(gaps, gaps[1:])):
            return None
        if gaps[-1] < UNRESOLVED_ULPS * np.spacing(max(1.0, abs(t))):
            return (f"events {gaps[-1]:.2g} s apart, finer than the solver resolves ({UNRESOLVED_ULPS} units in the "
                    f"last place of t), after gaps shrinking from {gaps[0]:.2g} s; stopped at t={t!r}, near the "
                    f"accumulation point")
        # the gaps shrink at least geometrically: where the next ones, at the slowest ratio seen, add up to less
        # than ACCUMULATION_AHEAD (and zeno_window), the events accumulate that close ahead; a method that
        # resolves the state less finely than DOP853 (BDF, LSODA) loses the next crossing long before the gaps
        # reach the resolution of t
        ratio = max(later / earlier for earlier, later in zip(gaps, gaps[1:]))
        ahead = gaps[-1] * ratio / (1.0 - ratio)
        if ahead < min(self.zeno_window, ACCUMULATION_AHEAD):
            return (f"events at gaps shrinking from {gaps[0]:.2g} to {gaps[-1]:.2g} s, each at most {ratio:.2g} "
                    f"times the one before: at that rate they accumulate within {ahead:.2g} s; stopped at t={t!r}, "
                    f"near the accumulation point")
        return None
