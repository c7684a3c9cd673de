"""The towplane limits of a constant orbit (``cosim run`` on a circle or orbit, ``--drogue-radius``).

A constant orbit is flown at a constant airspeed V on the circle of radius R about its centre,
optionally tilted (altitude z0 + A cos(theta - theta_A)). In calm air the ground speed is V. In a
steady wind w the ground speed along the unit tangent e is the one whose air-relative speed is V:
V_g = e.w + sqrt(V^2 - |w|^2 + (e.w)^2). One revolution is sampled in the orbit phase theta, with
dt = R dtheta / V_g, and its position, velocity and acceleration are checked by
:func:`cosim.planning.limits.check_limits`, with the tow force of the relative equilibrium
turning with the towplane.
"""

from __future__ import annotations

import math

import numpy as np

from cosim.physics.atmosphere import Atmosphere, WindField
from cosim.physics.equilibrium import RelativeEquilibrium
from cosim.planning.ground_speed import ground_speed
from cosim.planning.limits import Limits, LimitsReport, TowplaneModel, check_limits

#: Samples per revolution.
ORBIT_SAMPLES = 720


def tow_force(
    tow_position_m: np.ndarray, first_node_m: np.ndarray, tension_N: float | np.ndarray
) -> np.ndarray:
    """The cable's pull on the towplane, -tau_1 t_1: the top link's tension along it, towards node 1.

    Positions (3,) or (k, 3) [m] and tensions scalar or (k,) [N]; the result has the positions' shape.
    """
    down = np.asarray(first_node_m, float) - np.asarray(tow_position_m, float)
    tension = np.asarray(tension_N, float)
    if down.ndim > 1:
        return tension.reshape(-1, 1) * down / np.linalg.norm(down, axis=-1, keepdims=True)
    return tension * down / np.linalg.norm(down)


def equilibrium_tow_force(equilibrium: RelativeEquilibrium) -> np.ndarray:
    """The force of the equilibrium cable on the towplane in the solution's frame [N].

    -tau_1 t_1, and with the split lumping the half of link 1 that the tow point carries
    (:attr:`cosim.physics.equilibrium.RelativeEquilibrium.tow_force_N`).
    """
    return np.array(equilibrium.tow_force_N, float)


def orbit_limits(
    equilibrium: RelativeEquilibrium,
    *,
    radius_m: float,
    airspeed_m_s: float,
    altitude_m: float,
    direction: int,
    limits: Limits,
    tilt_amplitude_m: float = 0.0,
    tilt_phase_rad: float = 0.0,
    wind: WindField | None = None,
    atmosphere: Atmosphere | None = None,
    aircraft: TowplaneModel | None = None,
) -> LimitsReport:
    """Check one revolution of a constant orbit against the towplane's limits (module docstring).

    Parameters
    ----------
    equilibrium : RelativeEquilibrium
        The cable's equilibrium on this orbit (its tow force is used, turning with the towplane).
    radius_m, airspeed_m_s, altitude_m : float
        The orbit's radius [m], airspeed [m/s] and mean altitude [m].
    direction : int
        +1 counter-clockwise seen from above, -1 clockwise.
    limits : Limits
        The towplane's limits.
    tilt_amplitude_m, tilt_phase_rad : float
        The tilt A and the phase theta_A of the highest point.
    wind : WindField, optional
        Steady wind (calm by default).
    atmosphere : Atmosphere, optional
    aircraft : TowplaneModel, optional
        The point-mass towplane (default the project's).

    Returns
    -------
    LimitsReport
        Times from 0 over one revolution. If the wind is as fast as the airspeed the orbit
        cannot be flown: every sample is then NaN and every limit reported violated.
    """
    theta = np.linspace(0.0, 2 * math.pi, ORBIT_SAMPLES, endpoint=False)
    c, s = np.cos(theta), np.sin(theta)
    radial = np.stack([c, s, np.zeros_like(c)], axis=1)
    tangent = direction * np.stack([-s, c, np.zeros_like(c)], axis=1)
    heights = altitude_m + tilt_amplitude_m * np.cos(theta - tilt_phase_rad)
    if wind is None or wind.is_calm:
        ground = np.full_like(theta, airspeed_m_s)
    else:
        w = wind.velocity(heights)
        along = np.einsum("ij,ij->i", tangent, w)
        ground = ground_speed(airspeed_m_s, along, np.einsum("ij,ij->i", w, w))
        with np.errstate(invalid="ignore"):
            ground = np.where(ground > 0, ground, np.nan)
    rate = ground / radius_m  # |dtheta/dt|
    step = 2 * math.pi / ORBIT_SAMPLES
    time_s = np.concatenate([[0.0], np.cumsum(step / rate[:-1])])
    # d(ground)/dtheta by the periodic central difference, then d/dt = rate d/dtheta
    dground = (np.roll(ground, -1) - np.roll(ground, 1)) / (2 * step)
    phase = theta - tilt_phase_rad
    position = radius_m * radial + np.stack([np.zeros_like(c), np.zeros_like(c), heights], axis=1)
    velocity = ground[:, None] * tangent
    velocity[:, 2] = -tilt_amplitude_m * np.sin(phase) * direction * rate
    acceleration = -(ground**2 / radius_m)[:, None] * radial + (rate * dground)[:, None] * tangent
    acceleration[:, 2] = -tilt_amplitude_m * (
        np.cos(phase) * rate**2 + np.sin(phase) * rate * dground / radius_m
    )
    force0 = equilibrium_tow_force(equilibrium)
    top = equilibrium.top_position_m
    angle = theta - math.atan2(top[1], top[0])  # the rigid cable turned from its tow point to theta
    ca, sa = np.cos(angle), np.sin(angle)
    force = np.stack([ca * force0[0] - sa * force0[1], sa * force0[0] + ca * force0[1],
                      np.full_like(ca, force0[2])], axis=1)  # fmt: skip
    return check_limits(
        time_s, position, velocity, acceleration, force, limits=limits, wind=wind, atmosphere=atmosphere,
        aircraft=aircraft,
    )
