"""Cost of one cable step at the JSBSim rate (1/120 s): the paper's 20 links, and the split lumping at
20, 40, 80 (the default job's n for its 1 % tolerance), 100 and 200 links.

Each cable starts in the relative equilibrium of the paper's towplane orbit (35 m/s, 178.25 m) and
follows its tow point on that circle.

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


def time_steps(links: int, lumping: str = "split", steps: int = 6000, repeats: int = 5) -> tuple[float, ...]:
    """Best-of-`repeats` microseconds per host step on the baseline orbit, and sub-steps per step."""
    cable = dataclasses.replace(CableParameters(), links=links, lumping=lumping)
    model = CableModel(cable, DrogueParameters())
    from cosim.physics.equilibrium import nearest_orbit_solution

    eq = nearest_orbit_solution(model, 35.0, 178.25, 2500.0, 11.0)
    omega = eq.omega_rad_s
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
    print("| lumping | links | us / host step | RK4 sub-steps | ns / link / step |")
    print("|---|---:|---:|---:|---:|")
    for lumping, links in (("paper", 20), ("split", 20), ("split", 40), ("split", 80), ("split", 100),
                           ("split", 200)):  # fmt: skip
        us, sub = time_steps(links, lumping)
        print(f"| {lumping} | {links} | {us:.1f} | {sub:.2f} | {1000 * us / links:.0f} |")


if __name__ == "__main__":
    main()
