"""Why the force-lag compensation loses the cable in wind (issue 21, item 5): a diagnostic experiment.

The coupling writes to JSBSim the extrapolated tow force 2 F_k - F_(k-1) (docs/architecture.md
section 4). Part of the tow force is an *added mass*: the tension of the top link, and with the
split lumping the half link the tow point carries, respond at once to the tow point's
acceleration, F = S - M_a a (M_a, 3 x 3, from the cable's tension solve). The aircraft's
acceleration in turn answers the force it was given. This is the added-mass coupling of
partitioned (staggered) fluid-structure schemes: with r the ratio of M_a to the aircraft's
effective mass at the hitch, the plain one-frame lag F_(k+1) ~ -r F_k is stable for r < 1, the
extrapolation F_(k+1) ~ -r (2 F_k - F_(k-1)) only for r < 1/3 (roots of z^2 + 2 r z - r). The
instability does not depend on the step (halving dt changes nothing) and grows with the cable's
mass: the cause is the extrapolation of the added-mass part, not the sub-step rule or the stiff
top link.

This script flies ``wind_plain_orbit`` (JSBSim, the Python reference frames) for 60 s in four ways
and prints how each run ends:

* ``plain``: the one-frame lag, ``F_k`` (what periodic wind paths fly today);
* ``compensate``: the extrapolation ``2 F_k - F_(k-1)`` (slack at 26 s here);
* ``added-mass``: the extrapolation of the smooth part only,
  ``2 F_k - F_(k-1) + M_a (a_k - a_(k-1))``, with ``M_a = -dF/da`` by finite differences of the
  tension solve at the current state (every output sample);

each with the scenario's cable and with one twice as heavy (``--heavy``: 10 kg drogue, 0.019
kg/m). Not yet in the compiled frame kernel: this is the experiment that found the cause.

Run: ``python scripts/force_lag_added_mass.py [--heavy] [--split]`` (about 1 min with a cached design).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from cosim.app.run_job import choose_plan
from cosim.app.scenario import load_scenario
from cosim.coupling import loop as coupling_loop
from cosim.coupling.build import build_simulation
from cosim.coupling.frame_kernel import NON_FINITE, SLACK
from cosim.coupling.periodic_run import PeriodicRun
from cosim.physics.cable import kernels as K


def added_mass_kg(cable) -> np.ndarray:
    """M_a = -dF/da (3 x 3) of the tow force against the tow point's acceleration, at the cable's state."""
    kernels = K.COMPILED
    q, v = cable.positions_m, cable.velocities_m_s
    top = cable._top_start  # the tow point at the end of the last step (position, velocity, acceleration)
    tz, te, tn = cable._table
    acc, tau = np.empty_like(q), np.empty(q.shape[0])
    work_v, work_s = np.empty_like(cable._work_v), np.empty_like(cable._work_s)

    def force(a: np.ndarray) -> np.ndarray:
        kernels.accelerations(q, v, top[0], top[1], a, cable._masses, cable._par, tz, te, tn, acc, tau,
                              work_v, work_s)  # fmt: skip
        out = np.empty(3)
        kernels.tow_point_force(top[0], top[1], a, q[0], tau[0], cable._par, tz, te, tn, out)
        return out

    base = force(top[2].copy())
    return -np.column_stack([force(top[2] + np.eye(3)[k]) - base for k in range(3)])


def added_mass_frames(self, compensate: bool):
    """A reference frame of :class:`~cosim.coupling.loop.CoSimulation`: the added-mass-aware extrapolation."""
    host, cable, dt = self.host, self.cable, self.dt_s
    observe = getattr(host, "observe_tow_force", None)
    force, command = self._force, self._command
    previous_force, previous_acc = force.copy(), cable._top_start[2].copy()
    state = {"frame": 0, "mass": np.zeros((3, 3)), "largest_kg": 0.0}
    self.added_mass_state = state

    def frame() -> int:
        host.advance()
        p, v, a = host.hitch_state()
        slack = cable.advance(cable.time_s, dt, p, v, a)
        f = cable.tow_force_N.copy()
        acc = cable._top_start[2].copy()  # the end acceleration the force was computed with
        if state["frame"] % self.output_every == 0:
            state["mass"] = added_mass_kg(cable)
            largest = float(np.max(np.linalg.eigvals(state["mass"]).real))
            state["largest_kg"] = max(state["largest_kg"], largest)
        state["frame"] += 1
        force[:] = f
        command[:] = 2.0 * f - previous_force + state["mass"] @ (acc - previous_acc)
        host.set_tow_force(command)
        previous_force[:], previous_acc[:] = f, acc
        if observe is not None:
            observe(force)
        if slack:
            return SLACK
        return 0 if np.all(np.isfinite(f)) else NON_FINITE

    return frame


def fly(scheme: str, overrides: list[str]) -> str:
    """One 60 s flight of wind_plain_orbit with the force-lag `scheme`; how it ended, in one line."""
    PeriodicRun.force_lag = "ignore" if scheme == "plain" else None
    original = coupling_loop.CoSimulation._reference_frames
    if scheme == "added-mass":
        coupling_loop.CoSimulation._reference_frames = added_mass_frames
    try:
        scenario = load_scenario("wind_plain_orbit", ["simulation.duration_s=60", *overrides])
        plan = choose_plan(scenario)
        co = build_simulation(plan, scenario.setup, host="jsbsim",
                              force_lag="ignore" if scheme == "plain" else "compensate")  # fmt: skip
        co.frames = "reference"
        start = time.perf_counter()
        result = co.run(scenario.setup.simulation.duration_s)
        wall = time.perf_counter() - start
    finally:
        coupling_loop.CoSimulation._reference_frames = original
    line = f"{scheme:>10}: {result.status} {result.message} ({wall:.1f} s)"
    if result.completed:
        line += f", drogue excursion {result.metrics()['drogue_altitude_excursion_m']:.3f} m"
    state = getattr(co, "added_mass_state", None)
    if state is not None:
        line += f", largest added mass {state['largest_kg']:.1f} kg"
    return line


def main() -> None:
    """Fly the three schemes and print one line each."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--heavy", action="store_true", help="10 kg drogue, 0.019 kg/m cable")
    parser.add_argument("--split", action="store_true", help="the split lumping (the scenario pins paper)")
    args = parser.parse_args()
    overrides = ["drogue.mass_kg=10", "cable.linear_density_kg_m=0.019"] if args.heavy else []
    if args.split:
        overrides.append("cable.lumping=split")
    print("wind_plain_orbit, JSBSim, 60 s,", " ".join(overrides) or "as shipped")
    for scheme in ("plain", "compensate", "added-mass"):
        print(fly(scheme, overrides), flush=True)


if __name__ == "__main__":
    main()
