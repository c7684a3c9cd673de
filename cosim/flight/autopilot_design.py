"""The autopilot's design: python-control loop shaping on the JSBSim linearization, and its margins.

The design point is the operating point the autopilot flies
(:class:`cosim.flight.design_point.OperatingPoint`): the tow point's level orbit and the cable's
pull there, magnitude *and* direction (the baseline cable leaves the hitch 49.5 degrees below the
horizontal, its horizontal part 46.5 degrees inward of straight aft).
:func:`cosim.flight.design_point.linearize_design_point` trims a private towplane with its tow
hitch on that orbit, measures the feed-forward's aircraft model by a few more trims and
linearizes it.

Gains come from :func:`design_gains`, loop by loop (yaw, roll, pitch, altitude, speed, guidance,
along-track). The guidance and altitude loops see the *hitch's* errors: the design model adds the
lever arm from the CG to the hitch (its offset turns with the Euler angles, so a pitch-up first
drops the hitch, and a turn-in first swings it out). Every PD/PID pair is solved exactly for a
crossover frequency and a phase margin at that frequency (the loop transfer is linear in the two
gains; the block's feed-forward on measured signals is part of it). The first pass designs each
loop with the loops before it closed and the ones after it open; further passes re-solve every
loop with *all* the others closed, until the gains settle, so that the margins the targets ask
for are the margins of the closed-loop system. :func:`analyze` then breaks each loop in turn with
all the others closed and reports gain and phase margins (the smallest phase margin over all gain
crossovers), crossover and closed-loop bandwidth (:class:`DesignReport`;
``python -m cosim.flight.autopilot_design`` prints it, ``--schedule`` also the margins over the
transitions' airspeeds). The controls act one JSBSim frame late and are held over a frame: the
analysis includes a 1.5-frame delay (second-order Pade) on every input. The run-time law is
:class:`cosim.flight.autopilot.Autopilot`.

:func:`design` (trim, linearize, design, analyze) is a pure function of its arguments, the
aircraft and the operating point, so that it can be cached.
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from cosim.flight.design_point import BASELINE, DesignPoint, OperatingPoint, linearize_design_point
from cosim.flight.design_verdict import DesignVerdict
from cosim.flight.frames import local_to_body
from cosim.flight.kinematics import (
    coordinated_attitude,
    euler_pitch_rate,
    euler_roll_rate,
    point_mass_flight,
    turn_yaw_rate,
)
from cosim.flight.linearization import LinearModel
from cosim.physics.atmosphere import GRAVITY_M_S2

_G = GRAVITY_M_S2


@dataclass(frozen=True)
class Gains:
    """Autopilot gains (SI; control surfaces and throttle in normalized units).

    Inner loops (``u = u_trim - (k1 (e + w_i * integral e) + k2 * rate)``):

    roll_rad / roll_rate_s / roll_integral_rad_s : aileron per rad of bank error, per rad/s of
        phi-dot, and the integral corner [rad/s].
    sideslip / yaw_rate_s / sideslip_integral_rad_s : rudder per rad of side-slip, per rad/s of
        yaw-rate deviation from the coordinated turn's, and the integral corner.
    pitch / pitch_rate_s / pitch_integral_rad_s : elevator per rad of pitch error, per rad/s of
        theta-dot, and the integral corner.
    speed_per_m_s / speed_integral_rad_s : throttle per m/s of airspeed error, integral corner.

    Outer loops:

    altitude_rad_m / climb_rad_s_m / altitude_integral_rad_s : pitch command per m of altitude
        error, per m/s of climb-rate error, integral corner.
    cross_m_s2_m / cross_rate_s / cross_integral_rad_s : lateral acceleration command per m of
        cross-track error, per m/s of cross-track rate, integral corner.
    along_s / along_integral_rad_s : airspeed command per m of along-track error [1/s] and its
        integral corner.

    Feed-forward sensitivities (measured by trims at the design point):

    design_airspeed_m_s : the aircraft's airspeed at the design point [m/s].
    thrust_per_throttle_N, thrust_per_airspeed_N_s_m : the thrust's change per unit throttle [N]
        and per m/s of airspeed at constant throttle [N s/m] there (JSBSim's propeller thrust in
        the trims; the run-time law takes the thrust as linear in both).
    lift_slope_m2_rad : lift per radian of angle of attack and per unit dynamic pressure [m^2/rad]
        (S dC_L/d alpha, with the elevator's trim lift).
    drag_area_m2, induced_drag_per_m2 : the drag polar D = q S C_D0 + k L^2 / (q S): S C_D0 [m^2]
        and k / S [1/m^2].
    rudder_per_side_N, aileron_per_side_N, bank_per_side_N : the trim rudder and aileron [1/N] per
        newton of tow force along the body's y axis at the hitch (its yawing and rolling moments),
        and the bank [rad/N] beyond the point mass's that the rudder's side force asks for.
    aileron_per_roll_rate_s, elevator_per_pitch_rate_s : the aileron for a steady roll rate and the
        elevator for a steady pitch rate of the linear model, -L_p / L_da and -M_q / M_de [s/rad]:
        the feed-forward of the feed-forward attitude's rates.
    rudder_per_aileron, rudder_per_roll_rate_s : rudder per unit of aileron beyond its feed-forward
        and per rad/s of roll rate, -N_da / N_dr and -N_p / N_dr of the linear model: the rudder
        that cancels the aileron's adverse yaw and the yaw due to roll rate.
    thrust_lag_s, thrust_lag_product_s2 : the sum t1 + t2 [s] and the product t1 t2 [s^2] of the
        thrust's two lags behind the throttle (:func:`cosim.flight.design_point.thrust_response`):
        the design model's throttle acts through 1 / ((1 + t1 s)(1 + t2 s)), and the law's
        throttle feed-forward leads by its inverse, T + (t1 + t2) T' + t1 t2 T''.
    thrust_map : (throttle, thrust [N]) pairs, the engine's static map at the design airspeed
        (:class:`cosim.flight.design_point.DesignPoint`); the law turns thrust into throttle
        through it (empty: linearly, ``thrust_per_throttle_N``).
    """

    roll_rad: float
    roll_rate_s: float
    roll_integral_rad_s: float
    sideslip: float
    yaw_rate_s: float
    sideslip_integral_rad_s: float
    pitch: float
    pitch_rate_s: float
    speed_per_m_s: float
    speed_integral_rad_s: float
    altitude_rad_m: float
    climb_rad_s_m: float
    altitude_integral_rad_s: float
    cross_m_s2_m: float
    cross_rate_s: float
    cross_integral_rad_s: float
    along_s: float
    along_integral_rad_s: float = 0.0
    pitch_integral_rad_s: float = 0.0
    design_airspeed_m_s: float = 35.0
    thrust_per_throttle_N: float = 1.0e3
    thrust_per_airspeed_N_s_m: float = 0.0
    lift_slope_m2_rad: float = 80.0
    drag_area_m2: float = 0.0
    induced_drag_per_m2: float = 0.0
    rudder_per_side_N: float = 0.0
    aileron_per_side_N: float = 0.0
    bank_per_side_N: float = 0.0
    aileron_per_roll_rate_s: float = 0.0
    elevator_per_pitch_rate_s: float = 0.0
    rudder_per_aileron: float = 0.0
    rudder_per_roll_rate_s: float = 0.0
    thrust_lag_s: float = 0.0
    thrust_lag_product_s2: float = 0.0
    thrust_map: tuple[tuple[float, float], ...] = ()


@dataclass(frozen=True)
class DesignTargets:
    """Targets of the sequential loop-shaping design.

    Crossover frequencies [rad/s], phase margins [rad] and integral corners (fractions of the
    crossover).
    """

    dutch_roll_damping: float = 0.6
    sideslip_crossover_rad_s: float = 0.3
    sideslip_integral_ratio: float = 0.5
    roll_crossover_rad_s: float = 2.5
    roll_phase_margin_rad: float = math.radians(60.0)
    roll_integral_ratio: float = 0.1
    pitch_crossover_rad_s: float = 2.5
    pitch_phase_margin_rad: float = math.radians(60.0)
    pitch_integral_ratio: float = 0.1
    altitude_crossover_rad_s: float = 0.4
    altitude_phase_margin_rad: float = math.radians(60.0)
    altitude_integral_ratio: float = 0.15
    speed_crossover_rad_s: float = 0.5
    speed_integral_ratio: float = 0.3
    guidance_crossover_rad_s: float = 0.55
    guidance_phase_margin_rad: float = math.radians(55.0)
    guidance_integral_ratio: float = 0.25
    along_crossover_rad_s: float = 0.2
    along_integral_ratio: float = 0.3
    #: Passes of the design with all the other loops closed, after the sequential first pass
    #: (stops early once no gain changes by more than `converged_relative`).
    closed_loop_passes: int = 6
    converged_relative: float = 1e-3
    #: Control delay in the analysis [frames]: one JSBSim frame of lag plus half a frame of hold.
    delay_frames: float = 1.5


@dataclass(frozen=True)
class LoopMargins:
    """Stability margins of one loop, broken at `break_point` with every other loop closed."""

    name: str
    break_point: str
    #: Smallest gain increase to instability [dB] (inf: none) and its phase-crossover frequency.
    gain_margin_dB: float
    phase_crossover_rad_s: float
    #: Largest gain decrease tolerated [dB, negative] (-inf: any); loops with integrators or
    #: open-loop unstable modes inside are conditionally stable.
    lower_gain_margin_dB: float
    #: The smallest phase margin over the gain crossovers [deg], and its crossover [rad/s].
    phase_margin_deg: float
    crossover_rad_s: float
    #: Stability margin min |1 + L(j w)| (the distance of the Nyquist curve from -1).
    stability_margin: float
    #: Closed-loop bandwidth of L / (1 + L) (-3 dB) [rad/s].
    bandwidth_rad_s: float
    #: Open-loop unstable poles of L (the loop broken here).
    open_loop_rhp_poles: int
    #: Every gain crossover (|L| = 1) [rad/s].
    gain_crossovers_rad_s: tuple[float, ...] = ()


@dataclass(frozen=True)
class DesignReport:
    """Result of :func:`analyze`: the design point, the gains, margins and closed-loop poles."""

    trim: dict
    gains: Gains
    loops: tuple[LoopMargins, ...]
    closed_loop_poles: np.ndarray
    open_loop_poles: np.ndarray
    stable: bool
    extra: dict = field(default_factory=dict)

    def loop(self, name: str) -> LoopMargins:
        """The margins of the loop called `name`."""
        for m in self.loops:
            if m.name == name:
                return m
        raise KeyError(name)

    def format(self) -> str:
        """Human-readable table."""
        t = self.trim
        lines = [
            f"design point: V = {t['airspeed_m_s']:.2f} m/s, R = {t['radius_m']:.2f} m, "
            f"h = {t['altitude_m']:.0f} m, bank = {math.degrees(t['bank_rad']):.2f} deg, "
            f"throttle = {t['throttle']:.3f}, tow {t['tow_tension_N']:.0f} N",
            "",
            f"{'loop':<10}{'break':<9}{'GM [dB]':>8}{'w180':>8}{'lower GM':>10}{'PM [deg]':>10}"
            f"{'wc':>8}{'min|1+L|':>10}{'BW':>8}{'RHP':>5}",
        ]
        for m in self.loops:
            lines.append(
                f"{m.name:<10}{m.break_point:<9}{m.gain_margin_dB:8.1f}{m.phase_crossover_rad_s:8.2f}"
                f"{m.lower_gain_margin_dB:10.1f}{m.phase_margin_deg:10.1f}{m.crossover_rad_s:8.3f}"
                f"{m.stability_margin:10.2f}{m.bandwidth_rad_s:8.3f}{m.open_loop_rhp_poles:5d}"
            )
        lines.append("(frequencies in rad/s; GM/PM with every other loop closed, 1.5-frame input delay)")
        lines.append("")
        lines.append("gains:")
        for k, v in asdict(self.gains).items():
            if k == "thrust_map":
                knots = ", ".join(f"{a:.3f}: {b:.0f} N" for a, b in v)
                lines.append(f"  {k:<26}{knots or '(none: linear)'}")
            else:
                lines.append(f"  {k:<26}{v: .5g}")
        cl = self.closed_loop_poles
        slow = cl[np.argmax(cl.real)]
        ol = self.open_loop_poles
        lines.append("")
        lines.append(
            f"open loop: max Re(pole) = {ol.real.max():+.4f} /s; closed loop: max Re(pole) = "
            f"{slow.real:+.4f} /s ({'stable' if self.stable else 'UNSTABLE'})"
        )
        for k, v in self.extra.items():
            lines.append(f"{k}: {v}")
        return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# Linear model for the design
# ---------------------------------------------------------------------------------------------
#: State order of the design model: aircraft states (lat, lon and heading dropped), then the
#: guidance states (cross-track error outward [m], course error outward [rad], along-track
#: error, positive behind the reference [m]).
_XN = (
    "airspeed_m_s",
    "alpha_rad",
    "pitch_rad",
    "q_rad_s",
    "beta_rad",
    "roll_rad",
    "p_rad_s",
    "r_rad_s",
    "altitude_m",
    "cross_m",
    "course_rad",
    "along_m",
)
_UN = ("throttle", "aileron", "elevator", "rudder")


@dataclass(frozen=True)
class _DesignPlant:
    A: np.ndarray
    B: np.ndarray
    x0: dict
    radius_m: float
    ground_speed_m_s: float
    #: The heading rate's row (JSBSim's psi-dot) on the design state.
    psidot_row: np.ndarray
    #: d(hitch offset)/d(roll, pitch, heading) in the track axes (outward, forward, up): (3, 3).
    hitch_jacobian: np.ndarray
    #: The law's feed-forward at the trim, differentiated (see :func:`_feedforward_slopes`).
    bank_per_left_acceleration: float
    bank_per_speed: float
    pitch_per_speed: float
    #: The thrust's two lags behind the throttle [s] (zero: none).
    thrust_time_constants_s: tuple[float, float] = (0.0, 0.0)


def design_plant(lin: LinearModel, point: DesignPoint | None = None) -> _DesignPlant:
    """Reduce a :class:`LinearModel` of a counter-clockwise turn to the design model.

    Latitude, longitude, heading and engine speed are dropped. JSBSim's engine-speed state
    (constant-speed propeller on its governor) feeds no other state (its column is zero but for
    its own +0.03 /s entry), so it is neither a flight mode nor observable. The heading's columns
    in JSBSim's linearization come from the tow force (fixed in the local frame during the
    linearization, while the real cable turns with the track) and the earth's rotation. The
    heading-rate row drives the course-error state (outward, the heading's deviation from the
    tangent): d(course)/dt = d(psi-dot) + dV/R - V e / R^2, d(e)/dt = V course, d(along)/dt = -dV,
    with e the CG's outward cross-track error; the hitch's errors add the lever arm (see
    :func:`_signal_rows`). Without `point` (tests of the reduction alone) the lever arm is zero
    and the feed-forward is the level coordinated turn's.
    """
    idx = [lin.index(n) for n in _XN[:9]]
    i_psi = lin.index("heading_rad")
    uidx = [lin.u_names.index(n) for n in _UN]
    n = len(_XN)
    A = np.zeros((n, n))
    B = np.zeros((n, 4))
    A[:9, :9] = lin.A[np.ix_(idx, idx)]
    B[:9] = lin.B[np.ix_(idx, uidx)]
    x0 = {name: float(lin.x0[i]) for name, i in zip(_XN[:9], idx, strict=True)}
    op = point.operating_point if point is not None else None
    v = op.airspeed_m_s if op is not None else x0["airspeed_m_s"]
    R = op.radius_m if op is not None else DEFAULT_RADIUS_M
    ic, ich, ia = _XN.index("cross_m"), _XN.index("course_rad"), _XN.index("along_m")
    iv = _XN.index("airspeed_m_s")
    A[ic, ich] = v
    psidot = np.zeros(n)
    psidot[:9] = lin.A[i_psi, idx]
    A[ich, :9] = psidot[:9]
    A[ich, iv] += 1.0 / R
    A[ich, ic] -= v / R**2
    B[ich] = lin.B[i_psi, uidx]
    A[ia, iv] = -1.0
    if point is None:
        jac = np.zeros((3, 3))
        c2 = math.cos(x0["roll_rad"]) ** 2
        slopes = (-c2 / _G, -(c2 / _G) * 2.0 * v / R, 0.0)
    else:
        jac = _hitch_jacobian(point)
        slopes = _feedforward_slopes(point)
    return _DesignPlant(
        A=A, B=B, x0=x0, radius_m=R, ground_speed_m_s=v, psidot_row=psidot, hitch_jacobian=jac,
        bank_per_left_acceleration=slopes[0], bank_per_speed=slopes[1], pitch_per_speed=slopes[2],
        thrust_time_constants_s=(0.0, 0.0) if point is None else point.thrust_time_constants_s,
    )  # fmt: skip


#: Radius of the linear model's orbit when no design point is given [m] (DESIGN.md section 6).
DEFAULT_RADIUS_M = 178.25


def _hitch_jacobian(point: DesignPoint) -> np.ndarray:
    """d(hitch - CG)/d(roll, pitch, heading) in the track axes (outward, forward, up) at the trim.

    The body offset is fixed; the Euler angles turn it (body to NED is the transpose of
    :func:`cosim.flight.frames.local_to_body`). Central differences, step 1e-6 rad.
    """
    r_b = np.asarray(point.hitch_offset_body_m)
    angles = np.array([point.bank_rad, point.pitch_rad, point.heading_rad])
    out = np.zeros((3, 3))
    h = 1e-6
    for k in range(3):
        plus, minus = angles.copy(), angles.copy()
        plus[k] += h
        minus[k] -= h
        dn = (local_to_body(*plus).T @ r_b - local_to_body(*minus).T @ r_b) / (2 * h)  # NED
        east, north, down = dn[1], dn[0], dn[2]
        # Azimuth 0, counter-clockwise: outward is east, forward is north.
        out[:, k] = (east, north, -down)
    return out


def _orbit_feedforward(
    point: DesignPoint, tangential_speed: float, left_acceleration: float
) -> tuple[float, float]:
    """The run-time law's orbit-mode feed-forward roll and pitch at the design point.

    As :meth:`cosim.flight.autopilot.Autopilot.control_law` composes it: the reference
    acceleration v_t^2 / R towards the centre (plus a lateral feedback acceleration), the
    reference air velocity v_t along the tangent, the tow force, the point mass; the angle of
    attack for the lift at the commanded airspeed; the coordinated attitude of that bank and
    angle of attack. Relative to the trim (the law's bias terms), at azimuth 0 of a
    counter-clockwise orbit.
    """
    op = point.operating_point
    fx, fy, fz = point.tow_force_N
    m, g = point.mass_kg, point.gravity_m_s2
    q0 = 0.5 * point.air_density_kg_m3 * point.airspeed_m_s**2

    def flight(v_t: float, a_left: float) -> tuple[float, float]:
        a_in = v_t * v_t / op.radius_m + a_left  # left = inward, towards -x
        return point_mass_flight(-a_in, 0.0, 0.0, 0.0, v_t, 0.0, fx, fy, fz, m, g)[:2]

    lift0 = flight(op.airspeed_m_s, 0.0)[1]

    def attitude(v_t: float, a_left: float) -> tuple[float, float]:
        # the angle of attack for that lift at the commanded airspeed's dynamic pressure (the trim's)
        bank, lift = flight(v_t, a_left)
        alpha = point.alpha_rad + (lift - lift0) / (point.lift_slope_m2_rad * q0)
        return coordinated_attitude(bank, alpha, 0.0)

    roll0, pitch0 = attitude(op.airspeed_m_s, 0.0)
    roll, pitch = attitude(tangential_speed, left_acceleration)
    return point.bank_rad + roll - roll0, point.pitch_rad + pitch - pitch0


def _feedforward_slopes(point: DesignPoint) -> tuple[float, float, float]:
    """d(bank)/d(a_left), d(bank)/d(v_t), d(pitch)/d(v_t) of the orbit-mode law at the trim."""
    v = point.operating_point.airspeed_m_s
    ha, hv = 1e-4, 1e-5
    bank_a = (_orbit_feedforward(point, v, ha)[0] - _orbit_feedforward(point, v, -ha)[0]) / (2 * ha)
    plus, minus = _orbit_feedforward(point, v + hv, 0.0), _orbit_feedforward(point, v - hv, 0.0)
    return bank_a, (plus[0] - minus[0]) / (2 * hv), (plus[1] - minus[1]) / (2 * hv)


def _row(**entries: float) -> np.ndarray:
    r = np.zeros(len(_XN))
    for k, val in entries.items():
        r[_XN.index(k)] = val
    return r


def _jacobian_row(fun, names: tuple[str, ...], x0: dict, h: float = 1e-6) -> np.ndarray:
    """Row of d fun / d state (central differences) at the trim, for a signal of the run-time law."""
    args = [x0[n] for n in names]
    r = np.zeros(len(_XN))
    for k, n in enumerate(names):
        a, b = list(args), list(args)
        a[k] += h
        b[k] -= h
        r[_XN.index(n)] = (fun(*a) - fun(*b)) / (2 * h)
    return r


def _signal_rows(plant: _DesignPlant) -> dict[str, np.ndarray]:
    """Linearized feedback signals of the run-time law, as rows acting on the design state.

    The guidance signals are the hitch's: the CG's cross-track (outward), along-track and
    altitude errors plus the lever arm's change with roll, pitch and heading (the heading's
    deviation is the course state), and their rates with the Euler rates and the heading rate.
    """
    x0 = plant.x0
    per_speed = plant.ground_speed_m_s / (x0["airspeed_m_s"] * plant.radius_m)
    phidot = _jacobian_row(euler_roll_rate, ("p_rad_s", "q_rad_s", "r_rad_s", "roll_rad", "pitch_rad"), x0)
    thetadot = _jacobian_row(euler_pitch_rate, ("q_rad_s", "r_rad_s", "roll_rad"), x0)
    J = plant.hitch_jacobian  # rows: outward, forward, up; columns: roll, pitch, heading

    def lever(k: int) -> np.ndarray:
        return J[k, 0] * _row(roll_rad=1.0) + J[k, 1] * _row(pitch_rad=1.0) + J[k, 2] * _row(course_rad=1.0)

    def lever_rate(k: int) -> np.ndarray:
        return J[k, 0] * phidot + J[k, 1] * thetadot + J[k, 2] * plant.psidot_row

    return {
        "phi": _row(roll_rad=1.0),
        "phidot": phidot,
        "theta": _row(pitch_rad=1.0),
        "thetadot": thetadot,
        "beta": _row(beta_rad=1.0),
        # the law's yaw damper: r minus the yaw rate of the reference's turn, whose rate is the
        # hitch's tangential speed (the airspeed state) over the radius in orbit mode
        "r_dev": _row(r_rad_s=1.0)
        - _jacobian_row(
            lambda roll, pitch, speed: turn_yaw_rate(speed * per_speed, roll, pitch),
            ("roll_rad", "pitch_rad", "airspeed_m_s"),
            x0,
        ),
        "V": _row(airspeed_m_s=1.0),
        "h": _row(altitude_m=1.0) + lever(2),
        "hdot": plant.A[_XN.index("altitude_m")] + lever_rate(2),
        "cross": _row(cross_m=1.0) + lever(0),
        "cross_rate": plant.A[_XN.index("cross_m")] + lever_rate(0),
        "along": _row(along_m=1.0) - lever(1),
    }


# ---------------------------------------------------------------------------------------------
# Loop algebra (python-control)
# ---------------------------------------------------------------------------------------------
def _ct():
    import control

    return control


def _pid_block(ct, name, out_name, row1, row2, k1, k2, wi, cmd=None, ff_row=None):
    """Out = -(k1 (s1 + wi * int s1) + k2 s2) [+ ff_row y]; s1 = row1 y - cmd, s2 = row2 y.

    Inputs: the design state y (named y[i]) and optionally the command input `cmd` (a name).
    """
    n = len(_XN)
    m = n + (1 if cmd else 0)
    b1 = np.concatenate([row1, [-1.0] if cmd else []])
    d = -(k1 * b1 + k2 * np.concatenate([row2, [0.0] if cmd else []]))
    if ff_row is not None:
        d[:n] += ff_row
    inputs = [f"y[{i}]" for i in range(n)] + ([cmd] if cmd else [])
    if wi > 0.0:
        sys = ct.ss([[0.0]], b1.reshape(1, m), [[-k1 * wi]], d.reshape(1, m))
    else:
        sys = ct.ss(np.zeros((0, 0)), np.zeros((0, m)), np.zeros((1, 0)), d.reshape(1, m))
    return ct.ss(sys, inputs=inputs, outputs=[out_name], name=name)


def _plant_sys(ct, plant: _DesignPlant, dt_s: float, delay_frames: float, rename: dict):
    n = len(_XN)
    P = ct.ss(
        plant.A,
        plant.B,
        np.eye(n),
        np.zeros((n, 4)),
        inputs=[f"ud[{i}]" for i in range(4)],
        outputs=[f"y[{i}]" for i in range(n)],
        name="plant",
    )
    blocks = [P]
    for i, sig in enumerate(_SIG):
        if delay_frames > 0:
            num, den = ct.pade(delay_frames * dt_s, 2)
            d = ct.tf2ss(ct.tf(num, den))
        else:
            d = ct.ss([], [], [], [[1.0]])
        if sig == "thr":  # the engine's and propeller's lags behind the throttle (not in JSBSim's A, B)
            for tau in plant.thrust_time_constants_s:
                if tau > 0.0:
                    d = ct.series(d, ct.tf2ss(ct.tf([1.0], [tau, 1.0])))
        blocks.append(ct.ss(d, inputs=[rename.get(sig, sig)], outputs=[f"ud[{i}]"], name=f"delay{i}"))
    return blocks


#: Controller output names of the four actuators, in the order of _UN.
_SIG = ("thr", "ail", "ele", "rud")
#: Loop name -> the signal at which it is broken (a controller output; its destination input is
#: renamed to "open_in").
_LOOPS = {
    "yaw": "rud",
    "roll": "ail",
    "pitch": "ele",
    "speed": "thr",
    "altitude": "theta_c",
    "guidance": "phi_c",
    "along": "V_c",
}


def _controller_blocks(ct, plant: _DesignPlant, g: Gains, rows: dict, mode: str, rename: dict):
    """Controller blocks for gains `g`; mode 'orbit' (no along-track loop) or 'path'."""
    # Lateral acceleration gains -> bank gains at the trim: dphi = (d bank / d a_left) da_left of
    # the point-mass feed-forward, and on a counter-clockwise circle e_left = -cross. The orbit
    # mode's reference moves at the hitch's tangential speed (the airspeed state here): its
    # feed-forward bank and pitch follow it.
    k_bank = -plant.bank_per_left_acceleration
    k_e, k_d = g.cross_m_s2_m * k_bank, g.cross_rate_s * k_bank
    ff = plant.bank_per_speed * rows["V"]
    ff_pitch = plant.pitch_per_speed * rows["V"]
    r = rename.get
    b = [
        _pid_block(
            ct,
            "yaw",
            "rud_fb",
            rows["beta"],
            -rows["r_dev"],
            g.sideslip,
            g.yaw_rate_s,
            g.sideslip_integral_rad_s,
            ff_row=g.rudder_per_roll_rate_s * rows["phidot"],
        ),
        # the aileron-rudder interconnect: the controller's aileron (not the loop's open end)
        ct.ss(
            [], [], [], [[1.0, g.rudder_per_aileron]], inputs=["rud_fb", "ail"], outputs=["rud"], name="ari"
        ),
        _pid_block(
            ct,
            "roll",
            "ail",
            rows["phi"],
            rows["phidot"],
            g.roll_rad,
            g.roll_rate_s,
            g.roll_integral_rad_s,
            cmd=r("phi_c", "phi_c"),
        ),
        _pid_block(
            ct,
            "pitch",
            "ele",
            -rows["theta"],
            -rows["thetadot"],
            g.pitch,
            g.pitch_rate_s,
            g.pitch_integral_rad_s,
            cmd="theta_c_neg",
        ),
        _pid_block(
            ct,
            "speed",
            "thr",
            rows["V"],
            0 * rows["V"],
            g.speed_per_m_s,
            0.0,
            g.speed_integral_rad_s,
            cmd=r("V_c", "V_c"),
        ),
        _pid_block(
            ct,
            "altitude",
            "theta_c",
            rows["h"],
            rows["hdot"],
            g.altitude_rad_m,
            g.climb_rad_s_m,
            g.altitude_integral_rad_s,
            ff_row=ff_pitch,
        ),
        _pid_block(
            ct,
            "guidance",
            "phi_c",
            rows["cross"],
            rows["cross_rate"],
            k_e,
            k_d,
            g.cross_integral_rad_s,
            ff_row=ff,
        ),
        # The pitch block's error is theta_c - theta: feed it -theta_c through a sign block.
        ct.ss([], [], [], [[-1.0]], inputs=[r("theta_c", "theta_c")], outputs=["theta_c_neg"], name="neg"),
    ]
    along, along_i = (g.along_s, g.along_integral_rad_s) if mode == "path" else (0.0, 0.0)
    b.append(_pid_block(ct, "along", "V_c", -rows["along"], 0 * rows["V"], along, 0.0, along_i))
    return b


def _closed(ct, plant, g, rows, mode, dt_s, delay_frames, open_loop: str | None, extra_out=()):
    """Interconnection (by signal name) with every loop closed except `open_loop`.

    The open loop's input is "open_in" (where its signal would enter), its first output the
    controller's signal for that loop, then `extra_out`.
    """
    rename = {_LOOPS[open_loop]: "open_in"} if open_loop else {}
    blocks = _plant_sys(ct, plant, dt_s, delay_frames, rename)
    blocks += _controller_blocks(ct, plant, g, rows, mode, rename)
    inplist = ["open_in"] if open_loop else []
    outlist = ([_LOOPS[open_loop]] if open_loop else []) + list(extra_out)
    return ct.interconnect(blocks, inplist=inplist, outlist=outlist, check_unused=False)


def _pi_gain(G: complex, w: float, wi: float) -> float:
    """Gain k of a PI law k (1 + wi/s) that puts the loop's crossover at `w` for a plant G(jw)."""
    return 1.0 / abs((1.0 + wi / (1j * w)) * G)


def _solve_pd(
    G1: complex, G2: complex, wc: float, pm: float, wi_ratio: float, fixed: complex = 0.0
) -> tuple[float, float]:
    """Gains (k1, k2) with k1 (1 + wi/(j wc)) G1 + k2 G2 + fixed = -exp(j pm): crossover wc, margin pm.

    `fixed` is the part of the loop transfer the two gains do not scale (a feed-forward of the
    block on a measured signal). When the exact solution needs a negative gain (the plant already
    has the phase, e.g. a well-damped roll mode needs no rate feedback), the rate gain is set to
    zero and k1 alone gives the crossover; the phase margin is then whatever the plant leaves
    (reported by :func:`analyze`).
    """
    a1 = (1.0 + wi_ratio * wc / (1j * wc)) * G1
    target = -np.exp(1j * pm) - fixed
    M = np.array([[a1.real, G2.real], [a1.imag, G2.imag]])
    k1, k2 = np.linalg.solve(M, [target.real, target.imag])
    if k1 <= 0.0 or k2 < 0.0:
        k1, k2 = 1.0 / abs(a1), 0.0
    return float(k1), float(k2)


def _dutch_roll(poles: np.ndarray) -> complex:
    """The Dutch-roll pole: the complex pole nearest 2 rad/s (the open-loop one is -0.59 +- 1.96j)."""
    c = poles[poles.imag > 0.3]
    return complex(c[np.argmin(np.abs(np.abs(c) - 2.0))])


def _yaw_damper_gain(ct, plant, g, rows, dt_s, delay_frames, zeta: float) -> float:
    """Smallest yaw-damper gain giving the Dutch roll damping ratio `zeta`.

    A scan of the root locus; the gain of best damping if `zeta` is out of reach.
    """
    L = -_closed(ct, plant, g, rows, "orbit", dt_s, delay_frames, "yaw")
    # rudder = +k r_dev: L is from the rudder to -(yaw block output); scale a unit-gain loop.
    gains = np.linspace(0.0, 3.0, 301)
    best_k, best_z = 0.0, -1.0
    for k in gains:
        g_k = replace(g, yaw_rate_s=float(k))
        cl = ct.feedback(-_closed(ct, plant, g_k, rows, "orbit", dt_s, delay_frames, "yaw"), 1)
        p = _dutch_roll(np.linalg.eigvals(cl.A))
        z = -p.real / abs(p)
        if z >= zeta:
            return float(k)
        if z > best_z:
            best_k, best_z = float(k), z
    del L
    return best_k


def _open_response(ct, plant, g, rows, mode, dt_s, delay_frames, loop, w, signal_rows):
    """Responses at frequency w from the open end of `loop` to linear signals (rows on y)."""
    n = len(_XN)
    sys = _closed(ct, plant, g, rows, mode, dt_s, delay_frames, loop, extra_out=[f"y[{i}]" for i in range(n)])
    resp = np.asarray(sys(1j * w)).reshape(-1)[1:]  # first output is the loop's own signal
    return [complex(r @ resp) for r in signal_rows]


def design_gains(
    lin: LinearModel,
    point: DesignPoint | None = None,
    *,
    dt_s: float = 1.0 / 120.0,
    targets: DesignTargets | None = None,
) -> Gains:
    """Design the gains by loop shaping on the linearized JSBSim towplane.

    Parameters
    ----------
    lin : LinearModel
        From :meth:`Towplane.linearize` at a counter-clockwise orbit trim (see
        :func:`linearize_design_point`).
    point : DesignPoint, optional
        The trim it was taken at (orbit, lever arm, feed-forward sensitivities); without it, the
        CG is guided on a 178.25 m orbit and the feed-forward sensitivities are left at their
        defaults.
    dt_s : float
        Controller (JSBSim) step, for the delay in the analysis.
    targets : DesignTargets, optional

    Returns
    -------
    Gains

    Notes
    -----
    Order: yaw (rudder), roll (aileron), pitch (elevator), altitude (pitch command), speed
    (throttle), guidance (bank command), along-track (airspeed command). The first pass designs
    each loop with the loops before it closed and the ones after it open (their gains zero);
    then up to ``targets.closed_loop_passes`` passes re-solve each loop with all the others
    closed at their current gains (the yaw damper keeps its first-pass gain), until no gain
    changes by more than ``targets.converged_relative``. For the two-gain loops the complex
    equation L(j wc) = -exp(j PM) is linear in the two gains and is solved exactly; the PI loops
    (side-slip, speed, along-track) are scaled to |L(j wc)| = 1.
    """
    ct = _ct()
    t = targets or DesignTargets()
    plant = design_plant(lin, point)
    rows = _signal_rows(plant)
    zero = Gains(*([0.0] * 17))
    if point is not None:
        zero = replace(
            zero,
            design_airspeed_m_s=point.airspeed_m_s,
            thrust_per_throttle_N=point.thrust_per_throttle_N,
            thrust_per_airspeed_N_s_m=point.thrust_per_airspeed_N_s_m,
            lift_slope_m2_rad=point.lift_slope_m2_rad,
            drag_area_m2=point.drag_area_m2,
            induced_drag_per_m2=point.induced_drag_per_m2,
            rudder_per_side_N=point.rudder_per_side_N,
            aileron_per_side_N=point.aileron_per_side_N,
            bank_per_side_N=point.bank_per_side_N,
            thrust_lag_s=float(sum(point.thrust_time_constants_s)),
            thrust_lag_product_s2=float(np.prod(point.thrust_time_constants_s)),
            thrust_map=tuple(point.thrust_map),
        )
    d = t.delay_frames
    ip, iq = _XN.index("p_rad_s"), _XN.index("q_rad_s")
    ia, ie = _UN.index("aileron"), _UN.index("elevator")
    ir, iu = _XN.index("r_rad_s"), _UN.index("rudder")
    zero = replace(
        zero,
        aileron_per_roll_rate_s=-plant.A[ip, ip] / plant.B[ip, ia],
        elevator_per_pitch_rate_s=-plant.A[iq, iq] / plant.B[iq, ie],
        rudder_per_aileron=-plant.B[ir, ia] / plant.B[ir, iu],
        rudder_per_roll_rate_s=-plant.A[ir, ip] / plant.B[ir, iu],
    )

    def sig(name):
        # Signals as the controller blocks see them (sign conventions of _controller_blocks).
        return {
            "-r_dev": -rows["r_dev"],
            "-theta": -rows["theta"],
            "-thetadot": -rows["thetadot"],
        }.get(name, rows.get(name))

    def resp(g, loop, w, names, mode="orbit"):
        return _open_response(ct, plant, g, rows, mode, dt_s, d, loop, w, [sig(n) for n in names])

    def pi_loop(g, loop, signal, w, integral_ratio, mode="orbit"):
        # Gain and integral corner of a PI law with |L(j w)| = 1.
        (G1,) = resp(g, loop, w, [signal], mode)
        wi = integral_ratio * w
        return _pi_gain(G1, w, wi), wi

    def pd_loop(g, loop, signals, w, phase_margin, integral_ratio, fixed_row=None):
        # Gains of a PD (PID) law with crossover w and that phase margin there; `fixed_row` is the
        # block's feed-forward on a measured signal (in the loop transfer, not scaled by the gains).
        G1, G2 = resp(g, loop, w, signals)
        fixed = 0.0
        if fixed_row is not None:
            (G3,) = _open_response(ct, plant, g, rows, "orbit", dt_s, d, loop, w, [fixed_row])
            fixed = -G3  # L = -(block output / open input), and the feed-forward adds to the output
        return _solve_pd(G1, G2, w, phase_margin, integral_ratio, fixed)

    def one_pass(g: Gains) -> Gains:
        k, wi = pi_loop(g, "yaw", "beta", t.sideslip_crossover_rad_s, t.sideslip_integral_ratio)
        g = replace(g, sideslip=k, sideslip_integral_rad_s=wi)
        w = t.roll_crossover_rad_s
        kp, kd = pd_loop(g, "roll", ["phi", "phidot"], w, t.roll_phase_margin_rad, t.roll_integral_ratio)
        g = replace(g, roll_rad=kp, roll_rate_s=kd, roll_integral_rad_s=t.roll_integral_ratio * w)
        kp, kd = pd_loop(
            g,
            "pitch",
            ["-theta", "-thetadot"],
            t.pitch_crossover_rad_s,
            t.pitch_phase_margin_rad,
            t.pitch_integral_ratio,
        )
        g = replace(
            g,
            pitch=kp,
            pitch_rate_s=kd,
            pitch_integral_rad_s=t.pitch_integral_ratio * t.pitch_crossover_rad_s,
        )
        w = t.altitude_crossover_rad_s
        kp, kd = pd_loop(
            g,
            "altitude",
            ["h", "hdot"],
            w,
            t.altitude_phase_margin_rad,
            t.altitude_integral_ratio,
            plant.pitch_per_speed * rows["V"],
        )
        g = replace(
            g, altitude_rad_m=kp, climb_rad_s_m=kd, altitude_integral_rad_s=t.altitude_integral_ratio * w
        )
        k, wi = pi_loop(g, "speed", "V", t.speed_crossover_rad_s, t.speed_integral_ratio)
        g = replace(g, speed_per_m_s=k, speed_integral_rad_s=wi)
        w = t.guidance_crossover_rad_s
        ke, kd = pd_loop(
            g,
            "guidance",
            ["cross", "cross_rate"],
            w,
            t.guidance_phase_margin_rad,
            t.guidance_integral_ratio,
            plant.bank_per_speed * rows["V"],
        )
        k_bank = -plant.bank_per_left_acceleration
        g = replace(
            g,
            cross_m_s2_m=ke / k_bank,
            cross_rate_s=kd / k_bank,
            cross_integral_rad_s=t.guidance_integral_ratio * w,
        )
        # Along-track PI (path mode), broken at the airspeed command.
        k, wi = pi_loop(g, "along", "along", t.along_crossover_rad_s, t.along_integral_ratio, "path")
        return replace(g, along_s=k, along_integral_rad_s=wi)

    # Yaw damper on the yaw-rate deviation: the gain that damps the Dutch roll to the target
    # damping ratio (closed-loop eigenvalues over a gain scan, the root locus).
    g = replace(zero, yaw_rate_s=_yaw_damper_gain(ct, plant, zero, rows, dt_s, d, t.dutch_roll_damping))
    # First pass: the loops after the one being designed are still open (zero gains).
    g = one_pass(g)
    for _ in range(t.closed_loop_passes):
        new = one_pass(g)
        old_v, new_v = np.array(astuple_gains(g)), np.array(astuple_gains(new))
        change = np.max(np.abs(new_v - old_v) / np.maximum(np.abs(old_v), 1e-12))
        g = new
        if change < t.converged_relative:
            break
    return g


def astuple_gains(g: Gains) -> tuple[float, ...]:
    """The scalar gains as a tuple of floats, in field order (the engine map left out: data, not a gain)."""
    return tuple(float(v) for name, v in asdict(g).items() if name != "thrust_map")


_OMEGA = np.logspace(-3, 3, 4000)


def _bandwidth(ct, L) -> float:
    """Closed-loop bandwidth [rad/s].

    The highest frequency where |L / (1 + L)| is still within 3 dB of its value at the lowest
    frequency of the grid.
    """
    resp = np.asarray(L(1j * _OMEGA)).reshape(-1)
    T = np.abs(resp / (1.0 + resp))
    above = np.nonzero(T >= T[0] / math.sqrt(2.0))[0]
    return float(_OMEGA[above[-1]]) if above.size else float("nan")


def _margins(ct, name: str, sig: str, L) -> LoopMargins:
    """Margins of loop transfer L from a dense frequency response (python-control; no slycot)."""
    gm, pm, sm, wg, wp, ws = ct.stability_margins(ct.frd(L, _OMEGA), returnall=True)
    gm, pm, wg, wp = (np.atleast_1d(np.asarray(a, dtype=float)) for a in (gm, pm, wg, wp))
    up = gm > 1.0
    down = (gm < 1.0) & (gm > 0.0)
    i_up = np.argmin(np.where(up, gm, np.inf)) if up.any() else None
    worst = int(np.argmin(np.abs(pm))) if wp.size else None  # the crossover nearest -180 deg
    resp = np.asarray(L(1j * _OMEGA)).reshape(-1)
    return LoopMargins(
        name=name,
        break_point=sig,
        gain_margin_dB=float(20 * np.log10(gm[i_up])) if i_up is not None else float("inf"),
        phase_crossover_rad_s=float(wg[i_up]) if i_up is not None else float("nan"),
        lower_gain_margin_dB=float(20 * np.log10(gm[down].max())) if down.any() else float("-inf"),
        phase_margin_deg=float(pm[worst]) if worst is not None else float("inf"),
        crossover_rad_s=float(wp[worst]) if worst is not None else float("nan"),
        gain_crossovers_rad_s=tuple(float(w) for w in np.sort(wp)),
        stability_margin=float(np.min(np.abs(1.0 + resp))),
        bandwidth_rad_s=_bandwidth(ct, L),
        open_loop_rhp_poles=int(np.sum(np.linalg.eigvals(L.A).real > 1e-9)),
    )


def analyze(
    lin: LinearModel,
    gains: Gains,
    point: DesignPoint | None = None,
    *,
    dt_s: float = 1.0 / 120.0,
    delay_frames: float = 1.5,
) -> DesignReport:
    """Margins of every loop (broken in turn, all others closed) and the closed-loop poles.

    Parameters
    ----------
    lin : LinearModel
        The linear model to analyze (need not be the one the gains were designed on: an
        off-design check).
    gains : Gains
    point : DesignPoint, optional
        The trim `lin` was taken at (see :func:`design_gains`).
    dt_s, delay_frames : float
        The control delay of the analysis.
    """
    ct = _ct()
    plant = design_plant(lin, point)
    rows = _signal_rows(plant)
    loops = []
    for name, sig in _LOOPS.items():
        mode = "path" if name == "along" else "orbit"
        # Negative feedback convention: L = -(open-end output / open-end input).
        L = -_closed(ct, plant, gains, rows, mode, dt_s, delay_frames, name)
        loops.append(_margins(ct, name, sig, L))
    # All loops closed (path mode): close the along-track loop, the last one analyzed, again.
    poles = np.linalg.eigvals(ct.feedback(L, 1).A)
    ol = np.linalg.eigvals(plant.A[:9, :9])
    x0 = plant.x0
    if point is not None:
        op = point.operating_point
        trim = {
            "airspeed_m_s": point.airspeed_m_s, "radius_m": op.radius_m, "altitude_m": op.altitude_m,
            "bank_rad": point.bank_rad, "throttle": point.throttle, "tow_tension_N": op.tow_tension_N,
            "tow_depression_deg": math.degrees(op.tow_depression_rad),
            "tow_inward_deg": math.degrees(op.tow_inward_rad),
        }  # fmt: skip
    else:
        trim = {
            "airspeed_m_s": x0["airspeed_m_s"], "radius_m": plant.radius_m, "altitude_m": x0["altitude_m"],
            "bank_rad": x0["roll_rad"], "throttle": float(lin.u0[lin.u_names.index("throttle")]),
            "tow_tension_N": float("nan"), "tow_depression_deg": float("nan"), "tow_inward_deg": float("nan"),
        }  # fmt: skip
    return DesignReport(
        trim=trim,
        gains=gains,
        loops=tuple(loops),
        closed_loop_poles=poles,
        open_loop_poles=ol,
        stable=bool(poles.real.max() < 0.0),
    )


@functools.lru_cache(maxsize=16)
def design(
    model: str = "towplane",
    radius_m: float = BASELINE.radius_m,
    airspeed_m_s: float = BASELINE.airspeed_m_s,
    altitude_m: float = BASELINE.altitude_m,
    tow_tension_N: float = BASELINE.tow_tension_N,
    tow_depression_rad: float = BASELINE.tow_depression_rad,
    tow_inward_rad: float = BASELINE.tow_inward_rad,
    dt_s: float = 1.0 / 120.0,
    *,
    margins: bool = True,
) -> tuple[Gains, DesignReport | DesignVerdict]:
    """Trim, linearize, design and analyze at an operating point (a pure function; cached per process).

    Parameters
    ----------
    model : str
        The aircraft (``aircraft/<model>/<model>.xml``).
    radius_m, airspeed_m_s, altitude_m : float
        The tow point's level orbit (counter-clockwise; a clockwise one is its mirror image).
    tow_tension_N, tow_depression_rad, tow_inward_rad : float
        The tow force there: magnitude, angle below the horizontal, angle of its horizontal part
        inward of straight aft (:class:`OperatingPoint`).
    dt_s : float
        The JSBSim (controller) step.
    margins : bool
        With False the margin analysis (a report, not needed to fly) is skipped and None returned
        in its place (:func:`cosim.flight.design_cache.design_gains`).

    Returns
    -------
    Gains
    DesignReport or DesignVerdict
        The margin report, or (`margins` False) only the stability verdict.

    Raises
    ------
    cosim.flight.design_verdict.DesignRejectedError
        When the closed loop is unstable on its own linear model or the open loop has a pole
        that no physical mode explains: such gains are never returned (nor cached, nor flown).
    """
    point = OperatingPoint(
        radius_m, airspeed_m_s, altitude_m, tow_tension_N, tow_depression_rad, tow_inward_rad
    )
    lin, design_point = linearize_design_point(model, point, dt_s)
    targets = DesignTargets()
    gains = design_gains(lin, design_point, dt_s=dt_s, targets=targets)
    checked = verdict(lin, gains, design_point, dt_s=dt_s, delay_frames=targets.delay_frames)
    checked.require()
    if not margins:
        return gains, checked
    report = analyze(lin, gains, design_point, dt_s=dt_s, delay_frames=targets.delay_frames)
    return gains, report


def verdict(
    lin: LinearModel,
    gains: Gains,
    point: DesignPoint | None = None,
    *,
    dt_s: float = 1.0 / 120.0,
    delay_frames: float = 1.5,
) -> DesignVerdict:
    """The stability check of `gains` on the linear model `lin` (:mod:`cosim.flight.design_verdict`).

    The closed loop has every loop closed, in path mode (the along-track loop too), with the
    control delay; the open loop is the design model's aircraft part.
    """
    ct = _ct()
    plant = design_plant(lin, point)
    rows = _signal_rows(plant)
    closed = _closed(ct, plant, gains, rows, "path", dt_s, delay_frames, None)
    return DesignVerdict(
        closed_loop_max_real_s=float(np.linalg.eigvals(closed.A).real.max()),
        open_loop_max_real_s=float(np.linalg.eigvals(plant.A[:9, :9]).real.max()),
    )


def design_at(
    point: OperatingPoint, model: str = "towplane", dt_s: float = 1.0 / 120.0
) -> tuple[Gains, DesignReport]:
    """:func:`design` at an :class:`OperatingPoint`."""
    return design(
        model, point.radius_m, point.airspeed_m_s, point.altitude_m, point.tow_tension_N,
        point.tow_depression_rad, point.tow_inward_rad, dt_s,
    )  # fmt: skip


#: The gains a dynamic-pressure schedule would scale (the surfaces' effectiveness goes with the
#: dynamic pressure): by (design airspeed / airspeed)^2. The run-time law does not schedule them:
#: :func:`schedule_table` shows the margins both ways over the transitions' airspeeds.
SCHEDULED_GAINS = ("roll_rad", "roll_rate_s", "pitch", "pitch_rate_s", "sideslip", "yaw_rate_s")

#: Operating points along the flown 20 m -> 10 m transitions (about the band-limited plan's
#: airspeeds and banks, ``scenarios/fig8_band_limited_transition.toml``): airspeed [m/s], bank [deg].
TRANSITION_AIRSPEEDS_BANKS = ((33.6, 31.0), (40.0, 33.0), (45.0, 37.0), (48.7, 39.0))


def scheduled(gains: Gains, airspeed_m_s: float) -> Gains:
    """The gains under a dynamic-pressure schedule at `airspeed_m_s` (:data:`SCHEDULED_GAINS`)."""
    scale = (gains.design_airspeed_m_s / airspeed_m_s) ** 2
    return replace(gains, **{name: getattr(gains, name) * scale for name in SCHEDULED_GAINS})


def off_design(
    gains: Gains,
    point: OperatingPoint,
    model: str = "towplane",
    dt_s: float = 1.0 / 120.0,
    *,
    schedule: bool = False,
) -> DesignReport:
    """The margins of `gains` at another operating point (the linearization there), as flown or scheduled."""
    lin, design_point = linearize_design_point(model, point, dt_s)
    applied = scheduled(gains, design_point.airspeed_m_s) if schedule else gains
    return analyze(lin, applied, design_point, dt_s=dt_s, delay_frames=DesignTargets().delay_frames)


def transition_points(base: OperatingPoint = BASELINE) -> list[OperatingPoint]:
    """Level turns at :data:`TRANSITION_AIRSPEEDS_BANKS` with the base point's tow force and altitude."""
    points = []
    for speed, bank in TRANSITION_AIRSPEEDS_BANKS:
        radius = speed**2 / (GRAVITY_M_S2 * math.tan(math.radians(bank)))
        points.append(replace(base, radius_m=radius, airspeed_m_s=speed))
    return points


def schedule_table(gains: Gains, model: str = "towplane", dt_s: float = 1.0 / 120.0) -> str:
    """Phase and gain margins of every loop over :func:`transition_points`, with and without the schedule."""
    names = list(_LOOPS)
    lines = [
        "phase margin [deg] / gain margin [dB] of each loop (all others closed), baseline-designed gains",
        f"{'V [m/s]':>8}{'bank':>6}{'schedule':>10}" + "".join(f"{n:>13}" for n in names),
    ]
    for point, (_, bank) in zip(transition_points(), TRANSITION_AIRSPEEDS_BANKS, strict=True):
        for schedule in (False, True):
            report = off_design(gains, point, model, dt_s, schedule=schedule)
            cells = "".join(
                f"{report.loop(n).phase_margin_deg:7.1f}/{report.loop(n).gain_margin_dB:5.1f}" for n in names
            )
            lines.append(f"{point.airspeed_m_s:8.1f}{bank:6.0f}{'yes' if schedule else 'no':>10}{cells}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    """Print the design report at the baseline (``python -m cosim.flight.autopilot_design [--schedule]``).

    ``--schedule`` also prints the margins of the baseline design over the transitions' airspeed
    range, with and without the dynamic-pressure schedule (:func:`schedule_table`).
    """
    import sys

    args = sys.argv[1:] if argv is None else argv
    gains, report = design()
    print(report.format())
    if "--schedule" in args:
        print()
        print(schedule_table(gains))


if __name__ == "__main__":
    main()
