"""The paragraphs of results.md that explain where our numbers disagree with the paper, and why.

Each paragraph reads the study's runs (:mod:`vnav.study.runs`) and appears only when its case arises; every
number in it comes from the runs or from the models.  :mod:`vnav.study.report` puts them under "Where our
numbers disagree, and why".
"""

from __future__ import annotations

from .claims import (STIFF_SETTING, approach_summary, fixed, fmt, head_on_pairs, lookup, sooner_settings, span,
                     stiff_findings, stiff_pairs, strategy_pairs, xi0_comparison)
from .design import APPROACH_CLEARANCES, STRATEGIES, VARIANTS
from .metrics import PARAMETERS
from ..system import DEFAULT_GAINS


def model_value(strategy: str, name: str):
    """A parameter's value in ``strategy``'s model file, for the report's prose."""
    from ..runner import load, strategy_model
    return load(strategy_model(strategy)).params[name]


def _leave_paragraph() -> list[str]:
    """The one deviation from eq (19) convex combination needs to leave an obstacle."""
    counted = PARAMETERS["convex"]["total"]
    return ["- **Leaving an obstacle with convex combination relies on one deviation from eq (19).** After "
           f"`LEAVE` the decrease of μ_coll is also bounded by a {model_value('convex', 'leave_ramp_s'):g} s ramp "
           "in time (`leave_ramp_s`, docs/theory.md): with eq (19) alone μ_coll stays at 1 on ξ0 and the robot "
           "circles the obstacle (pinned by "
           "`tests/test_study.py::test_convex_combination_with_eq19_alone_circles_after_leave`). "
           f"It adds a parameter to the {counted} of section 4.2."]


def _failure_paragraphs(get, scenarios, stuck) -> list[str]:
    """Convex runs that fail, and runs that fail under the hold only."""
    out = []
    failed = [s for s in scenarios if get(s, "convex") and not get(s, "convex")["success"] and s not in stuck]
    if failed:
        out.append("- **Convex combination fails " + ", ".join(f"{s} ({get(s, 'convex')['status']})" for s in failed)
                   + "** — see the event log of the run below.")
    held_failures = [(s, st, get(s, st, "hold")) for s in scenarios for st in STRATEGIES
                     if get(s, st, "hold") and not get(s, st, "hold")["success"]
                        and get(s, st) and get(s, st)["success"]]
    for s, st, m in held_failures:
        out.append(
            f"- **{st.capitalize()} {s} fails with the {1000 * m['hold_s']:g} ms hold only** ({m['status']} at "
            f"t = {m['t_final_s']:.1f} s; the continuous run arrives). Its base turns at up to "
            f"{m['peak_angular_velocity']:.2f} rad/s ({m['hold_s'] * m['peak_angular_velocity']:.2f} rad per held "
            f"sample). docs/theory.md (\"A tracked obstacle that leaves\") analyses the convex test-3 case: near O3 "
            f"the held pan rate compensates only part of that turn and the landmark reaches the image side; it also "
            f"says why that run changed with the event-driven re-selection of the danger.")
    return out


def _stuck_paragraph(get, stuck) -> list[str]:
    """Convex runs circling an obstacle until t_end (eq 19 alone)."""
    out = []
    if stuck:
        lengths = ", ".join(f"{s}: {get(s, 'convex')['path_length_m']:.1f} m" for s in stuck)
        dynamical_lengths = ", ".join(f"{get(s, 'dynamical')['path_length_m']:.1f} m" for s in stuck
                                      if get(s, "dynamical")) or "no run"
        out.append(
            f"- **Convex combination does not finish {', '.join(stuck)}.** In these runs the base reaches ξ- "
            f"(`AVOID`), so μ_coll = 1 and only q̇_ca acts. When the pan angle returns to zero (`LEAVE`), eq (19) "
            f"makes μ_coll fall from 1 at d1 = d_coll to 0 at d+, but q̇_ca, still weighted by μ_coll ≈ 1, "
            f"holds the robot on ξ0 = d1: the robot keeps circling the obstacle until t_end (path lengths "
            f"{lengths}, against {dynamical_lengths} for dynamical sequencing). This is the local-minimum drawback the "
            f"paper names for convex combination (section 4.2 (i)); in the paper's own tests μ_coll never reached 1, "
            f"so the leaving logic of eq (19) was not exercised. Dynamical sequencing leaves the obstacle because "
            f"its switch to q̇_vs is a change of controller, not of a weight.")
    return out


def _jump_paragraph(get, scenarios) -> list[str]:
    """Where the convex law jumps though every μ is continuous."""
    out = []
    jumps = {s: get(s, "convex")["max_control_jump"] for s in scenarios if get(s, "convex")}
    if jumps and max(jumps.values()) >= 1e-6:
        out.append(
            "- **The convex law jumps, though every μ is continuous.** The largest jumps ("
            + ", ".join(f"{s}: {v:.3g}" for s, v in jumps.items())
            + ") happen at `retarget` events: Remark 1 avoids the nearest danger, and when another obstacle or an "
              "image side becomes the nearest, q̇_oa and q̇_ca (eq 14-15) change discontinuously; eq (17) passes "
              "the jump on whenever their weight is not 0. The dynamical automaton recomputes κ at the same events "
              "and stays continuous (largest jump "
            + f"{max(get(s, 'dynamical')['max_control_jump'] for s in scenarios if get(s, 'dynamical')):.1e}).")
    return out


def _xi0_paragraph(pairs, approach, gains) -> list[str]:
    """Why dynamical sequencing is not the closer to ξ0 here."""
    out = []
    worse = [(s, c, d) for s, c, d in pairs if c["rms_delta_ca_only_m"] is not None
             and d["rms_delta_ca_only_m"] is not None and d["rms_delta_ca_only_m"] >= c["rms_delta_ca_only_m"]]
    if worse:
        out.append(
            "- **ξ0 tracking.** Once q̇_ca acts alone both strategies apply the same law (eq 15 and eq 32 share "
            "e_ca and λ_ca, and both start it on ξ-), yet our δ is larger for dynamical sequencing ("
            + "; ".join(f"{s}: RMS {d['rms_delta_ca_only_m']:.3f} vs {c['rms_delta_ca_only_m']:.3f} m, peak |δ| "
                        f"{d['peak_delta_ca_m']:.3f} vs {c['peak_delta_ca_m']:.3f} m" for s, c, d in worse)
            + "). The difference is how each arrives on ξ-: convex combination has been blending q̇_ca in since ξ0, "
              "so the base reaches ξ- already turned along the envelope; dynamical sequencing switches at ξ- "
              "(COLL, eq 31) with the full visual-servoing velocity, and the transient κ e^{-τ_ca (t-t_s)} that "
              "makes the switch continuous keeps that inward motion for about 1/τ_ca. From the deepest point δ "
              "returns through the sliding variable δ + kα at the rates λ_ca and v_r/k ("
            + f"{DEFAULT_GAINS['lambda_ca']:g} and {DEFAULT_GAINS['v_r'] / DEFAULT_GAINS['k_coll']:.3g} 1/s with "
              "our gains), over several seconds, and collision avoidance ends (pan back to 0) before it has settled, "
              "as the paper itself notes for its first obstacle. With our gains the claim is not supported by our runs."
            + (_approach_paragraph(approach) if approach else "") + (_gain_paragraph(gains) if gains else ""))
    return out


def _test2_paragraph(c2, d2) -> list[str]:
    """Test 2's manoeuvre: absent, or present on its chosen geometry."""
    out = []
    if c2 and d2 and not (c2["manoeuvres"] > 0 and d2["manoeuvres"] == 0):
        out.append(
            f"- **Manoeuvres in test 2.** Neither strategy reverses its linear velocity in our test 2 (reversals: "
            f"convex {c2['manoeuvres']}, dynamical {d2['manoeuvres']}). In eq (17) v can only change sign if one of the blended "
            f"controllers asks for v < 0; in our runs q̇_vs keeps v > 0 until the goal. The linear velocity of q̇_ca is exactly -λ_ca (l - v_r t - c_l) (the first row of J_coll is (1, 0, 0), "
            f"eq 12; tested), so it turns negative only after the blend has outrun the reference abscissa by "
            f"v_r/λ_ca = {DEFAULT_GAINS['v_r'] / DEFAULT_GAINS['lambda_ca']:.2f} m inside ξ0 — and in our runs the blended speed there is close to v_r. q̇_oa asks for "
            f"v < 0 only when moving forward brings the occluder towards the features in the image; in our test 2 "
            f"the occlusion risk is over (d_occ > D0) before the base reaches ξ0. A random search over test-2 "
            f"variants (`scripts/manoeuvre_search.py`, results in docs/theory.md) found no reversal near an "
            f"obstacle either. The local minimum of convex combination shows instead as the circling of "
            f"eq (19) alone (first point).")
    if c2 and d2 and c2["manoeuvres"] > 0 and d2["manoeuvres"] == 0:
        reached = any(w["to"] == "ca" for w in d2["switches"])
        out.append(
            f"- **Test 2 manoeuvres: the claim holds, on a geometry chosen for it.** Convex combination reverses v "
            f"{c2['manoeuvres']} times (lowest v {fixed(c2['min_linear_velocity'])} m/s) near O1 while μ_coll stays "
            f"below 1, and arrives at {c2['t_final_s']:.1f} s; dynamical sequencing does not reverse and arrives at "
            f"{d2['t_final_s']:.1f} s. test2.yaml was found by a search over a tall obstacle grazed inside ξ0 "
            f"(docs/theory.md gives the commands, how rare the manoeuvre is in that family and how robust it is "
            f"near this geometry). The reversals are small (a few cm/s): the base gets back from O1 by turning "
            f"round rather than by backing up. Its heading sweeps {c2['heading_range_deg']:.0f}° over the run "
            f"while the pan turns the other way to keep the landmark in view, to {c2['max_abs_pan_deg']:.0f}° "
            f"(dynamical sequencing: {d2['heading_range_deg']:.0f}° and {d2['max_abs_pan_deg']:.0f}°), "
            + ("more than a full turn of the camera on its platform, which a pan with a travel limit could not "
               "follow (the paper models none). " if c2["max_abs_pan_deg"] > 360 else "")
            + ("Dynamical sequencing never reaches ξ- in this test, so the paper's remark that it follows the "
               "envelope in test 2 is not exercised here." if not reached else ""))
    return out


def _acceleration_paragraph(pairs) -> list[str]:
    """The acceleration jumps at the switches of both strategies."""
    out = []
    if pairs:
        out.append(
            "- **Acceleration at switches.** Dynamical sequencing is continuous only at first order: at a switch "
            "κ e^{-τ(t-t_s)} starts with the slope -τκ while the previous law stops, so q̈ jumps (largest jump "
            + "; ".join(f"{s}: {fmt(d['max_acceleration_jump'])} dynamical against {fmt(c['max_acceleration_jump'])} "
                        f"convex" for s, c, d in pairs)
            + "), as Table 2 warns, and its peaks of dv/dt are larger where convex combination has no jump ("
            + "; ".join(f"{s}: {d['peak_linear_acceleration']:.2f} vs {c['peak_linear_acceleration']:.2f} m/s²"
                        for s, c, d in pairs)
            + "). Convex combination is not C¹ at its switches either: μ_occ and μ_coll (eq 18-19) start and stop "
              "their ramps with a non-zero slope; where it jumps (see above) its peaks are far larger.")
    return out


def discussion(results: dict, scenarios, approach=None, gains=None, stiff=None, head_on_stiff=None) -> list[str]:
    """Paragraphs that explain each disagreement, with the numbers of this study."""
    get = lookup(results)
    stuck = [s for s in scenarios if get(s, "convex") and get(s, "convex")["status"] == "timeout"
             and any(w["name"].endswith("leave") or "+leave" in w["name"] for w in get(s, "convex")["switches"])]
    pairs = strategy_pairs(get, scenarios)
    c2, d2 = get("test2", "convex"), get("test2", "dynamical")
    out = (_leave_paragraph() + _failure_paragraphs(get, scenarios, stuck) + _stuck_paragraph(get, stuck)
           + _jump_paragraph(get, scenarios) + _xi0_paragraph(pairs, approach, gains) + _test2_paragraph(c2, d2)
           + ([_stiff_paragraph(stiff, get, head_on_stiff)] if stiff else []) + _acceleration_paragraph(pairs))
    return out or ["- Every checked claim holds with our numbers."]


def _stiff_paragraph(stiff, get=None, head_on_stiff=None) -> str:
    f = stiff_findings(stiff)
    pairs = stiff_pairs(stiff)
    text = (f"- **One gain set for each claim.** With stiffer collision avoidance ({STIFF_SETTING}; the same for "
            f"both strategies and every test; section \"The tests with stiffer collision avoidance\" below) "
            + (f"every run succeeds ({len(stiff)} of {len(stiff)}, continuous and under the "
               f"{1000 * VARIANTS['hold']['hold']:g} ms hold)"
               if not f["failed"] else f"some runs fail ({', '.join(f['failed'])})")
            + " and dynamical sequencing "
            + ("is" if f["xi0_holds"] else "is not everywhere")
            + " brought back to ξ0 more rapidly and follows it longer ("
            + "; ".join(f"{s}: back after {fmt(d['back_on_xi0_s'])} s against {fmt(c['back_on_xi0_s'])} s, on ξ0 "
                        f"{d['time_on_xi0_s']:.1f} s against {c['time_on_xi0_s']:.1f} s"
                        for s, (c, d) in f["avoided"].items())
            + "), the paper's account of its test 1.")
    deeper = [s for s, (c, d) in f["avoided"].items() if d["peak_delta_ca_m"] > c["peak_delta_ca_m"]]
    if deeper:
        text += (f" It still goes deeper ({', '.join(deeper)}): it starts collision avoidance on ξ- by design "
                 "(eq 31), where convex combination has been blending q̇_ca in since ξ0.")
    c1 = pairs.get("test1", (None, None))[0]
    if c1 is not None and c1["peak_delta_ca_m"] is not None and c1["rms_delta_ca_only_m"] is None:
        text += (f" Convex combination no longer reaches μ_coll = 1 in test 1 (peak abs(δ) "
                 f"{c1['peak_delta_ca_m']:.3f} m, short of ξ-): q̇_ca is never applied alone, as in the paper.")
    if get is not None:
        counts = [(s, st, r["switch_count"], get(s, st)["switch_count"]) for s, (c, d) in pairs.items()
                  for st, r in (("convex", c), ("dynamical", d)) if get(s, st) and "switch_count" in get(s, st)]
        more = [(s, st, n, m) for s, st, n, m in counts if n > 3 * max(m, 1)]
        if more:
            text += (" The stronger pan term has a price: the features' nearest danger flips between the two image "
                     "sides as the pan pushes them off whichever is nearer (the `retarget` events of d_occ, eq 11's "
                     "g = ∂(1/d_occ)/∂q turning with it), and the pan chatters (switches of the control law "
                     + ", ".join(f"{s} {st} {n} against {m} with our gains" for s, st, n, m in more) + ").")
    if f["test2"] is not None:
        c2, d2 = pairs["test2"]
        if c2["manoeuvres"] == 0:
            text += (f" But test 2's manoeuvre is gone (reversals: convex {c2['manoeuvres']}, dynamical "
                     f"{d2['manoeuvres']}; arrival {c2['t_final_s']:.1f} s and {d2['t_final_s']:.1f} s): the blend "
                     "no longer stalls near O1. With our gains the manoeuvre is there and the ξ0 claim is not; no "
                     "set of gains we tried gives both (nor a slower reference speed v_r, which also gives the ξ0 "
                     "claim and takes the manoeuvre away), nor did a search for a test-2 geometry at the stiffer "
                     "gains (docs/theory.md).")
        else:
            text += f" Test 2's manoeuvre stays (reversals: convex {c2['manoeuvres']}, dynamical {d2['manoeuvres']})."
    if head_on_stiff:
        pairs = head_on_pairs(head_on_stiff)
        h = xi0_comparison(pairs)
        stuck = [f"radius {g[0]:g} m, y {g[1]:g} m: {c['status']} at {c['t_final_s']:.0f} s, the base turned through "
                 f"{c['heading_range_deg']:.0f}°" for g, (c, _) in pairs.items() if c["status"] != "arrived"]
        reversing = sum(r["manoeuvres"] > 0 for pair in pairs.values() for r in pair)
        text += (f" Past a low obstacle across the way (the head-on family at these gains, section below: a "
                 f"collision risk straight ahead, the setting in which the paper's test 2 has dynamical sequencing "
                 f"follow the envelope) dynamical sequencing is back on ξ0 sooner at {sum(h['back_sooner'].values())}"
                 f" and on ξ0 longer at {sum(h['follows'].values())} of the {len(h['avoided'])} obstacles both avoid "
                 f"(on ξ0 {span([d['time_on_xi0_s'] for _, d in h['avoided'].values()], 's')} against "
                 f"{span([c['time_on_xi0_s'] for c, _ in h['avoided'].values()], 's')})"
                 + (f", and convex combination does not get past {len(stuck)} ({'; '.join(stuck)})" if stuck else "")
                 + ("; no run reverses v, so test 2's back-and-forth is not there either." if not reversing
                    else f"; {reversing} runs reverse v."))
    return text


def _approach_paragraph(approach) -> str:
    summary = approach_summary(approach)
    c, d = summary["convex"], summary["dynamical"]
    return (f" The approach family (one low obstacle, the straight way moved from contact to "
            f"{max(APPROACH_CLEARANCES):g} m off its surface; table and figure below) shows the same at every "
            f"offset: where both avoid, dynamical sequencing goes deeper ({summary['dynamical_deeper']} of "
            f"{summary['pairs']}) and is never back on ξ0 when `END_COLL` ends the avoidance ({d['back']} of "
            f"{d['avoided']}), because the pan is back to 0 — the base heads for the landmark again — after a "
            f"short arc; convex combination keeps q̇_ca weighted until ξ+, is back on ξ0 in {c['back']} of "
            f"{c['avoided']} avoidances and follows it for {c['on_s']:.1f} s in all (dynamical {d['on_s']:.1f} s).")


def _gain_paragraph(gains) -> str:
    sooner = sooner_settings(gains)
    if not sooner:
        return (" Stiffer path following (the gain study below) does not change this: dynamical sequencing is "
                "never back on ξ0 sooner than convex combination.")
    return (" Stiffer path following (the gain study below) changes one half of the picture: with "
            + "; ".join(f"λ_ca={lam:g}, k={k:g} on {s} ({d['back_on_xi0_s']:.1f} s against "
                        + (f"{c['back_on_xi0_s']:.1f} s" if c["back_on_xi0_s"] is not None else "never") + ")"
                        for s, lam, k, c, d in sooner)
            + " dynamical sequencing is back on ξ0 sooner after its deepest point than convex combination, whose "
              "blended q̇_ca lets the robot drift back: the paper's \"more rapidly brought back\". It still goes "
              "deeper in every setting (the gains are the same for both strategies, as in the paper).")
