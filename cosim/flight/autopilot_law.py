"""The autopilot's per-frame law on one float buffer, compiled with numba or run as plain Python.

The same source is used twice (as :mod:`cosim.physics.cable.kernels` is): :data:`COMPILED` runs
it compiled by numba (what :class:`cosim.flight.autopilot.Autopilot` flies with), :data:`REFERENCE`
runs this very file as ordinary Python (readable, debuggable); the tests compare the two. Tuning
the law means editing this file once.

One frame (:func:`update`): the time step from the last call, the wind estimate (the CG's
ground velocity minus its air velocity, low-pass filtered), the orbit reference at the hitch's
azimuth (orbit mode; a path's reference is written into the buffer by the caller), then
:func:`control_law`: errors at the hitch in the reference's track axes, the point-mass
feed-forward (bank, attitude, throttle, trim surfaces for the tow force's side pull), the outer
loops (cross track -> lateral acceleration -> bank, along track -> airspeed, altitude ->
pitch), the inner loops (aileron, elevator, rudder, throttle) and their conditional integrators.
:mod:`cosim.flight.autopilot` describes the law and its design.

Everything the law works on is one float array, the autopilot's *buffer* (:func:`buffer_views`
names its parts): the gains (:data:`GAIN_NAMES`, in that order), the parameters (``P_*``:
limits, the trim's reference point, the commanded orbit), the state (``S_*``: integrators,
filters, wind estimate), the frame's inputs (``towplane.guidance_inputs()``), the reference,
the tow force and the outputs (``O_*``: controls and what the law reports).
"""

from __future__ import annotations

import math

from cosim.flight.controls import clip
from cosim.flight.frames import air_velocity_enu, local_to_body
from cosim.flight.kinematics import (
    coordinated_attitude,
    euler_pitch_rate,
    euler_roll_rate,
    point_mass_flight,
    turn_yaw_rate,
)
from cosim.physics.dual_source import compiled_and_reference

# This file is executed twice: as ``cosim.flight.autopilot_law`` with the kernels compiled by numba
# (module-level functions, so numba's disk cache is reused across processes), and by
# :func:`cosim.physics.dual_source.compiled_and_reference` as a separate module with
# ``_REFERENCE_MODE`` set, where ``_jit`` is the identity. The kinematics it calls are numba
# ``register_jitable`` (compiled into the compiled law, plain Python in the reference) or compiled
# frame rotations.
if globals().get("_REFERENCE_MODE"):

    def _jit(func):
        return func

else:
    import numba

    _jit = numba.njit(cache=True, error_model="numpy")

#: Time constant [s] with which the altitude integrator bleeds while the error is outside the band.
ALTITUDE_INTEGRAL_BLEED_S = 10.0
#: The bank protection of :func:`control_law` (``P_BANK_LEAD`` > 0): the bank predicted ``P_BANK_LEAD``
#: seconds ahead at the present roll rate is held BANK_GUARD_MARGIN_RAD inside the limit
#: ``P_BANK_LIMIT`` (the command's clip ``P_MAX_BANK`` may be inside it). BANK_GUARD_GAIN: the
#: command's reduction per unit of the prediction's excess; BANK_GUARD_S: the time constant [s] of
#: the excess's integral, which takes out the roll loop's own error (in the optimised orbits'
#: steepest turns the roll holds about 2 deg past its command), so the bank settles inside the limit.
BANK_GUARD_GAIN = 2.0
BANK_GUARD_S = 0.1
BANK_GUARD_MARGIN_RAD = math.radians(0.2)
#: Low-pass time constant [s] of the feed-forward roll and pitch rates in orbit mode (differences of the
#: feed-forward attitude between frames).
RATE_FILTER_S = 0.5
#: Half-width [s] of the central differences of the planned feed-forward (path mode): the attitude
#: rates and the throttle's lead over the thrust's lags.
LEAD_STEP_S = 0.25

#: The gains and aircraft data the law uses, in the buffer's order (fields of
#: :class:`cosim.flight.gains.LoopGains` and :class:`cosim.flight.gains.AircraftModel`).
GAIN_NAMES = (
    "roll_rad", "roll_rate_s", "roll_integral_rad_s",
    "sideslip", "yaw_rate_s", "sideslip_integral_rad_s",
    "pitch", "pitch_rate_s", "pitch_integral_rad_s",
    "speed_per_m_s", "speed_integral_rad_s",
    "altitude_rad_m", "climb_rad_s_m", "altitude_integral_rad_s",
    "cross_m_s2_m", "cross_rate_s", "cross_integral_rad_s",
    "along_s", "along_integral_rad_s",
    "design_airspeed_m_s", "thrust_per_throttle_N", "thrust_per_airspeed_N_s_m",
    "drag_area_m2", "induced_drag_per_m2",
    "rudder_per_side_N", "aileron_per_side_N", "bank_per_side_N",
    "aileron_per_roll_rate_s", "elevator_per_pitch_rate_s",
    "rudder_per_aileron", "rudder_per_roll_rate_s",
    "thrust_lag_s", "thrust_lag_product_s2",
)  # fmt: skip
(
    G_ROLL, G_ROLL_RATE, G_ROLL_INTEGRAL,
    G_SIDESLIP, G_YAW_RATE, G_SIDESLIP_INTEGRAL,
    G_PITCH, G_PITCH_RATE, G_PITCH_INTEGRAL,
    G_SPEED, G_SPEED_INTEGRAL,
    G_ALTITUDE, G_CLIMB, G_ALTITUDE_INTEGRAL,
    G_CROSS, G_CROSS_RATE, G_CROSS_INTEGRAL,
    G_ALONG, G_ALONG_INTEGRAL,
    G_DESIGN_AIRSPEED, G_THRUST_PER_THROTTLE, G_THRUST_PER_AIRSPEED,
    G_DRAG_AREA, G_INDUCED_DRAG,
    G_RUDDER_PER_SIDE, G_AILERON_PER_SIDE, G_BANK_PER_SIDE,
    G_AILERON_PER_ROLL_RATE, G_ELEVATOR_PER_PITCH_RATE,
    G_RUDDER_PER_AILERON, G_RUDDER_PER_ROLL_RATE,
    G_THRUST_LAG, G_THRUST_LAG_PRODUCT,
) = range(len(GAIN_NAMES))  # fmt: skip
N_GAINS = len(GAIN_NAMES)

# Parameters: limits, the feed-forward's reference point (the trim), the commanded orbit.
(
    P_MASS, P_GRAVITY, P_MAX_BANK, P_MIN_AIRSPEED, P_MAX_AIRSPEED, P_MAX_PITCH_OFFSET,
    P_MAX_ALTITUDE_ERROR, P_ZONE_CROSS, P_ZONE_ALONG, P_WIND_TIME_CONSTANT,
    P_THROTTLE0, P_ELEVATOR0, P_AILERON0, P_RUDDER0,
    P_AIRSPEED0, P_ALPHA0, P_LIFT0, P_LIFT_PER_RAD, P_THRUST0, P_ROLL_BIAS, P_PITCH_BIAS, P_SIDE0,
    P_DENSITY,
    P_ORBIT_RADIUS, P_ORBIT_CX, P_ORBIT_CY, P_ORBIT_DIRECTION, P_ORBIT_ALTITUDE,
    P_TILT_AMPLITUDE, P_TILT_PHASE, P_ORBIT_AIRSPEED, P_MAX_CLIMB, P_BANK_LEAD, P_BANK_LIMIT,
    P_MAP_COUNT, P_MAP_THRUST0, P_MAP,
) = range(37)  # fmt: skip
#: Most knots of the engine's static map (thrust against throttle) in the parameters: the
#: (throttle, thrust) pairs from ``P_MAP`` on, ``P_MAP_COUNT`` of them; ``P_MAP_THRUST0`` is the
#: map's thrust at the trim's throttle.
N_MAP_MAX = 16
N_PARAMS = P_MAP + 2 * N_MAP_MAX

# State: integrators, the feed-forward attitude's last values and filtered rates, the wind estimate.
(
    S_I_ROLL, S_I_BETA, S_I_SPEED, S_I_ALTITUDE, S_I_CROSS, S_I_ALONG, S_I_PITCH,
    S_BANK_FF_LAST, S_PITCH_FF_LAST, S_BANK_RATE_FF, S_PITCH_RATE_FF,
    S_WIND_EAST, S_WIND_NORTH, S_WIND_UP, S_WIND_INITIALIZED, S_LAST_TIME, S_BANK_GUARD,
    N_STATE,
) = range(18)  # fmt: skip

#: Length of the frame's inputs (``towplane.guidance_inputs()``) and of the reference: position,
#: velocity and acceleration now, then (path mode) the same LEAD_STEP_S before and after.
N_INPUTS = 21
N_REFERENCE = 27

# Outputs: the controls, then what the law reports (commands, feed-forward, errors, flags).
(
    O_THROTTLE, O_ELEVATOR, O_AILERON, O_RUDDER,
    O_BANK_COMMAND, O_BANK_FEEDFORWARD, O_PITCH_COMMAND, O_PITCH_FEEDFORWARD, O_THROTTLE_FEEDFORWARD,
    O_AIRSPEED_COMMAND, O_ALTITUDE_COMMAND, O_CROSS_TRACK, O_ALONG_TRACK, O_ALTITUDE_ERROR,
    O_SATURATED, O_THROTTLE_LIMITED,
    N_OUTPUTS,
) = range(17)  # fmt: skip

#: Modes of :func:`update`.
MODE_ORBIT = 0
MODE_PATH = 1

_O_GAINS = 0
_O_PARAMS = _O_GAINS + N_GAINS
_O_STATE = _O_PARAMS + N_PARAMS
_O_INPUTS = _O_STATE + N_STATE
_O_REFERENCE = _O_INPUTS + N_INPUTS
_O_WIND = _O_REFERENCE + N_REFERENCE
_O_TOW = _O_WIND + 3
_O_OUTPUTS = _O_TOW + 3
BUFFER_SIZE = _O_OUTPUTS + N_OUTPUTS
#: Slices of the buffer (for the Python side).
GAINS = slice(_O_GAINS, _O_PARAMS)
PARAMS = slice(_O_PARAMS, _O_STATE)
STATE = slice(_O_STATE, _O_INPUTS)
INPUTS = slice(_O_INPUTS, _O_REFERENCE)
REFERENCE_SLICE = slice(_O_REFERENCE, _O_WIND)
WIND = slice(_O_WIND, _O_TOW)
TOW = slice(_O_TOW, _O_OUTPUTS)
OUTPUTS = slice(_O_OUTPUTS, BUFFER_SIZE)


@_jit
def buffer_views(buf):
    """The named parts of an autopilot buffer: gains, params, state, inputs, reference, wind, tow, outputs."""
    return (
        buf[_O_GAINS:_O_PARAMS],
        buf[_O_PARAMS:_O_STATE],
        buf[_O_STATE:_O_INPUTS],
        buf[_O_INPUTS:_O_REFERENCE],
        buf[_O_REFERENCE:_O_WIND],
        buf[_O_WIND:_O_TOW],
        buf[_O_TOW:_O_OUTPUTS],
        buf[_O_OUTPUTS:BUFFER_SIZE],
    )


@_jit
def throttle_lead(early, thrust, late, h, lag_sum_s, lag_product_s2):
    """The thrust command that leads the engine's two lags: T + (t1 + t2) T' + t1 t2 T'' [N].

    `early`, `thrust` and `late` are the thrust wanted at t - h, t and t + h (central differences;
    :func:`cosim.planning.limits.thrust_command` is the same law on a sampled thrust history).
    """
    rate = (late - early) / (2.0 * h)
    curvature = (late - 2.0 * thrust + early) / (h * h)
    return thrust + lag_sum_s * rate + lag_product_s2 * curvature


@_jit
def side_pull(par, tow, roll, pitch, heading):
    """The tow force along the body's y axis [N] (its yawing and rolling moments need trim)."""
    m = local_to_body(roll, pitch, heading)  # NED to body; the tow force is ENU
    return m[1, 0] * tow[1] + m[1, 1] * tow[0] - m[1, 2] * tow[2]


@_jit
def polar_drag(g, par, airspeed, lift):
    """The design's drag polar: q S C_D0 + k L^2 / (q S) [N]."""
    qbar = 0.5 * par[P_DENSITY] * airspeed * airspeed
    return qbar * g[G_DRAG_AREA] + g[G_INDUCED_DRAG] * lift * lift / qbar


@_jit
def wind_update(par, st, inp, dt, wind):
    """The wind estimate into `wind` (3,): the CG's ground velocity minus its air velocity, filtered."""
    east, north, up = air_velocity_enu(inp[18], inp[19], inp[20], inp[12], inp[13], inp[14])
    raw_e, raw_n, raw_u = inp[9] - east, inp[10] - north, inp[11] - up
    if st[S_WIND_INITIALIZED] == 0.0:
        st[S_WIND_EAST], st[S_WIND_NORTH], st[S_WIND_UP] = raw_e, raw_n, raw_u
        st[S_WIND_INITIALIZED] = 1.0
    else:
        k = dt / (par[P_WIND_TIME_CONSTANT] + dt)
        st[S_WIND_EAST] += k * (raw_e - st[S_WIND_EAST])
        st[S_WIND_NORTH] += k * (raw_n - st[S_WIND_NORTH])
        st[S_WIND_UP] += k * (raw_u - st[S_WIND_UP])
    wind[0], wind[1], wind[2] = st[S_WIND_EAST], st[S_WIND_NORTH], st[S_WIND_UP]


@_jit
def orbit_reference(par, px, py, vx, vy, ref):
    """The reference on the circle at the hitch's azimuth, at its tangential speed, into `ref` (9,)."""
    cx, cy, direction, radius = par[P_ORBIT_CX], par[P_ORBIT_CY], par[P_ORBIT_DIRECTION], par[P_ORBIT_RADIUS]
    dx, dy = px - cx, py - cy
    rad = math.hypot(dx, dy) or 1e-9
    ux, uy = dx / rad, dy / rad
    tx, ty = -direction * uy, direction * ux  # unit tangent in the flight direction
    v_t = vx * tx + vy * ty
    rate = direction * v_t / rad  # d(azimuth)/dt
    z, zdot, zddot = par[P_ORBIT_ALTITUDE], 0.0, 0.0
    tilt = par[P_TILT_AMPLITUDE]
    if tilt != 0.0:
        phase = math.atan2(uy, ux) - par[P_TILT_PHASE]
        z += tilt * math.cos(phase)
        zdot = -tilt * math.sin(phase) * rate
        zddot = -tilt * math.cos(phase) * rate * rate
    a_in = v_t * v_t / radius
    ref[0], ref[1], ref[2] = cx + radius * ux, cy + radius * uy, z
    ref[3], ref[4], ref[5] = v_t * tx, v_t * ty, zdot
    ref[6], ref[7], ref[8] = -a_in * ux, -a_in * uy, zddot


@_jit
def reference_flight(
    g, par, wx, wy, wz, ax, ay, az, nx, ny, speed_ratio2, wex, wey, wez, dx, dy, fx, fy, fz, path_mode,
    orbit_speed_m_s,
):  # fmt: skip
    """The point-mass flight of the CG for a reference velocity and acceleration of the hitch.

    The reference's acceleration normal to its track (left normal (nx, ny)) is taken at the
    hitch's own speed along the track (`speed_ratio2`: that speed over the reference's,
    squared; the curvature of the plan times that speed squared: a hitch running slow turns
    no tighter than the plan). The CG's reference motion is the hitch's, shifted by the rigid
    turn's kinematics for the offset (dx, dy) = hitch - CG; the point mass then gives the bank,
    lift and pull the aircraft must make, and the thrust for that pull plus the polar's drag at
    the reference airspeed (thrust linear in throttle and airspeed about the trim).

    Returns the turn rate, the CG's air velocity (3), its horizontal acceleration (2), the bank,
    lift and thrust minus drag of :func:`point_mass_flight`, the reference airspeed, the thrust's
    change from the trim [N], the flight-path angle, the angle of attack for that lift at the
    reference's dynamic pressure, and the coordinated roll and pitch of that flight.
    """
    extra = (ax * nx + ay * ny) * (speed_ratio2 - 1.0)
    ax, ay = ax + extra * nx, ay + extra * ny
    vh2 = wx * wx + wy * wy or 1e-18
    turn = (wx * ay - wy * ax) / vh2
    vax, vay, vaz = wx + turn * dy - wex, wy - turn * dx - wey, wz - wez
    acx, acy = ax + turn * turn * dx, ay + turn * turn * dy
    mu, lift, along = point_mass_flight(acx, acy, az, vax, vay, vaz, fx, fy, fz, par[P_MASS], par[P_GRAVITY])
    speed = math.sqrt(vax * vax + vay * vay + vaz * vaz) if path_mode else orbit_speed_m_s
    airspeed0 = par[P_AIRSPEED0]
    thrust = along + polar_drag(g, par, speed, lift) - par[P_THRUST0]
    thrust -= g[G_THRUST_PER_AIRSPEED] * (speed - airspeed0)
    gamma = math.asin(clip(vaz / speed, -0.5, 0.5))
    # the angle of attack for that lift at the reference's dynamic pressure (not the one flown:
    # with the throttle at a stop, an aircraft falling slow would pitch up to hold its lift and
    # fall slower still; the altitude loop trades height for speed instead)
    alpha = par[P_ALPHA0] + (lift * (airspeed0 / speed) ** 2 - par[P_LIFT0]) / par[P_LIFT_PER_RAD]
    roll, pitch = coordinated_attitude(mu, alpha, gamma)
    return (turn, vax, vay, vaz, acx, acy, mu, lift, along, speed, thrust, gamma, alpha, roll, pitch)


#: Which of an engine-map knot's two numbers :func:`engine_map` is given (the other is returned).
GIVEN_THROTTLE = 0
GIVEN_THRUST = 1


@_jit
def engine_map(par, value, given):
    """Throttle to thrust [N] (``given`` :data:`GIVEN_THROTTLE`) or back (:data:`GIVEN_THRUST`).

    Piecewise linear through the engine's static map in the parameters, both increasing, the end
    segments extended.
    """
    n = int(par[P_MAP_COUNT])
    other = 1 - given
    k = 0
    while k < n - 2 and value > par[P_MAP + 2 * k + 2 + given]:
        k += 1
    x0, y0 = par[P_MAP + 2 * k + given], par[P_MAP + 2 * k + other]
    x1, y1 = par[P_MAP + 2 * k + 2 + given], par[P_MAP + 2 * k + 2 + other]
    return y0 + (value - x0) * (y1 - y0) / (x1 - x0)


@_jit
def climb_limited_offset(free, limited, margin, k_climb, airspeed, upward):
    """The pitch offset [rad] of the altitude loop while its climb-rate command is clipped at the limit.

    `free` is the unconstrained PD offset -(k_h e + k_hdot (hdot - hdot_ref)); `limited` the
    climb-rate loop on the limit, k_hdot (hdot_c - hdot); `margin` = hdot_c - hdot, hdot_c the
    clipped command (+- the limit). The virtual command hdot_ref - (k_h / k_hdot) e reaches the
    limit at an altitude error of (k_hdot / k_h) times it: 0.1 m for a design at 45 m/s whose
    k_hdot is 0.0002 rad s/m. There the climb-rate loop alone would pull only k_hdot (limit - hdot),
    0.06 deg for 5 m/s, and the aircraft would hold a sink of metres it is nowhere near climbing
    out of fast. So, while the climb rate is still inside the limit, the loop on the limit gets
    at least the gain 1 / V (the pitch change that changes the flight-path angle by that climb
    rate at the airspeed V), and the offset is the unconstrained one unless that asks for more:
    the law is the unconstrained one until the climb rate nears the limit, and is continuous at
    the clip. Beyond the limit (or with k_hdot >= 1 / V) it is `limited`, as before. `upward`: the
    command is clipped at the climb limit (else at the descent limit).
    """
    gain = max(k_climb, 1.0 / airspeed)
    if upward and margin >= 0.0:  # clipped at the climb limit, climbing slower than it
        return min(free, gain * margin)
    if not upward and margin <= 0.0:  # clipped at the descent limit, descending slower than it
        return max(free, gain * margin)
    return limited


@_jit
def control_law(g, par, st, inp, ref, wind, tow, dt, path_mode, orbit_speed_m_s, out):
    """The per-frame law: errors at the hitch, feed-forward, outer and inner loops, integrators.

    `inp` holds ``towplane.guidance_inputs()``, `ref` the tow point's reference position,
    velocity and acceleration (ENU), then in path mode the same :data:`LEAD_STEP_S` before and
    after (the feed-forward's rates), `wind` the wind estimate, `tow` the tow force (ENU);
    `path_mode` closes the along-track loop and takes the reference airspeed from the reference
    velocity, else `orbit_speed_m_s` is the commanded airspeed. Updates the state `st`, writes
    the controls and the reports into `out`.
    """
    hx, hy, hz, hvx, hvy, hvz, dx, dy = inp[0], inp[1], inp[2], inp[3], inp[4], inp[5], inp[6], inp[7]
    phi, theta, psi, p, q, r, V, beta = inp[12], inp[13], inp[14], inp[15], inp[16], inp[17], inp[18], inp[20]
    rx, ry, rz = ref[0], ref[1], ref[2]
    wx, wy, wz = ref[3], ref[4], ref[5]
    ax, ay, az = ref[6], ref[7], ref[8]
    wex, wey, wez = wind[0], wind[1], wind[2]
    fx, fy, fz = tow[0], tow[1], tow[2]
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

    # --- feed-forward: the point-mass flight of the CG for the reference (reference_flight),
    # its normal acceleration taken at the hitch's own speed along the track.
    ratio = 1.0
    if path_mode:
        s_t = hvx * tx + hvy * ty
        ratio = s_t * s_t / (vh * vh)
    flight = reference_flight(
        g, par, wx, wy, wz, ax, ay, az, nx, ny, ratio, wex, wey, wez, dx, dy, fx, fy, fz, path_mode,
        orbit_speed_m_s,
    )  # fmt: skip
    turn, vax, vay, vaz, acx, acy, mu_ff, lift_ff = flight[:8]
    speed_ref, thrust, gamma_ref, alpha_ff, bank_ff, theta_ff = flight[9:]
    if path_mode:
        # The plan's reference LEAD_STEP_S before and after give the rates of the feed-forward
        # attitude and thrust (central differences, without the lag of differencing the
        # feed-forward in time). The throttle leads by the inverse of the thrust's two lags
        # behind the throttle (engine and propeller speed, about 2 s in all):
        # T + (t1 + t2) T' + t1 t2 T''.
        early = reference_flight(
            g, par, ref[12], ref[13], ref[14], ref[15], ref[16], ref[17], nx, ny, ratio,
            wex, wey, wez, dx, dy, fx, fy, fz, True, 0.0,
        )  # fmt: skip
        late = reference_flight(
            g, par, ref[21], ref[22], ref[23], ref[24], ref[25], ref[26], nx, ny, ratio,
            wex, wey, wez, dx, dy, fx, fy, fz, True, 0.0,
        )  # fmt: skip
        h = LEAD_STEP_S
        st[S_BANK_RATE_FF] = (late[13] - early[13]) / (2.0 * h)
        st[S_PITCH_RATE_FF] = (late[14] - early[14]) / (2.0 * h)
        thrust = throttle_lead(early[10], thrust, late[10], h, g[G_THRUST_LAG], g[G_THRUST_LAG_PRODUCT])
    # the tow force's side pull at the hitch needs rudder, whose side force needs more bank
    lift0, airspeed0 = par[P_LIFT0], par[P_AIRSPEED0]
    side = side_pull(par, tow, phi, theta, psi) - par[P_SIDE0]
    bank_side = par[P_ROLL_BIAS] + g[G_BANK_PER_SIDE] * side * lift0 / lift_ff
    bank_ff += bank_side
    theta_ff += par[P_PITCH_BIAS]
    # the thrust wanted, in throttle: through the engine's static map when the design measured
    # it (far from linear: about 1300 N per unit of throttle near 0.4, 5700 N near 0.9), else
    # linearly with the design point's slope
    has_map = par[P_MAP_COUNT] >= 2.0
    if has_map:
        thr_ff = engine_map(par, par[P_MAP_THRUST0] + thrust, GIVEN_THRUST)
    else:
        thr_ff = par[P_THROTTLE0] + thrust / g[G_THRUST_PER_THROTTLE]

    # orbit mode: the feed-forward attitude's rates differenced, low-pass filtered over RATE_FILTER_S
    if not path_mode and st[S_BANK_FF_LAST] == st[S_BANK_FF_LAST] and dt > 0.0:  # not NaN: a last value
        k = dt / (RATE_FILTER_S + dt)
        st[S_BANK_RATE_FF] += k * ((bank_ff - st[S_BANK_FF_LAST]) / dt - st[S_BANK_RATE_FF])
        st[S_PITCH_RATE_FF] += k * ((theta_ff - st[S_PITCH_FF_LAST]) / dt - st[S_PITCH_RATE_FF])
    st[S_BANK_FF_LAST], st[S_PITCH_FF_LAST] = bank_ff, theta_ff

    # --- lateral: the feedback acceleration to the left, added to the reference's
    a_fb = -g[G_CROSS] * (e_left + g[G_CROSS_INTEGRAL] * st[S_I_CROSS]) - g[G_CROSS_RATE] * v_left
    m, grav = par[P_MASS], par[P_GRAVITY]
    mu = point_mass_flight(acx + a_fb * nx, acy + a_fb * ny, az, vax, vay, vaz, fx, fy, fz, m, grav)[0]
    bank_raw = coordinated_attitude(mu, alpha_ff, gamma_ref)[0] + bank_side
    max_bank = par[P_MAX_BANK]
    # bank protection: the bank predicted P_BANK_LEAD seconds ahead at the present roll rate is
    # held inside the limit. Its excess (proportional and integral) comes off the command, and the
    # planned roll rate's aileron and the roll integrator stop while it does (issue 20: on the
    # optimised orbits the roll ran up to 1.1 deg past the limit, ahead of a command inside it)
    phidot = euler_roll_rate(p, q, r, phi, theta)
    bank_cmd = clip(bank_raw, -max_bank, max_bank)
    protected = False
    if par[P_BANK_LEAD] > 0.0:
        predicted = phi + par[P_BANK_LEAD] * phidot
        guarded = par[P_BANK_LIMIT] - BANK_GUARD_MARGIN_RAD  # the limit itself, not the clip
        over_left, over_right = predicted - guarded, predicted + guarded
        excess = max(over_left, 0.0) + min(over_right, 0.0)
        # the integral, one-sided: it grows while the prediction is past a limit, and once the
        # prediction is back inside it unwinds at the same rate per unit of margin, down to zero
        guard = st[S_BANK_GUARD]
        if guard > 0.0 or over_left > 0.0:
            guard = max(0.0, guard + over_left * dt / BANK_GUARD_S)
        elif guard < 0.0 or over_right < 0.0:
            guard = min(0.0, guard + over_right * dt / BANK_GUARD_S)
        st[S_BANK_GUARD] = guard
        if excess != 0.0 or guard != 0.0:
            bank_cmd -= BANK_GUARD_GAIN * excess + guard
            protected = True
    if bank_raw > max_bank or bank_raw < -max_bank:
        saturated = True
    if bank_cmd == bank_raw and abs(e_left) < par[P_ZONE_CROSS]:
        st[S_I_CROSS] += e_left * dt

    # --- along track -> airspeed command
    speed_cmd = speed_ref
    if path_mode:
        speed_cmd += g[G_ALONG] * (e_along + g[G_ALONG_INTEGRAL] * st[S_I_ALONG])
    speed_cmd_c = clip(speed_cmd, par[P_MIN_AIRSPEED], par[P_MAX_AIRSPEED])
    if speed_cmd_c != speed_cmd:
        saturated = True
    elif path_mode and abs(e_along) < par[P_ZONE_ALONG]:
        st[S_I_ALONG] += e_along * dt

    # --- vertical -> pitch command
    max_e_h = par[P_MAX_ALTITUDE_ERROR]
    e_h_lim = clip(e_h, -max_e_h, max_e_h)
    e_alt = e_h_lim + g[G_ALTITUDE_INTEGRAL] * st[S_I_ALTITUDE]
    # the vertical rate asked for: the reference's, plus k_h / k_hdot per metre of altitude error,
    # held inside the climb-rate limit (the same law as -(k_h e_alt + k_hdot (hdot - hdot_ref))
    # while inside it)
    climb_limited = False
    if g[G_CLIMB] > 0.0:
        climb_raw = wz - g[G_ALTITUDE] / g[G_CLIMB] * e_alt
        climb_cmd = clip(climb_raw, -par[P_MAX_CLIMB], par[P_MAX_CLIMB])
        theta_off = -g[G_CLIMB] * (hvz - climb_cmd)
        if climb_cmd != climb_raw:
            free_off = -(g[G_ALTITUDE] * e_alt + g[G_CLIMB] * (hvz - wz))
            theta_off = climb_limited_offset(
                free_off, theta_off, climb_cmd - hvz, g[G_CLIMB], speed_ref, climb_cmd > 0.0
            )
            climb_limited = theta_off != free_off
    else:
        theta_off = -(g[G_ALTITUDE] * e_alt + g[G_CLIMB] * (hvz - wz))
    theta_off_c = clip(theta_off, -par[P_MAX_PITCH_OFFSET], par[P_MAX_PITCH_OFFSET])
    theta_cmd = theta_ff + theta_off_c

    # --- inner loops. The control surfaces' effectiveness goes with the dynamic pressure: the
    # trim deflections (moments that do not: the tow force's, the propeller's) are scaled by it
    # from the trim's to the reference airspeed's, the feed-forward deflections for the side
    # pull and the attitude rates from the design airspeed's. The feedback gains are not
    # scheduled: over the transitions' 33-49 m/s every loop keeps its margins without
    # (docs/autopilot.md).
    trim_scale = (airspeed0 / speed_ref) ** 2
    effectiveness = (g[G_DESIGN_AIRSPEED] / speed_ref) ** 2
    thetadot = euler_pitch_rate(q, r, phi)
    r_dev = r - turn_yaw_rate(turn, phi, theta)  # the yaw rate of the reference's turn
    e_phi = phi - bank_cmd
    e_roll = e_phi + g[G_ROLL_INTEGRAL] * st[S_I_ROLL]
    # the planned roll rate's aileron only while the bank command follows the plan: a clipped
    # command does not move, and leading it would roll the aircraft past the limit
    bank_rate_ff = st[S_BANK_RATE_FF] if bank_cmd == bank_raw else 0.0
    ail_ff = trim_scale * par[P_AILERON0] + effectiveness * (
        g[G_AILERON_PER_SIDE] * side + g[G_AILERON_PER_ROLL_RATE] * bank_rate_ff
    )
    ail_raw = ail_ff - (g[G_ROLL] * e_roll + g[G_ROLL_RATE] * phidot)
    ail = clip(ail_raw, -1.0, 1.0)
    e_theta = theta_cmd - theta
    e_pitch = e_theta + g[G_PITCH_INTEGRAL] * st[S_I_PITCH]
    ele_ff = trim_scale * par[P_ELEVATOR0]
    ele_ff += effectiveness * g[G_ELEVATOR_PER_PITCH_RATE] * st[S_PITCH_RATE_FF]
    ele_raw = ele_ff - (g[G_PITCH] * e_pitch - g[G_PITCH_RATE] * thetadot)
    ele = clip(ele_raw, -1.0, 1.0)
    e_beta = beta + g[G_SIDESLIP_INTEGRAL] * st[S_I_BETA]
    rud_ff = trim_scale * par[P_RUDDER0] + effectiveness * g[G_RUDDER_PER_SIDE] * side
    # the rudder against the aileron's adverse yaw and the yaw due to roll rate (their ratios to the
    # rudder's yaw in the linear model), on top of the yaw damper and side-slip PI
    decouple = g[G_RUDDER_PER_AILERON] * (ail - ail_ff) + g[G_RUDDER_PER_ROLL_RATE] * phidot
    rud_raw = rud_ff - (g[G_SIDESLIP] * e_beta - g[G_YAW_RATE] * r_dev) + decouple
    rud = clip(rud_raw, -1.0, 1.0)
    e_v = V - speed_cmd_c
    speed_fb = g[G_SPEED] * (e_v + g[G_SPEED_INTEGRAL] * st[S_I_SPEED])
    if has_map:  # the speed loop's feedback as thrust (its design slope), through the map too
        thrust_fb = thrust - g[G_THRUST_PER_THROTTLE] * speed_fb
        thr_raw = engine_map(par, par[P_MAP_THRUST0] + thrust_fb, GIVEN_THRUST)
    else:
        thr_raw = thr_ff - speed_fb
    thr = clip(thr_raw, 0.0, 1.0)
    saturated |= ele != ele_raw

    # --- integrators, conditional (no integration while the output is at a stop and the error
    # would push it further)
    if not protected and (ail == ail_raw or (ail_raw > ail) == (e_phi > 0.0)):
        st[S_I_ROLL] += e_phi * dt
    if rud == rud_raw or (rud_raw > rud) == (beta > 0.0):
        st[S_I_BETA] += beta * dt
    if thr == thr_raw or (thr_raw > thr) == (e_v > 0.0):
        st[S_I_SPEED] += e_v * dt
    if ele == ele_raw or (ele_raw > ele) == (e_theta > 0.0):
        st[S_I_PITCH] += e_theta * dt
    # The altitude integrator works inside the +-max_altitude_error_m band. Outside it, it bleeds
    # towards zero (time constant ALTITUDE_INTEGRAL_BLEED_S): merely freezing it could leave a
    # stale integral that cancels the saturated proportional term, and the aircraft would then
    # hold a steady sink (seen after a fast transition: 110 m lost in 250 s).
    if theta_off_c == theta_off and ele == ele_raw and not climb_limited and abs(e_h) < max_e_h:
        st[S_I_ALTITUDE] += e_h * dt
    elif abs(e_h) >= max_e_h:
        st[S_I_ALTITUDE] *= 1.0 - min(1.0, dt / ALTITUDE_INTEGRAL_BLEED_S)

    out[O_THROTTLE], out[O_ELEVATOR], out[O_AILERON], out[O_RUDDER] = thr, ele, ail, rud
    out[O_BANK_COMMAND], out[O_BANK_FEEDFORWARD] = bank_cmd, bank_ff
    out[O_PITCH_COMMAND], out[O_PITCH_FEEDFORWARD] = theta_cmd, theta_ff
    out[O_THROTTLE_FEEDFORWARD], out[O_AIRSPEED_COMMAND], out[O_ALTITUDE_COMMAND] = thr_ff, speed_cmd_c, rz
    out[O_CROSS_TRACK], out[O_ALONG_TRACK], out[O_ALTITUDE_ERROR] = e_left, e_along, e_h
    out[O_SATURATED] = 1.0 if saturated else 0.0
    out[O_THROTTLE_LIMITED] = 1.0 if thr != thr_raw else 0.0


@_jit
def update(buf, time_s, mode):
    """One frame on the buffer `buf`: time step, wind estimate, reference (orbit mode), the law.

    The frame's inputs (and in path mode the reference) are in the buffer already. Returns the
    time step used [s] (0 at the first call).
    """
    g, par, st, inp, ref, wind, tow, out = buffer_views(buf)
    last = st[S_LAST_TIME]
    dt = 0.0 if last != last else max(0.0, time_s - last)  # NaN: the first call
    st[S_LAST_TIME] = time_s
    wind_update(par, st, inp, dt, wind)
    path_mode = mode == MODE_PATH
    if not path_mode:
        orbit_reference(par, inp[0], inp[1], inp[3], inp[4], ref)
    control_law(g, par, st, inp, ref, wind, tow, dt, path_mode, par[P_ORBIT_AIRSPEED], out)
    return dt


_LAW = (
    "buffer_views", "side_pull", "polar_drag", "wind_update", "orbit_reference", "reference_flight",
    "control_law", "update", "engine_map",
)  # fmt: skip


# COMPILED: the law compiled by numba (what the autopilot flies with by default); REFERENCE: the same source
# run as ordinary Python, the readable reference path.
COMPILED, REFERENCE = compiled_and_reference(globals(), "cosim.flight._autopilot_law_reference", _LAW)
