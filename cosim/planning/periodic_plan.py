"""Periodic towplane paths in wind, started settled: the plain orbits and what they share.

In wind the cable never reaches a relative equilibrium; a towplane that repeats its path drives
it to a *periodic* state instead, and the transient towards it decays by only about 0.6 per
revolution. So a wind run starts the cable in the periodic steady state of the commanded path
(:func:`cosim.planning.periodic_state.periodic_steady_state`, prescribed motion), found from the
calm equilibrium of the nominal orbit, as a calm run starts from its equilibrium.

:class:`PeriodicPlan` is such a path with its state: the plain orbit of :func:`plain_plan`
(airspeed held, :func:`cosim.planning.wind_orbit.airspeed_held_circle`, or ground-timed,
:func:`~cosim.planning.wind_orbit.ground_timed_circle`) or the optimised wind orbit of
:mod:`cosim.planning.wind_orbit_plan`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from cosim.errors import InputError, stderr_line
from cosim.physics import equilibrium as eq
from cosim.physics.atmosphere import WindField
from cosim.physics.cable import CableModel
from cosim.physics.equilibrium import RelativeEquilibrium
from cosim.planning.periodic_state import FourierOrbit, PeriodicState, periodic_steady_state
from cosim.planning.planned_path import PlannedPath
from cosim.planning.wind_orbit import CircleGeometry, WindOrbit, airspeed_held_circle, ground_timed_circle

__all__ = [
    "SETTLE_SAMPLES_PER_PERIOD",
    "PeriodicPlan",
    "TowMotion",
    "periodic_sample",
    "nominal_equilibrium",
    "plain_orbit",
    "plain_plan",
    "settled_state",
    "steady_start",
]

#: Samples per period of the settled start's periodic state (its forward model's record step T / N).
SETTLE_SAMPLES_PER_PERIOD = 640

#: ``motion(t) -> (position, velocity, acceleration)`` of the tow point, each (k, 3).
TowMotion = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]



def nominal_equilibrium(
    model: CableModel,
    airspeed_m_s: float,
    orbit_radius_m: float,
    altitude_m: float,
    direction: int = 1,
    *,
    source: str = "<setup>",
) -> RelativeEquilibrium:
    """The calm relative equilibrium of a towplane orbit (its smallest stable drogue circle).

    Parameters
    ----------
    model : CableModel
        The cable in calm air.
    airspeed_m_s, orbit_radius_m, altitude_m : float
        The towplane orbit: speed [m/s], radius [m] and altitude [m].
    direction : int
        +1 counter-clockwise, -1 clockwise.
    source : str
        Named in the error message.

    Raises
    ------
    InputError
        When the orbit has no relative equilibrium.
    """
    solutions = eq.solve_orbit(model, airspeed_m_s, orbit_radius_m, altitude_m, kind="lumped")
    if not solutions:
        raise InputError(
            f"{source}: no relative equilibrium for the towplane orbit "
            f"{orbit_radius_m:g} m at {airspeed_m_s:g} m/s"
        )
    stable = [s for s in solutions if s.stable is not False] or solutions
    sol = min(stable, key=lambda s: s.drogue_radius_m)
    if direction < 0:
        sol = eq.lumped_from_drogue(model, sol.drogue_radius_m, -abs(sol.omega_rad_s), altitude_m)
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

    motion: TowMotion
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
        if self.switch_s is None or self.wind_orbit is None:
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
                early, periodic_sample(before, t, "tow_force_N"), periodic_sample(after, t, "tow_force_N")
            )
            drogue = np.where(
                early, periodic_sample(before, t, "drogue_m"), periodic_sample(after, t, "drogue_m")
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


def periodic_sample(state: PeriodicState, t: np.ndarray, name: str) -> np.ndarray:
    """A periodic state's record `name` (N, 3) at times `t`, wrapped by its period, linear between samples."""
    period = state.orbit.period_s
    grid = np.append(state.time_s, state.time_s[0] + period)
    values = getattr(state, name)
    values = np.vstack([values, values[:1]])
    phase = state.time_s[0] + np.mod(np.asarray(t, float) - state.time_s[0], period)
    return np.column_stack([np.interp(phase, grid, values[:, i]) for i in range(values.shape[1])])


def plain_orbit(
    geometry: CircleGeometry,
    airspeed_m_s: float,
    timing: str,
    wind: WindField,
    *,
    direction: int,
    phase_rad: float,
) -> FourierOrbit:
    """The plain orbit on `geometry` from phase `phase_rad` at t = 0, timed by `timing`.

    ``"ground"``: a constant angular rate, one revolution in 2 pi R / V; ``"airspeed"``: the
    airspeed held at `airspeed_m_s` in `wind`.
    """
    if timing == "ground":
        length = 2 * math.pi * geometry.radius_m
        return ground_timed_circle(geometry, length / airspeed_m_s, direction=direction, phase_rad=phase_rad)
    return airspeed_held_circle(geometry, airspeed_m_s, wind, direction=direction, phase_rad=phase_rad)


def settled_state(
    model: CableModel,
    orbit: FourierOrbit,
    initial: tuple[np.ndarray, np.ndarray],
    steps_per_period: int = SETTLE_SAMPLES_PER_PERIOD,
    *,
    warn: Callable[[str], None] | None = None,
) -> PeriodicState:
    """The periodic state of the cable `model` under `orbit`, from a nearby cable state.

    `warn` (default stderr) is told when the periodic state did not converge.
    """
    state = periodic_steady_state(model, orbit, steps_per_period=steps_per_period, initial=initial)
    if not state.converged:
        (warn or stderr_line)(
            f"warning: the periodic state did not converge (periodicity {state.periodicity_error_m:.2g} m); "
            "the run starts from the best state found"
        )
    return state


def steady_start(state: PeriodicState, wind: WindField) -> int:
    """The sample of a periodic path nearest a steady level turn, at a high airspeed.

    That is where the climb rate, the vertical acceleration, the along-track acceleration and the
    wind across the track are smallest and the airspeed is high (``(v_z / 0.5)^2 + (a_z / 0.5)^2 +
    (a_t / 0.5)^2 + (w_c / 2)^2 + ((V_max - V) / 5)^2``, a_t the horizontal acceleration along the
    track, w_c the wind across it, V the airspeed: of the upwind and the downwind point of a
    ground-timed circle, the upwind one, far from the stall).
    The towplane is trimmed in a steady turn at the run's start, climbing at the path's vertical
    speed there (:func:`cosim.flight.trim.initialize_tow_point_orbit`); started where the path is
    nearest a steady level turn, the autopilot's start-up transient (which the slow cable keeps for
    many revolutions) is least.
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


def plain_plan(
    make_model: Callable[[], CableModel],
    geometry: CircleGeometry,
    airspeed_m_s: float,
    direction: int,
    equilibrium: RelativeEquilibrium,
    source: str,
    *,
    timing: str = "airspeed",
    warn: Callable[[str], None] | None = None,
) -> PeriodicPlan:
    """The plain orbit of a calm-air orbit plan, flown in the model's wind, started settled.

    The cable starts from the calm equilibrium `equilibrium` (about the origin, shifted to the
    geometry's centre and altitude) and is brought to the periodic state of the timed orbit.

    Parameters
    ----------
    make_model : callable
        ``make_model()`` -> a fresh :class:`CableModel` of the cable in the wind.
    geometry : CircleGeometry
    airspeed_m_s : float
    direction : int
    equilibrium : RelativeEquilibrium
    source : str
        How the orbit was chosen (the plan's ``source`` begins with it).
    timing : {"airspeed", "ground"}
    warn : callable, optional
    """
    wind = make_model().wind
    top_p, _, _, q, v = equilibrium.inertial_state(0.0)
    phase = math.atan2(top_p[1], top_p[0])
    orbit = plain_orbit(geometry, airspeed_m_s, timing, wind, direction=direction, phase_rad=phase)
    start = orbit(np.zeros(1))[0][0]
    state = settled_state(make_model(), orbit, (q + (start - top_p), v), warn=warn)
    state = state.advanced(make_model(), steady_start(state, wind))
    how = "airspeed held" if timing == "airspeed" else "constant angular rate (ground-timed)"
    return PeriodicPlan(
        state.orbit, state, orbit.period_s, direction, timing, airspeed_m_s, geometry,
        f"{source}, {how}, started in its periodic state (prescribed motion) where it is nearest a steady "
        "level turn",
    )  # fmt: skip
