"""The record of one run: samples, segments, events and status."""

from __future__ import annotations

import bisect
import csv
import math
import numbers
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .model import Automaton, is_number
from .outputs import atomic_path, json_text, write_text


def _plain(value: Any):
    """JSON-friendly copy of a number, bool or vector."""
    kind = type(value)
    if kind is float or kind is int or kind is bool or kind is str:   # most values: no isinstance chain
        return value
    if isinstance(value, np.ndarray):
        return [float(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return float(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.bool_,)):
        return bool(value)
    return value


@dataclass
class Event:
    """One firing of a transition at ``t``.

    ``state_before`` and ``discrete_before`` are the values at ``t_s-``,
    ``state_after`` and ``discrete_after`` those after the reset.
    ``skipped`` names transitions that triggered at the same instant and lost
    on priority or declaration order.
    """

    t: float
    source: str
    target: str
    name: str
    kind: str
    state_before: dict
    state_after: dict
    discrete_before: dict
    discrete_after: dict
    skipped: list = field(default_factory=list)
    #: the tags of the transition that fired (``tags:`` in YAML)
    tags: frozenset = frozenset()

    def to_dict(self) -> dict:
        return {
            "t": float(self.t), "source": self.source, "target": self.target, "name": self.name,
            "kind": self.kind, "tags": sorted(self.tags),
            "state_before": {k: _plain(v) for k, v in self.state_before.items()},
            "state_after": {k: _plain(v) for k, v in self.state_after.items()},
            "discrete_before": {k: _plain(v) for k, v in self.discrete_before.items()},
            "discrete_after": {k: _plain(v) for k, v in self.discrete_after.items()},
            "skipped": list(self.skipped),
        }


#: samples a uniform grid may hold (``dt_out`` of :func:`hybrid.simulate`, :meth:`Trace.resample`): a step
#: mistyped by a few orders (1e-9 s over a second) would fill the memory before anything said no
MAX_GRID_SAMPLES = 10_000_000


def check_grid(span: float, dt: float, what: str) -> None:
    """A ValueError when a grid of step ``dt`` over ``span`` seconds holds more than MAX_GRID_SAMPLES."""
    count = span / dt
    if count > MAX_GRID_SAMPLES:
        raise ValueError(f"{what}={dt:g} s over {span:g} s makes {count:.3g} samples, more than "
                         f"{MAX_GRID_SAMPLES:,}; give a step of at least {span / MAX_GRID_SAMPLES:.3g} s")


@dataclass
class Segment:
    """A stretch of time spent in one mode with fixed discrete values."""

    mode: str
    t: np.ndarray
    x: np.ndarray
    discrete: dict
    solution: Any = None  # the dense output: scipy's OdeSolution, a one-step segment's interpolant, or None

    @property
    def t0(self) -> float:
        return float(self.t[0])

    @property
    def t1(self) -> float:
        return float(self.t[-1])

    def at(self, t: float) -> np.ndarray:
        if self.solution is None or self.t0 == self.t1:
            return self.x[-1].copy() if t >= self.t1 else self.x[0].copy()
        return np.asarray(self.solution(t), dtype=float)

    def at_many(self, times) -> np.ndarray:
        """The states at ``times`` (1-D), one row each: :meth:`at` with one call of the dense output, which
        may differ from it in the last bit (a matrix product where :meth:`at` takes a vector one)."""
        times = np.asarray(times, dtype=float).reshape(-1)
        if self.solution is None or self.t0 == self.t1:
            return np.where((times >= self.t1)[:, None], self.x[-1], self.x[0]).astype(float)
        if times.size == 0:
            return np.empty((0, self.x.shape[1]))
        return np.asarray(self.solution(times), dtype=float).reshape(self.x.shape[1], times.size).T


class Trace:
    """What :func:`hybrid.simulate` returns.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Sample times; an event instant appears twice (before and after).
    x : ndarray, shape (n, len(state_names))
    state_names : tuple of str
    modes : list of str
        The mode of each sample.
    events : list of Event
    status : str
        ``completed`` (reached ``t_end``), ``terminal`` (entered a terminal
        mode), ``zeno``, ``chain`` (endless instantaneous chain),
        ``max_events``, ``invariant_violated``, ``solver_failed``, ``error`` or
        ``interrupted`` (Ctrl-C: the trace of :class:`~hybrid.errors.Interrupted`).
    message : str
        Why the run stopped, in words.
    """

    def __init__(self, automaton: Automaton, params: dict):
        self.automaton = automaton
        self.params = dict(params)
        self.state_names = tuple(automaton.states)
        self.segments: list[Segment] = []
        self.events: list[Event] = []
        self.status = "running"
        self.message = ""
        self._cache: dict = {}
        #: the run's cache of what model functions derive from the parameters (``Namespace.cache``), for the
        #: namespaces made from the trace after the run (:meth:`namespace`)
        self.cache: dict = {}

    # -- building ----------------------------------------------------------
    def add_segment(self, segment: Segment) -> None:
        self.segments.append(segment)
        self._cache.clear()

    # -- arrays --------------------------------------------------------------
    def _concat(self):
        if "t" not in self._cache:
            if self.segments:
                self._cache["t"] = np.concatenate([s.t for s in self.segments])
                self._cache["x"] = np.concatenate([s.x for s in self.segments])
                self._cache["modes"] = [s.mode for s in self.segments for _ in s.t]
            else:
                self._cache["t"] = np.zeros(0)
                self._cache["x"] = np.zeros((0, len(self.state_names)))
                self._cache["modes"] = []
        return self._cache

    @property
    def t(self) -> np.ndarray:
        return self._concat()["t"]

    @property
    def x(self) -> np.ndarray:
        return self._concat()["x"]

    @property
    def modes(self) -> list:
        return self._concat()["modes"]

    def state(self, name: str) -> np.ndarray:
        """The samples of one state (of a vector state: a row per sample, a column per component)."""
        parts = self.automaton.vectors.get(name)
        if parts is not None:
            return self.x[:, [self.state_names.index(part) for part in parts]]
        if name not in self.state_names:
            raise KeyError(f"{name!r} is not a state of model {self.automaton.name!r}; states are "
                           f"{list(self.state_names)}")
        return self.x[:, self.state_names.index(name)]

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "t":
            return self.t
        if name in self.state_names or name in self.automaton.vectors:
            return self.state(name)
        return self.discrete(name)

    def discrete(self, name: str) -> np.ndarray:
        """A discrete variable at every sample (rows for vectors)."""
        if name not in self.automaton.discrete:
            raise KeyError(f"{name!r} is not a discrete variable of model {self.automaton.name!r}; they are "
                           f"{sorted(self.automaton.discrete)}")
        values = [s.discrete[name] for s in self.segments for _ in s.t]
        return np.array(values)

    # -- final values ---------------------------------------------------------
    @property
    def final_t(self) -> float:
        return float(self.segments[-1].t1) if self.segments else float("nan")

    @property
    def final_mode(self) -> str:
        return self.segments[-1].mode if self.segments else self.automaton.initial_mode

    @property
    def final_state(self) -> dict:
        if not self.segments:
            return {}
        return dict(zip(self.state_names, (float(v) for v in self.segments[-1].x[-1])))

    @property
    def final_discrete(self) -> dict:
        return dict(self.segments[-1].discrete) if self.segments else dict(self.automaton.discrete)

    # -- queries ----------------------------------------------------------------
    def segment_at(self, t: float) -> Segment:
        """The segment in force at ``t`` (right-continuous at events)."""
        if not self.segments:
            raise ValueError("the trace is empty")
        if not isinstance(t, numbers.Real) or isinstance(t, (bool, np.bool_)):   # a list, text, True
            raise TypeError(f"t must be a number of seconds, got {t!r}"
                            + ("; states_at(times) takes many instants" if np.ndim(t) else ""))
        if not self.segments[0].t0 <= t <= self.final_t:   # nan too
            raise ValueError(f"t={t} is outside the run [{self.segments[0].t0}, {self.final_t}]")
        if "t0" not in self._cache:
            self._cache["t0"] = [seg.t0 for seg in self.segments]
        # the last segment starting at or before t (segments start in time order)
        return self.segments[max(0, bisect.bisect_right(self._cache["t0"], t) - 1)]

    def namespace(self, mode: str, t: float, x, discrete):
        """The namespace of the run's model at a point of the trace (its parameters and its run's cache)."""
        return self.automaton.namespace(mode, float(t), x, discrete, self.params, self.cache)

    def at(self, t: float) -> np.ndarray:
        """The state at any ``t`` of the run, from the dense output."""
        return self.segment_at(t).at(t)

    def states_at(self, times) -> tuple[list, np.ndarray]:
        """The segment in force at each of ``times`` (as :meth:`segment_at`) and the states there, one row
        each: :meth:`at` for many instants, each segment's dense output called once on its instants."""
        times = np.asarray(times, dtype=float).reshape(-1)
        if not self.segments:
            raise ValueError("the trace is empty")
        outside = ~((times >= self.segments[0].t0) & (times <= self.final_t))   # nan too
        if outside.any():
            raise ValueError(f"t={times[outside][0]} is outside the run [{self.segments[0].t0}, {self.final_t}]")
        starts = np.array([seg.t0 for seg in self.segments])
        index = np.maximum(np.searchsorted(starts, times, side="right") - 1, 0)
        states = np.empty((times.size, len(self.state_names)))
        # the instants grouped by segment in one sort (a mask per segment would cost segments x instants:
        # a run with noisy sonars has thousands of segments)
        order = np.argsort(index, kind="stable")
        for group in np.split(order, np.flatnonzero(np.diff(index[order])) + 1):
            if group.size:
                states[group] = self.segments[index[group[0]]].at_many(times[group])
        return [self.segments[i] for i in index], states

    def mode_at(self, t: float) -> str:
        return self.segment_at(t).mode

    def timeline(self) -> list[tuple[str, float, float]]:
        """``(mode, t_enter, t_leave)`` for each stay in a mode."""
        stays: list[list] = []
        for seg in self.segments:
            if stays and stays[-1][0] == seg.mode and stays[-1][2] == seg.t0:
                stays[-1][2] = seg.t1
            else:
                stays.append([seg.mode, seg.t0, seg.t1])
        return [tuple(s) for s in stays]

    def time_in_modes(self) -> dict:
        totals: dict = {m: 0.0 for m in self.automaton.modes}
        for seg in self.segments:
            totals[seg.mode] += seg.t1 - seg.t0
        return totals

    def switches(self) -> list[Event]:
        """Events that change the mode."""
        return [e for e in self.events if e.source != e.target]

    def evaluate(self, quantity: str | Callable, t=None) -> np.ndarray:
        """A signal, output, or function ``f(ns)`` at every sample (or at ``t``).

        At an event instant the value before the event comes from the segment
        that ends there and the value after from the next one.
        """
        model = self.automaton
        if not callable(quantity):
            known = {*model.states, *model.params, *model.discrete, *model.signals,
                     *(name for mode in model.modes.values() for name in mode.outputs), "t"}
            if quantity not in known:
                raise KeyError(f"{quantity!r} is not a state, parameter, discrete variable, signal or output of "
                               f"model {model.name!r}; signals are {sorted(model.signals)}")
        fn = quantity if callable(quantity) else (lambda ns: ns[quantity])
        values = []
        if t is None:
            for seg in self.segments:
                for ti, xi in zip(seg.t, seg.x):
                    values.append(fn(self.namespace(seg.mode, ti, xi, seg.discrete)))
        else:
            times = np.atleast_1d(np.asarray(t, dtype=float))
            for ti, seg, xi in zip(times, *self.states_at(times)):
                values.append(fn(self.namespace(seg.mode, ti, xi, seg.discrete)))
        return np.array(values)

    def sample(self, quantities, times) -> tuple[list, np.ndarray, list]:
        """Several quantities at each of ``times``, in one pass: ``(segments, states, values)``, with the segment
        and the state at each instant (:meth:`states_at`) and ``values[i]`` the list of quantity ``i``'s values.

        A quantity is a name (a signal, an output of the mode in force, a state, a parameter, a discrete
        variable or ``t``) or a model function ``f(ns)``.  They are evaluated together by one compiled program
        per mode (:mod:`hybrid.compiled`; a function marked ``takes_points`` gets the point, no namespace is
        made), and the interpreted way, with a namespace, at an instant where the program fails, so that the
        values and the errors are those of :meth:`evaluate`.
        """
        from .compiled import Program, compilable
        from .points import Point, once
        from .expressions import compile_expression
        segments, states = self.states_at(times)
        model, quantities = self.automaton, list(quantities)
        index = {name: i for i, name in enumerate(model.states)}
        programs: dict = {}   # for this call only: the quantities may be functions made for it

        def program(mode_name: str):
            if mode_name not in programs:
                mode = model.modes[mode_name]
                derived = {**model.signals, **mode.outputs}
                targets = [q if callable(q) else derived.get(q) or compile_expression(q) for q in quantities]
                try:
                    programs[mode_name] = Program(model, mode, targets) if all(map(compilable, targets)) else None
                except Exception:   # noqa: BLE001 - what cannot be compiled is evaluated the interpreted way
                    programs[mode_name] = None
            return programs[mode_name]

        interpreted = [q if callable(q) else (lambda ns, name=q: ns[name]) for q in quantities]
        columns: list = [[] for _ in quantities]
        for ti, seg, xi in zip(np.asarray(times, dtype=float).reshape(-1).tolist(), segments, states):
            found, run = None, program(seg.mode)
            if run is not None:
                x = xi.tolist()
                namespace = once(lambda: self.namespace(seg.mode, ti, xi, seg.discrete))
                point = once(lambda: Point(ti, x, self.params, seg.discrete, self.cache, index))
                try:
                    found = run(ti, x, self.params, seg.discrete, namespace, point)
                except Exception:   # noqa: BLE001 - the interpreted way gives the value or the error
                    found = None
            if found is None:
                ns = self.namespace(seg.mode, ti, xi, seg.discrete)
                found = [f(ns) for f in interpreted]
            for column, value in zip(columns, found):
                column.append(value)
        return segments, states, columns

    def resample(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """States on a uniform grid of step ``dt`` from the dense output."""
        if not is_number(dt) or not 0 < dt < math.inf:
            raise ValueError(f"dt must be a finite number of seconds > 0, got {dt!r}")
        check_grid(self.final_t - self.segments[0].t0, dt, "dt")
        grid = np.arange(self.segments[0].t0, self.final_t + 0.5 * dt, dt)
        grid = grid[grid <= self.final_t]
        return grid, self.states_at(grid)[1]

    # -- export ---------------------------------------------------------------
    def to_dict(self) -> dict:
        """Status, events and final values (the JSON of ``hybrid simulate``)."""
        return {
            "model": self.automaton.name,
            "status": self.status,
            "message": self.message,
            "params": {k: _plain(v) for k, v in self.params.items()},
            "events": [e.to_dict() for e in self.events],
            "timeline": [{"mode": m, "t0": a, "t1": b} for m, a, b in self.timeline()],
            "time_in_modes": self.time_in_modes(),
            "final": {"t": self.final_t, "mode": self.final_mode, "state": self.final_state,
                      "discrete": {k: _plain(v) for k, v in self.final_discrete.items()}},
            "samples": int(len(self.t)),
        }

    def to_json(self, path: str | Path) -> None:
        """The JSON of :meth:`to_dict`, an event (and an entry of the timeline) per line."""
        write_text(path, json_text(self.to_dict(), inline=2))

    def to_csv(self, path: str | Path, signals=()) -> None:
        """One row per sample: t, mode, states, discrete variables (a vector one column per element,
        ``kappa[0]``, ``kappa[1]``, ...), then each of ``signals`` (names of signals or of mode outputs) as the
        model computes it at that sample, a vector one column per element; empty where a mode has no such
        output."""
        columns = []   # (header, name, index or None)
        for name, value in self.automaton.discrete.items():
            if isinstance(value, np.ndarray):
                columns += [(f"{name}[{i}]", name, i) for i in range(len(value))]
            else:
                columns.append((name, name, None))
        values = self._signal_values(signals)
        widths = {name: max((len(v) for v in values[name] if isinstance(v, list)), default=0) for name in signals}
        headers = [h for name in signals for h in ([f"{name}[{i}]" for i in range(widths[name])] or [name])]
        with atomic_path(path) as temporary, open(temporary, "w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(["t", "mode", *self.state_names, *(header for header, _, _ in columns), *headers])
            k = 0
            for seg in self.segments:
                extra = [_plain(seg.discrete[name] if i is None else seg.discrete[name][i]) for _, name, i in columns]
                for ti, xi in zip(seg.t, seg.x):
                    cells = []
                    for name in signals:
                        value = values[name][k]
                        if widths[name]:
                            cells += [repr(v) for v in value] if isinstance(value, list) else [""] * widths[name]
                        else:
                            cells.append("" if value is None else repr(value))
                    writer.writerow([repr(float(ti)), seg.mode, *(repr(float(v)) for v in xi), *extra, *cells])
                    k += 1

    def _signal_values(self, signals) -> dict:
        """``{name: [value at each stored sample]}``: a float, a list of floats for a vector, None where the
        sample's mode has no such output."""
        problem = self.automaton.unknown_signals(signals)
        if problem:
            raise ValueError(problem)
        values = {name: [] for name in signals}
        for seg in self.segments:
            outputs = self.automaton.modes[seg.mode].outputs
            for ti, xi in zip(seg.t, seg.x):
                ns = self.namespace(seg.mode, float(ti), xi, seg.discrete)
                for name in signals:
                    if name not in self.automaton.signals and name not in outputs:
                        values[name].append(None)
                        continue
                    value = np.asarray(ns[name], dtype=float)
                    values[name].append([float(v) for v in value.reshape(-1)] if value.ndim else float(value))
        return values

    def to_npz(self, path: str | Path) -> None:
        """Arrays of the samples (``t``, ``x``, ``mode_index`` into ``mode_names``), one ``discrete_<name>`` per
        discrete variable (a row per sample, a vector's elements in columns; ``discrete_names`` lists them),
        and the events' instants, names, sources and targets.  No array needs pickle to load."""
        mode_names = list(self.automaton.modes)
        path = str(path) if str(path).endswith(".npz") else f"{path}.npz"   # where numpy would write it
        with atomic_path(path) as temporary:
            self._savez(temporary, mode_names)

    def _savez(self, path, mode_names) -> None:
        discrete = {f"discrete_{name}": self.discrete(name) for name in self.automaton.discrete}
        np.savez(path, t=self.t, x=self.x, state_names=np.array(self.state_names),
                 discrete_names=np.array(list(self.automaton.discrete), dtype=str), **discrete,
                 mode_names=np.array(mode_names),
                 mode_index=np.array([mode_names.index(m) for m in self.modes], dtype=int),
                 event_t=np.array([e.t for e in self.events]),
                 event_name=np.array([e.name for e in self.events]),
                 event_source=np.array([e.source for e in self.events]),
                 event_target=np.array([e.target for e in self.events]),
                 status=np.array(self.status))

    def plot(self, path: str | Path | None = None, states=None, ax=None):
        """States over time with mode bands and events marked.

        Returns the matplotlib figure; saves it when ``path`` is given.
        """
        from .plotting import plot_trace
        return plot_trace(self, path=path, states=states, ax=ax)

    def __repr__(self) -> str:
        return (f"Trace(model={self.automaton.name!r}, status={self.status!r}, samples={len(self.t)}, "
                f"events={len(self.events)}, final_mode={self.final_mode!r}, t_final={self.final_t:.6g})")
