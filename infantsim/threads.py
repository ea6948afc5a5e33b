"""Process-level compute settings shared by the lab's workers and the figure scripts."""

from __future__ import annotations

import os

THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
_single = False


def single_threaded() -> None:
    """One BLAS/OpenMP thread per job: subjects are the parallel unit, and small matrices
    (HMMs, k-means) run far slower when several processes each spin up threads. The
    variables cover libraries loaded later (OpenMP reads them at load); threadpoolctl
    covers those already loaded. A value the user set is kept. Done once per process."""
    global _single
    if _single:
        return
    for v in THREAD_VARS:
        os.environ.setdefault(v, "1")
    from threadpoolctl import threadpool_limits
    threadpool_limits(1)
    _single = True
