"""Event-driven simulation of a hybrid automaton.

The driver integrates one mode at a time with :func:`scipy.integrate.solve_ivp`.
Each guard of an enabled outgoing transition becomes a terminal event
function, so the switching instant ``t_s`` is found by root finding on the
solver's dense output.  Time events (``every``) end a segment exactly on
their tick.  The semantics are written out in ``docs/framework.md``; in
short:

* **Urgency.**  At the start, and at every event instant, a transition
  without guard fires at once if its ``when`` holds; a transition whose
  guard was not already watched in the mode (the mode was just entered, or
  its ``when`` just became true) fires at once if its guard is strictly
  inside its firing region (``g > tol`` for ``rising``, ``g < -tol`` for
  ``falling``).  Guards already watched, and a self-loop that has just
  fired, fire only on crossings.
* **Re-arming.**  A guard on a root (it fired, was skipped or was urgent at
  this instant, or the mode was just entered) and within ``guard_tol`` of
  zero at the start of a segment counts as zero there; it fires only if the
  flow then really moves it into its firing region.  A watched guard on no
  root, strictly on its non-firing side, fires at its crossing however close.
  Zero counts as the firing side: a guard that reaches zero and stays there
  fires on arriving, one that sits on zero or leaves it does not fire.
* **Jumps.**  A self-loop's reset that carries a watched guard across zero
  fires it at that instant; one that puts it on zero (within ``guard_tol``,
  not back on its old side) fires it there if the flow then moves it inwards.
* **Simultaneity.**  Guards whose roots lie within ``simultaneous_tol`` of
  the first one trigger together; the highest ``priority`` wins, then the
  earliest declared; the others are recorded as skipped.  A tick due at the
  instant competes by the same rule; when it wins, the best guard follows
  it at that instant if still on its firing side.
* **Resets** see the state, discrete variables and source-mode outputs at
  ``t_s-`` and assign all their targets at once.
* **Stops** never lose the trace: ``zeno`` (``zeno_events`` events within
  ``zeno_window`` seconds, or shrinking gaps between events down to the
  resolution of t or at a rate that puts the accumulation point within
  ``ACCUMULATION_AHEAD`` and ``zeno_window``), ``chain`` (``max_chain`` events at one instant),
  ``max_events``, ``invariant_violated``, ``solver_failed``, ``error`` (an
  exception in a model function, named in ``Trace.message``); Ctrl-C raises
  :class:`~hybrid.errors.Interrupted`, a KeyboardInterrupt that carries the
  trace up to it (status ``interrupted``).
"""

from __future__ import annotations

import math

import numpy as np

from .. import tasks
from ..errors import Interrupted
from ..model import Automaton, Transition
from ..trace import Event, Segment, Trace
from . import clocks, search
from .crossings import Crossings, _rank
from .evaluate import KEPT_NAMESPACES, Evaluation, UserFunctionError, _call  # noqa: F401 - public names
from .jumps import Jumps
from .options import SOLVER_DEFAULTS, Options
from .stepper import INTERRUPTED, STEP_LIMIT, integrate
from .zeno import ACCUMULATION_AHEAD, SHRINKING_GAPS, UNRESOLVED_ULPS, EventHistory  # noqa: F401 - public names

#: the solver's defaults (hybrid.engine.options.SOLVER_DEFAULTS), under their old name
DEFAULTS = SOLVER_DEFAULTS


class _Run(Crossings, Jumps, Evaluation):
    """State of one simulation; each concern is a small method (evaluating the model: :class:`Evaluation`;
    what a firing does to the state: :class:`Jumps`; the checks for crossings: :class:`Crossings`)."""

    def __init__(self, automaton: Automaton, t_end: float, params: dict, options: Options, *, t0: float,
                 mode: str, x0, discrete: dict):
        self.model = automaton
        self.t_end = float(t_end)
        self.params = params
        self.options = options.solver.for_solver()
        self.max_steps = self.steps_left = options.events.max_steps
        self.t, self.mode, self.x, self.d = float(t0), mode, np.asarray(x0, dtype=float), discrete
        self.dt_out = options.dt_out
        events = options.events
        self.history = EventHistory(events.max_events, events.zeno_events, events.zeno_window, events.max_chain)
        self.guard_tol, self.simultaneous_tol = events.guard_tol, events.simultaneous_tol
        self.guard_samples = events.guard_samples   # points inside each solver step where every guard is checked
        self.guard_spacing = events.guard_spacing   # and the longest time between two of them
        self.trace = Trace(automaton, params)
        self.clock_fired: dict[str, float] = {}
        self.watched: set[str] = set()  # guards watched by the solver in the mode's last segment
        # guards at a root at the instant rooted_t (they fired, were skipped, or were urgent there): on zero
        # just after, their value is the root finder's residual, and re-arming applies to them
        self.rooted: set[str] = set()
        self.rooted_t = math.nan
        # guards a self-loop's reset put on their boundary at rooted_t while the flow carries them inwards
        self.landed: set[str] = set()
        # the guards that crossed beside the one in landed that a tick outranked at rooted_t: skipped when it fires
        self.companions: dict[str, list] = {}
        self.progress = options.progress
        # the step the solver proposed at the end of a segment that a clock's tick ended: the next segment
        # starts with it, as one solver going on would, while only clocks' self-loops fire at the tick (their
        # resets change discrete values, as a hold's sample or a sensor's firing does: no new initial-step
        # search, which costs a flow evaluation, at every tick); None after any other event
        self.carried_step: float | None = None
        self._kept_ns: dict = {}   # the last namespaces ns() made: {key: (discrete values, namespace)}
        self._kept_points: dict = {}   # the same for the points of compiled programs (hybrid.points.Point)
        self._at_namespace: dict = {}  # {(kind, id): (namespace, values)}: what a mode's programs gave at the last ones
        self._mode_programs: dict = {}  # {(kind, mode): (transitions, program)}
        self._flow_programs: dict = {}  # {mode: its flow's program, or None}
        self._state_index = {name: i for i, name in enumerate(automaton.states)}
        self.periods = clocks.periods(automaton, params, self.t, self.t_end, options.events.max_events)

    # -- clocks ----------------------------------------------------------------
    def _offset(self, tr: Transition) -> float:
        return self.periods[tr.name] if tr.offset is None else tr.offset

    def clock_active(self, tr: Transition) -> bool:
        return tr.is_clock and self.periods[tr.name] > 0

    def next_tick(self, tr: Transition, t: float) -> float:
        """First tick of ``tr`` strictly after ``t`` (``offset + k*period``)."""
        return clocks.next_tick(self._offset(tr), self.periods[tr.name], t)

    def clock_due(self, tr: Transition, t: float) -> bool:
        if self.clock_fired.get(tr.name) == t:
            return False
        return clocks.is_tick(self._offset(tr), self.periods[tr.name], t)

    # -- firing ---------------------------------------------------------------
    def _side(self, tr: Transition, g: float) -> int:
        """+1 strictly inside ``tr``'s firing region, -1 strictly outside, 0 within ``guard_tol``."""
        return search.side(g, tr.direction, self.guard_tol)

    def fire(self, tr: Transition, t: float, x_minus: np.ndarray, kind: str, skipped=()) -> bool:
        """Fire ``tr`` at ``t``; False when the run must stop."""
        self.t, self.x = t, x_minus   # where the run is if the reset fails
        x_plus, d_plus = self.apply_reset(tr, t, x_minus)
        if tasks.enters_task(self.model, tr):
            q_minus = self.control_at(self.ns(t, x_minus, mode=tr.source), f"transition {tr.name!r}")
            x_plus, d_plus = self.enter_task(tr.target, t, q_minus, x_plus, d_plus)
        jumped, landed, moved_off = set(), {}, False
        if tr.target == tr.source:   # the values at t_s- and after the reset, shared by both checks
            before = self.ns(t, x_minus, mode=tr.source)
            after = self.ns(t, x_plus, mode=tr.target, d=d_plus)
            jumped, landed = self._jumped(tr, before, after)
            moved_off = self._moved_off_by_reset(tr, before, after)
        if t != self.rooted_t:
            self.rooted, self.rooted_t, self.landed, self.companions = set(), t, set(), {}
        self.landed.discard(tr.name)
        skipped = [*skipped, *self.companions.pop(tr.name, ())]
        self.rooted.update(s.name for s in skipped)
        if not moved_off:
            self.rooted.add(tr.name)
        names = self.model.states
        self.trace.events.append(Event(
            t=t, source=tr.source, target=tr.target, name=tr.name, kind=kind,
            state_before=dict(zip(names, map(float, x_minus))), state_after=dict(zip(names, map(float, x_plus))),
            discrete_before=dict(self.d), discrete_after=dict(d_plus), skipped=[s.name for s in skipped],
            tags=tr.tags))
        self.t, self.x, self.d, self.mode = t, x_plus, d_plus, tr.target
        if tr.target != tr.source:
            self.watched, self.landed = set(), set()
        else:
            if tr.guard is not None:
                self.watched.add(tr.name)  # taken: it fires again only on a new crossing
            self.watched -= jumped         # crossed by the reset: urgent now
            # put on its boundary by the reset: urgent now if the flow carries it inwards (a state reset to
            # the threshold and still rising), else watched as before (re-armed at the next segment)
            for other, came_from, g1 in landed.values():
                if (self._ahead(other, t, x_plus) - g1) * came_from < 0:
                    self.landed.add(other.name)
        if tr.is_clock:
            self.clock_fired[tr.name] = t
        if not (tr.is_clock and tr.target == tr.source and np.array_equal(x_plus, x_minus)):
            self.carried_step = None
        stop = self.history.fired(t, tr.name, tr.source, tr.target)
        return True if stop is None else self.stop(*stop)

    def stop(self, status: str, message: str) -> bool:
        self.trace.status, self.trace.message = status, message
        return False

    def urgent(self) -> list[Transition]:
        """Transitions that must fire at the current instant, best first."""
        ns = self.ns(self.t, self.x)
        found = []
        for tr in self.enabled_among(self.model.outgoing(self.mode), ns):
            if tr.is_clock:
                if self.clock_active(tr) and self.clock_due(tr, self.t):
                    found.append(tr)
            elif tr.guard is None:
                found.append(tr)
            elif tr.name in self.landed:
                if self._side(tr, self.guard(tr, ns)) >= 0:   # still there (no later reset moved it back)
                    found.append(tr)
            elif tr.name not in self.watched:
                g = self.guard(tr, ns)
                if (tr.direction > 0 and g > self.guard_tol) or (tr.direction < 0 and g < -self.guard_tol):
                    found.append(tr)
        return sorted(found, key=_rank)

    def settle(self) -> bool:
        """Fire instantaneous transitions until none is due; False to stop."""
        while True:
            if self.model.modes[self.mode].terminal:
                return self.stop("terminal", f"entered terminal mode {self.mode!r} at t={self.t!r}")
            found = self.urgent()
            if not found:
                return True
            best = found[0]
            kind = "clock" if best.is_clock else "instant"
            if not self.fire(best, self.t, self.x.copy(), kind, skipped=found[1:]):
                return False

    # -- integration ------------------------------------------------------------
    def segment(self) -> bool:
        """Integrate the current mode to its next event; False to stop."""
        t_start, x_start = self.t, self.x.copy()
        ns0 = self.ns(t_start, x_start)
        mode = self.model.modes[self.mode]
        enabled = self.enabled_among(self.model.outgoing(self.mode), ns0)
        guards = [tr for tr in enabled if tr.guard is not None]
        clocks = [tr for tr in enabled if self.clock_active(tr)]
        t_tick = min((self.next_tick(tr, t_start) for tr in clocks), default=math.inf)
        watched_before = self.watched
        rooted = self.rooted if self.rooted_t == t_start else set()
        self.watched = {tr.name for tr in guards}
        t_stop = min(self.t_end, t_tick)

        values = self.watched_values(guards, mode.invariant is not None)
        events, neutral, owner = self._watch(guards, ns0, values, t_start, watched_before, rooted)
        if mode.invariant is not None:
            held = self.invariant(mode, ns0)
            if held < -self.guard_tol:   # entered (or started) outside it: the solver would only see it rise
                return self.stop("invariant_violated", f"the invariant of mode {self.mode!r} is {held!r} < 0 at "
                                                       f"t={t_start!r}, where the run entered the mode, and no "
                                                       f"transition was enabled")
            events.append(self._invariant_function(values, len(guards), t_start))
            owner.append(len(guards))

        while True:
            try:
                found = self._integrate(guards, events, neutral, owner, t_start, x_start, t_stop, values)
                break
            except UserFunctionError as exc:
                # a function failed at a point the solver reached inside this segment (a stage past the domain
                # of a flow, a step end past that of a guard): what came before it is kept, and a guard that
                # crosses before it still fires, by integrating again to halfway there; at the resolution of t
                # the run ends with the error, its trace up to that point
                t_stop = self._short_of(exc, t_start)
        return found is not None and self._end(found, clocks, t_start, t_stop, t_tick)

    def _watch(self, guards, ns0, values, t_start: float, watched_before, rooted) -> tuple[list, list, list]:
        """The solver's event functions of ``guards``: one per guard, two for an 'either' guard (its rising and
        its falling view); ``(events, neutral, owner)``, ``neutral[k]`` whether guard k is re-armed on zero,
        ``owner[i]`` the index in guards of ``events[i]``."""
        events, neutral, owner = [], [], []
        for index, tr in enumerate(guards):
            g0 = self.guard(tr, ns0)
            # within guard_tol of zero counts as zero (re-arming), except for a guard strictly on its
            # non-firing side that was watched before and is no root residual: it is approaching zero
            # (another event ended the segment just before its crossing, or its own reset moved it)
            approaching = (tr.direction != 0 and g0 * tr.direction < 0 and tr.name in watched_before
                           and tr.name not in rooted)
            neutral.append(abs(g0) <= self.guard_tol and not approaching)
            for direction in (1, -1) if tr.direction == 0 else (tr.direction,):
                events.append(self._event_function(values, index, direction, t_start, neutral[-1]))
                owner.append(index)
        return events, neutral, owner

    def _end(self, found, clocks, t_start: float, t_stop: float, t_tick: float) -> bool:
        """Record the segment :meth:`_integrate` found and fire what ends it; False to stop."""
        sol, first, t_s, x_minus, triggered = found
        if triggered:
            tick = self._outranking_tick(clocks, triggered, t_start, t_s, t_stop, t_tick)
            if tick is not None:
                # the segment ends on the tick, which fires first; the best of the guards that cross with it
                # follows at that instant if it is still on its firing side (urgent()), the others are skipped
                x_tick = sol.at(t_tick)
                sol.t[-1], sol.y[:, -1] = t_tick, x_tick
                self.record(sol)
                self.t, self.x = t_tick, x_tick
                self.rooted, self.rooted_t = {tr.name for tr in triggered}, t_tick
                self.landed, self.companions = {triggered[0].name}, {triggered[0].name: triggered[1:]}
                return self.settle()
        self.record(sol)
        if t_s is not None:
            if not triggered:
                self.t, self.x = t_s, x_minus
                return self.stop("invariant_violated", f"the invariant of mode {self.mode!r} became negative at "
                                                       f"t={t_s!r} and no transition was enabled")
            if not self.fire(triggered[0], t_s, x_minus, "guard", skipped=triggered[1:]):
                return False
        else:
            self.t, self.x = float(sol.t[-1]), np.asarray(sol.y[:, -1], dtype=float)
            if t_stop == t_tick:
                self.t = t_tick  # exact tick, not the solver's rounding of it
                self.carried_step = sol.h_next
        return self.settle()

    def _short_of(self, exc: UserFunctionError, t_start: float) -> float:
        """Where to end a segment again after ``exc`` was raised at a point the solver reached in it: halfway
        there; ``exc`` itself when that point is the segment's start or within the resolution of t of it."""
        t_fail = exc.t
        if t_fail is None or not t_fail - t_start > UNRESOLVED_ULPS * np.spacing(max(1.0, abs(t_start))):
            raise exc
        return t_start + 0.5 * (t_fail - t_start)

    def _solver_options(self, span: float) -> dict:
        """The solver's options for a segment of ``span`` seconds: the run's, and the first step the last
        segment handed on (:attr:`carried_step`) where the run gives none, no longer than the span."""
        opts = {k: v for k, v in self.options.items() if v is not None}
        carried, self.carried_step = self.carried_step, None
        if "first_step" not in opts and carried is not None and carried > 0 and math.isfinite(carried):
            opts["first_step"] = carried
        if "first_step" in opts:   # solve_ivp refuses a first step longer than the span (a tick's segment)
            opts["first_step"] = min(opts["first_step"], span)
        return opts

    def _integrate(self, guards, events, neutral, owner, t_start: float, x_start, t_stop: float, values):
        """solve_ivp from ``t_start`` to ``t_stop`` and the checks inside its steps: ``(sol, first, t_s, x_minus,
        triggered)`` (``t_s`` None: no event before ``t_stop``; ``triggered`` the guards crossing at ``t_s``, best
        first, empty for the invariant), or None when the solver failed (the run is stopped)."""
        sol = integrate(self.flow, t_start, x_start, t_stop, events, self._solver_options(t_stop - t_start),
                        max_steps=self.steps_left)
        self.steps_left -= len(sol.interpolants)
        if sol.status in (-1, STEP_LIMIT, INTERRUPTED):   # what the solver did is kept, then the run ends
            if len(sol.t) > 1:
                self.record(sol)
                self.t, self.x = float(sol.t[-1]), np.asarray(sol.y[:, -1], dtype=float)
            if sol.status == INTERRUPTED:
                raise KeyboardInterrupt
            if sol.status == STEP_LIMIT:
                self.stop("step_limit", f"the solver took max_steps={self.max_steps} steps in all, at t={self.t!r} "
                                        f"in mode {self.mode!r}; raise max_steps for a longer run, or try "
                                        f"method='Radau' or 'LSODA' if the flow is stiff (an explicit method "
                                        f"takes tiny steps on it)")
            else:
                self.stop("solver_failed", f"the solver failed in mode {self.mode!r} at t={sol.t[-1]!r}: "
                                           f"{sol.message}")
            return None
        first, t_s, x_minus = None, None, None
        if sol.status == 1:
            found, t_s, x_minus = sol.event
            first = owner[found]
        if sol.status == 1 and first < len(guards):
            moved = self._past_jump(guards[first], lambda t, i=first: values(t, sol.at(t))[i], t_s)
            if moved != t_s:   # the segment then ends where the event is
                t_s, x_minus = moved, sol.at(moved)
                sol.t = np.append(sol.t[:-1], t_s)
                sol.y = np.column_stack([sol.y[:, :-1], x_minus])
        # crossings the solver's sign checks at its step ends cannot see: first in the first step, then inside
        # every step up to the first event found so far (not again the solver's own root on a finer bracket)
        earlier = self._first_step_crossing(guards, neutral, sol, t_start, values)
        if earlier is not None and t_s is not None and earlier[1] >= t_s:
            earlier = None
        t_seen = t_s if earlier is None else earlier[1]
        neutral_events = [index < len(guards) and neutral[index] for index in owner]   # the invariant: never
        cutoff = math.inf if t_seen is None else t_seen - self.simultaneous_tol * max(1.0, abs(t_seen))
        inside = self._crossing_inside_steps(events, neutral_events, sol, t_start,
                                             float(sol.t[-1]) if t_seen is None else t_seen,
                                             getattr(values, "columns_at", None), cutoff,
                                             getattr(values, "exact", False))
        if inside is not None and inside[1] < cutoff:
            earlier = (owner[inside[0]], inside[1])
        if earlier is not None:
            first, t_s = earlier
            x_minus = sol.at(t_s)
            keep = sol.t < t_s
            sol.t = np.append(sol.t[keep], t_s)
            sol.y = np.column_stack([sol.y[:, keep], x_minus])
        triggered = []
        if t_s is not None:
            # the guard whose root this is triggers whatever its values beside t_s say: it is not asked
            triggered = [tr for i, tr in enumerate(guards)
                         if i == first or self._crosses(tr, lambda t, i=i: values(t, sol.at(t))[i], t_s, t_start)]
            triggered.sort(key=_rank)
        return sol, first, t_s, x_minus, triggered

    def record(self, sol) -> None:
        t, x = np.asarray(sol.t, dtype=float), np.asarray(sol.y, dtype=float).T
        dense = sol.dense
        if self.dt_out and len(t) > 1:
            inner = np.arange(math.floor(t[0] / self.dt_out) + 1, math.ceil(t[-1] / self.dt_out)) * self.dt_out
            inner = inner[(inner > t[0]) & (inner < t[-1])]
            grid = np.concatenate([[t[0]], inner, [t[-1]]])
            x = np.vstack([x[0], dense(inner).T.reshape(len(inner), -1), x[-1]]) if len(inner) else x[[0, -1]]
            t = grid
        self.trace.add_segment(Segment(self.mode, t, x, dict(self.d), dense))

    def run(self) -> Trace:
        bar, interrupt = None, None
        if self.progress:
            from tqdm.auto import tqdm
            bar = tqdm(total=self.t_end - self.t, unit="s", desc=self.model.name, leave=False)
        try:
            if self.model.modes[self.mode].task is not None:   # started in a task mode: from rest, q̇(t0-) = 0
                self.x, self.d = self.enter_task(self.mode, self.t, np.zeros(self.model.control.size), self.x,
                                                 self.d)
            if self.settle():
                while self.t < self.t_end:
                    t_before = self.t
                    if not self.segment():
                        break
                    if bar is not None:
                        bar.update(self.t - t_before)
                else:
                    self.stop("completed", f"reached t_end={self.t_end!r} in mode {self.mode!r}")
        except UserFunctionError as exc:
            self.stop("error", f"at t={self.t!r} in mode {self.mode!r}: {exc}")
        except KeyboardInterrupt as exc:   # the message once the trace is complete, below
            interrupt = exc
        finally:
            if bar is not None:
                bar.close()
        events = self.trace.events
        if not self.trace.segments or self.trace.final_t < self.t or (events and events[-1].t >= self.trace.final_t):
            # the run ended with an instant (event, stop) after the last segment: add a point for it
            self.trace.add_segment(Segment(self.mode, np.array([self.t]), self.x[None, :].copy(), dict(self.d)))
        if interrupt is not None:
            self.stop("interrupted", f"interrupted (Ctrl-C) in mode {self.mode!r}; the trace holds the run up to "
                                     f"t={self.trace.final_t!r}")
            raise Interrupted(self.trace) from interrupt
        return self.trace

