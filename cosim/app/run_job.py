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

- ``"wind_orbit"``, and ``"circle"`` or ``"orbit"`` in wind: a periodic towplane path
  (:mod:`cosim.app.wind_plan`): the optimised wind orbit, or the plain orbit timed by
  ``path.timing``. The cable starts in the periodic steady state of that path (prescribed
  motion), not in the calm equilibrium, so the run is settled from its first revolution; the
  summary reports the drift of the drogue's mean position per revolution and the flown excursion
  against the prescribed-motion prediction. The JSBSim towplane flies an airspeed-held orbit in
  the autopilot's orbit mode and every other periodic path in its path mode.

Hosts: ``"jsbsim"`` (the JSBSim towplane and its autopilot, the default) or ``"prescribed"``
(the tow point moved exactly along the orbit or path: the cable-only check). ``"auto"`` uses
JSBSim when the autopilot is available.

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
from cosim.app.path_commands import PLANNED_KINDS, CircleCommand, OrbitCommand, WindOrbitCommand
from cosim.app.plan_job import infeasibility_line, make_plan, plan_summary
from cosim.app.plots import plot_run
from cosim.app.progress import Progress, log
from cosim.app.resources import check_resources
from cosim.app.scenario import Scenario, calm_cable_model, check_above_ground
from cosim.app.wind_plan import (
    PeriodicPlan,
    needs_periodic_plan,
    nominal_equilibrium,
    periodic_limits,
    periodic_plots,
    periodic_report,
    plain_plan,
    wind_orbit_plan,
)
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
from cosim.planning.wind_orbit import CircleGeometry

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
    elif isinstance(command, OrbitCommand | WindOrbitCommand):
        tp = scenario.towplane
        sol = nominal_equilibrium(scenario, direction)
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


def choose_plan(scenario: Scenario, *, strict: bool = False) -> OrbitPlan | PathPlan | PeriodicPlan:
    """A flatness plan for transitions, a periodic path in wind, else the constant orbit (see above)."""
    if scenario.path.kind in PLANNED_KINDS:
        return plan_path(scenario, strict=strict)
    if isinstance(scenario.path, WindOrbitCommand):
        return wind_orbit_plan(scenario)
    orbit = plan_orbit(scenario)
    if needs_periodic_plan(scenario):
        g = orbit.geometry
        geometry = CircleGeometry(g.radius_m, g.altitude_m, g.center_m, g.tilt_amplitude_m, g.tilt_phase_rad)
        return plain_plan(
            scenario, geometry, orbit.airspeed_m_s, orbit.direction, orbit.equilibrium, orbit.source
        )
    return orbit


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
    if isinstance(plan, PeriodicPlan) and force_lag == "compensate":
        # In the settled wind states the extrapolated force 2 F_k - F_(k-1) makes the coupled loop
        # unstable (a three-frame oscillation of the top tension that grows to a slack cable within
        # 1-30 s); the plain one-frame lag is stable, and its error (F' dt, about 0.2 N) is negligible.
        force_lag = "ignore"
    if host == "auto":
        host = "jsbsim"
    if host not in ("jsbsim", "prescribed"):
        raise InputError(f"host must be 'jsbsim' or 'prescribed', not {host!r}")
    _warm_up_kernels(scenario)
    sim = scenario.simulation
    wind = scenario.environment.wind
    phase, top_p, top_v, q, v = plan.initial_state()
    cable = scenario.cable_model()
    if isinstance(plan, PathPlan | PeriodicPlan):
        if host == "prescribed":
            motion, t0 = _plan_motion(plan)
            the_host = TrajectoryHost(motion, sim.dt_s, time_s=t0, wind=wind)
        elif isinstance(plan, PeriodicPlan) and plan.timing == "airspeed":
            g = plan.geometry
            geometry = OrbitGeometry(
                g.radius_m, g.altitude_m, g.center_m, g.tilt_amplitude_m, g.tilt_phase_rad
            )
            the_host = _jsbsim_host(
                scenario, geometry, plan.airspeed_m_s, plan.direction, phase, top_p, plan.initial_tow_force_N
            )
        else:
            the_host = _jsbsim_path_host(scenario, plan)
        if host != "prescribed":
            hitch, _, _ = the_host.hitch_state()
            q = q + (hitch - top_p)  # hang the cable from the hitch actually trimmed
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
        # The force of the equilibrium cable on the tow point: -tau_1 t_1.
        up = top_p - q[0]
        force = -plan.equilibrium.top_tension_N * up / np.linalg.norm(up)
        the_host = _jsbsim_host(
            scenario, plan.geometry, plan.airspeed_m_s, plan.direction, phase, top_p, force
        )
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


def _plan_motion(plan: PathPlan | PeriodicPlan):
    """The tow point's motion ``f(t) -> (p, v, a)`` of a plan and its start time."""
    if isinstance(plan, PeriodicPlan):
        return plan.motion, 0.0
    return plan.trajectory.tow_motion(), float(plan.trajectory.time_s[0])


def _jsbsim_host(
    scenario: Scenario,
    geo: OrbitGeometry,
    airspeed_m_s: float,
    direction: int,
    phase: float,
    top_p: np.ndarray,
    force: np.ndarray,
):
    """The JSBSim towplane trimmed on the orbit `geo` with the tow force `force`, in the orbit mode."""
    tp_cfg = scenario.towplane
    wind = scenario.environment.wind
    towplane = Towplane(tp_cfg.model, dt_s=scenario.simulation.dt_s)
    trim = towplane.initialize_orbit(
        geo.radius_m,
        airspeed_m_s,
        float(top_p[2]),
        phase,
        tow_force_enu_N=force,
        center_enu_m=geo.center_m,
        direction=direction,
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
        airspeed_m_s=airspeed_m_s,
        altitude_m=geo.altitude_m,
        center_enu_m=geo.center_m,
        direction=direction,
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


def _path_samples(scenario: Scenario, plan: PathPlan | PeriodicPlan):
    """(t, p, v, a, initial tow force, period or None) of the tow-point path the autopilot follows."""
    if isinstance(plan, PathPlan):
        traj = plan.trajectory
        t, p, v, a = traj.time_s, traj.tow_position_m, traj.tow_velocity_m_s, traj.tow_acceleration_m_s2
        return t, p, v, a, traj.force_on_towplane_N[0], None
    dt = scenario.simulation.plan_dt_s
    if plan.switch_s is None:  # one period, repeated by the autopilot
        steps = max(8, int(round(plan.period_s / dt)))
        t = np.arange(steps) * (plan.period_s / steps)
        period = plan.period_s
    else:
        t = np.arange(0.0, scenario.simulation.duration_s + plan.period_s, dt)
        period = None
    p, v, a = plan.motion(t)
    return t, p, v, a, plan.initial_tow_force_N, period


def _jsbsim_path_host(scenario: Scenario, plan: PathPlan | PeriodicPlan) -> JSBSimHost:
    """The JSBSim towplane trimmed on the path's first turn and flown along it (the path mode)."""
    tp_cfg = scenario.towplane
    wind = scenario.environment.wind
    t, p, v, a, force0, period = _path_samples(scenario, plan)
    air = v[0] - wind.velocity(p[0, 2])
    speed = float(np.linalg.norm(air))
    normal = a[0, :2] - (a[0, :2] @ v[0, :2]) * v[0, :2] / float(v[0, :2] @ v[0, :2])
    lateral = float(np.linalg.norm(normal))
    radius = float(np.linalg.norm(v[0, :2]) ** 2 / lateral) if lateral > 1e-9 else math.inf
    towplane = Towplane(tp_cfg.model, dt_s=scenario.simulation.dt_s)
    # trim on the osculating circle of the path's start (its centre of curvature)
    cx, cy = scenario.path.center_m if lateral <= 1e-9 else p[0, :2] + radius * normal / lateral
    azimuth = math.atan2(p[0, 1] - cy, p[0, 0] - cx)
    trim = towplane.initialize_orbit(
        radius, speed, float(p[0, 2]), azimuth, tow_force_enu_N=force0,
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
    autopilot.command_path(t, cg_path, v, a, period_s=period)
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


def orbit_limits_report(
    scenario: Scenario, plan: OrbitPlan | PathPlan | PeriodicPlan, *, strict: bool = False
):
    """The towplane limits of a constant orbit or a periodic path, checked before flying.

    None for a flatness plan (its plan reports its limits).

    Under `strict` an orbit beyond a limit is refused (:class:`InfeasibleError`, exit code 2);
    otherwise a warning names the limits exceeded and the run flies it.
    """
    if isinstance(plan, PeriodicPlan):
        report = periodic_limits(scenario, plan)
        geo = plan.geometry
    elif isinstance(plan, OrbitPlan):
        geo = plan.geometry
        report = orbit_limits(
            plan.equilibrium, radius_m=geo.radius_m, airspeed_m_s=plan.airspeed_m_s,
            altitude_m=geo.altitude_m, direction=plan.direction, limits=limits_from_scenario(scenario),
            tilt_amplitude_m=geo.tilt_amplitude_m, tilt_phase_rad=geo.tilt_phase_rad,
            wind=scenario.environment.wind, atmosphere=scenario.environment.atmosphere,
        )  # fmt: skip
    else:
        return None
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
    elif isinstance(plan, PeriodicPlan):
        payload.update(periodic_report(plan, result.log, metrics))
        if plots:
            files.update(periodic_plots(plan, result.log, payload, directory, scenario.name))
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
    if "settled" in p:
        s, f = p["settled"], p["flown_vs_prediction"]
        towplane = (
            f"  towplane path       {p['path']['source']}; host {p['host']}\n"
            f"  settled             the drogue's mean position drifts {s['first_drift_m']:.3f} m in the "
            f"first revolution, at most {s['max_drift_m']:.3f} m per revolution\n"
            f"  flown vs predicted  drogue excursion {f['drogue_excursion_flown_m']:.1f} m flown, "
            f"{f['drogue_excursion_predicted_m']:.1f} m predicted (prescribed motion)"
        )
    elif "orbit" in p:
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
