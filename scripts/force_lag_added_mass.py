"""Why the plain force-lag compensation lost the cable in wind (issue 21, item 5), and the fix, measured.

The coupling writes to JSBSim, one frame ahead, an estimate of the tow force. Part of the tow
force is an *added mass*: the top link's tension, and with the split lumping the half link the
tow point carries, answer the tow point's acceleration at once, ``F = S - M_a a``
(:mod:`cosim.physics.cable.added_mass`). The aircraft's acceleration in turn answers the force
it was given. This is the added-mass coupling of partitioned (staggered) schemes: with r the ratio
of ``M_a`` to the aircraft's effective mass at the hitch, the plain one-frame lag
``F_(k+1) ~ -r F_k`` is stable for r < 1, the linear extrapolation
``F_(k+1) ~ -r (2 F_k - F_(k-1))`` only for r < 1/3 (the roots of z^2 + 2 r z - r). The instability
does not depend on the step (halving dt changes nothing: ``--half-step``) and grows with the
cable's mass (``--heavy``): its cause is the extrapolation of the added-mass part at the frame
rate, not the sub-step rule or the stiff top link.

The coupling now extrapolates ``S`` and takes the added-mass part through the smoothed change of
the tow point's acceleration (:func:`cosim.coupling.frame_kernel.compensated_force`). This script
flies ``wind_plain_orbit`` (JSBSim, 60 s) three ways and prints how each run ends:

* ``one-frame lag``: ``F_k`` as it is (``force_lag="ignore"``);
* ``extrapolation``: ``2 F_k - F_(k-1)``, the compensation before the fix (the smoothing's time
  constant set to zero, so that the smoothed change is the raw one);
* ``compensated``: what every run does now.

Run: ``python scripts/force_lag_added_mass.py [--heavy] [--split] [--half-step]`` (about 1 min with a
cached autopilot design).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from cosim.app.run_job import build_simulation, choose_plan
from cosim.app.scenario import load_scenario
from cosim.coupling import frame_kernel
from cosim.physics.cable.added_mass import COMPILED as ADDED_MASS


def fly(scheme: str, overrides: list[str]) -> str:
    """One 60 s flight of wind_plain_orbit with the force-lag `scheme`; how it ended, in one line."""
    smoothing = frame_kernel.ADDED_MASS_SMOOTHING_S
    if scheme == "extrapolation":
        frame_kernel.ADDED_MASS_SMOOTHING_S = 0.0
    try:
        scenario = load_scenario("wind_plain_orbit", ["simulation.duration_s=60", *overrides])
        plan = choose_plan(scenario)
        lag = "ignore" if scheme == "one-frame lag" else "compensate"
        co, _ = build_simulation(scenario, plan, host="jsbsim", force_lag=lag)
        start = time.perf_counter()
        result = co.run(scenario.setup.simulation.duration_s)
        wall = time.perf_counter() - start
    finally:
        frame_kernel.ADDED_MASS_SMOOTHING_S = smoothing
    line = f"{scheme:>14}: {result.status} {result.message} ({wall:.1f} s)"
    if result.completed:
        line += f", drogue excursion {result.metrics()['drogue_altitude_excursion_m']:.3f} m"
    mass = np.empty(9)
    ADDED_MASS.added_mass(co.cable.host_step_buffer, mass)
    line += f", added mass at the end {np.max(np.linalg.eigvals(mass.reshape(3, 3)).real):.1f} kg"
    return line


def main() -> None:
    """Fly the three schemes and print one line each."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--heavy", action="store_true", help="10 kg drogue, 0.019 kg/m cable")
    parser.add_argument("--split", action="store_true", help="the split lumping (the scenario pins paper)")
    parser.add_argument("--half-step", action="store_true", help="a frame of 1/240 s instead of 1/120 s")
    args = parser.parse_args()
    overrides = ["drogue.mass_kg=10", "cable.linear_density_kg_m=0.019"] if args.heavy else []
    if args.split:
        overrides.append("cable.lumping=split")
    if args.half_step:
        overrides.append(f"simulation.dt_s={1 / 240!r}")
    print("wind_plain_orbit, JSBSim, 60 s,", " ".join(overrides) or "as shipped")
    for scheme in ("one-frame lag", "extrapolation", "compensated"):
        print(fly(scheme, overrides), flush=True)


if __name__ == "__main__":
    main()
