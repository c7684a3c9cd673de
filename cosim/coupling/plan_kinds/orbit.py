"""``kind = "orbit"``: the towplane's nominal ``[towplane]`` orbit, optionally tilted (paper Figure 5).

The cable starts in the equilibrium of that orbit with the smallest stable drogue radius
(:func:`cosim.planning.periodic_plan.nominal_equilibrium`, calm air); in wind the orbit is timed
by ``timing`` and started in its periodic state. Not a drogue command: ``cosim plan`` refuses it.

With ``[towplane] orbit = "tightest"`` the radius is not ``orbit_radius_m`` but the tightest
plain orbit whose limit check, on its periodic state in the wind (its equilibrium in calm air),
keeps inside the towplane's limits less the flying margins
(:func:`cosim.planning.tightest_orbit.tightest_radius`); when no orbit fits, the run is refused
(:class:`cosim.errors.InfeasibleError`, exit code 2) naming the limit that forbids it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

from cosim.coupling.orbit_run import OrbitPlan, orbit_run_plan
from cosim.coupling.periodic_run import PeriodicRun
from cosim.coupling.run_plan import RunPlan
from cosim.coupling.settings import FlightSetup
from cosim.errors import InfeasibleError
from cosim.physics.equilibrium import RelativeEquilibrium
from cosim.planning.commands import OrbitCommand
from cosim.planning.limits import LimitsReport
from cosim.planning.orbit_limits import orbit_limits
from cosim.planning.periodic_plan import nominal_equilibrium
from cosim.planning.tightest_orbit import TightestOrbit, calm_radius, flying_limits, tightest_radius

__all__ = ["nominal", "plan", "target_problem", "tightest"]


def nominal(setup: FlightSetup) -> tuple[RelativeEquilibrium, str]:
    """The calm equilibrium of the set-up's nominal orbit and a line saying which orbit it is."""
    tp = setup.towplane
    sol = nominal_equilibrium(
        setup.calm_cable_model(), tp.airspeed_m_s, tp.orbit_radius_m, setup.environment.altitude_m,
        tp.direction, source=setup.source,
    )  # fmt: skip
    return sol, f"[towplane] orbit {tp.orbit_radius_m:g} m at {tp.airspeed_m_s:g} m/s"


def tightest(
    command: OrbitCommand, setup: FlightSetup, *, log: Callable[[str], None] | None = None
) -> tuple[OrbitPlan | PeriodicRun | None, TightestOrbit]:
    """The tightest plain orbit within the limits (module docstring) and the search's answer.

    The plan is None when no orbit fits.
    """
    tp, env = setup.towplane, setup.environment
    limits = flying_limits(setup.limits, setup.aircraft)
    calm = setup.calm_cable_model()
    altitude, speed = env.altitude_m, tp.airspeed_m_s
    start = calm_radius(speed, limits.max_bank_rad)
    reference = nominal_equilibrium(calm, speed, start, altitude, tp.direction, source=setup.source)

    def predict(radius_m: float) -> LimitsReport:
        return orbit_limits(
            reference, radius_m=radius_m, airspeed_m_s=speed, altitude_m=altitude, direction=tp.direction,
            limits=limits, wind=env.wind, atmosphere=env.atmosphere, aircraft=setup.aircraft,
        )  # fmt: skip

    plans: dict[float, OrbitPlan | PeriodicRun] = {}

    def exact(radius_m: float) -> LimitsReport:
        sol = nominal_equilibrium(calm, speed, radius_m, altitude, tp.direction, source=setup.source)
        source = f"tightest orbit within the limits, {radius_m:.1f} m at {speed:g} m/s"
        plans[radius_m] = orbit_run_plan(setup, sol, source, command.center_m, timing="airspeed", log=log)
        return plans[radius_m].limits_report(setup, limits)

    answer = tightest_radius(exact, predict, start, log=log)
    if not answer.feasible:
        return None, answer
    chosen = dataclasses.replace(plans[answer.radius_m], choice=answer.to_dict())
    return chosen, answer


def target_problem(command: OrbitCommand) -> None:
    """A plain orbit can be moved over a target, tilted or not, nominal or tightest."""
    return None


def plan(
    command: OrbitCommand,
    setup: FlightSetup,
    *,
    strict: bool = False,
    log: Callable[[str], None] | None = None,
) -> RunPlan:
    """The nominal orbit, or the tightest one within the limits (module docstring)."""
    if setup.towplane.orbit == "tightest":
        chosen, answer = tightest(command, setup, log=log)
        line = answer.line(setup.towplane.airspeed_m_s)
        if chosen is None:
            raise InfeasibleError(f"{setup.where('towplane.orbit', 'towplane.airspeed_m_s')}: {line}")
        if log is not None:
            log(line)
        return chosen
    sol, source = nominal(setup)
    return orbit_run_plan(
        setup, sol, source, command.center_m, tilt_amplitude_m=command.tilt_amplitude_m,
        tilt_phase_rad=command.tilt_phase_rad, timing=command.timing, log=log,
    )  # fmt: skip
