"""The cable's fastest rates and the one rule for its stable RK4 sub-step.

The explicit RK4 of :mod:`cosim.physics.cable.kernels` is stable while omega h stays below
:data:`RK4_STABILITY_FRACTION`, with omega the cable's fastest rate: the largest link cut-off
2 sqrt(tau/(m l)) (the chain's fastest transverse mode, docs/architecture.md section 5), the drag rate or
twice the Baumgarte frequency. Like :mod:`.forces`, the functions are registered with numba:
compiled into compiled callers, plain Python when called from Python.

numba's on-disk cache of a compiled caller is keyed on the caller's own file only: after editing
this module, delete the cached kernels (``find cosim -name '*.nb[ic]' -delete``) or they keep the
old arithmetic while the reference path runs the new.
"""

from __future__ import annotations

import math

import numpy as np
from numba.extending import register_jitable

#: Largest RK4 step as a fraction of the fastest cable time constant (omega*dt <= this).
RK4_STABILITY_FRACTION = 1.5


@register_jitable
def link_cutoff_rad_s(tension_N, mass_kg, link_length_m):
    """Cut-off frequency 2 sqrt(tau / (m l)) of a link [rad/s] (scalars or numpy arrays).

    Parameters
    ----------
    tension_N : float or numpy.ndarray
        Link tension tau >= 0 [N].
    mass_kg : float or numpy.ndarray
        The mass m it pulls on [kg].
    link_length_m : float
        Link length l [m].
    """
    return 2.0 * np.sqrt(tension_N / (mass_kg * link_length_m))


@register_jitable
def fastest_rate_rad_s(
    tensions_N: np.ndarray,
    masses_kg: np.ndarray,
    link_length_m: float,
    drag_rate_rad_s: float,
    baumgarte_omega_rad_s: float,
) -> float:
    """The cable's fastest rate: the largest link cut-off, the drag rate or twice the Baumgarte frequency.

    Parameters
    ----------
    tensions_N : numpy.ndarray, shape (n,)
        Link tensions (their magnitude is used) [N].
    masses_kg : numpy.ndarray, shape (n,)
        Node masses [kg].
    link_length_m : float
        Link length [m].
    drag_rate_rad_s : float
        The largest drag rate of the nodes [1/s].
    baumgarte_omega_rad_s : float
        Baumgarte stabilisation frequency [rad/s].

    Returns
    -------
    float
        [rad/s]; NaN tensions are ignored.
    """
    rate = max(drag_rate_rad_s, 2.0 * baumgarte_omega_rad_s)
    for j in range(tensions_N.shape[0]):
        w = link_cutoff_rad_s(abs(tensions_N[j]), masses_kg[j], link_length_m)
        if w > rate:
            rate = w
    return rate


@register_jitable
def substeps(dt_s: float, rate_rad_s: float) -> int:
    """Number of equal RK4 sub-steps that makes a step of `dt_s` stable at the rate `rate_rad_s`.

    Parameters
    ----------
    dt_s : float
        The step to cover [s].
    rate_rad_s : float
        The cable's fastest rate (:func:`fastest_rate_rad_s`) [rad/s].

    Returns
    -------
    int
        max(1, ceil(dt rate / :data:`RK4_STABILITY_FRACTION`)).
    """
    return max(1, math.ceil(dt_s * rate_rad_s / RK4_STABILITY_FRACTION))


def stable_step_s(rate_rad_s: float) -> float:
    """The largest stable RK4 step at the rate `rate_rad_s` [s] (the inverse of :func:`substeps`)."""
    return RK4_STABILITY_FRACTION / max(rate_rad_s, 1e-12)
