"""The towplane's normalized control commands, and the scalar clip both the wrapper and the autopilot use."""

from __future__ import annotations

from dataclasses import dataclass

from numba.extending import register_jitable


@dataclass(frozen=True)
class Controls:
    """Normalized control commands.

    Parameters
    ----------
    throttle : float
        0 (idle) .. 1 (full).
    elevator : float
        -1 .. 1, positive = trailing edge down (nose down); full scale 25 deg.
    aileron : float
        -1 .. 1, positive rolls right (right wing down); full scale 20 deg.
    rudder : float
        -1 .. 1, positive = trailing edge left (nose left); full scale 25 deg.
    """

    throttle: float = 0.6
    elevator: float = 0.0
    aileron: float = 0.0
    rudder: float = 0.0


@register_jitable
def clip(value: float, lower: float, upper: float) -> float:
    """`value` clipped to [lower, upper], as a float (cheaper than numpy on scalars, called at 120 Hz).

    Parameters
    ----------
    value : float
    lower, upper : float
        The bounds, ``lower <= upper``.

    Returns
    -------
    float
        `lower` below the range, `upper` above it, else ``float(value)``.
    """
    return lower if value < lower else upper if value > upper else float(value)
