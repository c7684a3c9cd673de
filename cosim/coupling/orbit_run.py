"""A towplane orbit and the calm-air equilibrium its cable starts in (``circle`` and ``orbit`` runs).

The tow point flies a (possibly tilted) circle in the autopilot's orbit mode; the cable starts in
the lumped relative equilibrium of that orbit. The prescribed host moves the tow point exactly
along the circle at the equilibrium's speed. The report gives the orbit, its limits and the
equilibrium of the orbit actually flown (:func:`flown_orbit_equilibrium`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from cosim.coupling.hosts import PrescribedHost
from cosim.coupling.metrics import OrbitTracking, orbit_tracking
from cosim.coupling.periodic_run import PeriodicRun
from cosim.coupling.run_plan import StartState
from cosim.coupling.runlog import RunLog
from cosim.physics import equilibrium as eq
from cosim.physics.equilibrium import RelativeEquilibrium
from cosim.physics.equilibrium.orbit import SCAN_POINTS_LUMPED
from cosim.planning.drogue_target import TargetPlacement
from cosim.planning.limits import Limits, LimitsReport
from cosim.planning.orbit_limits import orbit_limits
from cosim.planning.periodic_plan import plain_plan
from cosim.planning.planned_path import PlannedPath
from cosim.planning.wind_orbit import CircleGeometry

if TYPE_CHECKING:
    from cosim.coupling.settings import FlightSetup
    from cosim.flight.autopilot import Autopilot
    from cosim.flight.trim import TowPointTrim

__all__ = ["ORBIT_PLAN_DT_S", "OrbitPlan", "flown_orbit_equilibrium", "orbit_run_plan"]

#: Sample interval of the equilibrium written as an orbit run's plan files [s].
ORBIT_PLAN_DT_S = 0.05


@dataclass
class OrbitPlan:
    """The towplane orbit to fly and the equilibrium the cable starts in (a :class:`RunPlan`).

    Attributes
    ----------
    geometry : CircleGeometry
        The tow point's orbit.
    airspeed_m_s : float
        The tow point's speed on it (calm air).
    direction : int
        +1 counter-clockwise, -1 clockwise.
    equilibrium : RelativeEquilibrium
        Calm-air equilibrium about the origin (shift by the geometry's centre to use it).
    source : str
        How the orbit was chosen.
    """

    geometry: CircleGeometry
    airspeed_m_s: float
    direction: int
    equilibrium: RelativeEquilibrium
    source: str
    force_lag: str | None = None
    figures: tuple[str, ...] = ()
    #: How the orbit's radius was chosen (``[towplane] orbit = "tightest"``), for the summary.
    choice: dict[str, object] | None = None
    #: Where the orbit was placed for ``[drogue] target_m`` (None: no target).
    target: TargetPlacement | None = None

    def on_target(self, target_m: tuple[float, float], setup: FlightSetup) -> OrbitPlan:
        """The orbit centred on `target_m` (calm air: the drogue's circle is concentric with it).

        The predicted mean is that of the equilibrium's drogue over one revolution of the moved
        orbit (:meth:`planned_path`).
        """
        before = self.planned_path().drogue_m.mean(axis=0)
        center = (float(target_m[0]), float(target_m[1]))
        shift = (center[0] - self.geometry.center_m[0], center[1] - self.geometry.center_m[1])
        placed = replace(self, geometry=replace(self.geometry, center_m=center))
        how = f"calm air: the orbit centred on the target ({center[0]:g}, {center[1]:g}) m"
        facts = TargetPlacement(center, placed.planned_path().drogue_m.mean(axis=0), before, shift,
                                abs(self.equilibrium.period_s), how)  # fmt: skip
        return replace(placed, source=f"{self.source}; {how}", target=facts)

    def initial_state(self) -> StartState:
        """The equilibrium at t = 0, centre applied, lifted to a tilted orbit's altitude there."""
        top_p, top_v, top_a, q, v = self.equilibrium.inertial_state(0.0)
        center = self.geometry.center_m
        phase = math.atan2(top_p[1], top_p[0])
        shift = np.array([center[0], center[1], self.geometry.positions([phase])[0, 2] - top_p[2]])
        return StartState(
            tow_position_m=top_p + shift,
            tow_velocity_m_s=top_v,
            tow_acceleration_m_s2=top_a,
            positions_m=q + shift,
            velocities_m_s=v,
            tow_force_N=self.equilibrium.tow_force_at(0.0),
            center_m=(float(center[0]), float(center[1])),
            turn_rate_rad_s=float(self.equilibrium.omega_rad_s),
        )

    def start_state(self, setup: FlightSetup) -> StartState:
        """:meth:`initial_state`."""
        return self.initial_state()

    def reference_path(self, setup: FlightSetup) -> PlannedPath:
        """:meth:`planned_path`."""
        return self.planned_path()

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
        f = sol.tow_force_at(t)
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

    def prescribed_host(self, setup: FlightSetup, start: StartState) -> PrescribedHost:
        """The tow point on the circle: at the ground speed in calm air, at the airspeed in wind."""
        wind = setup.environment.wind
        return PrescribedHost(
            self.geometry, self.airspeed_m_s, setup.simulation.dt_s, direction=self.direction,
            phase_rad=start.azimuth_rad, speed_mode="ground" if wind.is_calm else "airspeed", wind=wind,
        )  # fmt: skip

    def command_autopilot(
        self, autopilot: Autopilot, setup: FlightSetup, start: StartState, trim: TowPointTrim
    ) -> None:
        """The orbit mode: the circle at the CG's airspeed of the turn."""
        geo = self.geometry
        autopilot.command_orbit(
            radius_m=geo.radius_m,
            # The CG's airspeed of the turn: the hitch's rate on the CG's circle (calm air: the trim's).
            airspeed_m_s=abs(start.turn_rate_rad_s) * trim.cg_radius_m,
            altitude_m=geo.altitude_m,
            center_enu_m=geo.center_m,
            direction=self.direction,
            tilt_amplitude_m=geo.tilt_amplitude_m,
            tilt_phase_rad=geo.tilt_phase_rad,
        )

    def limits_report(self, setup: FlightSetup, limits: Limits | None = None) -> LimitsReport:
        """One revolution against `limits` (default: the set-up's limits), by :func:`orbit_limits`."""
        geo = self.geometry
        return orbit_limits(
            self.equilibrium, radius_m=geo.radius_m, airspeed_m_s=self.airspeed_m_s,
            altitude_m=geo.altitude_m, direction=self.direction, limits=limits or setup.limits,
            tilt_amplitude_m=geo.tilt_amplitude_m, tilt_phase_rad=geo.tilt_phase_rad,
            wind=setup.environment.wind, atmosphere=setup.environment.atmosphere, aircraft=setup.aircraft,
        )  # fmt: skip

    @property
    def what(self) -> str:
        """The orbit in a few words (for the limits line)."""
        return f"the towplane orbit ({self.geometry.radius_m:.1f} m at {self.airspeed_m_s:.1f} m/s)"

    def tracking(self, log: RunLog, setup: FlightSetup) -> OrbitTracking:
        """The tow point against its circle, the drogue against the equilibrium's."""
        return orbit_tracking(log, self.geometry, self.equilibrium)

    def report(self, log: RunLog, metrics: Mapping[str, object], setup: FlightSetup) -> dict[str, object]:
        """``orbit``: the orbit flown, its equilibrium, and the equilibrium of the orbit actually flown."""
        sol = self.equilibrium
        orbit: dict[str, object] = {
            "source": self.source,
            "radius_m": self.geometry.radius_m,
            "altitude_m": self.geometry.altitude_m,
            "center_m": list(self.geometry.center_m),
            "airspeed_m_s": self.airspeed_m_s,
            "direction": "ccw" if self.direction > 0 else "cw",
            "equilibrium_drogue_radius_m": sol.drogue_radius_m,
            "equilibrium_drogue_altitude_m": sol.drogue_altitude_m,
            "equilibrium_top_tension_N": sol.top_tension_N,
        }
        orbit["flown"] = flown_orbit_equilibrium(setup, log, metrics, self)
        out: dict[str, object] = {"orbit": orbit}
        if self.choice is not None:
            out["orbit_choice"] = self.choice
        return out

    def summary_text(self, payload: Mapping[str, object]) -> str:
        """The orbit, the tow point against it and the equilibrium of the orbit flown."""
        o, tr = payload["orbit"], payload["tracking"]
        text = (
            f"  towplane orbit      {o['radius_m']:.2f} m at {o['airspeed_m_s']:.2f} m/s "
            f"({o['source']}; host {payload['host']})\n"
            f"  tow point vs orbit  radial rms {tr['tow_point']['radial_rms_m']:.3f} m, "
            f"max {tr['tow_point']['radial_max_m']:.3f} m; "
            f"vertical max {tr['tow_point']['vertical_max_m']:.3f} m"
        )
        flown = o.get("flown", {})
        if "equilibrium_drogue_radius_m" in flown:
            text += (
                f"\n  orbit flown         {flown['radius_m']:.2f} m at {flown['speed_m_s']:.2f} m/s: its "
                f"equilibrium drogue radius {flown['equilibrium_drogue_radius_m']:.3f} m"
            )
        return text


def flown_orbit_equilibrium(
    setup: FlightSetup, log: RunLog, metrics: Mapping[str, object], plan: OrbitPlan
) -> dict[str, float]:
    """The lumped equilibrium of the tow-point orbit actually flown, against the drogue flown.

    The orbit flown is the circle fitted to the tow point over the metrics' window, at the tow
    point's mean speed and altitude there (calm air only: in wind there is no such equilibrium).
    Of that orbit's equilibria the one nearest the planned drogue radius r_p is reported. An
    equilibrium beyond 2 r_p is farther from r_p than any in [0, 2 r_p], so the orbit's scan
    (:func:`cosim.physics.equilibrium.solve_orbit`) covers that range first, on the whole scan's
    grid (the same brackets there), and the whole range only if it finds none: 10 scan points
    instead of 800 for the default run (0.8 s of its report).
    """
    if not setup.environment.wind.is_calm or not metrics.get("revolutions"):
        return {}
    t = log.column("t_s")
    start, end = metrics["window_s"]
    mask = (t >= start) & (t <= end)
    speed = float(np.mean(np.hypot(log.column("hitch_vx_m_s")[mask], log.column("hitch_vy_m_s")[mask])))
    altitude = float(np.mean(log.column("hitch_z_m")[mask]))
    radius = float(metrics["towplane_radius_m"])
    model = setup.calm_cable_model()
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
    flown = float(metrics.get("drogue_radius_m", math.nan))
    return {
        "radius_m": radius,
        "speed_m_s": speed,
        "altitude_m": altitude,
        "equilibrium_drogue_radius_m": nearest.drogue_radius_m,
        "drogue_radius_minus_equilibrium_m": flown - nearest.drogue_radius_m,
    }


def orbit_run_plan(
    setup: FlightSetup,
    equilibrium: RelativeEquilibrium,
    source: str,
    center_m: tuple[float, float],
    *,
    tilt_amplitude_m: float = 0.0,
    tilt_phase_rad: float = 0.0,
    timing: str = "airspeed",
    log: Callable[[str], None] | None = None,
) -> OrbitPlan | PeriodicRun:
    """The towplane orbit of an equilibrium: flown as it is in calm air, as a periodic path in wind.

    In wind the plain orbit is timed by `timing` and the cable starts in its periodic state
    (:func:`cosim.planning.periodic_plan.plain_plan`).
    """
    setup.check_above_ground(equilibrium.drogue_altitude_m)
    geometry = CircleGeometry(
        equilibrium.towplane_radius_m, float(equilibrium.top_position_m[2]), center_m, tilt_amplitude_m,
        tilt_phase_rad,
    )  # fmt: skip
    direction = setup.towplane.direction
    orbit = OrbitPlan(geometry, equilibrium.towplane_airspeed_m_s, direction, equilibrium, source)
    if setup.environment.wind.is_calm:
        return orbit
    plan = plain_plan(setup.cable_model, geometry, orbit.airspeed_m_s, direction, equilibrium, source,
                      timing=timing, warn=log)  # fmt: skip
    return PeriodicRun.of(plan)
