"""scripts/vs_path_check.py: eq (13) written again from the paper agrees with vnav's visual servoing."""

import importlib.util
import warnings
from pathlib import Path

import numpy as np

from vnav.runner import MODELS, run
from vnav.study.metrics import run_metrics

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("vs_path_check", ROOT / "scripts" / "vs_path_check.py")
check = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(check)


def test_the_independent_servo_path_is_the_same_curve_for_every_gain_and_passes_o1_as_vnav_does():
    w = check.world(MODELS / "scenarios" / "test2.yaml")
    slow, fast = check.servo(w, 0.05), check.servo(w, 0.4)
    assert abs(0.05 * slow.t[-1] - 0.4 * fast.t[-1]) < 1e-3 * 0.05 * slow.t[-1]   # time scales as 1/λ
    ts = np.linspace(0.0, 1.0, 201)
    assert np.max(np.abs(slow.sol(ts * slow.t[-1]) - fast.sol(ts * fast.t[-1]))) < 1e-6   # the same curve
    near = check.clearance(w, slow.sol(np.linspace(0.0, slow.t[-1], 20001)).T)
    warnings.simplefilter("ignore")
    scene, trace = run(MODELS / "scenarios" / "test2.yaml", "dynamical")
    m = run_metrics(scene, trace, "dynamical")
    assert m["time_in_controller_s"]["ca"] == 0 and m["time_in_controller_s"]["oa"] == 0   # servoing alone
    assert abs(near["O1"] - m["min_clearance_m"]) < 1e-3
    assert near["O1"] > w["d_minus"]   # never within d-: no avoidance to follow ξ0 in
