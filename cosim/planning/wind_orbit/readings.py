"""Readings of a wind orbit: the drogue's deviation from a circle, the orbit's polar form."""

from __future__ import annotations

from typing import Any

import numpy as np

from cosim.planning.circle_fit import fit_circle
from cosim.planning.periodic_state import (
    FourierOrbit,
)


def circle_deviation(drogue_m: np.ndarray, vertical_weight: float = 1.0) -> dict[str, Any]:
    """The drogue's deviation from its best horizontal circle over a record (N, 3).

    The circle is the least-squares circle of the horizontal track (:func:`fit_circle`) at the
    mean altitude; the deviation at a sample is sqrt(radial^2 + w vertical^2).
    """
    fit = fit_circle(drogue_m[:, 0], drogue_m[:, 1])
    radial = np.hypot(drogue_m[:, 0] - fit.center_m[0], drogue_m[:, 1] - fit.center_m[1]) - fit.radius_m
    vertical = drogue_m[:, 2] - drogue_m[:, 2].mean()
    deviation = np.sqrt(radial**2 + vertical_weight * vertical**2)
    return {
        "circle_deviation_rms_m": float(np.sqrt(np.mean(deviation**2))),
        "circle_radius_m": fit.radius_m,
        "circle_center_m": list(fit.center_m),
        "radial_deviation_rms_m": float(np.sqrt(np.mean(radial**2))),
        "vertical_deviation_rms_m": float(np.sqrt(np.mean(vertical**2))),
    }


def polar_reading(orbit: FourierOrbit, samples: int = 720) -> dict[str, list[float]]:
    """Radius, altitude and phase rate of a tow-point path about its mean centre: [min, max] of each."""
    t = orbit.t0_s + np.arange(samples) * orbit.period_s / samples
    p, v, _ = orbit(t)
    rel = p[:, :2] - orbit.coefficients_m[0, :2]
    radius = np.hypot(rel[:, 0], rel[:, 1])
    rate = (rel[:, 0] * v[:, 1] - rel[:, 1] * v[:, 0]) / radius**2
    return {
        "radius_m": [float(radius.min()), float(radius.max())],
        "altitude_m": [float(p[:, 2].min()), float(p[:, 2].max())],
        "phase_rate_rad_s": [float(rate.min()), float(rate.max())],
    }
