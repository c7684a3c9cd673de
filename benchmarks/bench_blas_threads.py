"""The linear algebra on one thread against every core: an 80-link equilibrium's stability.

The stability of a lumped relative equilibrium (``cosim.physics.equilibrium.stability``) takes the
eigenvalues of a dense 4n x 4n matrix (320 x 320 at the default 80 links). This times
``numpy.linalg.eigvals`` of such a matrix with the BLAS threads limited to 1 and to every core,
in this process (threadpoolctl). Run it on a quiet machine and again with the cores busy (a sweep
or the test suite running): with busy cores OpenBLAS's threads wait for each other.

    python benchmarks/bench_blas_threads.py [--size 320] [--repeats 5]
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np
from threadpoolctl import threadpool_info, threadpool_limits

from cosim.physics.processors import cores


def main(argv: list[str] | None = None) -> int:
    """Print the median time of ``eigvals`` on 1 thread and on every core; exit code 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=320)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    matrix = np.random.default_rng(1).standard_normal((args.size, args.size))
    blas = ", ".join(f"{i['internal_api']} {i.get('version')}" for i in threadpool_info()) or "none found"
    print(f"{platform.processor() or platform.machine()}, {cores()} cores; BLAS: {blas}")
    for threads in (1, cores()):
        with threadpool_limits(limits=threads):
            times = []
            for _ in range(args.repeats):
                start = time.perf_counter()
                np.linalg.eigvals(matrix)
                times.append(time.perf_counter() - start)
        print(f"eigvals {args.size} x {args.size} on {threads} thread(s): median {np.median(times):.3f} s "
              f"(min {min(times):.3f}, max {max(times):.3f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
