"""A process that shares the processors: one thread for its compiled batches and its linear algebra."""

from __future__ import annotations

from threadpoolctl import threadpool_info, threadpool_limits

from cosim.physics.processors import batch_threads, set_batch_threads, share_processors


def test_share_processors_limits_the_batches_and_the_blas_threads():
    original = threadpool_info()
    try:
        threadpool_limits(limits=2)  # as if on two cores, whatever the suite set
        share_processors(1)
        blas = [lib for lib in threadpool_info() if lib["user_api"] == "blas"]
        assert blas, "numpy's BLAS is loaded"
        assert all(lib["num_threads"] == 1 for lib in blas), blas
        assert batch_threads() == 1
    finally:
        set_batch_threads(None)
        for lib in original:
            threadpool_limits(limits=lib["num_threads"], user_api=lib["user_api"])
