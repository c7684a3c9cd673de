"""Drogue circles and transitions between the relative equilibria of a cable model."""

from __future__ import annotations

import math

import numpy as np

from cosim.physics.equilibrium import lumped_from_drogue
from cosim.planning.paths.blends import Blend, ErfBlend
from cosim.planning.paths.circles import Circle, CircleTransition


def equilibrium_at_airspeed(
    model,
    drogue_radius_m: float,
    airspeed_m_s: float,
    towplane_altitude_m: float,
    *,
    omega_bracket_rad_s: tuple[float, float] = (0.02, 1.5),
):
    """The lumped relative equilibrium with a given drogue radius whose tow point flies at `airspeed_m_s`.

    Solves omega * R_t(drogue_radius, omega) = V for omega (Brent's method on
    :func:`cosim.physics.equilibrium.lumped_from_drogue`), taking the slowest rotation in the bracket
    whose airspeed matches.

    Parameters
    ----------
    model : CableModel
        Calm-wind cable model.
    drogue_radius_m, airspeed_m_s, towplane_altitude_m : float
        Drogue circle radius [m], tow-point speed [m/s], tow-point altitude [m].
    omega_bracket_rad_s : tuple of float
        Rates scanned for the first sign change.

    Returns
    -------
    RelativeEquilibrium
    """
    from scipy.optimize import brentq

    def speed_error(w: float) -> float:
        try:
            eq = lumped_from_drogue(model, drogue_radius_m, w, towplane_altitude_m)
        except ValueError:
            return math.nan
        return eq.towplane_airspeed_m_s - airspeed_m_s

    grid = np.geomspace(*omega_bracket_rad_s, 60)
    vals = [speed_error(w) for w in grid]
    for k in range(len(grid) - 1):
        a, b = vals[k], vals[k + 1]
        if math.isfinite(a) and math.isfinite(b) and a * b <= 0:
            w = brentq(speed_error, grid[k], grid[k + 1], xtol=1e-14, rtol=1e-14)
            return lumped_from_drogue(model, drogue_radius_m, w, towplane_altitude_m)
    raise ValueError(
        f"no relative equilibrium with drogue radius {drogue_radius_m} m at airspeed {airspeed_m_s} m/s"
    )


def equilibrium_circle(eq, *, phase_rad: float = 0.0, direction: int = 1) -> Circle:
    """The drogue circle of a relative equilibrium (period, radius, drogue altitude)."""
    return Circle(
        radius_m=eq.drogue_radius_m,
        period_s=abs(eq.period_s),
        altitude_m=eq.drogue_altitude_m,
        phase_rad=phase_rad,
        direction=direction,
    )


def equilibrium_transition(
    model,
    airspeed_m_s: float,
    start_drogue_radius_m: float,
    end_drogue_radius_m: float,
    t_begin_s: float,
    duration_s: float,
    blend: Blend | None = None,
    *,
    towplane_altitude_m: float = 2500.0,
    phase_rad: float = 0.0,
) -> CircleTransition:
    """A transition between the drogue circles of two relative equilibria at one towplane airspeed.

    Both end states (drogue radius, period, drogue altitude) come from
    :func:`equilibrium_at_airspeed`; radius, rate and altitude are blended together.

    Parameters
    ----------
    model : CableModel
        Calm-wind cable model.
    airspeed_m_s : float
        Towplane speed at both ends [m/s].
    start_drogue_radius_m, end_drogue_radius_m : float
        Drogue radii of the two equilibria [m].
    t_begin_s, duration_s : float
        The blend's start and length [s].
    blend : Blend, optional
        Default :class:`ErfBlend`.
    towplane_altitude_m : float
        Tow-point altitude of both equilibria [m].
    phase_rad : float
        Drogue angle at t = 0 on the start circle [rad].
    """
    e0 = equilibrium_at_airspeed(model, start_drogue_radius_m, airspeed_m_s, towplane_altitude_m)
    e1 = equilibrium_at_airspeed(model, end_drogue_radius_m, airspeed_m_s, towplane_altitude_m)
    path = CircleTransition(
        equilibrium_circle(e0, phase_rad=phase_rad),
        equilibrium_circle(e1),
        t_begin_s,
        duration_s,
        blend or ErfBlend(),
    )
    path.start_equilibrium = e0
    path.end_equilibrium = e1
    return path
