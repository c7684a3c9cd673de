"""A drogue path from samples: the derivatives of its interpolant (:class:`SampledPath`)."""

from __future__ import annotations

import math

import numpy as np

from cosim.planning.paths.drogue_path import DroguePath


class SampledPath(DroguePath):
    """A path through samples: a smoothing (or interpolating) spline, or a periodic Fourier series.

    Parameters
    ----------
    time_s : array_like, shape (k,)
        Sample times, increasing (uniform for ``periodic=True``).
    positions_m : array_like, shape (k, 3)
        Samples.
    periodic : bool
        Treat the samples as whole periods of a periodic path (the sample after the last is the
        first): trigonometric interpolation, exact derivatives of the interpolant, no ends.
    smoothing : float, optional
        Spline smoothing (scipy ``make_splrep`` s, the sum of squared residuals allowed per
        component); 0 or None interpolates. Ignored for periodic paths.
    cutoff_rad_s : float, optional
        Periodic only: drop Fourier terms above this frequency (a zero-phase low-pass).
    degree : int
        Spline degree (5: derivatives up to 4 are continuous).
    center_m : tuple of float
        Centre of the reference rotating frame.

    Notes
    -----
    Outside [t_start, t_end] a non-periodic path continues as a steady orbit: the end point
    turned about the centre at the end's angular rate (continuous, with a kink in the velocity
    unless the end is itself steady). The flatness inverse discards that padding.
    """

    def __init__(
        self,
        time_s,
        positions_m,
        *,
        periodic: bool = False,
        smoothing: float | None = None,
        cutoff_rad_s: float | None = None,
        degree: int = 5,
        center_m: tuple[float, float] = (0.0, 0.0),
    ):
        t = np.asarray(time_s, float)
        q = np.asarray(positions_m, float)
        if t.ndim != 1 or q.shape != (t.size, 3) or t.size < 4:
            raise ValueError("need time_s (k,) and positions_m (k, 3) with k >= 4")
        if np.any(np.diff(t) <= 0):
            raise ValueError("sample times must increase")
        self.is_analytic = False
        self.center_m = np.asarray(center_m, float)
        self._t = t
        self._q = q
        self.t_start_s = float(t[0])
        self.periodic = bool(periodic)
        if periodic:
            dt = np.diff(t)
            if np.ptp(dt) > 1e-9 * dt.mean():
                raise ValueError("periodic samples must be uniform")
            self.period_s = float(t.size * dt.mean())
            self.t_end_s = math.inf
            self.t_start_s = -math.inf
            self._coef = np.fft.rfft(q, axis=0) / t.size
            self._freq = 2.0 * math.pi * np.fft.rfftfreq(t.size, dt.mean())
            if cutoff_rad_s is not None:
                self._coef[self._freq > cutoff_rad_s] = 0.0
            if t.size % 2 == 0:  # split the Nyquist term evenly: keeps the interpolant real
                self._coef[-1] *= 0.5
        else:
            from scipy.interpolate import make_interp_spline, make_splrep

            self.period_s = None
            self.t_end_s = float(t[-1])
            if smoothing:
                self._splines = [make_splrep(t, q[:, i], k=degree, s=smoothing) for i in range(3)]
            else:
                self._splines = [make_interp_spline(t, q[:, i], k=degree) for i in range(3)]
        self._build_frame()

    # ---------------------------------------------------------------- reference frame
    def _build_frame(self) -> None:
        t = self._t
        ang = np.unwrap(np.arctan2(self._q[:, 1] - self.center_m[1], self._q[:, 0] - self.center_m[0]))
        self._angles = ang
        if self.periodic:
            turns = round((ang[-1] - ang[0]) / (2.0 * math.pi) * t.size / (t.size - 1))
            self._frame_rate = 2.0 * math.pi * turns / self.period_s
            return
        ends = self._spline_eval(np.array([t[0], t[-1]]), 3)
        rel = ends[0][:, :2] - self.center_m
        vel = ends[1][:, :2]
        self._end_rates = (rel[:, 0] * vel[:, 1] - rel[:, 1] * vel[:, 0]) / np.sum(rel * rel, axis=1)

    def _spline_eval(self, t: np.ndarray, orders: int) -> list[np.ndarray]:
        return [np.stack([spl(t, m) for spl in self._splines], axis=-1) for m in range(orders)]

    def frame_phase(self, t, order=0):
        """Polar angle of the path about `center_m` (unwrapped), or its derivatives.

        Periodic paths: a uniform rotation with the path's winding number. The flatness inverse
        smooths this phase on its own grid for sampled paths.
        """
        t = np.atleast_1d(np.asarray(t, float))
        if self.periodic:
            if order == 0:
                return self._angles[0] + self._frame_rate * (t - self._t[0])
            return np.full_like(t, self._frame_rate) if order == 1 else np.zeros_like(t)
        q = [self.derivative(t, m) for m in range(min(order, 2) + 1)]
        x, y = q[0][:, 0] - self.center_m[0], q[0][:, 1] - self.center_m[1]
        r2 = x * x + y * y
        if order == 0:
            idx = np.clip(np.searchsorted(self._t, t), 0, self._t.size - 1)
            raw = np.arctan2(y, x)
            return self._angles[idx] + np.angle(np.exp(1j * (raw - self._angles[idx])))
        xd, yd = q[1][:, 0], q[1][:, 1]
        cross = x * yd - y * xd
        if order == 1:
            return cross / r2
        if order == 2:
            xdd, ydd = q[2][:, 0], q[2][:, 1]
            return (x * ydd - y * xdd) / r2 - 2.0 * cross * (x * xd + y * yd) / r2**2
        raise ValueError("sampled paths give the frame phase up to order 2")

    # ---------------------------------------------------------------- positions
    def derivative(self, t, order):
        """The drogue position's time derivative of `order`, ENU (k, 3)."""
        t = np.atleast_1d(np.asarray(t, float))
        if self.periodic:
            phase = np.exp(1j * np.outer(t - self._t[0], self._freq))  # (k, m)
            z = phase @ (self._coef * ((1j * self._freq) ** order)[:, None])
            out = 2.0 * z.real
            if order == 0:
                out -= self._coef[0].real
            return out
        out = np.empty(t.shape + (3,))
        inside = (t >= self.t_start_s) & (t <= self.t_end_s)
        if np.any(inside):
            for i, spl in enumerate(self._splines):
                out[inside, i] = spl(t[inside], order)
        for end, sel in ((0, t < self.t_start_s), (1, t > self.t_end_s)):
            if np.any(sel):
                out[sel] = self._steady_extension(t[sel], order, end)
        return out

    def _steady_extension(self, t: np.ndarray, order: int, end: int) -> np.ndarray:
        """Steady orbit beyond the samples: the end point turned about the centre at the end rate."""
        te = self._t[-1] if end else self._t[0]
        q_end = self._spline_eval(np.array([te]), 1)[0][0]
        w = self._end_rates[end]
        rel = complex(q_end[0] - self.center_m[0], q_end[1] - self.center_m[1])
        zc = rel * (1j * w) ** order * np.exp(1j * w * (t - te))
        out = np.zeros(t.shape + (3,))
        out[:, 0] = zc.real
        out[:, 1] = zc.imag
        if order == 0:
            out[:, :2] += self.center_m
            out[:, 2] = q_end[2]
        return out

    def to_dict(self):
        """The path's parameters as a JSON-ready dict."""
        return {
            "kind": "samples",
            "samples": int(self._t.size),
            "periodic": self.periodic,
            "t_start_s": float(self._t[0]),
            "t_end_s": float(self._t[-1]),
        }
