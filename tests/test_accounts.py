"""Section 4.1's accounts of test 1 and 2, statement by statement (vnav.study.episodes, vnav.study.accounts)."""

from types import SimpleNamespace

import numpy as np

from vnav.study import accounts, episodes
from vnav.study.claims import Claim, claims
from vnav.study.report import claims_table
from vnav.sensors import NONE


def _scenario(*names, landmark=(5.0, 0.0)):
    return SimpleNamespace(obstacles=[SimpleNamespace(name=n) for n in names],
                           landmark=SimpleNamespace(x=landmark[0], y=landmark[1]))


def test_an_avoidance_is_a_stretch_with_one_tracked_obstacle():
    grid = np.arange(9) * 0.5
    tracked = np.array([NONE, NONE, 0, 0, 0, NONE, 1, 1, 0])
    mu_coll = np.array([0.0, 0.1, 0.3, 0.9, 0.4, 0.0, 0.2, 1.0, 0.5])
    on_xi0 = np.array([False, False, True, True, False, False, False, True, False])
    found = episodes.avoidances(_scenario("O1", "O2"), grid, tracked, mu_coll, on_xi0, 0.5)
    assert found == [
        {"obstacle": "O1", "start_s": 1.0, "end_s": 2.0, "peak_mu_coll": 0.9, "on_xi0_s": 1.0},
        {"obstacle": "O2", "start_s": 3.0, "end_s": 3.5, "peak_mu_coll": 1.0, "on_xi0_s": 0.5},
        {"obstacle": "O1", "start_s": 4.0, "end_s": 4.0, "peak_mu_coll": 0.5, "on_xi0_s": 0.0}]
    dynamical = episodes.avoidances(_scenario("O1", "O2"), grid, tracked, np.full(9, np.nan), on_xi0, 0.5)
    assert [a["peak_mu_coll"] for a in dynamical] == [None, None, None]


def test_the_initial_occlusion_avoidance_ends_when_oa_stops_acting_alone_and_when_it_has_no_weight():
    grid = np.arange(6) * 1.0
    states = np.column_stack([[0.0, 0.0, 1.0, 2.0, 3.0, 4.0], np.zeros(6)])   # the landmark at x = 5
    mus = np.array([[1, 0], [1, 0], [0.6, 0], [0.2, 0.1], [0, 0], [0, 0]], dtype=float)
    o = episodes.initial_occlusion(_scenario(), grid, states, ["navigate"] * 6, mus)
    assert o == {"mu_occ_0": 1.0, "mu_coll_0": 0.0, "alone_end_s": 2.0, "alone_nearer_m": 1.0, "end_s": 4.0,
                 "nearer_m": 3.0}
    nan = np.full((6, 2), np.nan)   # dynamical sequencing: the mode oa, left at 3 s
    o = episodes.initial_occlusion(_scenario(), grid, states, ["oa"] * 3 + ["vs"] * 3, nan)
    assert o["alone_end_s"] == o["end_s"] == 3.0 and o["nearer_m"] == 2.0
    assert episodes.initial_occlusion(_scenario(), grid, states, ["vs"] * 6, nan) is None


def test_the_tracked_obstacle_at_each_instant_is_that_of_the_segment_holding_it():
    from vnav.runner import run
    scenario, trace = run("test1", "dynamical", t_end=25.0)
    grid = np.linspace(0.0, trace.final_t, 400)
    tracked = episodes.tracked_obstacle(trace, grid)
    for t, value in zip(grid, tracked):
        assert value == int(trace.segment_at(t).discrete["coll_track"])
    assert set(tracked) == {NONE, 1}   # test 1: dynamical sequencing avoids O2 alone


def _run(avoidances, initial=None):
    return {"avoidances": avoidances, "initial_occlusion": initial}


def _avoidance(name, peak, on):
    return {"obstacle": name, "start_s": 1.0, "end_s": 2.0, "peak_mu_coll": peak, "on_xi0_s": on}


def test_each_statement_holds_exactly_when_its_numbers_say_so():
    def verdicts(results):
        return {c.key: c.verdict for c in accounts.account_claims(lambda s, st, m="continuous":
                                                                   results.get((s, st, m)), Claim, "g")}
    start = {"mu_occ_0": 1.0, "mu_coll_0": 0.0, "alone_end_s": 3.0, "alone_nearer_m": 0.5, "end_s": 3.0,
             "nearer_m": 0.5}
    good = {("test1", "convex", "hold"): _run([_avoidance("O1", 0.4, 0), _avoidance("O2", 0.7, 0)], start),
            ("test1", "convex", "continuous"): _run([], start),
            ("test1", "dynamical", "continuous"): _run([_avoidance("O1", None, 0.2), _avoidance("O2", None, 2.0)]),
            ("test2", "dynamical", "continuous"): _run([_avoidance("O1", None, 1.5)])}
    assert set(verdicts(good).values()) == {"holds"} and len(verdicts(good)) == 5
    worse = dict(good)
    worse[("test1", "convex", "hold")] = _run([_avoidance("O1", 1.0, 0)], {**start, "alone_nearer_m": 0.001,
                                                                             "end_s": 8.8})
    worse[("test2", "dynamical", "continuous")] = _run([])
    v = verdicts(worse)
    assert v == {"t1_towards_target": "does not hold", "t1_mu_occ_iterations": "does not hold",
                 "t1_convex_blends": "does not hold", "t1_dynamical_follows": "holds",
                 "t2_dynamical_follows": "does not hold"}


def test_the_readme_gives_the_accounts_one_row_and_results_one_each():
    rows = [Claim(k, f"headline {k}", "claim", "section 4.1", "g", "ours", "numbers",
                  "holds" if k == "t1_towards_target" else "does not hold") for k in accounts.KEYS]
    rows.append(Claim("other", "another claim", "claim", "Table 2", "g", "ours", "n", "holds"))
    table = claims_table(rows)
    assert len(table) == 2 + 2 and "another claim" in table[2]
    assert "1 of 5 hold (headline t1_towards_target)" in table[3] and table[3].endswith("| does not hold |")


def test_the_study_checks_the_accounts_of_its_runs():
    keys = {c.key for c in claims({}, [])}
    assert not keys & set(accounts.KEYS)   # no run, no row
    assert accounts.TOWARDS_M > 0 and accounts.ABOUT_30[0] < 30 < accounts.ABOUT_30[1]


def test_while_q_oa_acts_alone_the_base_gains_ground_in_proportion_to_beta_oa_and_whatever_lambda_oa():
    """docs/theory.md, "One gain set": J_occ (I - J_occ^+ J_occ) = 0, so e_occ decays at exactly λ_oa while
    q̇_oa acts alone (the phase lasts a fixed multiple of 1/λ_oa) and the base's progress comes from the β_oa
    term alone: it scales with β_oa and not with λ_oa."""
    import warnings
    from vnav.runner import MODELS, run
    from vnav.study.metrics import GRID_DT, run_metrics
    warnings.simplefilter("ignore")
    got = {}
    for lam in (0.6, 1.2):
        for beta in (1.0, 3.0):
            scene, trace = run(MODELS / "scenarios" / "test1.yaml", "convex", t_end=4.0,
                               params={"lambda_oa": lam, "beta_oa": beta})
            got[(lam, beta)] = run_metrics(scene, trace, "convex")["initial_occlusion"]
    for beta in (1.0, 3.0):
        slow, fast = got[(0.6, beta)], got[(1.2, beta)]
        assert abs(0.6 * slow["alone_end_s"] - 1.2 * fast["alone_end_s"]) <= 1.2 * 2 * GRID_DT
        assert abs(slow["alone_nearer_m"] / fast["alone_nearer_m"] - 1) < 0.01
    for lam in (0.6, 1.2):
        assert abs(got[(lam, 3.0)]["alone_nearer_m"] / got[(lam, 1.0)]["alone_nearer_m"] - 3) < 0.1
