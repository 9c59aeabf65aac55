"""The functions vnav's YAML automata reference (``vnav.model:NAME``).

Each is a model function ``f(ns)`` in the sense of :mod:`hybrid`: it reads
states, parameters and discrete variables from the namespace and returns a
number or a vector.  The heavy work is done once per evaluation point by the
signal ``snap`` (a :class:`~vnav.system.Snapshot`), which the others read.

States of every vnav model: ``x, y, theta, pan, l`` (``l`` the curvilinear
abscissa, ``l̇ = v``).  Discrete variables read here: ``c_l`` (so that
``l - v_r t - c_l`` is the first component of ``e_coll``), ``side`` (ε),
and the choices that change only at events: ``occ_track`` (the danger
avoided, Remark 1), ``coll_track`` (the obstacle collision avoidance
follows), ``sonar_n`` (the sonar ``d_coll`` and ``θ_det`` come from) and
``sonar_k`` (the firing of the ring in effect, for its noise).  Each has a
guard here that makes its change an event (``occ_switch``, ``coll_switch``,
``sonar_switch``) and a function giving the new value for the reset.
"""

from __future__ import annotations

import numpy as np

from hybrid.points import Point, Points, takes_points

from .batch import Batch, metres, occ_tracked
from .compiled import CompiledSnapshot
from .sensors import NONE, metres as _metres
from .system import Context, Snapshot

#: the parameters the functions of this module read, through the run's Context (vnav.system) or by name: with
#: the names the models' expressions read (hybrid.Automaton.expression_names) they are what a run depends on,
#: so that a sweep of any other parameter, which changes no run, is said to do nothing (tests/test_rooms.py
#: checks this list against the code's own subscripts)
READS = frozenset({
    "Dx", "Cx", "Cy", "camera_height", "body_radius", "focal_px", "width_px", "landmark", "s_star", "z_star",
    "obstacles", "D_minus", "D_0", "D_plus", "d_minus", "d_0", "d_plus", "lambda_vs", "lambda_oa", "lambda_ca",
    "beta_oa", "beta_ca", "k_coll", "v_r", "damping_oa", "sonar", "sonar_noise", "seed", "eps_bord_px",
    "sonar_margin_m", "retarget_px", "retarget_m", "sonar_period"})

#: where the run's Context is kept in ``Namespace.cache``
CONTEXT_KEY = "vnav.context"


def context(ns, params=None) -> Context:
    """The run's constants, built once per run from its parameters (``ns`` itself, or ``params``: a trace's)
    and kept in the run's cache (``ns.cache``, which the namespaces of one run and of its trace share)."""
    ctx = ns.cache.get(CONTEXT_KEY)
    if ctx is None:
        ctx = ns.cache[CONTEXT_KEY] = Context.from_params(ns if params is None else params)
    return ctx


SNAPSHOT_KEY = "vnav.snap"
BATCH_KEY = "vnav.batch"


def _batch(points: Points) -> Batch:
    """The sensing over many points of a segment (:class:`vnav.batch.Batch`), made once for all the guards
    evaluated there (kept in the points' ``memo``)."""
    found = points.memo.get(BATCH_KEY)
    if found is None:
        states = np.column_stack([points.state(name) for name in ("x", "y", "theta", "pan")])
        found = points.memo[BATCH_KEY] = Batch(context(points), states, points.discrete, points.t, points.state("l"))
    return found


def array_form(form):
    """Give a function of this module its values over many states of one segment: ``form(batch, params)``,
    from a :class:`vnav.batch.Batch`.  ``over_batch`` is that form (the metrics' grid calls it), and
    ``over_arrays`` the framework's (:func:`hybrid.points.over_arrays`: the guards inside a solver step)."""
    def attach(function):
        function.over_batch = form
        function.over_arrays = lambda points: form(_batch(points), points.params)
        return function
    return attach


def _snap(v) -> Snapshot:
    """The snapshot at ``v``'s point: the signal ``snap`` of a namespace (computed once there), or made once
    in a compiled program's :class:`~hybrid.points.Point` (its ``memo``, shared by the flow and the guards
    evaluated at that point)."""
    if type(v) is Point:
        snap = v.memo.get(SNAPSHOT_KEY)
        if snap is None:
            snap = v.memo[SNAPSHOT_KEY] = _snapshot_of(context(v), v.t, v.state, v.discrete)
        return snap
    return v["snap"]


@takes_points
def snapshot(ns) -> Snapshot:
    """The signal ``snap``: every quantity of the paper at this point (:class:`~vnav.system.Snapshot`)."""
    if type(ns) is Point:
        return _snap(ns)
    discrete = {name: ns[name] for name in ("c_l", "side", "occ_chosen", "occ_track", "coll_track", "sonar_n",
                                            "sonar_k") if name in ns}
    return _snapshot_of(context(ns), ns["t"], lambda name: ns[name], discrete)


def _snapshot_of(ctx, t: float, state, discrete) -> Snapshot:
    """The snapshot at ``t`` with states ``state(name)`` and the discrete choices in ``discrete``."""
    l_offset = state("l") - ctx.gains["v_r"] * t - discrete["c_l"]
    tracked = occ_tracked(discrete)
    coll = int(discrete["coll_track"]) if "coll_track" in discrete else NONE
    sensor = int(discrete["sonar_n"]) if "sonar_n" in discrete else NONE
    kind = Snapshot if ctx.kernel is None else CompiledSnapshot   # the same numbers (vnav.compiled)
    return kind(ctx, t, (state("x"), state("y"), state("theta"), state("pan")), l_offset, discrete["side"],
                    tracked, coll if coll != NONE else None,
                    sensor if sensor != NONE else None, int(discrete["sonar_k"]) if "sonar_k" in discrete else 0)


@takes_points
def occ_best(ns):
    """Index of the nearest danger to the features (Remark 1)."""
    return int(_snap(ns).nearest_to_track.source)


def _occ_switch(b, p):
    focal = b.ctx.camera.focal_px
    d_occ, d_bord, _ = b.occlusion
    value = (d_occ - b.nearest_to_track[0]) * focal - p["retarget_px"]
    if b.tracked is not None and b.tracked >= 0:
        leaving = (0.5 * b.ctx.eps_bord - d_bord) * focal
        value = np.where(leaving > value, leaving, value)   # max(value, leaving), as Python chooses
    return np.where(b.tracked_lost, float(p["retarget_px"]), value)


@array_form(_occ_switch)
@takes_points
def occ_switch(ns):
    """Positive when the avoided danger must be re-selected (Remark 1, with hysteresis).

    Three cases: another danger is nearer than the tracked one by
    ``retarget_px``; the tracked obstacle is leaving the image (its border is
    within ``eps_bord_px / 2`` of the side: occlusion avoidance drives it
    there, and right on the side it flickers in and out of the image); or the
    tracked danger is gone for another reason (the guard then jumps to
    ``retarget_px`` and the root finder locates the instant).  Without these
    the danger would fall back to the nearest one silently, a jump of
    ``q̇_oa`` inside a flow that no reset could make continuous.  An obstacle
    whose border is within ``eps_bord_px`` of the side is never chosen
    (:attr:`vnav.system.Snapshot.nearest_to_track`), so one that has left is
    tracked again only once it is ``retarget_px`` nearer than the side.
    """
    snap = _snap(ns)
    if snap.tracked_lost:
        return float(ns["retarget_px"])
    focal = snap.ctx.camera.focal_px
    value = (snap.occlusion.d_occ - snap.nearest_to_track.d_occ) * focal - ns["retarget_px"]
    if snap.tracked is not None and snap.tracked >= 0:
        value = max(value, (0.5 * snap.ctx.eps_bord - snap.occlusion.d_bord) * focal)
    return value


@array_form(lambda b, p: b.occluded.astype(float))
@takes_points
def occluded(ns):
    """1 when an obstacle in the image overlaps the landmark, else 0."""
    return 1.0 if _snap(ns).occluded else 0.0


def _px(value, ns):
    return float(value) * _snap(ns).ctx.camera.focal_px


# -- scalar signals used by guards ----------------------------------------------------
@array_form(lambda b, p: b.occlusion[0] * b.ctx.camera.focal_px)
@takes_points
def d_occ_px(ns):
    """``d_occ`` in pixels (section 2.4.1)."""
    return _snap(ns).d_occ_px


@array_form(lambda b, p: np.where(b.occlusion[2] < 0, float(p["width_px"]), b.occlusion[1] * b.ctx.camera.focal_px))
@takes_points
def d_bord_px(ns):
    """``d_bord`` in pixels for an obstacle.

    When the nearest danger is an image side there is no object to leave the
    image, so the leaving condition ``d_bord = 0`` cannot hold: the signal
    is then the image width (the task function itself uses ``d_bord = 0``).
    """
    o = _snap(ns).occlusion
    if o.source < 0:
        return float(ns["width_px"])
    return _px(o.d_bord, ns)


@takes_points
def occluder(ns):
    """Index of the obstacle behind ``d_occ`` (-1, -2: an image side)."""
    return float(_snap(ns).occlusion.source)


@array_form(lambda b, p: metres(b.proximity.d_coll))
@takes_points
def d_coll(ns):
    """Distance from the body to the surface of the obstacle collision avoidance acts on (m):
    the tracked one during an avoidance, else the nearest; NO_OBSTACLE_M (1 km) when none is sensed."""
    return _snap(ns).d_coll_m


def _nearer_by(tracked, near, margin: float) -> float:
    """How much nearer ``near`` is than ``tracked`` beyond ``margin`` (m): the hysteresis test of
    every re-selection of what collision avoidance acts on (positive: re-select)."""
    return _metres(tracked.d_coll) - _metres(near.d_coll) - margin


@array_form(lambda b, p: metres(b.true_clearance))
@takes_points
def clearance(ns):
    """Distance from the body to the nearest obstacle surface (m) from the geometry, also when
    the robot senses with its sonars: 0 is contact."""
    return _metres(_snap(ns).true_clearance)


@array_form(lambda b, p: b.nearest_proximity.index.astype(float))
@takes_points
def nearest_obstacle(ns):
    """Index of the nearest obstacle (NONE: none sensed)."""
    return float(_snap(ns).nearest_proximity.index)


def _coll_switch(b, p):
    margin = float(p["retarget_m"])
    if b.coll_tracked is None or b.ctx.sonar:
        return np.full(b.n, -margin)
    near, tracked = b.nearest_proximity, b.proximity
    return np.where(near.index == tracked.index, -margin, metres(tracked.d_coll) - metres(near.d_coll) - margin)


@array_form(_coll_switch)
@takes_points
def coll_switch(ns):
    """Positive once another obstacle is nearer than the tracked one by ``retarget_m``.

    Collision avoidance follows ξ0 of one obstacle (eq 9-10).  Where two
    obstacles are closer than the paper's 2 (d+ + body) the nearest one can
    change during an avoidance; re-selecting it silently would make ``q̇_ca``
    jump inside a flow.  This guard makes the change an event, where the
    reset picks the nearest obstacle, a new ε and ``c_l`` (and, for dynamical
    sequencing, a new κ).  Negative when nothing is tracked.
    """
    snap = _snap(ns)
    if snap.coll_tracked is None or snap.ctx.sonar:     # the sonar ring: sonar_switch instead
        return -float(ns["retarget_m"])
    near, tracked = snap.nearest_proximity, snap.proximity
    if near.index == tracked.index:
        return -float(ns["retarget_m"])
    return _nearer_by(tracked, near, float(ns["retarget_m"]))


@array_form(lambda b, p: b.feature_error_px)
@takes_points
def feature_error_px(ns):
    return _snap(ns).feature_error_px


@array_form(lambda b, p: b.path[0])
@takes_points
def delta(ns):
    return float(_snap(ns).path[0])


@array_form(lambda b, p: b.path[1])
@takes_points
def alpha(ns):
    return float(_snap(ns).path[1])


# -- controllers (section 3.1.1) and task values ------------------------------------------
@array_form(lambda b, p: b.qdot_vs)
@takes_points
def qdot_vs(ns):
    return _snap(ns).qdot_vs


@array_form(lambda b, p: b.qdot_oa)
@takes_points
def qdot_oa(ns):
    return _snap(ns).qdot_oa


@array_form(lambda b, p: b.qdot_ca)
@takes_points
def qdot_ca(ns):
    return _snap(ns).qdot_ca


@array_form(lambda b, p: b.e_vs)
@takes_points
def e_vs(ns):
    return _snap(ns).e_vs


@array_form(lambda b, p: b.e_oa)
@takes_points
def e_oa(ns):
    return _snap(ns).e_oa


@array_form(lambda b, p: b.e_ca)
@takes_points
def e_ca(ns):
    return _snap(ns).e_ca


@array_form(lambda b, p: b.J_vs)
@takes_points
def J_vs(ns):
    return _snap(ns).J_vs


# -- entering collision avoidance --------------------------------------------------------------
@takes_points
def side_now(ns):
    """ε chosen at the onset of an avoidance: keep the obstacle on the side it is on."""
    return 1.0 if _snap(ns).nearest_proximity.theta_det < 0 else -1.0


def _l_offset_entry(ctx) -> float:
    """``l - v_r t`` at the start of an avoidance: ``-v_r / λ_ca``, the value at
    which ``v_ca = -λ_ca (l - v_r t) = v_r`` (eq 10, 15): the controller asks for
    the reference speed from the first instant."""
    return -ctx.gains["v_r"] / ctx.gains["lambda_ca"]


@takes_points
def c_l_now(ns):
    """``c_l`` such that ``l - v_r t - c_l`` starts at ``-v_r / λ_ca``."""
    snap = _snap(ns)
    return ns["l"] - snap.ctx.gains["v_r"] * ns["t"] - _l_offset_entry(snap.ctx)


@takes_points
def sonar_best(ns):
    """The sensor with the smallest reading (NONE with exact geometry)."""
    snap = _snap(ns)
    return snap.nearest_proximity.sensor if snap.ctx.sonar else NONE


def _sonar_switch(b, p):
    margin = b.ctx.sonar_margin
    if not b.ctx.sonar or b.sonar_n is None:
        return np.full(b.n, -margin)
    value = metres(b.proximity.d_coll) - metres(b.nearest_proximity.d_coll) - margin
    return np.where(np.asarray(b.sonar_n) == NONE, -margin, value)   # a sensor per state, some NONE


@array_form(_sonar_switch)
@takes_points
def sonar_switch(ns):
    """Positive once another sensor reads less than the tracked one by ``sonar_margin_m``.

    Section 2.5.1 takes ``d_coll`` from the smallest reading and
    ``θ_det = 2 n π / 16`` from its sensor, so ``α`` (and ``q̇_ca``) jumps by
    2π/16 where two readings cross.  Left inside the flow, such a jump can
    turn into sliding along the crossing, where an adaptive integrator stalls;
    here the sensor is tracked, the change is an event with hysteresis, and
    dynamical sequencing recomputes κ there.  Negative with exact geometry.
    """
    snap = _snap(ns)
    margin = snap.ctx.sonar_margin
    if not snap.ctx.sonar or snap.sonar_n is None:
        return -margin
    return _nearer_by(snap.proximity, snap.nearest_proximity, margin)


@takes_points
def sonar_tick(ns) -> int:
    """Number of the ring's firing at this tick (``t / sonar_period``).  Counting from time, not
    from events, makes a second firing at the same instant (a mode entered on a tick) a no-op."""
    return int(round(ns["t"] / ns["sonar_period"]))


@takes_points
def sonar_fired(ns):
    """The sensor to track once the ring has fired at this tick (reset of ``sonar_fire``): new
    noise, and the same sensor unless another then reads less by ``sonar_margin_m``."""
    after = _snap(ns).but(sonar_k=sonar_tick(ns))
    if after.sonar_n is None or not after.ctx.sonar:
        return NONE if after.sonar_n is None else after.sonar_n
    if _nearer_by(after.proximity, after.nearest_proximity, after.ctx.sonar_margin) > 0:
        return after.nearest_proximity.sensor
    return after.sonar_n
