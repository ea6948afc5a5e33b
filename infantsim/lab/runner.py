"""Batch runs: every simulated subject is an independent job with its own seed.

A subject's seed comes from (run seed, paradigm, subject number) through numpy's
SeedSequence, so results do not depend on where a job runs. `execute` yields results as
they finish, on the local pool or on Dask; the records are merged in subject order, so
the tables are byte-identical for any `--workers` or `--backend`.
"""

from __future__ import annotations

import contextlib
import itertools
import multiprocessing
import os
import signal
import sys
import threading
import time
import warnings
from collections.abc import Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

import numpy as np
import pandas as pd

from .. import development
from ..errors import InfantsimError
from ..protocol import Paradigm, Subject, SubjectResult, subject_seed
from ..records import read_tables, record_tables
from ..stages import DEFAULT_TIMELINE, Timeline
from ..threads import single_threaded
from . import registry


def _stage(params: dict, age: float, timeline: Timeline) -> int | None:
    """The maturation account reads the stage off the timeline; from experience it is
    measured after the subject has run (None here), within the schedule's ages."""
    if development.is_experience(params):
        development.check_age(age)
        return None
    return int(timeline.stage_at(age))


def plan(paradigm: Paradigm, n: int, seed: int, ages: Sequence[float] | None = None,
         conditions: Sequence[str] | None = None, overrides: dict[str, str] | None = None,
         timeline: Timeline = DEFAULT_TIMELINE) -> list[Subject]:
    """The subjects of a batch: conditions x ages x n, numbered from 1."""
    if not isinstance(n, (int, np.integer)) or n <= 0:
        raise InfantsimError(f"--subjects must be a positive whole number, got {n}")
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InfantsimError(f"--seed must be a whole number >= 0, got {seed}")
    ages = list(paradigm.default_ages if not ages else ages)
    conditions = list(paradigm.default_conditions if not conditions else conditions)
    if paradigm.age_range is not None:
        lo, hi = paradigm.age_range
        bad = [a for a in ages if not lo <= a <= hi]
        if bad:
            raise InfantsimError(f"age {bad[0]:g} months is outside the ages {paradigm.name} "
                                 f"accepts ({lo:g} to {hi:g}); choose an age in that range")
    params = {c: paradigm.parameters(overrides or {}, c) for c in conditions}
    stages = {(c, a): _stage(params[c], a, timeline) for c in conditions for a in ages}
    subjects, k = [], 0
    for c in conditions:
        for a in ages:
            for i in range(int(n)):
                k += 1
                subjects.append(Subject(k, paradigm.name, c, float(a), stages[c, a],
                                        subject_seed(seed, paradigm.name, k), params[c], i))
    return subjects


def plan_sample(paradigm: Paradigm, twins, seed: int, overrides: dict[str, str] | None = None,
                timeline: Timeline = DEFAULT_TIMELINE) -> list[Subject]:
    """One simulated twin per real infant (`run --sample`): its condition, at its own age,
    numbered from 1 in the file's order; `position` counts within its condition, for
    counterbalancing, as in a planned cell."""
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InfantsimError(f"--seed must be a whole number >= 0, got {seed}")
    conditions = list(dict.fromkeys(t.condition for t in twins))
    params = {c: paradigm.parameters(overrides or {}, c) for c in conditions}
    subjects, within = [], dict.fromkeys(conditions, 0)
    for k, t in enumerate(twins, 1):
        stage = _stage(params[t.condition], t.age_months, timeline)
        subjects.append(Subject(k, paradigm.name, t.condition, float(t.age_months), stage,
                                subject_seed(seed, paradigm.name, k), params[t.condition],
                                within[t.condition]))
        within[t.condition] += 1
    return subjects


def run_one(subject: Subject) -> SubjectResult:
    """Run one subject (the job a worker process executes), its measures checked
    against the paradigm's Design."""
    p = registry.get(subject.paradigm)
    result = p.run_subject(subject)
    p.design.check_measures(p.name, result.measures, ("stage",) + development.RECORD_COLUMNS)
    return result


def run_chunk(chunk: Sequence[Subject]) -> list[tuple[int, SubjectResult]]:
    """Run a few subjects in one job (fewer round trips for fast paradigms)."""
    single_threaded()
    return [(s.subject, run_one(s)) for s in chunk]


def _worker_init() -> None:
    """Worker processes leave Ctrl-C and SIGTERM (also sent to the whole process group) to
    the main process, which stops them cleanly (SIGKILL), and exit if the main process
    dies (kill -9) rather than linger as orphans."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    single_threaded()
    parent = os.getppid()

    def watch():
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)
    threading.Thread(target=watch, daemon=True).start()


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
               else (os.cpu_count() or 1))


BACKENDS = ("local", "dask")


def chunks(subjects: Sequence[Subject], workers: int) -> list[list[Subject]]:
    """Jobs of up to 16 subjects, at least 24 jobs per worker when there are enough (so
    that the last jobs, which leave workers idle, are short)."""
    size = max(1, min(16, len(subjects) // (workers * 24)))
    return [list(subjects[i:i + size]) for i in range(0, len(subjects), size)]


MAX_WORKERS = 256


def check_backend(workers: int | None, backend: str, scheduler: str | None) -> None:
    """Refuse an impossible backend choice (callers check before any work is done)."""
    if workers is not None and not 1 <= int(workers) <= MAX_WORKERS:
        raise InfantsimError(f"--workers must be between 1 and {MAX_WORKERS}, got {workers}")
    if backend not in BACKENDS:
        raise InfantsimError(f"unknown --backend {backend!r}; choose local or dask")
    if scheduler is not None and backend != "dask":
        raise InfantsimError("--scheduler needs --backend dask")
    if backend == "dask":
        try:
            import dask.distributed  # noqa: F401
        except ImportError:
            raise InfantsimError("--backend dask needs dask.distributed; install it with "
                                 "pip install 'infantsim[dask]'") from None


def execute(subjects: Sequence[Subject], workers: int | None = None, backend: str = "local",
            scheduler: str | None = None) -> Iterator[tuple[int, SubjectResult]]:
    """(subject number, result) for every subject, in the order they finish.

    `local` runs in this process (1 worker) or a process pool; `dask` runs on
    dask.distributed: a LocalCluster of `workers` processes, or the cluster at
    `scheduler`. At most a few jobs per worker are in flight, so memory does not grow
    with the batch, and an interrupt loses only the subjects being run.
    """
    check_backend(workers, backend, scheduler)
    workers = default_workers() if workers is None else int(workers)
    if not subjects:
        return
    if backend == "dask":
        yield from _execute_dask(subjects, workers, scheduler)
    elif workers == 1 or len(subjects) == 1:
        single_threaded()
        for s in subjects:
            yield s.subject, run_one(s)
    else:
        for _, k, r in _execute_pool([subjects], min(workers, len(subjects))):
            yield k, r


def shares_pool(batches: Sequence[Sequence[Subject]], workers: int | None, backend: str) -> bool:
    """Whether `execute_many` runs these batches on one local pool of several workers."""
    workers = default_workers() if workers is None else int(workers)
    return backend == "local" and workers > 1 and sum(map(len, batches)) > 1


def execute_many(batches: Sequence[Sequence[Subject]], workers: int | None = None,
                 backend: str = "local", scheduler: str | None = None
                 ) -> Iterator[tuple[int, int, SubjectResult]]:
    """(batch index, subject number, result) for every subject of several batches (each
    one paradigm's subjects), in the order they finish. On a local pool of several
    workers the batches share the pool, so that one batch's last jobs run beside the
    next one's first (and the caller can tabulate a finished batch meanwhile); otherwise
    they run batch by batch through `execute`. Results do not depend on which."""
    check_backend(workers, backend, scheduler)
    if shares_pool(batches, workers, backend):
        workers = default_workers() if workers is None else int(workers)
        yield from _execute_pool(batches, min(workers, sum(map(len, batches))))
        return
    for i, subjects in enumerate(batches):
        for k, r in execute(subjects, workers, backend, scheduler):
            yield i, k, r


def _execute_pool(batches, workers):
    jobs = iter([(i, job) for i, subjects in enumerate(batches) for job in chunks(subjects, workers)])
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_worker_init)
    pending, completed = {}, False
    try:
        def submit(item):
            if item is not None:
                pending[pool.submit(run_chunk, item[1])] = item[0]
        # the first submits fork the workers: with the signals blocked meanwhile they are
        # born blocking them (until _worker_init ignores them); a signal may still reach
        # another thread and so stop us mid-submit (see the finally)
        with _signals_blocked((signal.SIGINT, signal.SIGTERM)):
            for item in itertools.islice(jobs, 2 * workers):
                submit(item)
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for f in done:
                i = pending.pop(f)
                for k, r in f.result():
                    yield i, k, r
                submit(next(jobs, None))
        completed = True
    except BrokenProcessPool:
        raise InfantsimError("a worker process died (out of memory?); finished subjects are "
                             "kept: run the same command again to finish") from None
    finally:
        if not completed:      # interrupted: stop the workers now, not after their jobs
            for f in pending:
                f.cancel()
            # also those forked by a submit that the stop cut short (a signal can reach
            # another thread while this one blocks it): not yet the pool's, they would
            # wait for work, and the interpreter's exit would wait for them
            for proc in {*getattr(pool, "_processes", {}).values(),
                         *multiprocessing.active_children()}:
                proc.kill()                     # they ignore SIGTERM
        # wait even when interrupted: the workers are dead, so this is quick, and it lets
        # the pool's manager thread end before the interpreter does (else its atexit
        # wake-up can hit a closed pipe and print a traceback)
        pool.shutdown(wait=True, cancel_futures=True)


@contextlib.contextmanager
def _signals_blocked(signals):
    """`signals` blocked in this (the main) thread for a while; the processes forked
    meanwhile start with them blocked."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, signals)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _dask_client(workers, scheduler, stop: list):
    """(LocalCluster or None, Client): a LocalCluster of `workers` processes, or the
    cluster at `scheduler`."""
    import logging

    from dask.distributed import Client, LocalCluster   # checked in execute
    cluster = None
    try:
        if scheduler is None:
            # The cluster's threads, and the worker processes they spawn, are born with the
            # signals blocked: a Ctrl-C to the process group reaches this process alone
            # (the workers also ignore it once they import the CLI). The resource tracker
            # is started first, as it unblocks the signals of the thread that starts it.
            from multiprocessing import resource_tracker
            resource_tracker.ensure_running()
            with _signals_blocked((signal.SIGINT, signal.SIGTERM)), warnings.catch_warnings():
                warnings.simplefilter("ignore")       # "port 8787 in use": harmless here
                cluster = LocalCluster(n_workers=workers, threads_per_worker=1,
                                       processes=True, dashboard_address=None,
                                       silence_logs=logging.CRITICAL)
                return cluster, Client(cluster)
        return None, Client(scheduler, timeout="5s")
    except (OSError, TimeoutError, ValueError, RuntimeError) as e:
        if cluster is not None:
            _quietly_closed(None, cluster)
        if stop:                                # the stop failed the start: a stop
            raise KeyboardInterrupt from None
        where = f"the Dask scheduler at {scheduler}" if scheduler else "a Dask LocalCluster"
        raise InfantsimError(f"cannot start or reach {where} ({e}); check --scheduler") from None


def _quietly_closed(client, cluster) -> None:
    import logging
    log = logging.getLogger("distributed")
    level = log.level
    log.setLevel(logging.CRITICAL + 1)          # a quiet shutdown, also when stopped
    for x in (client, cluster):
        if x is not None:
            with contextlib.suppress(Exception):
                x.close()
    log.setLevel(level)


def _execute_dask(subjects, workers, scheduler):
    from dask.distributed import as_completed
    # Ctrl-C and SIGTERM are noted while Dask runs and acted on between its calls (an
    # exception raised inside distributed's own calls can leave its threads and workers
    # printing tracebacks, or be swallowed); the cluster then stops through its client.
    signals, stop = (signal.SIGINT, signal.SIGTERM), []
    main = threading.current_thread() is threading.main_thread()
    previous = {sig: signal.signal(sig, lambda signum, frame: stop.append(signum))
                for sig in signals} if main else {}
    cluster = client = None
    try:
        cluster, client = _dask_client(workers, scheduler, stop)
        if stop:
            raise KeyboardInterrupt
        n_workers = max(1, len(client.scheduler_info().get("workers", {})) or workers)
        jobs = iter(chunks(subjects, n_workers))
        running = as_completed()
        for job in itertools.islice(jobs, 2 * n_workers):
            running.add(client.submit(run_chunk, job, pure=False))
        while not running.is_empty():
            if stop:
                raise KeyboardInterrupt
            if not running.has_ready():
                time.sleep(0.02)
                continue
            f = next(running)
            results = f.result()
            f.release()
            nxt = next(jobs, None)
            if nxt is not None:
                running.add(client.submit(run_chunk, nxt, pure=False))
            for item in results:
                yield item
                if stop:
                    raise KeyboardInterrupt
    finally:
        _quietly_closed(client, cluster)
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    if stop:                    # a signal while the cluster closed: not swallowed
        raise KeyboardInterrupt


def run_subjects(subjects: Sequence[Subject], workers: int | None = None,
                 progress: bool = True, desc: str = "", backend: str = "local",
                 scheduler: str | None = None) -> list[SubjectResult]:
    """Run a batch in memory; results in subject order (for tests and figure scripts)."""
    bar = progress_bar(len(subjects), desc, progress)
    got: dict[int, SubjectResult] = {}
    try:
        for k, r in execute(subjects, workers, backend, scheduler):
            got[k] = r
            bar.update(1)
    finally:
        bar.close()
    return [got[s.subject] for s in subjects]


def batch(name: str, n: int, seed: int, ages: Sequence[float] | None = None,
          conditions: Sequence[str] | None = None, workers: int | None = None,
          **sets) -> tuple[pd.DataFrame, pd.DataFrame]:
    """One paradigm's batch planned, run in memory and tabulated: (subjects, trials). For
    tests, analyses and figure scripts; `sets` are --set values (any type, as text)."""
    p = registry.get(name)
    subjects = plan(p, n, seed, ages=None if ages is None else list(ages), conditions=conditions,
                    overrides={k: str(v) for k, v in sets.items()})
    return simulate(subjects, p.measures, workers)


def simulate(subjects: Sequence[Subject], measures: Sequence[str], workers: int | None = None
             ) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Run planned subjects in memory; (subjects, trials) as the CLI would write them."""
    results = dict(zip((s.subject for s in subjects),
                       run_subjects(subjects, workers=workers, progress=False)))
    def record(s):
        r = results[s.subject]
        return {"measures": r.measures, "trials": r.trials}
    return read_tables(record_tables(subjects, record, measures))


def progress_bar(total: int, desc: str, enabled: bool, initial: int = 0):
    from tqdm import tqdm
    # the terminal itself: the CLI's sys.stderr escapes the carriage returns tqdm draws with
    return tqdm(total=total, desc=desc, unit="subject", disable=None if enabled else True,
                file=getattr(sys.stderr, "terminal", sys.stderr), leave=False, initial=initial)


def study_simulator(study: dict, workers: int | None = None):
    """simulate(values, conditions, ages, n, seed) -> the subjects table of a loaded study
    file's infants, with settings set to `values` (analysis' power and fit call it)."""
    from .study import _setting_text
    p = study["paradigm"]
    base = {k: _setting_text(v) for k, v in study["settings"].items()}

    def run(values: dict, conditions, ages, n: int, seed: int) -> pd.DataFrame:
        sets = {**base, **{k: repr(float(v)) for k, v in values.items()}}
        subjects = plan(p, n, seed, ages=list(ages), conditions=list(conditions), overrides=sets)
        return simulate(subjects, p.measures, workers)[0]
    return run
