"""Aircraft kinematics shared by the autopilot's run-time law and its linear design (one definition)."""

from __future__ import annotations

import math

from cosim.physics.atmosphere import GRAVITY_M_S2


def euler_roll_rate(p: float, q: float, r: float, roll: float, pitch: float) -> float:
    """phi-dot [rad/s] from the body rates (zero in a steady turn, unlike p)."""
    return p + math.tan(pitch) * (q * math.sin(roll) + r * math.cos(roll))


def euler_pitch_rate(q: float, r: float, roll: float) -> float:
    """theta-dot [rad/s] from the body rates (zero in a steady level turn, unlike q)."""
    return q * math.cos(roll) - r * math.sin(roll)


def coordinated_yaw_rate(roll: float, pitch: float, airspeed: float) -> float:
    """Body yaw rate r [rad/s] of a level coordinated turn at this bank, pitch and airspeed."""
    return GRAVITY_M_S2 * math.sin(roll) * math.cos(pitch) / airspeed


def bank_for_left_acceleration(a_left_m_s2: float, gravity_m_s2: float = GRAVITY_M_S2) -> float:
    """Bank [rad] of a coordinated turn with this horizontal acceleration to the left of the track.

    JSBSim's sign: right wing down is positive.
    """
    return -math.atan(a_left_m_s2 / gravity_m_s2)


# ---------------------------------------------------------------------------------------------
# Gains, targets and report
# ---------------------------------------------------------------------------------------------
