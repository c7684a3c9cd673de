"""Towplane orbits for a steady wind: the plain orbits and the optimised orbit that keeps the drogue level.

In a wind that varies with height, a towplane on a plain circle makes the drogue bob: the top of
the cable sees its airspeed modulated once per orbit, and the tow-point-to-drogue distance
changes around the orbit (paper section 4.2; docs/architecture.md section 5). Moving the orbit's centre
moves the drogue with it and changes nothing; what changes the bobbing is the orbit's shape and
timing over a revolution.

Plain orbits (two ways to fly a circle in wind)
    :func:`ground_timed_circle`: constant angular rate over the ground (the paper's prescribed
    kinematics; the airspeed then varies by twice the wind). :func:`airspeed_held_circle`: the
    ground circle flown at a constant airspeed (what a pilot or the autopilot's orbit mode does;
    the angular rate varies, the period is longer than 2 pi R / V). Both are returned as
    :class:`cosim.planning.periodic_state.FourierOrbit` paths.

The optimised orbit (:func:`optimise_wind_orbit`)
    A periodic tow-point path over the period T, the Cartesian Fourier series of
    :class:`~cosim.planning.periodic_state.FourierOrbit` with K harmonics in east, north and up
    (radius, altitude and phase-rate variations up to harmonic K - 1 are combinations of these;
    :func:`polar_reading` gives them back). Its coefficients are chosen through the forward cable
    model: the objective is evaluated on the *periodic steady state* of the cable under the path
    (:mod:`cosim.planning.periodic_state`), and its gradient is the reduced Jacobian
    ``D_c - D_x (P_x - I)^-1 P_c`` of the drogue with respect to the coefficients, the periodic
    state eliminated. Objectives:

    - ``"excursion"``: the drogue's peak-to-peak altitude over the period, minimised in epigraph
      form (bounds u >= z_k >= l at every sample, minimise u - l: smooth for SLSQP);
    - ``"circle"``: the mean square distance of the drogue from a horizontal circle whose centre,
      radius and altitude are free, with the vertical part weighted by ``vertical_weight``.

    Constraints: every check of :func:`cosim.planning.limits.check_limits` (bank, airspeed band,
    load factor, lift coefficient, dV/dt, climb rate, thrust up to full throttle and down to
    idle, led by the engine's lags when the limits give them) at every sample, with the tow
    force of the periodic state; their gradients by finite differences of the point-mass check
    with the tow force moved along its reduced Jacobian. The optimiser is SLSQP
    (:func:`scipy.optimize.minimize`) with these exact-model gradients. Free coefficients: all
    but the horizontal mean (translation invariance), the mean altitude (the towplane's altitude
    is given; left free, the optimiser lowers the whole orbit into weaker wind, the drogue below
    the ground) and the sine term of the east first harmonic (the time origin: a time shift of
    a periodic path changes nothing).

    The optimum is verified independently on a fine grid: one period at T / ``fine_steps`` from
    its periodic state, every limit checked by :func:`~cosim.planning.limits.check_limits`; the
    report lists the active limits (those within ``active_tolerance`` of their bound).

Modules: :mod:`~cosim.planning.wind_orbit.plain_orbits`, the optimiser
(:mod:`~cosim.planning.wind_orbit.optimiser`) and its :mod:`~cosim.planning.wind_orbit.result`,
the :mod:`~cosim.planning.wind_orbit.limit_checks`, the :mod:`~cosim.planning.wind_orbit.readings`
and the :mod:`~cosim.planning.wind_orbit.switched` orbit.
"""

from __future__ import annotations

from cosim.planning.wind_orbit.limit_checks import fine_check, limit_margins
from cosim.planning.wind_orbit.optimiser import (
    ALTITUDE_BOUND_SCALE_M,
    MARGIN_FD_STEP_M,
    OBJECTIVES,
    evaluate_wind_orbit,
    optimise_wind_orbit,
)
from cosim.planning.wind_orbit.plain_orbits import (
    CircleGeometry,
    airspeed_held_circle,
    airspeed_phase_rate,
    ground_timed_circle,
)
from cosim.planning.wind_orbit.readings import circle_deviation, polar_reading
from cosim.planning.wind_orbit.result import WindOrbit
from cosim.planning.wind_orbit.switched import SwitchedOrbit

__all__ = [
    "ALTITUDE_BOUND_SCALE_M",
    "MARGIN_FD_STEP_M",
    "OBJECTIVES",
    "CircleGeometry",
    "SwitchedOrbit",
    "WindOrbit",
    "airspeed_held_circle",
    "airspeed_phase_rate",
    "circle_deviation",
    "evaluate_wind_orbit",
    "fine_check",
    "ground_timed_circle",
    "limit_margins",
    "optimise_wind_orbit",
    "polar_reading",
]
