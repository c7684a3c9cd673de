"""What one evaluation of a tow-point path costs at one time: the call every replay and flight step makes.

``CableModel.simulate`` (every plan's replay), the prescribed host and a periodic plan's flight ask
their path for position, velocity and acceleration at one time per step. Timed here, each the
median of ``--repeats`` rounds of ``--calls`` calls:

- ``HermiteTrajectory`` (a flatness plan's tow path, 400 samples): its one-time path (Python
  floats) against its array path given the same single time (what every call cost before the
  one-time path);
- ``FourierOrbit`` (a periodic plan, 4 harmonics) at one time.

    python benchmarks/bench_path_evaluation.py [--calls N] [--repeats R]
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
from collections.abc import Callable

import numpy as np

from cosim.planning.flatness import HermiteTrajectory
from cosim.planning.periodic_state import FourierOrbit


def per_call_us(call: Callable[[], object], calls: int, repeats: int) -> float:
    """Median over `repeats` rounds of the microseconds per call of `calls` calls."""
    rounds = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            call()
        rounds.append((time.perf_counter() - start) / calls * 1e6)
    return statistics.median(rounds)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(5)
    samples = np.sort(rng.uniform(0.0, 400.0, 400))
    hermite = HermiteTrajectory(samples, *(rng.standard_normal((400, 3)) for _ in range(3)))
    orbit = FourierOrbit(0.0, 32.0, rng.standard_normal((9, 3)))
    one = np.array([171.3])
    print(f"machine: {platform.processor() or platform.machine()}, python {platform.python_version()}")
    rows = {
        "HermiteTrajectory, one time (Python floats)": lambda: hermite(one),
        "HermiteTrajectory, one time on the array path": lambda: hermite._at_many(one),
        "FourierOrbit (4 harmonics), one time": lambda: orbit(one),
    }
    for name, call in rows.items():
        print(f"{name:50s} {per_call_us(call, args.calls, args.repeats):7.1f} us per call")


if __name__ == "__main__":
    main()
