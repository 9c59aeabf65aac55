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

import math

import numpy as np

from .system import Context, Snapshot

#: where the run's Context is kept in ``Namespace.cache``
CONTEXT_KEY = "vnav.context"


def context(ns) -> Context:
    """The run's constants, built once per run from its parameters and kept in the run's cache
    (``ns.cache``, which the namespaces of one run and of its trace share)."""
    ctx = ns.cache.get(CONTEXT_KEY)
    if ctx is None:
        ctx = ns.cache[CONTEXT_KEY] = Context.from_params(ns)
    return ctx


def snapshot(ns) -> Snapshot:
    ctx = context(ns)
    l_offset = ns["l"] - ctx.gains["v_r"] * ns["t"] - ns["c_l"]
    tracked = int(ns["occ_track"]) if "occ_track" in ns else None
    coll = int(ns["coll_track"]) if "coll_track" in ns else -1
    sensor = int(ns["sonar_n"]) if "sonar_n" in ns else -1
    return Snapshot(ctx, ns["t"], (ns["x"], ns["y"], ns["theta"], ns["pan"]), l_offset, ns["side"],
                    None if tracked is None or tracked < -2 else tracked, coll if coll >= 0 else None,
                    sensor if sensor >= 0 else None, int(ns["sonar_k"]) if "sonar_k" in ns else 0)


def occ_best(ns):
    """Index of the nearest danger to the features (Remark 1)."""
    return int(ns["snap"].nearest_to_track.source)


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
    snap = ns["snap"]
    if snap.tracked_lost:
        return float(ns["retarget_px"])
    focal = snap.ctx.camera.focal_px
    value = (snap.occlusion.d_occ - snap.nearest_to_track.d_occ) * focal - ns["retarget_px"]
    if snap.tracked is not None and snap.tracked >= 0:
        value = max(value, (0.5 * snap.ctx.eps_bord - snap.occlusion.d_bord) * focal)
    return value


def occluded(ns):
    """1 when an obstacle in the image overlaps the landmark, else 0."""
    return 1.0 if ns["snap"].occluded else 0.0


def _px(value, ns):
    return float(value) * ns["snap"].ctx.camera.focal_px


# -- scalar signals used by guards ----------------------------------------------------
def d_occ_px(ns):
    """``d_occ`` in pixels (section 2.4.1)."""
    return _px(ns["snap"].occlusion.d_occ, ns)


def d_bord_px(ns):
    """``d_bord`` in pixels for an obstacle.

    When the nearest danger is an image side there is no object to leave the
    image, so the leaving condition ``d_bord = 0`` cannot hold: the signal
    is then the image width (the task function itself uses ``d_bord = 0``).
    """
    o = ns["snap"].occlusion
    if o.source < 0:
        return float(ns["width_px"])
    return _px(o.d_bord, ns)


def occluder(ns):
    """Index of the obstacle behind ``d_occ`` (-1, -2: an image side)."""
    return float(ns["snap"].occlusion.source)


def _metres(value) -> float:
    return float(value) if math.isfinite(value) else 1e3


def d_coll(ns):
    """Distance from the body to the surface of the obstacle collision avoidance acts on (m):
    the tracked one during an avoidance, else the nearest; 1e3 when none is sensed."""
    return _metres(ns["snap"].proximity.d_coll)


def _nearer_by(tracked, near, margin: float) -> float:
    """How much nearer ``near`` is than ``tracked`` beyond ``margin`` (m): the hysteresis test of
    every re-selection of what collision avoidance acts on (positive: re-select)."""
    return _metres(tracked.d_coll) - _metres(near.d_coll) - margin


def clearance(ns):
    """Distance from the body to the nearest obstacle surface (m) from the geometry, also when
    the robot senses with its sonars: 0 is contact."""
    return _metres(ns["snap"].true_clearance)


def nearest_obstacle(ns):
    """Index of the nearest obstacle (-1: none sensed)."""
    return float(ns["snap"].nearest_proximity.index)


def coll_switch(ns):
    """Positive once another obstacle is nearer than the tracked one by ``retarget_m``.

    Collision avoidance follows ξ0 of one obstacle (eq 9-10).  Where two
    obstacles are closer than the paper's 2 (d+ + body) the nearest one can
    change during an avoidance; re-selecting it silently would make ``q̇_ca``
    jump inside a flow.  This guard makes the change an event, where the
    reset picks the nearest obstacle, a new ε and ``c_l`` (and, for dynamical
    sequencing, a new κ).  Negative when nothing is tracked.
    """
    snap = ns["snap"]
    if snap.coll_tracked is None or snap.ctx.sonar:     # the sonar ring: sonar_switch instead
        return -float(ns["retarget_m"])
    near, tracked = snap.nearest_proximity, snap.proximity
    if near.index == tracked.index:
        return -float(ns["retarget_m"])
    return _nearer_by(tracked, near, float(ns["retarget_m"]))


def feature_error_px(ns):
    return ns["snap"].feature_error_px


def delta(ns):
    return float(ns["snap"].path[0])


def alpha(ns):
    return float(ns["snap"].path[1])


# -- controllers (section 3.1.1) and task values ------------------------------------------
def qdot_vs(ns):
    return ns["snap"].qdot_vs


def qdot_oa(ns):
    return ns["snap"].qdot_oa


def qdot_ca(ns):
    return ns["snap"].qdot_ca


def e_vs(ns):
    return ns["snap"].e_vs


def e_oa(ns):
    return ns["snap"].e_oa


def e_ca(ns):
    return ns["snap"].e_ca


def J_vs(ns):
    return ns["snap"].J_vs


# -- entering collision avoidance --------------------------------------------------------------
def side_now(ns):
    """ε chosen at the onset of an avoidance: keep the obstacle on the side it is on."""
    return 1.0 if ns["snap"].nearest_proximity.theta_det < 0 else -1.0


def _l_offset_entry(ctx) -> float:
    """``l - v_r t`` at the start of an avoidance: ``-v_r / λ_ca``, the value at
    which ``v_ca = -λ_ca (l - v_r t) = v_r`` (eq 10, 15): the controller asks for
    the reference speed from the first instant."""
    return -ctx.gains["v_r"] / ctx.gains["lambda_ca"]


def c_l_now(ns):
    """``c_l`` such that ``l - v_r t - c_l`` starts at ``-v_r / λ_ca``."""
    snap = ns["snap"]
    return ns["l"] - snap.ctx.gains["v_r"] * ns["t"] - _l_offset_entry(snap.ctx)


def e_ca_entry(ns):
    """``e_ca`` as it will be right after entering collision avoidance of the nearest obstacle
    (new ε and ``c_l``): at an entry and at a change of the tracked obstacle."""
    snap = ns["snap"]
    nearest = snap.nearest_proximity.index
    return snap.but(l_offset=_l_offset_entry(snap.ctx), side=side_now(ns),
                    coll_tracked=nearest if nearest >= 0 else None).e_ca


def sonar_best(ns):
    """The sensor with the smallest reading (-1 with exact geometry)."""
    snap = ns["snap"]
    return snap.nearest_proximity.sensor if snap.ctx.sonar else -1


def sonar_switch(ns):
    """Positive once another sensor reads less than the tracked one by ``sonar_margin_m``.

    Section 2.5.1 takes ``d_coll`` from the smallest reading and
    ``θ_det = 2 n π / 16`` from its sensor, so ``α`` (and ``q̇_ca``) jumps by
    2π/16 where two readings cross.  Left inside the flow, such a jump can
    turn into sliding along the crossing, where an adaptive integrator stalls;
    here the sensor is tracked, the change is an event with hysteresis, and
    dynamical sequencing recomputes κ there.  Negative with exact geometry.
    """
    snap = ns["snap"]
    margin = snap.ctx.sonar_margin
    if not snap.ctx.sonar or snap.sonar_n is None:
        return -margin
    return _nearer_by(snap.proximity, snap.nearest_proximity, margin)


def e_ca_sonar(ns):
    """``e_ca`` once the sensor with the smallest reading is tracked (for κ at ``sonar_switch``)."""
    snap = ns["snap"]
    return snap.but(sonar_n=snap.nearest_proximity.sensor).e_ca


def sonar_tick(ns) -> int:
    """Number of the ring's firing at this tick (``t / sonar_period``).  Counting from time, not
    from events, makes a second firing at the same instant (a mode entered on a tick) a no-op."""
    return int(round(ns["t"] / ns["sonar_period"]))


def sonar_fired(ns):
    """The sensor to track once the ring has fired at this tick (reset of ``sonar_fire``): new
    noise, and the same sensor unless another then reads less by ``sonar_margin_m``."""
    after = ns["snap"].but(sonar_k=sonar_tick(ns))
    if after.sonar_n is None or not after.ctx.sonar:
        return -1 if after.sonar_n is None else after.sonar_n
    if _nearer_by(after.proximity, after.nearest_proximity, after.ctx.sonar_margin) > 0:
        return after.nearest_proximity.sensor
    return after.sonar_n


def _retargeted(ns) -> Snapshot:
    snap = ns["snap"]
    return snap.but(tracked=snap.nearest_to_track.source)


def e_oa_retarget(ns):
    """``e_oa`` once the nearest danger is tracked instead (for κ at a re-selection)."""
    return _retargeted(ns).e_oa


def e_ca_retarget(ns):
    return _retargeted(ns).e_ca
