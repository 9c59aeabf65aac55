"""The paper's accounts of its test 1 and test 2 (section 4.1), statement by statement, as claims.

Section 4.1 tells each test as a course of events (Figs 4-6).  Each statement below is checked on the
episodes of our runs (:mod:`vnav.study.episodes`): the paper's 100 ms hold where it counts iterations or
describes the convex-combination run of Fig. 4, the continuous runs otherwise, both given in the numbers.
The thresholds that turn the paper's words into a verdict are the constants below, stated in each claim.
"""

from __future__ import annotations

from .claims import holds   # claims imports this module only inside claims()

#: "goes towards the target": the base ends the initial occlusion avoidance at least this much nearer (m)
TOWARDS_M = 0.1
#: "after about 30 iterations": the iterations of the 100 ms hold counted as about 30
ABOUT_30 = (20, 40)
#: "follows ξ0": on ξ0 (|δ| ≤ 2 cm, |α| ≤ 0.1 rad: vnav.study.metrics.on_envelope) for at least this long (s)
FOLLOWS_S = 1.0
#: the hold period of section 4 (s), whose steps are the paper's iterations
ITERATION_S = 0.1
#: the keys of these claims (the README gives them one row; results.md one each)
KEYS = ("t1_towards_target", "t1_mu_occ_iterations", "t1_convex_blends", "t1_dynamical_follows",
        "t2_dynamical_follows")


def summary_row(rows) -> str | None:
    """The README's one row for the account claims among ``rows`` (None when there are none)."""
    told = [c for c in rows if c.key in KEYS]
    if not told:
        return None
    held = [c for c in told if c.verdict == "holds"]
    return (f"| tests 1 and 2 as section 4.1 tells them, statement by statement | section 4.1 | "
            f"{len(held)} of {len(told)} hold" + (f" ({'; '.join(c.headline for c in held)})" if held else "")
            + f" | {'holds' if len(held) == len(told) else 'does not hold'} |")


def _avoided(run) -> str:
    """The avoidances of a run in words: each obstacle, its peak μ_coll (convex) and its time on ξ0."""
    parts = []
    for a in run["avoidances"]:
        mu = "" if a["peak_mu_coll"] is None else f"peak μ_coll {a['peak_mu_coll']:.2f}, "
        parts.append(f"{a['obstacle']} {a['start_s']:.1f}-{a['end_s']:.1f} s ({mu}on ξ0 {a['on_xi0_s']:.1f} s)")
    return ", ".join(parts) or "no avoidance"


def _initial(run) -> str:
    o = run["initial_occlusion"]
    if o is None:
        return "no occlusion avoidance at the start"
    def when(t):
        return "the end" if t is None else f"{t:.2f} s"
    return (f"μ_occ {o['mu_occ_0']:.2f}, μ_coll {o['mu_coll_0']:.2f} at the start; q̇_oa alone until "
            f"{when(o['alone_end_s'])} (the base {o['alone_nearer_m']:.3f} m nearer), μ_occ back to 0 at "
            f"{when(o['end_s'])} ({o['nearer_m']:.3f} m nearer)")


def account_claims(get, Claim, gains: str) -> list:
    """The claims of the accounts of test 1 and test 2 that our runs can check (``get``:
    :func:`vnav.study.claims.lookup`; ``Claim`` its class; ``gains``: the gain set the runs used)."""
    rows = []
    held, continuous = get("test1", "convex", "hold"), get("test1", "convex")
    if held and continuous:
        o = held["initial_occlusion"]
        initial = f"100 ms: {_initial(held)}; continuous: {_initial(continuous)}"   # both claims' numbers
        towards = bool(o and o["mu_occ_0"] >= 1 and o["mu_coll_0"] <= 0 and o["alone_nearer_m"] >= TOWARDS_M)
        rows.append(Claim(
            "t1_towards_target", "test 1, convex: q̇_oa alone at first, towards the target",
            f"test 1, convex: q̇_oa acts alone at first (μ_occ = 1, μ_coll = 0) and takes the robot towards the "
            f"target (at least {TOWARDS_M:g} m nearer)", "section 4.1",
            gains, "no occlusion avoidance at the start" if o is None else
            f"{o['alone_nearer_m']:.3f} m nearer in {o['alone_end_s'] or 0:.1f} s of q̇_oa alone",
            initial, holds(towards)))
        end = o["end_s"] if o else None
        iterations = None if end is None else round(end / ITERATION_S)
        rows.append(Claim(
            "t1_mu_occ_iterations", "test 1, convex: μ_occ vanishes after ~30 iterations",
            f"test 1, convex at the 100 ms hold: μ_occ vanishes after about 30 iterations (counted as "
            f"{ABOUT_30[0]}-{ABOUT_30[1]})", "section 4.1", gains,
            "never" if iterations is None else f"{iterations} iterations",
            initial,
            holds(iterations is not None and ABOUT_30[0] <= iterations <= ABOUT_30[1])))
        blends = [a["peak_mu_coll"] for a in held["avoidances"]]
        rows.append(Claim(
            "t1_convex_blends", "test 1, convex: both avoidances on blends, μ_coll < 1",
            "test 1, convex: μ_coll rises at each of the two obstacles and falls back to 0 without reaching 1",
            "section 4.1", gains, f"{len(blends)} avoidance(s), peak μ_coll {', '.join(f'{p:.2f}' for p in blends)}",
            f"100 ms: {_avoided(held)}; continuous: {_avoided(continuous)}",
            holds(len(blends) >= 2 and all(p < 1 for p in blends))))
    for scenario, key, which, words in (
            ("test1", "t1_dynamical_follows", 1, "test 1, dynamical: the robot follows ξ0 when it avoids the "
                                                 "second obstacle"),
            ("test2", "t2_dynamical_follows", 0, "test 2, dynamical: the robot follows the security envelope")):
        run = get(scenario, "dynamical")
        if not run:
            continue
        met = run["avoidances"]
        follows = len(met) > which and met[which]["on_xi0_s"] >= FOLLOWS_S
        rows.append(Claim(
            key, words.split(": ")[0] + ": follows ξ0" + (" at the 2nd obstacle" if which else ""),
            f"{words} (on ξ0 for at least {FOLLOWS_S:g} s)", "section 4.1", gains,
            f"{len(met)} avoidance(s)" + (f", on ξ0 {met[which]['on_xi0_s']:.1f} s" if len(met) > which else ""),
            f"continuous: {_avoided(run)}", holds(follows)))
    return rows

