"""Cost of the wind-orbit planning (issue 10): the periodic steady state and the optimiser.

The baseline 20-link cable in the paper's light wind (scenarios/wind_plain_orbit.toml). Times:
the periodic steady state of the ground-timed plain orbit (spin-up, one state Jacobian, chord
Newton) at 160 and 640 samples per period, one batched Jacobian of the period map (nc + 4n + 1
one-period runs) on one thread and on every core (``COSIM_THREADS``: the batch's runs spread over
threads, :mod:`cosim.planning.periodic_state.forward_model`), and a fixed number of SLSQP
iterations of the optimiser (4 harmonics, every core). Prints markdown; compare runs on a quiet
machine (this one is shared: times vary by up to 2x).

Usage: ``python benchmarks/bench_wind_orbit.py [--iterations 20]``
"""

from __future__ import annotations

import argparse
import math
import time

from cosim.app.scenario import limits_from_scenario, load_scenario
from cosim.physics.processors import cores, set_batch_threads
from cosim.planning.paths import equilibrium_at_airspeed
from cosim.planning.periodic_state import ChainCoordinates, PeriodMap, periodic_steady_state
from cosim.planning.wind_orbit import CircleGeometry, ground_timed_circle, optimise_wind_orbit


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=20)
    args = parser.parse_args()
    scenario = load_scenario("wind_plain_orbit")
    model = scenario.cable_model()
    eq = equilibrium_at_airspeed(load_scenario("paper_circle").cable_model(), 10.0, 35.0, 2500.0)
    top_p, _, _, q, v = eq.inertial_state(0.0)
    start = ground_timed_circle(CircleGeometry(eq.towplane_radius_m, float(top_p[2])), eq.period_s,
                                phase_rad=math.atan2(top_p[1], top_p[0]))  # fmt: skip
    print("| what | wall time [s] | one-period runs | RK4 steps |")
    print("|---|---:|---:|---:|")
    periodic_steady_state(model, start, steps_per_period=160, initial=(q, v))  # compile / load kernels
    for steps in (160, 640):
        t0 = time.perf_counter()
        state = periodic_steady_state(model, start.resized(4), steps_per_period=steps, initial=(q, v))
        wall = time.perf_counter() - t0
        print(f"| periodic state, T/{steps} | {wall:.2f} | {state.forward_runs} | {state.rk4_steps} |")
    state = periodic_steady_state(model, start.resized(4), steps_per_period=160, initial=(q, v))
    chain = ChainCoordinates(top_p, state.positions_m, model.link_length_m)
    pmap = PeriodMap(model, start.period_s, 4, start.period_s / 160, 160, chain)
    c = state.orbit.coefficients_m.ravel()
    y = pmap.coordinates(c, state.positions_m, state.velocities_m_s)
    for threads in sorted({1, cores()}):
        set_batch_threads(threads)
        runs, steps_before = pmap.forward.runs, pmap.forward.rk4_steps
        t0 = time.perf_counter()
        pmap.jacobian(c, y)
        wall = time.perf_counter() - t0
        print(
            f"| period-map Jacobian (4 harmonics), {threads} thread(s) | {wall:.2f} | "
            f"{pmap.forward.runs - runs} | {pmap.forward.rk4_steps - steps_before} |"
        )
    set_batch_threads(None)
    t0 = time.perf_counter()
    result = optimise_wind_orbit(model, start, limits_from_scenario(scenario), harmonics=4,
                                 maxiter=args.iterations, start_state=state)  # fmt: skip
    wall = time.perf_counter() - t0
    print(
        f"| optimiser, {result.iterations} SLSQP iterations (excursion {result.start_excursion_m:.1f} -> "
        f"{result.excursion_m:.1f} m) | {wall:.1f} | {result.forward_runs} | - |"
    )


if __name__ == "__main__":
    main()
