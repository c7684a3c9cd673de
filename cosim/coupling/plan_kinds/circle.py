"""``kind = "circle"``: the drogue on a horizontal circle (paper Figures 1-2).

``cosim run`` flies the towplane orbit of the lumped relative equilibrium for that drogue circle
(:func:`cosim.physics.equilibrium.lumped_from_drogue`, calm air): the flatness inverse of a
circular drogue path *is* that equilibrium, so planning it would give the same circle. In wind
that orbit is flown airspeed-held, started in its periodic state. ``cosim plan`` inverts the
circle (calm air) or fits it through the forward model (wind, paper Fig. 7).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from cosim.coupling.orbit_run import orbit_run_plan
from cosim.coupling.run_plan import RunPlan
from cosim.coupling.settings import FlightSetup
from cosim.physics.equilibrium import lumped_from_drogue
from cosim.planning import paths
from cosim.planning.commands import CircleCommand
from cosim.planning.plan import Plan

__all__ = [
    "drogue_circle", "drogue_path", "equilibrium_drogue_altitude", "plan", "plan_check", "plan_method",
    "target_problem",
]  # fmt: skip


def equilibrium_drogue_altitude(setup: FlightSetup, radius_m: float, period_s: float) -> float:
    """Drogue altitude of the calm-air relative equilibrium with this circle under the towplane."""
    omega = setup.towplane.direction * 2 * math.pi / period_s
    return lumped_from_drogue(
        setup.calm_cable_model(), radius_m, omega, setup.environment.altitude_m
    ).drogue_altitude_m


def drogue_circle(
    setup: FlightSetup, radius_m: float, period_s: float, altitude_m: float | None,
    center_m: tuple[float, float],
) -> paths.Circle:  # fmt: skip
    """A drogue circle; its altitude defaults to that of the calm equilibrium under the towplane."""
    z = equilibrium_drogue_altitude(setup, radius_m, period_s) if altitude_m is None else altitude_m
    return paths.Circle(
        radius_m=radius_m, period_s=period_s, altitude_m=float(z), center_m=center_m,
        direction=setup.towplane.direction,
    )  # fmt: skip


def drogue_path(
    command: CircleCommand, setup: FlightSetup, *, duration_s: float | None = None
) -> paths.Circle:
    """The drogue circle of the command (checked above the ground)."""
    path = drogue_circle(setup, command.radius_m, command.period_s, command.altitude_m, command.center_m)
    setup.check_above_ground(path.altitude_m)
    return path


def plan_method(command: CircleCommand, setup: FlightSetup) -> str:
    """The flatness inverse, or the forward-model fit (``method``; ``"auto"``: the fit in wind)."""
    if command.method == "auto":
        return "flatness" if setup.environment.wind.is_calm else "forward_fit"
    return command.method


def target_problem(command: CircleCommand) -> None:
    """A drogue circle can be held over a target (its orbit is moved: :meth:`OrbitPlan.on_target`)."""
    return None


def plan(
    command: CircleCommand,
    setup: FlightSetup,
    *,
    strict: bool = False,
    log: Callable[[str], None] | None = None,
) -> RunPlan:
    """The towplane orbit of the drogue circle's equilibrium (module docstring)."""
    radius, period = command.radius_m, command.period_s
    omega = setup.towplane.direction * 2 * math.pi / period
    sol = lumped_from_drogue(setup.calm_cable_model(), radius, omega, setup.environment.altitude_m)
    source = f"lumped equilibrium for the drogue circle r = {radius:g} m, T = {period:g} s"
    return orbit_run_plan(setup, sol, source, command.center_m, log=log)


def plan_check(plan: Plan, setup: FlightSetup) -> dict[str, object] | None:
    """Paper Figure 2: the inverse of a calm-air drogue circle against the equilibrium solver.

    Compares every node at the plan's first time with the lumped relative equilibrium of the
    same drogue circle (:func:`cosim.physics.equilibrium.lumped_from_drogue`, an independent solver
    of the same model). None in wind or off the origin.
    """
    path = plan.path
    if not setup.environment.wind.is_calm or path.center_m != (0.0, 0.0):
        return None
    omega = path.direction * 2 * math.pi / path.period_s
    sol = lumped_from_drogue(setup.calm_cable_model(), path.radius_m, omega, setup.environment.altitude_m)
    top_p, _, _, q, _ = sol.inertial_state(float(plan.trajectory.time_s[0]), path.phase_rad)
    chain = np.vstack([top_p[None, :], q])
    error = np.linalg.norm(plan.trajectory.positions_m[0] - chain, axis=1)
    tow_radius = float(np.mean(np.hypot(*plan.trajectory.tow_position_m[:, :2].T)))
    return {
        "equilibrium_towplane_radius_m": sol.towplane_radius_m,
        "plan_towplane_radius_m": tow_radius,
        "towplane_radius_difference_m": tow_radius - sol.towplane_radius_m,
        "node_error_max_m": float(error.max()),
        "node_error_relative_to_length": float(error.max() / setup.cable.length_m),
        "equilibrium_shape_m": chain,
    }
