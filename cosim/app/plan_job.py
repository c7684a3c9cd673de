"""``cosim plan``: from the scenario's drogue command to a verified, limit-checked towplane path.

Steps:

1. :func:`drogue_path` builds the drogue command (the flat output) from ``[path]``.
2. :func:`cosim.planning.flatness.invert` computes every node's motion, the tensions and the tow-point
   path on ``[0, simulation.duration_s]`` (whole periods for a circle) at ``simulation.plan_dt_s``.
3. :func:`cosim.planning.replay.replay` flies that tow-point path through the forward cable model from
   the plan's own initial cable state; the drogue's distance from the plan is the replay error.
4. :func:`cosim.planning.limits.check_limits` checks the towplane path against the ``[towplane]`` limits
   with the point-mass coordinated-flight model of :mod:`cosim.planning.limits` (the lift supplies the
   required specific force net of gravity, thrust along the air velocity and the tow force; the
   bank is the roll of that lift vector about the air velocity).

Files: ``towplane_path.csv``, ``drogue_path.csv``, ``initial_cable.csv``, ``plan.json`` and
``plan.png`` (top and side views; tension, bank and airspeed against time).
An infeasible plan (slack cable, a request the cable cannot follow, a towplane limit) is
reported with its times and margins; with ``strict`` it is an error (exit code 2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cosim.app.output import JobResult, prepare_output, safe_name, write_json
from cosim.app.path_commands import (
    BLEND_NAMES,
    CircleCommand,
    EquilibriumTransitionCommand,
    OrbitCommand,
    TransitionCommand,
    WindOrbitCommand,
)
from cosim.app.plots import plot_plan, plot_shape_comparison
from cosim.app.progress import log
from cosim.app.resources import MAX_REPLAY_LINK_STEPS, check_resources
from cosim.app.scenario import Scenario, calm_cable_model, check_above_ground
from cosim.app.wind_plan import perfect_circle_plan_job, uses_forward_fit, wind_orbit_plan_job
from cosim.coupling.runlog import write_table
from cosim.errors import InfeasibleError, InputError
from cosim.physics.cable.stepping import substeps
from cosim.physics.equilibrium import lumped_from_drogue
from cosim.planning import paths
from cosim.planning.flatness import cutoff_frequencies, invert
from cosim.planning.limits import check_limits, limits_from_scenario
from cosim.planning.planner import fastest_transition
from cosim.planning.replay import replay


@dataclass
class Plan:
    """A computed plan: the inverse, its replay and the towplane limit check."""

    path: Any
    trajectory: Any
    replay: Any
    limits: Any
    equilibrium_comparison: dict[str, Any] | None = None
    planner: dict[str, Any] | None = None

    @property
    def feasible(self) -> bool:
        """The cable can follow the command and the towplane path is inside its limits."""
        return bool(self.trajectory.feasibility.feasible and self.limits.feasible)


# --------------------------------------------------------------------------- the drogue command
def _equilibrium_drogue_altitude(scenario: Scenario, radius_m: float, period_s: float) -> float:
    """Drogue altitude of the calm-air relative equilibrium with this circle under the towplane."""
    omega = scenario.towplane.direction * 2 * math.pi / period_s
    return lumped_from_drogue(
        calm_cable_model(scenario), radius_m, omega, scenario.environment.altitude_m
    ).drogue_altitude_m


def drogue_path(scenario: Scenario, *, duration_s: float | None = None) -> paths.DroguePath:
    """The drogue command of ``[path]`` as a :class:`cosim.planning.paths.DroguePath`.

    `duration_s` replaces ``path.duration_s`` of a transition (the planner's choice, see
    :func:`fastest_duration`). The kinds and their keys are the commands of
    :mod:`cosim.app.path_commands`; a circle's or a transition end's altitude defaults to the drogue
    altitude of the calm-air relative equilibrium of that circle under the towplane altitude.
    """
    command = scenario.path
    direction = scenario.towplane.direction

    def circle(radius: float, period: float, altitude: float | None) -> paths.Circle:
        z = _equilibrium_drogue_altitude(scenario, radius, period) if altitude is None else altitude
        return paths.Circle(
            radius_m=radius,
            period_s=period,
            altitude_m=float(z),
            center_m=command.center_m,
            direction=direction,
        )

    if isinstance(command, CircleCommand):
        path = circle(command.radius_m, command.period_s, command.altitude_m)
        check_above_ground(scenario, path.altitude_m)
        return path
    if isinstance(command, OrbitCommand):
        raise InputError(
            f"{scenario.source}: path.kind '{command.kind}' is a towplane orbit, not a drogue command; "
            "`cosim plan` needs kind 'circle', 'transition' or 'equilibrium_transition'"
        )
    blend = _blend(command)
    duration = command.duration_s if duration_s is None else float(duration_s)
    if isinstance(command, EquilibriumTransitionCommand):
        path = paths.equilibrium_transition(
            calm_cable_model(scenario),
            scenario.towplane.airspeed_m_s,
            command.from_radius_m,
            command.to_radius_m,
            command.start_s,
            duration,
            blend,
            towplane_altitude_m=scenario.environment.altitude_m,
        )
    else:
        start = circle(command.from_radius_m, command.from_period_s, command.from_altitude_m)
        end = circle(command.to_radius_m, command.to_period_s, command.to_altitude_m)
        path = paths.CircleTransition(start, end, command.start_s, duration, blend)
    check_above_ground(scenario, min(path.start.altitude_m, path.end.altitude_m))
    return path


def _blend(command: TransitionCommand | EquilibriumTransitionCommand) -> paths.Blend:
    name = BLEND_NAMES[command.blend]
    if name == "smoothstep":
        return paths.make_blend(name, order=command.blend_order)
    return paths.make_blend(name)


def fastest_duration(scenario: Scenario) -> dict[str, Any] | None:
    """The planner's transition duration when ``path.fastest`` is set (None otherwise).

    :func:`cosim.planning.planner.fastest_transition` finds the fastest feasible duration under the
    ``[towplane]`` limits (every check of the plan's limit report); the duration flown is
    ``path.fastest_margin`` times that, so that the autopilot keeps some bank and airspeed in hand.
    """
    command = scenario.path
    if not (isinstance(command, EquilibriumTransitionCommand) and command.fastest):
        return None
    blend = BLEND_NAMES[command.blend]
    best = fastest_transition(
        calm_cable_model(scenario), scenario.towplane.airspeed_m_s, command.from_radius_m,
        command.to_radius_m, limits_from_scenario(scenario),
        towplane_altitude_m=scenario.environment.altitude_m, blends=(blend,), checks="all",
    )  # fmt: skip
    margin = command.fastest_margin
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


def plan_window(scenario: Scenario, path) -> tuple[float, float, float]:
    """(t0, t1, dt) of the plan: ``simulation.duration_s``, rounded up to whole periods for a circle."""
    dt = scenario.simulation.plan_dt_s
    duration = scenario.simulation.duration_s
    period = getattr(path, "period_s", None)
    if period:
        revolutions = max(1, math.ceil(duration / period - 1e-9))
        steps = int(round(revolutions * period / dt))
        dt = revolutions * period / steps  # whole periods on the grid: the periodic inverse applies
        return 0.0, revolutions * period - dt, dt
    return 0.0, duration, dt


# --------------------------------------------------------------------------- the plan
def make_plan(scenario: Scenario, *, replay_dt_s: float | None = None) -> Plan:
    """Invert, replay and limit-check the scenario's drogue command (no files written)."""
    planner = fastest_duration(scenario)
    path = drogue_path(scenario, duration_s=None if planner is None else planner["flown_duration_s"])
    model = scenario.cable_model()
    window = plan_window(scenario, path)
    log(
        f"plan: inverting {path.__class__.__name__} on {window[0]:g}..{window[1]:g} s at dt {window[2]:.4g} s"
    )
    trajectory = invert(path, model, window, towplane_altitude_m=scenario.environment.altitude_m)
    check_replay_cost(scenario, trajectory, model, replay_dt_s)
    log("plan: replaying the towplane path through the forward cable model")
    report = replay(trajectory, scenario.cable_model(), dt_s=replay_dt_s)
    limits = check_limits(
        trajectory.time_s, trajectory.tow_position_m, trajectory.tow_velocity_m_s,
        trajectory.tow_acceleration_m_s2, trajectory.force_on_towplane_N,
        limits=limits_from_scenario(scenario), wind=scenario.environment.wind,
        atmosphere=scenario.environment.atmosphere,
    )  # fmt: skip
    plan = Plan(path, trajectory, report, limits, planner=planner)
    plan.equilibrium_comparison = equilibrium_comparison(scenario, plan)
    return plan


def replay_rk4_steps(trajectory, model, dt_s: float | None = None) -> tuple[float, float, float]:
    """What the replay of a plan will cost: (RK4 steps, the cable's fastest rate [rad/s], tension [N]).

    The forward model sub-steps each replay step so that its RK4 stays stable at the fastest link
    cut-off 2 sqrt(tau/(m l)) (:mod:`cosim.physics.cable.stepping`); the largest planned tension
    of each link gives that rate.
    """
    dt = trajectory.dt_s if dt_s is None else float(dt_s)
    tau = np.nanmax(np.abs(np.asarray(trajectory.tensions_N, float)), axis=0)
    rates = cutoff_frequencies(model, np.where(np.isfinite(tau), tau, 0.0))
    worst = int(np.argmax(rates))
    steps = (trajectory.time_s[-1] - trajectory.time_s[0]) / dt
    return steps * substeps(dt, float(rates[worst])), float(rates[worst]), float(tau[worst])


def check_replay_cost(scenario: Scenario, trajectory, model, dt_s: float | None = None) -> None:
    """Refuse a replay of more than :data:`cosim.app.resources.MAX_REPLAY_LINK_STEPS` (RK4 steps times links).

    :func:`cosim.app.resources.check_resources` refused what the hanging cable's stiffness already
    rules out; this check uses the plan's own tensions.

    Raises
    ------
    InputError
        With the estimate and the tension that makes the cable this stiff.
    """
    steps, rate, tension = replay_rk4_steps(trajectory, model, dt_s)
    if steps * model.links > MAX_REPLAY_LINK_STEPS:
        raise InputError(
            f"{scenario.source}: the plan's tensions (up to {tension:.3g} N) make the cable stiff "
            f"({rate:.3g} rad/s): replaying it would take {steps:.3g} RK4 steps of {model.links} links, "
            f"more than {MAX_REPLAY_LINK_STEPS:.0e} link-steps; the request is beyond what this cable can do"
        )


def equilibrium_comparison(scenario: Scenario, plan: Plan) -> dict[str, Any] | None:
    """Paper Figure 2: the inverse of a calm-air drogue circle against the equilibrium solver.

    Compares every node at the plan's first time with the lumped relative equilibrium of the
    same drogue circle (:func:`cosim.physics.equilibrium.lumped_from_drogue`, an independent solver of
    the same model). None for other commands.
    """
    path = plan.path
    if scenario.path.kind != "circle" or not scenario.environment.wind.is_calm or path.center_m != (0.0, 0.0):
        return None
    omega = path.direction * 2 * math.pi / path.period_s
    eq = lumped_from_drogue(calm_cable_model(scenario), path.radius_m, omega, scenario.environment.altitude_m)
    top_p, _, _, q, _ = eq.inertial_state(float(plan.trajectory.time_s[0]), path.phase_rad)
    chain = np.vstack([top_p[None, :], q])
    inverse = plan.trajectory.positions_m[0]
    error = np.linalg.norm(inverse - chain, axis=1)
    tow_radius = float(np.mean(np.hypot(*plan.trajectory.tow_position_m[:, :2].T)))
    return {
        "equilibrium_towplane_radius_m": eq.towplane_radius_m,
        "plan_towplane_radius_m": tow_radius,
        "towplane_radius_difference_m": tow_radius - eq.towplane_radius_m,
        "node_error_max_m": float(error.max()),
        "node_error_relative_to_length": float(error.max() / scenario.cable.length_m),
        "equilibrium_shape_m": chain,
    }


def plan_summary(scenario: Scenario, plan: Plan) -> dict[str, Any]:
    """The ``plan.json`` object."""
    traj = plan.trajectory
    lim = plan.limits.to_dict()
    state = plan.limits.state
    bank_deg = np.degrees(state.bank_rad)
    summary: dict[str, Any] = {
        "scenario": scenario.name,
        "source": scenario.source,
        "status": "feasible" if plan.feasible else "infeasible",
        "path": {**plan.path.to_dict(), "kind": scenario.path.kind},
        "replay_error_max_m": plan.replay.error_max_m,
        "replay_error_rms_m": plan.replay.error_rms_m,
        "request_deviation_max_m": traj.feasibility.request_deviation_max_m,
        "min_tension_N": traj.feasibility.min_tension_N,
        "max_tension_N": traj.feasibility.max_tension_N,
        "airspeed_range_m_s": [float(np.min(state.airspeed_m_s)), float(np.max(state.airspeed_m_s))],
        "bank_range_deg": [float(np.min(bank_deg)), float(np.max(bank_deg))],
        "max_bank_deg": lim["max_bank_deg"],
        "min_airspeed_m_s": lim["min_airspeed_m_s"],
        "max_airspeed_m_s": lim["max_airspeed_m_s"],
        "towplane_altitude_range_m": [
            float(traj.tow_position_m[:, 2].min()),
            float(traj.tow_position_m[:, 2].max()),
        ],
        "cable_feasible": traj.feasibility.feasible,
        "limits_feasible": plan.limits.feasible,
        "violated_limits": plan.limits.violated,
        "cable_violations": [v.to_dict() for v in traj.feasibility.violations],
        "limits": lim["checks"],
        "inverse": traj.to_dict(),
        "replay": plan.replay.to_dict(),
        "bank_model": "point-mass coordinated flight (cosim.planning.limits): "
        "lift = m a - m g - thrust - F_tow, thrust along the air velocity, "
        "bank = roll of the lift about the air velocity",
    }
    if plan.planner is not None:
        summary["planner"] = plan.planner
    if plan.equilibrium_comparison is not None:
        summary["equilibrium_comparison"] = {
            k: v for k, v in plan.equilibrium_comparison.items() if k != "equilibrium_shape_m"
        }
    return summary


def infeasibility_line(plan: Plan) -> str:
    """One line saying why a plan is infeasible, with times and margins."""
    parts = [str(v) for v in plan.trajectory.feasibility.violations[:3]]
    for name in plan.limits.violated[:4]:
        c = plan.limits.checks[name]
        parts.append(
            f"{name} worst {c.worst_value:.4g} (margin {c.worst_margin:.3g}) at t={c.worst_time_s:.2f} s"
        )
    return "plan infeasible: " + "; ".join(parts)


def write_plan_files(directory: Path, plan: Plan, summary: dict[str, Any]) -> dict[str, str]:
    """Write the CSV tables, ``plan.json`` and the figure; returns their paths."""
    directory.mkdir(parents=True, exist_ok=True)
    traj = plan.trajectory
    files = {
        name: str(write_table(directory / f"{name}.csv", table))
        for name, table in (
            ("towplane_path", traj.towplane_table()),
            ("drogue_path", traj.drogue_table()),
            ("initial_cable", traj.initial_cable_table()),
        )
    }
    files["plot"] = str(plot_plan(plan, directory / "plan.png", title=summary["scenario"]))
    if plan.equilibrium_comparison is not None:

        files["equilibrium_comparison"] = str(
            plot_shape_comparison(
                plan.trajectory.positions_m[0],
                plan.equilibrium_comparison["equilibrium_shape_m"],
                directory / "shape_vs_equilibrium.png",
                title=f"{summary['scenario']}: flatness inverse vs relative equilibrium (paper Fig. 2)",
            )
        )
    summary = dict(summary, files=files)
    write_json(directory / "plan.json", summary)
    files["summary"] = str(directory / "plan.json")
    return files


def plan_job(scenario: Scenario, *, output: Path | None = None, strict: bool = False):
    """The ``cosim plan`` job: check the output directory and the resources, plan, verify, check, write.

    Wind orbits and drogue circles in wind have their own jobs (:mod:`cosim.app.wind_plan`).
    """
    if isinstance(scenario.path, WindOrbitCommand):
        return wind_orbit_plan_job(scenario, output=output, strict=strict)
    if uses_forward_fit(scenario):
        return perfect_circle_plan_job(scenario, drogue_path(scenario), output=output, strict=strict)
    check_resources(scenario, "plan")
    default = Path("runs") / safe_name(scenario.name) / "plan"
    directory = prepare_output(Path(output) if output is not None else default)
    plan = make_plan(scenario)
    summary = plan_summary(scenario, plan)
    summary["files"] = write_plan_files(directory, plan, summary)
    log(f"plan: wrote {directory}")
    if not plan.feasible:
        line = infeasibility_line(plan)
        if strict:
            raise InfeasibleError(line)
        log(line)
    return JobResult(summary, plan_text(summary))


def plan_text(summary: dict[str, Any]) -> str:
    """Human-readable plan report."""
    lo, hi = summary["airspeed_range_m_s"]
    blo, bhi = summary["bank_range_deg"]
    lines = [
        f"plan {summary['scenario']}: {summary['status']}",
        f"  replay error (drogue)   max {summary['replay_error_max_m']:.3g} m, "
        f"rms {summary['replay_error_rms_m']:.3g} m",
        f"  request deviation       max {summary['request_deviation_max_m']:.3g} m",
        f"  tension                 {summary['min_tension_N']:.1f} .. {summary['max_tension_N']:.1f} N",
        f"  towplane airspeed       {lo:.1f} .. {hi:.1f} m/s",
        f"  towplane bank           {blo:.1f} .. {bhi:.1f} deg",
    ]
    if summary["violated_limits"]:
        lines.append(f"  violated limits         {', '.join(summary['violated_limits'])}")
    for v in summary["cable_violations"][:5]:
        lines.append(
            f"  cable: {v['kind']} on link {v['link']}, worst {v['worst']:.4g}, spans {v['spans_s'][:3]}"
        )
    return "\n".join(lines)
