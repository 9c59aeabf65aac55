"""Each statement of section 4 and Table 2 of the paper, checked against the study's runs, as data.

A :class:`Claim` holds what the paper says (in our words, with where it says it), the gain set it was measured
with, our measurement in one line, every number behind it and the verdict, all computed here from the rows of
:mod:`vnav.study.runs`; :mod:`vnav.study.report` renders them into ``docs/results.md`` and the README's table of claims,
and ``vnav reproduce`` writes them to ``claims.json``.  No number is typed into prose.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from .design import ALONG_XI0, APPROACH_CLEARANCES, ON_XI0, STIFF_GAINS, STRATEGIES, VARIANTS, setting


def stiff_pairs(stiff):
    """{scenario: (convex row, dynamical row)} of the continuous runs of :func:`stiff_study`."""
    by = {(r["scenario"], r["strategy"]): r for r in stiff if not r["hold_s"]}
    return {s: (by[(s, "convex")], by[(s, "dynamical")]) for s in dict.fromkeys(r["scenario"] for r in stiff)
            if (s, "convex") in by and (s, "dynamical") in by}


def stiff_findings(stiff) -> dict:
    """What the stiff study says about the claims: every run's success, the ξ0 tracking of each test where
    both strategies avoid, and the test-2 reversals."""
    pairs = stiff_pairs(stiff)
    c2, d2 = pairs.get("test2", (None, None))
    return {"failed": [f"{r['scenario']}/{r['strategy']}/{'hold' if r['hold_s'] else 'continuous'}: "
                       f"{r['status']}" for r in stiff if not r["success"]],
            **xi0_comparison(pairs), "test2": (c2["manoeuvres"], d2["manoeuvres"]) if c2 and d2 else None}


def xi0_comparison(pairs) -> dict:
    """For ``{key: (convex row, dynamical row)}``: the pairs where both avoid, whether dynamical sequencing is
    back on ξ0 sooner after its deepest point (convex never back counts as later) and on ξ0 longer in each,
    and whether both hold in every one."""
    avoided = {s: (c, d) for s, (c, d) in pairs.items() if c["peak_delta_ca_m"] is not None
               and d["peak_delta_ca_m"] is not None}
    back_sooner = {s: d["back_on_xi0_s"] is not None and (c["back_on_xi0_s"] is None
                                                          or d["back_on_xi0_s"] < c["back_on_xi0_s"])
                   for s, (c, d) in avoided.items()}
    follows = {s: d["time_on_xi0_s"] > c["time_on_xi0_s"] for s, (c, d) in avoided.items()}
    return {"avoided": avoided, "back_sooner": back_sooner, "follows": follows,
            "xi0_holds": bool(avoided) and all(back_sooner.values()) and all(follows.values())}


#: the stiff gain set as the text writes it (lambda_ca=2, k_coll=0.2, beta_ca=0.06)
STIFF_SETTING = setting(STIFF_GAINS)


def per_strategy(rows, test) -> dict:
    """{strategy: how many of its rows pass ``test``}."""
    return {st: sum(bool(test(r)) for r in rows if r["strategy"] == st) for st in STRATEGIES}


def gain_pairs(gains):
    """(scenario, λ_ca, k, convex row, dynamical row) for each gain setting."""
    key = lambda r: (r["scenario"], r["lambda_ca"], r["k_coll"])
    by = {(key(r), r["strategy"]): r for r in gains}
    return [(*k, by[(k, "convex")], by[(k, "dynamical")]) for k in dict.fromkeys(key(r) for r in gains)
            if (k, "convex") in by and (k, "dynamical") in by]


def sooner_settings(gains):
    """The gain settings (scenario, λ_ca, k, convex row, dynamical row) where dynamical sequencing is back on
    ξ0 sooner after its deepest point than convex combination."""
    return [(s, lam, k, c, d) for s, lam, k, c, d in gain_pairs(gains) if d["back_on_xi0_s"] is not None
            and (c["back_on_xi0_s"] is None or d["back_on_xi0_s"] < c["back_on_xi0_s"])]


def fmt(value, digits=3):
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.{digits}g}" if abs(value) < 1e-2 and value != 0 else f"{value:.{digits}f}"
    return str(value)


def fixed(value: float, digits: int = 3) -> str:
    """``value`` to ``digits`` decimals, a value that rounds to zero written 0 (not -0.000)."""
    text = f"{value:.{digits}f}"
    return text[1:] if text.startswith("-") and float(text) == 0 else text


def lookup(results: dict):
    """``get(test, strategy, variant="continuous")``: a run's metrics, or None when it did not run."""
    def get(s, st, mode="continuous"):
        return results.get(f"{s}_{st}_{mode}")
    return get


def strategy_pairs(get, scenarios) -> list:
    """(scenario, convex metrics, dynamical metrics) of the continuous runs, where both ran."""
    runs = [(s, get(s, "convex"), get(s, "dynamical")) for s in scenarios]
    return [(s, c, d) for s, c, d in runs if c and d]


def approach_summary(approach) -> dict:
    """Per strategy over the approach family: runs that avoided, that got back on ξ0, time on ξ0, peak |δ|."""
    out = {}
    for st in STRATEGIES:
        mine = [r for r in approach if r["strategy"] == st and r["avoided"]]
        out[st] = {"avoided": len(mine), "back": sum(r["back_on_xi0_s"] is not None for r in mine),
                   "on_s": sum(r["time_on_xi0_s"] for r in mine)}
    both = [(c, d) for c in approach for d in approach if c["strategy"] == "convex" and d["strategy"] == "dynamical"
            and c["clearance_m"] == d["clearance_m"] and c["avoided"] and d["avoided"]]
    out["pairs"] = len(both)
    out["dynamical_deeper"] = sum(d["peak_delta_ca_m"] > c["peak_delta_ca_m"] for c, d in both)
    return out


def _approach_claim(summary) -> str:
    c, d = summary["convex"], summary["dynamical"]
    return (f"; approach family ({len(APPROACH_CLEARANCES)} offsets): back on ξ0 (abs(δ) ≤ {ON_XI0}) before the "
            f"avoidance ends convex {c['back']}/{c['avoided']}, dynamical {d['back']}/{d['avoided']}; time on ξ0 "
            f"(abs(δ) ≤ {ON_XI0}, abs(α) ≤ {ALONG_XI0}) convex {c['on_s']:.1f} s, dynamical {d['on_s']:.1f} s; dynamical "
            f"deeper in {summary['dynamical_deeper']}/{summary['pairs']} offsets both avoid")


def _approach_favours_dynamical(summary) -> bool:
    c, d = summary["convex"], summary["dynamical"]
    return d["on_s"] > c["on_s"] and summary["dynamical_deeper"] < summary["pairs"]


MODELS_GAINS = "the models' gains"


@dataclass(frozen=True)
class Claim:
    """One statement of the paper checked against runs.

    Attributes
    ----------
    key : str
        A stable name (``claims.json``, tests).
    headline : str
        The claim in a few words (the README's table).
    claim : str
        What the paper says, in our words.
    source : str
        Where it says it (section, remark or table).
    gains : str
        The gains it was measured with (:data:`MODELS_GAINS` or a setting such as ``lambda_ca=2, ...``).
    ours : str
        Our measurement in one short line (the README's table).
    numbers : str
        Every number behind the verdict (``docs/results.md``).
    verdict : str
        ``holds``, ``does not hold``, or ``holds`` with a qualification.
    """

    key: str
    headline: str
    claim: str
    source: str
    gains: str
    ours: str
    numbers: str
    verdict: str

    def as_dict(self) -> dict:
        return asdict(self)


def holds(condition: bool) -> str:
    return "holds" if condition else "does not hold"


def claims(results: dict, scenarios, approach=None, gains=None, stiff=None,
           head_on=None, head_on_stiff=None) -> list[Claim]:
    """Each claim of section 4 / Table 2 with our numbers and a verdict (``approach``, ``gains``, ``stiff``,
    ``head_on``, ``head_on_stiff``: the rows of :func:`approach_family`, :func:`gain_study`,
    :func:`stiff_study` and :func:`head_on_family` with our gains and with :data:`STIFF_GAINS`, when they
    ran)."""
    get = lookup(results)
    pairs = strategy_pairs(get, scenarios)
    c2, d2 = get("test2", "convex"), get("test2", "dynamical")
    rows = _success_claims(get, scenarios) + _sonar_claims(get, scenarios) + _continuity_claims(get, scenarios)
    rows.append(_xi0_claim(pairs, approach_summary(approach) if approach else None))
    if gains:
        rows.append(_gain_claim(gains))
    if stiff:
        rows.append(_stiff_claim(stiff))
    rows += _test2_claims(c2, d2)
    from .accounts import account_claims
    rows += account_claims(get, Claim, MODELS_GAINS)
    if head_on:
        rows.append(head_on_claim(head_on, c2, d2))
    if head_on_stiff:
        rows.append(head_on_stiff_claim(head_on_stiff))
    return rows + _parameter_claims() + _acceleration_claims(pairs)


def _success_claims(get, scenarios) -> list[Claim]:
    """Every test arrives, for each strategy, continuous and at the hold."""
    rows = []
    for st in STRATEGIES:
        ok = [(s, m, get(s, st, m)) for s in scenarios for m in ("continuous", "hold")]
        good = [f"{s}/{m}" for s, m, r in ok if r and r["success"]]
        bad = [f"{s}/{m}: {r['status']}" for s, m, r in ok if r and not r["success"]]
        rows.append(Claim(f"{st}_succeeds", f"{st}: every test succeeds", f"{st}: the mission succeeds on every test, no collision, no occlusion",
                          "section 4", MODELS_GAINS, f"{len(good)} of {len(good) + len(bad)} runs arrive",
                          f"succeeded: {', '.join(good) or 'none'}; failed: {', '.join(bad) or 'none'}",
                          holds(not bad)))
    return rows


def _sonar_claims(get, scenarios) -> list[Claim]:
    """The 16-sonar ring suffices (section 2.5.1), where the sonar runs ran."""
    rows = []
    sonar = [(s, st, get(s, st, "sonar")) for s in scenarios for st in STRATEGIES if get(s, st, "sonar")]
    if sonar:
        bad = [f"{s}/{st}: {r['status']}" for s, st, r in sonar if not r["success"]]
        rows.append(Claim(
            "sonar", "the 16-sonar ring suffices", "the rough d_coll and α of the 16-sonar ring suffice for the avoidance (noise "
            f"{fmt(VARIANTS['sonar']['sonar_noise'])} m)", "section 2.5.1", MODELS_GAINS,
            f"{len(sonar) - len(bad)} of {len(sonar)} runs arrive, clearance ≥ "
            f"{min(r['min_clearance_m'] for *_, r in sonar):.3f} m",
            "one draw of the noise, the scenarios' seed (docs/theory.md, \"Over ten draws of the noise\", runs "
            "ten): " + "; ".join(f"{s}/{st}: {r['status']}, min clearance {r['min_clearance_m']:.3f} m"
                                 for s, st, r in sonar),
            holds(not bad)))
    return rows


def _continuity_claims(get, scenarios) -> list[Claim]:
    """q̇ continuous at every switch (Table 2), for each strategy."""
    rows = []
    for st in STRATEGIES:
        jumps = [(s, get(s, st)["max_control_jump"]) for s in scenarios if get(s, st)]
        worst = max((j for _, j in jumps), default=0.0)
        rows.append(Claim(f"{st}_continuous", f"{st}: q̇ continuous at every switch", f"{st}: the control is continuous through every switch (continuous "
                          "runs)", "Table 2", MODELS_GAINS, f"largest jump of q̇ {fmt(worst)}",
                          ", ".join(f"{s}: {fmt(j)}" for s, j in jumps),
                          "holds" if worst < 1e-6 else ("holds up to O(1e-2)" if worst < 2e-2 else "does not hold")))
    return rows


def _test2_claims(c2, d2) -> list[Claim]:
    """Test 2's manoeuvre (section 4.2), where both of its continuous runs ran."""
    rows = []
    if c2 and d2:
        rows.append(Claim(
            "test2_manoeuvre", "test 2: convex manoeuvres, dynamical does not", "test 2: convex combination manoeuvres (reversals of v), dynamical sequencing does "
            "not", "section 4.2", MODELS_GAINS, f"reversals of v: convex {c2['manoeuvres']}, dynamical "
            f"{d2['manoeuvres']}",
            f"reversals: convex {c2['manoeuvres']}, dynamical {d2['manoeuvres']}; lowest v convex "
            f"{fixed(c2['min_linear_velocity'])}, dynamical {fixed(d2['min_linear_velocity'])} m/s; arrival convex "
            f"{c2['t_final_s']:.1f} s, dynamical {d2['t_final_s']:.1f} s; pan turned up to convex "
            f"{c2['max_abs_pan_deg']:.0f}°, dynamical {d2['max_abs_pan_deg']:.0f}°",
            holds(c2["manoeuvres"] > 0 and d2["manoeuvres"] == 0)))
    return rows


def _parameter_claims() -> list[Claim]:
    """Dynamical sequencing needs fewer parameters (section 4.2), by construction."""
    rows = []
    rows.append(Claim("fewer_parameters", "dynamical needs fewer parameters", "dynamical sequencing needs fewer parameters", "section 4.2", "–",
                      "convex 14, dynamical 9", "convex 14 (3 gains, 3 flags, 2 switching functions, 6 distances); "
                      "dynamical 9 (2 gains, 4 flags, 3 distances)", "holds (by construction)"))
    return rows


def _acceleration_claims(pairs) -> list[Claim]:
    """q̈ may jump at the switches of dynamical sequencing (Table 2)."""
    rows = []
    worst = max((d["max_acceleration_jump"] or 0.0 for _, _, d in pairs), default=0.0)
    rows.append(Claim(
        "acceleration_jumps", "dynamical: q̈ may jump at switches", "sudden variations of the acceleration may occur with dynamical sequencing "
        "(continuity at first order only)", "Table 2", MODELS_GAINS, f"largest jump of q̈, dynamical {fmt(worst)}",
        "; ".join(f"{s}: largest jump of q̈ at a switch convex {fmt(c['max_acceleration_jump'])}, dynamical "
                  f"{fmt(d['max_acceleration_jump'])}; peak dv/dt convex {fmt(c['peak_linear_acceleration'])}, "
                  f"dynamical {fmt(d['peak_linear_acceleration'])} m/s², peak dω/dt convex "
                  f"{fmt(c['peak_angular_acceleration'])}, dynamical {fmt(d['peak_angular_acceleration'])} rad/s²"
                  for s, c, d in pairs),
        "holds (it occurs where controllers switch)" if worst > 0.1 else "does not hold"))
    return rows


def _xi0_claim(pairs, summary) -> Claim:
    """Dynamical sequencing follows ξ0 more closely: the paper's tests, and the approach family when it ran."""
    only = [(s, c["rms_delta_ca_only_m"], d["rms_delta_ca_only_m"]) for s, c, d in pairs
            if c["rms_delta_ca_only_m"] is not None and d["rms_delta_ca_only_m"] is not None]
    closer = sum(d < c for _, c, d in only)
    numbers = "; ".join(
        f"{s}: RMS while q̇_ca acts alone convex {fmt(c['rms_delta_ca_only_m'])}, dynamical "
        f"{fmt(d['rms_delta_ca_only_m'])}; RMS while q̇_ca has any weight convex {fmt(c['rms_delta_ca_m'])}, "
        f"dynamical {fmt(d['rms_delta_ca_m'])}; peak abs(δ) convex {fmt(c['peak_delta_ca_m'])}, dynamical "
        f"{fmt(d['peak_delta_ca_m'])}; from that peak back to half convex {fmt(c['delta_half_return_s'])} s, "
        f"dynamical {fmt(d['delta_half_return_s'])} s" for s, c, d in pairs) + (_approach_claim(summary) if summary else "")
    return Claim("xi0_closer", "dynamical follows ξ0 more closely", "dynamical sequencing follows ξ0 more closely (δ = signed distance to ξ0, m)",
                 "section 4.1", MODELS_GAINS, f"RMS δ smaller with dynamical in {closer} of {len(only)} tests",
                 numbers, holds(only and closer == len(only) and (not summary or _approach_favours_dynamical(summary))))


def _gain_claim(gains) -> Claim:
    """Dynamical sequencing back towards ξ0 more rapidly, against the path-following gains of q̇_ca."""
    pairs_g, sooner = gain_pairs(gains), sooner_settings(gains)
    deeper = sum(d["peak_delta_ca_m"] > c["peak_delta_ca_m"] for *_, c, d in pairs_g
                 if c["peak_delta_ca_m"] is not None and d["peak_delta_ca_m"] is not None)
    return Claim("xi0_sooner", "dynamical back to ξ0 sooner (test 1)", "dynamical sequencing brings the robot back towards ξ0 more rapidly (test 1), "
                 "against the gains of q̇_ca", "section 4.1", "λ_ca, k_coll of the gain study",
                 f"back on ξ0 sooner in {len(sooner)} of {len(pairs_g)} gain settings",
                 f"back on ξ0 (abs(δ) ≤ {ON_XI0}) sooner after the deepest point with dynamical sequencing in "
                 f"{len(sooner)} of {len(pairs_g)} (scenario, λ_ca, k) settings ("
                 + (", ".join(f"{s} λ_ca={lam:g} k={k:g}" for s, lam, k, _, _ in sooner) or "none")
                 + f"); dynamical deeper in {deeper} of {len(pairs_g)}",
                 "holds with stiffer path following only" if sooner else "does not hold")


def _stiff_claim(stiff) -> Claim:
    """The ξ0 claims with stiffer collision avoidance, every test, both strategies."""
    f = stiff_findings(stiff)
    numbers = "; ".join(
        f"{s}: back on ξ0 after the deepest point convex {fmt(c['back_on_xi0_s'])} s, dynamical "
        f"{fmt(d['back_on_xi0_s'])} s; on ξ0 convex {c['time_on_xi0_s']:.2f} s, dynamical "
        f"{d['time_on_xi0_s']:.2f} s; peak abs(δ) convex {fmt(c['peak_delta_ca_m'])}, dynamical "
        f"{fmt(d['peak_delta_ca_m'])}" for s, (c, d) in f["avoided"].items())
    numbers += (f"; runs that fail (of {len(stiff)}): {', '.join(f['failed']) or 'none'}"
                + (f"; test-2 reversals convex {f['test2'][0]}, dynamical {f['test2'][1]}" if f["test2"] else ""))
    if f["xi0_holds"] and not f["failed"]:
        verdict = "holds" + ("; but test 2's manoeuvre is gone" if f["test2"] and f["test2"][0] == 0 else "")
    else:
        verdict = "does not hold"
    avoided = len(f["avoided"])
    return Claim("xi0_stiff", "dynamical back to ξ0 sooner and on it longer", "every test, both strategies: dynamical sequencing is brought back to ξ0 more "
                 "rapidly and follows it (on ξ0 longer)",
                 "section 4.1", STIFF_SETTING, f"back sooner in {sum(f['back_sooner'].values())} and on ξ0 longer "
                 f"in {sum(f['follows'].values())} of {avoided} tests; {len(f['failed'])} runs fail", numbers, verdict)


def head_on_claim(head_on, c2=None, d2=None) -> Claim:
    """Section 4.2 (i) and Remark 4 against the head-on family (and test 2, when given): convex combination,
    where opposite controllers act together, is held near an obstacle; dynamical sequencing much less."""
    n = per_strategy(head_on, lambda r: True)["convex"]
    arrived = per_strategy(head_on, lambda r: r["status"] == "arrived")
    turned = per_strategy(head_on, lambda r: r["heading_range_deg"] > 360)
    reversed_ = per_strategy(head_on, lambda r: r["manoeuvres"] > 0)
    path = {st: span([r["path_length_m"] for r in head_on if r["strategy"] == st], "m") for st in STRATEGIES}
    numbers = (f"head-on family ({n} obstacles across the way): arrived convex {arrived['convex']}/{n}, dynamical "
               f"{arrived['dynamical']}/{n}; base turned through more than 360° convex {turned['convex']}/{n}, "
               f"dynamical {turned['dynamical']}/{n}; v reversed convex {reversed_['convex']}/{n}, dynamical "
               f"{reversed_['dynamical']}/{n}; path convex {path['convex']}, dynamical {path['dynamical']}")
    if c2 and d2:
        numbers += f"; test 2: reversals convex {c2['manoeuvres']}, dynamical {d2['manoeuvres']}"
    held = arrived["dynamical"] == n and (arrived["convex"] < arrived["dynamical"]
                                         or turned["convex"] > turned["dynamical"])
    return Claim("local_minima", "convex prone to local minima, dynamical less", "convex combination is prone to local minima where opposite controllers act "
                 "together; dynamical sequencing much less", "section 4.2 (i), Remark 4", MODELS_GAINS,
                 f"head-on: arrived {arrived['convex']}/{n} and {arrived['dynamical']}/{n}, turned past 360° "
                 f"{turned['convex']}/{n} and {turned['dynamical']}/{n} (convex, dynamical)",
                 numbers, "holds" if held else "does not hold")


def head_on_pairs(head_on) -> dict:
    """{(radius, y): (convex row, dynamical row)} of a head-on family, in run order."""
    by = {(r["radius_m"], r["y_m"], r["strategy"]): r for r in head_on}
    return {g: (by[(*g, "convex")], by[(*g, "dynamical")]) for g in dict.fromkeys(
        (r["radius_m"], r["y_m"]) for r in head_on) if (*g, "convex") in by and (*g, "dynamical") in by}


def span(values, unit: str, digits: int = 1) -> str:
    """``min-max unit`` of the numbers among ``values`` (``–`` when there are none)."""
    got = [v for v in values if v is not None]
    return f"{min(got):.{digits}f}-{max(got):.{digits}f} {unit}" if got else "–"


def head_on_stiff_claim(head_on_stiff) -> Claim:
    """The ξ0 claims and section 4.2 (i) against the head-on family run with :data:`STIFF_GAINS`: the setting
    of the paper's test 2 (a collision risk straight ahead), where it says dynamical sequencing follows ξ0."""
    pairs = head_on_pairs(head_on_stiff)
    f = xi0_comparison(pairs)
    n = len(pairs)
    arrived = per_strategy(head_on_stiff, lambda r: r["status"] == "arrived")
    reversed_ = per_strategy(head_on_stiff, lambda r: r["manoeuvres"] > 0)
    rows = {st: [pair[i] for pair in f["avoided"].values()] for i, st in enumerate(STRATEGIES)}
    back = {st: [r["back_on_xi0_s"] for r in rows[st]] for st in STRATEGIES}
    numbers = (f"head-on family ({n} obstacles across the way): arrived convex {arrived['convex']}/{n}, dynamical "
               f"{arrived['dynamical']}/{n}; of the {len(f['avoided'])} where both avoid, dynamical back on ξ0 "
               f"sooner after the deepest point in {sum(f['back_sooner'].values())} and on ξ0 longer in "
               f"{sum(f['follows'].values())}; back on ξ0 convex {span(back['convex'], 's')} "
               f"(never: {sum(b is None for b in back['convex'])}), dynamical {span(back['dynamical'], 's')} "
               f"(never: {sum(b is None for b in back['dynamical'])}); on ξ0 convex "
               f"{span([r['time_on_xi0_s'] for r in rows['convex']], 's')}, dynamical "
               f"{span([r['time_on_xi0_s'] for r in rows['dynamical']], 's')}; peak abs(δ) convex "
               f"{span([r['peak_delta_ca_m'] for r in rows['convex']], 'm', 3)}, dynamical "
               f"{span([r['peak_delta_ca_m'] for r in rows['dynamical']], 'm', 3)}; v reversed convex "
               f"{reversed_['convex']}/{n}, dynamical {reversed_['dynamical']}/{n}")
    held = f["xi0_holds"] and arrived["dynamical"] == n and arrived["convex"] <= arrived["dynamical"]
    verdict = ("holds" + ("; but convex combination does not reverse v" if held and reversed_["convex"] == 0 else "")
               if held else "does not hold")
    return Claim("head_on_stiff", "past an obstacle ahead: dynamical on ξ0, convex may stall", "past a low obstacle straight ahead (test 2's first risk): dynamical sequencing returns to "
                 "ξ0 sooner, follows it and gets past, where convex combination may not",
                 "section 4.2", STIFF_SETTING, f"dynamical back sooner in {sum(f['back_sooner'].values())} of "
                 f"{len(f['avoided'])}; arrived convex {arrived['convex']}/{n}, dynamical {arrived['dynamical']}/{n}",
                 numbers, verdict)
