"""A run on the metrics' uniform grid: q̇, the blend weights, the clearance, the occlusion flag and the path
errors at every 10 ms, segment by segment over arrays.

Evaluated point by point (:meth:`hybrid.Trace.sample`) this pass cost more than the mission: about 100 µs per
instant for the robot's snapshot, at 14,000 instants.  Over arrays it costs a few milliseconds:

- q̇ is the model's own ``qdot`` expression evaluated over arrays (:func:`hybrid.arrays.evaluate`: its
  branches and conditions made elementwise) with the controllers of eq (1)-(15) from :mod:`vnav.batch`.
  Where that cannot be done (a model function with no array form), under continuous control q̇ is the rate
  of the state, read from the dense output (:func:`hybrid.arrays.rates`): the flow is
  ``(v cos θ, v sin θ, ω, ϖ)`` (eq 1's base), so ``v = ẋ cos θ + ẏ sin θ``, checked against the model's
  ``qdot`` at one instant of each segment (it is off by up to ~1e-4 next to a kink of the law inside a
  solver step); a segment where they differ is evaluated point by point.
- the clearance, the occlusion flag, ``d_occ``, ``d_coll`` and the path errors of eq (9) come from
  :mod:`vnav.batch`, the blend weights of eq (18)-(19) from the model's own expressions evaluated over arrays
  (:func:`hybrid.arrays.evaluate`) with those distances.

Whatever cannot be done so is done point by point, with the same values.
"""

from __future__ import annotations

import math

import numpy as np

from hybrid import arrays
from hybrid.points import once
from hybrid.expressions import CallableRef
from hybrid.model import is_number
from hybrid.trace import check_grid

from .. import batch
from .. import model as functions

#: largest difference (relative to 1 + |q̇|) between q̇ from the state's rate and the model's, at the instant
#: of each segment where they are compared, for the rates to stand for q̇ there (DOP853 at vnav's tolerances
#: agrees to about 1e-9)
QDOT_CHECK = 1e-6

#: what each wanted quantity is, evaluated point by point: names of signals and outputs, or model functions
PARTS = {"qdot": ["qdot"], "mu": ["mu_occ", "mu_coll"], "clearance": ["clearance"], "occluded": ["occluded"],
         "path": [functions.delta, functions.alpha]}


#: a segment's q̇ from the state's rate, before it is checked against the law
RATED = "qdot from the rate"


def uniform_grid(trace, dt):
    """Instants every ``dt`` from the start of the run, and its end."""
    if not (is_number(dt) and math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt: the grid step must be a number of seconds > 0, got {dt!r}")
    check_grid(trace.final_t - trace.segments[0].t0, dt, "dt")
    return np.append(np.arange(trace.segments[0].t0, trace.final_t, dt), trace.final_t)


def _array_signals(trace, shared) -> dict:
    """The model's signals that are vnav functions with an array form (:func:`vnav.model.array_form`), as
    functions that make their values over the segment's states from ``shared()``, its one Batch."""
    given = {}
    for name, signal in trace.automaton.signals.items():
        form = getattr(getattr(signal, "function", None), "over_batch", None)
        if isinstance(signal, CallableRef) and form is not None:
            given[name] = (lambda form=form: form(shared(), trace.params))
    return given


def _law(trace, segment, t, x, given):
    """q̇ at the instants ``t`` of ``segment`` (states ``x``): the model's own ``qdot`` over arrays, or None
    where it cannot be evaluated so."""
    try:
        law = arrays.evaluate(trace, segment, ["qdot"], t, x, given)["qdot"]
    except (arrays.NotVectorized, np.linalg.LinAlgError):
        return None
    return law if law.shape == (len(t), 3) and np.isfinite(law).all() else None


def _signals_over(trace, context, segment, t, x) -> tuple:
    """``(given, shared)``: the model's array-form signals over the states ``x`` of ``segment`` (what
    :func:`hybrid.arrays.evaluate` takes as ``given``), and ``shared()``, the one Batch they are computed from,
    made on first use with the Context ``context()``."""
    def made():
        columns = [trace.automaton.state_index(name) for name in ("x", "y", "theta", "pan")]
        l = x[:, trace.automaton.state_index("l")] if "l" in trace.automaton.states else None   # e_coll reads it
        return batch.Batch(context(), x[:, columns], segment.discrete, t, l)
    shared = once(made)
    return _array_signals(trace, shared), shared


def laws_at(trace, points) -> list:
    """q̇ at each ``(segment, t, x)`` of ``points`` (the model's ``qdot`` with that segment's discrete values at
    the state ``x``): the points of one segment, or of segments that differ only in :data:`PER_INSTANT`, over
    arrays; None for a point where that cannot be done (evaluate it point by point)."""
    context = once(lambda: functions.context(trace, trace.params))   # a vnav model's only
    by_segment = {}
    for i, (segment, _, _) in enumerate(points):
        by_segment.setdefault(id(segment), (segment, []))[1].append(i)
    blocks = [(segment, np.array(index), np.array([points[i][1] for i in index], dtype=float),
               np.vstack([points[i][2] for i in index]).astype(float)) for segment, index in by_segment.values()]
    out = [None] * len(points)
    for segment, index, t, x in _merged(blocks):
        law = _law(trace, segment, t, x, _signals_over(trace, context, segment, t, x)[0])
        if law is not None:
            for k, i in enumerate(index):
                out[i] = law[k]
    return out


def _block(trace, ctx, segment, t, x, wanted, has_mu) -> dict:
    """What of ``wanted`` this segment gives over arrays (each missing one is evaluated point by point)."""
    out = {}
    columns = [trace.automaton.state_index(name) for name in ("x", "y", "theta", "pan")]
    given, shared = _signals_over(trace, lambda: ctx, segment, t, x)
    for name in wanted:
        if name == "qdot":
            law = _law(trace, segment, t, x, given)
            if law is not None:
                out[name] = law
            elif not trace.params.get("hold"):   # else, under continuous control, the state's rate (checked)
                rate = arrays.rates(segment, t)
                theta = x[:, columns[2]]
                v = rate[:, columns[0]] * np.cos(theta) + rate[:, columns[1]] * np.sin(theta)
                out[RATED] = np.column_stack([v, rate[:, columns[2]], rate[:, columns[3]]])
        elif name == "path":
            if "side" in segment.discrete:
                out[name] = np.column_stack(shared().path)
        elif name == "mu" and not has_mu:
            out[name] = np.full((len(t), 2), math.nan)
        else:
            try:
                got = arrays.evaluate(trace, segment, PARTS[name], t, x, given)
            except arrays.NotVectorized:
                continue
            out[name] = np.column_stack([got[n] for n in PARTS[name]])
    return out


#: the discrete variables none of the grid's quantities read: the held control ``u`` (only the flow reads it,
#: through ``qa``), which a hold changes at every sample, so that the samples of one stay in a mode are taken
#: together (tests/test_batch.py holds the result to the point-by-point one)
UNREAD = frozenset({"u"})
#: discrete variables the grid's quantities may take one per instant: the sonar ring's firing and the sensor
#: tracked, which change at every firing (every 40 ms with noise: thousands of segments a run, each a Batch
#: of four instants cost more than the mission); a :class:`vnav.batch.Batch` takes them per state
PER_INSTANT = frozenset({"sonar_k", "sonar_n"})


def _same_choices(a: dict, b: dict) -> bool:
    if a.keys() != b.keys():
        return False
    return all(k in UNREAD or k in PER_INSTANT or _equal(a[k], b[k]) for k in a)


_NUMBERS = (int, float, bool, str)


def _equal(u, v) -> bool:
    """``np.array_equal`` of two discrete values, without numpy for two plain numbers (thousands of blocks)."""
    if type(u) in _NUMBERS and type(v) in _NUMBERS:
        return u == v
    return np.array_equal(np.asarray(u), np.asarray(v))


class _Stay:
    """Segments of one mode with the same choices taken together: the mode, and the discrete values with those
    of :data:`PER_INSTANT` as a column (one per instant, what expressions over arrays read); no dense output,
    so that a q̇ is never read from one segment's rates at another's instants."""

    solution = None

    def __init__(self, first, discrete, t):
        self.mode, self.discrete, self.x = first.mode, discrete, first.x
        self.t0, self.t1 = float(t[0]), float(t[-1])


def _choices_key(block) -> tuple:
    """A key equal for the blocks :func:`_same_choices` may take together (it confirms): the mode and the
    discrete values that matter, an array by its bytes (in the order of the run's discrete values, which every
    segment keeps; blocks whose keys differ only in order would stay apart, never be taken together wrongly)."""
    segment = block[0]
    return (segment.mode,) + tuple(
        (k, v if type(v) in _NUMBERS else (np.shape(v), np.asarray(v).tobytes()))
        for k, v in segment.discrete.items() if k not in UNREAD and k not in PER_INSTANT)


def _merged(blocks) -> list:
    """The blocks in one mode whose discrete values differ only in what no quantity reads (:data:`UNREAD`) or
    in what may be one per instant (:data:`PER_INSTANT`), as one, in time order: a hold's samples and the
    sonar's firings, and the stays a chattering choice comes back to (a retarget between two dangers every
    few ms: a Batch of a few instants each cost more than their arithmetic)."""
    groups: dict = {}
    for block in sorted(blocks, key=lambda b: b[1][0]):
        found = groups.setdefault(_choices_key(block), [])
        for group in found:
            if _same_choices(group[0][0].discrete, block[0].discrete):
                group.append(block)
                break
        else:
            found.append([block])
    out = []
    for group in sorted((g for found in groups.values() for g in found), key=lambda g: g[0][1][0]):
        if len(group) == 1:
            out.append(group[0])
            continue
        index, t, x = (np.concatenate([block[k] for block in group]) for k in (1, 2, 3))
        discrete = dict(group[0][0].discrete)
        for name in PER_INSTANT & discrete.keys():
            discrete[name] = np.concatenate([np.full(len(b[1]), b[0].discrete[name]) for b in group])[:, None]
        out.append((_Stay(group[0][0], discrete, t), index, t, x))
    return out


def _checked(trace, blocks, qdots):
    """The segments whose q̇ from the state's rate agrees with the model's ``qdot`` at the middle of their
    instants (one point-wise evaluation per segment)."""
    keys = [k for k in qdots if np.isfinite(qdots[k]).all()]
    if not keys:
        return set()
    middles = [len(blocks[k][1]) // 2 for k in keys]
    _, _, (model_qdot,) = trace.sample(["qdot"], [blocks[k][2][m] for k, m in zip(keys, middles)])
    good = set()
    for k, m, reference in zip(keys, middles, model_qdot):
        reference = np.asarray(reference, dtype=float)
        if np.all(np.abs(qdots[k][m] - reference) <= QDOT_CHECK * (1.0 + np.abs(reference))):
            good.add(k)
    return good


def _pointwise(trace, grid, index, name, has_mu):
    """Quantity ``name`` at ``grid[index]``, point by point."""
    if name == "mu" and not has_mu:
        return np.full((len(index), 2), math.nan)
    _, _, columns = trace.sample(PARTS[name], grid[index])
    if name == "qdot":
        return np.array([np.asarray(v, dtype=float) for v in columns[0]]).reshape(len(index), 3)
    return np.column_stack([np.asarray(c, dtype=float) for c in columns])


def grid_values(trace, dt, wanted, vectorized: bool = True):
    """``(grid, states, modes, values)`` on the uniform grid of step ``dt``: ``values[name]`` for ``name`` in
    ``wanted`` among ``qdot`` (n × 3), ``mu`` ((μ_occ, μ_coll), nan without them), ``clearance``, ``occluded``
    (1 or 0) and ``path`` ((δ, α)); ``vectorized=False`` evaluates everything point by point (the reference
    the tests compare with)."""
    grid = uniform_grid(trace, dt)
    found = trace.states_at(grid)
    segments, states = found
    has_mu = "mu_occ" in trace.automaton.signals and "mu_coll" in trace.automaton.signals
    values = {name: np.full((len(grid), 3 if name == "qdot" else len(PARTS[name])), math.nan) for name in wanted}
    todo = {name: [] for name in wanted}
    if vectorized:
        ctx = functions.context(trace, trace.params)
        blocks = _merged(arrays.blocks(trace, grid, found))   # a hold's samples, the sonar's firings together
        done = [_block(trace, ctx, seg, t, x, wanted, has_mu) for seg, _, t, x in blocks]
        # q̇ from the state's rate stands for the law only where it agrees with the model's at one instant
        for k in _checked(trace, blocks, {k: d[RATED] for k, d in enumerate(done) if RATED in d}):
            done[k]["qdot"] = done[k][RATED]
        for k, ((_, index, _, _), got) in enumerate(zip(blocks, done)):
            for name in wanted:
                if name in got:
                    values[name][index] = got[name]
                else:
                    todo[name].append(index)
    else:
        todo = {name: [np.arange(len(grid))] for name in wanted}
    for name, pieces in todo.items():
        if pieces:
            index = np.concatenate(pieces)
            values[name][index] = _pointwise(trace, grid, index, name, has_mu)
    for name in ("clearance", "occluded"):
        if name in values:
            values[name] = values[name][:, 0]
    return grid, states, [seg.mode for seg in segments], values
