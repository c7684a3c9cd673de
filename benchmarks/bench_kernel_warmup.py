"""What numba's cold compile costs one process: short production commands, cold and warm.

numba compiles a kernel on its first call in a process and keeps it in its disk cache
(``cache=True``). This runs two groups of short commands (a 1 s default ``cosim run``, which
reaches the flight kernels; a 2-iteration wind-orbit plan, the band-limited transition plan and
``cosim equilibrium paper_circle``, which reach the planning kernels), each in a fresh interpreter
twice, one after the other, with numba's cache in an empty folder of its own (``NUMBA_CACHE_DIR``;
the package's own cache is not touched): the first run compiles, the second loads. The difference
of their CPU times is what a process spends compiling those kernels on a fresh clone (a user's
first run; each pytest-xdist worker of the suite).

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

#: The commands of each group, run in one interpreter; short forms of production jobs.
GROUPS: tuple[tuple[tuple[str, ...], ...], ...] = (
    (("run", "--set", "simulation.duration_s=1", "--quiet"),),
    (
        ("plan", "wind_compensated_orbit", "--set", "path.harmonics=1", "--set", "path.iterations=2",
         "--set", "path.samples_per_period=40"),  # fmt: skip
        ("plan", "fig8_band_limited_transition"),
        ("equilibrium", "paper_circle"),
    ),
)


def _run(group: int, env: dict[str, str], folder: Path) -> tuple[float, float]:
    """(wall, CPU) seconds of one group in a fresh interpreter."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run([sys.executable, __file__, "--group", str(group)], cwd=folder, env=env, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> int:
    """Print each group's cold and warm times and their difference; exit code 0."""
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


def _run_group(index: int) -> int:
    """Run one group's commands in this interpreter (each into its own output folder)."""
    from cosim.app.cli import main as cosim

    for number, command in enumerate(GROUPS[index]):
        code = cosim([*command, "-o", f"group{index}-out{number}"])
        if code:
            return code
    return 0


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--group":
        sys.exit(_run_group(int(sys.argv[2])))
    sys.exit(main())
