"""The report of the study: the claims table, the discussion and ``results.md``.

:mod:`vnav.study.runs` runs the study; this module turns its rows into the verdicts and text of
``docs/results.md``.  Every number written comes from those rows.
"""

from __future__ import annotations

import platform
from pathlib import Path

from hybrid.outputs import write_text

from .claims import MODELS_GAINS, STIFF_SETTING, claims, fixed, fmt, gain_pairs, head_on_pairs
from .design import (ALONG_XI0, APPROACH_T_END, GAIN_STUDY, HEAD_ON_SHOWN, HEAD_ON_T_END, HEAD_ON_X, ON_XI0, STIFF_GAINS,
                     STRATEGIES, VARIANTS, setting)
from .beyond import section
from .discussion import discussion
from .markdown import wrapped
from .metrics import GRID_DT, MANOEUVRE_SPEED, SUCCESS_ERROR_PX
from .runs import MODELS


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


def approach_clearance() -> float:
    """How far the straight way of ``approach.yaml`` passes from its obstacle's surface (m; from the body)."""
    from ..scenario import load_scenario
    scenario = load_scenario(MODELS / "scenarios" / "approach.yaml")
    (ob,) = scenario.obstacles
    return abs(ob.y) - ob.radius - scenario.geometry.body_radius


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


def _runs_table(results: dict) -> list[str]:
    """Every run of the study, a row each."""
    lines = []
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
    return lines


def _figures_logs_graphs(results: dict, figures: str, graphs: dict, scenarios) -> list[str]:
    """The comparison figures, the event logs of the continuous runs and the mode graphs."""
    lines = []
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
    return lines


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
    lines += [""] + section(docs)
    lines += ["## What the metrics mean", ""] + METRICS_HELP
    lines += _runs_table(results)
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
    lines += _figures_logs_graphs(results, figures, graphs, scenarios)
    write_text(docs / "results.md", "\n".join(wrapped(lines)) + "\n")

