"""The periodic tow-point path: a truncated Fourier series over one period (:class:`FourierOrbit`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass
class FourierOrbit:
    """A periodic tow-point path: ``p(t) = c_0 + sum_k a_k cos(k w s) + b_k sin(k w s)``, s = t - t0.

    Attributes
    ----------
    t0_s : float
        Time origin of the series [s].
    period_s : float
        Period T [s]; w = 2 pi / T.
    coefficients_m : numpy.ndarray, shape (2K + 1, 3)
        Rows ``c_0, a_1, b_1, a_2, b_2, ...`` [m].
    """

    t0_s: float
    period_s: float
    coefficients_m: np.ndarray

    @property
    def harmonics(self) -> int:
        """Number of harmonics K."""
        return (self.coefficients_m.shape[0] - 1) // 2

    @property
    def omega_rad_s(self) -> float:
        """Fundamental frequency 2 pi / T [rad/s]."""
        return 2.0 * math.pi / self.period_s

    def __call__(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity, acceleration at times `t` (k,), each (k, 3) (the ``simulate`` form)."""
        t = np.atleast_1d(np.asarray(t, float))
        return _fourier_eval(self.coefficients_m, self.omega_rad_s, t - self.t0_s)

    def basis(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:func:`fourier_basis` of this series at times `t` (its values and two derivatives)."""
        s = np.atleast_1d(np.asarray(t, float)) - self.t0_s
        return fourier_basis(self.harmonics, self.omega_rad_s, s)

    def resized(self, harmonics: int) -> FourierOrbit:
        """The same series with `harmonics` harmonics (higher ones dropped, missing ones zero)."""
        coef = np.zeros((2 * harmonics + 1, 3))
        keep = min(coef.shape[0], self.coefficients_m.shape[0])
        coef[:keep] = self.coefficients_m[:keep]
        return FourierOrbit(self.t0_s, self.period_s, coef)

    def advanced(self, delay_s: float) -> FourierOrbit:
        """The same path `delay_s` later: ``advanced(d)(t) = self(t + d)``, with the same time origin."""
        coef = self.coefficients_m.copy()
        for k in range(1, self.harmonics + 1):
            c, s = math.cos(k * self.omega_rad_s * delay_s), math.sin(k * self.omega_rad_s * delay_s)
            a, b = self.coefficients_m[2 * k - 1], self.coefficients_m[2 * k]
            coef[2 * k - 1], coef[2 * k] = a * c + b * s, b * c - a * s
        return FourierOrbit(self.t0_s, self.period_s, coef)

    def shifted(self, offset_m: np.ndarray) -> FourierOrbit:
        """The same path moved by `offset_m` (3,): ``shifted(d)(t) = self(t) + d``."""
        coef = self.coefficients_m.copy()
        coef[0] += np.asarray(offset_m, float)
        return FourierOrbit(self.t0_s, self.period_s, coef)

    def to_dict(self) -> dict:
        """JSON-ready form (``from_dict`` reads it back)."""
        return {
            "t0_s": self.t0_s,
            "period_s": self.period_s,
            "harmonics": self.harmonics,
            "coefficients_m": self.coefficients_m.tolist(),
        }

    @classmethod
    def from_dict(cls, data: dict) -> FourierOrbit:
        """The series of a :meth:`to_dict` form."""
        return cls(float(data["t0_s"]), float(data["period_s"]), np.asarray(data["coefficients_m"], float))

    @classmethod
    def from_samples(
        cls, time_s: np.ndarray, positions_m: np.ndarray, period_s: float, harmonics: int
    ) -> FourierOrbit:
        """Least-squares Fourier fit of `harmonics` harmonics to samples of a periodic path.

        Parameters
        ----------
        time_s : numpy.ndarray, shape (N,)
        positions_m : numpy.ndarray, shape (N, 3)
        period_s : float
        harmonics : int
        """
        t = np.asarray(time_s, float)
        basis = fourier_basis(harmonics, 2.0 * math.pi / period_s, t - t[0])[0]
        coef, *_ = np.linalg.lstsq(basis, np.asarray(positions_m, float), rcond=None)
        return cls(float(t[0]), float(period_s), coef)


def fourier_basis(K: int, w: float, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fourier basis (N, 2K+1) and its first and second time derivatives.

    Columns ``1, cos(w s), sin(w s), ..., cos(K w s), sin(K w s)`` at the times `s` (N,) from the
    series' origin; a series' position is ``basis @ coefficients``.
    """
    s = np.asarray(s, float).reshape(-1)
    # every harmonic at once, not one by one (a flight evaluates its path one frame at a time:
    # benchmarks/bench_path_evaluation.py); the same products as harmonic by harmonic, bit for bit
    kw = w * np.arange(1, K + 1)
    angle = np.multiply.outer(s, kw)
    c, sn = np.cos(angle), np.sin(angle)
    B = np.empty((s.size, 2 * K + 1))
    dB = np.empty_like(B)
    ddB = np.empty_like(B)
    B[:, 0], dB[:, 0], ddB[:, 0] = 1.0, 0.0, 0.0
    B[:, 1::2], B[:, 2::2] = c, sn
    dB[:, 1::2], dB[:, 2::2] = -kw * sn, kw * c
    kw2 = -kw * kw
    ddB[:, 1::2], ddB[:, 2::2] = kw2 * c, kw2 * sn
    return B, dB, ddB


def _fourier_eval(coef: np.ndarray, w: float, s: np.ndarray):
    B, dB, ddB = fourier_basis((coef.shape[0] - 1) // 2, w, s)
    return B @ coef, dB @ coef, ddB @ coef
