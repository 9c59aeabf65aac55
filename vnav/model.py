"""The functions vnav's YAML automata reference (``vnav.model:NAME``).

Each is a model function ``f(ns)`` in the sense of :mod:`hybrid`: it reads
states, parameters and discrete variables from the namespace and returns a
number or a vector.  The heavy work is done once per evaluation point by the
signal ``snap`` (a :class:`~vnav.system.Snapshot`), which the others read.

States of every vnav model: ``x, y, theta, pan, l`` (``l`` the curvilinear
abscissa, ``l̇ = v``).  Discrete variables read here: ``c_l`` (so that
``l - v_r t - c_l`` is the first component of ``e_coll``) and ``side`` (ε).
"""

from __future__ import annotations

import math

import numpy as np

from .system import Context, Snapshot

_CONTEXTS: dict = {}


def context(ns) -> Context:
    """The run's constants, built once per parameter set."""
    key = tuple((k, id(v) if isinstance(v, (list, np.ndarray)) else v) for k, v in sorted(ns.params.items()))
    ctx = _CONTEXTS.get(key)
    if ctx is None:
        if len(_CONTEXTS) > 32:
            _CONTEXTS.clear()
        ctx = _CONTEXTS[key] = Context.from_params(ns)
    return ctx


def snapshot(ns) -> Snapshot:
    ctx = context(ns)
    l_offset = ns["l"] - ctx.gains["v_r"] * ns["t"] - ns["c_l"]
    return Snapshot(ctx, ns["t"], (ns["x"], ns["y"], ns["theta"], ns["pan"]), l_offset, ns["side"])


def _px(value, ns):
    return float(value) * ns["snap"].ctx.camera.focal_px


# -- scalar signals used by guards ----------------------------------------------------
def d_occ_px(ns):
    """``d_occ`` in pixels (section 2.4.1)."""
    return _px(ns["snap"].occlusion.d_occ, ns)


def d_bord_px(ns):
    """``d_bord`` in pixels; 0 when the nearest danger is an image side."""
    return _px(ns["snap"].occlusion.d_bord, ns)


def occluder(ns):
    """Index of the obstacle behind ``d_occ`` (-1, -2: an image side)."""
    return float(ns["snap"].occlusion.source)


def d_coll(ns):
    """Distance from M to the nearest obstacle surface (m); 1e3 when none is sensed."""
    value = ns["snap"].proximity.d_coll
    return float(value) if math.isfinite(value) else 1e3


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
    return 1.0 if ns["snap"].proximity.theta_det < 0 else -1.0


def c_l_now(ns):
    """``c_l`` that makes ``v_ca = v`` at the switch: ``l - v_r t - c_l = -v / λ_ca``."""
    snap = ns["snap"]
    v = float(ns["qdot"][0])
    return ns["l"] - snap.ctx.gains["v_r"] * ns["t"] + v / snap.ctx.gains["lambda_ca"]


def e_ca_entry(ns):
    """``e_ca`` as it will be right after entering collision avoidance (new ε and ``c_l``)."""
    snap = ns["snap"]
    v = float(ns["qdot"][0])
    fresh = Snapshot(snap.ctx, ns["t"], snap.state, -v / snap.ctx.gains["lambda_ca"], side_now(ns))
    return fresh.e_ca


def qdot_ca_entry(ns):
    snap = ns["snap"]
    v = float(ns["qdot"][0])
    fresh = Snapshot(snap.ctx, ns["t"], snap.state, -v / snap.ctx.gains["lambda_ca"], side_now(ns))
    return fresh.qdot_ca
