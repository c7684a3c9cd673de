"""Cost of one cable step at the JSBSim rate (1/120 s) for n = 20, 50, 100, 200 links.

Run:  python benchmarks/bench_cable.py
Prints a markdown table: microseconds per host step (compiled kernel), RK4 sub-steps per host
step, and the cost per link, which should be roughly constant (O(n) tension solve).
"""

from __future__ import annotations

import dataclasses
import math
import platform
import time

import numpy as np

from cosim.physics.cable import CableModel, CableParameters, DrogueParameters


def time_steps(links: int, steps: int = 6000, repeats: int = 5) -> tuple[float, float]:
    """Best-of-`repeats` microseconds per host step on the baseline orbit, and sub-steps per step."""
    cable = dataclasses.replace(CableParameters(), links=links)
    model = CableModel(cable, DrogueParameters())
    from cosim.physics.equilibrium import lumped_from_drogue

    omega = 2 * math.pi / 32.0
    eq = lumped_from_drogue(model, 10.0, omega, 2500.0)
    top_p, top_v, top_a, q, v = eq.inertial_state(0.0)
    model.init(top_p, top_v, q, v, tow_acceleration=top_a)
    dt = 1 / 120
    radius = eq.towplane_radius_m
    t = np.arange(1, steps * repeats + 1) * dt
    ang = omega * t + math.atan2(top_p[1], top_p[0])
    pos = np.stack([radius * np.cos(ang), radius * np.sin(ang), np.full_like(t, top_p[2])], axis=1)
    vel = np.stack([-radius * omega * np.sin(ang), radius * omega * np.cos(ang), np.zeros_like(t)], axis=1)
    model.step(0.0, dt, pos[0], vel[0])  # compile outside the timing
    best = math.inf
    k = 1
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(steps - 1):
            model.advance(model.time_s, dt, pos[k], vel[k])
            k += 1
        best = min(best, (time.perf_counter() - start) / (steps - 1))
    return best * 1e6, model.rk4_steps_taken / model.steps_taken


def main() -> None:
    print(f"machine: {platform.processor() or platform.machine()}, python {platform.python_version()}")
    print("| links | us / host step | RK4 sub-steps | ns / link / step |")
    print("|---:|---:|---:|---:|")
    for links in (20, 50, 100, 200):
        us, sub = time_steps(links)
        print(f"| {links} | {us:.1f} | {sub:.2f} | {1000 * us / links:.0f} |")


if __name__ == "__main__":
    main()
