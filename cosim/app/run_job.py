"""The ``cosim run`` job: choose the towplane orbit, start the cable in equilibrium, co-simulate, write.

How the towplane's path is chosen (per ``[path] kind``):

- ``"circle"`` (the default scenario: the drogue on a 10 m circle at 32 s). The towplane orbit
  is the one of the lumped relative equilibrium for that drogue circle
  (:func:`cosim.physics.equilibrium.lumped_from_drogue`, calm air), flown in the autopilot's
  constant-orbit mode. The flatness inverse of a circular drogue path *is* that equilibrium
  (DESIGN.md section 7, to 1e-6), so planning it would give the same circle; the planner is
  only needed for non-stationary commands. ``path.center_m`` shifts the orbit centre.
- ``"orbit"``: fly the ``[towplane]`` nominal orbit (``airspeed_m_s``, ``orbit_radius_m``) about
  ``path.center_m`` (default the origin); the cable starts in the equilibrium of that orbit
  with the smallest drogue radius (:func:`cosim.physics.equilibrium.solve_orbit`, calm air).
- ``"transition"`` and ``"equilibrium_transition"``: the flatness planner's towplane path
  (:func:`cosim.app.plan_job.make_plan`: inverse, replay and limit check) on ``[0, duration_s]``.
  The cable starts in the plan's own initial state; the JSBSim towplane is trimmed on the
  plan's initial turn and flown by the autopilot's path mode (its CG path is the plan's
  tow-point path shifted by the hitch offset); the prescribed host moves the tow point along
  the plan exactly. The summary reports the flown drogue against the plan's prediction. An
  infeasible plan is flown anyway (the autopilot clips bank and airspeed) unless ``strict``.

In wind the cable still starts in the calm equilibrium and settles under the wind during the
run (use ``simulation.settle_s`` to exclude the transient from the metrics).

Hosts: ``"jsbsim"`` (the JSBSim towplane and its autopilot, the default) or ``"prescribed"``
(the tow point moved exactly along the orbit: the cable-only check and the cheap model used
to optimise compensated orbits). ``"auto"`` uses JSBSim when the autopilot is available.

Exit codes: 0 for a completed run; 1 for a run that stopped early (slack cable, NaN, stall,
ground contact, autopilot saturation). A stopped run still writes every file, with the data up
to the stop, and its ``status`` and ``message`` in ``summary.json``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cosim.app.output import JobResult, prepare_output, safe_name, write_json
from cosim.app.path_commands import PLANNED_KINDS, CircleCommand, OrbitCommand
from cosim.app.plan_job import infeasibility_line, make_plan, plan_summary
from cosim.app.plots import plot_run
from cosim.app.progress import Progress, log
from cosim.app.resources import check_resources
from cosim.app.scenario import Scenario, calm_cable_model, check_above_ground
from cosim.coupling.hosts import JSBSimHost, OrbitGeometry, PrescribedHost, TrajectoryHost
from cosim.coupling.loop import CoSimulation, RunResult
from cosim.coupling.runlog import RunLog
from cosim.coupling.status import RunStatus
from cosim.errors import InfeasibleError, InputError
from cosim.flight.autopilot import Autopilot
from cosim.flight.towplane import Towplane
from cosim.physics import equilibrium as eq
from cosim.physics.cable import CableModel, CableParameters, straight_hanging_state
from cosim.planning.limits import limits_from_scenario
from cosim.planning.orbit_limits import orbit_limits

#: Metrics copied into the payload and summary.json, in this order.
SUMMARY_KEYS = (
    "status",
    "message",
    "drogue_radius_m",
    "drogue_center_m",
    "drogue_altitude_excursion_m",
    "drogue_mean_altitude_m",
    "drogue_fit_rms_m",
    "towplane_radius_m",
    "towplane_center_m",
    "window_s",
    "revolutions",
    "max_bank_deg",
    "min_airspeed_m_s",
    "max_airspeed_m_s",
    "max_tension_N",
    "realtime_factor",
    "wall_time_s",
    "duration_s",
    "steps",
)


@dataclass
class OrbitPlan:
    """The towplane orbit to fly and the equilibrium the cable starts in.

    Attributes
    ----------
    geometry : OrbitGeometry
    airspeed_m_s : float
    direction : int
        +1 counter-clockwise, -1 clockwise.
    equilibrium : cosim.physics.equilibrium.RelativeEquilibrium
        Calm-air equilibrium about the origin (shift by the geometry's centre to use it).
    source : str
        How the orbit was chosen.
    """

    geometry: OrbitGeometry
    airspeed_m_s: float
    direction: int
    equilibrium: Any
    source: str

    def initial_state(self) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Orbit phase of the tow point and the cable state at t = 0 (ENU, centre applied)."""
        top_p, top_v, _, q, v = self.equilibrium.inertial_state(0.0)
        shift = np.array([self.geometry.center_m[0], self.geometry.center_m[1], 0.0])
        phase = math.atan2(top_p[1], top_p[0])
        lift = np.array(
            [0.0, 0.0, self.geometry.point(phase)[0][2] - top_p[2]]
        )  # tilted orbit's altitude here
        return phase, top_p + shift + lift, top_v, q + shift + lift, v


@dataclass
class PathPlan:
    """A flatness plan to fly (path kinds ``transition`` and ``equilibrium_transition``).

    Attributes
    ----------
    plan : cosim.app.plan_job.Plan
        The inverse, its replay and the towplane limit check.
    direction : int
        +1 counter-clockwise, -1 clockwise.
    source : str
        How the path was made.
    """

    plan: Any
    direction: int
    source: str

    @property
    def trajectory(self):
        """The :class:`cosim.planning.flatness.FlatnessTrajectory`."""
        return self.plan.trajectory

    def initial_state(self) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Orbit phase of the tow point and the cable state (nodes 1..n) at the plan's first time."""
        traj = self.trajectory
        top_p, top_v = traj.tow_position_m[0], traj.tow_velocity_m_s[0]
        q, v = traj.positions_m[0, 1:], traj.velocities_m_s[0, 1:]
        return math.atan2(top_p[1], top_p[0]), top_p.copy(), top_v.copy(), q.copy(), v.copy()


def plan_path(scenario: Scenario, *, strict: bool = False) -> PathPlan:
    """The flatness plan of a transition command, checked (raises under `strict` if infeasible)."""
    plan = make_plan(scenario)
    if not plan.feasible:
        line = infeasibility_line(plan)
        if strict:
            raise InfeasibleError(line)
        log(f"warning: flying an infeasible {line}")
    source = (
        f"flatness plan of the drogue {scenario.path.kind} (replay error {plan.replay.error_max_m:.2g} m)"
    )
    return PathPlan(plan, scenario.towplane.direction, source)


def plan_orbit(scenario: Scenario) -> OrbitPlan:
    """Choose the towplane orbit and the starting equilibrium for the scenario (module docstring)."""
    command = scenario.path
    altitude = scenario.environment.altitude_m
    direction = scenario.towplane.direction
    model = calm_cable_model(scenario)
    if isinstance(command, CircleCommand):
        radius, period = command.radius_m, command.period_s
        omega = direction * 2 * math.pi / period
        sol = eq.lumped_from_drogue(model, radius, omega, altitude)
        source = f"lumped equilibrium for the drogue circle r = {radius:g} m, T = {period:g} s"
    elif isinstance(command, OrbitCommand):
        tp = scenario.towplane
        solutions = eq.solve_orbit(model, tp.airspeed_m_s, tp.orbit_radius_m, altitude, kind="lumped")
        if not solutions:
            raise InputError(
                f"{scenario.source}: no relative equilibrium for the towplane orbit "
                f"{tp.orbit_radius_m:g} m at {tp.airspeed_m_s:g} m/s"
            )
        stable = [s for s in solutions if s.stable is not False] or solutions
        sol = min(stable, key=lambda s: s.drogue_radius_m)
        if direction < 0:
            sol = eq.lumped_from_drogue(model, sol.drogue_radius_m, -abs(sol.omega_rad_s), altitude)
        source = f"[towplane] orbit {tp.orbit_radius_m:g} m at {tp.airspeed_m_s:g} m/s"
    else:
        raise InputError(
            f"{scenario.source}: path.kind '{command.kind}' is flown from a flatness plan (plan_path)"
        )
    check_above_ground(scenario, sol.drogue_altitude_m)
    tilted = isinstance(command, OrbitCommand)
    tilt_m, tilt_phase = (command.tilt_amplitude_m, command.tilt_phase_rad) if tilted else (0.0, 0.0)
    geometry = OrbitGeometry(
        sol.towplane_radius_m, float(sol.top_position_m[2]), command.center_m, tilt_m, tilt_phase
    )
    return OrbitPlan(geometry, sol.towplane_airspeed_m_s, direction, sol, source)


def choose_plan(scenario: Scenario, *, strict: bool = False) -> OrbitPlan | PathPlan:
    """A flatness plan for transition commands, else the constant orbit (module docstring)."""
    if scenario.path.kind in PLANNED_KINDS:
        return plan_path(scenario, strict=strict)
    return plan_orbit(scenario)


def build_simulation(
    scenario: Scenario,
    plan: OrbitPlan | PathPlan | None = None,
    *,
    host: str = "auto",
    force_lag: str = "compensate",
    strict: bool = False,
) -> tuple[CoSimulation, OrbitPlan | PathPlan]:
    """The host, the cable and the coupling, initialised at t = 0.

    Parameters
    ----------
    scenario : Scenario
    plan : OrbitPlan or PathPlan, optional
        Default :func:`choose_plan`.
    host : {"auto", "jsbsim", "prescribed"}
    force_lag : {"compensate", "ignore"}
    strict : bool
        Refuse an infeasible flatness plan (exit code 2).
    """
    plan = plan or choose_plan(scenario, strict=strict)
    if host == "auto":
        host = "jsbsim"
    if host not in ("jsbsim", "prescribed"):
        raise InputError(f"host must be 'jsbsim' or 'prescribed', not {host!r}")
    _warm_up_kernels(scenario)
    sim = scenario.simulation
    wind = scenario.environment.wind
    phase, top_p, top_v, q, v = plan.initial_state()
    cable = scenario.cable_model()
    if isinstance(plan, PathPlan):
        if host == "prescribed":
            the_host = TrajectoryHost(
                plan.trajectory.tow_motion(), sim.dt_s, time_s=float(plan.trajectory.time_s[0]), wind=wind
            )
        else:
            the_host = _jsbsim_path_host(scenario, plan)
            hitch, _, _ = the_host.hitch_state()
            q = q + (hitch - top_p)
    elif host == "prescribed":
        the_host = PrescribedHost(
            plan.geometry,
            plan.airspeed_m_s,
            sim.dt_s,
            direction=plan.direction,
            phase_rad=phase,
            speed_mode="ground" if wind.is_calm else "airspeed",
            wind=wind,
        )
    else:
        the_host = _jsbsim_host(scenario, plan, phase, top_p, q)
        hitch, _, _ = the_host.hitch_state()
        q = q + (hitch - top_p)  # hang the equilibrium shape from the hitch actually trimmed
    co = CoSimulation(
        the_host, cable, output_dt_s=sim.output_dt_s, shape_dt_s=sim.shape_dt_s, force_lag=force_lag
    )
    co.initialize(q, v)
    return co, plan


def _warm_up_kernels(scenario: Scenario) -> None:
    """Compile (or load) the cable kernels before the timed loop, so the realtime factor is the loop's."""
    small = CableParameters(length_m=10.0, links=2)
    model = CableModel(small, scenario.drogue, scenario.environment.atmosphere, scenario.environment.wind)
    top = np.array([0.0, 0.0, 100.0])
    q, v = straight_hanging_state(top, small)
    model.init(top, np.zeros(3), q, v, tow_acceleration=np.zeros(3))
    model.step(0.0, 0.01, top, np.zeros(3), np.zeros(3))
    model.step(0.01, 0.01, top, np.zeros(3))


def _jsbsim_host(scenario: Scenario, plan: OrbitPlan, phase: float, top_p: np.ndarray, q: np.ndarray):

    tp_cfg = scenario.towplane
    wind = scenario.environment.wind
    towplane = Towplane(tp_cfg.model, dt_s=scenario.simulation.dt_s)
    # The force of the equilibrium cable on the tow point: -tau_1 t_1.
    up = top_p - q[0]
    force = -plan.equilibrium.top_tension_N * up / np.linalg.norm(up)
    geo = plan.geometry
    trim = towplane.initialize_orbit(
        geo.radius_m,
        plan.airspeed_m_s,
        float(top_p[2]),
        phase,
        tow_force_enu_N=force,
        center_enu_m=geo.center_m,
        direction=plan.direction,
        wind=None if wind.is_calm else wind,
    )
    if not trim.success:
        log(f"warning: towplane trim residual {trim.residual_norm:.3g} ({trim.message})")
    autopilot = Autopilot(
        towplane,
        max_bank_rad=tp_cfg.max_bank_rad,
        min_airspeed_m_s=tp_cfg.min_airspeed_m_s,
        max_airspeed_m_s=tp_cfg.max_airspeed_m_s,
    )
    autopilot.command_orbit(
        radius_m=geo.radius_m,
        airspeed_m_s=plan.airspeed_m_s,
        altitude_m=geo.altitude_m,
        center_enu_m=geo.center_m,
        direction=plan.direction,
        tilt_amplitude_m=geo.tilt_amplitude_m,
        tilt_phase_rad=geo.tilt_phase_rad,
    )
    return JSBSimHost(towplane, autopilot, wind=wind, min_airspeed_m_s=0.8 * tp_cfg.min_airspeed_m_s)


def _cg_path(towplane, p: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The CG path that puts the hitch on the tow-point path `p` (velocity `v`).

    The CG leads the hitch along the velocity and sits above it: shift by the trimmed offset,
    expressed along the path's direction of flight and the vertical.
    """
    cg, _ = towplane.cg_state()
    hitch, hitch_v = towplane.hitch_state()
    heading = hitch_v / np.linalg.norm(hitch_v)
    ahead = float((cg - hitch) @ heading)
    above = float(cg[2] - hitch[2])
    unit_v = v / np.linalg.norm(v, axis=1)[:, None]
    return p + ahead * unit_v + np.array([0.0, 0.0, above])


def _jsbsim_path_host(scenario: Scenario, plan: PathPlan) -> JSBSimHost:
    """The JSBSim towplane trimmed on the plan's first turn and flown along the plan's path."""
    tp_cfg = scenario.towplane
    wind = scenario.environment.wind
    traj = plan.trajectory
    t, p, v, a = traj.time_s, traj.tow_position_m, traj.tow_velocity_m_s, traj.tow_acceleration_m_s2
    air = v[0] - wind.velocity(p[0, 2])
    speed = float(np.linalg.norm(air))
    lateral = float(np.linalg.norm(a[0, :2] - (a[0, :2] @ v[0, :2]) * v[0, :2] / float(v[0, :2] @ v[0, :2])))
    radius = float(np.linalg.norm(v[0, :2]) ** 2 / lateral) if lateral > 1e-9 else math.inf
    towplane = Towplane(tp_cfg.model, dt_s=scenario.simulation.dt_s)
    cx, cy = scenario.path.center_m
    azimuth = math.atan2(p[0, 1] - cy, p[0, 0] - cx)
    trim = towplane.initialize_orbit(
        radius, speed, float(p[0, 2]), azimuth, tow_force_enu_N=traj.force_on_towplane_N[0],
        center_enu_m=(cx, cy), direction=plan.direction, wind=None if wind.is_calm else wind,
    )  # fmt: skip
    if not trim.success:
        log(f"warning: towplane trim residual {trim.residual_norm:.3g} ({trim.message})")
    cg_path = _cg_path(towplane, p, v)  # the plan is the hitch's path; the autopilot flies the CG
    autopilot = Autopilot(
        towplane,
        max_bank_rad=tp_cfg.max_bank_rad,
        min_airspeed_m_s=tp_cfg.min_airspeed_m_s,
        max_airspeed_m_s=tp_cfg.max_airspeed_m_s,
    )
    autopilot.command_path(t, cg_path, v, a)
    return JSBSimHost(towplane, autopilot, wind=wind, min_airspeed_m_s=0.8 * tp_cfg.min_airspeed_m_s)


def plan_comparison(log, plan: PathPlan) -> dict[str, float]:
    """The flown drogue and hitch against the plan's prediction, at the log's times (inside the plan)."""
    traj = plan.trajectory
    t = log.column("t_s")
    inside = (t >= traj.time_s[0]) & (t <= traj.time_s[-1])
    if not np.any(inside):
        return {}
    t = t[inside]

    def deviation(prefix: str, planned: np.ndarray) -> np.ndarray:
        flown = np.stack([log.column(f"{prefix}{axis}_m")[inside] for axis in "xyz"], axis=1)
        want = np.stack([np.interp(t, traj.time_s, planned[:, i]) for i in range(3)], axis=1)
        return np.linalg.norm(flown - want, axis=1)

    drogue = deviation("drogue_", traj.drogue_m)
    hitch = deviation("hitch_", traj.tow_position_m)
    return {
        "drogue_deviation_max_m": float(drogue.max()),
        "drogue_deviation_rms_m": float(np.sqrt(np.mean(drogue**2))),
        "drogue_deviation_final_m": float(drogue[-1]),
        "hitch_deviation_max_m": float(hitch.max()),
        "hitch_deviation_rms_m": float(np.sqrt(np.mean(hitch**2))),
    }


def run_scenario(
    scenario: Scenario,
    *,
    host: str = "auto",
    plan: OrbitPlan | PathPlan | None = None,
    duration_s: float | None = None,
    force_lag: str = "compensate",
    progress: Progress | None = None,
    strict: bool = False,
    log: RunLog | None = None,
) -> tuple[RunResult, OrbitPlan | PathPlan]:
    """Build and run the co-simulation of a scenario (no files written unless `log` streams them)."""
    co, plan = build_simulation(scenario, plan, host=host, force_lag=force_lag, strict=strict)
    duration = scenario.simulation.duration_s if duration_s is None else duration_s
    result = co.run(duration, progress=progress, log=log)
    return result, plan


def orbit_limits_report(scenario: Scenario, plan: OrbitPlan | PathPlan, *, strict: bool = False):
    """The towplane limits of a constant orbit, checked before flying (None for a flatness plan).

    Under `strict` an orbit beyond a limit is refused (:class:`InfeasibleError`, exit code 2);
    otherwise a warning names the limits exceeded and the run flies it.
    """
    if not isinstance(plan, OrbitPlan):
        return None
    geo = plan.geometry
    report = orbit_limits(
        plan.equilibrium, radius_m=geo.radius_m, airspeed_m_s=plan.airspeed_m_s, altitude_m=geo.altitude_m,
        direction=plan.direction, limits=limits_from_scenario(scenario),
        tilt_amplitude_m=geo.tilt_amplitude_m, tilt_phase_rad=geo.tilt_phase_rad,
        wind=scenario.environment.wind, atmosphere=scenario.environment.atmosphere,
    )  # fmt: skip
    if not report.feasible:
        keys = [f"path.{k}" for k in ("radius_m", "period_s")] + [
            f"towplane.{k}" for k in ("airspeed_m_s", "orbit_radius_m", "max_bank_deg", "min_airspeed_m_s",
                                      "max_airspeed_m_s", "max_acceleration_m_s2", "max_climb_rate_m_s")
        ]  # fmt: skip
        orbit = f"the towplane orbit ({geo.radius_m:.1f} m at {plan.airspeed_m_s:.1f} m/s)"
        line = f"{scenario.origin(*keys)}: {limits_line(report, orbit)}"
        if strict:
            raise InfeasibleError(line)
        log(f"warning: {line}; flying it anyway")
    return report


def limits_line(report, what: str) -> str:
    """One line naming the limits that `what` exceeds, with the worst values."""
    parts = [
        f"{name} {c.worst_value:.4g} (limit {float(np.max(c.limit)):.4g})" if np.ndim(c.limit) == 0
        else f"{name} {c.worst_value:.4g} (margin {c.worst_margin:.3g})"
        for name, c in report.checks.items() if not c.ok
    ]  # fmt: skip
    return f"{what} exceeds the towplane limits: " + "; ".join(parts)


def run_job(
    scenario: Scenario,
    *,
    output: Path | None = None,
    strict: bool = False,
    progress: bool = True,
    host: str | None = None,
    plots: bool = True,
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

    Returns
    -------
    JobResult
        Exit code 0 when completed, 1 when the run stopped early, 130 when interrupted (files are
        written in every case).
    """
    host = host or scenario.simulation.host
    check_resources(scenario, "run")
    default = Path("runs") / safe_name(scenario.name)
    directory = prepare_output(Path(output) if output is not None else default)
    head: dict[str, Any] = {"scenario": scenario.name, "source": scenario.source, "host": _host_name(host)}
    try:
        plan = choose_plan(scenario, strict=strict)
        limits = orbit_limits_report(scenario, plan, strict=strict)
    except KeyboardInterrupt:
        payload = {**head, "status": RunStatus.INTERRUPTED, "message": "interrupted while planning"}
        write_json(directory / "summary.json", payload)
        return JobResult(payload, f"cosim run {scenario.name}: interrupted while planning", EXIT_INTERRUPTED)
    bar = Progress(f"cosim run {scenario.name}", enabled=progress)
    if progress:
        log(f"cosim run {scenario.name}: {plan.source}; setting up (trim, autopilot design, cable state)")
    sim = scenario.simulation
    record = RunLog(scenario.cable.links, capacity=int(sim.duration_s / sim.output_dt_s) + 2)
    record.stream_to(directory / "timeseries.csv", directory / "cable_shapes.csv")
    start = time.perf_counter()
    try:
        # the loop's last report is its status, which the summary prints: the bar keeps the time
        def report(fraction: float, detail: str) -> None:
            bar(fraction, detail if detail.startswith("t =") else "")

        result, plan = run_scenario(scenario, host=host, plan=plan, progress=report, log=record)
    except KeyboardInterrupt:
        steps = int(round(record.column("t_s")[-1] / sim.dt_s)) if len(record) else 0
        result = RunResult(record, RunStatus.INTERRUPTED, _interrupted_message(record),
                           time.perf_counter() - start, steps)  # fmt: skip
    except BaseException as exc:
        record.close()
        bar.close()
        message = f"internal error: {type(exc).__name__}: {exc}"
        write_json(directory / "summary.json", {**head, "status": "error", "message": message})
        raise
    finally:
        record.close()
        bar.close()
    metrics = result.metrics(settle_s=sim.settle_s)
    files = {name: str(directory / f"{name}.csv") for name in ("timeseries", "cable_shapes")}
    if plots and len(result.log) >= 2:
        for name, path in plot_run(result.log, directory, title=scenario.name).items():
            files[name] = str(path)
    payload: dict[str, Any] = {"scenario": scenario.name, "source": scenario.source}
    payload.update({k: metrics[k] for k in SUMMARY_KEYS if k in metrics})
    payload["host"] = _host_name(host)
    if isinstance(plan, PathPlan):

        predicted = plan_summary(scenario, plan.plan)
        payload["plan"] = {
            "source": plan.source,
            **{k: predicted[k] for k in ("status", "replay_error_max_m", "request_deviation_max_m",
                                         "airspeed_range_m_s", "bank_range_deg", "violated_limits")},
        }  # fmt: skip
        payload["closed_loop_vs_plan"] = plan_comparison(result.log, plan)
    else:
        payload["orbit"] = _orbit_payload(plan)
    if limits is not None:
        payload["limits"] = _limits_payload(limits)
    payload["files"] = files
    write_json(directory / "summary.json", payload)
    files["summary"] = str(directory / "summary.json")
    if result.status == RunStatus.INTERRUPTED:
        exit_code = EXIT_INTERRUPTED
    else:
        exit_code = 0 if result.completed else 1
    return JobResult(payload, _summary_text(payload, directory), exit_code)


#: Exit code of an interrupted run (128 + SIGINT).
EXIT_INTERRUPTED = 130


def _interrupted_message(record: RunLog) -> str:
    t = float(record.column("t_s")[-1]) if len(record) else 0.0
    return f"stopped by the user at t = {t:.3f} s; the data up to then is kept"


def _limits_payload(report) -> dict[str, Any]:
    """The orbit's limit check for ``summary.json``: feasible, which limits are exceeded, worst values."""
    d = report.to_dict()
    return {
        "feasible": d["feasible"],
        "violated": d["violated"],
        "max_bank_deg": d["max_bank_deg"],
        "min_airspeed_m_s": d["min_airspeed_m_s"],
        "max_airspeed_m_s": d["max_airspeed_m_s"],
        "max_load_factor": d["max_load_factor"],
        "checks": {name: {k: c[k] for k in ("limit", "worst_value", "worst_time_s", "worst_margin", "ok")}
                   for name, c in d["checks"].items()},
    }  # fmt: skip


def _orbit_payload(plan: OrbitPlan) -> dict[str, Any]:
    return {
        "source": plan.source,
        "radius_m": plan.geometry.radius_m,
        "altitude_m": plan.geometry.altitude_m,
        "center_m": list(plan.geometry.center_m),
        "airspeed_m_s": plan.airspeed_m_s,
        "direction": "ccw" if plan.direction > 0 else "cw",
        "equilibrium_drogue_radius_m": plan.equilibrium.drogue_radius_m,
        "equilibrium_top_tension_N": plan.equilibrium.top_tension_N,
    }


def _host_name(host: str) -> str:
    return "jsbsim" if host == "auto" else host


def _summary_text(p: dict[str, Any], directory: Path) -> str:
    if "orbit" in p:
        towplane = (
            f"  towplane orbit      {p['orbit']['radius_m']:.2f} m at {p['orbit']['airspeed_m_s']:.2f} m/s "
            f"({p['orbit']['source']}; host {p['host']})"
        )
    else:
        c = p["closed_loop_vs_plan"]
        towplane = (
            f"  towplane path       {p['plan']['source']}; host {p['host']}\n"
            f"  flown vs plan       drogue max {c.get('drogue_deviation_max_m', math.nan):.2f} m, "
            f"rms {c.get('drogue_deviation_rms_m', math.nan):.2f} m; "
            f"hitch max {c.get('hitch_deviation_max_m', math.nan):.2f} m"
        )
    lines = [
        f"cosim run {p['scenario']}: {p['status']}" + (f" ({p['message']})" if p.get("message") else ""),
        towplane,
        f"  drogue radius       {p['drogue_radius_m']:.3f} m about ({p['drogue_center_m'][0]:.2f}, "
        f"{p['drogue_center_m'][1]:.2f}) m over {p['revolutions']} revolution(s)",
        f"  drogue altitude     {p['drogue_mean_altitude_m']:.1f} m, "
        f"excursion {p['drogue_altitude_excursion_m']:.3f} m",
        f"  max bank            {p['max_bank_deg']:.1f} deg; airspeed {p['min_airspeed_m_s']:.1f} .. "
        f"{p['max_airspeed_m_s']:.1f} m/s",
        f"  max top tension     {p['max_tension_N']:.1f} N",
        f"  realtime factor     {p['realtime_factor']:.0f} x",
        f"  output              {directory}",
    ]
    return "\n".join(lines)


# --------------------------------------------------------------------------- wind compensation
@dataclass
class Compensation:
    """A compensated towplane orbit and how it was found (:func:`compensate_orbit`).

    Attributes
    ----------
    geometry : OrbitGeometry
        The shifted, tilted orbit.
    plain_metrics, compensated_metrics : dict
        Metrics of the plain and the compensated orbit (prescribed-motion runs).
    reduction : float
        1 - compensated excursion / plain excursion.
    evaluations : int
        Cable simulations used by the optimiser.
    """

    geometry: OrbitGeometry
    plain_metrics: dict
    compensated_metrics: dict
    reduction: float
    evaluations: int


def compensate_orbit(
    scenario: Scenario,
    *,
    dt_s: float = 0.05,
    settle_revolutions: int = 14,
    trial_revolutions: int = 8,
    max_evaluations: int = 60,
) -> Compensation:
    """Tilt the towplane orbit to minimise the drogue's vertical excursion in wind.

    The towplane holds its airspeed on a ground circle of the nominal radius. In a wind that
    varies only with altitude the problem is invariant under horizontal translation, so moving
    the orbit centre alone moves the drogue with it and changes nothing; what changes the
    tow-point-to-drogue distance over a revolution is the orbit's shape. The free parameters are
    therefore the tilt amplitude A and phase theta_A of :class:`OrbitGeometry` (altitude varying
    once per revolution). Each trial is a prescribed-motion cable run (cheap: no JSBSim), started
    from the settled plain-orbit state moved with the orbit, over `trial_revolutions`; the
    objective is the drogue's peak-to-peak altitude over its last three revolutions, plus
    penalties for a bank beyond max(bank limit, the plain orbit's bank) (point-mass bank with
    the tow force) and a climb rate beyond the limit. Nelder-Mead, from the plain orbit.
    """
    from scipy.optimize import minimize

    plan = plan_orbit(scenario)
    tp = scenario.towplane
    wind = scenario.environment.wind
    period = 2 * math.pi * plan.geometry.radius_m / plan.airspeed_m_s

    def simulate(geometry, start, revolutions):
        phase, q, v = start
        host = PrescribedHost(geometry, plan.airspeed_m_s, dt_s, direction=plan.direction, phase_rad=phase,
                              speed_mode="airspeed", wind=wind)  # fmt: skip
        cable = scenario.cable_model()
        co = CoSimulation(host, cable, output_dt_s=max(dt_s, 0.25), shape_dt_s=1e9)
        co.initialize(q, v)
        result = co.run(revolutions * period)
        return result, host, cable

    phase0, _, _, q0, v0 = plan.initial_state()
    plain, host, cable = simulate(plan.geometry, (phase0, q0, v0), settle_revolutions)
    settled = (host.theta, cable.positions_m.copy(), cable.velocities_m_s.copy())
    plain_metrics = plain.metrics()
    bank_limit = max(math.degrees(tp.max_bank_rad), float(plain_metrics["max_bank_deg"]))
    base = plan.geometry
    count = [0]

    def geometry_of(x):
        return OrbitGeometry(base.radius_m, base.altitude_m, base.center_m, float(x[0]), float(x[1]))

    def moved_start(geometry):
        theta, q, v = settled
        p_old, _, _ = base.point(theta)
        p_new, _, _ = geometry.point(theta)
        return theta, q + (p_new - p_old), v

    def objective(x):
        count[0] += 1
        geometry = geometry_of(x)
        try:
            result, _, _ = simulate(geometry, moved_start(geometry), trial_revolutions)
        except ValueError:
            return 1e6
        if not result.completed:
            return 1e6
        m = result.metrics()
        climb = float(np.max(np.abs(result.log.column("vz_m_s"))))
        penalty = 100.0 * max(0.0, m["max_bank_deg"] - bank_limit)
        penalty += 100.0 * max(0.0, climb - tp.max_climb_rate_m_s)
        return m["drogue_altitude_excursion_m"] + penalty

    best = None
    for start_phase in (0.0, math.pi / 2, math.pi, 3 * math.pi / 2):  # coarse look at the phase first
        value = objective((10.0, start_phase))
        if best is None or value < best[0]:
            best = (value, start_phase)
    x0 = np.array([10.0, best[1]])
    simplex = np.array([x0, x0 + (8.0, 0.0), x0 + (0.0, 0.8)])
    found = minimize(objective, x0, method="Nelder-Mead",
                     options={"initial_simplex": simplex, "maxfev": max_evaluations, "xatol": 0.2,
                              "fatol": 0.05})  # fmt: skip
    geometry = geometry_of(found.x)
    final, _, _ = simulate(geometry, moved_start(geometry), settle_revolutions)
    comp_metrics = final.metrics()
    comp_metrics["max_climb_rate_m_s"] = float(np.max(np.abs(final.log.column("vz_m_s"))))
    reduction = (
        1.0 - comp_metrics["drogue_altitude_excursion_m"] / plain_metrics["drogue_altitude_excursion_m"]
    )
    return Compensation(geometry, plain_metrics, comp_metrics, reduction, count[0])
