"""What numba's cold compile costs one process: the test suite's kernel warm-up groups, cold and warm.

The suite's controller compiles numba's kernels once before the pytest-xdist workers start
(``tests/kernel_warmup.py``); without it, each worker compiles every kernel it meets. This runs
each warm-up group in a fresh interpreter twice, one after the other, with numba's cache in an
empty folder of its own (``NUMBA_CACHE_DIR``; the package's own cache is not touched): the first
run compiles, the second loads. The difference of their CPU times is what one worker spends
compiling those kernels on a fresh clone.

    python benchmarks/bench_kernel_warmup.py
"""

from __future__ import annotations

import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
WARMUP = ROOT / "tests" / "kernel_warmup.py"


def _run(group: int, env: dict[str, str], folder: Path) -> tuple[float, float]:
    """(wall, CPU) seconds of one group in a fresh interpreter."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run([sys.executable, str(WARMUP), str(group)], cwd=folder, env=env, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> int:
    """Print each group's cold and warm times and their difference; exit code 0."""
    sys.path.insert(0, str(WARMUP.parent))
    from kernel_warmup import GROUPS

    machine = platform.processor() or platform.machine()
    print(f"{machine}, {os.cpu_count()} cores, {time.strftime('%Y-%m-%d')}")
    total = 0.0
    for group in range(len(GROUPS)):
        with tempfile.TemporaryDirectory(prefix="cosim-bench-warmup-") as folder:
            env = {**os.environ, "NUMBA_CACHE_DIR": str(Path(folder) / "numba"),
                   "COSIM_CACHE_DIR": str(Path(folder) / "cosim"), "COSIM_THREADS": "1"}  # fmt: skip
            cold_wall, cold_cpu = _run(group, env, Path(folder))
            warm_wall, warm_cpu = _run(group, env, Path(folder))
        total += cold_cpu - warm_cpu
        names = (" ".join(w for w in command[:2] if not w.startswith("-")) for command in GROUPS[group])
        commands = "; ".join(names)
        print(f"group {group} ({commands}): cold {cold_wall:.1f} s wall, {cold_cpu:.1f} s CPU; "
              f"warm {warm_wall:.1f} s wall, {warm_cpu:.1f} s CPU; "
              f"compiling {cold_cpu - warm_cpu:.1f} s CPU")  # fmt: skip
    print(f"compiling, both groups: {total:.1f} s CPU per process that meets every kernel")
    return 0


if __name__ == "__main__":
    sys.exit(main())
