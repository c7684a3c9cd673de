"""The time grid of one inverse: output times, padding, the spectral tools and the rotating frame on it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cosim.planning.flatness.defaults import PADDING_S
from cosim.planning.flatness.rotating_frame import _Frame
from cosim.planning.flatness.spectral import SpectralDifferentiator


def _time_grid(t_s) -> np.ndarray:
    if isinstance(t_s, tuple):
        t0, t1, dt = t_s
        n = int(round((t1 - t0) / dt))
        return t0 + dt * np.arange(n + 1)
    t = np.asarray(t_s, float)
    if t.ndim != 1 or t.size < 4:
        raise ValueError("t_s must be a 1-D array of at least 4 times or a (t0, t1, dt) tuple")
    d = np.diff(t)
    if np.any(d <= 0) or np.ptp(d) > 1e-6 * d.mean():
        raise ValueError("t_s must be uniformly spaced and increasing")
    return t


def _is_whole_periods(path, t: np.ndarray) -> bool:
    period = getattr(path, "period_s", None)
    if not period:
        return False
    dt = t[1] - t[0]
    span = t.size * dt
    k = round(span / period)
    return k >= 1 and abs(span - k * period) <= 1e-9 * span


def _frame_on_grid(path, t: np.ndarray, spectral: SpectralDifferentiator | None) -> _Frame:
    center = np.asarray(getattr(path, "center_m", np.zeros(2)), float)[:2]
    if path.is_analytic or getattr(path, "periodic", False) or spectral is None:
        return _Frame(path.frame_phase(t, 0), path.frame_phase(t, 1), path.frame_phase(t, 2), center)
    # sampled paths: smooth the polar angle spectrally so the frame is band-limited and consistent
    raw = path.frame_phase(t, 0)
    trend = raw[0] + (raw[-1] - raw[0]) * (t - t[0]) / (t[-1] - t[0])
    rate = (raw[-1] - raw[0]) / (t[-1] - t[0])
    f0, f1, f2 = spectral((raw - trend)[:, None], 0.05)
    return _Frame(trend + f0[:, 0], rate + f1[:, 0], f2[:, 0], center)


@dataclass
class _InverseGrid:
    """The time grid of one inverse: the output times inside a padded grid, with its spectral tools.

    Attributes
    ----------
    t_out : numpy.ndarray, shape (M,)
        The output times.
    t : numpy.ndarray, shape (N,)
        The padded grid (``t_out`` plus ``pad`` samples before and, unless causal, after).
    dt : float
        Sample spacing [s].
    pad : int
        Padding samples before the window.
    periodic : bool
        The grid is whole periods of a periodic path (FFT, no padding).
    spectral : SpectralDifferentiator or None
        The zero-phase differentiator (None for the causal scheme).
    frame : _Frame
        The path's rotating reference frame on the padded grid.
    """

    t_out: np.ndarray
    t: np.ndarray
    dt: float
    pad: int
    periodic: bool
    spectral: SpectralDifferentiator | None
    frame: _Frame

    @property
    def window(self) -> slice:
        """The output times within the padded grid."""
        return slice(self.pad, self.pad + self.t_out.size)


def _inverse_grid(path, t_s, method: str, padding_s: float | None, passband: float) -> _InverseGrid:
    """Output grid, padding (none on whole periods; before only for the causal scheme) and frame."""
    t_out = _time_grid(t_s)
    dt = float(t_out[1] - t_out[0])
    periodic = method == "spectral" and _is_whole_periods(path, t_out)
    if periodic:
        pad = 0
    else:
        pad = int(round((PADDING_S if padding_s is None else padding_s) / dt))
    pad_after = 0 if method == "causal" else pad
    t = t_out[0] + dt * np.arange(-pad, t_out.size + pad_after)
    spectral = SpectralDifferentiator(t.size, dt, periodic, passband) if method == "spectral" else None
    return _InverseGrid(t_out, t, dt, pad, periodic, spectral, _frame_on_grid(path, t, spectral))
