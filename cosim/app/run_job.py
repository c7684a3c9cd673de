"""The ``cosim run`` job: choose what to fly, start in the coupled equilibrium, co-simulate, write.

What the towplane flies is the run plan of the ``[path] kind``, found in the registry
:mod:`cosim.coupling.plan_kinds` (one module per kind: ``circle`` and ``orbit`` fly a towplane
orbit from its relative equilibrium, or a periodic path in wind started settled; ``transition``
and ``equilibrium_transition`` the flatness planner's tow-point path; ``wind_orbit`` the optimised
wind orbit; ``run_job(plan_dir=...)``, i.e. ``cosim run --plan DIR``, the plan folder of an earlier
``cosim plan``). The simulation is built from typed objects (:func:`cosim.coupling.build.
build_simulation`): the JSBSim towplane trimmed with its hitch on the plan's start state, its
autopilot designed there, the cable starting in that state. This module maps the scenario to
those objects, flies, writes and draws.

Hosts: ``"jsbsim"`` (the JSBSim towplane and its autopilot, the default) or ``"prescribed"`` (the
tow point moved exactly along the plan: the cable-only check). ``"auto"`` is JSBSim.

Files: ``timeseries.csv``, ``cable_shapes.csv``, ``summary.json``, the figures, and the plan flown
(``towplane_path.csv``, ``drogue_path.csv``; for an orbit, one revolution of its equilibrium).
The summary reports the tow point's tracking against the plan and the drogue's deviation from
its planned path, and flags a drogue circle that has not settled or is poorly fitted
(:mod:`cosim.app.run_report`).

Exit codes: 0 for a completed run; 1 for a run that stopped early (slack cable, NaN, stall,
ground contact, autopilot saturation); 130 when interrupted. A stopped run still writes every
file, with the data up to the stop, and its ``status`` and ``message`` in ``summary.json``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

from cosim.app.output import FolderLock, JobResult, prepare_output, safe_name, write_json
from cosim.app.plots import RunFigureContext, plot_run
from cosim.app.progress import Progress
from cosim.app.progress import log as say
from cosim.app.resources import check_resources
from cosim.app.run_report import (
    SUMMARY_KEYS,
    flown_limits,
    interrupted_message,
    limits_line,
    limits_payload,
    summary_text,
)
from cosim.app.scenario import Scenario, reported_discretisation
from cosim.app.wind_plots import plot_drogue_height, plot_drogue_target, plot_wind_switch
from cosim.coupling.build import build_simulation as build_from_setup
from cosim.coupling.build import fly
from cosim.coupling.loop import CoSimulation, RunResult
from cosim.coupling.metrics import target_report
from cosim.coupling.orbit_run import OrbitPlan
from cosim.coupling.path_run import PathPlan
from cosim.coupling.plan_kinds import make_run_plan
from cosim.coupling.run_plan import RunPlan
from cosim.coupling.runlog import RunLog, write_table
from cosim.coupling.status import RunStatus
from cosim.errors import EXIT_INTERRUPTED, refuse_or_warn
from cosim.physics.storage import check_cache_directory
from cosim.planning.limits import LimitsReport
from cosim.planning.planned_path import PlannedPath

__all__ = [
    "EXIT_INTERRUPTED", "OrbitPlan", "PathPlan", "RunPlan", "build_simulation", "choose_plan", "flown_plan",
    "orbit_limits_report", "plan_orbit", "run_job", "run_scenario",
]  # fmt: skip

#: The keys that set an orbit's limits, named when it exceeds them.
_ORBIT_KEYS = ("path.radius_m", "path.period_s") + tuple(
    f"towplane.{k}" for k in ("airspeed_m_s", "orbit_radius_m", "max_bank_deg", "min_airspeed_m_s",
                              "max_airspeed_m_s", "max_acceleration_m_s2", "max_climb_rate_m_s")
)  # fmt: skip


def choose_plan(scenario: Scenario, *, strict: bool = False, plan_dir: Path | None = None) -> RunPlan:
    """The run plan of the scenario's path kind (:mod:`cosim.coupling.plan_kinds`), or of a plan folder."""
    if plan_dir is not None:
        return make_run_plan("plan_folder", Path(plan_dir), scenario.setup, strict=strict, log=say)
    return make_run_plan(scenario.path.kind, scenario.path, scenario.setup, strict=strict, log=say)


def plan_orbit(scenario: Scenario) -> RunPlan:
    """The run plan of an orbit or a drogue circle (kept for the benchmarks; :func:`choose_plan`)."""
    return choose_plan(scenario)


def build_simulation(
    scenario: Scenario,
    plan: RunPlan | None = None,
    *,
    host: str = "auto",
    force_lag: str = "compensate",
    strict: bool = False,
    stage: Callable[[str], None] | None = None,
) -> tuple[CoSimulation, RunPlan]:
    """The co-simulation of a scenario at t = 0 (:func:`cosim.coupling.build.build_simulation`), its plan."""
    plan = plan or choose_plan(scenario, strict=strict)
    co = build_from_setup(plan, scenario.setup, host=host, force_lag=force_lag, stage=stage, warn=say)
    return co, plan


def run_scenario(
    scenario: Scenario,
    *,
    host: str = "auto",
    plan: RunPlan | None = None,
    duration_s: float | None = None,
    force_lag: str = "compensate",
    progress: Callable[[float, str], None] | None = None,
    strict: bool = False,
    log: RunLog | None = None,
    stage: Callable[[str], None] | None = None,
) -> tuple[RunResult, RunPlan]:
    """Build and run the co-simulation of a scenario (no files written unless `log` streams them)."""
    plan = plan or choose_plan(scenario, strict=strict)
    result = fly(plan, scenario.setup, host=host, duration_s=duration_s, force_lag=force_lag,
                 progress=progress, log=log, stage=stage, warn=say)  # fmt: skip
    return result, plan


def flown_plan(scenario: Scenario, plan: RunPlan) -> PlannedPath:
    """The path a run is measured against (:meth:`RunPlan.reference_path`)."""
    return plan.reference_path(scenario.setup.for_planning())


def orbit_limits_report(scenario: Scenario, plan: RunPlan, *, strict: bool = False) -> LimitsReport | None:
    """The plan's towplane limits checked before flying (None when the plan reports its own).

    Under `strict` a path beyond a limit is refused (:class:`InfeasibleError`, exit code 2);
    otherwise a warning names the limits exceeded and the run flies it.
    """
    report = plan.limits_report(scenario.setup.for_planning())
    if report is not None and not report.feasible:
        line = f"{scenario.origin(*_ORBIT_KEYS)}: {limits_line(report, plan.what)}"
        refuse_or_warn(line, strict, say, going_on="; flying it anyway")
    return report


def true_wind_excursion(scenario: Scenario, metrics: dict[str, object]) -> dict[str, float]:
    """The drogue's vertical excursion flown against the plan of the same path kind for the true wind.

    The plan is made as if the forecast had been right (``[environment.wind]`` as the planner's
    wind, no target, no feedback): the excursion the feedback's flight should show once the centre
    has moved the drogue back over its target.
    """
    setup = scenario.setup
    truth = replace(setup, environment=replace(setup.environment, forecast=None), feedback=None,
                    drogue_target_m=None)  # fmt: skip
    plan = make_run_plan(scenario.path.kind, scenario.path, truth)
    orbit = getattr(plan, "wind_orbit", None)
    predicted = orbit.excursion_m if orbit is not None else plan.state.drogue_excursion_m
    flown = float(metrics.get("drogue_altitude_excursion_m", math.nan))
    return {"drogue_excursion_predicted_m": float(predicted), "drogue_excursion_flown_m": flown,
            "relative_difference": flown / float(predicted) - 1.0}  # fmt: skip


#: Figures a run plan may add: name -> draw(log, payload, directory, title) -> file.
PLAN_FIGURES: dict[str, Callable[[RunLog, dict, Path, str], Path]] = {
    "drogue_height": lambda record, payload, directory, title: plot_drogue_height(
        record, directory / "drogue_height.png",
        payload.get("window_s") or [float(record.column("t_s")[0]), float(record.column("t_s")[-1])], title,
    ),
    "switch": lambda record, payload, directory, title: plot_wind_switch(
        record, directory / "switch.png", payload["switch"], title
    ),
    "drogue_target": lambda record, payload, directory, title: plot_drogue_target(
        record, directory / "drogue_target.png", payload["drogue_target"], title
    ),
}  # fmt: skip


def run_job(
    scenario: Scenario,
    *,
    output: Path | None = None,
    strict: bool = False,
    progress: bool = True,
    host: str | None = None,
    plots: bool = True,
    plan_dir: Path | None = None,
) -> JobResult:
    """Co-simulate a scenario and write ``timeseries.csv``, ``cable_shapes.csv``, ``summary.json``, plots.

    The output directory is checked before any work. The time series and cable shapes are
    written as the run goes (:meth:`cosim.coupling.runlog.RunLog.stream_to`), and ``summary.json``
    on every end: completed, stopped early, interrupted (Ctrl-C: status ``interrupted``, exit
    code 130) or failed (status ``error``; the failure is then raised again).

    Parameters
    ----------
    scenario : Scenario
    output : Path, optional
        Output directory (default ``runs/<scenario name>``).
    strict : bool
        Refuse an infeasible flatness plan, or an orbit beyond the towplane's limits (exit code 2),
        instead of flying it.
    progress : bool
        Progress bar on stderr.
    host : {"auto", "jsbsim", "prescribed"}, optional
        Default: the scenario's ``simulation.host``.
    plots : bool
        Draw the figures.
    plan_dir : Path, optional
        Fly the plan folder of an earlier ``cosim plan`` (``cosim run --plan DIR``).

    Returns
    -------
    JobResult
        Exit code 0 when completed, 1 when the run stopped early, 130 when interrupted (files are
        written in every case).
    """
    job_start = time.perf_counter()
    host = host or scenario.simulation.host
    check_resources(scenario, "run")
    check_cache_directory()  # the autopilot design and the wind orbits are kept there
    # a plan folder is read and checked against the run before anything is written
    folder_plan = None if plan_dir is None else choose_plan(scenario, strict=strict, plan_dir=plan_dir)
    default = Path("runs") / safe_name(scenario.name)
    directory = prepare_output(Path(output) if output is not None else default)
    lock = FolderLock(directory, "run")  # one job per folder: a second run into it is refused
    try:
        return _run_into(directory, scenario, host, strict=strict, progress=progress, plots=plots,
                         plan=folder_plan, job_start=job_start)  # fmt: skip
    finally:
        lock.release()


def _run_into(
    directory: Path,
    scenario: Scenario,
    host: str,
    *,
    strict: bool,
    progress: bool,
    plots: bool,
    plan: RunPlan | None,
    job_start: float,
) -> JobResult:
    """:func:`run_job` in its checked and locked output folder (`plan`: a plan folder's, already read)."""
    host_name = "jsbsim" if host == "auto" else host
    head: dict[str, object] = {"scenario": scenario.name, "source": scenario.source, "host": host_name}
    try:
        plan = plan or choose_plan(scenario, strict=strict)
        limits = orbit_limits_report(scenario, plan, strict=strict)
    except KeyboardInterrupt:
        payload = {**head, "status": RunStatus.INTERRUPTED, "message": "interrupted while planning"}
        write_json(directory / "summary.json", payload)
        return JobResult(payload, f"cosim run {scenario.name}: interrupted while planning", EXIT_INTERRUPTED)
    discretisation = reported_discretisation(scenario)
    bar = Progress(f"cosim run {scenario.name}", enabled=progress)
    if progress:
        say(f"cosim run {scenario.name}: {plan.source}; setting up (trim, autopilot design, cable state)")
    sim = scenario.simulation
    record = RunLog(scenario.cable.links, capacity=int(sim.duration_s / sim.output_dt_s) + 2)
    record.stream_to(directory / "timeseries.csv", directory / "cable_shapes.csv")
    start = time.perf_counter()
    try:
        # the loop's last report is its status, which the summary prints: the bar keeps the time
        def report(fraction: float, detail: str) -> None:
            bar(fraction, detail if detail.startswith("t =") else "")

        def stage(name: str) -> None:
            if progress:
                say(f"cosim run {scenario.name}: set-up: {name}")

        result, plan = run_scenario(scenario, host=host, plan=plan, progress=report, log=record, stage=stage)
    except KeyboardInterrupt:
        steps = int(round(record.column("t_s")[-1] / sim.dt_s)) if len(record) else 0
        result = RunResult(record, RunStatus.INTERRUPTED, interrupted_message(record),
                           time.perf_counter() - start, steps)  # fmt: skip
    except BaseException as exc:
        message = f"internal error: {type(exc).__name__}: {exc}"
        write_json(directory / "summary.json", {**head, "status": "error", "message": message})
        raise
    finally:
        record.close()
        bar.close()
    flown_at = time.perf_counter()
    setup = scenario.setup.for_planning()
    metrics = result.metrics(settle_s=sim.settle_s)
    planned = plan.reference_path(setup)
    files = {name: str(directory / f"{name}.csv") for name in ("timeseries", "cable_shapes")}
    files["towplane_path"] = str(write_table(directory / "towplane_path.csv", planned.towplane_table()))
    files["drogue_path"] = str(write_table(directory / "drogue_path.csv", planned.drogue_table()))
    payload: dict[str, object] = {"scenario": scenario.name, "source": scenario.source}
    payload.update({k: metrics[k] for k in SUMMARY_KEYS if k in metrics})
    payload["host"] = host_name
    payload["cable_discretisation"] = discretisation.payload()
    payload["air"] = scenario.setup.environment.air_report()  # the turbulence flown, the forecast
    payload.update(plan.report(result.log, metrics, setup))
    if getattr(plan, "feedback", None) is not None:  # the excursion the plan for the true wind predicts
        payload["drogue_feedback"]["true_wind_plan"] = true_wind_excursion(scenario, metrics)
    placement = getattr(plan, "target", None)  # [drogue] target_m: predicted and flown means
    if placement is not None:
        payload["drogue_target"] = target_report(result.log, placement)
    tracking = plan.tracking(result.log, setup)
    payload["tracking"] = tracking.summary()
    if limits is not None:
        payload["limits"] = limits_payload(limits)
    payload["flown_limits"] = flown_limits(metrics, scenario.towplane)
    if plots and len(result.log) >= 2:
        tp = scenario.towplane
        context = RunFigureContext(
            planned=planned,
            tracking=tracking,
            max_bank_deg=math.degrees(tp.max_bank_rad),
            airspeed_limits_m_s=(tp.min_airspeed_m_s, tp.max_airspeed_m_s),
            stop=None if result.completed else (float(result.log.column("t_s")[-1]), str(result.status)),
        )
        for name, path in plot_run(result.log, directory, title=scenario.name, context=context).items():
            files[name] = str(path)
        for name in plan.figures + (("drogue_target",) if placement is not None else ()):
            files[name] = str(PLAN_FIGURES[name](result.log, payload, directory, scenario.name))
    payload["files"] = files
    done = time.perf_counter()
    # where the job's time went: planning and set-up, the flight loop, the report (metrics, figures)
    payload["timing_s"] = {
        "setup": flown_at - job_start - result.wall_time_s,
        "flight": result.wall_time_s,
        "report": done - flown_at,
    }
    write_json(directory / "summary.json", payload)
    files["summary"] = str(directory / "summary.json")
    if result.status == RunStatus.INTERRUPTED:
        exit_code = EXIT_INTERRUPTED
    else:
        exit_code = 0 if result.completed else 1
    return JobResult(payload, summary_text(payload, plan.summary_text(payload), directory), exit_code)
