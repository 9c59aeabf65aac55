"""The report of the study: the claims table, the discussion and ``results.md``.

:mod:`vnav.study.runs` runs the study; this module turns its rows into the verdicts and text of
``docs/results.md``.  Every number written comes from those rows.
"""

from __future__ import annotations

import platform
from pathlib import Path

from hybrid.outputs import write_text

from .claims import (MODELS_GAINS, STIFF_SETTING, approach_summary, claims, fixed, fmt, gain_pairs, head_on_pairs, lookup, sooner_settings,
                     span, stiff_findings, stiff_pairs, strategy_pairs, xi0_comparison)
from .markdown import wrapped
from .metrics import GRID_DT, MANOEUVRE_SPEED, PARAMETERS, SUCCESS_ERROR_PX
from .design import ALONG_XI0, APPROACH_CLEARANCES, APPROACH_T_END, GAIN_STUDY, HEAD_ON_SHOWN, HEAD_ON_T_END, HEAD_ON_X, ON_XI0, STIFF_GAINS, STRATEGIES, VARIANTS, setting
from .runs import MODELS
from ..system import DEFAULT_GAINS


METRICS_HELP = [
    f"Each run's JSON (`vnav run --json`) holds these fields; sampled on a {1000 * GRID_DT:g} ms grid unless said "
    "otherwise.",
    "",
    "- `success`: arrived (every landmark point within `goal_px` of its goal), no collision, no occlusion, "
    f"final feature error under {SUCCESS_ERROR_PX:g} px. `status`: `arrived`, `occlusion_unavoidable` (Remark 1: "
    "the robot stopped), "
    "`collision` (the `collided` mode, or a controller alone whose body went through an obstacle), `timeout`, "
    "`interrupted`, or the engine's fault status (`engine_status` is the engine's own: `terminal` for the first "
    "three, `completed` for a timeout).",
    "- `min_clearance_m`: smallest distance from the body to an obstacle surface (0 is contact; null in a room "
    "without obstacles).",
    "- `max_control_jump`: largest |q̇(t_s+) - q̇(t_s-)| over the switches of the control law, evaluated at "
    "the event instants themselves (not on the grid); `switches` lists each one, `switch_count` counts them.",
    "- `rms_delta_ca_m`: RMS of δ (signed distance to ξ0, eq 9) while q̇_ca has any weight (dynamical: mode "
    "`ca`; convex: μ_coll > 0). `rms_delta_ca_only_m`: the same while q̇_ca acts alone (dynamical: mode `ca`; "
    "convex: μ_coll = 1), the comparison in which both strategies apply the same law. `peak_delta_ca_m`: "
    "largest |δ| while q̇_ca has any weight. `delta_half_return_s`: in the avoidance with that peak, the time "
    "from it until |δ| is half of it (how fast the robot is brought back towards ξ0). `back_on_xi0_s`: the "
    f"same until |δ| ≤ {ON_XI0} (back on ξ0), none when the avoidance ends first. `time_on_xi0_s`: time with "
    f"|δ| ≤ {ON_XI0} and |α| ≤ {ALONG_XI0} while q̇_ca has any weight — the robot on ξ0 and moving along it, the goal "
    "(δ, α) = (0, 0) of the path following (eq 9), not merely crossing the envelope.",
    "- `max_acceleration_jump`: largest |q̈(t_s+) - q̈(t_s-)| over the switches (one-sided differences of q̇ on "
    "the dense output at each event; continuous control only, none under a zero-order hold); `accel_jump` in "
    "`switches` gives each one.",
    f"- `manoeuvres`: reversals of v between speeds above {100 * MANOEUVRE_SPEED:g} cm/s; `min_linear_velocity`: the lowest v (0 for a "
    "run that starts or ends at rest, negative when the robot backs up); `peak_angular_velocity`: the largest "
    "|ω|; `peak_pan_rate`: the largest |ϖ|; `max_abs_pan_deg`: the largest |ϑ| (the paper's pan platform has "
    "no travel limit, a real one does); "
    "`heading_range_deg`: max θ - min θ over the run (above 180° the base has turned round).",
    "- `peak_linear_acceleration`, `peak_angular_acceleration`, `peak_pan_acceleration`: largest finite "
    f"differences of q̇ on the grid (a jump of the control shows as jump/{1000 * GRID_DT:g} ms).",
    "- `time_in_controller_s`: time with vs, oa or ca alone in force, and blended (convex only).",
]


def control_name(row) -> str:
    """How a run's control was applied, in words: ``100 ms hold`` (its hold period) or ``continuous``."""
    return f"{1000 * row['hold_s']:g} ms hold" if row["hold_s"] else "continuous"


def model_value(strategy: str, name: str):
    """A parameter's value in ``strategy``'s model file, for the report's prose."""
    from ..runner import load, strategy_model
    return load(strategy_model(strategy)).params[name]


def approach_clearance() -> float:
    """How far the straight way of ``approach.yaml`` passes from its obstacle's surface (m; from the body)."""
    from ..scenario import load_scenario
    scenario = load_scenario(MODELS / "scenarios" / "approach.yaml")
    (ob,) = scenario.obstacles
    return abs(ob.y) - ob.radius - scenario.geometry.body_radius


def discussion(results: dict, scenarios, approach=None, gains=None, stiff=None, head_on_stiff=None) -> list[str]:
    """Paragraphs that explain each disagreement, with the numbers of this study."""
    get = lookup(results)
    counted = PARAMETERS["convex"]["total"]
    out = ["- **Leaving an obstacle with convex combination relies on one deviation from eq (19).** After "
           f"`LEAVE` the decrease of μ_coll is also bounded by a {model_value('convex', 'leave_ramp_s'):g} s ramp "
           "in time (`leave_ramp_s`, docs/theory.md): with eq (19) alone μ_coll stays at 1 on ξ0 and the robot "
           "circles the obstacle (pinned by "
           "`tests/test_study.py::test_convex_combination_with_eq19_alone_circles_after_leave`). "
           f"It adds a parameter to the {counted} of section 4.2."]
    stuck = [s for s in scenarios if get(s, "convex") and get(s, "convex")["status"] == "timeout"
             and any(w["name"].endswith("leave") or "+leave" in w["name"] for w in get(s, "convex")["switches"])]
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
    pairs = strategy_pairs(get, scenarios)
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
    c2, d2 = get("test2", "convex"), get("test2", "dynamical")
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
    if stiff:
        out.append(_stiff_paragraph(stiff, get, head_on_stiff))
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


def _set_options(values: dict) -> str:
    """``vnav sweep``'s ``--set`` options for ``{name: value or [values]}``."""
    return " ".join(f"--set {name}=" + ",".join(f"{v:g}" for v in (vs if isinstance(vs, (list, tuple)) else [vs]))
                    for name, vs in values.items())


def stiff_section(stiff, figures: str | None = None) -> list[str]:
    """The table of the stiff study for results.md (and its figures, ``stiff_<test>_compare.png`` in
    ``figures``)."""
    lines = ["## The tests with stiffer collision avoidance", "",
             f"test1-3 with {STIFF_SETTING} (our gains otherwise), the same for both strategies; `vnav sweep "
             f"vnav/models/scenarios/test1.yaml vnav/models/scenarios/test2.yaml vnav/models/scenarios/test3.yaml --strategy "
             f"convex dynamical {_set_options(STIFF_GAINS)}` (and with "
             f"`--hold {VARIANTS['hold']['hold']:g}`) gives the same rows. *q̇_ca alone*: RMS of δ while it acts alone (convex: μ_coll "
             "= 1), – when it never does.", "",
             "| test | strategy | control | status | t [s] | min clearance [m] | manoeuvres | peak abs(δ) [m] | "
             "back on ξ0 [s] | on ξ0 [s] | q̇_ca alone, RMS δ [m] | max jump | switches |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in stiff:
        lines.append(f"| {r['scenario']} | {r['strategy']} | {control_name(r)} | "
                     f"{r['status']} | {r['t_final_s']:.1f} | {r['min_clearance_m']:.3f} | {r['manoeuvres']} | "
                     f"{fmt(r['peak_delta_ca_m'])} | {fmt(r['back_on_xi0_s'])} | {r['time_on_xi0_s']:.2f} | "
                     f"{fmt(r['rms_delta_ca_only_m'])} | {fmt(r['max_control_jump'])} | {r['switch_count']} |")
    lines.append("")
    if figures:
        for name in dict.fromkeys(r["scenario"] for r in stiff):
            lines += [f"![{name} with stiffer collision avoidance]({figures}/stiff_{name}_compare.png)", ""]
    return lines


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


def gain_section(gains) -> list[str]:
    """The gain study's table for results.md."""
    lines = ["## ξ0 tracking against the gains of collision avoidance", "",
             f"test1 and `approach.yaml` (as written: the straight way {approach_clearance():.2g} m from the obstacle) "
             f"with λ_ca and k "
             f"(eq 10, 15, 32) varied, the same for both strategies; runs end at {APPROACH_T_END:g} s. Columns as "
             f"in the previous table; `vnav sweep vnav/models/scenarios/test1.yaml vnav/models/scenarios/approach.yaml "
             f"--strategy convex dynamical {_set_options(GAIN_STUDY)} "
             f"--t-end {APPROACH_T_END:g}` gives the "
             f"same rows.", "",
             "| scenario | λ_ca | k | peak abs(δ) convex / dynamical [m] | back on ξ0 convex / dynamical [s] | "
             "time on ξ0 convex / dynamical [s] | min clearance convex / dynamical [m] |", "|---|---|---|---|---|---|---|"]
    for s, lam, k, c, d in gain_pairs(gains):
        lines.append(f"| {s} | {lam:g} | {k:g} | {fmt(c['peak_delta_ca_m'])} / {fmt(d['peak_delta_ca_m'])} | "
                     f"{fmt(c['back_on_xi0_s'])} / {fmt(d['back_on_xi0_s'])} | {c['time_on_xi0_s']:.2f} / "
                     f"{d['time_on_xi0_s']:.2f} | {c['min_clearance_m']:.3f} / {d['min_clearance_m']:.3f} |")
    return lines + [""]


def head_on_section(head_on, params: dict | None = None, figure: str | None = None) -> list[str]:
    """The head-on family's table for results.md (``params``: the gains its runs replaced, if any; ``figure``:
    the path of its figure of :data:`HEAD_ON_SHOWN`, if drawn)."""
    replaced = setting(params or {})
    see = "\"The head-on family at the stiff gains\"" if params else "\"The floor after LEAVE starts at d1\""
    command = "python scripts/head_on.py" + (" " + _set_options(params) if params else "")
    lines = ["## Past a low obstacle across the way" + (f", with {replaced}" if replaced else ""), "",
             f"`vnav/models/scenarios/approach.yaml` with its low obstacle at x = {HEAD_ON_X:g} m, of the given radius "
             f"and centred "
             f"y off the straight way (so across it); runs end at {HEAD_ON_T_END:g} s"
             + (f"; {replaced} for both strategies (our gains otherwise)" if replaced else "")
             + f". `{command}` gives the same rows; docs/theory.md ({see}) explains what each strategy does "
             f"there. *turned*: max θ - min θ (above 360°: the base went round the obstacle); *back on ξ0*, "
             f"*on ξ0*: as in the approach table (– : never back).", "",
             "| radius [m] | y [m] | status convex / dynamical | t [s] | min clearance [m] | turned [°] | "
             "path [m] | manoeuvres | back on ξ0 [s] | on ξ0 [s] |", "|---|---|---|---|---|---|---|---|---|---|"]
    for (radius, y), (c, d) in head_on_pairs(head_on).items():
        lines.append(f"| {radius:g} | {y:g} | {c['status']} / {d['status']} | {c['t_final_s']:.1f} / "
                     f"{d['t_final_s']:.1f} | {c['min_clearance_m']:.3f} / {d['min_clearance_m']:.3f} | "
                     f"{c['heading_range_deg']:.0f} / {d['heading_range_deg']:.0f} | {c['path_length_m']:.1f} / "
                     f"{d['path_length_m']:.1f} | {c['manoeuvres']} / {d['manoeuvres']} | "
                     f"{fmt(c['back_on_xi0_s'])} / {fmt(d['back_on_xi0_s'])} | "
                     f"{c['time_on_xi0_s']:.2f} / {d['time_on_xi0_s']:.2f} |")
    if figure:
        radius, y = HEAD_ON_SHOWN
        lines += ["", f"![radius {radius:g} m, y {y:g} m{', ' + replaced if replaced else ''}]({figure})"]
    return lines + [""]


def approach_section(approach, figures: str) -> list[str]:
    """The approach family's table and figure for results.md."""
    lines = ["## ξ0 tracking against the approach", "",
             f"`vnav/models/scenarios/approach.yaml` with its obstacle moved sideways: the straight way to the landmark "
             f"passes at the given clearance from the obstacle's surface (0: the body would graze it). Each run "
             f"ends at {APPROACH_T_END:g} s, after the avoidance. *back on ξ0*: from the deepest point to "
             f"abs(δ) ≤ {ON_XI0} within the avoidance (– : the avoidance ended first); *time on ξ0*: abs(δ) ≤ "
             f"{ON_XI0} and abs(α) ≤ {ALONG_XI0} while q̇_ca acts (the goal (δ, α) = (0, 0) of eq 9). *q̇_ca alone*: dynamical "
             f"`COLL` (d_coll ≤ d-), convex `AVOID` (μ_coll = 1).", "",
             "| clearance [m] | strategy | avoided | q̇_ca alone | min clearance [m] | peak abs(δ) [m] | "
             "RMS δ [m] | back on ξ0 [s] | time on ξ0 [s] |", "|---|---|---|---|---|---|---|---|---|"]
    for r in approach:
        lines.append(f"| {r['clearance_m']:.2f} | {r['strategy']} | {fmt(r['avoided'])} | "
                     f"{fmt(r['reached_xi_minus'])} | {r['min_clearance_m']:.3f} | {fmt(r['peak_delta_ca_m'])} | "
                     f"{fmt(r['rms_delta_ca_m'])} | {fmt(r['back_on_xi0_s'])} | {r['time_on_xi0_s']:.2f} |")
    lines += ["", f"![ξ0 tracking against the approach]({figures}/approach.png)", ""]
    return lines


#: the lines of the README between which `vnav reproduce --docs` writes the table of claims
README_CLAIMS = ("<!-- claims: written by `vnav reproduce --docs docs` from the study's runs -->", "<!-- /claims -->")


def claims_table(rows, results_link: str = "docs/results.md") -> list[str]:
    """The README's table of claims: one line each, the paper's statement, ours, the verdict."""
    from .accounts import KEYS, summary_row
    lines = [f"| claim ([all numbers]({results_link})) | paper | ours | verdict |", "|---|---|---|---|"]
    for c in rows:
        if c.key in KEYS:   # the accounts of test 1 and 2: one row for all, after the others
            continue
        gains = "" if c.gains in (MODELS_GAINS, "–") else f" ({c.gains})"
        lines.append(f"| {c.headline}{gains} | {c.source} | {c.ours} | {c.verdict} |")
    told = summary_row(rows)
    return lines + ([told] if told else [])


def update_readme(readme: Path, rows) -> bool:
    """Write the table of claims into ``readme`` between :data:`README_CLAIMS`; False when the markers are not
    both there (then nothing is written)."""
    if not readme.exists():
        return False
    text = readme.read_text(encoding="utf-8")
    begin, end = README_CLAIMS
    if begin not in text or end not in text or text.index(begin) > text.index(end):
        return False
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    write_text(readme, head + begin + "\n" + "\n".join(claims_table(rows)) + "\n" + end + tail)
    return True


def write_results(results: dict, docs: Path, figures: str, graphs: dict, scenarios, wall: float, approach=None,
                  gains=None, stiff=None, head_on=None, head_on_stiff=None, reused=(0, 0)):
    """``results.md`` in ``docs`` from the study's rows (``reused``: how many of its runs, of how many, were
    read back from an interrupted study, which the wall time then leaves out)."""
    lines = ["# Results: the comparative study", "",
             "Generated by `vnav reproduce` (into `docs/` by `vnav reproduce --docs docs`) — do not edit by hand. "
             "Every number below comes from the runs of this command (the metrics JSON of each run is in "
             "`out/study/`).", "",
             f"Machine: {platform.machine()}, Python {platform.python_version()}; the study took {wall:.0f} s "
             "of wall time" + (f" ({reused[0]} of its {reused[1]} runs read back from an interrupted study "
                               f"with --resume, not made again)" if reused[0] else "") + ".", "",
             "## Claims of section 4 and Table 2, checked", "",
             "Each row is computed from the runs below (`vnav.study.claims`; `claims.json` beside this report holds the "
             "same rows as data).  Whether one gain set, the same for both strategies and every test, makes "
             "every row the three tests decide hold together is searched by `vnav gainset`; its report, with the "
             "map of which claims hold where, is `docs/gainset.md`.", "",
             "| | claim | paper | gains | ours | verdict |", "|---|---|---|---|---|---|"]
    checked = claims(results, scenarios, approach, gains, stiff, head_on, head_on_stiff)
    for k, c in enumerate(checked, 1):
        lines.append(f"| {k} | {c.claim} | {c.source} | {c.gains} | {c.ours} | {c.verdict} |")
    lines += ["", "The numbers behind each row:", ""] + [f"{k}. {c.numbers}" for k, c in enumerate(checked, 1)]
    lines += (["", "## Where our numbers disagree, and why", ""]
              + discussion(results, scenarios, approach, gains, stiff, head_on_stiff))
    lines += ["", "## What the metrics mean", ""] + METRICS_HELP
    lines += ["", "## Every run", "",
              "| test | strategy | control | status | success | t [s] | min clearance [m] | final error [px] | "
              "max jump | RMS δ in ca [m] | RMS δ, ca alone [m] | peak abs(δ) [m] | manoeuvres | min v [m/s] | "
              "peak v [m/s] | max abs(ϑ) [°] | path [m] |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for tag in sorted(results):
        m = results[tag]
        control = control_name(m)
        if m.get("sensing") == "sonar":
            control += f", sonar (noise {fmt(m['sonar_noise_m'])} m, hysteresis {fmt(m['sonar_margin_m'])} m)"
        lines.append(f"| {m['scenario']} | {m['strategy']} | {control} | {m['status']} | {fmt(m['success'])} | "
                     f"{m['t_final_s']:.1f} | {m['min_clearance_m']:.3f} | {m['final_feature_error_px']:.2f} | "
                     f"{fmt(m['max_control_jump'])} | {fmt(m['rms_delta_ca_m'])} | {fmt(m['rms_delta_ca_only_m'])} | "
                     f"{fmt(m['peak_delta_ca_m'])} | {m['manoeuvres']} | {fixed(m['min_linear_velocity'])} | "
                     f"{m['max_speed']:.2f} | {m['max_abs_pan_deg']:.0f} | {m['path_length_m']:.2f} |")
    if approach:
        lines += [""] + approach_section(approach, figures)
    if gains:
        lines += gain_section(gains)
    if stiff:
        lines += stiff_section(stiff, figures)
    if head_on:
        lines += [""] + head_on_section(head_on, figure=f"{figures}/head_on_compare.png")
    if head_on_stiff:
        lines += [""] + head_on_section(head_on_stiff, STIFF_GAINS, f"{figures}/head_on_stiff_compare.png")
    lines += ["", "## Figures", "",
              "Each comparison draws the path of M coloured by the controller in force (*blend*: convex combination "
              "with more than one controller weighted) and, below it, v, ω and ϖ (with μ_occ and μ_coll for convex "
              "combination) on one span of time and one scale of values for both strategies; the shaded bands are "
              "dynamical sequencing's occlusion avoidance (green) and collision avoidance (red), the dotted lines "
              "the switches of the control law. Below each comparison, each run alone (risk weights or the active "
              "controller, v, and ω, ϖ in rad/s, as in the comparisons).", ""]
    for name in scenarios:
        lines += [f"### {name}", "", f"![{name}: both strategies]({figures}/{name}_compare.png)", ""]
        for st in STRATEGIES:
            lines += [f"![{name} {st}]({figures}/{name}_{st}_continuous.png)", ""]
    lines += ["## Event logs (continuous runs)", ""]
    for name in scenarios:
        for st in STRATEGIES:
            m = results.get(f"{name}_{st}_continuous")
            if not m:
                continue
            lines += [f"### {name}, {st}", "", "| t [s] | transition | from | to | jump of q̇ |", "|---|---|---|---|---|"]
            for s in m["switches"]:
                lines.append(f"| {s['t']:.6f} | {s['name']} | {s['from']} | {s['to']} | {fmt(s.get('jump'))} |")
            lines.append("")
    lines += ["## Mode graphs", ""]
    for st, text in graphs.items():
        lines += [f"### {st} (`vnav/models/vnav_{st}.yaml`, [SVG]({figures}/graph_{st}.svg))", "", "```mermaid",
                  text.rstrip(), "```", ""]
    write_text(docs / "results.md", "\n".join(wrapped(lines)) + "\n")

