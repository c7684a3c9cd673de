"""The quintic Hermite tow-point motion (cosim.planning.flatness.HermiteTrajectory) against closed forms.

A replay or a flight asks for one time per step, a report for a whole grid; the interpolant takes a
scalar path for the first, and the two must give the same numbers.
"""

from __future__ import annotations

import numpy as np
import pytest

from cosim.planning.flatness import HermiteTrajectory


def _quintic(t: np.ndarray, coef: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A polynomial of degree 5 per axis (coef (6, 3), lowest power first) and its two derivatives."""
    powers = np.arange(6)
    p = np.stack([t**k for k in powers], axis=1) @ coef
    v = np.stack([k * t ** max(k - 1, 0) for k in powers], axis=1) @ coef
    a = np.stack([k * (k - 1) * t ** max(k - 2, 0) for k in powers], axis=1) @ coef
    return p, v, a


def test_a_quintic_polynomial_is_reproduced_exactly_between_uneven_samples():
    """Six conditions per interval fix a quintic: the interpolant is the polynomial itself."""
    rng = np.random.default_rng(11)
    coef = rng.standard_normal((6, 3)) * np.array([[1.0], [1.0], [0.3], [0.05], [0.01], [0.001]])
    samples = np.sort(np.concatenate([[0.0, 10.0], rng.uniform(0.0, 10.0, 9)]))
    motion = HermiteTrajectory(samples, *_quintic(samples, coef))
    t = rng.uniform(0.0, 10.0, 200)
    for got, want in zip(motion(t), _quintic(t, coef), strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)
    for ti in t[:20]:
        for got, want in zip(motion(np.array([ti])), _quintic(np.array([ti]), coef), strict=True):
            np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("period_s", [None, 55.0])
def test_one_time_at_a_time_equals_the_whole_grid_bit_for_bit(period_s):
    """The scalar path (one time) and the array path (many) give identical numbers, wrap included."""
    rng = np.random.default_rng(5)
    samples = np.sort(rng.uniform(0.0, 50.0, 40))
    motion = HermiteTrajectory(samples, *(rng.standard_normal((40, 3)) * 30.0 for _ in range(3)),
                               period_s=period_s)  # fmt: skip
    t = rng.uniform(-5.0, 120.0, 100)  # before, inside and after the samples (or wrapped)
    whole = motion(t)
    for i, ti in enumerate(t):
        for grid, one in zip(whole, motion(np.array([ti])), strict=True):
            assert one.shape == (1, 3)
            np.testing.assert_array_equal(one[0], grid[i])
