"""The processors a process may use, and how many threads a batch of compiled runs is spread over.

A batch of independent compiled runs (the periodic optimisers' Jacobian columns) is split over
threads (:func:`batch_threads`): the compiled kernels release the GIL, and every run writes only
its own rows, so the result does not depend on the number of threads, bit for bit.

``COSIM_THREADS`` sets the number (1: no threads). A sweep with more than one local worker
process runs each worker with one thread (:func:`share_processors`), the processors being the
workers': its batches, and its linear algebra too. OpenBLAS spreads a dense eigenvalue problem or
a factorisation over every core by default, and on cores that another worker keeps busy its
threads wait for each other: the 320 x 320 eigenvalues of an 80-link equilibrium's stability
took 0.12 s on one thread against 0.29 s on two busy cores, and 2.6 s in one run under a sweep
(``benchmarks/bench_blas_threads.py``).
threadpoolctl sets the linear-algebra libraries' threads after they are loaded.
"""

from __future__ import annotations

import os

from cosim.errors import InputError

__all__ = ["THREADS_ENV", "batch_threads", "cores", "set_batch_threads", "share_processors"]

#: The environment variable that sets the threads of a batch of compiled runs.
THREADS_ENV = "COSIM_THREADS"

_override: int | None = None


def cores() -> int:
    """The processors this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def batch_threads() -> int:
    """Threads of a batch of compiled runs: as set, else ``$COSIM_THREADS``, else :func:`cores`.

    Raises
    ------
    InputError
        ``COSIM_THREADS`` is not a whole number of at least 1.
    """
    if _override is not None:
        return _override
    text = os.environ.get(THREADS_ENV, "").strip()
    if not text:
        return cores()
    try:
        threads = int(text)
    except ValueError:
        threads = 0
    if threads < 1:
        raise InputError(f"{THREADS_ENV} must be a whole number of at least 1, not {text!r}")
    return threads


def set_batch_threads(threads: int | None) -> None:
    """Set the threads of this process's batches (None: back to ``$COSIM_THREADS`` or the cores)."""
    global _override
    if threads is not None and threads < 1:
        raise ValueError(f"threads must be at least 1, not {threads}")
    _override = None if threads is None else int(threads)


def share_processors(threads: int) -> None:
    """Share the processors with other processes: `threads` for the batches and the linear algebra.

    Sets :func:`set_batch_threads` and the threads of the BLAS and OpenMP libraries of this
    process (threadpoolctl, which reaches the libraries loaded so far: numpy's and scipy's are
    loaded here first).
    """
    import numpy  # noqa: F401  (loads OpenBLAS, so that the limit below finds it)
    import scipy.linalg  # noqa: F401
    from threadpoolctl import threadpool_limits

    set_batch_threads(threads)
    threadpool_limits(limits=int(threads))
