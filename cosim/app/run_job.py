"""The ``cosim run`` job: choose what to fly, start in the coupled equilibrium, co-simulate, write.

What the towplane flies (per ``[path] kind``):

- ``"circle"`` (the default scenario: the drogue on a 10 m circle at 32 s). The tow point's orbit
  is the one of the lumped relative equilibrium for that drogue circle
  (:func:`cosim.physics.equilibrium.lumped_from_drogue`, calm air), flown in the autopilot's
  orbit mode. The flatness inverse of a circular drogue path *is* that equilibrium (DESIGN.md
  section 7, to 1e-6), so planning it would give the same circle. ``path.center_m`` shifts it.
- ``"orbit"``: the ``[towplane]`` nominal orbit (``airspeed_m_s``, ``orbit_radius_m``) about
  ``path.center_m``; the cable starts in the equilibrium of that orbit with the smallest drogue
  radius (:func:`cosim.physics.equilibrium.solve_orbit`, calm air).
- ``"transition"`` and ``"equilibrium_transition"``: the flatness planner's tow-point path
  (:func:`cosim.app.plan_job.make_plan`: inverse, replay and limit check), flown in the
  autopilot's path mode. An infeasible plan is flown anyway (the autopilot clips bank and
  airspeed) unless ``strict``.
- ``run_job(plan_dir=...)`` (``cosim run --plan DIR``) flies the plan folder of an earlier
  ``cosim plan`` instead of planning again (:func:`read_plan_folder`).

**Start-up in the coupled equilibrium.** The JSBSim towplane is trimmed so that its *tow hitch*
(not its CG) is at the tow point of the start state with that state's velocity
(:func:`cosim.flight.trim.initialize_tow_point_orbit`), at the tow force of the cable hanging
there; the cable starts in that state (the equilibrium, or the plan's own first state) hanging
from the trimmed hitch, with its velocities and the tow point's acceleration. The autopilot is
designed at that operating point (:func:`cosim.flight.autopilot_design.design_at`) and guides the
hitch. A steady orbit is steady from t = 0.

**In wind** (``"wind_orbit"``, and ``"circle"`` or ``"orbit"`` in wind) the towplane flies a
periodic path (:mod:`cosim.app.wind_plan`): the optimised wind orbit, or the plain orbit timed by
``path.timing``. The cable starts in the periodic steady state of that path (prescribed motion),
not in the calm equilibrium, so the run is settled from its first revolution; the summary reports
the drift of the drogue's mean position per revolution and the flown excursion against the
prescribed-motion prediction. The JSBSim towplane is trimmed on the path's first turn and flies
the path, whatever its timing, in the autopilot's path mode (in the orbit mode an airspeed-held
orbit falls behind its prescribed timing by about 20 m per revolution, and the cable leaves the
periodic state computed for it).

Hosts: ``"jsbsim"`` (the JSBSim towplane and its autopilot, the default) or ``"prescribed"`` (the
tow point moved exactly along the orbit or the plan: the cable-only check). ``"auto"`` is JSBSim.

Files: ``timeseries.csv``, ``cable_shapes.csv``, ``summary.json``, the figures, and the plan flown
(``towplane_path.csv``, ``drogue_path.csv``; for an orbit, one revolution of its equilibrium).
The summary reports the tow point's tracking against the plan (along-track, cross-track,
vertical) and the drogue's deviation from its planned path, and flags a drogue circle that has
not settled or is poorly fitted.

Exit codes: 0 for a completed run; 1 for a run that stopped early (slack cable, NaN, stall,
ground contact, autopilot saturation). A stopped run still writes every file, with the data up
to the stop, and its ``status`` and ``message`` in ``summary.json``.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from cosim.app.output import JobResult, prepare_output, safe_name, write_json
from cosim.app.path_commands import PLANNED_KINDS, CircleCommand, OrbitCommand, WindOrbitCommand
from cosim.app.plan_job import infeasibility_line, make_plan, plan_summary
from cosim.app.plots import RunFigureContext, plot_run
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
from cosim.coupling.metrics import orbit_tracking, path_tracking
from cosim.coupling.runlog import RunLog, read_table, write_table
from cosim.coupling.status import RunStatus
from cosim.errors import InfeasibleError, InputError
from cosim.flight.autopilot import Autopilot
from cosim.flight.design_cache import design_gains_at
from cosim.flight.design_point import BASELINE, OperatingPoint
from cosim.flight.towplane import Towplane
from cosim.flight.trim import PRIMING_FRAMES
from cosim.physics import equilibrium as eq
from cosim.physics.cable import CableModel, CableParameters, straight_hanging_state
from cosim.physics.equilibrium.orbit import SCAN_POINTS_LUMPED
from cosim.planning.flatness import HermiteTrajectory
from cosim.planning.limits import limits_from_scenario
from cosim.planning.orbit_limits import orbit_limits
from cosim.planning.planned_path import PlannedPath
from cosim.planning.wind_orbit import CircleGeometry

#: Metrics copied into the payload and summary.json, in this order.
SUMMARY_KEYS = (
    "status",
    "message",
    "drogue_radius_m",
    "drogue_center_m",
    "drogue_circle",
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
    "initial_tension_N",
    "max_tension_N",
    "realtime_factor",
    "wall_time_s",
    "duration_s",
    "steps",
)

#: Sample interval of the equilibrium written as an orbit run's plan files [s].
ORBIT_PLAN_DT_S = 0.05


@dataclass(frozen=True)
class StartState:
    """The tow point and the cable at the start of a run (ENU).

    Attributes
    ----------
    tow_position_m, tow_velocity_m_s, tow_acceleration_m_s2 : numpy.ndarray (3,)
    positions_m, velocities_m_s : numpy.ndarray (n, 3)
        Nodes 1..n.
    tow_force_N : numpy.ndarray (3,)
        The cable's pull on the towplane in this state, -tau_1 t_1.
    center_m : tuple of float
        The centre of the tow point's turn (its orbit's centre, or its centre of curvature).
    turn_rate_rad_s : float
        The tow point's rate of turn about +z.
    wind_m_s : numpy.ndarray (3,)
        The wind at the tow point (zero in calm air).
    """

    tow_position_m: np.ndarray
    tow_velocity_m_s: np.ndarray
    tow_acceleration_m_s2: np.ndarray
    positions_m: np.ndarray
    velocities_m_s: np.ndarray
    tow_force_N: np.ndarray
    center_m: tuple[float, float]
    turn_rate_rad_s: float
    wind_m_s: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @property
    def azimuth_rad(self) -> float:
        """The tow point's angle about the centre, from east towards north."""
        return math.atan2(
            self.tow_position_m[1] - self.center_m[1], self.tow_position_m[0] - self.center_m[0]
        )

    @property
    def turn_radius_m(self) -> float:
        """Horizontal distance of the tow point from the centre."""
        return math.hypot(
            self.tow_position_m[0] - self.center_m[0], self.tow_position_m[1] - self.center_m[1]
        )

    def operating_point(self) -> OperatingPoint:
        """The autopilot's design point of this state (:class:`cosim.flight.design_point.OperatingPoint`).

        Its airspeed is the tow point's speed through the air (the velocity less `wind_m_s`).
        """
        return OperatingPoint.of_tow_point(
            self.tow_position_m, self.tow_velocity_m_s - self.wind_m_s, self.tow_force_N, self.center_m
        )


def tow_force(tow_position_m: np.ndarray, first_node_m: np.ndarray, tension_N: float) -> np.ndarray:
    """The cable's pull on the towplane: the top link's tension along the link, towards its first node."""
    down = np.asarray(first_node_m, float) - np.asarray(tow_position_m, float)
    return tension_N * down / np.linalg.norm(down)


@dataclass
class OrbitPlan:
    """The towplane orbit to fly and the equilibrium the cable starts in.

    Attributes
    ----------
    geometry : OrbitGeometry
        The tow point's orbit.
    airspeed_m_s : float
        The tow point's speed on it (calm air).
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

    def initial_state(self) -> StartState:
        """The equilibrium at t = 0, centre applied, lifted to a tilted orbit's altitude there."""
        top_p, top_v, top_a, q, v = self.equilibrium.inertial_state(0.0)
        center = self.geometry.center_m
        phase = math.atan2(top_p[1], top_p[0])
        shift = np.array([center[0], center[1], self.geometry.point(phase)[0][2] - top_p[2]])
        return StartState(
            tow_position_m=top_p + shift,
            tow_velocity_m_s=top_v,
            tow_acceleration_m_s2=top_a,
            positions_m=q + shift,
            velocities_m_s=v,
            tow_force_N=tow_force(top_p, q[0], self.equilibrium.top_tension_N),
            center_m=(float(center[0]), float(center[1])),
            turn_rate_rad_s=float(self.equilibrium.omega_rad_s),
        )

    def planned_path(self) -> PlannedPath:
        """One revolution of the equilibrium (the tow point's circle, the drogue's, the force).

        A tilted orbit's altitude schedule is not in it (the equilibrium is level).
        """
        sol = self.equilibrium
        period = abs(sol.period_s)
        steps = max(8, int(round(period / ORBIT_PLAN_DT_S)))
        t = np.arange(steps) * (period / steps)
        center = self.geometry.center_m
        shift = np.array([center[0], center[1], 0.0])
        rows = [sol.inertial_state(float(ti)) for ti in t]
        p = np.array([r[0] for r in rows]) + shift
        f = np.array([tow_force(r[0], r[3][0], sol.top_tension_N) for r in rows])
        q0, v0 = rows[0][3] + shift, rows[0][4]
        return PlannedPath(
            time_s=t,
            tow_position_m=p,
            tow_velocity_m_s=np.array([r[1] for r in rows]),
            tow_acceleration_m_s2=np.array([r[2] for r in rows]),
            force_on_towplane_N=f,
            top_tension_N=np.full(len(t), sol.top_tension_N),
            drogue_m=np.array([r[3][-1] for r in rows]) + shift,
            initial_positions_m=np.vstack([p[:1], q0]),
            initial_velocities_m_s=np.vstack([rows[0][1][None, :], v0]),
            period_s=period,
        )


@dataclass
class PathPlan:
    """A tow-point path to fly (a flatness plan, or a plan folder read back).

    Attributes
    ----------
    path : cosim.planning.planned_path.PlannedPath
        The tow point's motion, the planned drogue path and the initial cable state.
    direction : int
        +1 counter-clockwise, -1 clockwise.
    source : str
        How the path was made.
    plan : cosim.app.plan_job.Plan or None
        The inverse, its replay and the limit check, when planned in this run.
    summary : dict or None
        The plan's own report (``plan.json``).
    """

    path: PlannedPath
    direction: int
    source: str
    plan: Any = None
    summary: dict | None = None

    def initial_state(self) -> StartState:
        """The plan's first state; the centre and rate of the tow point's turn from its curvature."""
        path = self.path
        p, v, a = path.tow_position_m[0], path.tow_velocity_m_s[0], path.tow_acceleration_m_s2[0]
        speed2 = float(v[0] ** 2 + v[1] ** 2)
        rate = float(v[0] * a[1] - v[1] * a[0]) / speed2
        if abs(rate) < 1e-6:
            rate = math.copysign(1e-6, rate if rate else self.direction)  # nearly straight: a wide turn
        center = (float(p[0] - v[1] / rate), float(p[1] + v[0] / rate))
        return StartState(
            tow_position_m=p.copy(),
            tow_velocity_m_s=v.copy(),
            tow_acceleration_m_s2=a.copy(),
            positions_m=path.initial_positions_m[1:].copy(),
            velocities_m_s=path.initial_velocities_m_s[1:].copy(),
            tow_force_N=path.force_on_towplane_N[0].copy(),
            center_m=center,
            turn_rate_rad_s=rate,
        )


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
    return PathPlan(
        plan.trajectory.planned_path(),
        scenario.towplane.direction,
        source,
        plan,
        plan_summary(scenario, plan),
    )


#: The files of a plan folder that ``cosim run --plan`` reads.
PLAN_FILES = ("towplane_path.csv", "drogue_path.csv", "initial_cable.csv", "plan.json")


def read_plan_folder(scenario: Scenario, directory: Path, *, strict: bool = False) -> PathPlan:
    """The plan a ``cosim plan`` wrote into `directory`, checked against the scenario's cable.

    Raises
    ------
    InputError
        A missing or unreadable file, a column missing, a cable with another number of links
        than the scenario's, or (under `strict`) a plan reported infeasible.
    """
    directory = Path(directory)
    for name in PLAN_FILES:
        if not (directory / name).is_file():
            raise InputError(f"--plan {directory}: no {name} (a folder written by `cosim plan`)")
    try:
        summary = json.loads((directory / "plan.json").read_text())
        inverse = summary.get("inverse", {})
        period = None
        if inverse.get("periodic"):
            period = float(inverse["t_end_s"]) - float(inverse["t_start_s"]) + float(inverse["dt_s"])
        tables = {name: read_table(directory / f"{name}.csv") for name in ("towplane_path", "drogue_path",
                                                                             "initial_cable")}  # fmt: skip
        path = PlannedPath.from_tables(
            tables["towplane_path"], tables["drogue_path"], tables["initial_cable"], period
        )
    except KeyError as exc:
        raise InputError(f"--plan {directory}: missing column or key {exc}") from None
    except (ValueError, json.JSONDecodeError) as exc:
        raise InputError(f"--plan {directory}: {exc}") from None
    if path.links != scenario.cable.links:
        raise InputError(
            f"--plan {directory}: the plan's cable has {path.links} links, "
            f"the scenario's {scenario.cable.links}"
        )
    if summary.get("status") == "infeasible":
        violated = ", ".join(summary.get("violated_limits", []))
        line = f"plan {directory} is reported infeasible (violated: {violated})"
        if strict:
            raise InfeasibleError(line)
        log(f"warning: flying an infeasible {line}")
    return PathPlan(path, scenario.towplane.direction, f"plan folder {directory}", summary=summary)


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


#: Any plan ``cosim run`` flies.
RunPlan = OrbitPlan | PathPlan | PeriodicPlan


def choose_plan(scenario: Scenario, *, strict: bool = False, plan_dir: Path | None = None) -> RunPlan:
    """A plan folder if given, a flatness plan for transitions, a periodic path in wind, else the orbit."""
    if plan_dir is not None:
        return read_plan_folder(scenario, plan_dir, strict=strict)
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
    plan: RunPlan | None = None,
    *,
    host: str = "auto",
    force_lag: str = "compensate",
    strict: bool = False,
    stage: Callable[[str], None] | None = None,
) -> tuple[CoSimulation, RunPlan]:
    """The host, the cable and the coupling, initialised at t = 0 in the coupled start state.

    Parameters
    ----------
    scenario : Scenario
    plan : OrbitPlan, PathPlan or PeriodicPlan, optional
        Default :func:`choose_plan`.
    host : {"auto", "jsbsim", "prescribed"}
    force_lag : {"compensate", "ignore"}
    strict : bool
        Refuse an infeasible flatness plan (exit code 2).
    stage : callable, optional
        ``stage(name)`` as each step of the set-up begins (the run's progress on stderr).
    """
    stage = stage or (lambda name: None)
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
    stage("cable kernels")
    _warm_up_kernels(scenario)
    sim = scenario.simulation
    wind = scenario.environment.wind
    start = _periodic_start(scenario, plan) if isinstance(plan, PeriodicPlan) else plan.initial_state()
    q, v = start.positions_m, start.velocities_m_s
    cable = scenario.cable_model()
    if host == "jsbsim":
        the_host = _jsbsim_host(scenario, plan, start, stage)
        hitch, _, _ = the_host.hitch_state()
        q = q + (hitch - start.tow_position_m)  # the trimmed hitch's residual miss (well below a mm)
    elif isinstance(plan, PeriodicPlan):
        the_host = TrajectoryHost(plan.motion, sim.dt_s, time_s=0.0, wind=wind)
    elif isinstance(plan, PathPlan):
        path = plan.path
        motion = HermiteTrajectory(
            path.time_s, path.tow_position_m, path.tow_velocity_m_s, path.tow_acceleration_m_s2, path.period_s
        )
        the_host = TrajectoryHost(motion, sim.dt_s, time_s=float(path.time_s[0]), wind=wind)
    else:
        the_host = PrescribedHost(
            plan.geometry,
            plan.airspeed_m_s,
            sim.dt_s,
            direction=plan.direction,
            phase_rad=start.azimuth_rad,
            speed_mode="ground" if wind.is_calm else "airspeed",
            wind=wind,
        )
    stage("cable state")
    co = CoSimulation(
        the_host, cable, output_dt_s=sim.output_dt_s, shape_dt_s=sim.shape_dt_s, force_lag=force_lag
    )
    co.initialize(q, v, tow_acceleration=start.tow_acceleration_m_s2)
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


def _periodic_start(scenario: Scenario, plan: PeriodicPlan) -> StartState:
    """The start of a periodic wind path, its turn measured in the air.

    The towplane is trimmed in a steady turn through the air (its airspeed the turn rate times
    the radius) with its ground track along the tangent of that circle. So the circle's tangent
    is the path's ground track, and its rate and radius are those of the tow point's
    *air-relative* velocity v - w: rate (v - w) x a / |v - w|^2 (in a wind that varies with height
    only, the ground and the air-relative acceleration of a level path are the same), radius
    |v - w| / rate. The trimmed ground velocity is then the path's, whatever the wind's angle to
    the track, and the autopilot is designed at the tow point's airspeed.
    """
    start = _path_plan(scenario, plan).initial_state()
    p, v, a = start.tow_position_m, start.tow_velocity_m_s, start.tow_acceleration_m_s2
    wind = np.asarray(scenario.environment.wind.velocity(float(p[2])), float)
    air = v - wind
    rate = float(air[0] * a[1] - air[1] * a[0]) / float(air[0] ** 2 + air[1] ** 2)
    if abs(rate) < 1e-6:
        rate = math.copysign(1e-6, rate if rate else plan.direction)
    radius = float(np.hypot(air[0], air[1])) / abs(rate)
    track = np.array([v[0], v[1]]) / float(np.hypot(v[0], v[1]))
    left = np.array([-track[1], track[0]])
    center = p[:2] + math.copysign(radius, rate) * left
    return replace(start, center_m=(float(center[0]), float(center[1])), turn_rate_rad_s=rate, wind_m_s=wind)


def _path_plan(scenario: Scenario, plan: PeriodicPlan) -> PathPlan:
    """A periodic wind path as the tow-point path the autopilot follows (its :class:`PlannedPath`)."""
    path = plan.planned_path(scenario.simulation.duration_s, scenario.simulation.plan_dt_s)
    return PathPlan(path, plan.direction, plan.source)


def _jsbsim_host(
    scenario: Scenario, plan: RunPlan, start: StartState, stage: Callable[[str], None]
) -> JSBSimHost:
    """The JSBSim towplane with its hitch trimmed on the start state's turn, and its autopilot.

    The trim puts the hitch at the start's tow point, turning at its rate about its centre, with
    the start's tow force; the autopilot is designed at that operating point and flies the orbit
    (orbit mode) or the path (path mode: a flatness plan, a plan folder, every periodic wind path).
    """
    tp_cfg = scenario.towplane
    wind = scenario.environment.wind
    stage("towplane trim")
    towplane = Towplane(tp_cfg.model, dt_s=scenario.simulation.dt_s)
    trim = towplane.initialize_tow_point_orbit(
        start.turn_radius_m, start.turn_rate_rad_s, float(start.tow_position_m[2]), start.azimuth_rad,
        tow_force_enu_N=start.tow_force_N, center_enu_m=start.center_m, wind=None if wind.is_calm else wind,
        prime_frames=PRIMING_FRAMES,
    )  # fmt: skip
    if not trim.success:
        log(
            f"warning: towplane trim residual {trim.trim.residual_norm:.3g} ({trim.trim.message}), "
            f"hitch {trim.hitch_error_m:.3g} m off the tow point"
        )
    stage("autopilot design")
    gains = _design_gains(start.operating_point(), tp_cfg.model, scenario.simulation.dt_s)
    autopilot = Autopilot(
        towplane,
        max_bank_rad=tp_cfg.max_bank_rad,
        min_airspeed_m_s=tp_cfg.min_airspeed_m_s,
        max_airspeed_m_s=tp_cfg.max_airspeed_m_s,
        max_climb_rate_m_s=tp_cfg.max_climb_rate_m_s,
        bank_protection_rad=tp_cfg.bank_protection_rad,
        gains=gains,
    )
    if isinstance(plan, PeriodicPlan):
        plan = _path_plan(scenario, plan)
    if isinstance(plan, PathPlan):
        path = plan.path
        autopilot.command_path(
            path.time_s, path.tow_position_m, path.tow_velocity_m_s, path.tow_acceleration_m_s2,
            period_s=path.period_s,
        )  # fmt: skip
    else:
        geo = plan.geometry
        autopilot.command_orbit(
            radius_m=geo.radius_m,
            # The CG's airspeed of the turn: the hitch's rate on the CG's circle (calm air: the trim's).
            airspeed_m_s=abs(start.turn_rate_rad_s) * trim.cg_radius_m,
            altitude_m=geo.altitude_m,
            center_enu_m=geo.center_m,
            direction=plan.direction,
            tilt_amplitude_m=geo.tilt_amplitude_m,
            tilt_phase_rad=geo.tilt_phase_rad,
        )
    return JSBSimHost(towplane, autopilot, wind=wind, min_airspeed_m_s=0.8 * tp_cfg.min_airspeed_m_s)


def _design_gains(point: OperatingPoint, model: str, dt_s: float):
    """The autopilot designed at the start's operating point, or at the baseline's if it cannot trim there.

    From the design cache when it holds them (:mod:`cosim.flight.design_cache`; ``COSIM_FRESH_DESIGN=1``
    or ``cosim run --fresh-design`` designs afresh), without the margin analysis.
    """
    try:
        return design_gains_at(point, model, dt_s)
    except RuntimeError as exc:
        log(
            f"warning: autopilot design at the start's operating point failed ({exc}); "
            "using the baseline design"
        )
        return design_gains_at(BASELINE, model, dt_s)


def run_scenario(
    scenario: Scenario,
    *,
    host: str = "auto",
    plan: RunPlan | None = None,
    duration_s: float | None = None,
    force_lag: str = "compensate",
    progress: Progress | None = None,
    strict: bool = False,
    log: RunLog | None = None,
    stage: Callable[[str], None] | None = None,
) -> tuple[RunResult, RunPlan]:
    """Build and run the co-simulation of a scenario (no files written unless `log` streams them)."""
    co, plan = build_simulation(scenario, plan, host=host, force_lag=force_lag, strict=strict, stage=stage)
    duration = scenario.simulation.duration_s if duration_s is None else duration_s
    result = co.run(duration, progress=progress, log=log)
    return result, plan


def flown_plan(scenario: Scenario, plan: RunPlan) -> PlannedPath:
    """The plan a run is measured against: the path, the periodic wind path, or the orbit's equilibrium."""
    if isinstance(plan, PeriodicPlan):
        return _path_plan(scenario, plan).path
    return plan.path if isinstance(plan, PathPlan) else plan.planned_path()


def orbit_limits_report(scenario: Scenario, plan: RunPlan, *, strict: bool = False):
    """The towplane limits of a constant orbit or a periodic wind path, checked before flying.

    None for a flatness plan (its plan reports its limits). Under `strict` an orbit beyond a limit
    is refused (:class:`InfeasibleError`, exit code 2); otherwise a warning names the limits
    exceeded and the run flies it.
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
    default = Path("runs") / safe_name(scenario.name)
    directory = prepare_output(Path(output) if output is not None else default)
    head: dict[str, Any] = {"scenario": scenario.name, "source": scenario.source, "host": _host_name(host)}
    try:
        plan = choose_plan(scenario, strict=strict, plan_dir=plan_dir)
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

        def stage(name: str) -> None:
            if progress:
                log(f"cosim run {scenario.name}: set-up: {name}")

        result, plan = run_scenario(scenario, host=host, plan=plan, progress=report, log=record, stage=stage)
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
    flown_at = time.perf_counter()
    metrics = result.metrics(settle_s=sim.settle_s)
    planned = flown_plan(scenario, plan)
    files = {name: str(directory / f"{name}.csv") for name in ("timeseries", "cable_shapes")}
    files["towplane_path"] = str(write_table(directory / "towplane_path.csv", planned.towplane_table()))
    files["drogue_path"] = str(write_table(directory / "drogue_path.csv", planned.drogue_table()))
    payload: dict[str, Any] = {"scenario": scenario.name, "source": scenario.source}
    payload.update({k: metrics[k] for k in SUMMARY_KEYS if k in metrics})
    payload["host"] = _host_name(host)
    if isinstance(plan, PathPlan):
        payload["plan"] = _plan_payload(plan)
        tracking = path_tracking(result.log, plan.path)
    elif isinstance(plan, PeriodicPlan):
        payload.update(periodic_report(plan, result.log, metrics))
        tracking = path_tracking(result.log, planned)
    else:
        payload["orbit"] = _orbit_payload(plan)
        payload["orbit"]["flown"] = flown_orbit_equilibrium(scenario, result.log, metrics, plan)
        tracking = orbit_tracking(result.log, plan.geometry, plan.equilibrium)
    payload["tracking"] = tracking.summary()
    if limits is not None:
        payload["limits"] = _limits_payload(limits)
    if plots and len(result.log) >= 2:
        context = RunFigureContext(
            planned=planned,
            tracking=tracking,
            max_bank_deg=math.degrees(scenario.towplane.max_bank_rad),
            airspeed_limits_m_s=(scenario.towplane.min_airspeed_m_s, scenario.towplane.max_airspeed_m_s),
            stop=None if result.completed else (float(result.log.column("t_s")[-1]), str(result.status)),
        )
        for name, path in plot_run(result.log, directory, title=scenario.name, context=context).items():
            files[name] = str(path)
        if isinstance(plan, PeriodicPlan):
            files.update(periodic_plots(plan, result.log, payload, directory, scenario.name))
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
    return JobResult(payload, _summary_text(payload, directory), exit_code)


def flown_orbit_equilibrium(scenario: Scenario, log, metrics: dict, plan: OrbitPlan) -> dict[str, Any]:
    """The lumped equilibrium of the tow-point orbit actually flown, against the drogue flown.

    The orbit flown is the circle fitted to the tow point over the metrics' window, at the tow
    point's mean speed and altitude there (calm air only: in wind there is no such equilibrium).
    Of that orbit's equilibria the one nearest the planned drogue radius r_p is reported. An
    equilibrium beyond 2 r_p is farther from r_p than any in [0, 2 r_p], so the orbit's scan
    (:func:`cosim.physics.equilibrium.solve_orbit`) covers that range first, on the whole scan's
    grid (the same brackets there), and the whole range only if it finds none: 10 scan points
    instead of 800 for the default run (0.8 s of its report).
    """
    if not scenario.environment.wind.is_calm or not metrics.get("revolutions"):
        return {}
    t = log.column("t_s")
    start, end = metrics["window_s"]
    mask = (t >= start) & (t <= end)
    speed = float(np.mean(np.hypot(log.column("hitch_vx_m_s")[mask], log.column("hitch_vy_m_s")[mask])))
    altitude = float(np.mean(log.column("hitch_z_m")[mask]))
    radius = float(metrics["towplane_radius_m"])
    model = calm_cable_model(scenario)
    planned = plan.equilibrium.drogue_radius_m
    spacing = (radius + model.cable.length_m) / SCAN_POINTS_LUMPED  # the whole scan's grid
    near = min(SCAN_POINTS_LUMPED, math.ceil(2.0 * planned / spacing) + 1)
    solutions = eq.solve_orbit(
        model, speed, radius, altitude, kind="lumped", scan_points=near, max_drogue_radius_m=near * spacing
    )
    if not solutions and near < SCAN_POINTS_LUMPED:
        solutions = eq.solve_orbit(model, speed, radius, altitude, kind="lumped")
    if not solutions:
        return {"radius_m": radius, "speed_m_s": speed, "altitude_m": altitude}
    nearest = min(solutions, key=lambda e: abs(e.drogue_radius_m - plan.equilibrium.drogue_radius_m))
    flown = metrics.get("drogue_radius_m", math.nan)
    return {
        "radius_m": radius,
        "speed_m_s": speed,
        "altitude_m": altitude,
        "equilibrium_drogue_radius_m": nearest.drogue_radius_m,
        "drogue_radius_minus_equilibrium_m": flown - nearest.drogue_radius_m,
    }


def _plan_payload(plan: PathPlan) -> dict[str, Any]:
    out: dict[str, Any] = {"source": plan.source, "periodic": plan.path.period_s is not None}
    if plan.summary is not None:
        keys = (
            "status",
            "replay_error_max_m",
            "request_deviation_max_m",
            "airspeed_range_m_s",
            "bank_range_deg",
            "violated_limits",
        )
        out.update({k: plan.summary[k] for k in keys if k in plan.summary})
    return out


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
        "equilibrium_drogue_altitude_m": plan.equilibrium.drogue_altitude_m,
        "equilibrium_top_tension_N": plan.equilibrium.top_tension_N,
    }


def _host_name(host: str) -> str:
    return "jsbsim" if host == "auto" else host


def _summary_text(p: dict[str, Any], directory: Path) -> str:
    tr = p["tracking"]
    if "settled" in p:
        s, f = p["settled"], p["flown_vs_prediction"]
        tow = tr["tow_point"]
        towplane = (
            f"  towplane path       {p['path']['source']}; host {p['host']}\n"
            f"  tow point vs plan   rms {tow['rms_m']:.2f} m, max {tow['max_m']:.2f} m\n"
            f"  settled             the drogue's mean position drifts {s['first_drift_m']:.3f} m in the "
            f"first revolution, at most {s['max_drift_m']:.3f} m per revolution\n"
            f"  flown vs predicted  drogue excursion {f['drogue_excursion_flown_m']:.1f} m flown, "
            f"{f['drogue_excursion_predicted_m']:.1f} m predicted (prescribed motion)"
        )
    elif "orbit" in p:
        o = p["orbit"]
        towplane = (
            f"  towplane orbit      {o['radius_m']:.2f} m at {o['airspeed_m_s']:.2f} m/s "
            f"({o['source']}; host {p['host']})\n"
            f"  tow point vs orbit  radial rms {tr['tow_point']['radial_rms_m']:.3f} m, "
            f"max {tr['tow_point']['radial_max_m']:.3f} m; "
            f"vertical max {tr['tow_point']['vertical_max_m']:.3f} m"
        )
        flown = o.get("flown", {})
        if "equilibrium_drogue_radius_m" in flown:
            towplane += (
                f"\n  orbit flown         {flown['radius_m']:.2f} m at {flown['speed_m_s']:.2f} m/s: its "
                f"equilibrium drogue radius {flown['equilibrium_drogue_radius_m']:.3f} m"
            )
    else:
        tow, drogue = tr["tow_point"], tr["drogue"]
        towplane = (
            f"  towplane path       {p['plan']['source']}; host {p['host']}\n"
            f"  tow point vs plan   rms {tow['rms_m']:.2f} m, max {tow['max_m']:.2f} m (along rms "
            f"{tow['along_track_rms_m']:.2f}, cross {tow['cross_track_rms_m']:.2f}, vertical "
            f"{tow['vertical_rms_m']:.2f} m)\n"
            f"  drogue vs plan      rms {drogue['rms_m']:.2f} m, max {drogue['max_m']:.2f} m"
        )
    circle = p.get("drogue_circle", {})
    status = circle.get("status", "settled")
    where = f"over {p['revolutions']} revolution(s)"
    if status == "poor_fit":
        radius_line = (
            f"  drogue circle       poor fit, no radius: residual {circle.get('fit_rms_m', math.nan):.3g} m "
            f"{where}"
        )
    else:
        radius_line = (
            f"  drogue radius       {p['drogue_radius_m']:.3f} m about ({p['drogue_center_m'][0]:.2f}, "
            f"{p['drogue_center_m'][1]:.2f}) m {where}"
        )
        if status != "settled":
            radius_line += f"\n  drogue circle       NOT SETTLED: {circle.get('reason', status)}"
    lines = [
        f"cosim run {p['scenario']}: {p['status']}" + (f" ({p['message']})" if p.get("message") else ""),
        towplane,
        radius_line,
        f"  drogue altitude     {p['drogue_mean_altitude_m']:.1f} m, "
        f"excursion {p['drogue_altitude_excursion_m']:.3f} m",
        f"  max bank            {p['max_bank_deg']:.1f} deg; airspeed {p['min_airspeed_m_s']:.1f} .. "
        f"{p['max_airspeed_m_s']:.1f} m/s",
        f"  top tension         {p['initial_tension_N']:.1f} N at the start, "
        f"{p['max_tension_N']:.1f} N at most",
        f"  realtime factor     {p['realtime_factor']:.0f} x",
        f"  output              {directory}",
    ]
    return "\n".join(lines)
