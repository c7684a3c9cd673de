"""The von Karman and Dryden turbulence models: spectra and correlations of a homogeneous, isotropic field.

For one component of intensity sigma and integral length scale L (wavenumber k [rad/m]):

- the one-sided one-dimensional spectra of MIL-F-8785C, longitudinal (the component along the
  separation, e.g. u along the wind) and transverse (v, w along the wind), each integrating to
  sigma^2 over k from 0 to infinity:

  - Dryden: F_long = sigma^2 (2L/pi) / (1 + (Lk)^2),
    F_trans = sigma^2 (L/pi) (1 + 3 (Lk)^2) / (1 + (Lk)^2)^2;
  - von Karman, with a = 1.339: F_long = sigma^2 (2L/pi) / (1 + (aLk)^2)^(5/6),
    F_trans = sigma^2 (L/pi) (1 + 8/3 (aLk)^2) / (1 + (aLk)^2)^(11/6);

- the three-dimensional energy spectrum E(k) of the isotropic field with those one-dimensional
  spectra (E(k) = 1/2 k^3 d/dk (1/k dF_long/dk)), whose integral is 3/2 sigma^2:

  - Dryden: E = 8 sigma^2 L (Lk)^4 / (pi (1 + (Lk)^2)^3);
  - von Karman: E = c sigma^2 aL (aLk)^4 / (1 + (aLk)^2)^(17/6), c = 3 / B(5/2, 1/3);

- the correlation functions of a separation r, longitudinal f(r) and transverse
  g(r) = f + r/2 f':

  - Dryden: f = exp(-r/L), g = exp(-r/L) (1 - r / (2L));
  - von Karman, with x = r / (aL): f = 2^(2/3) / Gamma(1/3) x^(1/3) K_(1/3)(x),
    g = 2^(2/3) / Gamma(1/3) x^(1/3) (K_(1/3)(x) - x/2 K_(2/3)(x)).

All vectorised over `k` or `r`; sigma = 1 unless given.
"""

from __future__ import annotations

import numpy as np
from scipy.special import beta, gamma, kv

__all__ = [
    "VON_KARMAN_A",
    "band_mean_spectra",
    "energy_spectrum",
    "longitudinal_correlation",
    "longitudinal_spectrum",
    "transverse_correlation",
    "transverse_spectrum",
]

#: The von Karman constant a of (aLk): the one that makes L the integral scale of f(r).
VON_KARMAN_A = 1.339
_VK_E = 3.0 / beta(2.5, 1.0 / 3.0)
_VK_F = 2.0 ** (2.0 / 3.0) / gamma(1.0 / 3.0)


def _check(model: str) -> None:
    if model not in ("von_karman", "dryden"):
        raise ValueError(f"turbulence model must be 'von_karman' or 'dryden', not {model!r}")


def longitudinal_spectrum(model: str, k, length_m: float, sigma_m_s: float = 1.0) -> np.ndarray:
    """One-sided 1-D spectrum of the component along the line [m^3/s^2 per rad/m] (module docstring)."""
    _check(model)
    k = np.asarray(k, float)
    scale = sigma_m_s**2 * 2.0 * length_m / np.pi
    if model == "dryden":
        return scale / (1.0 + (length_m * k) ** 2)
    return scale / (1.0 + (VON_KARMAN_A * length_m * k) ** 2) ** (5.0 / 6.0)


def transverse_spectrum(model: str, k, length_m: float, sigma_m_s: float = 1.0) -> np.ndarray:
    """One-sided 1-D spectrum of a component across the line (module docstring)."""
    _check(model)
    k = np.asarray(k, float)
    scale = sigma_m_s**2 * length_m / np.pi
    if model == "dryden":
        x2 = (length_m * k) ** 2
        return scale * (1.0 + 3.0 * x2) / (1.0 + x2) ** 2
    x2 = (VON_KARMAN_A * length_m * k) ** 2
    return scale * (1.0 + 8.0 / 3.0 * x2) / (1.0 + x2) ** (11.0 / 6.0)


def band_mean_spectra(
    model: str, k_low: float, k_high: float, length_m: float, sigma_m_s: float = 1.0
) -> tuple[float, float]:
    """The longitudinal and transverse 1-D spectra averaged over the band [k_low, k_high] [rad/m].

    What a band average of a sampled spectrum estimates (trapezoidal rule on 400 points).
    """
    k = np.linspace(k_low, k_high, 400)
    width = k_high - k_low
    return (
        float(np.trapezoid(longitudinal_spectrum(model, k, length_m, sigma_m_s), k) / width),
        float(np.trapezoid(transverse_spectrum(model, k, length_m, sigma_m_s), k) / width),
    )


def energy_spectrum(model: str, k, length_m: float, sigma_m_s: float = 1.0) -> np.ndarray:
    """The 3-D energy spectrum E(k) [m^3/s^2 per rad/m], integral 3/2 sigma^2 (module docstring)."""
    _check(model)
    k = np.asarray(k, float)
    if model == "dryden":
        x = length_m * k
        return 8.0 * sigma_m_s**2 * length_m * x**4 / (np.pi * (1.0 + x * x) ** 3)
    scale = VON_KARMAN_A * length_m
    x = scale * k
    return _VK_E * sigma_m_s**2 * scale * x**4 / (1.0 + x * x) ** (17.0 / 6.0)


def longitudinal_correlation(model: str, r, length_m: float) -> np.ndarray:
    """f(r): the correlation of the component along the separation r [m] (module docstring)."""
    _check(model)
    r = np.abs(np.asarray(r, float))
    if model == "dryden":
        return np.exp(-r / length_m)
    x = r / (VON_KARMAN_A * length_m)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = _VK_F * x ** (1.0 / 3.0) * kv(1.0 / 3.0, x)
    return np.where(x > 0.0, out, 1.0)


def transverse_correlation(model: str, r, length_m: float) -> np.ndarray:
    """g(r): the correlation of a component across the separation r [m] (module docstring)."""
    _check(model)
    r = np.abs(np.asarray(r, float))
    if model == "dryden":
        return np.exp(-r / length_m) * (1.0 - r / (2.0 * length_m))
    x = r / (VON_KARMAN_A * length_m)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = _VK_F * x ** (1.0 / 3.0) * (kv(1.0 / 3.0, x) - 0.5 * x * kv(2.0 / 3.0, x))
    return np.where(x > 0.0, out, 1.0)
