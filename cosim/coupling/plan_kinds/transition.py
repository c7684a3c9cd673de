"""``kind = "transition"``: from one drogue circle to another, blended in radius, rate and altitude.

``cosim run`` flies the flatness plan of the drogue command (:func:`fly_plan`:
:func:`cosim.planning.plan.make_plan`, inverse, replay and limit check), in the autopilot's path
mode. An infeasible plan is flown anyway (the autopilot clips bank and airspeed) unless `strict`.
"""

from __future__ import annotations

from collections.abc import Callable

from cosim.coupling.path_run import PathPlan
from cosim.coupling.plan_kinds.circle import drogue_circle
from cosim.coupling.settings import FlightSetup
from cosim.errors import refuse_or_warn
from cosim.planning import paths
from cosim.planning.commands import BLEND_NAMES, EquilibriumTransitionCommand, TransitionCommand
from cosim.planning.plan import Plan, check_replay_cost, make_plan, plan_window

__all__ = [
    "FLIES_FLATNESS_PLAN",
    "blend_of",
    "drogue_path",
    "equilibrium_ends",
    "fly_plan",
    "plan",
    "plan_of",
]

#: ``cosim run`` flies the flatness plan of the command.
FLIES_FLATNESS_PLAN = True


def blend_of(command: TransitionCommand | EquilibriumTransitionCommand) -> paths.Blend:
    """The command's blend (:func:`cosim.planning.paths.make_blend`)."""
    name = BLEND_NAMES[command.blend]
    if name == "smoothstep":
        return paths.make_blend(name, order=command.blend_order)
    return paths.make_blend(name)


def drogue_path(
    command: TransitionCommand, setup: FlightSetup, *, duration_s: float | None = None
) -> paths.CircleTransition:
    """The two drogue circles and the blend between them (checked above the ground)."""
    duration = command.duration_s if duration_s is None else float(duration_s)
    start = drogue_circle(setup, command.from_radius_m, command.from_period_s, command.from_altitude_m,
                          command.center_m)  # fmt: skip
    end = drogue_circle(
        setup, command.to_radius_m, command.to_period_s, command.to_altitude_m, command.center_m
    )
    path = paths.CircleTransition(start, end, command.start_s, duration, blend_of(command))
    setup.check_above_ground(min(path.start.altitude_m, path.end.altitude_m))
    return path


def plan_of(
    path: paths.DroguePath, setup: FlightSetup, *, replay_dt_s: float | None = None,
    log: Callable[[str], None] | None = None,
) -> Plan:  # fmt: skip
    """The flatness plan of a drogue path under the set-up's limits, over its simulation window."""
    sim = setup.simulation
    model = setup.cable_model()
    return make_plan(
        path, model, setup.limits, plan_window(path, sim.duration_s, sim.plan_dt_s),
        towplane_altitude_m=setup.environment.altitude_m, aircraft=setup.aircraft,
        replay_model=setup.cable_model(),
        replay_dt_s=replay_dt_s, log=log,
        before_replay=lambda traj: check_replay_cost(traj, model, replay_dt_s, source=setup.source),
    )  # fmt: skip


def fly_plan(
    path: paths.DroguePath, setup: FlightSetup, kind: str, *, strict: bool = False,
    log: Callable[[str], None] | None = None, planner: dict[str, object] | None = None,
) -> PathPlan:  # fmt: skip
    """The flatness plan of `path` as a run plan, checked (refused under `strict` if infeasible)."""
    plan = plan_of(path, setup, log=log)
    plan.planner = planner
    if not plan.feasible:
        refuse_or_warn(plan.infeasibility_line(), strict, log, going_on="; flying it anyway")
    assert plan.replay is not None
    source = f"flatness plan of the drogue {kind} (replay error {plan.replay.error_max_m:.2g} m)"
    return PathPlan(plan.trajectory.planned_path(), setup.towplane.direction, source, plan, plan.facts())


def plan(
    command: TransitionCommand, setup: FlightSetup, *, strict: bool = False,
    log: Callable[[str], None] | None = None,
) -> PathPlan:  # fmt: skip
    """The flatness plan of the transition (module docstring)."""
    return fly_plan(drogue_path(command, setup), setup, command.kind, strict=strict, log=log)


def equilibrium_ends(
    command: TransitionCommand, setup: FlightSetup
) -> tuple[dict[str, object], list[tuple[str, float, float | None]]]:
    """``cosim equilibrium`` of a transition: the request and its two ends (name, drogue radius, period)."""
    request: dict[str, object] = {
        "kind": "transition_ends", "from_radius_m": command.from_radius_m,
        "from_period_s": command.from_period_s, "to_radius_m": command.to_radius_m,
        "to_period_s": command.to_period_s,
    }  # fmt: skip
    ends = [
        ("from", command.from_radius_m, command.from_period_s),
        ("to", command.to_radius_m, command.to_period_s),
    ]
    return request, ends
