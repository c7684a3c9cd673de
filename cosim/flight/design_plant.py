"""The autopilot design's linear model: the JSBSim linearization reduced to the loops' plant.

The aircraft states of the trim's linear model (latitude, longitude and heading dropped), the
guidance states of the tow point on its orbit (cross-track, course and along-track errors), the
hitch's lever arm, and the run-time law's feedback signals as rows on that state
(:func:`signal_rows`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cosim.flight import linearization
from cosim.flight.design_point import DesignPoint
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


#: State order of the design model: the linear model's aircraft states without the heading, then
#: the guidance states (cross-track error outward [m], course error outward [rad], along-track
#: error, positive behind the reference [m]).
STATE_NAMES = tuple(name for name in linearization.STATE_NAMES if name != "heading_rad") + (
    "cross_m",
    "course_rad",
    "along_m",
)


INPUT_NAMES = linearization.INPUT_NAMES


@dataclass(frozen=True)
class DesignPlant:
    """The design model: state matrices on :data:`STATE_NAMES` and :data:`INPUT_NAMES`, and the trim."""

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


def design_plant(lin: LinearModel, point: DesignPoint | None = None) -> DesignPlant:
    """Reduce a :class:`LinearModel` of a counter-clockwise turn to the design model.

    The heading is dropped (the linear model of :mod:`cosim.flight.linearization` has no
    latitude, longitude or engine speed: the engine is quasi-steady there and its lags are added
    apart). The heading's column comes from the tow force (fixed in the local frame during the
    linearization, while the real cable turns with the track) and the earth's rotation. The
    heading-rate row drives the course-error state (outward, the heading's deviation from the
    tangent): d(course)/dt = d(psi-dot) + dV/R - V e / R^2, d(e)/dt = V course, d(along)/dt = -dV,
    with e the CG's outward cross-track error; the hitch's errors add the lever arm (see
    :func:`signal_rows`). Without `point` (tests of the reduction alone) the lever arm is zero
    and the feed-forward is the level coordinated turn's.
    """
    idx = [lin.index(n) for n in STATE_NAMES[:9]]
    i_psi = lin.index("heading_rad")
    uidx = [lin.u_names.index(n) for n in INPUT_NAMES]
    n = len(STATE_NAMES)
    A = np.zeros((n, n))
    B = np.zeros((n, 4))
    A[:9, :9] = lin.A[np.ix_(idx, idx)]
    B[:9] = lin.B[np.ix_(idx, uidx)]
    x0 = {name: float(lin.x0[i]) for name, i in zip(STATE_NAMES[:9], idx, strict=True)}
    op = point.operating_point if point is not None else None
    v = op.airspeed_m_s if op is not None else x0["airspeed_m_s"]
    R = op.radius_m if op is not None else DEFAULT_RADIUS_M
    ic, ich, ia = STATE_NAMES.index("cross_m"), STATE_NAMES.index("course_rad"), STATE_NAMES.index("along_m")
    iv = STATE_NAMES.index("airspeed_m_s")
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
    return DesignPlant(
        A=A, B=B, x0=x0, radius_m=R, ground_speed_m_s=v, psidot_row=psidot, hitch_jacobian=jac,
        bank_per_left_acceleration=slopes[0], bank_per_speed=slopes[1], pitch_per_speed=slopes[2],
        thrust_time_constants_s=(0.0, 0.0) if point is None else point.thrust_time_constants_s,
    )  # fmt: skip


#: Radius of the linear model's orbit when no design point is given [m] (docs/architecture.md section 7).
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
    r = np.zeros(len(STATE_NAMES))
    for k, val in entries.items():
        r[STATE_NAMES.index(k)] = val
    return r


def _jacobian_row(fun, names: tuple[str, ...], x0: dict, h: float = 1e-6) -> np.ndarray:
    """Row of d fun / d state (central differences) at the trim, for a signal of the run-time law."""
    args = [x0[n] for n in names]
    r = np.zeros(len(STATE_NAMES))
    for k, n in enumerate(names):
        a, b = list(args), list(args)
        a[k] += h
        b[k] -= h
        r[STATE_NAMES.index(n)] = (fun(*a) - fun(*b)) / (2 * h)
    return r


def signal_rows(plant: DesignPlant) -> dict[str, np.ndarray]:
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
        "hdot": plant.A[STATE_NAMES.index("altitude_m")] + lever_rate(2),
        "cross": _row(cross_m=1.0) + lever(0),
        "cross_rate": plant.A[STATE_NAMES.index("cross_m")] + lever_rate(0),
        "along": _row(along_m=1.0) - lever(1),
    }
