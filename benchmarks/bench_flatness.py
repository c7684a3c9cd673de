"""Cost of the flatness inverse and of its replay; replay error against the time step and n.

Run: python benchmarks/bench_flatness.py [--quick]. Prints markdown tables.

1. The inverse of a 600 s path (the 20 m -> 10 m equilibrium transition at 35 m/s, erf blend
   over 200 s) at dt = 0.05 s with n = 20 (target <= 0.5 s, replay excluded), and its replay.
2. Replay error of the plain 10 m / 32 s drogue circle against dt and n, with the costs.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

from cosim.physics.cable import CableModel, CableParameters, DrogueParameters
from cosim.physics.equilibrium import lumped_from_drogue
from cosim.planning.flatness import invert
from cosim.planning.paths import Circle, ErfBlend, equilibrium_transition
from cosim.planning.replay import replay


def _best_of(fn, repeats=3):
    best, out = math.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def bench_transition() -> None:
    model = CableModel(CableParameters(), DrogueParameters())
    path = equilibrium_transition(model, 35.0, 20.0, 10.0, 200.0, 200.0, ErfBlend())
    invert(path, model, (0.0, 50.0, 0.05))  # compile the kernels
    cost, tr = _best_of(lambda: invert(path, model, (0.0, 600.0, 0.05)))
    rep = replay(tr, model)
    print("| case | samples (padded) | inverse [s] | replay [s] | replay error max / RMS [m] |")
    print("|---|---|---|---|---|")
    samples = tr.time_s.size + int(round(2 * tr.padding_s / tr.dt_s))
    print(
        f"| 600 s transition, dt 0.05 s, n 20 | {tr.time_s.size} ({samples}) | {cost:.3f} | "
        f"{rep.wall_time_s:.2f} | {rep.error_max_m:.2e} / {rep.error_rms_m:.2e} |"
    )
    print()


def bench_convergence(quick: bool) -> None:
    steps = [1.0, 0.5, 0.25, 0.1, 0.05] if quick else [1.0, 0.5, 0.25, 0.1, 0.05, 0.02, 0.01]
    links = [10, 20] if quick else [10, 20, 30, 50]
    duration = 64.0 if quick else 320.0
    print(f"Plain drogue circle (10 m, 32 s), replayed over {duration:.0f} s from the plan's own state.")
    print()
    print("| n | dt [s] | replay error max [m] | RMS [m] | inverse [s] | replay [s] |")
    print("|---|---|---|---|---|---|")
    for n in links:
        model = CableModel(CableParameters(links=n), DrogueParameters())
        eq = lumped_from_drogue(model, 10.0, 2 * math.pi / 32.0, 2500.0)
        path = Circle(10.0, 32.0, eq.drogue_altitude_m)
        for dt in steps:
            t = dt * np.arange(int(round(duration / dt)))
            cost, tr = _best_of(lambda t=t, model=model, path=path: invert(path, model, t), 1)
            rep = replay(tr, model)
            print(
                f"| {n} | {dt:g} | {rep.error_max_m:.2e} | {rep.error_rms_m:.2e} | {cost:.3f} | "
                f"{rep.wall_time_s:.2f} |"
            )
    print()


if __name__ == "__main__":
    quick = "--quick" in sys.argv
    bench_transition()
    bench_convergence(quick)
