"""Autopilot for the JSBSim towplane: tow-point guidance in three dimensions, with feed-forward.

The autopilot flies the **tow hitch** (the point a plan is made for, 3.8 m aft of and 0.3 m below
the CG), not the CG: every guidance error is the hitch's (``towplane.guidance_inputs()`` gives its
position and velocity, from the CG's with the lever arm and the body rates). docs/autopilot.md
describes the law, its design and what it does.

Structure (all loops run at every JSBSim frame, 120 Hz):

- **Reference.** In orbit mode (:meth:`Autopilot.command_orbit`) the nearest point of the circle,
  moving along it at the hitch's own tangential speed; in path mode (:meth:`Autopilot.command_path`)
  the planned point at time t with its planned velocity and acceleration (any time-parameterised
  path, periodic or not).
- **Feed-forward** (point mass with the tow force, :func:`cosim.flight.kinematics.point_mass_flight`).
  The reference acceleration of the CG (the hitch's, plus the rigid turn's omega^2 d for the CG's
  offset d), the air velocity (reference velocity minus the wind estimate) and the cable's force
  give the bank, the lift and the thrust minus drag the aircraft must make. They become a
  feed-forward roll and pitch (the coordinated attitude of that bank, the angle of attack for that
  lift at the reference airspeed's dynamic pressure and the reference's flight-path angle,
  :func:`cosim.flight.kinematics.coordinated_attitude`) and a throttle (the thrust for that pull
  and the drag polar's drag, from the design's thrust model). All of them are measured from the
  trim the autopilot starts from, so that a trimmed aircraft starts with its trimmed controls.
- **Lateral** (bank command). The lateral feedback acceleration -k_e (e + w_i integral e) - k_d e-dot
  on the cross-track error e (positive left of the track) is added to the reference acceleration
  before the point-mass bank is computed, clipped to +-``max_bank_rad``.
- **Along track** (path mode; airspeed command). The reference airspeed plus PI feedback on the
  along-track error, clipped to [min, max] airspeed. In orbit mode the commanded airspeed.
- **Vertical** (pitch command). The feed-forward pitch plus PID feedback on the hitch's altitude
  error (its rate against the reference climb rate), the altitude error clipped to
  +-``max_altitude_error_m`` and the offset to +-``max_pitch_offset_rad``.
- **Inner loops.** Aileron: P on the bank error with a slow integral. Elevator: PI on the pitch
  error. Rudder: PI on side-slip, a yaw damper on the yaw rate's deviation from that of the
  reference's turn, psi-dot cos(theta) cos(phi) (not g sin(phi) cos(theta) / V, which the tow force
  and a changing airspeed make wrong), and the aileron's adverse yaw and the yaw due to roll rate
  cancelled in proportion (an aileron-rudder interconnect). Throttle: PI on airspeed around the
  feed-forward throttle. The trim deflections are scaled with the dynamic pressure at the
  reference airspeed (they trim moments that do not scale with it: the tow force's, the
  propeller's); the tow force's side pull and the feed-forward attitude's rates add their own
  deflections. The feedback gains are not scheduled (over 33-49 m/s they keep their margins
  without: ``python -m cosim.flight.autopilot_design --schedule``).

Integrators stop integrating while their output (or, for the cross-track integrator, the bank
command) is saturated in the direction the error pushes (conditional integration), and they are
clamped.

The gains and the feed-forward's aircraft model come from :mod:`cosim.flight.autopilot_design`
(python-control loop shaping on the JSBSim linearization at the operating point, the model from
trims there: :mod:`cosim.flight.design_point`).

:meth:`Autopilot.update` reads the aircraft through ``towplane.guidance_inputs()`` (SI, ENU) and
the reference; the law itself (:meth:`Autopilot.control_law`) is plain scalar float arithmetic,
``math`` and the compiled frame rotation of :mod:`cosim.flight.frames`, so that it can be compiled.
"""

from __future__ import annotations

import bisect
import math

import numpy as np

from cosim.flight.autopilot_design import Gains, main
from cosim.flight.controls import Controls, clip
from cosim.flight.design_cache import design_gains as cached_design_gains
from cosim.flight.frames import air_velocity_enu, local_to_body
from cosim.flight.kinematics import (
    coordinated_attitude,
    euler_pitch_rate,
    euler_roll_rate,
    point_mass_flight,
    turn_yaw_rate,
)
from cosim.flight.towplane import Towplane

#: Time constant [s] with which the altitude integrator bleeds while the error is outside the band.
ALTITUDE_INTEGRAL_BLEED_S = 10.0
#: Low-pass time constant [s] of the feed-forward roll and pitch rates (differences of the
#: feed-forward attitude between frames).
RATE_FILTER_S = 0.5


# ---------------------------------------------------------------------------------------------
# The run-time autopilot
# ---------------------------------------------------------------------------------------------
class Autopilot:
    """Tow-point autopilot of the JSBSim towplane: orbit and path modes (see the module docstring).

    Parameters
    ----------
    towplane : cosim.flight.towplane.Towplane
        Trimmed by the caller, with the tow force of the trim applied; the trim's controls,
        attitude, airspeed and tow force are the feed-forward's reference point.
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
        Limit of the pitch feedback around the feed-forward pitch.
    max_altitude_error_m : float
        The altitude error in the proportional term is clipped to this (a gentle climb or descent
        towards a distant altitude instead of a pitch jump); the altitude integrator runs only
        inside it.
    integrator_zone_cross_m, integrator_zone_along_m : float
        The cross-track (along-track) integrator runs only while that error is smaller than
        this (large steps are recovered by the proportional terms without winding it up).
    wind_time_constant_s : float
        Low-pass filter of the wind estimate (ground velocity minus air velocity).

    Attributes
    ----------
    saturated : bool
        True while the bank or airspeed command is clipped or the elevator is at a stop.
    throttle_limited : bool
        True while the throttle is at a stop (idle or full). Not counted as saturation: with the
        thrust feed-forward a steep climb (descent) of a tilted orbit flies at full throttle (idle)
        for a while, and the airspeed loop's clipping and the stall checks see what follows.
    bank_command_rad, airspeed_command_m_s, altitude_command_m, pitch_command_rad : float
        The last commands of the outer loops.
    bank_feedforward_rad, pitch_feedforward_rad, throttle_feedforward : float
        The last feed-forward values.
    cross_track_m, along_track_m, altitude_error_m : float
        The last guidance errors of the hitch (cross-track: positive left of the path;
        along-track: positive when the hitch is behind the reference; altitude: hitch minus
        command).
    wind_estimate_enu_m_s : tuple
        Filtered wind estimate.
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
        integrator_zone_along_m: float = 5.0,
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
        self.max_pitch_offset_rad = float(max_pitch_offset_rad)
        #: JSBSim's local gravity (9.799 m/s^2 at 2500 m, 45 deg N), for the point-mass feed-forward.
        self._g = float(towplane.gravity_m_s2())
        self._mass = float(towplane.mass_kg)
        self.max_altitude_error_m = float(max_altitude_error_m)
        self.integrator_zone_cross_m = float(integrator_zone_cross_m)
        self.integrator_zone_along_m = float(integrator_zone_along_m)
        self.wind_time_constant_s = float(wind_time_constant_s)
        self._mode: str | None = None
        self._last_t: float | None = None
        self._i_roll = self._i_beta = self._i_speed = self._i_alt = self._i_cross = self._i_along = 0.0
        self._i_pitch = 0.0
        self._bank_ff_last: float | None = None
        self._pitch_ff_last = 0.0
        self._bank_rate_ff = self._pitch_rate_ff = 0.0
        self._tow = tuple(float(f) for f in towplane.tow_force_enu_N)
        self.saturated = self.throttle_limited = False
        self.cross_track_m = self.along_track_m = self.altitude_error_m = 0.0
        self.wind_estimate_enu_m_s = (0.0, 0.0, 0.0)
        self._wind_initialized = False
        self._calibrate(trim_pitch_rad)

    def _calibrate(self, trim_pitch_rad: float | None) -> None:
        """The feed-forward's reference point: the point-mass bank, lift and pull of the trimmed turn.

        A steady turn at the heading rate psi-dot has the acceleration omega z x v (omega =
        -psi-dot about ENU +z). The differences between the trim's roll and pitch and the
        coordinated attitude of the point mass in that turn (the full aircraft against the point
        mass: hundredths of a degree) are kept as biases, so that the feed-forward reproduces the
        trim exactly at the trim.
        """
        (_, _, hz, _, _, _, _, _, _, cvx, cvy, cvz, phi, theta, psi, p, q, r, V, alpha, beta) = (
            self.towplane.guidance_inputs()
        )
        turn = -(q * math.sin(phi) + r * math.cos(phi)) / math.cos(theta)
        ax, ay = -turn * cvy, turn * cvx
        east, north, up = air_velocity_enu(V, alpha, beta, phi, theta, psi)
        fx, fy, fz = self._tow
        bank, lift, along = point_mass_flight(ax, ay, 0.0, east, north, up, fx, fy, fz, self._mass, self._g)
        self._theta0 = float(theta if trim_pitch_rad is None else trim_pitch_rad)
        roll_pm, pitch_pm = coordinated_attitude(bank, alpha, math.asin(clip(up / V, -1.0, 1.0)))
        self._roll_bias, self._pitch_bias = phi - roll_pm, self._theta0 - pitch_pm
        self._lift0, self._alpha0 = lift, alpha
        self._airspeed0 = V
        self._side0 = self._side_pull(phi, theta, psi)
        self._rho = self.towplane.air_density_kg_m3()
        #: Lift per radian of angle of attack at the trim's dynamic pressure [N/rad].
        self._lift_per_rad = self.gains.lift_slope_m2_rad * 0.5 * self._rho * V * V
        #: The thrust at the trim [N]: thrust minus drag, plus the polar's drag.
        self._thrust0 = along + self._drag(V, lift)
        self.bank_command_rad = self.bank_feedforward_rad = float(phi)
        self.pitch_command_rad = self.pitch_feedforward_rad = self._theta0
        self.throttle_feedforward = self._thr0
        self.airspeed_command_m_s = float(V)
        self.altitude_command_m = float(hz)

    def _side_pull(self, roll: float, pitch: float, heading: float) -> float:
        """The tow force along the body's y axis [N] (its yawing and rolling moments need trim)."""
        m = local_to_body(roll, pitch, heading)  # NED to body; the tow force is ENU
        fx, fy, fz = self._tow
        return m[1, 0] * fy + m[1, 1] * fx - m[1, 2] * fz

    def _drag(self, airspeed: float, lift: float) -> float:
        """The design's drag polar: q S C_D0 + k L^2 / (q S) [N]."""
        qbar = 0.5 * self._rho * airspeed * airspeed
        return qbar * self.gains.drag_area_m2 + self.gains.induced_drag_per_m2 * lift * lift / qbar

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
        """Fly the tow point on a circle at constant airspeed: `direction` +1 counter-clockwise from above.

        Parameters
        ----------
        radius_m, altitude_m : float
            The tow point's circle (radius about `center_enu_m`, altitude) [m].
        airspeed_m_s : float
            The aircraft's true airspeed (at the CG; in a steady turn the CG and the hitch turn
            at the same rate on slightly different radii).
        center_enu_m : (float, float)
        direction : {+1, -1}
        tilt_amplitude_m, tilt_phase_rad : float
            With a tilt the altitude varies with the orbit phase theta (the angle of the hitch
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
        """Fly the tow point along a time-parameterised path (samples at increasing times).

        Parameters
        ----------
        time_s : array_like (k,)
        position_enu_m, velocity_enu_m_s, acceleration_enu_m_s2 : array_like (k, 3)
            The tow point's planned motion (ENU).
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

    def set_tow_force(self, force_enu_N) -> None:
        """The tow force acting on the aircraft now (ENU) [N], for the feed-forward (the host sets it)."""
        self._tow = (float(force_enu_N[0]), float(force_enu_N[1]), float(force_enu_N[2]))

    # ----- reference --------------------------------------------------------------------------
    def path_reference(self, t: float):
        """The planned position, velocity and acceleration at time `t` (three lists of 3 floats)."""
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

    def _orbit_reference(self, px: float, py: float, vx: float, vy: float):
        """Reference on the circle at the hitch's azimuth, moving at the hitch's tangential speed."""
        dx, dy = px - self._cx, py - self._cy
        rad = math.hypot(dx, dy) or 1e-9
        ux, uy = dx / rad, dy / rad
        tx, ty = -self._dir * uy, self._dir * ux  # unit tangent in the flight direction
        v_t = vx * tx + vy * ty
        rate = self._dir * v_t / rad  # d(azimuth)/dt
        z, zdot, zddot = self._orbit_alt, 0.0, 0.0
        if self._tilt_m:
            phase = math.atan2(uy, ux) - self._tilt_phase
            z += self._tilt_m * math.cos(phase)
            zdot = -self._tilt_m * math.sin(phase) * rate
            zddot = -self._tilt_m * math.cos(phase) * rate * rate
        a_in = v_t * v_t / self._radius
        return (
            (self._cx + self._radius * ux, self._cy + self._radius * uy, z),
            (v_t * tx, v_t * ty, zdot),
            (-a_in * ux, -a_in * uy, zddot),
        )

    # ----- the control law ----------------------------------------------------------------------
    def update(self, time_s: float) -> Controls:
        """One step: read ``towplane.guidance_inputs()`` and the reference, return the controls."""
        if self._mode is None:
            raise RuntimeError("no command: call command_orbit() or command_path() first")
        t = float(time_s)
        dt = 0.0 if self._last_t is None else max(0.0, t - self._last_t)
        self._last_t = t
        inputs = self.towplane.guidance_inputs()
        hx, hy, _, hvx, hvy, _, _, _, _, cvx, cvy, cvz, phi, theta, psi, _, _, _, V, alpha, beta = inputs
        wind = self._wind_update(alpha, beta, V, phi, theta, psi, cvx, cvy, cvz, dt)
        if self._mode == "orbit":
            ref = self._orbit_reference(hx, hy, hvx, hvy)
            path_mode, speed = False, self._orbit_speed
        else:
            ref = self.path_reference(t)
            path_mode, speed = True, 0.0
        return self.control_law(dt, inputs, ref, wind, path_mode, speed)

    def control_law(
        self, dt: float, inputs, reference, wind, path_mode: bool, orbit_speed_m_s: float
    ) -> Controls:
        """The per-frame law: errors at the hitch, feed-forward, outer and inner loops, integrators.

        Parameters
        ----------
        dt : float
            Time since the last call [s] (0 at the first).
        inputs : tuple of float
            ``towplane.guidance_inputs()``.
        reference : three sequences of 3 floats
            The tow point's reference position, velocity and acceleration (ENU).
        wind : three floats
            The wind estimate (ENU) [m/s].
        path_mode : bool
            Close the along-track loop and take the reference airspeed from the reference velocity.
        orbit_speed_m_s : float
            Orbit mode: the commanded airspeed.

        Returns
        -------
        Controls
        """
        g = self.gains
        (hx, hy, hz, hvx, hvy, hvz, dx, dy, _, _, _, _, phi, theta, psi, p, q, r, V, _, beta) = inputs
        (rx, ry, rz), (wx, wy, wz), (ax, ay, az) = reference
        wex, wey, wez = wind
        fx, fy, fz = self._tow
        saturated = False

        # --- errors at the hitch, in the reference's horizontal track axes
        vh = math.hypot(wx, wy) or 1e-9
        tx, ty = wx / vh, wy / vh
        nx, ny = -ty, tx  # left normal
        ex, ey = hx - rx, hy - ry
        e_left = ex * nx + ey * ny
        e_along = -(ex * tx + ey * ty) if path_mode else 0.0  # positive: behind the reference
        v_left = (hvx - wx) * nx + (hvy - wy) * ny
        e_h = hz - rz

        # --- feed-forward. The reference's acceleration normal to its track is taken at the hitch's
        # own speed along the track (the curvature of the plan times that speed squared: a hitch
        # running slow turns no tighter than the plan). The CG's reference motion is the hitch's,
        # shifted by the rigid turn's kinematics for the offset d = hitch - CG; the point mass
        # then gives the bank, lift and pull the aircraft must make.
        if path_mode:
            s_t = hvx * tx + hvy * ty
            a_n = ax * nx + ay * ny
            extra = a_n * (s_t * s_t / (vh * vh) - 1.0)
            ax, ay = ax + extra * nx, ay + extra * ny
        turn = (wx * ay - wy * ax) / (vh * vh)
        vax, vay, vaz = wx + turn * dy - wex, wy - turn * dx - wey, wz - wez
        acx, acy = ax + turn * turn * dx, ay + turn * turn * dy
        m, grav = self._mass, self._g
        mu_ff, lift_ff, along_ff = point_mass_flight(acx, acy, az, vax, vay, vaz, fx, fy, fz, m, grav)
        speed_ref = math.sqrt(vax * vax + vay * vay + vaz * vaz) if path_mode else orbit_speed_m_s
        gamma_ref = math.asin(clip(vaz / speed_ref, -0.5, 0.5))
        # the angle of attack for that lift at the reference's dynamic pressure (not the one flown:
        # with the throttle at a stop, an aircraft falling slow would pitch up to hold its lift and
        # fall slower still; the altitude loop trades height for speed instead)
        q_ratio = (self._airspeed0 / speed_ref) ** 2
        alpha_ff = self._alpha0 + (lift_ff * q_ratio - self._lift0) / self._lift_per_rad
        bank_ff, theta_ff = coordinated_attitude(mu_ff, alpha_ff, gamma_ref)
        # the tow force's side pull at the hitch needs rudder, whose side force needs more bank
        side = self._side_pull(phi, theta, psi) - self._side0
        bank_side = self._roll_bias + g.bank_per_side_N * side * self._lift0 / lift_ff
        bank_ff += bank_side
        theta_ff += self._pitch_bias
        # the throttle for the thrust of that pull plus the polar's drag at the reference airspeed
        # (thrust linear in throttle and airspeed about the trim)
        thrust = along_ff + self._drag(speed_ref, lift_ff) - self._thrust0
        thrust -= g.thrust_per_airspeed_N_s_m * (speed_ref - self._airspeed0)
        thr_ff = self._thr0 + thrust / g.thrust_per_throttle_N

        # the feed-forward attitude's rates (differenced, low-pass filtered over RATE_FILTER_S)
        if self._bank_ff_last is not None and dt > 0.0:
            k = dt / (RATE_FILTER_S + dt)
            self._bank_rate_ff += k * ((bank_ff - self._bank_ff_last) / dt - self._bank_rate_ff)
            self._pitch_rate_ff += k * ((theta_ff - self._pitch_ff_last) / dt - self._pitch_rate_ff)
        self._bank_ff_last, self._pitch_ff_last = bank_ff, theta_ff

        # --- lateral: the feedback acceleration to the left, added to the reference's
        a_fb = -g.cross_m_s2_m * (e_left + g.cross_integral_rad_s * self._i_cross) - g.cross_rate_s * v_left
        mu = point_mass_flight(acx + a_fb * nx, acy + a_fb * ny, az, vax, vay, vaz, fx, fy, fz, m, grav)[0]
        bank_raw = coordinated_attitude(mu, alpha_ff, gamma_ref)[0] + bank_side
        bank_cmd = clip(bank_raw, -self.max_bank_rad, self.max_bank_rad)
        if bank_cmd != bank_raw:
            saturated = True
        elif abs(e_left) < self.integrator_zone_cross_m:
            self._i_cross += e_left * dt

        # --- along track -> airspeed command
        speed_cmd = speed_ref
        if path_mode:
            speed_cmd += g.along_s * (e_along + g.along_integral_rad_s * self._i_along)
        speed_cmd_c = clip(speed_cmd, self.min_airspeed_m_s, self.max_airspeed_m_s)
        if speed_cmd_c != speed_cmd:
            saturated = True
        elif path_mode and abs(e_along) < self.integrator_zone_along_m:
            self._i_along += e_along * dt

        # --- vertical -> pitch command
        e_h_lim = clip(e_h, -self.max_altitude_error_m, self.max_altitude_error_m)
        e_alt = e_h_lim + g.altitude_integral_rad_s * self._i_alt
        theta_off = -(g.altitude_rad_m * e_alt + g.climb_rad_s_m * (hvz - wz))
        theta_off_c = clip(theta_off, -self.max_pitch_offset_rad, self.max_pitch_offset_rad)
        theta_cmd = theta_ff + theta_off_c

        # --- inner loops. The control surfaces' effectiveness goes with the dynamic pressure: the
        # trim deflections (moments that do not: the tow force's, the propeller's) are scaled by it
        # from the trim's to the reference airspeed's, the feed-forward deflections for the side
        # pull and the attitude rates from the design airspeed's. The feedback gains are not
        # scheduled: over the transitions' 33-49 m/s every loop keeps its margins without
        # (docs/autopilot.md).
        trim_scale = (self._airspeed0 / speed_ref) ** 2
        effectiveness = (g.design_airspeed_m_s / speed_ref) ** 2
        phidot = euler_roll_rate(p, q, r, phi, theta)
        thetadot = euler_pitch_rate(q, r, phi)
        r_dev = r - turn_yaw_rate(turn, phi, theta)  # the yaw rate of the reference's turn
        e_phi = phi - bank_cmd
        e_roll = e_phi + g.roll_integral_rad_s * self._i_roll
        ail_ff = trim_scale * self._ail0 + effectiveness * (
            g.aileron_per_side_N * side + g.aileron_per_roll_rate_s * self._bank_rate_ff
        )
        ail_raw = ail_ff - (g.roll_rad * e_roll + g.roll_rate_s * phidot)
        ail = clip(ail_raw, -1.0, 1.0)
        e_theta = theta_cmd - theta
        e_pitch = e_theta + g.pitch_integral_rad_s * self._i_pitch
        ele_ff = trim_scale * self._ele0 + effectiveness * g.elevator_per_pitch_rate_s * self._pitch_rate_ff
        ele_raw = ele_ff - (g.pitch * e_pitch - g.pitch_rate_s * thetadot)
        ele = clip(ele_raw, -1.0, 1.0)
        e_beta = beta + g.sideslip_integral_rad_s * self._i_beta
        rud_ff = trim_scale * self._rud0 + effectiveness * g.rudder_per_side_N * side
        # the rudder against the aileron's adverse yaw and the yaw due to roll rate (their ratios to the
        # rudder's yaw in the linear model), on top of the yaw damper and side-slip PI
        decouple = g.rudder_per_aileron * (ail - ail_ff) + g.rudder_per_roll_rate_s * phidot
        rud_raw = rud_ff - (g.sideslip * e_beta - g.yaw_rate_s * r_dev) + decouple
        rud = clip(rud_raw, -1.0, 1.0)
        e_v = V - speed_cmd_c
        thr_raw = thr_ff - g.speed_per_m_s * (e_v + g.speed_integral_rad_s * self._i_speed)
        thr = clip(thr_raw, 0.0, 1.0)
        saturated |= ele != ele_raw
        self.throttle_limited = thr != thr_raw

        # --- integrators, conditional (no integration while the output is at a stop and the error
        # would push it further)
        if ail == ail_raw or (ail_raw > ail) == (e_phi > 0.0):
            self._i_roll += e_phi * dt
        if rud == rud_raw or (rud_raw > rud) == (beta > 0.0):
            self._i_beta += beta * dt
        if thr == thr_raw or (thr_raw > thr) == (e_v > 0.0):
            self._i_speed += e_v * dt
        if ele == ele_raw or (ele_raw > ele) == (e_theta > 0.0):
            self._i_pitch += e_theta * dt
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
        self.bank_feedforward_rad = bank_ff
        self.pitch_command_rad = theta_cmd
        self.pitch_feedforward_rad = theta_ff
        self.throttle_feedforward = thr_ff
        self.airspeed_command_m_s = speed_cmd_c
        self.altitude_command_m = rz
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
        """The wind estimate: the CG's ground velocity minus its air velocity (ENU), low-pass filtered."""
        east, north, up = air_velocity_enu(V, a, b, roll, pitch, heading)
        raw = (vx - east, vy - north, vz - up)
        if not self._wind_initialized:
            w = raw
            self._wind_initialized = True
        else:
            k = dt / (self.wind_time_constant_s + dt)
            w0 = self.wind_estimate_enu_m_s
            w = (w0[0] + k * (raw[0] - w0[0]), w0[1] + k * (raw[1] - w0[1]), w0[2] + k * (raw[2] - w0[2]))
        self.wind_estimate_enu_m_s = w
        return w


if __name__ == "__main__":
    main()
