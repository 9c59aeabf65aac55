"""The worker pool a study shares between its phases (vnav.study.pool.StudyPool)."""

import math

import pytest

from vnav.study import runs as study
from vnav.study.reproduce import reproduce
from vnav.study.design import HEAD_ON_SHOWN, SCENARIOS, STIFF_GAINS
from vnav.study.pool import StudyPool
from hybrid.sweep import grid


def test_a_shared_pool_gives_each_phase_its_results_in_order_and_makes_a_queued_run_once():
    with StudyPool(2) as pool:
        pool.submit(math.sqrt, [(4.0,), (9.0,)])
        assert pool.submitted == 2
        assert list(pool.results(math.sqrt, [(9.0,), (16.0,), (4.0,)])) == [3.0, 4.0, 2.0]
        assert pool.submitted == 3 and not pool.futures   # 9 and 4 were queued; a phase's results are let go
        with pytest.raises(ValueError, match="math domain error"):
            list(pool.results(math.sqrt, [(-1.0,)]))
        first, second = pool.results(math.sqrt, [(-4.0,), (25.0,)], errors=True)
        assert isinstance(first, ValueError) and second == 5.0


def test_a_study_has_one_bar_over_all_its_runs_that_names_the_phase(capsys):
    """`vnav reproduce` drew six bars, one per phase, with nothing to say how far the whole study was: now one
    bar counts every run queued, whatever its phase, and says which phase of how many it is taking."""
    with StudyPool(2, progress=True, phases=["roots", "squares"]) as pool:
        pool.submit(math.sqrt, [(4.0,), (9.0,)])
        pool.submit(math.pow, [(2.0, 2.0)])
        assert pool.bar.total == 3
        assert list(study._pool_map(math.sqrt, [(4.0,), (9.0,)], jobs=None, desc="roots", progress=True,
                                    pool=pool)) == [2.0, 3.0]
        assert "phase 1 of 2, roots" in pool.bar.desc
        assert list(study._pool_map(math.pow, [(2.0, 2.0)], jobs=None, desc="squares", progress=True,
                                    pool=pool)) == [4.0]
        assert pool.bar.desc.startswith("study (phase 2 of 2, squares)") and pool.bar.n == 3
    err = capsys.readouterr().err
    assert "3/3" in err and "roots" not in err.split("study")[0]   # one bar, no bar per phase


class _Recorder(StudyPool):
    """A pool that runs nothing: it keeps what is queued and what each phase asks for (the phases get no
    results, so they return at once)."""

    def __init__(self):
        self.futures, self.submitted, self.asked, self.bar = {}, 0, [], None

    def submit(self, function, calls):
        for args in calls:
            self.futures.setdefault(self._key(function, args), None)

    def results(self, function, calls, errors=False):
        self.asked += [self._key(function, args) for args in calls]
        return iter(())


def test_reproduce_queues_exactly_the_runs_its_phases_take(tmp_path):
    """reproduce queues the whole study at once (queue_study), so that the workers never wait between phases; a
    run queued that no phase takes would be made for nothing, a run a phase takes that was not queued would wait
    for its phase.  The phases are called here as reproduce calls them (a phase added there belongs here too)."""
    pool = _Recorder()
    study.queue_study(pool, tmp_path, list(SCENARIOS))
    queued = set(pool.futures)
    study.run_all(tmp_path, scenarios=list(SCENARIOS), progress=False, samples={}, pool=pool)
    study.approach_family(samples={}, pool=pool)
    study.gain_study(pool=pool)
    study.stiff_study(scenarios=list(SCENARIOS), samples={}, pool=pool)
    study.head_on_family(samples={}, drawn=[HEAD_ON_SHOWN], pool=pool)
    study.head_on_family(params=dict(STIFF_GAINS), samples={}, drawn=[HEAD_ON_SHOWN], pool=pool)
    runs = (len(SCENARIOS) * 2 * len(study.VARIANTS) + 2 * len(study.APPROACH_CLEARANCES)
            + 2 * 2 * len(grid(study.GAIN_STUDY))
            + 2 * 2 * len(SCENARIOS) + 2 * 2 * len(study.HEAD_ON["radius"]) * len(study.HEAD_ON["y"]))
    assert len(pool.asked) == len(set(pool.asked)) == runs
    assert set(pool.asked) == queued


def test_reproduce_refuses_a_test_it_does_not_have_before_any_run(tmp_path, capsys):
    """--scenarios test9 was found missing by a worker once the study was under way (7 s in, the other worker
    busy): a usage error, and reproduce() a ValueError, before anything runs."""
    from vnav.cli import main
    with pytest.raises(SystemExit) as usage:
        main(["reproduce", "--scenarios", "test1", "test9", "--out", str(tmp_path)])
    assert usage.value.code == 2 and "invalid choice: 'test9'" in capsys.readouterr().err
    with pytest.raises(ValueError, match="the study's tests are test1, test2, test3, got nope"):
        reproduce(tmp_path, scenarios=["test1", "nope"], progress=False)
    assert not any(tmp_path.iterdir())
