"""The design of the comparative study of section 4: which runs it makes, on which worlds, with which gains.

Constants and the worlds of the families only; :mod:`vnav.study.runs` makes the runs, :mod:`vnav.study.pool`
shares the worker processes between its phases.
"""

from __future__ import annotations

import dataclasses

from ..runner import MODELS
from .metrics import XI0_ALPHA_RAD, XI0_TOLERANCE_M

#: how the ξ0 tolerances read in the tables and the text (from the metric's own constants)
ON_XI0 = f"{100 * XI0_TOLERANCE_M:g} cm"
ALONG_XI0 = f"{XI0_ALPHA_RAD:g} rad"

SCENARIOS = ("test1", "test2", "test3")
STRATEGIES = ("convex", "dynamical")
#: how each test is run: exact sensing with continuous control, with the paper's 100 ms hold,
#: and with the 16-sonar ring of section 2.5.1 (noise 1 cm, drawn at each 40 ms firing)
VARIANTS = {"continuous": {"hold": None, "sonar_noise": None},
            "hold": {"hold": 0.1, "sonar_noise": None},
            "sonar": {"hold": None, "sonar_noise": 0.01}}


#: the approach family: vnav/models/scenarios/approach.yaml with its obstacle moved sideways so that the
#: straight way to the landmark passes at these distances (m) from its surface; runs end at APPROACH_T_END,
#: after the avoidance
APPROACH_CLEARANCES = tuple(round(0.05 * i, 2) for i in range(10))
APPROACH_T_END = 40.0
#: what the approach table keeps of each run's metrics
APPROACH_FIELDS = ("min_clearance_m", "peak_delta_ca_m", "rms_delta_ca_m", "back_on_xi0_s", "time_on_xi0_s")


#: the gain study: path-following gains of q̇_ca (eq 10, 15, 32) tried on test 1 and on approach.yaml as
#: written, both strategies, runs ending at APPROACH_T_END
GAIN_STUDY = {"lambda_ca": [0.6, 1.2, 2.0], "k_coll": [0.4, 0.2]}


#: a stiffer collision avoidance, the same for both strategies and every test (docs/theory.md, "Against the
#: gains"): faster path following (λ_ca, k of eq 10, 15, 32), and a larger β_ca (eq 11) so that the pan keeps
#: the landmark in view while the base turns faster under the 100 ms hold (with 0.006 test 1 stops, Remark 1)
STIFF_GAINS = {"lambda_ca": 2.0, "k_coll": 0.2, "beta_ca": 0.06}


def setting(params: dict) -> str:
    """``name=value, ...`` of the model parameters a study replaces (its progress bar, results.md)."""
    return ", ".join(f"{name}={value:g}" for name, value in params.items())


#: solver settings of the tolerance check, against the last: looser than the study's, the study's own
#: (vnav.runner.SOLVER: DOP853, rtol 1e-9, atol 1e-11), tighter (the converged instants: 1e-11 no longer moves
#: them, docs/performance.md)
TOLERANCES = {
    "looser": {"rtol": 1e-7, "atol": 1e-9},
    "study": {},
    "tighter": {"rtol": 1e-11, "atol": 1e-13},
}


def _approach_with(changes):
    """approach.yaml with its one obstacle's fields replaced by ``changes(scenario, obstacle)`` (a dict)."""
    from ..scenario import load_scenario
    base = load_scenario(MODELS / "scenarios" / "approach.yaml")
    (ob,) = base.obstacles
    return dataclasses.replace(base, obstacles=(dataclasses.replace(ob, **changes(base, ob)),))


def approach_scenario(clearance: float):
    """approach.yaml with the straight way at ``clearance`` m from the obstacle's surface."""
    return _approach_with(lambda base, ob: {"y": base.start[1] + ob.radius + base.geometry.body_radius + clearance})


#: where the head-on family puts its obstacle along the straight way (m)
HEAD_ON_X = 3.5


def head_on_scenario(radius: float, y: float, x: float = HEAD_ON_X, height: float | None = None):
    """approach.yaml with its low obstacle of ``radius`` centred at (``x``, ``y``): across the straight way
    (y = 0) when ``y`` < radius + body radius (``scripts/head_on.py``, docs/theory.md); ``height`` (m) makes
    it taller (from 0.4 m, the landmark's height, it can hide the landmark)."""
    tall = {} if height is None else {"height": height}
    return dataclasses.replace(_approach_with(lambda base, ob: {"x": x, "y": y, "radius": radius, **tall}),
                               name="head_on")


#: the head-on family: approach.yaml's low obstacle across the straight way, of these radii (m) and centred
#: at these distances (m) off it (docs/theory.md, "The floor after LEAVE"); runs end at HEAD_ON_T_END
HEAD_ON = {"radius": (0.4, 0.6, 0.8), "y": (0.1, 0.4, 0.7)}
HEAD_ON_T_END = 200.0
#: what the head-on table keeps of each run's metrics
HEAD_ON_FIELDS = ("status", "t_final_s", "min_clearance_m", "heading_range_deg", "path_length_m", "manoeuvres",
                  "min_linear_velocity", "peak_delta_ca_m", "back_on_xi0_s", "time_on_xi0_s", "time_in_controller_s")


#: the head-on geometry (radius, y) whose runs results.md draws: the widest obstacle, nearest the straight way
HEAD_ON_SHOWN = (0.8, 0.1)


