"""Worker processes shared by the phases of a study, each finished run kept for ``--resume``."""

from __future__ import annotations

import os
import pickle
from concurrent.futures import ProcessPoolExecutor
from contextlib import nullcontext
from pathlib import Path

from hybrid.outputs import atomic_path
from hybrid.sweep import default_jobs

from ..compiled import worker_setup

class StudyPool:
    """Worker processes shared by the phases of a study (:func:`vnav.study.reproduce.reproduce`).

    With a pool per phase the workers waited at the end of each phase for its slowest run, and stood idle
    while the parent drew the figures between phases.  Here :meth:`submit` queues runs of any phase ahead
    (``reproduce`` queues every run of the study at once), and a phase takes its results in order from
    :meth:`results`, which queues what is not queued yet: a phase gets the same results either way.
    """

    def __init__(self, jobs: int | None = None, store: Path | None = None, resume: bool = False,
                 progress: bool = False, phases=()):
        #: where each finished run's result is kept (``store/<key digest>.pickle``), so that an interrupted
        #: study resumes from them (``resume``); None keeps nothing
        self.store, self.resume = store, resume
        if store is not None:
            if not resume and store.exists():   # an earlier study's runs must not stand for this one's
                import shutil
                shutil.rmtree(store)
            store.mkdir(parents=True, exist_ok=True)
        self.executor = ProcessPoolExecutor(max_workers=jobs or default_jobs(), initializer=worker_setup,
                                            initargs=(os.getpid(),))
        self.futures: dict = {}
        #: runs handed to the workers so far (a run asked for twice is made once), and runs read back instead
        self.submitted = self.reused = 0
        #: one bar over every run queued, whatever its phase (``phases``: their names in order, for "phase 2
        #: of 6" in the bar); None without ``progress``
        self.phases = list(phases)
        self.bar = None
        if progress:
            from tqdm import tqdm
            self.bar = tqdm(total=0, desc="study", unit="run")

    def phase(self, name: str) -> None:
        """Say in the bar which phase the study is taking results for."""
        if self.bar is not None:
            where = f"phase {self.phases.index(name) + 1} of {len(self.phases)}, " if name in self.phases else ""
            self.bar.set_description(f"study ({where}{name})")

    def __enter__(self) -> "StudyPool":
        return self

    def __exit__(self, kind, *exc) -> None:
        if self.bar is not None:
            self.bar.close()
        if kind is None:
            self.executor.shutdown(wait=True, cancel_futures=True)
            return
        # Ctrl-C or an error: stop the runs under way now (waiting for them took 74 s, and they went on writing
        # files after the interrupt); before Python 3.14 the executor has no public way to
        workers = list((getattr(self.executor, "_processes", None) or {}).values())
        self.executor.shutdown(wait=False, cancel_futures=True)
        for process in workers:
            process.terminate()
        for process in workers:
            process.join(timeout=2)

    @staticmethod
    def _key(function, args) -> tuple:
        return function.__module__, function.__qualname__, pickle.dumps(args)

    def _kept(self, key) -> Path | None:
        if self.store is None:
            return None
        import hashlib
        return self.store / f"{hashlib.sha256(repr(key).encode()).hexdigest()[:40]}.pickle"

    def submit(self, function, calls) -> None:
        """Queue ``function(*args)`` for each ``args`` of ``calls`` (with ``resume``, a run kept in the store
        is read back instead)."""
        from concurrent.futures import Future
        for args in calls:
            key = self._key(function, args)
            if key in self.futures:
                continue
            kept = self._kept(key)
            if self.bar is not None:
                self.bar.total += 1
                self.bar.refresh()
            if self.resume and kept is not None and kept.exists():
                future = Future()
                with open(kept, "rb") as handle:   # written by this class, in the user's own --out folder
                    future.set_result(pickle.load(handle))
                self.futures[key] = future
                self.reused += 1
                if self.bar is not None:
                    self.bar.update(1)
                continue
            self.futures[key] = future = self.executor.submit(function, *args)
            self.submitted += 1
            if self.bar is not None:
                future.add_done_callback(lambda done: self.bar.update(1))
            if kept is not None:
                future.add_done_callback(lambda done, path=kept: _keep_result(done, path))

    def results(self, function, calls, errors: bool = False):
        """``function(*args)`` for each ``args`` of ``calls``, in order; with ``errors`` an exception a run
        raised is yielded in its place instead of raised."""
        calls = list(calls)
        self.submit(function, calls)
        keys = [self._key(function, args) for args in calls]
        for key in keys:
            future = self.futures[key]
            if errors and future.exception() is not None:
                yield future.exception()
            else:
                yield future.result()
        for key in keys:
            self.futures.pop(key, None)


def _keep_result(future, path: Path) -> None:
    """Write a finished run's result to ``path`` (atomically: a study killed meanwhile leaves no half file)."""
    if future.cancelled() or future.exception() is not None:
        return
    with atomic_path(path) as temporary, open(temporary, "wb") as handle:
        pickle.dump(future.result(), handle)


def finished_runs(out: Path) -> int:
    """How many runs of a study in ``out`` are kept for ``--resume``."""
    return len(list((out / RUNS_STORE).glob("*.pickle"))) if (out / RUNS_STORE).is_dir() else 0


#: the folder of ``--out`` where the study keeps each finished run for ``--resume``
RUNS_STORE = "runs"


def _pool_map(function, calls, *, jobs: int | None, desc: str, progress: bool, pool: StudyPool | None = None,
              errors: bool = False):
    """``function(*args)`` for each ``args`` of ``calls`` in ``pool`` (in ``jobs`` worker processes of its own
    when None), results in order, with a progress bar."""
    from tqdm import tqdm
    if pool is not None and pool.bar is not None:   # the study's one bar says which phase this is
        pool.phase(desc)
    with (nullcontext(pool) if pool is not None else StudyPool(jobs)) as workers, \
            tqdm(total=len(calls), desc=desc, unit="run", disable=not progress or pool is not None) as bar:
        for result in workers.results(function, calls, errors=errors):
            bar.update(1)
            yield result


