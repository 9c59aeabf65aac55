"""Findings of the study (docs/results.md), pinned so that a regression is caught.

These are full runs of the paper's tests; each takes a few seconds.
"""

import pytest

from vnav.study.metrics import run_metrics
from vnav.runner import run
from conftest import MODELS


def metrics(test, strategy, hold=None):
    scenario, trace = run(MODELS / "scenarios" / f"{test}.yaml", strategy, hold=hold)
    return run_metrics(scenario, trace, strategy)


@pytest.mark.parametrize("test", ["test1", "test2", "test3"])
def test_dynamical_sequencing_succeeds_with_continuous_control(test):
    m = metrics(test, "dynamical")
    assert m["success"], m["status"]
    assert not m["collision"] and not m["occlusion"]
    assert m["final_feature_error_px"] < 1.0
    assert m["max_control_jump"] < 1e-6
    # COLL is set exactly when the robot reaches ξ- (eq 31): test 1 and 3 need collision avoidance,
    # test 2 only grazes O1 inside ξ0
    reached = m["min_clearance_m"] <= 0.3 + 1e-9
    assert any(s["to"] == "ca" for s in m["switches"]) == reached
    assert reached == (test != "test2")
    # continuity at first order only (Table 2): where controllers switch, q̈ jumps
    if reached:
        assert m["max_acceleration_jump"] > 0.1


def test_in_test2_convex_combination_reverses_near_a_local_minimum_and_dynamical_sequencing_does_not():
    """Section 4, test 2: near O1 μ_coll stays below 1 and the blend of q̇_vs, q̇_oa and q̇_ca
    drives the robot forward, then backward, then forward; dynamical sequencing applies one
    controller at a time and never reverses, and it arrives sooner."""
    import numpy as np
    from vnav.study.metrics import MANOEUVRE_SPEED, count_manoeuvres
    scenario, convex = run(MODELS / "scenarios" / "test2.yaml", "convex")
    _, dynamical = run(MODELS / "scenarios" / "test2.yaml", "dynamical")
    grid = np.arange(2.0, 80.0, 0.02)
    signals = np.array(convex.evaluate(lambda ns: (float(ns["qdot"][0]), float(ns["mu_occ"]), float(ns["mu_coll"]),
                                                   float(ns["d_coll"])), grid))
    v, mu_occ, mu_coll, d_coll = signals.T
    assert count_manoeuvres(v) >= 2 and v.min() < -2 * MANOEUVRE_SPEED
    backward = v < 0
    onset = int(np.argmax(backward))
    # the robot starts backing up inside ξ0 of O1 with all three controllers weighted, and occlusion
    # avoidance keeps weight while it backs (out of ξ0); μ_coll never reaches 1 (ξ-)
    assert 0 < mu_coll[onset] < 1 and mu_occ[onset] > 0 and d_coll[onset] < float(convex.params["d_0"])
    assert np.all(mu_occ[backward] > 0)
    assert mu_coll.max() < 1.0
    v_dyn = np.array(dynamical.evaluate(lambda ns: float(ns["qdot"][0]), grid))
    assert count_manoeuvres(v_dyn) == 0 and v_dyn.min() > -MANOEUVRE_SPEED
    m_convex = run_metrics(scenario, convex, "convex")
    m_dynamical = run_metrics(scenario, dynamical, "dynamical")
    assert m_convex["success"] and m_dynamical["success"]
    assert m_convex["manoeuvres"] >= 2 and m_dynamical["manoeuvres"] == 0
    assert m_dynamical["t_final_s"] < m_convex["t_final_s"] - 30.0
    # the base gets back from O1 by turning round, not by backing up: its heading sweeps more than a turn
    # and the pan winds the other way to keep the landmark; dynamical sequencing hardly turns the pan
    heading, pan = convex.state("theta"), convex.state("pan")
    assert np.ptp(heading) > 2 * np.pi and np.max(np.abs(pan)) > 2 * np.pi
    assert np.max(np.abs(heading + pan - heading[0] - pan[0])) < np.pi / 2   # the camera keeps its direction
    assert m_convex["heading_range_deg"] == pytest.approx(np.degrees(np.ptp(heading)), rel=0.01)
    assert m_dynamical["max_abs_pan_deg"] < 10.0


def test_convex_combination_jumps_when_the_danger_changes():
    m = metrics("test2", "convex")
    assert m["success"], m["status"]
    jumps = [s for s in m["switches"] if "jump" in s]
    flag_jumps = [s["jump"] for s in jumps if not s["name"].startswith("retarget")]
    retarget_jumps = [s["jump"] for s in jumps if s["name"].startswith("retarget")]
    # the flags of eq (18)-(19) switch continuously: mu is continuous at each of them
    assert max(flag_jumps) < 1e-6
    # re-selecting the nearest danger (Remark 1) changes q_oa / q_ca, and eq (17) passes the jump on
    assert max(retarget_jumps) > 1e-3


@pytest.mark.parametrize("test", ["test1", "test3"])
def test_convex_combination_succeeds_after_leave_with_the_time_ramp(test):
    m = metrics(test, "convex")
    assert m["success"], m["status"]
    names = [s["name"] for s in m["switches"]]
    assert "avoid_on" in names and "leave" in names   # mu_coll reached 1 and came back down


def test_convex_combination_with_eq19_alone_circles_after_leave():
    """With eq (19) alone, mu_coll stays near 1 on xi0 after LEAVE: a limit cycle (docs/theory.md)."""
    scenario, trace = run(MODELS / "scenarios" / "test1.yaml", "convex", params={"leave_ramp_s": float("inf")})
    m = run_metrics(scenario, trace, "convex")
    assert m["status"] == "timeout" and not m["collision"]
    assert any(s["name"] == "leave" for s in m["switches"])
    assert m["path_length_m"] > 20.0


def test_dynamical_sequencing_enters_collision_avoidance_on_xi_minus_and_goes_deeper():
    """Our ξ0 finding (docs/results.md, 'ξ0 tracking'): dynamical sequencing switches to q̇_ca on ξ-
    (eq 31), so δ starts at d- - d0, and its transient carries the robot deeper than convex
    combination, which blends q̇_ca in from ξ0; the paper reports the opposite ranking."""
    peaks = {}
    for strategy in ("convex", "dynamical"):
        scenario, trace = run(MODELS / "scenarios" / "test1.yaml", strategy, t_end=22.0)
        peaks[strategy] = run_metrics(scenario, trace, strategy)["peak_delta_ca_m"]
        if strategy == "dynamical":
            entry = next(e for e in trace.events if e.target == "ca" and e.source != "ca")
            x = [entry.state_after[name] for name in trace.automaton.states]
            ns = trace.automaton.namespace("ca", entry.t, x, entry.discrete_after, trace.params)
            assert abs(ns["snap"].path[0]) == pytest.approx(trace.params["d_0"] - trace.params["d_minus"], abs=1e-6)
    assert peaks["dynamical"] > peaks["convex"] + 0.05


def test_over_the_approach_family_dynamical_sequencing_leaves_collision_avoidance_before_it_is_back_on_xi0():
    """The ξ0 finding over approaches (docs/results.md, 'ξ0 tracking against the approach'): with the
    straight way 0.1 and 0.2 m from the obstacle, dynamical sequencing enters q̇_ca on ξ- and goes deeper
    than convex combination; END_COLL (pan back to 0, θ = ϑ) ends the avoidance while |δ| is still
    several cm, whereas convex combination, weighting q̇_ca until ξ+, gets back on ξ0 and follows it."""
    from vnav.study.metrics import XI0_TOLERANCE_M
    from vnav.study.design import approach_scenario
    for clearance in (0.1, 0.2):
        got = {}
        for strategy in ("convex", "dynamical"):
            scenario, trace = run(approach_scenario(clearance), strategy, t_end=32.0)
            got[strategy] = run_metrics(scenario, trace, strategy)
            if strategy == "dynamical":
                leave = next(e for e in trace.events if e.source == "ca" and e.target != "ca")
                x = [leave.state_after[name] for name in trace.automaton.states]
                ns = trace.automaton.namespace(leave.target, leave.t, x, leave.discrete_after, trace.params)
                assert abs(leave.state_after["pan"]) < 1e-6          # θ = ϑ: the camera along the base
                assert abs(ns["snap"].path[0]) > 2 * XI0_TOLERANCE_M   # not back on ξ0
        c, d = got["convex"], got["dynamical"]
        assert d["time_in_controller_s"]["ca"] > 0 and d["back_on_xi0_s"] is None and d["time_on_xi0_s"] == 0
        assert c["back_on_xi0_s"] is not None and c["time_on_xi0_s"] > 1.0
        assert d["peak_delta_ca_m"] > c["peak_delta_ca_m"] + 0.05


def test_with_stiffer_collision_avoidance_dynamical_sequencing_is_back_on_xi0_sooner_and_follows_it():
    """The stiff study (docs/results.md): with STIFF_GAINS for both strategies, in test 1 dynamical sequencing
    is back within 2 cm of ξ0 sooner after its deepest point than convex combination and then follows it
    (on ξ0 and along it), which convex combination never does — the paper's "more rapidly brought back" and
    "even follows it"; convex combination never applies q̇_ca alone (μ_coll < 1, as in the paper's test 1);
    dynamical sequencing still goes deeper (it starts on ξ-). With our gains it is never back (tests above)."""
    from vnav.study.design import STIFF_GAINS
    got = {}
    for strategy in ("convex", "dynamical"):
        scenario, trace = run(MODELS / "scenarios" / "test1.yaml", strategy, t_end=30.0, params=STIFF_GAINS)
        got[strategy] = run_metrics(scenario, trace, strategy)
        if strategy == "convex":
            assert "avoid_on" not in {e.name for e in trace.events}
    c, d = got["convex"], got["dynamical"]
    assert d["back_on_xi0_s"] is not None and c["back_on_xi0_s"] is not None
    assert d["back_on_xi0_s"] < c["back_on_xi0_s"] - 2.0
    assert d["time_on_xi0_s"] > 1.0 and c["time_on_xi0_s"] == 0.0
    assert c["rms_delta_ca_only_m"] is None and c["peak_delta_ca_m"] < d["peak_delta_ca_m"] - 0.05


def test_the_stiff_row_of_the_claims_table_follows_the_numbers():
    from vnav.study.claims import claims
    def row(scenario, strategy, back, on, manoeuvres=0, success=True, hold=0.0):
        return {"scenario": scenario, "strategy": strategy, "hold_s": hold, "success": success,
                "status": "arrived" if success else "occlusion_unavoidable", "peak_delta_ca_m": 0.2,
                "back_on_xi0_s": back, "time_on_xi0_s": on, "manoeuvres": manoeuvres}
    good = [row("test1", "convex", 9.0, 0.0), row("test1", "dynamical", 3.0, 3.0),
            row("test2", "convex", 2.0, 0.0), row("test2", "dynamical", 1.0, 0.5)]
    def verdict(stiff):
        (v,) = [c.verdict for c in claims({}, [], None, None, stiff) if c.key == "xi0_stiff"]
        return v
    assert verdict(good) == "holds; but test 2's manoeuvre is gone"
    assert verdict([*good[:2], row("test2", "convex", 2.0, 0.0, 2), *good[3:]]) == "holds"
    assert verdict([*good, row("test1", "dynamical", 3.0, 3.0, success=False, hold=0.1)]) == "does not hold"
    assert verdict([row("test1", "convex", 9.0, 4.0), row("test1", "dynamical", 3.0, 3.0)]) == "does not hold"
    assert verdict([row("test1", "convex", 2.0, 0.0), row("test1", "dynamical", 3.0, 3.0)]) == "does not hold"


def test_the_xi0_rows_of_the_claims_table_follow_the_numbers():
    """The verdicts of the two ξ0 rows come from the approach and gain rows given, not from text."""
    from vnav.study.claims import claims
    def run_row(strategy, peak, back, on, clearance=0.1):
        return {"clearance_m": clearance, "strategy": strategy, "avoided": peak is not None, "peak_delta_ca_m": peak,
                "back_on_xi0_s": back, "time_on_xi0_s": on}
    approach = [run_row("convex", 0.2, 5.0, 3.0), run_row("dynamical", 0.3, None, 0.0)]
    def gain_row(strategy, back):
        return {"scenario": "test1", "lambda_ca": 2.0, "k_coll": 0.2, "strategy": strategy, "peak_delta_ca_m": 0.3,
                "back_on_xi0_s": back, "time_on_xi0_s": 1.0, "min_clearance_m": 0.2}
    rows = {c.claim: (c.numbers, c.verdict)
            for c in claims({}, [], approach, [gain_row("convex", 10.0), gain_row("dynamical", 3.0)])}
    (closely,) = [k for k in rows if k.startswith("dynamical sequencing follows ξ0")]
    (rapidly,) = [k for k in rows if k.startswith("dynamical sequencing brings the robot back")]
    assert rows[closely][1] == "does not hold" and "dynamical 0/1" in rows[closely][0]
    assert rows[rapidly][1] == "holds with stiffer path following only" and "1 of 1" in rows[rapidly][0]
    rows = {c.claim: c.verdict for c in claims({}, [], approach, [gain_row("convex", 3.0), gain_row("dynamical", 10.0)])}
    assert rows[rapidly] == "does not hold"


def test_the_test2_paragraph_reports_the_turn_and_the_pan_travel():
    """The test-2 paragraph of results.md quotes the heading sweep and pan travel of the rows given, and adds
    the travel-limit sentence only when the pan went past a full turn."""
    from vnav.study.discussion import discussion
    def row(strategy, manoeuvres, heading, pan):
        return {"scenario": "test2", "strategy": strategy, "hold_s": 0.0, "sensing": "exact", "success": True,
                "status": "arrived", "switches": [], "manoeuvres": manoeuvres, "min_linear_velocity": -0.03,
                "t_final_s": 100.0, "heading_range_deg": heading, "max_abs_pan_deg": pan, "max_control_jump": 0.0,
                "max_acceleration_jump": None, "rms_delta_ca_only_m": None, "peak_delta_ca_m": None,
                "peak_linear_acceleration": 0.1}
    def paragraph(pan):
        results = {"test2_convex_continuous": row("convex", 2, 376.0, pan),
                   "test2_dynamical_continuous": row("dynamical", 0, 10.0, 4.0)}
        (text,) = [p for p in discussion(results, ["test2"]) if p.startswith("- **Test 2 manoeuvres")]
        return text
    assert "sweeps 376° over the run" in paragraph(373.0) and "to 373° (dynamical sequencing: 10° and 4°)" in paragraph(373.0)
    assert "travel limit" in paragraph(373.0) and "travel limit" not in paragraph(90.0)


def test_the_local_minima_row_follows_the_head_on_numbers():
    """Section 4.2 (i) / Remark 4 against the head-on family: holds when dynamical sequencing gets past every
    obstacle and convex combination fails more often or turns round more often; not otherwise."""
    from vnav.study.claims import head_on_claim
    from vnav.study.report import head_on_section
    def row(radius, strategy, status="arrived", turned=100.0, manoeuvres=0):
        return {"radius_m": radius, "y_m": 0.1, "strategy": strategy, "status": status, "t_final_s": 150.0,
                "min_clearance_m": 0.1, "heading_range_deg": turned, "path_length_m": 5.0 + turned / 100,
                "manoeuvres": manoeuvres, "peak_delta_ca_m": 0.2, "back_on_xi0_s": None, "time_on_xi0_s": 0.0}
    dyn = [row(0.4, "dynamical"), row(0.6, "dynamical")]
    def verdict(convex, dynamical=dyn):
        return head_on_claim(convex + dynamical)
    found = verdict([row(0.4, "convex"), row(0.6, "convex", turned=480.0)])
    numbers, v = found.numbers, found.verdict
    assert v == "holds" and "turned through more than 360° convex 1/2, dynamical 0/2" in numbers
    assert "path convex 6.0-9.8 m, dynamical 6.0-6.0 m" in numbers
    assert verdict([row(0.4, "convex", "timeout"), row(0.6, "convex")]).verdict == "holds"
    assert verdict([row(0.4, "convex"), row(0.6, "convex")]).verdict == "does not hold"
    assert verdict([row(0.4, "convex", turned=480.0), row(0.6, "convex")],
                   [row(0.4, "dynamical", "timeout"), row(0.6, "dynamical")]).verdict == "does not hold"
    assert "v reversed convex 1/2, dynamical 0/2" in verdict([row(0.4, "convex", manoeuvres=2), row(0.6, "convex")]).numbers
    table = head_on_section([row(0.4, "convex", turned=480.0), row(0.4, "dynamical")])
    assert ("| 0.4 | 0.1 | arrived / arrived | 150.0 / 150.0 | 0.100 / 0.100 | 480 / 100 | 9.8 / 6.0 | 0 / 0 | – / – "
            "| 0.00 / 0.00 |") in table


def test_the_stiff_head_on_row_follows_the_numbers():
    """The head-on family with STIFF_GAINS: the row holds when dynamical sequencing arrives every time, is back
    on ξ0 sooner and on ξ0 longer at every obstacle both avoid, and convex combination arrives no more often;
    it says so when convex combination does not reverse v; the table names the gains and the command."""
    from vnav.study.claims import head_on_stiff_claim
    from vnav.study.report import head_on_section
    from vnav.study.design import STIFF_GAINS
    def row(y, strategy, back, on, status="arrived", manoeuvres=0):
        return {"radius_m": 0.6, "y_m": y, "strategy": strategy, "status": status, "t_final_s": 120.0,
                "min_clearance_m": 0.2, "heading_range_deg": 150.0, "path_length_m": 6.0, "manoeuvres": manoeuvres,
                "peak_delta_ca_m": 0.3 if strategy == "dynamical" else 0.15, "back_on_xi0_s": back,
                "time_on_xi0_s": on}
    good = [row(0.1, "convex", 15.0, 0.8), row(0.1, "dynamical", 3.1, 6.4),
            row(0.4, "convex", None, 0.0, "timeout"), row(0.4, "dynamical", 3.0, 4.4)]
    found = head_on_stiff_claim(good)
    numbers, verdict = found.numbers, found.verdict
    assert verdict == "holds; but convex combination does not reverse v"
    assert "arrived convex 1/2, dynamical 2/2" in numbers and "sooner after the deepest point in 2 and on ξ0 longer in 2" in numbers
    assert "back on ξ0 convex 15.0-15.0 s (never: 1), dynamical 3.0-3.1 s (never: 0)" in numbers
    assert "on ξ0 convex 0.0-0.8 s, dynamical 4.4-6.4 s" in numbers
    assert head_on_stiff_claim([*good[:3], row(0.4, "dynamical", 3.0, 4.4), row(0.7, "convex", 9.0, 0.0, manoeuvres=2),
                                 row(0.7, "dynamical", 3.0, 2.0)]).verdict == "holds"
    assert head_on_stiff_claim([*good[:3], row(0.4, "dynamical", 3.0, 4.4, "timeout")]).verdict == "does not hold"
    assert head_on_stiff_claim([*good[:3], row(0.4, "dynamical", None, 4.4)]).verdict == "does not hold"
    assert head_on_stiff_claim([row(0.1, "convex", 2.0, 0.8), row(0.1, "dynamical", 3.1, 6.4)]).verdict == "does not hold"
    assert head_on_stiff_claim([row(0.1, "convex", 9.0, 7.0), row(0.1, "dynamical", 3.1, 6.4)]).verdict == "does not hold"
    table = "\n".join(head_on_section(good, STIFF_GAINS, "figures/h.png"))
    assert "![radius 0.8 m, y 0.1 m, lambda_ca=2, k_coll=0.2, beta_ca=0.06](figures/h.png)" in table
    assert "![" not in "\n".join(head_on_section(good))
    assert "## Past a low obstacle across the way, with lambda_ca=2, k_coll=0.2, beta_ca=0.06" in table
    assert "`python scripts/head_on.py --set lambda_ca=2 --set k_coll=0.2 --set beta_ca=0.06`" in table
    assert "| 0.6 | 0.4 | timeout / arrived | 120.0 / 120.0 | 0.200 / 0.200 | 150 / 150 | 6.0 / 6.0 | 0 / 0 | – / 3.000 | 0.00 / 4.40 |" in table


def test_with_stiffer_collision_avoidance_dynamical_sequencing_follows_xi0_past_an_obstacle_across_the_way():
    """The head-on family at STIFF_GAINS (docs/results.md): with the obstacle straight ahead dynamical
    sequencing, which switches to q̇_ca on ξ-, is back within 2 cm of ξ0 soon after its deepest point and
    follows it for seconds; convex combination, blending q̇_ca in from ξ0, stays shallower but drifts back
    slowly and is hardly ever on ξ0 and along it. The avoidance is over by 40 s (the rows at 200 s agree)."""
    from vnav.study.design import STIFF_GAINS, head_on_scenario
    got = {}
    for strategy in ("convex", "dynamical"):
        scenario, trace = run(head_on_scenario(0.6, 0.1), strategy, t_end=40.0, params=STIFF_GAINS)
        got[strategy] = run_metrics(scenario, trace, strategy)
    c, d = got["convex"], got["dynamical"]
    assert d["back_on_xi0_s"] is not None and d["back_on_xi0_s"] < 5.0
    assert c["back_on_xi0_s"] is None or c["back_on_xi0_s"] > d["back_on_xi0_s"] + 5.0
    assert d["time_on_xi0_s"] > 3.0 and d["time_on_xi0_s"] > 3 * c["time_on_xi0_s"]
    assert d["peak_delta_ca_m"] > c["peak_delta_ca_m"]


def test_the_readme_table_of_claims_is_written_between_its_markers_a_line_per_claim(tmp_path):
    from vnav.study.claims import STIFF_SETTING, Claim
    from vnav.study.report import README_CLAIMS, claims_table, update_readme
    rows = [Claim("a", "the first", "the first, at length", "section 4", "the models' gains", "3 of 3", "long", "holds"),
            Claim("b", "the second", "the second, at length", "Table 2", STIFF_SETTING, "1 of 2", "long",
                  "does not hold")]
    table = claims_table(rows)
    assert len(table) == 2 + len(rows) and all(line.count("|") == 5 for line in table)
    assert table[2] == "| the first | section 4 | 3 of 3 | holds |"
    assert table[3] == f"| the second ({STIFF_SETTING}) | Table 2 | 1 of 2 | does not hold |"
    readme = tmp_path / "README.md"
    readme.write_text(f"# x\n\nbefore\n{README_CLAIMS[0]}\nold table\n{README_CLAIMS[1]}\nafter\n")
    assert update_readme(readme, rows)
    text = readme.read_text()
    assert "old table" not in text and "\n".join(table) in text and text.endswith("after\n") and "before" in text
    assert update_readme(readme, rows) and readme.read_text() == text   # again: the same file
    plain = tmp_path / "other.md"
    plain.write_text("no markers\n")
    assert not update_readme(plain, rows) and plain.read_text() == "no markers\n"
    assert not update_readme(tmp_path / "missing.md", rows)


def test_every_claim_is_data_with_a_short_line_for_the_readme():
    """Claims are records: a key each, a one-line measurement, a verdict, and as JSON what claims.json holds."""
    import json
    from vnav.study.claims import claims
    from vnav.study.design import SCENARIOS
    found = claims({}, list(SCENARIOS))
    assert [c.key for c in found][:2] == ["convex_succeeds", "dynamical_succeeds"]
    assert len({c.key for c in found}) == len(found)
    assert all(len(c.ours) <= 90 and len(c.headline) <= 60 and c.verdict for c in found)
    assert json.loads(json.dumps([c.as_dict() for c in found]))[0]["key"] == "convex_succeeds"


def test_the_report_breaks_long_prose_and_keeps_tables_figures_and_code_whole():
    from vnav.study.markdown import PROSE_WIDTH, wrapped
    words = " ".join(f"word{k}" for k in range(80))
    table, figure = "| " + " | ".join(["cell"] * 60) + " |", "![a figure](" + "x" * 200 + ".png)"
    code = ["```mermaid", "graph " + "A-->B " * 40, "```"]
    out = wrapped([words, f"- {words}", f"12. {words}", table, figure, *code])
    assert table in out and figure in out and out[-3:] == code
    prose = out[:out.index(table)]
    assert all(len(line) <= PROSE_WIDTH for line in prose)
    assert " ".join(prose).split() == (words + f" - {words} 12. {words}").split()   # the same words, in order
    starts = [k for k, line in enumerate(prose) if line.startswith(("- ", "12. "))]
    assert all(line.startswith("  word") for line in prose[starts[0] + 1:starts[1]])       # under "- "
    assert all(line.startswith("    word") for line in prose[starts[1] + 1:])              # under "12. "
