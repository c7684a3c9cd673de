"""Speed of the coupled JSBSim + cable run, as a real-time factor and as a ratio to bare JSBSim.

Both runs use the same towplane model, trim, time step (1/120 s) and duration, in the same
process: the bare run steps JSBSim alone (the trimmed controls held, the equilibrium tow force
held); the coupled run is the full loop of :mod:`cosim.coupling` (autopilot, JSBSim, hitch read,
cable step with n = 20, tow force write, logging at 10 Hz). Warm-up (numba kernels, trim) is
excluded. Targets (issue 4): coupled >= 200x real time, coupled / bare <= 6.

Usage: ``python benchmarks/bench_cosim.py [duration_s]`` (default 60 s simulated).
"""

from __future__ import annotations

import sys
import time

from cosim.app.run_job import build_simulation, plan_orbit
from cosim.app.scenario import load_scenario


def main(duration_s: float = 60.0) -> dict:
    scenario = load_scenario(None)
    plan = plan_orbit(scenario)
    steps = int(round(duration_s / scenario.simulation.dt_s))

    co, _ = build_simulation(scenario, plan, host="jsbsim")
    co.run(1.0)  # warm-up outside the timing
    result = co.run(duration_s)
    coupled_s = result.wall_time_s

    # Bare JSBSim: same model, same trim and tow force, same steps, nothing else.
    towplane = co.host.towplane
    fdm = towplane.fdm
    start = time.perf_counter()
    for _ in range(steps):
        fdm.run()
    bare_s = time.perf_counter() - start

    out = {
        "duration_s": duration_s,
        "steps": steps,
        "coupled_wall_s": coupled_s,
        "coupled_realtime_factor": duration_s / coupled_s,
        "coupled_us_per_step": 1e6 * coupled_s / steps,
        "bare_wall_s": bare_s,
        "bare_realtime_factor": duration_s / bare_s,
        "bare_us_per_step": 1e6 * bare_s / steps,
        "coupled_over_bare": coupled_s / bare_s,
        "status": result.status,
    }
    for key, value in out.items():
        print(f"{key:26s} {value:.4g}" if isinstance(value, float) else f"{key:26s} {value}")
    return out


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 60.0)
