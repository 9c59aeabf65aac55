"""Smooth switching as a framework feature (hybrid.tasks), on a robot unrelated to vnav: a two-link arm
that takes its tip from point A to point B and back (hybrid/examples/arm_two_tasks*.yaml)."""

import math

import numpy as np
import pytest

from hybrid import ModelError, load_model, simulate

SMOOTH, SECOND, PLAIN = "arm_two_tasks", "arm_two_tasks_order2", "arm_two_tasks_plain"


def _control(model, mode, t, state: dict, discrete: dict) -> np.ndarray:
    x = np.array([state[s] for s in model.states])
    return np.asarray(model.namespace(mode, t, x, discrete, model.params)["qdot"], dtype=float)


def _jumps(model, trace) -> list[float]:
    """|q̇(t_s+) - q̇(t_s-)| at each switch into a control law, to_a or to_b (the control in the source mode
    before the event against that of the target mode after it)."""
    return [float(np.max(np.abs(_control(model, e.target, e.t, e.state_after, e.discrete_after)
                                - _control(model, e.source, e.t, e.state_before, e.discrete_before))))
            for e in trace.events if e.target in ("to_a", "to_b")]


def _tip(p, q1, q2):
    return np.array([p["l1"] * math.cos(q1) + p["l2"] * math.cos(q1 + q2),
                     p["l1"] * math.sin(q1) + p["l2"] * math.sin(q1 + q2)])


def test_the_joint_rates_are_continuous_at_every_switch_and_jump_without_the_tasks():
    smooth, plain = load_model(SMOOTH), load_model(PLAIN)
    runs = {name: (model, simulate(model, 60.0)) for name, model in (("smooth", smooth), ("plain", plain))}
    for model, trace in runs.values():
        assert trace.status == "terminal"
        assert [e.name for e in trace.events][:4] == ["go", "reached_a", "reached_b", "reached_a"]
    smooth_jumps, plain_jumps = (_jumps(*runs[k]) for k in ("smooth", "plain"))
    assert len(smooth_jumps) == 4 and max(smooth_jumps) <= 1e-9
    assert min(plain_jumps) > 0.1   # the same switches without the tasks: the rates jump by a tenth or more


def test_kappa_is_eq27_and_the_task_error_follows_the_closed_form_of_eq26():
    """After a switch at t_s, ė = -λ e + κ e^{-τ (t - t_s)} gives
    e(t) = e^{-λ s} e(t_s) + κ (e^{-λ s} - e^{-τ s}) / (τ - λ), s = t - t_s; κ = J q̇(t_s-) + λ e(t_s)."""
    model = load_model(SMOOTH)
    p = model.params
    trace = simulate(model, 60.0)
    switch = next(e for e in trace.events if e.name == "reached_a")
    kappa, t_s = np.asarray(switch.discrete_after["kappa"]), switch.discrete_after["t_s"]
    assert t_s == switch.t
    target = np.array([p["bx"], p["by"]])
    e_s = _tip(p, switch.state_after["q1"], switch.state_after["q2"]) - target
    q1, q2 = switch.state_before["q1"], switch.state_before["q2"]
    J = np.array([[-p["l1"] * math.sin(q1) - p["l2"] * math.sin(q1 + q2), -p["l2"] * math.sin(q1 + q2)],
                  [p["l1"] * math.cos(q1) + p["l2"] * math.cos(q1 + q2), p["l2"] * math.cos(q1 + q2)]])
    q_minus = _control(model, "to_a", switch.t, switch.state_before, switch.discrete_before)
    np.testing.assert_allclose(kappa, J @ q_minus + p["lam"] * e_s, rtol=1e-12, atol=1e-14)
    lam, tau = p["lam"], p["tau"]
    following = next(e for e in trace.events if e.t > switch.t)
    for s in np.linspace(0.0, following.t - t_s, 7)[1:-1]:
        x = trace.at(t_s + s)
        expected = math.exp(-lam * s) * e_s + kappa * (math.exp(-lam * s) - math.exp(-tau * s)) / (tau - lam)
        np.testing.assert_allclose(_tip(p, x[0], x[1]) - target, expected, atol=1e-8)


def test_first_and_second_order_forms_are_the_same_motion_when_k1_is_lam_plus_tau_and_k2_lam_tau():
    first, second = simulate(load_model(SMOOTH), 60.0), simulate(load_model(SECOND), 60.0)
    assert [e.name for e in first.events] == [e.name for e in second.events]
    assert max(abs(a.t - b.t) for a, b in zip(first.events, second.events)) < 1e-7
    grid = np.linspace(0.0, min(first.final_t, second.final_t), 200)
    np.testing.assert_allclose(second.states_at(grid)[1][:, :2], first.states_at(grid)[1], atol=1e-7)
    assert max(_jumps(load_model(SECOND), second)) <= 1e-9


def test_a_run_that_starts_in_a_task_mode_starts_from_rest():
    model = load_model(SMOOTH)
    trace = simulate(model, 1.0, initial={"mode": "to_a"})
    first = trace.segments[0]
    q0 = _control(model, "to_a", 0.0, dict(zip(model.states, first.x[0])), first.discrete)
    assert np.max(np.abs(q0)) <= 1e-12   # κ = λ e(t0): J q̇(t0) = -λ e + κ = 0


MODEL = """\
name: m
states: [x, w]
params: {{lam: 1.0, tau: 2.0}}
{control}discrete: {{n: 0}}
modes:
  a:
    outputs: {{qdot: "array([0.0])"}}
  b:
    task: {task}
    flow: {{x: "qdot[0]"}}
transitions:
  - {{name: go, from: a, to: b, when: "n == 0"{extra}}}
initial: {{mode: a, state: {{x: 1.0}}}}
"""


def _load(task="{e: 'array([x])', lambda: lam, tau: tau}", control="control: {output: qdot, size: 1}\n", extra=""):
    return load_model("m.yaml", text=MODEL.format(task=task, control=control, extra=extra))


@pytest.mark.parametrize("task, control, extra, line, words", [
    ("{e: 'array([x])', lambda: lam, tau: tau}", "", "", 9, "add 'control: {output: qdot, size: 3}'"),
    ("{e: 'array([x])', lambda: lam}", None, "", 10, "give 'lambda' and 'tau'"),
    ("{e: 'array([x])', lambda: lam, tau: tau, k1: 1.0}", None, "", 10, "not ['k1', 'lambda', 'tau']"),
    ("{e: 'array([x])', k1: 1.0, k2: 1.0, states: [x, nope]}", None, "", 10, "'states' must list 1"),
    ("{J: 'x', lambda: lam, tau: tau}", None, "", 10, "missing 'e'"),
    ("{e: 'array([x])', lambda: lam, tau: tau, gain: 2}", None, "", 10, "gain"),
    ("{e: 'array([x])', lambda: lam, tau: tau}", "control: {output: qdot, size: 0}\n", "", 4, "'size' must be"),
    ("{e: 'array([x])', lambda: lam, tau: tau}", None, ", retask: 1", 13, "'retask' must be true or false"),
])
def test_each_task_field_has_a_located_error_that_says_what_is_right(task, control, extra, line, words):
    kwargs = {"task": task, "extra": extra}
    if control is not None:
        kwargs["control"] = control
    with pytest.raises(ModelError) as caught:
        _load(**kwargs)
    text = str(caught.value)
    assert f"m.yaml:{line}:" in text and words in text, text


def test_a_task_mode_entered_from_a_mode_without_the_control_and_a_declared_kappa_are_errors():
    text = MODEL.format(task="{e: 'array([x])', lambda: lam, tau: tau}", control="control: {output: qdot, size: 1}\n",
                        extra="").replace('outputs: {qdot: "array([0.0])"}', 'outputs: {v: "0.0"}')
    with pytest.raises(ModelError, match=r"m.yaml:13:.*from mode 'a', which has no output 'qdot'"):
        load_model("m.yaml", text=text)
    declared = MODEL.format(task="{e: 'array([x])', lambda: lam, tau: tau}", control="control: {output: qdot, size: 1}\n",
                            extra="").replace("discrete: {n: 0}", "discrete: {n: 0, kappa: [0.0]}")
    with pytest.raises(ModelError, match=r"m.yaml:5:.*'kappa' is set by the engine"):
        load_model("m.yaml", text=declared)
    twice = MODEL.format(task="{e: 'array([x])', lambda: lam, tau: tau}", control="control: {output: qdot, size: 1}\n",
                         extra="").replace('flow: {x: "qdot[0]"}', 'flow: {x: "qdot[0]"}\n    outputs: {qdot: "x"}')
    with pytest.raises(ModelError, match=r"its task defines output 'qdot'.*remove it from 'outputs'"):
        load_model("m.yaml", text=twice)
