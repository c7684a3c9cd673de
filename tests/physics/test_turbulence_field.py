"""The turbulence field against the analytic models (MIL-F-8785C / MIL-HDBK-1797), never its own output.

For a fixed seed (0) the sampled field's variance is within 5 % of sigma^2, its one-dimensional
spectra within 15 % of the von Karman or Dryden formulas averaged over each third of a decade from
0.3/L to 30/L, and its correlation over the cable's length (2250 m) follows the models' f(r) and
g(r). The 1-D spectra are periodograms (Hann) of the field sampled along lines in many directions
(the field is isotropic: each line's spectrum has the same expectation), coarse and long for the
lower decade, fine for the upper one.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import periodogram

from cosim.physics.turbulence import TurbulenceField, TurbulenceScales, TurbulenceSpec, mil_scales
from cosim.physics.turbulence.spectra import (
    band_mean_spectra,
    longitudinal_correlation,
    transverse_correlation,
)

L_VK = 762.0  # 2500 ft, the von Karman scale above 2000 ft
L_DRYDEN = 533.4  # 1750 ft
SIGMA = 3.0
SEED = 0


def _field(model: str, length: float, seed: int = SEED) -> TurbulenceField:
    return TurbulenceField(model, TurbulenceScales(SIGMA, SIGMA, length, length), seed)


def _directions(count: int, rng: np.random.Generator) -> np.ndarray:
    d = rng.normal(size=(count, 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def _normals(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    helper = np.array([0.0, 0.0, 1.0]) if abs(d[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = np.cross(d, helper)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(d, e1)


def _line_spectra(field: TurbulenceField, dx: float, lines: int, rng: np.random.Generator, points: int = 4096):  # noqa: E501
    """Periodograms along `lines` random lines: wavenumbers, longitudinal and transverse spectra (means)."""
    s = np.arange(points) * dx
    along, across = 0.0, 0.0
    for d in _directions(lines, rng):
        u = field.velocity(rng.uniform(-1e6, 1e6, 3) + s[:, None] * d)
        e1, e2 = _normals(d)
        k, p_l = periodogram(u @ d, fs=2 * np.pi / dx, window="hann", detrend=False)
        _, p_t = periodogram(np.column_stack([u @ e1, u @ e2]), fs=2 * np.pi / dx, window="hann",
                             axis=0, detrend=False)  # fmt: skip
        along = along + p_l / lines
        across = across + p_t.mean(axis=1) / lines
    return k, along, across


def test_mil_scales_follow_the_specification() -> None:
    """Above 2000 ft the chart's sigma and L = 2500 / 1750 ft; below 1000 ft the low-altitude forms."""
    high = mil_scales("von_karman", "moderate", 2500.0)  # 8202 ft: between 7500 ft (10.1) and 15000 ft (8.0)
    assert high.sigma_horizontal_m_s == pytest.approx((10.1 - 2.1 * 702.1 / 7500.0) * 0.3048, rel=1e-3)
    assert high.length_horizontal_m == pytest.approx(762.0) and high.isotropic
    assert mil_scales("dryden", "severe", 2500.0).length_vertical_m == pytest.approx(533.4)
    low = mil_scales("dryden", "light", 100.0)  # 328 ft: W20 = 15 kn
    h = 100.0 / 0.3048
    assert low.sigma_vertical_m_s == pytest.approx(1.5 * 0.514444, rel=1e-6)
    assert low.sigma_horizontal_m_s == pytest.approx(1.5 * 0.514444 / (0.177 + 0.000823 * h) ** 0.4, rel=1e-6)
    assert low.length_vertical_m == pytest.approx(100.0)
    assert low.length_horizontal_m == pytest.approx(100.0 / (0.177 + 0.000823 * h) ** 1.2, rel=1e-6)
    spec = TurbulenceSpec("von_karman", "moderate", sigma_m_s=1.0, length_scale_m=300.0)
    assert spec.scales(100.0) == TurbulenceScales(1.0, 1.0, 300.0, 300.0)


@pytest.mark.parametrize(("model", "length"), [("von_karman", L_VK), ("dryden", L_DRYDEN)])
def test_variance_within_five_percent(model: str, length: float) -> None:
    field = _field(model, length)
    points = np.random.default_rng(1).uniform(-5e5, 5e5, (100_000, 3))
    variance = field.velocity(points).var(axis=0)
    np.testing.assert_allclose(variance / SIGMA**2, 1.0, atol=0.05)
    assert field.resolved_fraction > 0.97


@pytest.mark.parametrize(("model", "length"), [("von_karman", L_VK), ("dryden", L_DRYDEN)])
def test_spectra_within_fifteen_percent_per_third_decade(model: str, length: float) -> None:
    rng = np.random.default_rng(7)
    field = _field(model, length)
    coarse = _line_spectra(field, length / 8.0, 32, rng)  # the lower decade, lines of 512 L
    fine = _line_spectra(field, length / 64.0, 16, rng)  # the upper decade
    edges = 0.3 / length * 10.0 ** (np.arange(7) / 3.0)
    for i, (a, b) in enumerate(zip(edges[:-1], edges[1:], strict=True)):
        k, along, across = coarse if i < 3 else fine
        band = (k >= a) & (k < b)
        model_l, model_t = band_mean_spectra(model, a, b, length, SIGMA)
        assert along[band].mean() / model_l == pytest.approx(1.0, abs=0.15), (i, "longitudinal")
        assert across[band].mean() / model_t == pytest.approx(1.0, abs=0.15), (i, "transverse")


@pytest.mark.parametrize(("model", "length"), [("von_karman", L_VK), ("dryden", L_DRYDEN)])
def test_correlation_over_the_cable_length(model: str, length: float) -> None:
    """Vertical separations 0..2250 m: u (across) follows g(r), w (along) follows f(r), within 0.12.

    The field's finite set of long modes (a few hundred below k L = 5) leaves its correlation up to
    about 0.1 off the model's at kilometre separations; the estimate from 8000 points adds about 0.01.
    """
    field = _field(model, length)
    rng = np.random.default_rng(5)
    base = np.column_stack([rng.uniform(-3e5, 3e5, (8000, 2)), np.full(8000, 2500.0)])
    separations = np.linspace(0.0, 2250.0, 10)
    u0 = field.velocity(base)
    for r in separations:
        u1 = field.velocity(base - [0.0, 0.0, r])
        rho_across = np.mean(u0[:, :2] * u1[:, :2]) / SIGMA**2
        rho_along = np.mean(u0[:, 2] * u1[:, 2]) / SIGMA**2
        assert rho_across == pytest.approx(float(transverse_correlation(model, r, length)), abs=0.12), r
        assert rho_along == pytest.approx(float(longitudinal_correlation(model, r, length)), abs=0.12), r


def test_same_seed_same_field_other_seed_other_field() -> None:
    points = np.random.default_rng(2).uniform(-1e4, 1e4, (50, 3))
    a = _field("von_karman", L_VK, 11).velocity(points, 3.0)
    assert np.array_equal(a, _field("von_karman", L_VK, 11).velocity(points, 3.0))
    b = _field("von_karman", L_VK, 12).velocity(points, 3.0)
    assert np.corrcoef(a.ravel(), b.ravel())[0, 1] < 0.5


def test_frozen_field_is_carried_by_the_mean_wind() -> None:
    field = TurbulenceField("dryden", TurbulenceScales(1.0, 1.0, 500.0, 500.0), 3, (8.0, -2.0, 0.0))
    p = np.array([100.0, 50.0, 2000.0])
    assert np.allclose(field.velocity(p + [80.0, -20.0, 0.0], 10.0), field.velocity(p, 0.0), atol=1e-12)


def test_low_altitude_field_has_each_components_intensity() -> None:
    spec = TurbulenceSpec("dryden", "moderate", seed=4)
    scales = spec.scales(150.0)
    assert not scales.isotropic
    field = TurbulenceField.from_spec(spec, 150.0)
    u = field.velocity(np.random.default_rng(3).uniform(-5e5, 5e5, (60_000, 3)))
    sd = u.std(axis=0)
    np.testing.assert_allclose(sd[:2] / scales.sigma_horizontal_m_s, 1.0, atol=0.06)
    assert sd[2] / scales.sigma_vertical_m_s == pytest.approx(1.0, abs=0.06)
