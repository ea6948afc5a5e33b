"""Batch runs: every simulated subject is an independent job with its own seed.

A subject's seed comes from (run seed, paradigm, subject number) through numpy's
SeedSequence, so results do not depend on how jobs are spread over workers: the pool
returns them in subject order and the tables are byte-identical for any `--workers`.
"""

from __future__ import annotations

import os
import sys
import zlib
from collections.abc import Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pandas as pd

from . import registry
from .errors import InfantsimError
from .protocol import Paradigm, Subject, SubjectResult
from .records import SUBJECT_COLUMNS
from .stages import DEFAULT_TIMELINE, Timeline


def subject_seed(seed: int, paradigm: str, subject: int) -> int:
    """A 63-bit seed for one subject, derived from (seed, paradigm, subject)."""
    ss = np.random.SeedSequence(seed, spawn_key=(zlib.crc32(paradigm.encode()), subject))
    return int(ss.generate_state(1, np.uint64)[0] >> np.uint64(1))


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
    stages = {a: int(timeline.stage_at(a)) for a in ages}
    if paradigm.age_range is not None:
        lo, hi = paradigm.age_range
        bad = [a for a in ages if not lo <= a <= hi]
        if bad:
            raise InfantsimError(f"age {bad[0]:g} months is outside the ages {paradigm.name} "
                                 f"accepts ({lo:g} to {hi:g}); choose an age in that range")
    params = {c: paradigm.parameters(overrides or {}, c) for c in conditions}
    subjects, k = [], 0
    for c in conditions:
        for a in ages:
            for _ in range(int(n)):
                k += 1
                subjects.append(Subject(k, paradigm.name, c, float(a), stages[a],
                                        subject_seed(seed, paradigm.name, k), params[c]))
    return subjects


def run_one(subject: Subject) -> SubjectResult:
    """Run one subject (the job a worker process executes)."""
    return registry.get(subject.paradigm).run_subject(subject)


THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def single_threaded() -> None:
    """One BLAS/OpenMP thread per job: subjects are the parallel unit, and small matrices
    (HMMs, k-means) run far slower when several processes each spin up threads. The
    variables cover libraries loaded later (OpenMP reads them at load); threadpoolctl
    covers those already loaded. A value the user set is kept."""
    for v in THREAD_VARS:
        os.environ.setdefault(v, "1")
    from threadpoolctl import threadpool_limits
    threadpool_limits(1)


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
               else (os.cpu_count() or 1))


def run_subjects(subjects: Sequence[Subject], workers: int | None = None,
                 progress: bool = True, desc: str = "") -> list[SubjectResult]:
    workers = default_workers() if workers is None else int(workers)
    if workers < 1:
        raise InfantsimError(f"--workers must be >= 1, got {workers}")
    bar = _progress(len(subjects), desc, progress)
    results: list[SubjectResult] = []
    try:
        if workers == 1 or len(subjects) == 1:
            single_threaded()
            for s in subjects:
                results.append(run_one(s))
                bar.update(1)
        else:
            chunk = max(1, min(16, len(subjects) // (workers * 8)))
            with ProcessPoolExecutor(max_workers=workers, initializer=single_threaded) as pool:
                for r in pool.map(run_one, subjects, chunksize=chunk):
                    results.append(r)
                    bar.update(1)
    finally:
        bar.close()
    return results


def _progress(total: int, desc: str, enabled: bool):
    from tqdm import tqdm
    return tqdm(total=total, desc=desc, unit="subject", disable=None if enabled else True,
                file=sys.stderr, leave=False)


def tables(subjects: Sequence[Subject], results: Iterable[SubjectResult],
           measures: Sequence[str]) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Tidy tables: one row per subject and one row per trial."""
    rows, trial_rows = [], []
    for s, r in zip(subjects, results):
        row = {"subject": s.subject, "paradigm": s.paradigm, "condition": s.condition,
               "age_months": s.age_months, "stage": s.stage, "seed": s.seed}
        row.update({m: r.measures.get(m, np.nan) for m in measures})
        rows.append(row)
        for t in r.trials:
            trial_rows.append({"subject": s.subject, **t})
    subj = pd.DataFrame(rows, columns=SUBJECT_COLUMNS + list(measures))
    trials = pd.DataFrame(trial_rows)
    if trials.empty:
        trials = pd.DataFrame(columns=["subject"])
    return subj, trials
