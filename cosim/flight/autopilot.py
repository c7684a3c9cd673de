"""Autopilot for the JSBSim towplane: orbit and path guidance, bank, pitch, yaw and speed loops.

Structure (all loops run at every JSBSim frame, 120 Hz):

- **Guidance** (outer, lateral). A reference point on the path: the nearest point of the circle
  in orbit mode (:meth:`Autopilot.command_orbit`), the planned point at time t in path mode
  (:meth:`Autopilot.command_path`). The lateral acceleration command to the left of the track is
  the path's own (feed-forward: v_t^2/R on the circle, the planned acceleration normal to the
  planned velocity on a path) plus PID feedback on the cross-track error and PD on its rate. It
  becomes a bank command of a coordinated turn, phi = -atan(a_left / g) (JSBSim: positive bank =
  right wing down, so a left turn is a negative bank), clipped to +-``max_bank_rad``.
- **Along track** (path mode). Airspeed command = the planned speed relative to the estimated
  wind plus P feedback on the along-track error, clipped to [min, max] airspeed.
- **Altitude** (outer, longitudinal). Pitch command = trim pitch + PID on the altitude error
  (with the planned climb rate as feed-forward of the rate term).
- **Inner loops.** Aileron: PD on the bank error (bank rate = Euler rate phi-dot) with a slow
  integral. Elevator: PD on the pitch error (Euler rate theta-dot, zero in a steady level turn).
  Rudder: PI on side-slip plus a yaw damper on the yaw rate's deviation from the coordinated
  turn's, g sin(phi) cos(theta) / V. Throttle: PI on airspeed around the trim throttle (the
  feed-forward); the integrator takes up the engine's non-linear throttle map.

Integrators stop integrating while their output (or, for the cross-track integrator, the bank
command) is saturated in the direction the error pushes (conditional integration), and they are
clamped.

Gains come from :mod:`cosim.flight.autopilot_design` (python-control loop shaping on the JSBSim
linearization; ``python -m cosim.flight.autopilot_design`` prints the design and its margins).

:meth:`Autopilot.update` uses plain floats and ``math`` only; it reads the aircraft through
``towplane.state()`` (SI, ENU), so no unit conversions live here.
"""

from __future__ import annotations

import bisect
import math

import numpy as np

from cosim.flight.autopilot_design import Gains, main
from cosim.flight.design_cache import design_gains as cached_design_gains
from cosim.flight.controls import Controls, clip
from cosim.flight.frames import air_velocity_enu
from cosim.flight.kinematics import (
    bank_for_left_acceleration,
    coordinated_yaw_rate,
    euler_pitch_rate,
    euler_roll_rate,
)
from cosim.flight.towplane import Towplane

#: Time constant [s] with which the altitude integrator bleeds while the error is outside the band.
ALTITUDE_INTEGRAL_BLEED_S = 10.0


# ---------------------------------------------------------------------------------------------
# The run-time autopilot
# ---------------------------------------------------------------------------------------------
class Autopilot:
    """Orbit and path autopilot of the JSBSim towplane (see the module docstring).

    Parameters
    ----------
    towplane : cosim.flight.towplane.Towplane
        Trimmed by the caller; the trim's controls and pitch are the feed-forward values.
    max_bank_rad : float
        Hard limit of the bank command [rad].
    min_airspeed_m_s, max_airspeed_m_s : float
        Limits of the airspeed command [m/s].
    gains : Gains, optional
        Default: :func:`cosim.flight.autopilot_design.design` at the baseline design point, through
        the disk cache of :func:`cosim.flight.design_cache.design_gains`.
    trim_controls : Controls, optional
        Feed-forward controls; default ``towplane.controls`` at construction.
    trim_pitch_rad : float, optional
        Feed-forward pitch; default the towplane's pitch at construction.
    max_pitch_offset_rad : float
        Limit of the pitch command around the trim pitch.
    max_altitude_error_m : float
        The altitude error in the proportional term is clipped to this (a gentle climb or descent
        towards a distant altitude instead of a pitch jump); the altitude integrator runs only
        inside it.
    integrator_zone_cross_m : float
        The cross-track integrator runs only while the error is smaller than this (large steps
        are recovered by the PD terms without winding it up).
    wind_time_constant_s : float
        Low-pass filter of the wind estimate (ground velocity minus air velocity), path mode.

    Attributes
    ----------
    saturated : bool
        True while the bank or airspeed command is clipped or the throttle or elevator is at a
        stop.
    bank_command_rad, airspeed_command_m_s, altitude_command_m : float
        The last commands of the outer loops.
    cross_track_m, along_track_m, altitude_error_m : float
        The last guidance errors (cross-track: positive left of the path; along-track: positive
        when the aircraft is behind the reference; altitude: aircraft minus command).
    wind_estimate_enu_m_s : tuple
        Filtered wind estimate (path mode).
    """

    def __init__(
        self,
        towplane: Towplane,
        max_bank_rad: float = math.radians(45.0),
        min_airspeed_m_s: float = 28.0,
        max_airspeed_m_s: float = 60.0,
        *,
        gains: Gains | None = None,
        trim_controls: Controls | None = None,
        trim_pitch_rad: float | None = None,
        max_pitch_offset_rad: float = math.radians(12.0),
        max_altitude_error_m: float = 4.0,
        integrator_zone_cross_m: float = 5.0,
        wind_time_constant_s: float = 2.0,
    ) -> None:
        if not 0.0 < max_bank_rad < 0.5 * math.pi:
            raise ValueError("max_bank_rad must be in (0, pi/2)")
        if not 0.0 < min_airspeed_m_s < max_airspeed_m_s:
            raise ValueError("need 0 < min_airspeed_m_s < max_airspeed_m_s")
        self.towplane = towplane
        self.max_bank_rad = float(max_bank_rad)
        self.min_airspeed_m_s = float(min_airspeed_m_s)
        self.max_airspeed_m_s = float(max_airspeed_m_s)
        self.gains = gains if gains is not None else cached_design_gains(towplane.model, dt_s=towplane.dt_s)
        c = trim_controls if trim_controls is not None else towplane.controls
        self._thr0, self._ele0 = float(c.throttle), float(c.elevator)
        self._ail0, self._rud0 = float(c.aileron), float(c.rudder)
        s = towplane.state()
        self._theta0 = float(s.pitch_rad if trim_pitch_rad is None else trim_pitch_rad)
        self.max_pitch_offset_rad = float(max_pitch_offset_rad)
        #: JSBSim's local gravity (9.799 m/s^2 at 2500 m, 45 deg N), for the coordinated-turn bank.
        self._g = float(towplane.gravity_m_s2())
        self.max_altitude_error_m = float(max_altitude_error_m)
        self.integrator_zone_cross_m = float(integrator_zone_cross_m)
        self.wind_time_constant_s = float(wind_time_constant_s)
        self._mode: str | None = None
        self._last_t: float | None = None
        self._i_roll = self._i_beta = self._i_speed = self._i_alt = self._i_cross = 0.0
        self.saturated = False
        self.bank_command_rad = float(s.roll_rad)
        self.airspeed_command_m_s = float(s.airspeed_m_s)
        self.altitude_command_m = float(s.altitude_m)
        self.cross_track_m = self.along_track_m = self.altitude_error_m = 0.0
        self.wind_estimate_enu_m_s = (0.0, 0.0, 0.0)
        self._last_wind_t: float | None = None

    # ----- commands -----------------------------------------------------------------------------
    def command_orbit(
        self,
        radius_m: float,
        airspeed_m_s: float,
        altitude_m: float,
        center_enu_m: tuple[float, float] = (0.0, 0.0),
        direction: int = 1,
        *,
        tilt_amplitude_m: float = 0.0,
        tilt_phase_rad: float = 0.0,
    ) -> None:
        """Fly a circle at constant airspeed: `direction` +1 counter-clockwise seen from above.

        With a tilt the altitude varies with the orbit phase theta (the angle of the aircraft
        about the centre from east): h = altitude_m + tilt_amplitude_m cos(theta - tilt_phase_rad),
        the tilted orbit plane of a wind-compensated orbit (paper Figure 5).
        """
        if direction not in (1, -1):
            raise ValueError("direction must be +1 (counter-clockwise) or -1 (clockwise)")
        if not radius_m > 0.0:
            raise ValueError("radius_m must be positive")
        self._mode = "orbit"
        self._radius = float(radius_m)
        self._orbit_speed = float(airspeed_m_s)
        self._orbit_alt = float(altitude_m)
        self._cx, self._cy = (float(v) for v in center_enu_m)
        self._dir = int(direction)
        self._tilt_m = float(tilt_amplitude_m)
        self._tilt_phase = float(tilt_phase_rad)

    def command_path(
        self,
        time_s,
        position_enu_m,
        velocity_enu_m_s,
        acceleration_enu_m_s2,
        *,
        period_s: float | None = None,
    ) -> None:
        """Follow a time-parameterised path (samples at increasing times).

        Parameters
        ----------
        time_s : array_like (k,)
        position_enu_m, velocity_enu_m_s, acceleration_enu_m_s2 : array_like (k, 3)
        period_s : float, optional
            If given, the path repeats with this period (time wraps modulo it from ``time_s[0]``);
            otherwise the reference holds the end points outside the sampled span.

        Notes
        -----
        Between samples the position is a cubic Hermite interpolant of position and velocity, the
        velocity and acceleration are linear.
        """
        t = np.asarray(time_s, dtype=float).reshape(-1)
        p = np.asarray(position_enu_m, dtype=float).reshape(-1, 3)
        v = np.asarray(velocity_enu_m_s, dtype=float).reshape(-1, 3)
        a = np.asarray(acceleration_enu_m_s2, dtype=float).reshape(-1, 3)
        if not (len(t) == len(p) == len(v) == len(a)) or len(t) < 2:
            raise ValueError("path arrays must have the same length >= 2")
        if np.any(np.diff(t) <= 0.0):
            raise ValueError("time_s must increase")
        self._mode = "path"
        self._pt = t.tolist()
        self._pp, self._pv, self._pa = p.tolist(), v.tolist(), a.tolist()
        self._period = None if period_s is None else float(period_s)
        self._k = 0

    # ----- reference --------------------------------------------------------------------------
    def _path_reference(self, t: float):
        ts = self._pt
        if self._period is not None:
            t = ts[0] + (t - ts[0]) % self._period
        if t <= ts[0]:
            return self._pp[0], self._pv[0], self._pa[0]
        if t >= ts[-1]:
            if self._period is None:
                return self._pp[-1], self._pv[-1], self._pa[-1]
            k = len(ts) - 1  # wrap interval: last sample to the first one a period later
            p0, v0, a0 = self._pp[k], self._pv[k], self._pa[k]
            p1, v1, a1 = self._pp[0], self._pv[0], self._pa[0]
            h = ts[0] + self._period - ts[k]
        else:
            k = self._k
            if not (ts[k] <= t < ts[k + 1]):
                k = bisect.bisect_right(ts, t) - 1
                self._k = k
            p0, v0, a0 = self._pp[k], self._pv[k], self._pa[k]
            p1, v1, a1 = self._pp[k + 1], self._pv[k + 1], self._pa[k + 1]
            h = ts[k + 1] - ts[k]
        s = (t - ts[k]) / h
        s2, s3 = s * s, s * s * s
        h00, h10, h01, h11 = 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, -2 * s3 + 3 * s2, s3 - s2
        p = [h00 * p0[i] + h * h10 * v0[i] + h01 * p1[i] + h * h11 * v1[i] for i in range(3)]
        v = [v0[i] + s * (v1[i] - v0[i]) for i in range(3)]
        a = [a0[i] + s * (a1[i] - a0[i]) for i in range(3)]
        return p, v, a

    # ----- the control law ----------------------------------------------------------------------
    def update(self, time_s: float) -> Controls:
        """One step of the autopilot: read ``towplane.guidance_inputs()``, return the controls."""
        if self._mode is None:
            raise RuntimeError("no command: call command_orbit() or command_path() first")
        g = self.gains
        dt = 0.0 if self._last_t is None else max(0.0, float(time_s) - self._last_t)
        self._last_t = float(time_s)
        px, py, pz, vx, vy, vz, phi, theta, psi, p, q, r, V, alpha, beta = self.towplane.guidance_inputs()
        saturated = False

        # --- guidance: reference, errors, lateral acceleration and airspeed commands
        if self._mode == "orbit":
            dx, dy = px - self._cx, py - self._cy
            rad = math.hypot(dx, dy) or 1e-9
            ux, uy = dx / rad, dy / rad
            tx, ty = -self._dir * uy, self._dir * ux  # unit tangent in the flight direction
            nx, ny = -ty, tx  # left normal
            e_left = (rad - self._radius) * (ux * nx + uy * ny)
            v_left = vx * nx + vy * ny
            v_t = vx * tx + vy * ty
            a_ff = self._dir * v_t * v_t / self._radius
            speed_cmd = self._orbit_speed
            h_cmd, hdot_cmd = self._orbit_alt, 0.0
            if self._tilt_m:
                phase = math.atan2(uy, ux) - self._tilt_phase
                rate = self._dir * v_t / rad
                h_cmd += self._tilt_m * math.cos(phase)
                hdot_cmd = -self._tilt_m * math.sin(phase) * rate
            e_along = 0.0
        else:
            (rx, ry, rz), (wx, wy, wz), (ax, ay, az) = self._path_reference(float(time_s))
            vh = math.hypot(wx, wy) or 1e-9
            tx, ty = wx / vh, wy / vh
            nx, ny = -ty, tx
            ex, ey = px - rx, py - ry
            e_left = ex * nx + ey * ny
            e_along = -(ex * tx + ey * ty)  # positive: behind the reference
            v_left = (vx - wx) * nx + (vy - wy) * ny
            a_ff = ax * nx + ay * ny
            # Wind estimate: ground velocity minus the air velocity (body -> NED -> ENU), filtered.
            w_e = self._wind_update(alpha, beta, V, phi, theta, psi, vx, vy, vz, dt)
            speed_cmd = math.sqrt((wx - w_e[0]) ** 2 + (wy - w_e[1]) ** 2 + (wz - w_e[2]) ** 2)
            speed_cmd += g.along_s * e_along
            h_cmd, hdot_cmd = rz, wz

        e_cross = e_left + g.cross_integral_rad_s * self._i_cross
        a_left = a_ff - g.cross_m_s2_m * e_cross - g.cross_rate_s * v_left
        bank_raw = bank_for_left_acceleration(a_left, self._g)
        bank_cmd = clip(bank_raw, -self.max_bank_rad, self.max_bank_rad)
        if bank_cmd != bank_raw:
            saturated = True
        elif abs(e_left) < self.integrator_zone_cross_m:
            self._i_cross += e_left * dt
        speed_cmd_c = clip(speed_cmd, self.min_airspeed_m_s, self.max_airspeed_m_s)
        saturated |= speed_cmd_c != speed_cmd

        # --- altitude -> pitch command
        e_h = pz - h_cmd
        e_h_lim = clip(e_h, -self.max_altitude_error_m, self.max_altitude_error_m)
        e_alt = e_h_lim + g.altitude_integral_rad_s * self._i_alt
        # flight-path-angle feedforward for a commanded climb (pitch = alpha + gamma in a turn-free
        # first approximation), plus the designed altitude feedback
        gamma_ff = math.asin(clip(hdot_cmd / max(V, 1.0), -0.5, 0.5))
        theta_off = gamma_ff - (g.altitude_rad_m * e_alt + g.climb_rad_s_m * (vz - hdot_cmd))
        theta_off_c = clip(theta_off, -self.max_pitch_offset_rad, self.max_pitch_offset_rad)
        theta_cmd = self._theta0 + theta_off_c

        # --- inner loops
        phidot = euler_roll_rate(p, q, r, phi, theta)
        thetadot = euler_pitch_rate(q, r, phi)
        r_dev = r - coordinated_yaw_rate(phi, theta, V)
        e_phi = phi - bank_cmd
        e_roll = e_phi + g.roll_integral_rad_s * self._i_roll
        ail_raw = self._ail0 - (g.roll_rad * e_roll + g.roll_rate_s * phidot)
        ail = clip(ail_raw, -1.0, 1.0)
        e_theta = theta_cmd - theta
        ele_raw = self._ele0 - (g.pitch * e_theta - g.pitch_rate_s * thetadot)
        ele = clip(ele_raw, -1.0, 1.0)
        e_beta = beta + g.sideslip_integral_rad_s * self._i_beta
        rud_raw = self._rud0 - (g.sideslip * e_beta - g.yaw_rate_s * r_dev)
        rud = clip(rud_raw, -1.0, 1.0)
        e_v = V - speed_cmd_c
        thr_raw = self._thr0 - g.speed_per_m_s * (e_v + g.speed_integral_rad_s * self._i_speed)
        thr = clip(thr_raw, 0.0, 1.0)
        saturated |= (ele != ele_raw) or (thr != thr_raw)

        # --- integrators, conditional (no integration while the output is at a stop and the error
        # would push it further); the altitude integrator also stops while the pitch command or the
        # elevator is limited.
        if ail == ail_raw or (ail_raw > ail) == (e_phi > 0.0):
            self._i_roll += e_phi * dt
        if rud == rud_raw or (rud_raw > rud) == (beta > 0.0):
            self._i_beta += beta * dt
        if thr == thr_raw or (thr_raw > thr) == (e_v > 0.0):
            self._i_speed += e_v * dt
        # The altitude integrator works inside the +-max_altitude_error_m band. Outside it, it bleeds
        # towards zero (time constant ALTITUDE_INTEGRAL_BLEED_S): merely freezing it could leave a
        # stale integral that cancels the saturated proportional term, and the aircraft would then
        # hold a steady sink (seen after a fast transition: 110 m lost in 250 s).
        if theta_off_c == theta_off and ele == ele_raw and abs(e_h) < self.max_altitude_error_m:
            self._i_alt += e_h * dt
        elif abs(e_h) >= self.max_altitude_error_m:
            self._i_alt *= 1.0 - min(1.0, dt / ALTITUDE_INTEGRAL_BLEED_S)

        self.saturated = bool(saturated)
        self.bank_command_rad = bank_cmd
        self.airspeed_command_m_s = speed_cmd_c
        self.altitude_command_m = h_cmd
        self.cross_track_m = e_left
        self.along_track_m = e_along
        self.altitude_error_m = e_h
        return Controls(throttle=thr, elevator=ele, aileron=ail, rudder=rud)

    def _wind_update(
        self,
        a: float,
        b: float,
        V: float,
        roll: float,
        pitch: float,
        heading: float,
        vx: float,
        vy: float,
        vz: float,
        dt: float,
    ) -> tuple[float, float, float]:
        """The wind estimate: ground velocity minus air velocity (ENU), low-pass filtered."""
        east, north, up = air_velocity_enu(V, a, b, roll, pitch, heading)
        raw = (vx - east, vy - north, vz - up)
        if self._last_wind_t is None:
            w = raw
        else:
            k = dt / (self.wind_time_constant_s + dt)
            w0 = self.wind_estimate_enu_m_s
            w = tuple(w0[i] + k * (raw[i] - w0[i]) for i in range(3))
        self._last_wind_t = 1.0
        self.wind_estimate_enu_m_s = w
        return w


if __name__ == "__main__":
    main()
