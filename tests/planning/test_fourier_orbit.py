"""The Fourier tow-point path (cosim.planning.periodic_state.FourierOrbit) against closed forms.

A flight evaluates its path one frame at a time and the planners on whole grids: both go through
the same basis, whose derivatives must be those of the series.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.planning.periodic_state import FourierOrbit
from cosim.planning.periodic_state.fourier_orbit import fourier_basis


def test_a_first_harmonic_circle_has_the_circle_s_speed_and_centripetal_acceleration():
    radius, period, altitude = 178.25, 32.0, 2500.0
    w = 2.0 * math.pi / period
    coef = np.zeros((3, 3))
    coef[0, 2], coef[1, 0], coef[2, 1] = altitude, radius, radius  # x = R cos, y = R sin
    t = np.linspace(-5.0, 40.0, 91)
    p, v, a = FourierOrbit(0.0, period, coef)(t)
    np.testing.assert_allclose(np.hypot(p[:, 0], p[:, 1]), radius, rtol=1e-13)
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), radius * w, rtol=1e-13)
    np.testing.assert_allclose(a[:, :2], -(w**2) * p[:, :2], rtol=1e-12, atol=1e-12)
    assert np.all(p[:, 2] == altitude) and np.all(v[:, 2] == 0.0) and np.all(a[:, 2] == 0.0)


@pytest.mark.parametrize("harmonics", [1, 3, 8])
def test_the_basis_derivatives_are_the_series_derivatives(harmonics):
    """Central differences of the values give the first derivative, of the first the second."""
    rng = np.random.default_rng(harmonics)
    w, h = 2.0 * math.pi / 40.0, 1e-4
    s = rng.uniform(-50.0, 50.0, 17)
    B, dB, ddB = fourier_basis(harmonics, w, s)
    Bp, dBp, _ = fourier_basis(harmonics, w, s + h)
    Bm, dBm, _ = fourier_basis(harmonics, w, s - h)
    scale = (harmonics * w) ** 2
    np.testing.assert_allclose((Bp - Bm) / (2 * h), dB, atol=1e-7 * harmonics * w)
    np.testing.assert_allclose((dBp - dBm) / (2 * h), ddB, atol=1e-7 * scale)
    assert np.all(B[:, 0] == 1.0) and np.all(dB[:, 0] == 0.0) and np.all(ddB[:, 0] == 0.0)


def test_one_time_at_a_time_equals_the_whole_grid_to_round_off():
    """The frame-by-frame evaluation of a flight and the planner's grid agree to round-off.

    Not bit for bit: the product with the coefficients of one row and of many may sum in another
    order (BLAS).
    """
    rng = np.random.default_rng(7)
    orbit = FourierOrbit(3.5, 31.7, rng.standard_normal((9, 3)) * 50.0)
    t = np.linspace(0.0, 100.0, 23)
    grid = orbit(t)
    for i, ti in enumerate(t):
        for whole, one in zip(grid, orbit(np.array([ti])), strict=True):
            np.testing.assert_allclose(one[0], whole[i], rtol=1e-13, atol=1e-9)
