"""Wind runs of a scenario: plain and optimised towplane orbits as periodic paths, started settled.

In wind the cable never reaches a relative equilibrium; a towplane that repeats its path drives
it to a *periodic* state instead, and the transient towards it decays by only about 0.6 per
revolution (DESIGN.md section 3). So a wind run starts the cable in the periodic steady state of
the commanded path (:func:`cosim.planning.periodic_state.periodic_steady_state`, prescribed
motion), found from the calm equilibrium of the nominal orbit, as a calm run starts from its
equilibrium.

The paths (:class:`PeriodicPlan`):

- the plain orbit of ``[path] kind = "orbit"`` (and the towplane orbit of a drogue ``circle``) in
  wind, timed by ``path.timing``: ``"airspeed"`` (:func:`cosim.planning.wind_orbit.
  airspeed_held_circle`) or ``"ground"`` (:func:`~cosim.planning.wind_orbit.ground_timed_circle`);
- the optimised orbit of ``kind = "wind_orbit"`` (:func:`cosim.planning.wind_orbit.
  optimise_wind_orbit`, from the ground-timed nominal orbit, under the ``[towplane]`` limits
  less the path's margins), from the start or switched on at ``path.start_s`` after the plain
  ground-timed orbit of the same period (:class:`~cosim.planning.wind_orbit.SwitchedOrbit`).

The optimiser takes minutes, so its result is cached on disk, keyed by everything it depends on
(the cable, drogue, air, wind, limits and the path's optimiser keys): ``$COSIM_CACHE_DIR`` or
``~/.cache/cosim``, file ``wind_orbits/<key>.json``. ``cosim plan`` fills the cache and
``cosim run`` reuses it.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from cosim.app.output import JobResult, json_ready, prepare_output, safe_name, write_json
from cosim.app.path_commands import BLEND_NAMES, CircleCommand, OrbitCommand, WindOrbitCommand, command_table
from cosim.app.progress import log
from cosim.app.scenario import Scenario, calm_cable_model
from cosim.app.wind_plots import plot_drogue_height, plot_perfect_circle, plot_wind_orbit, plot_wind_switch
from cosim.coupling.metrics import revolution_drift
from cosim.coupling.runlog import write_table
from cosim.errors import InfeasibleError, InputError
from cosim.physics import equilibrium as eq
from cosim.planning import paths
from cosim.planning.limits import Limits, LimitsReport, TowplaneModel, check_limits, limits_from_scenario
from cosim.planning.periodic_fit import fit_in_rising_wind
from cosim.planning.periodic_state import FourierOrbit, PeriodicState, periodic_steady_state
from cosim.planning.planned_path import PlannedPath
from cosim.planning.wind_orbit import (
    CircleGeometry,
    SwitchedOrbit,
    WindOrbit,
    airspeed_held_circle,
    evaluate_wind_orbit,
    ground_timed_circle,
    optimise_wind_orbit,
)

#: Bump when the optimiser changes what it returns for the same inputs (invalidates the cache).
CACHE_VERSION = 3
#: Samples per period of the settled start's periodic state (its forward model's record step T / N).
SETTLE_SAMPLES_PER_PERIOD = 640


def nominal_equilibrium(scenario: Scenario, direction: int | None = None) -> Any:
    """The calm relative equilibrium of the ``[towplane]`` nominal orbit (smallest stable drogue circle).

    Raises
    ------
    InputError
        When the nominal orbit has no relative equilibrium.
    """
    tp = scenario.towplane
    direction = tp.direction if direction is None else direction
    model = calm_cable_model(scenario)
    altitude = scenario.environment.altitude_m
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
    return sol


@dataclass
class PeriodicPlan:
    """A towplane path in wind and the cable's periodic state at t = 0.

    Attributes
    ----------
    motion : callable
        ``motion(t) -> (position, velocity, acceleration)`` of the tow point, each (k, 3).
    state : PeriodicState
        The periodic state of the path flown from t = 0 (the cable starts there).
    period_s : float
    direction : int
        +1 counter-clockwise, -1 clockwise.
    timing : {"airspeed", "ground", "optimised"}
        How the path is timed (the JSBSim autopilot flies each as a time-parameterised path).
    airspeed_m_s : float
        Nominal airspeed (the orbit mode's command).
    geometry : CircleGeometry
        The plain orbit's circle.
    source : str
    wind_orbit : WindOrbit or None
        The optimised orbit (``kind = "wind_orbit"``).
    switch_s : float or None
        When the optimised orbit is switched on (None: not switched).
    """

    motion: Any
    state: PeriodicState
    period_s: float
    direction: int
    timing: str
    airspeed_m_s: float
    geometry: CircleGeometry
    source: str
    wind_orbit: WindOrbit | None = None
    switch_s: float | None = None

    def planned_path(self, duration_s: float, dt_s: float) -> PlannedPath:
        """The path as a :class:`PlannedPath`: what the autopilot follows and the run is measured against.

        Not switched: one period on the periodic state's own grid (``period_s`` set, so it repeats),
        with the state's tow force and drogue. Switched: ``[0, duration_s + period_s]`` every `dt_s`;
        the tow force and the drogue are those of the plain orbit's periodic state before the switch
        and of the optimised orbit's after it (within the blend, the optimised one's: no prediction).
        Node 0 of the initial cable is the tow point.
        """
        if self.switch_s is None:
            t = self.state.time_s
            p, v, a = self.motion(t)
            force, drogue, period = self.state.tow_force_N, self.state.drogue_m, self.period_s
        else:
            t = np.arange(0.0, duration_s + self.period_s, dt_s)
            p, v, a = self.motion(t)
            after = self.wind_orbit.state
            before = self.state
            early = (t < self.switch_s)[:, None]
            force = np.where(
                early, _periodic_sample(before, t, "tow_force_N"), _periodic_sample(after, t, "tow_force_N")
            )
            drogue = np.where(
                early, _periodic_sample(before, t, "drogue_m"), _periodic_sample(after, t, "drogue_m")
            )
            period = None
        return PlannedPath(
            time_s=t,
            tow_position_m=p,
            tow_velocity_m_s=v,
            tow_acceleration_m_s2=a,
            force_on_towplane_N=force,
            top_tension_N=np.linalg.norm(force, axis=1),
            drogue_m=drogue,
            initial_positions_m=np.vstack([p[:1], self.state.positions_m]),
            initial_velocities_m_s=np.vstack([v[:1], self.state.velocities_m_s]),
            period_s=period,
        )

    @property
    def initial_tow_force_N(self) -> np.ndarray:
        """The force of the periodic cable state on the tow point at t = 0 (ENU)."""
        return self.state.tow_force_N[0].copy()

    def prediction(self) -> dict[str, Any]:
        """What prescribed motion predicts once settled: the periodic state(s) of the path(s) flown."""
        out: dict[str, Any] = {"flown_from_start": self.state.to_dict()}
        if self.wind_orbit is not None:
            out["optimised"] = self.wind_orbit.state.to_dict()
            out["plain_ground_timed"] = self.wind_orbit.start_state.to_dict()
            out["optimised_fine_grid_excursion_m"] = self.wind_orbit.excursion_m
        return out


def _periodic_sample(state: PeriodicState, t: np.ndarray, name: str) -> np.ndarray:
    """A periodic state's record `name` (N, 3) at times `t`, wrapped by its period, linear between samples."""
    period = state.orbit.period_s
    grid = np.append(state.time_s, state.time_s[0] + period)
    values = getattr(state, name)
    values = np.vstack([values, values[:1]])
    phase = state.time_s[0] + np.mod(np.asarray(t, float) - state.time_s[0], period)
    return np.column_stack([np.interp(phase, grid, values[:, i]) for i in range(values.shape[1])])


# --------------------------------------------------------------------------- plain orbits
def plain_orbit(
    geometry: CircleGeometry,
    airspeed_m_s: float,
    timing: str,
    scenario: Scenario,
    *,
    direction: int,
    phase_rad: float,
) -> FourierOrbit:
    """The plain orbit on `geometry` from phase `phase_rad` at t = 0, timed by `timing`."""
    if timing == "ground":
        length = 2 * math.pi * geometry.radius_m
        return ground_timed_circle(geometry, length / airspeed_m_s, direction=direction, phase_rad=phase_rad)
    return airspeed_held_circle(
        geometry, airspeed_m_s, scenario.environment.wind, direction=direction, phase_rad=phase_rad
    )


def settled_state(
    scenario: Scenario,
    orbit: FourierOrbit,
    initial: tuple[np.ndarray, np.ndarray],
    steps_per_period: int = SETTLE_SAMPLES_PER_PERIOD,
) -> PeriodicState:
    """The periodic state of the scenario's cable under `orbit`, from a nearby cable state."""
    state = periodic_steady_state(
        scenario.cable_model(), orbit, steps_per_period=steps_per_period, initial=initial
    )
    if not state.converged:
        log(
            f"warning: the periodic state did not converge (periodicity {state.periodicity_error_m:.2g} m); "
            "the run starts from the best state found"
        )
    return state


def plain_plan(
    scenario: Scenario,
    geometry: CircleGeometry,
    airspeed_m_s: float,
    direction: int,
    equilibrium: Any,
    source: str,
) -> PeriodicPlan:
    """The plain orbit of a calm-air orbit plan, flown in the scenario's wind, started settled.

    The cable starts from the calm equilibrium `equilibrium` (about the origin, shifted to the
    geometry's centre and altitude) and is brought to the periodic state of the timed orbit.
    """
    command = scenario.path
    timing = command.timing if isinstance(command, OrbitCommand) else "airspeed"
    top_p, _, _, q, v = equilibrium.inertial_state(0.0)
    phase = math.atan2(top_p[1], top_p[0])
    orbit = plain_orbit(geometry, airspeed_m_s, timing, scenario, direction=direction, phase_rad=phase)
    start = orbit(np.zeros(1))[0][0]
    state = settled_state(scenario, orbit, (q + (start - top_p), v))
    state = state.advanced(scenario.cable_model(), steady_start(state, scenario.environment.wind))
    how = "airspeed held" if timing == "airspeed" else "constant angular rate (ground-timed)"
    return PeriodicPlan(
        state.orbit, state, orbit.period_s, direction, timing, airspeed_m_s, geometry,
        f"{source}, {how}, started in its periodic state (prescribed motion) where it is nearest a steady "
        "level turn",
    )  # fmt: skip


# --------------------------------------------------------------------------- the optimised orbit
@dataclass(frozen=True)
class EngineThrust:
    """A fraction of the towplane model's full-throttle thrust, over its idle thrust when `above_idle`.

    The ``available_thrust`` (``EngineThrust(1 - margin)``) and ``min_thrust``
    (``EngineThrust(margin, above_idle=True)``) of a :class:`~cosim.planning.limits.Limits`.
    """

    fraction: float
    above_idle: bool = False

    def __call__(
        self, airspeed_m_s: np.ndarray, altitude_m: np.ndarray, density_kg_m3: np.ndarray
    ) -> np.ndarray:
        """The thrust [N] at these airspeeds, altitudes and densities."""
        model = TowplaneModel()
        idle = model.idle_thrust_N if self.above_idle else 0.0
        return idle + self.fraction * model.available_thrust_N(airspeed_m_s, altitude_m, density_kg_m3)


def engine_limits(scenario: Scenario, thrust_margin: float = 0.0, **changes: Any) -> Limits:
    """The ``[towplane]`` limits with the engine's whole range: full throttle, idle and its lags.

    The thrust (led by the engine's two lags, :func:`cosim.planning.limits.thrust_command`) is
    kept `thrust_margin` of the full-throttle thrust inside both ends, full throttle and idle;
    `changes` replace any other field.
    """
    return limits_from_scenario(
        scenario,
        available_thrust=EngineThrust(1.0 - thrust_margin),
        min_thrust=EngineThrust(thrust_margin, above_idle=True),
        thrust_lags_s=TowplaneModel().thrust_time_constants_s,
        **changes,
    )


def wind_orbit_limits(scenario: Scenario) -> Limits:
    """The ``[towplane]`` limits less the path's margins (the optimiser's constraints).

    The margins apply to the bank, the airspeed band, the climb rate, the lift coefficient
    (C_L,max of the towplane model) and the thrust at both ends of the engine's range (full
    throttle and idle, the thrust command leading the engine's lags: :func:`engine_limits`);
    dV/dt and the load factor keep their bounds.
    """
    command = scenario.path
    tp = scenario.towplane
    base = limits_from_scenario(scenario)
    return engine_limits(
        scenario,
        command.thrust_margin,
        max_lift_coefficient=base.max_lift_coefficient - command.lift_margin,
        max_bank_rad=tp.max_bank_rad - command.bank_margin_rad,
        min_airspeed_m_s=tp.min_airspeed_m_s + command.airspeed_margin_m_s,
        max_airspeed_m_s=tp.max_airspeed_m_s - command.airspeed_margin_m_s,
        max_climb_rate_m_s=tp.max_climb_rate_m_s - command.climb_margin_m_s,
    )


def _cache_file(scenario: Scenario, limits: Limits, start: FourierOrbit) -> Path:
    """The cache file of the optimised orbit for these inputs."""
    data = scenario.data
    table = {
        k: v for k, v in command_table(scenario.path).items() if k not in ("start_s", "duration_s", "blend")
    }
    key_data = {
        "version": CACHE_VERSION,
        "environment": data["environment"],
        "cable": data["cable"],
        "drogue": data["drogue"],
        "limits": {k: v for k, v in limits.__dict__.items() if k not in ("available_thrust", "min_thrust")},
        "thrust": [repr(limits.available_thrust), repr(limits.min_thrust)],
        "path": table,
        "start": np.round(start.coefficients_m, 9).tolist(),
    }
    text = json.dumps(json_ready(key_data), sort_keys=True)
    key = hashlib.sha256(text.encode()).hexdigest()[:20]
    root = Path(os.environ.get("COSIM_CACHE_DIR") or Path.home() / ".cache" / "cosim")
    return root / "wind_orbits" / f"{key}.json"


def nominal_start(
    scenario: Scenario, harmonics: int, samples_per_period: int
) -> tuple[FourierOrbit, PeriodicState, Any]:
    """The optimiser's start: the ground-timed nominal orbit, its periodic state, the calm equilibrium.

    The orbit is the ``[towplane]`` nominal circle (its calm relative equilibrium's radius and
    tow-point altitude, about ``path.center_m``) at a constant angular rate over ``path.period_s``
    (default 2 pi R / V); the periodic state is found from the calm equilibrium's cable.
    """
    command = scenario.path
    equilibrium = nominal_equilibrium(scenario)
    top_p, _, _, q, v = equilibrium.inertial_state(0.0)
    geometry = CircleGeometry(equilibrium.towplane_radius_m, float(top_p[2]), tuple(command.center_m))
    period = getattr(command, "period_s", None) or (
        2 * math.pi * geometry.radius_m / equilibrium.towplane_airspeed_m_s
    )
    phase = math.atan2(top_p[1], top_p[0])
    start = ground_timed_circle(geometry, period, direction=scenario.towplane.direction, phase_rad=phase)
    shift = start(np.zeros(1))[0][0] - top_p
    state = settled_state(scenario, start.resized(harmonics), (q + shift, v), samples_per_period)
    return start, state, equilibrium


def optimised_orbit(scenario: Scenario, *, use_cache: bool = True) -> tuple[WindOrbit, Any]:
    """The optimised wind orbit of a ``wind_orbit`` scenario (cached) and the nominal equilibrium."""
    command = scenario.path
    if not isinstance(command, WindOrbitCommand):
        raise InputError(f"{scenario.source}: path.kind '{command.kind}' is not 'wind_orbit'")
    start, start_state, equilibrium = nominal_start(scenario, command.harmonics, command.samples_per_period)
    model = scenario.cable_model()
    limits = wind_orbit_limits(scenario)
    options = {
        "objective": command.objective, "steps_per_period": command.samples_per_period,
    }  # fmt: skip
    file = _cache_file(scenario, limits, start)
    if use_cache and file.exists():
        cached = json.loads(file.read_text())
        orbit = FourierOrbit.from_dict(cached["orbit"])
        initial = (np.asarray(cached["positions_m"]), np.asarray(cached["velocities_m_s"]))
        names = ("success", "message", "iterations", "jacobians", "forward_runs", "wall_time_s", "history")
        facts = {k: cached[k] for k in names}
        log(f"wind orbit: optimised path read from the cache {file}")
        result = evaluate_wind_orbit(
            model, orbit, limits, start_state=start_state, initial=initial, **options, **facts
        )
        return result, equilibrium
    log(
        f"wind orbit: optimising {command.harmonics} harmonics ({command.objective}) through the forward "
        f"cable model, at most {command.iterations} SLSQP iterations"
    )
    result = optimise_wind_orbit(
        model, start, limits, harmonics=command.harmonics, vertical_weight=command.vertical_weight,
        start_state=start_state, maxiter=command.iterations, log=log, **options,
    )  # fmt: skip
    cached = {
        "orbit": result.orbit.to_dict(),
        "positions_m": result.state.positions_m.tolist(),
        "velocities_m_s": result.state.velocities_m_s.tolist(),
        "success": result.success,
        "message": result.message,
        "iterations": result.iterations,
        "jacobians": result.jacobians,
        "forward_runs": result.forward_runs,
        "wall_time_s": result.wall_time_s,
        "history": result.history,
    }
    write_json(file, cached)
    return result, equilibrium


def steady_start(state: PeriodicState, wind: Any) -> int:
    """The sample of a periodic path nearest a steady level turn, at a high airspeed.

    That is where the climb rate, the vertical acceleration, the along-track acceleration and the
    wind across the track are smallest and the airspeed is high (``(v_z / 0.5)^2 + (a_z / 0.5)^2 +
    (a_t / 0.5)^2 + (w_c / 2)^2 + ((V_max - V) / 5)^2``, a_t the horizontal acceleration along the
    track, w_c the wind across it, V the airspeed: of the upwind and the downwind point of a
    ground-timed circle, the upwind one, far from the stall).
    The towplane is trimmed in a steady level turn at the run's start; started there, the
    autopilot's start-up transient (which the slow cable keeps for many revolutions) is least.
    """
    p, v, a = state.orbit(state.time_s)
    speed = np.hypot(v[:, 0], v[:, 1])
    along = (a[:, 0] * v[:, 0] + a[:, 1] * v[:, 1]) / np.where(speed > 0, speed, 1.0)
    w = np.array([wind.velocity(float(z)) for z in p[:, 2]])
    across = (w[:, 1] * v[:, 0] - w[:, 0] * v[:, 1]) / np.where(speed > 0, speed, 1.0)
    airspeed = np.linalg.norm(v - w, axis=1)
    slower = (airspeed.max() - airspeed) / 5.0
    cost = (v[:, 2] / 0.5) ** 2 + (a[:, 2] / 0.5) ** 2 + (along / 0.5) ** 2 + (across / 2.0) ** 2 + slower**2
    return int(np.argmin(cost))


def wind_orbit_plan(scenario: Scenario) -> PeriodicPlan:
    """The optimised orbit of a ``wind_orbit`` scenario, from the start or switched on part-way."""
    command = scenario.path
    result, equilibrium = optimised_orbit(scenario)
    tp = scenario.towplane
    plain = result.start_state.orbit.resized(1)
    geometry = CircleGeometry(
        equilibrium.towplane_radius_m, float(plain.coefficients_m[0, 2]), command.center_m
    )
    excursion = f"drogue excursion {result.start_excursion_m:.1f} -> {result.excursion_m:.1f} m predicted"
    if command.start_s <= 0.0:
        state = result.state.advanced(
            scenario.cable_model(), steady_start(result.state, scenario.environment.wind)
        )
        return PeriodicPlan(
            state.orbit, state, result.orbit.period_s, tp.direction, "optimised",
            equilibrium.towplane_airspeed_m_s, geometry,
            f"optimised wind orbit ({command.objective}, {command.harmonics} harmonics; {excursion}), "
            "started in its periodic state where it is nearest a steady level turn",
            wind_orbit=result,
        )  # fmt: skip
    duration = command.duration_s or result.orbit.period_s
    blend = paths.make_blend(BLEND_NAMES[command.blend])
    motion = SwitchedOrbit(plain, result.orbit, command.start_s, duration, blend)
    return PeriodicPlan(
        motion, replace(result.start_state), result.orbit.period_s, tp.direction, "optimised",
        equilibrium.towplane_airspeed_m_s, geometry,
        f"plain ground-timed orbit, the optimised wind orbit switched on at t = {command.start_s:g} s over "
        f"{duration:.1f} s ({excursion}), started in the plain orbit's periodic state",
        wind_orbit=result, switch_s=float(command.start_s),
    )  # fmt: skip


def needs_periodic_plan(scenario: Scenario) -> bool:
    """True for the kinds flown as periodic paths: every orbit or circle in wind, and wind orbits."""
    command = scenario.path
    if isinstance(command, WindOrbitCommand):
        return True
    return isinstance(command, OrbitCommand | CircleCommand) and not scenario.environment.wind.is_calm


# --------------------------------------------------------------------------- what a wind run reports
def periodic_limits(scenario: Scenario, plan: PeriodicPlan) -> LimitsReport:
    """The ``[towplane]`` limits along one period of the path flown from t = 0 (periodic tow force)."""
    state = plan.state
    p, v, a = state.orbit(state.time_s)
    model = scenario.cable_model()
    return check_limits(
        state.time_s, p, v, a, state.tow_force_N, limits=engine_limits(scenario), wind=model.wind,
        atmosphere=model.atmosphere, gravity=model.gravity, periodic=True,
    )  # fmt: skip


def periodic_report(plan: PeriodicPlan, log: Any, metrics: dict[str, Any]) -> dict[str, Any]:
    """The wind-run facts of ``summary.json``: how settled the run is, and flown against predicted.

    ``settled``: the drogue's mean position per revolution of the path's period from t = 0 (up to
    the switch, if any) and its drift per revolution. ``flown_vs_prediction``: the drogue's
    excursion over the metrics window (the last whole revolutions) against the periodic state
    of the path flown there (prescribed motion). ``switch``: a Figure 6 run's excursion before
    and after the optimised orbit is switched on.
    """
    settled = revolution_drift(log, plan.period_s, end_s=plan.switch_s)
    vz = log.column("vz_m_s")
    out: dict[str, Any] = {
        "path": {
            "source": plan.source,
            "timing": plan.timing,
            "period_s": plan.period_s,
            "direction": "ccw" if plan.direction > 0 else "cw",
        },
        "settled": {
            "note": "the cable starts in the periodic steady state of the commanded path (prescribed "
            "motion); the drift is the change of the drogue's mean position from one revolution to the "
            "next, and the metrics are taken over the last whole revolutions (window_s)",
            **settled,
            "settled": bool(settled["drift_m"]) and max(settled["drift_m"]) < 1.0,
        },
        "prediction": plan.prediction(),
        "max_climb_rate_m_s": float(np.nanmax(np.abs(vz))) if len(vz) else math.nan,
    }
    flown = float(metrics.get("drogue_altitude_excursion_m", math.nan))
    predicted = plan.wind_orbit.excursion_m if plan.wind_orbit is not None else plan.state.drogue_excursion_m
    out["flown_vs_prediction"] = {
        "drogue_excursion_flown_m": flown,
        "drogue_excursion_predicted_m": predicted,
        "relative_difference": flown / predicted - 1.0 if predicted else math.nan,
    }
    if plan.wind_orbit is not None:
        facts = plan.wind_orbit.to_dict()
        out["wind_orbit"] = {k: v for k, v in facts.items() if k not in ("orbit", "periodic_state")}
    if plan.switch_s is not None:
        before = settled["drogue_excursion_m"]
        out["switch"] = {
            "switch_s": plan.switch_s,
            "plain_excursion_flown_m": float(np.mean(before)) if before else math.nan,
            "plain_excursion_predicted_m": plan.wind_orbit.start_excursion_m,
            "optimised_excursion_flown_m": flown,
            "optimised_excursion_predicted_m": predicted,
            "reduction_flown": 1.0 - flown / float(np.mean(before)) if before else math.nan,
            "reduction_predicted": plan.wind_orbit.reduction,
        }
    return out


def periodic_plots(
    plan: PeriodicPlan, log: Any, report: dict[str, Any], directory: Path, title: str
) -> dict[str, str]:
    """The wind run's own figures: drogue height against position (Fig. 4) and the switch (Fig. 6)."""
    window = report.get("window_s") or [float(log.column("t_s")[0]), float(log.column("t_s")[-1])]
    files = {"drogue_height": str(plot_drogue_height(log, directory / "drogue_height.png", window, title))}
    if "switch" in report:
        files["switch"] = str(plot_wind_switch(log, directory / "switch.png", report["switch"], title))
    return files


# --------------------------------------------------------------------------- cosim plan
def wind_orbit_plan_job(scenario: Scenario, *, output: Path | None = None, strict: bool = False) -> JobResult:
    """``cosim plan`` of a ``wind_orbit`` scenario: optimise (or read the cache), check, write, report.

    Files: ``towplane_path.csv`` (one period on the fine grid: tow point, tow force and the
    point-mass flight state), ``drogue_path.csv`` (the drogue in the periodic state),
    ``plan.json`` and ``wind_orbit.png``.
    """
    directory = prepare_output(
        Path(output) if output is not None else Path("runs") / safe_name(scenario.name) / "plan"
    )
    result, _ = optimised_orbit(scenario)
    s = result.report.state
    p, v, a = result.orbit(s.time_s)
    towplane = {"t_s": s.time_s}
    for name, values in (("", p), ("v", v), ("a", a)):
        unit = {"": "m", "v": "m_s", "a": "m_s2"}[name]
        towplane.update({f"{name}{axis}_{unit}": values[:, i] for i, axis in enumerate("xyz")})
    towplane.update(
        bank_deg=np.degrees(s.bank_rad), airspeed_m_s=s.airspeed_m_s, climb_rate_m_s=s.climb_rate_m_s,
        longitudinal_acceleration_m_s2=s.longitudinal_acceleration_m_s2,
        thrust_required_N=s.thrust_required_N, thrust_available_N=s.thrust_available_N,
    )  # fmt: skip
    drogue = {"t_s": s.time_s, **{f"{axis}_m": result.fine_drogue_m[:, i] for i, axis in enumerate("xyz")}}
    facts = result.to_dict()
    summary: dict[str, Any] = {
        "scenario": scenario.name,
        "source": scenario.source,
        "status": "feasible" if result.feasible else "infeasible",
        "path": command_table(scenario.path),
        **{k: v for k, v in facts.items() if k != "periodic_state"},
        "periodic_state": facts["periodic_state"],
        "plain_periodic_state": result.start_state.to_dict(),
        "limits_used": {
            "max_bank_deg": math.degrees(result.limits.max_bank_rad),
            "min_airspeed_m_s": result.limits.min_airspeed_m_s,
            "max_airspeed_m_s": result.limits.max_airspeed_m_s,
            "max_climb_rate_m_s": result.limits.max_climb_rate_m_s,
            "max_longitudinal_acceleration_m_s2": result.limits.max_longitudinal_acceleration_m_s2,
        },
    }
    files = {
        "towplane_path": str(write_table(directory / "towplane_path.csv", towplane)),
        "drogue_path": str(write_table(directory / "drogue_path.csv", drogue)),
        "plot": str(plot_wind_orbit(result, directory / "wind_orbit.png", title=scenario.name)),
    }
    summary["files"] = files
    write_json(directory / "plan.json", summary)
    files["summary"] = str(directory / "plan.json")
    log(f"plan: wrote {directory}")
    if not result.feasible:
        line = f"wind orbit infeasible: violated {', '.join(result.report.violated) or 'cable tension'}"
        if strict:
            raise InfeasibleError(line)
        log(line)
    active = ", ".join(result.active_limits) or "none"
    text = "\n".join(
        [
            f"plan {scenario.name}: {summary['status']} (optimised wind orbit, {result.objective})",
            f"  drogue excursion        {result.start_excursion_m:.1f} m plain (ground-timed) -> "
            f"{result.excursion_m:.1f} m optimised ({100 * result.reduction:.1f} % less)",
            f"  circle deviation        {facts['start_circle_deviation_rms_m']:.1f} -> "
            f"{facts['circle_deviation_rms_m']:.1f} m rms",
            f"  active limits           {active}",
            f"  optimiser               {result.message} ({result.iterations} iterations, "
            f"{result.forward_runs} one-period runs, {result.wall_time_s:.0f} s)",
        ]
    )
    return JobResult(summary, text)


# --------------------------------------------------------------------------- paper Figure 7
#: Samples per period of the perfect circle's record (the forward fit's grid).
CIRCLE_SAMPLES_PER_PERIOD = 160
#: Periods of the independent replay of the fitted towplane path.
REPLAY_PERIODS = 3


def uses_forward_fit(scenario: Scenario) -> bool:
    """True when ``cosim plan`` fits a drogue circle through the forward model (paper Fig. 7)."""
    command = scenario.path
    if not isinstance(command, CircleCommand):
        return False
    if command.method == "auto":
        return not scenario.environment.wind.is_calm
    return command.method == "forward_fit"


def perfect_circle_plan_job(
    scenario: Scenario, circle: Any, *, output: Path | None = None, strict: bool = False
) -> JobResult:
    """``cosim plan`` of a drogue circle in wind: the towplane path whose forward run draws the circle.

    The path is the forward-model periodic fit of the circle (:func:`cosim.planning.periodic_fit.
    fit_in_rising_wind`: Gauss-Newton through the forward cable model, the wind brought in by
    continuation). It is checked by an independent replay (``CableModel.simulate`` from the
    fitted cable state, :data:`REPLAY_PERIODS` periods at T / 640): the replay error is the
    drogue's largest distance from the circle. Every towplane limit is then checked along it, and
    the report says by how much each is exceeded (paper Fig. 7: "not achievable for current
    aircraft").
    """
    directory = prepare_output(
        Path(output) if output is not None else Path("runs") / safe_name(scenario.name) / "plan"
    )
    model = scenario.cable_model()
    period = circle.period_s
    t = np.arange(CIRCLE_SAMPLES_PER_PERIOD) * (period / CIRCLE_SAMPLES_PER_PERIOD)
    log(
        f"plan: fitting the towplane path of a perfect {circle.radius_m:g} m drogue circle through the "
        "forward model"
    )
    fit, stages = fit_in_rising_wind(
        t, circle.position(t), model, period_s=period, harmonics=scenario.path.harmonics, log=log,
    )  # fmt: skip
    orbit = fit.orbit
    replay_model = scenario.cable_model()
    p0, v0, a0 = orbit(np.array([orbit.t0_s]))
    replay_model.init(p0[0], v0[0], fit.initial_positions_m, fit.initial_velocities_m_s, time_s=orbit.t0_s,
                      tow_acceleration=a0[0])  # fmt: skip
    history = replay_model.simulate(orbit, REPLAY_PERIODS * period, period / 640, stop_on_slack=False)
    error = np.linalg.norm(history.drogue_m - circle.position(history.time_s), axis=1)
    last = history.time_s >= history.time_s[-1] - period - 1e-9
    tr, hp = history.time_s[last], history.top_position_m[last]
    up = hp - history.positions_m[last, 0]
    force = -history.tensions_N[last, :1] * up / np.linalg.norm(up, axis=1)[:, None]
    p, v, a = orbit(tr)
    limits = limits_from_scenario(scenario)
    report = check_limits(
        tr, p, v, a, force, limits=limits, wind=model.wind, atmosphere=model.atmosphere, gravity=model.gravity
    )
    exceeded = {
        name: {
            "limit": float(c.limit) if np.ndim(c.limit) == 0 else None,
            "worst_value": c.worst_value,
            "exceeded_by": max(0.0, -c.worst_margin),
            "fraction_of_period_violated": float(np.mean(c.margin < 0)),
        }
        for name, c in report.checks.items()
    }
    state = report.state
    towplane = {"t_s": tr, **{f"{axis}_m": p[:, i] for i, axis in enumerate("xyz")}}
    towplane.update(bank_deg=np.degrees(state.bank_rad), airspeed_m_s=state.airspeed_m_s,
                    climb_rate_m_s=state.climb_rate_m_s)  # fmt: skip
    drogue = {"t_s": history.time_s, **{f"{axis}_m": history.drogue_m[:, i] for i, axis in enumerate("xyz")},
              "error_m": error}  # fmt: skip
    summary: dict[str, Any] = {
        "scenario": scenario.name,
        "source": scenario.source,
        "status": "feasible" if report.feasible and history.tensions_N.min() >= 0.0 else "infeasible",
        "method": "forward-model periodic fit (cosim.planning.periodic_fit.fit_in_rising_wind)",
        "path": command_table(scenario.path),
        "circle": circle.to_dict(),
        "replay_error_max_m": float(error.max()),
        "replay_error_rms_m": float(np.sqrt(np.mean(error**2))),
        "replay_periods": REPLAY_PERIODS,
        "min_tension_N": float(history.tensions_N.min()),
        "cable_must_push": bool(history.tensions_N.min() < 0.0),
        "fit": fit.to_dict(),
        "continuation": stages,
        "airspeed_range_m_s": [float(state.airspeed_m_s.min()), float(state.airspeed_m_s.max())],
        "bank_range_deg": [float(np.degrees(state.bank_rad).min()), float(np.degrees(state.bank_rad).max())],
        "towplane_altitude_range_m": [float(p[:, 2].min()), float(p[:, 2].max())],
        "max_climb_rate_m_s": float(np.abs(state.climb_rate_m_s).max()),
        "violated_limits": report.violated,
        "limits": exceeded,
        "orbit": orbit.to_dict(),
    }
    files = {
        "towplane_path": str(write_table(directory / "towplane_path.csv", towplane)),
        "drogue_path": str(write_table(directory / "drogue_path.csv", drogue)),
        "plot": str(plot_perfect_circle(summary, p, history.drogue_m, state, report, directory / "fig7.png")),
    }
    summary["files"] = files
    write_json(directory / "plan.json", summary)
    files["summary"] = str(directory / "plan.json")
    log(f"plan: wrote {directory}")
    line = "perfect circle infeasible: " + "; ".join(
        f"{name} worst {e['worst_value']:.4g} (limit {e['limit']:.4g})" if e["limit"] is not None
        else f"{name} short by {e['exceeded_by']:.4g}"
        for name, e in exceeded.items() if e["exceeded_by"] > 0
    )  # fmt: skip
    if summary["cable_must_push"]:
        line += f"; cable tension down to {summary['min_tension_N']:.0f} N (the cable would have to push)"
    if summary["status"] == "infeasible":
        if strict:
            raise InfeasibleError(line)
        log(line)
    lo, hi = summary["airspeed_range_m_s"]
    blo, bhi = summary["bank_range_deg"]
    text = "\n".join(
        [
            f"plan {scenario.name}: {summary['status']} (perfect drogue circle, forward-model fit)",
            f"  replay error (drogue)   max {summary['replay_error_max_m']:.3g} m, rms "
            f"{summary['replay_error_rms_m']:.3g} m over {REPLAY_PERIODS} periods",
            f"  towplane airspeed       {lo:.1f} .. {hi:.1f} m/s",
            f"  towplane bank           {blo:.1f} .. {bhi:.1f} deg",
            f"  towplane altitude       {p[:, 2].min():.0f} .. {p[:, 2].max():.0f} m, climb rate up to "
            f"{summary['max_climb_rate_m_s']:.1f} m/s",
            f"  violated limits         {', '.join(report.violated) or 'none'}",
            f"  cable tension           down to {summary['min_tension_N']:.0f} N"
            + (" (the cable would have to push)" if summary["cable_must_push"] else ""),
        ]
    )
    return JobResult(summary, text)
