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
  In path mode the plan's reference ``LEAD_STEP_S`` before and after gives the feed-forward's
  rates (central differences): the attitude's, and the thrust's, by which the throttle leads
  the thrust's two lags behind it (engine and propeller speed, about 2 s in all:
  T + (t1 + t2) T' + t1 t2 T'', :func:`cosim.flight.design_point.thrust_response`).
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

The gains and the feed-forward's aircraft model (:class:`cosim.flight.gains.AutopilotTuning`) come
from :mod:`cosim.flight.autopilot_design` (python-control loop shaping on the JSBSim linearization
at the operating point, the model from trims there: :mod:`cosim.flight.design_point`), through the
design cache; this module does not import the design.

:meth:`Autopilot.update` reads the aircraft through ``towplane.guidance_inputs_into()`` (SI, ENU)
and the reference; the law itself, with the wind estimate and the orbit reference, is
:mod:`cosim.flight.autopilot_law`: one source, compiled by numba for flying (``law="compiled"``,
the default) and run as plain Python for reading and testing (``law="reference"``).
"""

from __future__ import annotations

import bisect
import math

import numpy as np

from cosim.flight import autopilot_law as _L
from cosim.flight.controls import Controls, clip
from cosim.flight.design_cache import design_gains as cached_design_gains
from cosim.flight.frames import air_velocity_enu
from cosim.flight.gains import AutopilotTuning
from cosim.flight.kinematics import coordinated_attitude, point_mass_flight
from cosim.flight.towplane import Towplane


# ---------------------------------------------------------------------------------------------
# The run-time autopilot
# ---------------------------------------------------------------------------------------------
def engine_map_knots(pairs: tuple[tuple[float, float], ...], most: int) -> list[tuple[float, float]]:
    """At most `most` of the engine map's (throttle, thrust) pairs, its ends kept (evenly thinned)."""
    pairs = list(pairs)
    if len(pairs) <= most:
        return pairs
    keep = sorted({int(round(i)) for i in np.linspace(0, len(pairs) - 1, most)})
    return [pairs[i] for i in keep]


class Autopilot:
    """Tow-point autopilot of the JSBSim towplane: orbit and path modes (see the module docstring).

    Parameters
    ----------
    towplane : cosim.flight.towplane.Towplane
        Trimmed by the caller, with the tow force of the trim applied; the trim's controls,
        attitude, airspeed and tow force are the feed-forward's reference point.
    max_bank_rad : float
        The bank limit [rad]; the bank command is clipped ``bank_protection_rad`` inside it.
    min_airspeed_m_s, max_airspeed_m_s : float
        Limits of the airspeed command [m/s].
    max_climb_rate_m_s : float
        Limit of the vertical rate the altitude loop asks for (climb and descent) [m/s]: the
        reference's climb rate plus the altitude error's correction is clipped to it.
    bank_protection_rad : float
        How far inside ``max_bank_rad`` the bank command is clipped [rad]. 0: the command goes up
        to the limit.
    bank_lead_s : float
        The bank protection's look-ahead [s]: the bank predicted this far ahead at the present
        roll rate is held 0.2 deg inside ``max_bank_rad`` (not inside the clip), by taking its
        excess (twice it, and its integral over 0.1 s) off the command
        (:func:`cosim.flight.autopilot_law.control_law`).
        Without it the roll runs past a limit ahead of a command inside it (on the optimised wind
        orbits up to 1.1 deg past, from the roll loop's own 2 deg error in a steep turn). 0: no
        protection beyond the clip.
    gains : AutopilotTuning, optional
        The loop gains and the feed-forward's aircraft model. Default: the design at the baseline
        design point (:func:`cosim.flight.autopilot_design.design`), through the disk cache of
        :func:`cosim.flight.design_cache.design_gains`.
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
    law : {"compiled", "reference"}
        The law of :mod:`cosim.flight.autopilot_law` compiled by numba, or the same source run as
        plain Python.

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
        max_climb_rate_m_s: float = math.inf,
        bank_protection_rad: float = 0.0,
        bank_lead_s: float = 0.5,
        gains: AutopilotTuning | None = None,
        trim_controls: Controls | None = None,
        trim_pitch_rad: float | None = None,
        max_pitch_offset_rad: float = math.radians(12.0),
        max_altitude_error_m: float = 4.0,
        integrator_zone_cross_m: float = 5.0,
        integrator_zone_along_m: float = 5.0,
        wind_time_constant_s: float = 2.0,
        law: str = "compiled",
    ) -> None:
        if not 0.0 < max_bank_rad < 0.5 * math.pi:
            raise ValueError("max_bank_rad must be in (0, pi/2)")
        if not 0.0 < min_airspeed_m_s < max_airspeed_m_s:
            raise ValueError("need 0 < min_airspeed_m_s < max_airspeed_m_s")
        if not max_climb_rate_m_s > 0.0:
            raise ValueError("max_climb_rate_m_s must be positive")
        if not 0.0 <= bank_protection_rad < max_bank_rad:
            raise ValueError("bank_protection_rad must be in [0, max_bank_rad)")
        if not 0.0 <= bank_lead_s <= 5.0:
            raise ValueError("bank_lead_s must be in [0, 5] s")
        if law not in ("compiled", "reference"):
            raise ValueError(f"law must be 'compiled' or 'reference', not {law!r}")
        self.towplane = towplane
        self._law = _L.COMPILED if law == "compiled" else _L.REFERENCE
        self.max_bank_rad = float(max_bank_rad)
        self.min_airspeed_m_s = float(min_airspeed_m_s)
        self.max_airspeed_m_s = float(max_airspeed_m_s)
        self.max_climb_rate_m_s = float(max_climb_rate_m_s)
        self.bank_protection_rad = float(bank_protection_rad)
        self.bank_lead_s = float(bank_lead_s)
        self.gains = gains if gains is not None else cached_design_gains(towplane.model, dt_s=towplane.dt_s)
        # Everything the law works on is one buffer (autopilot_law.buffer_views); these are views of it.
        self._buffer = np.zeros(_L.BUFFER_SIZE)
        (self._g_buf, self._par, self._state, self._inputs, self._reference, self._wind, self._tow,
         self._out) = _L.COMPILED.buffer_views(self._buffer)  # fmt: skip
        self._g_buf[:] = self.gains.law_values(_L.GAIN_NAMES)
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
        self._path_offset = None  # path mode: the path's move in flight (set_path_offset)
        self._mode_code = _L.MODE_ORBIT
        self._state[_L.S_LAST_TIME] = math.nan  # no call yet
        self._state[_L.S_BANK_FF_LAST] = math.nan  # no feed-forward attitude yet
        self._tow[:] = towplane.tow_force_enu_N
        self._calibrate(trim_pitch_rad)
        self._write_parameters()

    def _calibrate(self, trim_pitch_rad: float | None) -> None:
        """The feed-forward's reference point: the point-mass bank, lift and pull of the trimmed turn.

        A steady turn through the air at the heading rate psi-dot has the acceleration omega z x
        v_air (omega = -psi-dot about ENU +z; the wind is steady along it, and the trim of
        :func:`cosim.flight.trim.initialize_orbit` is that turn). The differences between the
        trim's roll and pitch and the coordinated attitude of the point mass in that turn (the full
        aircraft against the point mass: hundredths of a degree in calm air) are kept as biases, so
        that the feed-forward reproduces the trim exactly at the trim.
        """
        (_, _, hz, _, _, _, _, _, _, _, _, _, phi, theta, psi, p, q, r, V, alpha, beta) = (
            self.towplane.guidance_inputs()
        )
        turn = -(q * math.sin(phi) + r * math.cos(phi)) / math.cos(theta)
        east, north, up = air_velocity_enu(V, alpha, beta, phi, theta, psi)
        ax, ay = -turn * north, turn * east
        fx, fy, fz = self._tow.tolist()
        bank, lift, along = point_mass_flight(ax, ay, 0.0, east, north, up, fx, fy, fz, self._mass, self._g)
        self._theta0 = float(theta if trim_pitch_rad is None else trim_pitch_rad)
        roll_pm, pitch_pm = coordinated_attitude(bank, alpha, math.asin(clip(up / V, -1.0, 1.0)))
        self._roll_bias, self._pitch_bias = phi - roll_pm, self._theta0 - pitch_pm
        self._lift0, self._alpha0 = lift, alpha
        self._airspeed0 = V
        self._rho = self.towplane.air_density_kg_m3()
        self._par[_L.P_DENSITY] = self._rho
        self._side0 = float(self._law.side_pull(self._par, self._tow, phi, theta, psi))
        #: Lift per radian of angle of attack at the trim's dynamic pressure [N/rad].
        self._lift_per_rad = self.gains.aircraft.lift_slope_m2_rad * 0.5 * self._rho * V * V
        #: The thrust at the trim [N]: thrust minus drag, plus the polar's drag.
        self._thrust0 = along + float(self._law.polar_drag(self._g_buf, self._par, V, lift))
        out = self._out
        out[_L.O_BANK_COMMAND] = out[_L.O_BANK_FEEDFORWARD] = float(phi)
        out[_L.O_PITCH_COMMAND] = out[_L.O_PITCH_FEEDFORWARD] = self._theta0
        out[_L.O_THROTTLE_FEEDFORWARD] = self._thr0
        out[_L.O_AIRSPEED_COMMAND] = float(V)
        out[_L.O_ALTITUDE_COMMAND] = float(hz)

    def _write_parameters(self) -> None:
        """The limits and the feed-forward's reference point into the law's parameters."""
        par = self._par
        par[_L.P_MASS], par[_L.P_GRAVITY] = self._mass, self._g
        par[_L.P_MAX_BANK] = self.max_bank_rad - self.bank_protection_rad
        par[_L.P_MAX_CLIMB] = self.max_climb_rate_m_s
        par[_L.P_BANK_LEAD], par[_L.P_BANK_LIMIT] = self.bank_lead_s, self.max_bank_rad
        par[_L.P_MIN_AIRSPEED], par[_L.P_MAX_AIRSPEED] = self.min_airspeed_m_s, self.max_airspeed_m_s
        par[_L.P_MAX_PITCH_OFFSET] = self.max_pitch_offset_rad
        par[_L.P_MAX_ALTITUDE_ERROR] = self.max_altitude_error_m
        par[_L.P_ZONE_CROSS] = self.integrator_zone_cross_m
        par[_L.P_ZONE_ALONG] = self.integrator_zone_along_m
        par[_L.P_WIND_TIME_CONSTANT] = self.wind_time_constant_s
        par[_L.P_THROTTLE0], par[_L.P_ELEVATOR0] = self._thr0, self._ele0
        par[_L.P_AILERON0], par[_L.P_RUDDER0] = self._ail0, self._rud0
        par[_L.P_AIRSPEED0], par[_L.P_ALPHA0], par[_L.P_LIFT0] = self._airspeed0, self._alpha0, self._lift0
        par[_L.P_LIFT_PER_RAD], par[_L.P_THRUST0] = self._lift_per_rad, self._thrust0
        par[_L.P_ROLL_BIAS], par[_L.P_PITCH_BIAS] = self._roll_bias, self._pitch_bias
        par[_L.P_SIDE0], par[_L.P_DENSITY] = self._side0, self._rho
        knots = engine_map_knots(self.gains.aircraft.thrust_map, _L.N_MAP_MAX)
        par[_L.P_MAP_COUNT] = len(knots)
        par[_L.P_MAP : _L.P_MAP + 2 * len(knots)] = np.ravel(knots) if knots else []
        if len(knots) >= 2:
            par[_L.P_MAP_THRUST0] = self._law.engine_map(par, self._thr0, _L.GIVEN_THROTTLE)
        else:
            par[_L.P_MAP_THRUST0] = math.nan

    # ----- what the law reports (its outputs and state) -------------------------------------------
    @property
    def saturated(self) -> bool:
        """True while the bank or airspeed command is clipped or the elevator is at a stop."""
        return bool(self._out[_L.O_SATURATED])

    @property
    def throttle_limited(self) -> bool:
        """True while the throttle is at a stop (idle or full)."""
        return bool(self._out[_L.O_THROTTLE_LIMITED])

    @property
    def bank_command_rad(self) -> float:
        """The last bank command [rad]."""
        return float(self._out[_L.O_BANK_COMMAND])

    @property
    def bank_feedforward_rad(self) -> float:
        """The last feed-forward bank [rad]."""
        return float(self._out[_L.O_BANK_FEEDFORWARD])

    @property
    def pitch_command_rad(self) -> float:
        """The last pitch command [rad]."""
        return float(self._out[_L.O_PITCH_COMMAND])

    @property
    def pitch_feedforward_rad(self) -> float:
        """The last feed-forward pitch [rad]."""
        return float(self._out[_L.O_PITCH_FEEDFORWARD])

    @property
    def throttle_feedforward(self) -> float:
        """The last feed-forward throttle."""
        return float(self._out[_L.O_THROTTLE_FEEDFORWARD])

    @property
    def airspeed_command_m_s(self) -> float:
        """The last airspeed command [m/s]."""
        return float(self._out[_L.O_AIRSPEED_COMMAND])

    @property
    def altitude_command_m(self) -> float:
        """The last altitude command [m]."""
        return float(self._out[_L.O_ALTITUDE_COMMAND])

    @property
    def cross_track_m(self) -> float:
        """The hitch's last cross-track error [m], positive left of the path."""
        return float(self._out[_L.O_CROSS_TRACK])

    @property
    def along_track_m(self) -> float:
        """The hitch's last along-track error [m], positive behind the reference."""
        return float(self._out[_L.O_ALONG_TRACK])

    @property
    def altitude_error_m(self) -> float:
        """The hitch's last altitude error [m] (hitch minus command)."""
        return float(self._out[_L.O_ALTITUDE_ERROR])

    @property
    def wind_estimate_enu_m_s(self) -> tuple[float, float, float]:
        """The filtered wind estimate (ENU) [m/s]."""
        s = self._state
        return float(s[_L.S_WIND_EAST]), float(s[_L.S_WIND_NORTH]), float(s[_L.S_WIND_UP])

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
        self._mode, self._mode_code = "orbit", _L.MODE_ORBIT
        par = self._par
        par[_L.P_ORBIT_RADIUS] = radius_m
        par[_L.P_ORBIT_AIRSPEED] = airspeed_m_s
        par[_L.P_ORBIT_ALTITUDE] = altitude_m
        par[_L.P_ORBIT_CX], par[_L.P_ORBIT_CY] = (float(v) for v in center_enu_m)
        par[_L.P_ORBIT_DIRECTION] = direction
        par[_L.P_TILT_AMPLITUDE] = tilt_amplitude_m
        par[_L.P_TILT_PHASE] = tilt_phase_rad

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
        self._mode, self._mode_code = "path", _L.MODE_PATH
        self._pt = t.tolist()
        self._pp, self._pv, self._pa = p.tolist(), v.tolist(), a.tolist()
        self._period = None if period_s is None else float(period_s)
        self._k = 0

    def set_path_offset(self, offset) -> None:
        """Path mode: move the path by ``offset(t) -> (d, v, a)`` (three lists of 3 floats), or None.

        The reference becomes the planned path plus the move, its velocity and its acceleration
        (the drogue feedback moves the path's centre in flight: :mod:`cosim.coupling.drogue_feedback`).
        """
        self._path_offset = offset

    def set_tow_force(self, force_enu_N) -> None:
        """The tow force acting on the aircraft now (ENU) [N], for the feed-forward (the host sets it)."""
        self._tow[:] = force_enu_N

    # ----- reference --------------------------------------------------------------------------
    def path_reference(self, t: float):
        """The planned position, velocity and acceleration at time `t` (three lists of 3 floats).

        Moved by the path's move in flight, if any (:meth:`set_path_offset`).
        """
        p, v, a = self._planned_reference(t)
        if self._path_offset is None:
            return p, v, a
        d, dv, da = self._path_offset(t)
        return ([p[i] + d[i] for i in range(3)], [v[i] + dv[i] for i in range(3)],
                [a[i] + da[i] for i in range(3)])  # fmt: skip

    def _planned_reference(self, t: float):
        """The planned path at `t`: the cubic Hermite of its samples (wrapped when periodic)."""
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

    def write_path_reference(self, time_s: float) -> None:
        """Path mode: the reference at `time_s` and ``LEAD_STEP_S`` before and after, into the buffer."""
        t, h = float(time_s), _L.LEAD_STEP_S
        (p, v, a), (pb, vb, ab), (pa, va, aa) = (self.path_reference(t + d) for d in (0.0, -h, h))
        self._reference[:] = (*p, *v, *a, *pb, *vb, *ab, *pa, *va, *aa)

    def compiled_law(self) -> tuple[np.ndarray, int] | None:
        """The law's buffer and mode, for a compiled caller of :func:`cosim.flight.autopilot_law.update`.

        Such a caller does what :meth:`update_values` does, in its own compiled code: the frame's
        inputs into the buffer (:func:`cosim.flight.hitch.guidance_values`), in path mode the
        reference first (:meth:`write_path_reference`), then the law. None while there is no
        command or when the autopilot flies the law's plain-Python reference path.
        """
        if self._mode is None or self._law is not _L.COMPILED:
            return None
        return self._buffer, self._mode_code

    # ----- the control law ----------------------------------------------------------------------
    def update(self, time_s: float) -> Controls:
        """One step: read ``towplane.guidance_inputs()`` and the reference, return the controls."""
        throttle, elevator, aileron, rudder = self.update_values(time_s)
        return Controls(throttle=throttle, elevator=elevator, aileron=aileron, rudder=rudder)

    def update_values(self, time_s: float) -> tuple[float, float, float, float]:
        """:meth:`update` as four floats (throttle, elevator, aileron, rudder): the per-frame path."""
        if self._mode is None:
            raise RuntimeError("no command: call command_orbit() or command_path() first")
        self.towplane.guidance_inputs_into(self._inputs)
        if self._mode_code == _L.MODE_PATH:
            self.write_path_reference(time_s)
        self._law.update(self._buffer, float(time_s), self._mode_code)
        throttle, elevator, aileron, rudder = self._out[: _L.O_RUDDER + 1].tolist()
        return throttle, elevator, aileron, rudder

    def control_law(
        self,
        dt: float,
        inputs,
        reference,
        wind,
        path_mode: bool,
        orbit_speed_m_s: float,
        before=None,
        after=None,
    ) -> Controls:
        """The per-frame law alone (:func:`cosim.flight.autopilot_law.control_law`) on given inputs.

        Parameters
        ----------
        dt : float
            Time since the last call [s] (0 at the first).
        inputs : sequence of 21 floats
            ``towplane.guidance_inputs()``.
        reference : three sequences of 3 floats
            The tow point's reference position, velocity and acceleration (ENU).
        wind : three floats
            The wind estimate (ENU) [m/s].
        path_mode : bool
            Close the along-track loop and take the reference airspeed from the reference velocity.
        orbit_speed_m_s : float
            Orbit mode: the commanded airspeed.
        before, after : three sequences of 3 floats, optional
            Path mode: the reference ``LEAD_STEP_S`` before and after (the feed-forward's rates
            and the throttle's lead over the thrust's lags); default `reference` (no lead).

        Returns
        -------
        Controls
        """
        self._inputs[:] = inputs
        parts = (reference, reference if before is None else before, reference if after is None else after)
        self._reference[:] = [value for state in parts for part in state for value in part]
        self._wind[:] = wind
        self._law.control_law(
            self._g_buf, self._par, self._state, self._inputs, self._reference, self._wind, self._tow,
            float(dt), bool(path_mode), float(orbit_speed_m_s), self._out,
        )  # fmt: skip
        throttle, elevator, aileron, rudder = self._out[: _L.O_RUDDER + 1].tolist()
        return Controls(throttle=throttle, elevator=elevator, aileron=aileron, rudder=rudder)
