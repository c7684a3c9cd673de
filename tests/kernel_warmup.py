"""numba's kernels compiled once for the whole suite, before the pytest-xdist workers start.

numba compiles a kernel on its first call in a process and keeps it in its disk cache
(``cache=True``). On a fresh clone every worker would compile every kernel it meets, about a
minute and a half of CPU each, at the same time and for the same result. The controller instead
runs the two groups below, one process each, side by side (``tests/conftest.py``): production
commands that reach the flight kernels (the coupled frame, the cable, the autopilot law, the
lumped equilibrium) and the planning kernels (the periodic propagator, the flatness force loops,
the continuum equilibrium). The workers then load them from the cache; what a group does not reach
still compiles in the worker that needs it, as before.

Nothing here is checked: a failing group is reported in one line and the suite goes on.

Run one group by hand with ``python tests/kernel_warmup.py 0`` (or ``1``).
"""

from __future__ import annotations

import os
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

#: A group taking longer than this is abandoned (its kernels then compile in the workers) [s].
TIMEOUT_S = 600.0


def kernels_cached() -> bool:
    """True when numba's disk cache already holds a compiled version of each group's main kernels."""
    try:
        from cosim.coupling import frame_kernel
        from cosim.physics.equilibrium import lumped
        from cosim.planning.flatness import forces
        from cosim.planning.periodic_state import propagator

        kernels = (frame_kernel.coupled_frame, propagator.propagate_batch, lumped._chain_up,
                   forces._tension_loop)  # fmt: skip
        return all(kernel._cache._cache_file._load_index() for kernel in kernels)
    except Exception:  # noqa: BLE001 - numba's internals moved: warm up, as on a cold cache
        return False


def warm_up(report) -> None:
    """Run every group in its own process, side by side, unless the kernels are cached already.

    Parameters
    ----------
    report : callable
        Takes one line of text (the outcome, for the terminal).
    """
    if kernels_cached():
        return
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="cosim-warmup-") as folder:
        env = {**os.environ, "COSIM_CACHE_DIR": str(Path(folder) / "cache")}
        processes = [
            subprocess.Popen([sys.executable, __file__, str(index)], cwd=folder, env=env,
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)  # fmt: skip
            for index in range(len(GROUPS))
        ]
        failed = []
        for index, process in enumerate(processes):
            try:
                _, errors = process.communicate(timeout=max(1.0, TIMEOUT_S - (time.perf_counter() - start)))
            except subprocess.TimeoutExpired:
                process.kill()
                process.communicate()
                failed.append(f"group {index} timed out")
                continue
            if process.returncode:
                last = (errors.strip().splitlines() or ["no message"])[-1]
                failed.append(f"group {index} exit {process.returncode}: {last}")
    elapsed = time.perf_counter() - start
    outcome = "; ".join(failed) if failed else "done"
    report(f"numba kernels compiled once for the workers in {elapsed:.0f} s ({outcome})")


def _run_group(index: int) -> int:
    from cosim.app.cli import main

    for number, command in enumerate(GROUPS[index]):
        code = main([*command, "-o", f"group{index}-out{number}"])
        if code:
            return code
    return 0


if __name__ == "__main__":
    sys.exit(_run_group(int(sys.argv[1])))
