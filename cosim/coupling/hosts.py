"""Hosts of the coupling loop: what moves the tow point and takes the tow force.

- :class:`PrescribedHost`: a tow point moved along a (possibly tilted) circular orbit;
- :class:`TrajectoryHost`: a tow point moved exactly along a time-parameterised path (a plan);
- :class:`JSBSimHost`: the JSBSim towplane flown by its autopilot.

Each host implements :class:`Host`, the protocol that :class:`cosim.coupling.loop.CoSimulation`
drives at every step.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Protocol

import numpy as np

from cosim.coupling.gusts import GustSampler
from cosim.coupling.status import RunStatus
from cosim.physics.atmosphere import GRAVITY_M_S2, WindField
from cosim.planning.ground_speed import ground_speed
from cosim.planning.limits import coordinated_flight
from cosim.planning.wind_orbit import CircleGeometry


class Host(Protocol):
    """What the coupling loop needs from the towplane side.

    Attributes
    ----------
    time_s : float
        Current host time [s].
    dt_s : float
        Host step [s].
    force_lag_steps : int
        0 if a force set now acts during the next :meth:`advance`, 1 if it acts one step later.
    """

    time_s: float
    dt_s: float
    force_lag_steps: int

    def advance(self) -> None:
        """Advance one step of ``dt_s`` (controls included)."""

    def hitch_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Tow-point position, velocity (ENU) and acceleration (or None) now."""

    def set_tow_force(self, force_enu_N: np.ndarray) -> None:
        """The force of the cable on the towplane (ENU) [N]."""

    def telemetry(self, out: np.ndarray) -> None:
        """Fill the towplane channels of a log row in place.

        `out` is the slice ``x_m .. throttle`` of :data:`cosim.coupling.runlog.TIMESERIES_COLUMNS`:
        CG position, velocity, roll/pitch/heading [deg], airspeed, bank [deg], throttle.
        """

    def check(self) -> tuple[RunStatus, str] | None:
        """``(status, message)`` if the host cannot go on (stall, ground, saturation), else None."""


# --------------------------------------------------------------------------- prescribed motion
#: The (possibly shifted and tilted) circular towplane orbit: the planning layer's circle.
OrbitGeometry = CircleGeometry


class PrescribedHost:
    """A tow point moved along an :class:`OrbitGeometry`, ignoring the tow force.

    The phase rate is either constant (``speed_mode="ground"``: ground speed `speed_m_s` on
    the horizontal circle, an exact relative-equilibrium orbit in calm air) or set so that the
    airspeed is `speed_m_s` in the wind at the towplane (``speed_mode="airspeed"``, what an
    aircraft holding airspeed on a ground-referenced orbit does).

    Parameters
    ----------
    geometry : OrbitGeometry
    speed_m_s : float
    dt_s : float
        Host step [s].
    direction : int
        +1 counter-clockwise seen from above, -1 clockwise.
    phase_rad : float
        Orbit phase theta at `time_s`.
    time_s : float
        Start time [s].
    speed_mode : {"ground", "airspeed"}
    wind : WindField, optional
        The wind (for airspeed and for ``speed_mode="airspeed"``).
    mass_kg : float
        Point mass used for the bank-angle estimate in the telemetry (the project's towplane,
        750 kg): bank is the angle, about the air-relative velocity, of the aerodynamic force
        m (a + g z) - F_tow that the aircraft would have to produce.
    force_lag_steps : int
        Emulate a host that applies a force one step late (as JSBSim does); the force the
        host "feels" during each step is kept in :attr:`applied_forces_N` for tests.
    record_forces : bool
        Keep :attr:`applied_forces_N` (a list of (time_s, force)).
    """

    def __init__(
        self,
        geometry: OrbitGeometry,
        speed_m_s: float,
        dt_s: float,
        *,
        direction: int = 1,
        phase_rad: float = 0.0,
        time_s: float = 0.0,
        speed_mode: str = "ground",
        wind: WindField | None = None,
        mass_kg: float = 750.0,
        force_lag_steps: int = 0,
        record_forces: bool = False,
    ) -> None:
        if speed_mode not in ("ground", "airspeed"):
            raise ValueError(f"speed_mode must be 'ground' or 'airspeed', not {speed_mode!r}")
        if direction not in (1, -1):
            raise ValueError("direction must be +1 or -1")
        self.geometry = geometry
        self.speed_m_s = float(speed_m_s)
        self.dt_s = float(dt_s)
        self.direction = direction
        self.speed_mode = speed_mode
        self.wind = wind or WindField()
        self._wind_top = self.wind.velocity(geometry.altitude_m)  # wind at the orbit's altitude
        self.mass_kg = float(mass_kg)
        self.force_lag_steps = int(force_lag_steps)
        self.time_s = float(time_s)
        self.theta = float(phase_rad)
        self._queue = [np.zeros(3) for _ in range(self.force_lag_steps + 1)]
        self.position_m = np.zeros(3)
        self.velocity_m_s = np.zeros(3)
        self.acceleration_m_s2 = np.zeros(3)
        self.record_forces = record_forces
        self.applied_forces_N: list[tuple[float, np.ndarray]] = []
        self._update_state()

    # ------------------------------------------------------------------ kinematics
    def phase_rate(self, theta: float) -> float:
        """D theta / dt at phase `theta` [rad/s] (signed by the direction)."""
        if self.speed_mode == "ground":
            return self.direction * self.speed_m_s / self.geometry.radius_m
        g = self.geometry
        r, amp = g.radius_m, g.tilt_amplitude_m
        dx, dy, dz = -r * math.sin(theta), r * math.cos(theta), -amp * math.sin(theta - g.tilt_phase_rad)
        norm = math.sqrt(dx * dx + dy * dy + dz * dz)
        # |s t - w| = V with t the unit path tangent in the direction of motion.
        wx, wy = self._wind_top[0], self._wind_top[1]
        wt = self.direction * (wx * dx + wy * dy) / norm
        speed = float(ground_speed(self.speed_m_s, wt, wx * wx + wy * wy))
        if math.isnan(speed) or speed == wt:  # V^2 - |w|^2 + (w.t)^2 is not positive
            raise ValueError("the wind is faster than the airspeed: the orbit cannot be flown")
        return self.direction * speed / norm

    def _update_state(self) -> None:
        theta = self.theta
        rate = self.phase_rate(theta)
        if self.speed_mode == "ground":
            d_rate = 0.0
        else:
            h = 1e-5
            d_rate = (self.phase_rate(theta + h) - self.phase_rate(theta - h)) / (2 * h)
        g = self.geometry
        c, s = math.cos(theta), math.sin(theta)
        ct, st = math.cos(theta - g.tilt_phase_rad), math.sin(theta - g.tilt_phase_rad)
        r, amp = g.radius_m, g.tilt_amplitude_m
        acc_t = d_rate * rate  # theta double dot
        rr = rate * rate
        p, v, a = self.position_m, self.velocity_m_s, self.acceleration_m_s2
        p[0], p[1], p[2] = g.center_m[0] + r * c, g.center_m[1] + r * s, g.altitude_m + amp * ct
        v[0], v[1], v[2] = -r * s * rate, r * c * rate, -amp * st * rate
        a[0] = -r * c * rr - r * s * acc_t
        a[1] = -r * s * rr + r * c * acc_t
        a[2] = -amp * ct * rr - amp * st * acc_t

    def advance(self) -> None:
        """Advance the phase by one step (RK4 on d theta/dt), then apply the queued force."""
        h = self.dt_s
        th = self.theta
        if self.speed_mode == "ground":
            self.theta = th + h * self.direction * self.speed_m_s / self.geometry.radius_m
        else:
            f = self.phase_rate
            k1 = f(th)
            k2 = f(th + 0.5 * h * k1)
            k3 = f(th + 0.5 * h * k2)
            k4 = f(th + h * k3)
            self.theta = th + h * (k1 + 2 * k2 + 2 * k3 + k4) / 6.0
        if self.record_forces:
            self.applied_forces_N.append((self.time_s, self._queue[0].copy()))
        self.time_s += h
        self._update_state()

    def hitch_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Tow-point position, velocity and acceleration (exact)."""
        return self.position_m, self.velocity_m_s, self.acceleration_m_s2

    def set_tow_force(self, force_enu_N: np.ndarray) -> None:
        """Queue the force; it acts after `force_lag_steps` further steps."""
        if self.force_lag_steps:
            self._queue.pop(0)
            self._queue.append(np.array(force_enu_N, float))
        else:
            self._queue[0] = np.array(force_enu_N, float)

    @property
    def tow_force_N(self) -> np.ndarray:
        """The force acting on the host now."""
        return self._queue[0]

    def telemetry(self, out: np.ndarray) -> None:
        """Position, velocity, attitude estimate, airspeed and bank (throttle is NaN)."""
        point_mass_telemetry(
            out,
            self.position_m,
            self.velocity_m_s,
            self.acceleration_m_s2,
            self._wind_top,
            self._queue[0],
            self.mass_kg,
        )

    def check(self) -> tuple[RunStatus, str] | None:
        """Prescribed motion never stalls."""
        return None


class TrajectoryHost:
    """A tow point moved exactly along a time-parameterised trajectory (e.g. a flatness plan).

    Parameters
    ----------
    motion : callable
        ``motion(t_array) -> (position (k, 3), velocity (k, 3), acceleration (k, 3))``, ENU.
    dt_s : float
        Host step [s].
    time_s : float
        Start time [s].
    wind : WindField, optional
        For the airspeed and bank estimates of the telemetry (taken at the tow point's altitude).
    mass_kg : float
        Point mass for the bank estimate (see :func:`point_mass_telemetry`).
    force_lag_steps : int
        Emulate a host that applies a force this many steps late.
    """

    def __init__(
        self,
        motion: Callable,
        dt_s: float,
        *,
        time_s: float = 0.0,
        wind: WindField | None = None,
        mass_kg: float = 750.0,
        force_lag_steps: int = 0,
    ) -> None:
        self.motion = motion
        self.dt_s = float(dt_s)
        self.time_s = float(time_s)
        self.wind = wind or WindField()
        self.mass_kg = float(mass_kg)
        self.force_lag_steps = int(force_lag_steps)
        self._queue = [np.zeros(3) for _ in range(self.force_lag_steps + 1)]
        self._update_state()

    def _update_state(self) -> None:
        p, v, a = self.motion(np.array([self.time_s]))
        self.position_m, self.velocity_m_s, self.acceleration_m_s2 = p[0], v[0], a[0]

    def advance(self) -> None:
        """Move to the next sample time."""
        self.time_s += self.dt_s
        self._update_state()

    def hitch_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Tow-point position, velocity and acceleration (exact)."""
        return self.position_m, self.velocity_m_s, self.acceleration_m_s2

    def set_tow_force(self, force_enu_N: np.ndarray) -> None:
        """Queue the force; it acts after `force_lag_steps` further steps."""
        self._queue.pop(0)
        self._queue.append(np.array(force_enu_N, float))

    def telemetry(self, out: np.ndarray) -> None:
        """Position, velocity, attitude estimate, airspeed and bank (throttle is NaN)."""
        wind = self.wind.velocity(self.position_m[2])
        point_mass_telemetry(
            out,
            self.position_m,
            self.velocity_m_s,
            self.acceleration_m_s2,
            wind,
            self._queue[0],
            self.mass_kg,
        )

    def check(self) -> tuple[RunStatus, str] | None:
        """Prescribed motion never stalls."""
        return None


def point_mass_telemetry(
    out: np.ndarray,
    p: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    wind: np.ndarray,
    tow_force_N: np.ndarray,
    mass_kg: float,
) -> None:
    """Telemetry row of a prescribed tow point: p, v, bank, pitch and heading estimates, airspeed.

    The attitude of a point-mass aircraft in coordinated flight: heading and flight-path angle of
    the air-relative velocity, and the bank of :func:`point_mass_bank_rad`. Throttle is NaN.
    """
    out[0:3] = p
    out[3:6] = v
    air = v - wind
    speed = float(np.linalg.norm(air))
    bank = point_mass_bank_rad(air, a, tow_force_N, mass_kg)
    out[6] = math.degrees(bank)
    out[7] = math.degrees(math.asin(max(-1.0, min(1.0, air[2] / speed)))) if speed > 0 else 0.0
    out[8] = math.degrees(math.atan2(air[0], air[1])) % 360.0
    out[9] = speed
    out[10] = out[6]
    out[11] = math.nan


def point_mass_bank_rad(
    air_velocity: np.ndarray, acceleration: np.ndarray, tow_force_N: np.ndarray, mass_kg: float
) -> float:
    """Bank angle of a point-mass aircraft that flies `acceleration` with the tow force applied.

    The aerodynamic force is F = m (a + g z) - F_tow; the bank is that of
    :func:`cosim.planning.limits.coordinated_flight` (positive right wing down). Zero at zero airspeed.
    """
    if not np.any(air_velocity):
        return 0.0
    force = mass_kg * (acceleration + np.array([0.0, 0.0, GRAVITY_M_S2])) - tow_force_N
    return float(coordinated_flight(force, air_velocity)[2][0])


# --------------------------------------------------------------------------- JSBSim host
def _control_values(controls) -> tuple[float, float, float, float]:
    """Throttle, elevator, aileron and rudder of a :class:`cosim.flight.controls.Controls`-like object."""
    return controls.throttle, controls.elevator, controls.aileron, controls.rudder


class JSBSimHost:
    """The JSBSim towplane flown by an autopilot, as a :class:`Host`.

    Parameters
    ----------
    towplane : cosim.flight.towplane.Towplane
        Trimmed on its initial orbit by the caller.
    autopilot : object
        ``update(time_s) -> Controls`` (see :mod:`cosim.flight.autopilot`), or ``update_values(time_s)``
        giving the four controls as floats (used when present); may expose ``saturated``
        (bool) for the saturation check and ``set_tow_force(force)`` for its feed-forward. It
        guides the towplane's hitch, the tow point (``towplane.guidance_inputs()``).
    wind : WindField, optional
        Set at the towplane's altitude before every step.
    air : GustSampler, optional
        The turbulence (:mod:`cosim.coupling.gusts`): the coupling loop samples it at the hitch
        before every step; its gust there (:attr:`GustSampler.tow_gust_m_s`) is added to the wind
        JSBSim is given.
    stall_alpha_rad : float
        Angle of attack at C_L,max of the project's towplane (0.29 rad, aircraft XML): at or
        above it the run stops with status ``"stall"``.
    min_airspeed_m_s : float
        Below this airspeed the run also stops with ``"stall"`` (0 disables).
    saturation_limit_s : float
        The run stops with ``"saturation"`` when the autopilot has reported saturation
        continuously for longer than this.
    """

    force_lag_steps = 1  # JSBSim: a force written before run() k acts from step k + 1

    def __init__(
        self,
        towplane,
        autopilot,
        *,
        wind: WindField | None = None,
        air: GustSampler | None = None,
        stall_alpha_rad: float = 0.29,
        min_airspeed_m_s: float = 0.0,
        saturation_limit_s: float = 10.0,
    ) -> None:
        self.towplane = towplane
        self.autopilot = autopilot
        self.dt_s = float(towplane.dt_s)
        self.wind = wind if (wind is not None and not wind.is_calm) else None
        self.air = air
        self.gust_m_s = None if air is None else air.tow_gust_m_s
        self.stall_alpha_rad = float(stall_alpha_rad)
        self.min_airspeed_m_s = float(min_airspeed_m_s)
        self.saturation_limit_s = float(saturation_limit_s)
        self.time_s = float(towplane.time_s)
        self._saturated_since: float | None = None
        self._p, self._v = towplane.hitch_state()
        # the autopilot's per-frame controls as four floats (no Controls object at 120 Hz)
        values = getattr(autopilot, "update_values", None)
        self._update = values if values is not None else lambda t: _control_values(autopilot.update(t))
        self._tell = getattr(autopilot, "set_tow_force", None)

    def advance(self) -> None:
        """Autopilot -> controls -> wind at the towplane -> one JSBSim frame."""
        tp = self.towplane
        tp.set_control_values(*self._update(self.time_s))
        if self.gust_m_s is not None:
            tp.set_wind(self.wind, float(self._p[2]), self.gust_m_s)
        elif self.wind is not None:
            tp.set_wind(self.wind, float(self._p[2]))
        tp.run()
        self.time_s += self.dt_s
        self._p, self._v = tp.hitch_state()

    def frames_stepped(self, time_s: float) -> None:
        """Frames were stepped by compiled code (:mod:`cosim.coupling.frame_kernel`) up to `time_s`."""
        self.time_s = float(time_s)
        self._p, self._v = self.towplane.hitch_state()

    def hitch_state(self) -> tuple[np.ndarray, np.ndarray, None]:
        """Hitch position and velocity (ENU); JSBSim gives no hitch acceleration here."""
        return self._p, self._v, None

    def set_tow_force(self, force_enu_N: np.ndarray) -> None:
        """Write the tow force (it acts one frame later)."""
        self.towplane.set_tow_force(force_enu_N)

    def observe_tow_force(self, force_enu_N: np.ndarray) -> None:
        """The cable's pull now (not the lag-compensated command written): the autopilot's feed-forward."""
        if self._tell is not None:
            self._tell(force_enu_N)

    def telemetry(self, out: np.ndarray) -> None:
        """CG state, Euler angles, true airspeed, bank and throttle from the towplane (SI, ENU)."""
        tp = self.towplane
        out[0:3], out[3:6] = tp.cg_state()
        roll, pitch, heading, airspeed, _, _ = tp.attitude_and_air_data()
        out[6] = math.degrees(roll)
        out[7] = math.degrees(pitch)
        out[8] = math.degrees(heading) % 360.0
        out[9] = airspeed
        out[10] = out[6]
        out[11] = tp.throttle_position

    def check(self) -> tuple[RunStatus, str] | None:
        """Stall (alpha or airspeed) and autopilot saturation beyond the time limit."""
        _, _, _, speed, alpha, _ = self.towplane.attitude_and_air_data()
        if alpha >= self.stall_alpha_rad:
            angle = math.degrees(alpha)
            return RunStatus.STALL, f"angle of attack {angle:.1f} deg at t = {self.time_s:.2f} s"
        if speed < self.min_airspeed_m_s:
            limit = self.min_airspeed_m_s
            message = f"airspeed {speed:.1f} m/s below {limit:.1f} at t = {self.time_s:.2f} s"
            return RunStatus.STALL, message
        if getattr(self.autopilot, "saturated", False):
            if self._saturated_since is None:
                self._saturated_since = self.time_s
            elif self.time_s - self._saturated_since > self.saturation_limit_s:
                return RunStatus.SATURATION, (
                    f"autopilot saturated for more than {self.saturation_limit_s:g} s "
                    f"(since t = {self._saturated_since:.1f} s)"
                )
        else:
            self._saturated_since = None
        return None
