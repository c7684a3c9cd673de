"""Aircraft kinematics shared by the autopilot's run-time law and its linear design (one definition).

The functions are numba ``register_jitable``: plain Python when called from Python, compiled into
the compiled law of :mod:`cosim.flight.autopilot_law`.
"""

from __future__ import annotations

import math

from numba.extending import register_jitable

from cosim.physics.atmosphere import GRAVITY_M_S2


@register_jitable
def euler_roll_rate(p: float, q: float, r: float, roll: float, pitch: float) -> float:
    """phi-dot [rad/s] from the body rates (zero in a steady turn, unlike p)."""
    return p + math.tan(pitch) * (q * math.sin(roll) + r * math.cos(roll))


@register_jitable
def euler_pitch_rate(q: float, r: float, roll: float) -> float:
    """theta-dot [rad/s] from the body rates (zero in a steady level turn, unlike q)."""
    return q * math.cos(roll) - r * math.sin(roll)


@register_jitable
def turn_yaw_rate(turn_rate_rad_s: float, roll: float, pitch: float) -> float:
    """Body yaw rate r [rad/s] of a steady turn at `turn_rate_rad_s` about ENU +z (counter-clockwise +).

    The heading rate psi-dot is minus the ENU turn rate (the heading turns clockwise); with
    theta-dot = phi-dot = 0, r = psi-dot cos(theta) cos(phi).
    """
    return -turn_rate_rad_s * math.cos(pitch) * math.cos(roll)


def bank_for_left_acceleration(a_left_m_s2: float, gravity_m_s2: float = GRAVITY_M_S2) -> float:
    """Bank [rad] of a coordinated turn with this horizontal acceleration to the left of the track.

    JSBSim's sign: right wing down is positive.
    """
    return -math.atan(a_left_m_s2 / gravity_m_s2)


# ---------------------------------------------------------------------------------------------
# Gains, targets and report
# ---------------------------------------------------------------------------------------------


@register_jitable
def point_mass_flight(
    ax: float,
    ay: float,
    az: float,
    vx: float,
    vy: float,
    vz: float,
    fx: float,
    fy: float,
    fz: float,
    mass_kg: float,
    gravity_m_s2: float = GRAVITY_M_S2,
) -> tuple[float, float, float]:
    """Bank, lift and thrust-minus-drag of a point-mass aircraft in coordinated flight (plain floats).

    The aircraft must make the force R = m (a + g z) - F_tow. Its part along the air velocity is
    thrust minus drag, the rest is the lift; the bank is the roll of the lift about the air
    velocity, from the vertical plane through it (the per-frame, scalar form of
    :func:`cosim.planning.limits.coordinated_flight`, which the planner checks its paths with).

    Parameters
    ----------
    ax, ay, az : float
        Acceleration (ENU) [m/s^2].
    vx, vy, vz : float
        Air-relative velocity (ENU) [m/s]; not zero, not vertical.
    fx, fy, fz : float
        The tow force on the aircraft (ENU) [N].
    mass_kg : float
    gravity_m_s2 : float

    Returns
    -------
    bank_rad : float
        Positive right wing down (JSBSim's sign).
    lift_N : float
        Magnitude of the lift.
    along_N : float
        Thrust minus drag, R . e_v [N].
    """
    rx = mass_kg * ax - fx
    ry = mass_kg * ay - fy
    rz = mass_kg * (az + gravity_m_s2) - fz
    speed = math.sqrt(vx * vx + vy * vy + vz * vz)
    ex, ey, ez = vx / speed, vy / speed, vz / speed
    along = rx * ex + ry * ey + rz * ez
    lx, ly, lz = rx - along * ex, ry - along * ey, rz - along * ez
    # e_up: the vertical, made normal to e_v; e_right = e_v x e_up.
    ux, uy, uz = -ez * ex, -ez * ey, 1.0 - ez * ez
    norm = math.sqrt(ux * ux + uy * uy + uz * uz)
    ux, uy, uz = ux / norm, uy / norm, uz / norm
    rtx, rty, rtz = ey * uz - ez * uy, ez * ux - ex * uz, ex * uy - ey * ux
    bank = math.atan2(lx * rtx + ly * rty + lz * rtz, lx * ux + ly * uy + lz * uz)
    return bank, math.sqrt(lx * lx + ly * ly + lz * lz), along


@register_jitable
def coordinated_attitude(bank_rad: float, alpha_rad: float, flight_path_rad: float) -> tuple[float, float]:
    """Euler roll and pitch [rad] of coordinated flight (no side-slip) at a bank, angle of attack and climb.

    `bank_rad` is the bank about the air velocity (the wind axes' roll, that of
    :func:`point_mass_flight`); the body axes are the wind axes turned up by alpha about the
    wind y axis. With the wind axes at heading 0, flight-path angle gamma and bank mu, the
    body-to-local matrix gives sin(theta) = cos(alpha) sin(gamma) + sin(alpha) cos(gamma) cos(mu)
    and tan(phi) = sin(mu) cos(gamma) / (cos(alpha) cos(mu) cos(gamma) - sin(alpha) sin(gamma)).
    In a level turn tan(phi) = tan(mu) / cos(alpha): the Euler roll exceeds the bank by a few
    tenths of a degree at the trim's angle of attack.
    """
    sa, ca = math.sin(alpha_rad), math.cos(alpha_rad)
    sg, cg = math.sin(flight_path_rad), math.cos(flight_path_rad)
    sm, cm = math.sin(bank_rad), math.cos(bank_rad)
    pitch = math.asin(max(-1.0, min(1.0, ca * sg + sa * cm * cg)))
    roll = math.atan2(sm * cg, ca * cm * cg - sa * sg)
    return roll, pitch
