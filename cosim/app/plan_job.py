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

from pathlib import Path
from typing import Any

from cosim.app.discretisation import describe
from cosim.app.output import FolderLock, JobResult, prepare_output, safe_name, write_json
from cosim.app.plots import plot_plan, plot_shape_comparison
from cosim.app.progress import log
from cosim.app.resources import check_resources
from cosim.app.scenario import Scenario, cable_discretisation, warn_discretisation
from cosim.app.wind_plan import perfect_circle_plan_job, wind_orbit_plan_job
from cosim.coupling.plan_kinds import kind_module, plan_method
from cosim.coupling.plan_kinds.transition import plan_of
from cosim.coupling.plan_record import setup_record
from cosim.coupling.runlog import write_table
from cosim.errors import InputError, refuse_or_warn
from cosim.planning import paths
from cosim.planning.plan import Plan

__all__ = [
    "Plan", "drogue_path", "make_plan", "plan_job", "plan_summary", "plan_text", "write_plan_files",
]  # fmt: skip


# --------------------------------------------------------------------------- the drogue command
def drogue_path(scenario: Scenario, *, duration_s: float | None = None) -> paths.DroguePath:
    """The drogue command of ``[path]`` as a :class:`cosim.planning.paths.DroguePath`.

    `duration_s` replaces ``path.duration_s`` of a transition (the planner's choice). The kind's
    module (:mod:`cosim.coupling.plan_kinds`) builds it; a circle's or a transition end's altitude
    defaults to the drogue altitude of the calm-air relative equilibrium of that circle under the
    towplane altitude.

    Raises
    ------
    InputError
        For a kind that is not a drogue command (a towplane orbit).
    """
    command = scenario.path
    module = kind_module(command.kind)
    build = getattr(module, "drogue_path", None)
    if build is None:
        raise InputError(
            f"{scenario.source}: path.kind '{command.kind}' is a towplane orbit, not a drogue command; "
            "`cosim plan` needs kind 'circle', 'transition' or 'equilibrium_transition'"
        )
    return build(command, scenario.setup.for_planning(), duration_s=duration_s)


# --------------------------------------------------------------------------- the plan
def make_plan(scenario: Scenario, *, replay_dt_s: float | None = None) -> Plan:
    """Invert, replay and limit-check the scenario's drogue command (no files written).

    The pipeline is :func:`cosim.planning.plan.make_plan`, on the scenario's typed objects; the
    planner chooses the duration where the kind asks it to (``planner_choice``), and the kind's own
    check (``plan_check``: paper Figure 2 for a calm-air circle) is added.
    """
    setup = scenario.setup.for_planning()
    module = kind_module(scenario.path.kind)
    choose = getattr(module, "planner_choice", None)
    planner = None if choose is None else choose(scenario.path, setup, log=log)
    path = drogue_path(scenario, duration_s=None if planner is None else float(planner["flown_duration_s"]))
    plan = plan_of(path, setup, replay_dt_s=replay_dt_s, log=log)
    plan.planner = planner
    check = getattr(module, "plan_check", None)
    plan.equilibrium_comparison = None if check is None else check(plan, setup)
    return plan


def plan_summary(scenario: Scenario, plan: Plan) -> dict[str, Any]:
    """The ``plan.json`` object."""
    traj = plan.trajectory
    lim = plan.limits.to_dict()
    facts = plan.facts()
    summary: dict[str, Any] = {
        "scenario": scenario.name,
        "source": scenario.source,
        "status": facts["status"],
        "path": {**plan.path.to_dict(), "kind": scenario.path.kind},
        "replay_error_max_m": facts["replay_error_max_m"],
        "replay_error_rms_m": facts["replay_error_rms_m"],
        "request_deviation_max_m": facts["request_deviation_max_m"],
        "min_tension_N": traj.feasibility.min_tension_N,
        "max_tension_N": traj.feasibility.max_tension_N,
        "airspeed_range_m_s": facts["airspeed_range_m_s"],
        "bank_range_deg": facts["bank_range_deg"],
        "max_bank_deg": lim["max_bank_deg"],
        "min_airspeed_m_s": lim["min_airspeed_m_s"],
        "max_airspeed_m_s": lim["max_airspeed_m_s"],
        "towplane_altitude_range_m": [
            float(traj.tow_position_m[:, 2].min()),
            float(traj.tow_position_m[:, 2].max()),
        ],
        "cable_feasible": traj.feasibility.feasible,
        "limits_feasible": plan.limits.feasible,
        "violated_limits": facts["violated_limits"],
        "cable_violations": [v.to_dict() for v in traj.feasibility.violations],
        "limits": lim["checks"],
        "inverse": traj.to_dict(),
        "replay": plan.replay.to_dict(),
        "setup": setup_record(scenario.setup.for_planning()),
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
    """One line saying why a plan is infeasible (:meth:`cosim.planning.plan.Plan.infeasibility_line`)."""
    return plan.infeasibility_line()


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


def plan_job(scenario: Scenario, *, output: Path | None = None, strict: bool = False) -> JobResult:
    """The ``cosim plan`` job: check the output directory and the resources, plan, verify, check, write.

    How a kind is planned is its module's ``plan_method`` (:func:`cosim.coupling.plan_kinds.plan_method`):
    the flatness inverse here, or one of the wind jobs of :mod:`cosim.app.wind_plan`.
    """
    method = plan_method(scenario.path.kind, scenario.path, scenario.setup)
    circle = drogue_path(scenario) if method in (None, "forward_fit") else None  # refuses a towplane orbit
    check_resources(scenario, "plan")
    if scenario.drogue_target_m is not None:  # the target moves the path flown, not the plan's
        log("plan: note: drogue.target_m is placed by cosim run; this plan is about the path's own centre")
    default = Path("runs") / safe_name(scenario.name) / "plan"
    directory = prepare_output(Path(output) if output is not None else default)
    found = cable_discretisation(scenario)  # its warning after the job's refusals (one line each)
    discretisation = found.payload()
    with FolderLock(directory, "plan"):
        if method in ("wind_orbit", "forward_fit"):
            if method == "wind_orbit":
                result = wind_orbit_plan_job(scenario, output=directory, strict=strict)
            else:
                result = perfect_circle_plan_job(scenario, circle, output=directory, strict=strict)
            result.payload["cable_discretisation"] = discretisation
            result.text += f"\n  cable                   {describe(discretisation)}"
            warn_discretisation(found)
            return result
        plan = make_plan(scenario)
        summary = plan_summary(scenario, plan)
        summary["cable_discretisation"] = discretisation
        summary["files"] = write_plan_files(directory, plan, summary)
    log(f"plan: wrote {directory}")
    if not plan.feasible:
        refuse_or_warn(plan.infeasibility_line(), strict, log)
    warn_discretisation(found)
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
    if "cable_discretisation" in summary:
        lines.append(f"  cable                   {describe(summary['cable_discretisation'])}")
    return "\n".join(lines)
