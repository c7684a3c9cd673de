"""Zero-phase, band-limited derivatives of whole sampled histories, and the paper's causal scheme."""

from __future__ import annotations

import math

import numpy as np


def _taper(omega: np.ndarray, cutoff: float, passband: float = 0.5) -> np.ndarray:
    """Zero-phase low-pass: 1 below `passband` * cutoff, raised-cosine roll-off to 0 at the cut-off."""
    lo = passband * cutoff
    h = np.ones_like(omega)
    mid = (omega > lo) & (omega < cutoff)
    h[mid] = 0.5 * (1.0 + np.cos(math.pi * (omega[mid] - lo) / (cutoff - lo)))
    h[omega >= cutoff] = 0.0
    return h


class SpectralDifferentiator:
    """Zero-phase derivatives of whole sampled histories.

    Parameters
    ----------
    samples : int
        Number of samples N.
    dt_s : float
        Sample spacing [s].
    periodic : bool
        True: the history is one or more whole periods (FFT). False: cosine transform, i.e. the
        FFT of the even extension of length 2N - 2 (smooth if the history's ends are flat).
    """

    def __init__(self, samples: int, dt_s: float, periodic: bool, passband: float = 0.5):
        self.passband = passband
        self.samples = samples
        self.dt_s = dt_s
        self.periodic = periodic
        self.length = samples if periodic else 2 * samples - 2
        self.omega = 2.0 * math.pi * np.fft.rfftfreq(self.length, dt_s)
        self.nyquist_rad_s = math.pi / dt_s
        self.transforms = 0

    def __call__(
        self, x: np.ndarray, cutoff_rad_s: float | None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Filtered history and its first two derivatives, each shaped like `x` (N, c)."""
        ext = x if self.periodic else np.concatenate([x, x[-2:0:-1]], axis=0)
        X = np.fft.rfft(ext, axis=0)
        self.transforms += 1
        w = self.omega
        h = np.ones_like(w) if cutoff_rad_s is None else _taper(w, cutoff_rad_s, self.passband)
        if self.length % 2 == 0:
            h = h.copy()
            h[-1] = 0.0  # the Nyquist term has no consistent derivative
        X *= h[:, None]
        n, m = self.length, self.samples
        out0 = np.fft.irfft(X, n, axis=0)[:m]
        out1 = np.fft.irfft(X * (1j * w)[:, None], n, axis=0)[:m]
        out2 = np.fft.irfft(X * (-(w * w))[:, None], n, axis=0)[:m]
        return out0, out1, out2


def _causal_derivatives(x: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The paper's scheme: velocity and acceleration from the last two stored values."""
    v = np.empty_like(x)
    a = np.empty_like(x)
    v[1:] = (x[1:] - x[:-1]) / dt
    v[0] = v[1]
    a[2:] = (x[2:] - 2.0 * x[1:-1] + x[:-2]) / dt**2
    a[:2] = a[2]
    return v, a
