"""``kind = "orbit"``: the towplane's nominal ``[towplane]`` orbit, optionally tilted (paper Figure 5).

The cable starts in the equilibrium of that orbit with the smallest stable drogue radius
(:func:`cosim.planning.periodic_plan.nominal_equilibrium`, calm air); in wind the orbit is timed
by ``timing`` and started in its periodic state. Not a drogue command: ``cosim plan`` refuses it.
"""

from __future__ import annotations

from collections.abc import Callable

from cosim.coupling.orbit_run import orbit_run_plan
from cosim.coupling.run_plan import RunPlan
from cosim.coupling.settings import FlightSetup
from cosim.physics.equilibrium import RelativeEquilibrium
from cosim.planning.commands import OrbitCommand
from cosim.planning.periodic_plan import nominal_equilibrium

__all__ = ["nominal", "plan"]


def nominal(setup: FlightSetup) -> tuple[RelativeEquilibrium, str]:
    """The calm equilibrium of the set-up's nominal orbit and a line saying which orbit it is."""
    tp = setup.towplane
    sol = nominal_equilibrium(
        setup.calm_cable_model(), tp.airspeed_m_s, tp.orbit_radius_m, setup.environment.altitude_m,
        tp.direction, source=setup.source,
    )  # fmt: skip
    return sol, f"[towplane] orbit {tp.orbit_radius_m:g} m at {tp.airspeed_m_s:g} m/s"


def plan(
    command: OrbitCommand,
    setup: FlightSetup,
    *,
    strict: bool = False,
    log: Callable[[str], None] | None = None,
) -> RunPlan:
    """The nominal orbit (module docstring)."""
    sol, source = nominal(setup)
    return orbit_run_plan(
        setup, sol, source, command.center_m, tilt_amplitude_m=command.tilt_amplitude_m,
        tilt_phase_rad=command.tilt_phase_rad, timing=command.timing, log=log,
    )  # fmt: skip
