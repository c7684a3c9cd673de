"""``kind = "equilibrium_transition"``: between two relative equilibria at the towplane's airspeed.

The drogue path is :func:`cosim.planning.paths.equilibrium_transition`; with ``fastest`` the
planner (:func:`cosim.planning.planner.fastest_transition`) chooses the duration, the fastest
feasible one under the towplane's limits times ``fastest_margin``. Flown as a flatness plan
(:func:`cosim.coupling.plan_kinds.transition.fly_plan`).
"""

from __future__ import annotations

from collections.abc import Callable

from cosim.coupling.path_run import PathPlan
from cosim.coupling.plan_kinds.transition import blend_of, fly_plan
from cosim.coupling.settings import FlightSetup
from cosim.planning import paths
from cosim.planning.commands import BLEND_NAMES, EquilibriumTransitionCommand
from cosim.planning.planner import fastest_transition

__all__ = ["FLIES_FLATNESS_PLAN", "drogue_path", "equilibrium_ends", "plan", "planner_choice"]

#: ``cosim run`` flies the flatness plan of the command.
FLIES_FLATNESS_PLAN = True


def planner_choice(
    command: EquilibriumTransitionCommand, setup: FlightSetup, *, log: Callable[[str], None] | None = None
) -> dict[str, object] | None:
    """The planner's transition duration when ``fastest`` is set (None otherwise).

    :func:`cosim.planning.planner.fastest_transition` finds the fastest feasible duration under
    the towplane's limits (every check of the plan's limit report); the duration flown is
    ``fastest_margin`` times that, so that the autopilot keeps some bank and airspeed in hand.
    """
    if not command.fastest:
        return None
    blend = BLEND_NAMES[command.blend]
    best = fastest_transition(
        setup.calm_cable_model(), setup.towplane.airspeed_m_s, command.from_radius_m, command.to_radius_m,
        setup.limits, towplane_altitude_m=setup.environment.altitude_m, blends=(blend,), checks="all",
    )  # fmt: skip
    margin = command.fastest_margin
    if log is not None:
        log(f"planner: fastest feasible {blend} transition {best.duration_s:.1f} s; flying {margin:g} x that")
    return {
        "blend": best.blend,
        "fastest_duration_s": best.duration_s,
        "infeasible_faster_duration_s": best.faster_duration_s,
        "faster_violates": best.faster_violated,
        "fastest_margin": margin,
        "flown_duration_s": margin * best.duration_s,
        "evaluations": best.evaluations,
    }


def drogue_path(
    command: EquilibriumTransitionCommand, setup: FlightSetup, *, duration_s: float | None = None
) -> paths.CircleTransition:
    """The transition between the two equilibria (checked above the ground)."""
    duration = command.duration_s if duration_s is None else float(duration_s)
    path = paths.equilibrium_transition(
        setup.calm_cable_model(), setup.towplane.airspeed_m_s, command.from_radius_m, command.to_radius_m,
        command.start_s, duration, blend_of(command), towplane_altitude_m=setup.environment.altitude_m,
    )  # fmt: skip
    setup.check_above_ground(min(path.start.altitude_m, path.end.altitude_m))
    return path


def plan(
    command: EquilibriumTransitionCommand, setup: FlightSetup, *, strict: bool = False,
    log: Callable[[str], None] | None = None,
) -> PathPlan:  # fmt: skip
    """The flatness plan of the transition, at the planner's duration when ``fastest`` is set."""
    choice = planner_choice(command, setup, log=log)
    duration = None if choice is None else float(choice["flown_duration_s"])
    path = drogue_path(command, setup, duration_s=duration)
    return fly_plan(path, setup, command.kind, strict=strict, log=log, planner=choice)


def equilibrium_ends(
    command: EquilibriumTransitionCommand, setup: FlightSetup
) -> tuple[dict[str, object], list[tuple[str, float, float | None]]]:
    """``cosim equilibrium`` of the transition: its two ends at the towplane's airspeed (no period)."""
    request: dict[str, object] = {
        "kind": "equilibrium_transition_ends", "airspeed_m_s": setup.towplane.airspeed_m_s,
        "from_radius_m": command.from_radius_m, "to_radius_m": command.to_radius_m,
    }  # fmt: skip
    return request, [("from", command.from_radius_m, None), ("to", command.to_radius_m, None)]
