"""The machine's single-core speed now: a fixed pure-Python loop, timed a few times.

The project's machine is a VM whose speed varies from minute to minute (the same test suite took
from 7.9 to 11.2 min of CPU in fresh-clone runs of the same code). Run this before and after a
timing run to know in which state the machine was: the loop is 20 million integer additions in
the interpreter, nothing else (no numpy, no threads).

    python benchmarks/bench_machine_speed.py [--repeats N]
"""

from __future__ import annotations

import argparse
import time


def loop_seconds(additions: int = 20_000_000) -> float:
    """Wall time of `additions` integer additions in a Python loop [s]."""
    start = time.perf_counter()
    total = 0
    for i in range(additions):
        total += i
    return time.perf_counter() - start


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    times = [loop_seconds() for _ in range(args.repeats)]
    print("20 million additions: " + " / ".join(f"{t:.3f}" for t in times) + " s")


if __name__ == "__main__":
    main()
