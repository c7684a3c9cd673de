"""Steady-turn trim of the JSBSim towplane with the tow force applied.

:func:`initialize_orbit` solves for alpha, bank, throttle, elevator, aileron and rudder with
``scipy.optimize.least_squares`` (finite-difference step 1e-3: the aerodynamics are table
look-ups), with the six body accelerations and the turn-rate error as residuals. JSBSim's own trim
often fails in a steady turn with a tow force and does not write its result back to the initial
conditions (docs/architecture.md section 8).

Each evaluation (:func:`_place_on_orbit`) writes a complete IC (attitude, body velocities, the
body rates of the steady turn), runs ``run_ic()``, settles the engine with the airframe frozen
(JSBSim's own ``get_steady_state`` does not converge right after ``run_ic()``), re-applies the IC,
and evaluates the derivatives at zero time step three times (alpha-dot uses the previous pass's
accelerations).

Earth rotation stays on in JSBSim (Coriolis acceleration 2 Omega_e V ~ 5e-3 m/s^2 at 35 m/s);
the trim absorbs it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from scipy.optimize import least_squares

from cosim.flight.controls import Controls
from cosim.flight.frames import (
    M_PER_FT,
    N_PER_LBF,
    EnuFrame,
    air_velocity_body,
    ecef_to_enu_matrix,
    enu_to_ned,
    local_to_body,
    steady_flight_attitude,
)
from cosim.physics.atmosphere import GRAVITY_M_S2, WindField, isa_density

#: Engine settling with the airframe frozen: the step, frames per convergence check (0.27 s),
#: tolerance. The engine's steady state does not depend on the step (the same engine speed to
#: 1e-12 at 1/120 s and 1/15 s), so the settling takes a coarse one: 1/30 s is well inside the
#: stability of the engine's lags (0.36 s and 1.6 s) and needs a quarter of the frames of 1/120 s.
_SETTLE_DT_S = 1.0 / 30.0
_SETTLE_CHUNK = 8
_SETTLE_MAX_CHUNKS = 200
_SETTLE_RPM_TOL = 1e-4
#: Below this engine speed the trim restarts the engine (a trial at idle may have stopped it).
_RESTART_RPM = 500.0
#: JSBSim's airframe integrators, frozen while the engine settles.
_INTEGRATORS = (
    "simulation/integrator/rate/rotational",
    "simulation/integrator/rate/translational",
    "simulation/integrator/position/rotational",
    "simulation/integrator/position/translational",
)


class TrimmableAircraft(Protocol):
    """What the trim uses of the JSBSim wrapper (:class:`cosim.flight.towplane.Towplane`)."""

    #: The ``jsbsim.FGFDMExec``.
    fdm: Any
    #: JSBSim time step [s].
    dt_s: float
    #: The ENU frame of the wrapper's positions.
    frame: EnuFrame
    #: Frames run so far to settle the engine (a cost counter the trim adds to).
    settle_frames: int

    def set_controls(self, controls: Controls) -> Controls:
        """Write the control commands."""

    def set_wind(self, wind: WindField | None, altitude_m: float | None = None) -> np.ndarray:
        """Set the wind at an altitude (ENU) and return it."""

    def set_tow_force(self, force_enu_N: np.ndarray) -> None:
        """Write the force of the cable on the towplane (ENU) [N]."""

    def cg_state(self) -> tuple[np.ndarray, np.ndarray]:
        """CG position [m] and velocity [m/s] in ENU."""

    def hitch_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Tow-hitch position [m] and velocity [m/s] in ENU."""


@dataclass(frozen=True)
class TrimResult:
    """Outcome of :func:`initialize_orbit`.

    Attributes
    ----------
    controls : Controls
        The trimmed controls (already applied to the model).
    alpha_rad, beta_rad, bank_rad, pitch_rad, heading_rad : float
        Trimmed aerodynamic and Euler angles (bank positive right wing down; a counter-clockwise
        orbit has a negative bank).
    throttle : float
        Same as ``controls.throttle``.
    turn_rate_rad_s : float
        Commanded rate of turn about ENU +z (positive counter-clockwise).
    residual_norm : float
        Norm of the scaled residual vector (body accelerations in m/s^2, angular accelerations
        in rad/s^2 times 10 m, turn-rate error in rad/s times the airspeed).
    residuals : numpy.ndarray
        The residuals (udot, vdot, wdot less their steady-turn values [m/s^2], pdot, qdot, rdot
        [rad/s^2], psidot error [rad/s]).
    success : bool
        True when the residual norm is below ``tolerance`` and no control is saturated.
    evaluations : int
        Number of model evaluations used.
    message : str
        Solver message.
    """

    controls: Controls
    alpha_rad: float
    beta_rad: float
    bank_rad: float
    pitch_rad: float
    heading_rad: float
    throttle: float
    turn_rate_rad_s: float
    residual_norm: float
    residuals: np.ndarray
    success: bool
    evaluations: int
    message: str


@dataclass(frozen=True)
class _Orbit:
    """The orbit point to trim at (the arguments of :func:`initialize_orbit`)."""

    radius_m: float
    airspeed_m_s: float
    altitude_m: float
    azimuth_rad: float
    center_enu_m: np.ndarray
    direction: int
    wind: WindField | None
    climb_rate_m_s: float = 0.0

    @property
    def horizontal_airspeed_m_s(self) -> float:
        """The airspeed's horizontal part (calm-air climb; exactly the airspeed when level)."""
        return math.sqrt(self.airspeed_m_s**2 - self.climb_rate_m_s**2)

    @property
    def flight_path_rad(self) -> float:
        """The air-relative flight-path angle (exactly 0 when level)."""
        return math.asin(self.climb_rate_m_s / self.airspeed_m_s)


def _helix_airspeed(turn_rate_rad_s: float, radius_m: float, climb_rate_m_s: float) -> float:
    """The airspeed of a calm-air helix: omega R along the circle and the climb rate up it."""
    return math.hypot(turn_rate_rad_s * radius_m, climb_rate_m_s)


def initialize_orbit(
    aircraft: TrimmableAircraft,
    radius_m: float,
    airspeed_m_s: float,
    altitude_m: float,
    azimuth_rad: float = 0.0,
    tow_force_enu_N: np.ndarray | None = None,
    center_enu_m: tuple[float, float] = (0.0, 0.0),
    direction: int = 1,
    wind: WindField | None = None,
    *,
    beta_rad: float = 0.0,
    tolerance: float = 1e-3,
    initial_controls: Controls | None = None,
    fallback_guesses: bool = True,
    climb_rate_m_s: float = 0.0,
) -> TrimResult:
    """Place the aircraft on a circular orbit, level or climbing, and trim it there, the tow force applied.

    Parameters
    ----------
    aircraft : TrimmableAircraft
        The JSBSim wrapper (:class:`cosim.flight.towplane.Towplane`); left at the trimmed IC
        with the trimmed controls, the tow force and the wind applied, and the clock at 0.
    radius_m, airspeed_m_s, altitude_m : float
        Orbit radius, true airspeed and ENU altitude. ``radius_m = math.inf`` trims straight
        and level flight at the centre, along the direction the orbit tangent would have.
    azimuth_rad : float
        Position angle on the orbit, from east towards north, about the centre.
    tow_force_enu_N : array_like (3,), optional
        Tow force acting at the IC [N, ENU]; it stays applied after the trim.
    center_enu_m : (float, float)
        Orbit centre (east, north) [m].
    direction : {+1, -1}
        +1 counter-clockwise seen from above (the project's convention), -1 clockwise.
    wind : WindField, optional
        Wind; the IC heading is chosen so that the ground track follows the orbit tangent at
        the given airspeed. The trim is then for the local (instantaneous) condition, with the
        turn rate airspeed / radius.
    beta_rad : float
        Side-slip held fixed in the trim (0: coordinated).
    tolerance : float
        Residual norm below which the trim counts as a success.
    initial_controls : Controls, optional
        Starting guess.
    fallback_guesses : bool
        If the trim from `initial_controls` does not converge, try again from a few throttle
        settings (the default). False: `initial_controls` only (a scan whose neighbouring trim
        is a good guess, and where a failure means the engine is at its end).
    climb_rate_m_s : float
        Vertical speed through the air [m/s] (default 0: level): a steady climbing turn, a helix,
        at the flight-path angle asin(climb / airspeed); the turn rate is the airspeed's
        horizontal part over the radius.

    Returns
    -------
    TrimResult

    Raises
    ------
    ValueError
        For a direction other than +-1, a non-positive radius or airspeed, a climb rate not
        below the airspeed, or a wind too strong for the airspeed.

    Notes
    -----
    Unknowns: alpha, bank, throttle, elevator, aileron, rudder. Residuals: the six body
    accelerations and the turn-rate error (least squares, finite-difference step 1e-3; the
    aerodynamics are table look-ups). The body rates of the IC are those of the steady turn.
    """
    if direction not in (1, -1):
        raise ValueError("direction must be +1 (counter-clockwise) or -1 (clockwise)")
    if not radius_m > 0 or not airspeed_m_s > 0:
        raise ValueError("radius_m and airspeed_m_s must be positive")
    if not abs(climb_rate_m_s) < airspeed_m_s:
        raise ValueError("climb_rate_m_s must be below the airspeed")
    force = np.zeros(3) if tow_force_enu_N is None else np.asarray(tow_force_enu_N, dtype=float)
    orbit = _Orbit(
        radius_m=float(radius_m),
        airspeed_m_s=float(airspeed_m_s),
        altitude_m=float(altitude_m),
        azimuth_rad=float(azimuth_rad),
        center_enu_m=np.asarray(center_enu_m, dtype=float),
        direction=int(direction),
        wind=wind,
        climb_rate_m_s=float(climb_rate_m_s),
    )
    aircraft.set_tow_force(force)
    alpha0, bank0, elevator0 = _initial_guess(aircraft.fdm, orbit, force)
    lower = np.array([-0.2, -1.3, 0.0, -1.0, -1.0, -1.0])
    upper = np.array([0.35, 1.3, 1.0, 1.0, 1.0, 1.0])
    scale = np.array([1.0, 1.0, 1.0, 10.0, 10.0, 10.0, airspeed_m_s])
    psidot_target = -direction * orbit.horizontal_airspeed_m_s / radius_m
    count = [0]

    def residual(x: np.ndarray) -> np.ndarray:
        count[0] += 1
        ctl = Controls(throttle=x[2], elevator=x[3], aileron=x[4], rudder=x[5])
        *_, steady = _place_on_orbit(aircraft, orbit, x[0], beta_rad, x[1], ctl)
        d = body_derivatives(aircraft.fdm)
        d[:3] -= steady
        d[6] -= psidot_target
        return d * scale

    if initial_controls is not None:
        c = initial_controls
        guesses = [np.array([alpha0, bank0, c.throttle, c.elevator, c.aileron, c.rudder])]
    else:
        guesses = []
    # The piston engine's thrust is very non-linear in throttle (fine-pitch stop below
    # about 0.9): try a few throttle settings until one converges.
    if fallback_guesses or not guesses:
        guesses += [np.array([alpha0, bank0, t, elevator0, 0.0, 0.0]) for t in (0.75, 0.9, 0.6, 0.97)]
    best = None
    for x0 in guesses:
        x0 = np.clip(x0, lower + 1e-6, upper - 1e-6)
        sol = least_squares(
            residual,
            x0,
            bounds=(lower, upper),
            diff_step=1e-3,
            xtol=1e-12,
            ftol=1e-12,
            gtol=1e-12,
            max_nfev=400,
        )
        if best is None or sol.cost < best.cost:
            best = sol
        if np.sqrt(2.0 * sol.cost) < tolerance:
            break
    sol = best
    x = sol.x
    ctl = Controls(throttle=x[2], elevator=x[3], aileron=x[4], rudder=x[5])
    psi, psidot, steady = _place_on_orbit(aircraft, orbit, x[0], beta_rad, x[1], ctl)
    res = body_derivatives(aircraft.fdm)
    res[:3] -= steady
    res[6] -= psidot_target
    norm = float(np.linalg.norm(res * scale))
    saturated = bool(
        np.any(np.isclose(x[2:], lower[2:], atol=1e-4)) or np.any(np.isclose(x[2:], upper[2:], atol=1e-4))
    )
    return TrimResult(
        controls=ctl,
        alpha_rad=float(x[0]),
        beta_rad=float(beta_rad),
        bank_rad=float(x[1]),
        pitch_rad=aircraft.fdm["attitude/theta-rad"],
        heading_rad=psi,
        throttle=float(x[2]),
        turn_rate_rad_s=-psidot,
        residual_norm=norm,
        residuals=res,
        success=bool(norm < tolerance and not saturated),
        evaluations=count[0] + 1,
        message=str(sol.message),
    )


@dataclass(frozen=True)
class TowPointTrim:
    """Outcome of :func:`initialize_tow_point_orbit`: the tow point trimmed on its orbit.

    Attributes
    ----------
    trim : TrimResult
        The steady-turn trim of the last iteration (its orbit is the CG's).
    cg_radius_m, cg_azimuth_rad, cg_altitude_m : float
        The CG's orbit that puts the hitch on the requested one.
    airspeed_m_s : float
        The CG's true airspeed of that trim (calm air: turn rate times the CG's radius).
    hitch_position_enu_m, hitch_velocity_enu_m_s : numpy.ndarray
        The hitch as trimmed (ENU).
    hitch_error_m : float
        Distance of the trimmed hitch from the requested point [m].
    hitch_velocity_error_m_s : float
        |hitch velocity - omega z x (hitch - centre)| [m/s] (the rigid rotation of the orbit, calm air).
    iterations : int
        Trims run.
    """

    trim: TrimResult
    cg_radius_m: float
    cg_azimuth_rad: float
    cg_altitude_m: float
    airspeed_m_s: float
    hitch_position_enu_m: np.ndarray
    hitch_velocity_enu_m_s: np.ndarray
    hitch_error_m: float
    hitch_velocity_error_m_s: float
    iterations: int

    @property
    def success(self) -> bool:
        """The trim converged and the hitch is within a millimetre of the requested point."""
        return bool(self.trim.success and self.hitch_error_m < 1e-3)


def initialize_tow_point_orbit(
    aircraft: TrimmableAircraft,
    radius_m: float,
    turn_rate_rad_s: float,
    altitude_m: float,
    azimuth_rad: float = 0.0,
    tow_force_enu_N: np.ndarray | None = None,
    center_enu_m: tuple[float, float] = (0.0, 0.0),
    wind: WindField | None = None,
    *,
    tolerance_m: float = 1e-4,
    max_iterations: int = 8,
    beta_rad: float = 0.0,
    prime_frames: int = 0,
    climb_rate_m_s: float = 0.0,
) -> TowPointTrim:
    """Trim the aircraft in a steady turn that puts its *tow hitch* on a given orbit's point.

    The hitch sits 3.8 m aft of and 0.3 m below the CG of the project's towplane (aircraft
    XML); in a steady turn at rate omega every point of the aircraft turns rigidly about the
    orbit axis, so the hitch is on a circle of its own, with the velocity omega z x r. This
    finds the CG orbit (radius, azimuth, altitude) whose trimmed hitch lands on the requested
    point of the requested circle: a fixed point on the hitch's offset from the CG, expressed
    in the CG's radial, tangential and vertical axes (it hardly changes with the CG's orbit;
    two or three trims reach 1e-4 m).

    Parameters
    ----------
    aircraft : TrimmableAircraft
        Left at the last trim (see :func:`initialize_orbit`).
    radius_m, altitude_m : float
        The hitch's orbit radius about `center_enu_m` and its altitude (ENU) [m].
    turn_rate_rad_s : float
        Rate of turn about +z [rad/s]: positive counter-clockwise seen from above.
    azimuth_rad : float
        The hitch's position angle about the centre, from east towards north.
    tow_force_enu_N : array_like (3,), optional
        Tow force acting at the IC [N, ENU].
    center_enu_m : (float, float)
        Orbit centre [m].
    wind : WindField, optional
        Wind at the CG. The airspeed stays omega R_cg, the calm orbit's (what an aircraft holding
        its airspeed on the orbit flies), with the ground track along the tangent; in wind the
        hitch's ground velocity then differs from the rigid rotation.
    tolerance_m : float
        Stop when the hitch is this close to the requested point.
    max_iterations : int
        Trims at most; the first trim that does not succeed ends the iteration (its result says so).
    beta_rad : float
        Side-slip held in the trim.
    prime_frames : int
        Trim this many JSBSim frames earlier on the turn (the azimuth and the tow force turned back
        by omega times that time) and fly them with the trimmed controls, the tow force turning
        with the orbit, before the clock is set to 0 (:data:`PRIMING_FRAMES`). JSBSim's multistep
        integrators (Adams-Bashforth for the translational state) start from a history filled with
        the derivatives at ``run_ic()``: without priming, the first two frames move the position off
        the velocity by up to 1e-2 m/s, and a cable coupled from the first frame feels it as a
        +-50 N jolt of its stiff top link. Primed, the hitch is on the target to about 1e-4 m. In
        wind the ground track over the priming is not the circle's arc (a few tenths of a metre
        off): the miss after the priming is fed back into the trim's target, a trim or two more.
    climb_rate_m_s : float
        Vertical speed [m/s] of the turn (default 0: level; :func:`initialize_orbit`): the start
        of a path that climbs there is trimmed climbing, so that its feed-forward, which flies the
        path's flight-path angle from the first frame, starts from the trimmed pitch.

    Returns
    -------
    TowPointTrim
        Its hitch and error are those after the priming.
    """
    if not radius_m > 0 or turn_rate_rad_s == 0.0:
        raise ValueError("radius_m must be positive and turn_rate_rad_s non-zero")
    direction = 1 if turn_rate_rad_s > 0 else -1
    rate = abs(float(turn_rate_rad_s))
    cx, cy = (float(c) for c in center_enu_m)
    lead = float(turn_rate_rad_s) * prime_frames * aircraft.dt_s  # the angle turned while priming
    force = np.zeros(3) if tow_force_enu_N is None else np.asarray(tow_force_enu_N, dtype=float)
    final_azimuth, azimuth_rad = azimuth_rad, azimuth_rad - lead
    tow_force_enu_N = _turned(force, -lead)
    final_target = _circle_point(cx, cy, radius_m, final_azimuth, altitude_m)
    # The trim's target is moved by the measured miss after the priming, which in wind is the
    # difference of the ground and the circle's motion over the priming (a few tenths of a metre).
    shift = np.zeros(3)
    controls, trims = None, 0
    for _ in range(_PRIMING_CORRECTIONS if prime_frames > 0 else 1):
        trim, cg_radius, cg_azimuth, cg_altitude, iteration, controls = _trim_hitch_at(
            aircraft, radius_m=radius_m, rate=rate, direction=direction, altitude_m=altitude_m + shift[2],
            azimuth_rad=azimuth_rad, tow_force_enu_N=tow_force_enu_N, center=(cx + shift[0], cy + shift[1]),
            wind=wind, beta_rad=beta_rad, tolerance_m=tolerance_m, max_iterations=max_iterations,
            controls=controls, climb_rate_m_s=float(climb_rate_m_s),
        )  # fmt: skip
        trims += iteration
        if prime_frames > 0:
            for k in range(prime_frames):
                aircraft.set_tow_force(_turned(force, -lead + (k + 1) * turn_rate_rad_s * aircraft.dt_s))
                aircraft.fdm.run()
            aircraft.fdm.set_sim_time(0.0)
        hitch, hitch_v = aircraft.hitch_state()
        miss = hitch - final_target
        error = float(np.linalg.norm(miss))
        if error < tolerance_m or not trim.success:
            break
        shift -= miss
    rigid = direction * rate * np.array([-(hitch[1] - cy), hitch[0] - cx, 0.0])
    rigid[2] = climb_rate_m_s
    return TowPointTrim(
        trim=trim,
        cg_radius_m=cg_radius,
        cg_azimuth_rad=cg_azimuth,
        cg_altitude_m=cg_altitude,
        airspeed_m_s=_helix_airspeed(rate, cg_radius, climb_rate_m_s),
        hitch_position_enu_m=hitch,
        hitch_velocity_enu_m_s=hitch_v,
        hitch_error_m=error,
        hitch_velocity_error_m_s=float(np.linalg.norm(hitch_v - rigid)),
        iterations=trims,
    )


#: Trims with the priming's miss fed back at most (calm air needs one, wind two or three).
_PRIMING_CORRECTIONS = 4


def _circle_point(cx: float, cy: float, radius_m: float, azimuth_rad: float, altitude_m: float) -> np.ndarray:
    """The point of a level circle at an azimuth (ENU)."""
    x, y = cx + radius_m * math.cos(azimuth_rad), cy + radius_m * math.sin(azimuth_rad)
    return np.array([x, y, altitude_m])


def _trim_hitch_at(
    aircraft: TrimmableAircraft,
    *,
    radius_m: float,
    rate: float,
    direction: int,
    altitude_m: float,
    azimuth_rad: float,
    tow_force_enu_N: np.ndarray,
    center: tuple[float, float],
    wind: WindField | None,
    beta_rad: float,
    tolerance_m: float,
    max_iterations: int,
    controls: Controls | None,
    climb_rate_m_s: float = 0.0,
) -> tuple[TrimResult, float, float, float, int, Controls]:
    """The steady-turn trims of :func:`initialize_tow_point_orbit` that put the hitch on a circle's point.

    Returns the last trim, the CG's orbit (radius, azimuth, altitude), the trims run and the controls.
    """
    target = _circle_point(center[0], center[1], radius_m, azimuth_rad, altitude_m)
    cg_radius, cg_azimuth, cg_altitude = float(radius_m), float(azimuth_rad), float(altitude_m)
    for iteration in range(1, max_iterations + 1):
        radial = np.array([math.cos(cg_azimuth), math.sin(cg_azimuth), 0.0])
        tangent = direction * np.array([-radial[1], radial[0], 0.0])
        trim = initialize_orbit(
            aircraft, cg_radius, _helix_airspeed(rate, cg_radius, climb_rate_m_s), cg_altitude, cg_azimuth,
            tow_force_enu_N, center, direction, wind, beta_rad=beta_rad, initial_controls=controls,
            climb_rate_m_s=climb_rate_m_s,
        )  # fmt: skip
        controls = trim.controls
        cg, _ = aircraft.cg_state()
        hitch, _ = aircraft.hitch_state()
        close = float(np.linalg.norm(hitch - target)) < tolerance_m
        if close or iteration == max_iterations or not trim.success:
            break  # (a CG that cannot be trimmed gives no offset to iterate on)
        # The hitch's offset from the CG in the CG's radial, tangential (direction of flight) and
        # vertical axes; put the CG where that offset lands on the target.
        d = hitch - cg
        d_radial, d_tangent = float(d @ radial), float(d @ tangent)
        cg_radius = math.sqrt(radius_m**2 - d_tangent**2) - d_radial
        cg_azimuth = azimuth_rad - direction * math.atan2(d_tangent, cg_radius + d_radial)
        # The altitude by the measured miss: JSBSim's IC altitude and the ENU one differ by a
        # constant centimetre or so (its sea-level reference against the tangent plane).
        cg_altitude += altitude_m - float(hitch[2])
    return trim, cg_radius, cg_azimuth, cg_altitude, iteration, controls


#: JSBSim frames the coupled start primes the integrators with (:func:`initialize_tow_point_orbit`).
PRIMING_FRAMES = 4


def _turned(vector: np.ndarray, angle_rad: float) -> np.ndarray:
    """`vector` turned by `angle_rad` about the vertical."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([c * vector[0] - s * vector[1], s * vector[0] + c * vector[1], vector[2]])


def _initial_guess(fdm: Any, orbit: _Orbit, force: np.ndarray) -> tuple[float, float, float]:
    """Starting alpha, bank and elevator from the tug's lift and pitching-moment curves (docs/towplane.md)."""
    v = orbit.airspeed_m_s
    bank0 = -orbit.direction * math.atan(v**2 / (GRAVITY_M_S2 * orbit.radius_m))
    rho = float(isa_density(orbit.altitude_m))
    weight = fdm["inertia/weight-lbs"] * N_PER_LBF - force[2]
    area = fdm["metrics/Sw-sqft"] * M_PER_FT**2
    cl = weight / math.cos(bank0) / (0.5 * rho * v**2 * area)
    alpha0 = float(np.clip((cl - 0.25) / 4.8, -0.1, 0.25))
    elevator0 = float(np.clip((0.04 - 0.89 * alpha0) / 1.28 / 0.4363, -0.9, 0.9))
    return alpha0, bank0, elevator0


def _place_on_orbit(
    aircraft: TrimmableAircraft, orbit: _Orbit, alpha: float, beta: float, bank: float, controls: Controls
) -> tuple[float, float, np.ndarray]:
    """Write the IC for the orbit point and angles, run_ic, settle the engine.

    Returns psi, psi-dot and the body-axis derivative of the ground velocity [m/s^2] in the steady
    turn through the air: the air velocity is fixed in the body, so ``d/dt|_body v_ground =
    -omega_body x wind_body`` (zero in calm air). Trimming that derivative to zero instead would fly
    a turn whose ground acceleration is omega x v_ground: downwind, more bank than the path asks.
    """
    f = aircraft.fdm
    theta_pos = orbit.azimuth_rad
    radial = np.array([math.cos(theta_pos), math.sin(theta_pos), 0.0])
    pos = np.array([orbit.center_enu_m[0], orbit.center_enu_m[1], orbit.altitude_m])
    if math.isfinite(orbit.radius_m):
        pos = pos + orbit.radius_m * radial
    tangent = orbit.direction * np.array([-math.sin(theta_pos), math.cos(theta_pos), 0.0])
    lat, lon, h = aircraft.frame.to_geodetic(pos)
    # Course over ground along the tangent, in the ENU axes at the aircraft.
    t_local = ecef_to_enu_matrix(lat, lon) @ aircraft.frame.vector_to_ecef(tangent)
    wind = np.zeros(3) if orbit.wind is None else np.asarray(orbit.wind.velocity(pos[2]))
    # Air-relative velocity direction: ground velocity V_g t minus wind with |v_air| = V.
    v_air_dir = _air_direction(t_local, wind, orbit.horizontal_airspeed_m_s)
    chi_air = math.atan2(v_air_dir[0], v_air_dir[1])
    psidot = -orbit.direction * orbit.horizontal_airspeed_m_s / orbit.radius_m
    theta, psi = steady_flight_attitude(alpha, beta, bank, chi_air, orbit.flight_path_rad)
    # Ground velocity in body axes: air velocity plus wind (the propagated state is
    # earth-relative; JSBSim's airspeed is that minus the atmosphere's wind).
    v_body_air = air_velocity_body(orbit.airspeed_m_s, alpha, beta)
    v_body = v_body_air + local_to_body(bank, theta, psi) @ enu_to_ned(wind)
    f["ic/lat-geod-rad"] = lat
    f["ic/long-gc-rad"] = lon
    f["ic/h-sl-ft"] = h / M_PER_FT
    aircraft.set_wind(orbit.wind, pos[2])
    # Attitude first, then all three body velocities, so that nothing depends on the previous IC.
    f["ic/phi-rad"] = bank
    f["ic/theta-rad"] = theta
    f["ic/psi-true-rad"] = psi
    f["ic/u-fps"] = v_body[0] / M_PER_FT
    f["ic/v-fps"] = v_body[1] / M_PER_FT
    f["ic/w-fps"] = v_body[2] / M_PER_FT
    # The body rates of a steady turn at psi-dot (theta-dot = phi-dot = 0).
    body_rates = np.array([-psidot * math.sin(theta), psidot * math.cos(theta) * math.sin(bank),
                           psidot * math.cos(theta) * math.cos(bank)])  # fmt: skip
    f["ic/p-rad_sec"], f["ic/q-rad_sec"], f["ic/r-rad_sec"] = (float(w) for w in body_rates)
    steady_derivative = -np.cross(body_rates, local_to_body(bank, theta, psi) @ enu_to_ned(wind))
    aircraft.set_controls(controls)
    _run_ic(aircraft, orbit.wind, pos[2])
    if not f["propulsion/engine/set-running"] or f["propulsion/engine/engine-rpm"] < _RESTART_RPM:
        # Starting the engine resets the throttle and mixture commands: apply them again.
        f["propulsion/set-running"] = -1
        aircraft.set_controls(controls)
    aircraft.settle_frames += settle_engine(f, aircraft.dt_s)
    # The settling ran with the airframe frozen in inertial space while the earth turned
    # beneath it: apply the IC again (the engine state is kept) and restart the clock.
    _run_ic(aircraft, orbit.wind, pos[2])
    f.set_sim_time(0.0)
    return psi, psidot, steady_derivative


def _run_ic(aircraft: TrimmableAircraft, wind: WindField | None, altitude_m: float) -> None:
    """JSBSim's ``run_ic()``, then the wind again (run_ic() resets it to the IC's, zero)."""
    if not aircraft.fdm.run_ic():
        raise RuntimeError("JSBSim run_ic() failed")
    aircraft.set_wind(wind, altitude_m)


def settle_engine(fdm: Any, dt_s: float, *, rpm_tolerance: float = _SETTLE_RPM_TOL) -> int:
    """Bring the engine and propeller to their steady state at the current flight condition.

    The airframe integrators are frozen and JSBSim is run at a coarse step (``_SETTLE_DT_S``)
    until the engine speed stops changing; then the step `dt_s` is restored. ``FGPropulsion.get_steady_state``
    is not used: right after ``run_ic()`` the engine sees a zero time step and it does not converge.
    `rpm_tolerance` is the change of engine speed per chunk of frames that ends the settling.
    Returns the number of frames run.
    """
    f = fdm
    saved = [f[name] for name in _INTEGRATORS]
    for name in _INTEGRATORS:
        f[name] = 0
    f["propulsion/fuel_freeze"] = 1
    f.set_dt(_SETTLE_DT_S)
    rpm = f["propulsion/engine/engine-rpm"]
    frames = 0
    for _ in range(_SETTLE_MAX_CHUNKS):
        for _ in range(_SETTLE_CHUNK):
            f.run()
        frames += _SETTLE_CHUNK
        new = f["propulsion/engine/engine-rpm"]
        if abs(new - rpm) < rpm_tolerance:
            break
        rpm = new
    f.set_dt(dt_s)
    f["propulsion/fuel_freeze"] = 0
    for name, value in zip(_INTEGRATORS, saved, strict=True):
        f[name] = value
    return frames


def _air_direction(ground_dir: np.ndarray, wind: np.ndarray, airspeed: float) -> np.ndarray:
    """Unit air-relative velocity direction for a ground track along `ground_dir` (ENU)."""
    w_along = float(wind @ ground_dir)
    w_perp = wind - w_along * ground_dir
    disc = airspeed**2 - float(w_perp @ w_perp)
    if disc <= 0.0:
        raise ValueError("wind too strong for the requested airspeed")
    vg = w_along + math.sqrt(disc)
    v_air = vg * ground_dir - wind
    return v_air / np.linalg.norm(v_air)


def body_derivatives(fdm: Any) -> np.ndarray:
    """Body accelerations and turn rate at the current state, without advancing time."""
    f = fdm
    # JSBSim's alpha-dot and beta-dot use the previous pass's body accelerations: iterate the
    # zero-time-step evaluation to its fixed point so that the result depends on the state only.
    f.suspend_integration()
    for _ in range(3):
        f.run()
    f.resume_integration()
    return np.array(
        [
            f["accelerations/udot-ft_sec2"] * M_PER_FT,
            f["accelerations/vdot-ft_sec2"] * M_PER_FT,
            f["accelerations/wdot-ft_sec2"] * M_PER_FT,
            f["accelerations/pdot-rad_sec2"],
            f["accelerations/qdot-rad_sec2"],
            f["accelerations/rdot-rad_sec2"],
            f["velocities/psidot-rad_sec"],
        ]
    )
