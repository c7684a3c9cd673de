"""Drogue reference paths: the flat output of the towed cable, with analytic time derivatives.

A path gives the drogue position q_n(t) in ENU and its time derivatives of any order
(:meth:`DroguePath.derivative`). Analytic paths (circles, transitions between circles and their
compositions) give exact derivatives; a path from samples gives those of its interpolant.

Every path also defines a *reference rotating frame*: a phase phi(t) about the vertical axis
through a centre, with its derivatives (:meth:`DroguePath.frame_phase`). In that frame a circle
is a constant and a transition between circles is a smooth step with flat ends; the flatness
inverse (:mod:`cosim.planning.flatness`) differentiates its histories there.

Transitions blend radius, angular rate and altitude together with a :class:`Blend` b(s), a
smooth step from 0 (s <= 0) to 1 (s >= 1). The phase is the integral of the blended angular rate,
so it is continuous with all its derivatives wherever the blend is. Blends offered:

- :class:`ErfBlend`: a Gaussian-smoothed step, band-limited (Gaussian spectrum);
- :class:`SmoothstepBlend`: the C^k polynomial ("smoothstep") of degree 2k + 1;
- :class:`ExpBlend`: the C-infinity blend built from exp(-1/s), compactly supported;
- :class:`CosineBlend`: the paper's C^1 blend (1 - cos(pi s))/2, kept to show its failure.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.special import comb, erf, eval_hermite

from cosim.physics.equilibrium import lumped_from_drogue

# ---------------------------------------------------------------------------------------- blends


class Blend(ABC):
    """A smooth step b(s): 0 for s <= 0, 1 for s >= 1 (or asymptotically so), monotone.

    Attributes
    ----------
    name : str
        Short name used in scenario files and reports.
    smoothness : float
        Order k of continuity C^k (``math.inf`` for C-infinity blends).
    """

    name = "blend"
    smoothness: float = math.inf

    @abstractmethod
    def value(self, s: np.ndarray, order: int = 0) -> np.ndarray:
        """The blend or its `order`-th derivative with respect to s."""

    @abstractmethod
    def integral(self, s: np.ndarray) -> np.ndarray:
        """The primitive B(s) with B = 0 for s -> -inf (for s >= 1, B(s) = B(1) + s - 1)."""

    def to_dict(self) -> dict:
        """The blend's parameters, for reports and plan files."""
        return {"blend": self.name}


@dataclass(frozen=True)
class ErfBlend(Blend):
    """Gaussian-smoothed unit step b(s) = (1 + erf(a (s - 1/2)))/2.

    Parameters
    ----------
    sharpness : float
        a. The step differs from its end values by erfc(a/2)/2 at s = 0 and s = 1
        (a = 8: 8e-9). Its derivative is a Gaussian of standard deviation 1/(a sqrt 2) in s,
        so its spectrum is Gaussian: band-limited in practice.
    """

    sharpness: float = 8.0
    name = "erf"
    smoothness = math.inf

    def value(self, s, order=0):
        """The blend b(s) or its derivative of `order` with respect to s."""
        s = np.asarray(s, float)
        a = self.sharpness
        x = a * (s - 0.5)
        if order == 0:
            return 0.5 * (1.0 + erf(x))
        # d^k/ds^k of the step = a^k/sqrt(pi) (-1)^(k-1) H_{k-1}(x) exp(-x^2)
        k = order
        return a**k / math.sqrt(math.pi) * (-1.0) ** (k - 1) * eval_hermite(k - 1, x) * np.exp(-x * x)

    def integral(self, s):
        """The integral of b from 0 to s."""
        s = np.asarray(s, float)
        a = self.sharpness
        x = a * (s - 0.5)
        return (x * (1.0 + erf(x)) + np.exp(-x * x) / math.sqrt(math.pi)) / (2.0 * a)

    def to_dict(self):
        """The blend's parameters as a JSON-ready dict."""
        return {"blend": self.name, "sharpness": self.sharpness}


class _CompactBlend(Blend):
    """A blend that is exactly 0 for s <= 0 and 1 for s >= 1; subclasses define the inside."""

    @abstractmethod
    def _inside(self, s: np.ndarray, order: int) -> np.ndarray: ...

    @abstractmethod
    def _inside_integral(self, s: np.ndarray) -> np.ndarray: ...

    def value(self, s, order=0):
        s = np.asarray(s, float)
        out = np.zeros_like(s)
        if order == 0:
            out[s >= 1.0] = 1.0
        inside = (s > 0.0) & (s < 1.0)
        if np.any(inside):
            out[inside] = self._inside(s[inside], order)
        return out

    def integral(self, s):
        s = np.asarray(s, float)
        out = np.zeros_like(s)
        total = float(self._inside_integral(np.array([1.0]))[0])
        after = s >= 1.0
        out[after] = total + s[after] - 1.0
        inside = (s > 0.0) & (s < 1.0)
        if np.any(inside):
            out[inside] = self._inside_integral(s[inside])
        return out


@dataclass(frozen=True)
class SmoothstepBlend(_CompactBlend):
    """The C^k polynomial smoothstep: degree 2k + 1, derivatives 1..k zero at both ends.

    Parameters
    ----------
    order : int
        k >= 1. k = 1 is the cubic 3s^2 - 2s^3, k = 2 the quintic.
    """

    order: int = 3
    name = "smoothstep"

    def __post_init__(self):
        if int(self.order) != self.order or self.order < 1:
            raise ValueError(f"smoothstep order must be an integer >= 1, not {self.order!r}")

    @property
    def smoothness(self) -> float:  # type: ignore[override]
        """Number of continuous derivatives (2k for the polynomial of order k)."""
        return float(self.order)

    def _poly(self) -> np.polynomial.Polynomial:
        # b'(s) = c s^k (1 - s)^k, normalised to integrate to 1 on [0, 1]
        k = self.order
        base = np.polynomial.Polynomial([0, 1]) ** k * np.polynomial.Polynomial([1, -1]) ** k
        prim = base.integ()
        return prim / prim(1.0)

    def _inside(self, s, order):
        return self._poly().deriv(order)(s) if order else self._poly()(s)

    def _inside_integral(self, s):
        return self._poly().integ()(s)

    def to_dict(self):
        """The blend's parameters as a JSON-ready dict."""
        return {"blend": self.name, "order": self.order}


@dataclass(frozen=True)
class CosineBlend(_CompactBlend):
    """The paper's blend (1 - cos(pi s))/2: only C^1 (its second derivative jumps at both ends)."""

    name = "cosine"
    smoothness = 1.0

    def _inside(self, s, order):
        if order == 0:
            return 0.5 * (1.0 - np.cos(math.pi * s))
        # d^k/ds^k of -cos(pi s)/2 = -(pi^k/2) cos(pi s + k pi/2)
        return -0.5 * math.pi**order * np.cos(math.pi * s + 0.5 * order * math.pi)

    def _inside_integral(self, s):
        return 0.5 * s - np.sin(math.pi * s) / (2.0 * math.pi)


# Gauss-Legendre rule for the primitive of the exp blend (smooth integrand: converges fast).
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(64)


@dataclass(frozen=True)
class ExpBlend(_CompactBlend):
    """The C-infinity blend f(s)/(f(s) + f(1 - s)) with f(s) = exp(-1/s).

    All derivatives vanish at both ends, but it is not analytic there: its spectrum decays only
    like exp(-sqrt(omega)).
    """

    name = "exp"
    smoothness = math.inf

    def _inside(self, s, order):
        return _exp_blend_taylor(s, order)[order] * math.factorial(order)

    def _inside_integral(self, s):
        x = 0.5 * s[:, None] * (1.0 + _GL_NODES[None, :])
        vals = _exp_blend_taylor(x.ravel(), 0)[0].reshape(x.shape)
        return 0.5 * s * (vals @ _GL_WEIGHTS)


def _exp_blend_taylor(s: np.ndarray, order: int) -> np.ndarray:
    """Taylor coefficients c_0..c_order of the exp blend at points 0 < s < 1.

    b = logistic(h) with h = 1/(1 - s) - 1/s, evaluated by truncated power-series arithmetic.
    """
    s = np.asarray(s, float)
    K = order
    # exp(-700) underflows: there the blend and all its derivatives are 0 (or 1) in double
    lo, hi = s < 1.0 / 700.0, s > 1.0 - 1.0 / 700.0
    s = np.clip(s, 1.0 / 700.0, 1.0 - 1.0 / 700.0)
    # Taylor coefficients of 1/s and 1/(1 - s) about the point: (+-1)^k / x^(k+1)
    k = np.arange(K + 1)[:, None]
    h = 1.0 / (1.0 - s)[None, :] ** (k + 1) - (-1.0) ** k / s[None, :] ** (k + 1)
    # logistic(h) = e/(1 + e) with e = exp(-|h|) handled symmetrically to avoid overflow
    neg = h[0] < 0.0
    g = np.where(neg[None, :], h, -h)  # g_0 <= 0
    e = _series_exp(g)
    denom = e.copy()
    denom[0] += 1.0
    ratio = _series_div(e, denom)  # = logistic(g)
    out = ratio.copy()
    # where h >= 0 we computed logistic(-h) = 1 - logistic(h)
    pos = ~neg
    out[:, pos] = -ratio[:, pos]
    out[0, pos] += 1.0
    out[:, lo | hi] = 0.0
    out[0, hi] = 1.0
    return out


def _series_exp(a: np.ndarray) -> np.ndarray:
    """Taylor coefficients of exp(A) from those of A (rows are orders)."""
    e = np.zeros_like(a)
    e[0] = np.exp(a[0])
    for k in range(1, a.shape[0]):
        i = np.arange(1, k + 1)[:, None]
        e[k] = np.sum(i * a[1 : k + 1] * e[k - 1 :: -1][:k], axis=0) / k
    return e


def _series_div(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Taylor coefficients of A / B."""
    q = np.zeros_like(a)
    for k in range(a.shape[0]):
        acc = a[k] - (np.sum(b[1 : k + 1] * q[k - 1 :: -1][:k], axis=0) if k else 0.0)
        q[k] = acc / b[0]
    return q


BLENDS = {"erf": ErfBlend, "smoothstep": SmoothstepBlend, "exp": ExpBlend, "cosine": CosineBlend}


def make_blend(name: str, **params) -> Blend:
    """A blend by name (``erf``, ``smoothstep``, ``exp``, ``cosine``) with its parameters."""
    try:
        cls = BLENDS[name]
    except KeyError:
        raise ValueError(f"unknown blend {name!r}; choose one of {', '.join(BLENDS)}") from None
    return cls(**params)


# ---------------------------------------------------------------------------------------- paths


class DroguePath(ABC):
    """A drogue reference path q_n(t) in ENU [m].

    Attributes
    ----------
    period_s : float or None
        The period if the path is periodic, else None.
    t_start_s, t_end_s : float
        The interval on which the path is defined (infinite for analytic paths, which extend
        as steady orbits before and after any transition).
    is_analytic : bool
        True if :meth:`derivative` is exact to any order.
    center_m : numpy.ndarray, shape (2,)
        Horizontal centre of the reference rotating frame.
    """

    period_s: float | None = None
    t_start_s: float = -math.inf
    t_end_s: float = math.inf
    is_analytic: bool = True
    center_m: np.ndarray = np.zeros(2)

    @abstractmethod
    def derivative(self, t: np.ndarray, order: int) -> np.ndarray:
        """The `order`-th time derivative at times `t` (shape (k,)), as (k, 3)."""

    @abstractmethod
    def frame_phase(self, t: np.ndarray, order: int = 0) -> np.ndarray:
        """The reference frame's phase phi(t) [rad] (order 0) or its derivatives, shape (k,)."""

    def position(self, t: np.ndarray) -> np.ndarray:
        """Position (k, 3) [m]."""
        return self.derivative(t, 0)

    def velocity(self, t: np.ndarray) -> np.ndarray:
        """Velocity (k, 3) [m/s]."""
        return self.derivative(t, 1)

    def acceleration(self, t: np.ndarray) -> np.ndarray:
        """Acceleration (k, 3) [m/s^2]."""
        return self.derivative(t, 2)

    def sample(self, t: np.ndarray, order: int | Sequence[int] = 0) -> np.ndarray:
        """Position or derivatives: (k, 3) for one order, (len(order), k, 3) for several."""
        t = np.atleast_1d(np.asarray(t, float))
        if isinstance(order, int | np.integer):
            return self.derivative(t, int(order))
        return np.stack([self.derivative(t, int(o)) for o in order])

    def to_dict(self) -> dict:
        """The path's parameters, for reports and plan files."""
        return {"kind": type(self).__name__}


def _rotating_vector_derivatives(radius: np.ndarray, phase: np.ndarray, order: int) -> np.ndarray:
    """d^order/dt^order of w = r exp(i phi), from the Taylor-normalised derivatives r^(m), phi^(m).

    `radius` and `phase` are (order + 1, k): derivative m of r and phi in row m. Returns complex
    (k,) derivative. Leibniz for r g with g = exp(i phi), g' = i phi' g.
    """
    k_pts = radius.shape[1]
    g = np.zeros((order + 1, k_pts), complex)
    g[0] = np.exp(1j * phase[0])
    for k in range(order):
        m = np.arange(k + 1)
        c = comb(k, m)[:, None]
        g[k + 1] = np.sum(c * 1j * phase[1 : k + 2] * g[k::-1][: k + 1], axis=0)
    m = np.arange(order + 1)
    c = comb(order, m)[:, None]
    return np.sum(c * radius[: order + 1] * g[order::-1][: order + 1], axis=0)


@dataclass(frozen=True)
class Circle(DroguePath):
    """A horizontal circle at constant rate.

    Parameters
    ----------
    radius_m : float
        Radius [m] (>= 0).
    period_s : float
        Period of one revolution [s] (> 0).
    altitude_m : float
        Altitude above sea level [m].
    center_m : tuple of float
        Horizontal centre (east, north) [m].
    phase_rad : float
        Angle at t = 0 from the +x (east) axis [rad].
    direction : {+1, -1}
        +1 counter-clockwise seen from above (the project's convention), -1 clockwise.
    """

    radius_m: float = 10.0
    period_s: float = 32.0
    altitude_m: float = 306.5
    center_m: tuple[float, float] = (0.0, 0.0)
    phase_rad: float = 0.0
    direction: int = 1

    def __post_init__(self):
        if not self.radius_m >= 0:
            raise ValueError("radius_m must be >= 0")
        if not self.period_s > 0:
            raise ValueError("period_s must be positive")
        if self.direction not in (1, -1):
            raise ValueError("direction must be +1 (counter-clockwise) or -1 (clockwise)")

    @property
    def omega_rad_s(self) -> float:
        """Signed angular rate about +z [rad/s]."""
        return self.direction * 2.0 * math.pi / self.period_s

    def frame_phase(self, t, order=0):
        """The reference frame's phase or its derivative of `order`."""
        t = np.asarray(t, float)
        if order == 0:
            return self.phase_rad + self.omega_rad_s * t
        if order == 1:
            return np.full_like(t, self.omega_rad_s)
        return np.zeros_like(t)

    def derivative(self, t, order):
        """The drogue position's time derivative of `order`, ENU (k, 3)."""
        t = np.atleast_1d(np.asarray(t, float))
        w = self.omega_rad_s
        z = self.radius_m * (1j * w) ** order * np.exp(1j * (self.phase_rad + w * t))
        out = np.empty(t.shape + (3,))
        out[:, 0] = z.real
        out[:, 1] = z.imag
        out[:, 2] = 0.0
        if order == 0:
            out[:, 0] += self.center_m[0]
            out[:, 1] += self.center_m[1]
            out[:, 2] = self.altitude_m
        return out

    def to_dict(self):
        """The path's parameters as a JSON-ready dict."""
        return {
            "kind": "circle",
            "radius_m": self.radius_m,
            "period_s": self.period_s,
            "altitude_m": self.altitude_m,
            "center_m": list(self.center_m),
            "direction": self.direction,
        }


class CircleTransition(DroguePath):
    """A transition between two circles: radius, angular rate, altitude and centre blended together.

    Before `t_begin_s` the path is the start circle; after ``t_begin_s + duration_s`` it is a
    circle with the end radius, rate and altitude (its phase is the integral of the rate).
    With s = (t - t_begin)/duration and the blend b(s)::
        r(t) = r0 + (r1 - r0) b,   omega(t) = w0 + (w1 - w0) b,   z(t) = z0 + (z1 - z0) b,
        phi(t) = phi(t_begin) + w0 (t - t_begin) + (w1 - w0) duration B(s),

    with B the blend's primitive.

    Parameters
    ----------
    start, end : Circle
        The two circles (the end circle's phase is ignored; its direction must match).
    t_begin_s, duration_s : float
        Start time and length of the blend [s].
    blend : Blend
        The smooth step.
    """

    def __init__(self, start: Circle, end: Circle, t_begin_s: float, duration_s: float, blend: Blend):
        if start.direction != end.direction:
            raise ValueError("start and end circles must turn the same way")
        if not duration_s > 0:
            raise ValueError("duration_s must be positive")
        self.start = start
        self.end = end
        self.t_begin_s = float(t_begin_s)
        self.duration_s = float(duration_s)
        self.blend = blend
        self.period_s = None
        self.center_m = np.asarray(start.center_m, float)
        self._phi0 = float(start.frame_phase(np.array([self.t_begin_s]))[0])

    @property
    def t_finish_s(self) -> float:
        """End of the blend [s]."""
        return self.t_begin_s + self.duration_s

    def _s(self, t):
        return (np.asarray(t, float) - self.t_begin_s) / self.duration_s

    def _profile(self, t, order, a, b):
        """Derivative `order` of a + (b - a) blend(s) in time."""
        if order == 0:
            return a + (b - a) * self.blend.value(self._s(t), 0)
        return (b - a) * self.blend.value(self._s(t), order) / self.duration_s**order

    def radius(self, t, order=0):
        """Radius r(t) [m] or its `order`-th derivative."""
        return self._profile(t, order, self.start.radius_m, self.end.radius_m)

    def omega(self, t, order=0):
        """Signed angular rate omega(t) [rad/s] or its derivatives."""
        return self._profile(t, order, self.start.omega_rad_s, self.end.omega_rad_s)

    def altitude(self, t, order=0):
        """Altitude z(t) [m] or its derivatives."""
        return self._profile(t, order, self.start.altitude_m, self.end.altitude_m)

    def frame_phase(self, t, order=0):
        """The reference frame's phase or its derivative of `order`."""
        t = np.asarray(t, float)
        if order == 0:
            w0, w1 = self.start.omega_rad_s, self.end.omega_rad_s
            return (
                self._phi0
                + w0 * (t - self.t_begin_s)
                + (w1 - w0) * self.duration_s * self.blend.integral(self._s(t))
            )
        return self.omega(t, order - 1)

    def derivative(self, t, order):
        """The drogue position's time derivative of `order`, ENU (k, 3)."""
        t = np.atleast_1d(np.asarray(t, float))
        r = np.stack([self.radius(t, m) for m in range(order + 1)])
        ph = np.stack([self.frame_phase(t, m) for m in range(order + 1)])
        w = _rotating_vector_derivatives(r, ph, order)
        c0, c1 = np.asarray(self.start.center_m, float), np.asarray(self.end.center_m, float)
        out = np.empty(t.shape + (3,))
        out[:, 0] = w.real + self._profile(t, order, c0[0], c1[0])
        out[:, 1] = w.imag + self._profile(t, order, c0[1], c1[1])
        out[:, 2] = self.altitude(t, order)
        return out

    def to_dict(self):
        """The path's parameters as a JSON-ready dict."""
        return {
            "kind": "transition",
            "start": self.start.to_dict(),
            "end": self.end.to_dict(),
            "t_begin_s": self.t_begin_s,
            "duration_s": self.duration_s,
            **self.blend.to_dict(),
        }


class PathSequence(DroguePath):
    """Segments joined in time: `paths[i]` is used on [switch_times[i-1], switch_times[i]).

    The caller is responsible for continuity at the switches (see :meth:`jumps`); transitions
    built from matching circles are continuous to all orders.
    """

    def __init__(self, paths: Sequence[DroguePath], switch_times_s: Sequence[float]):
        if len(switch_times_s) != len(paths) - 1:
            raise ValueError("need one switch time fewer than paths")
        if np.any(np.diff(switch_times_s) <= 0):
            raise ValueError("switch times must increase")
        self.paths = list(paths)
        self.switch_times_s = np.asarray(switch_times_s, float)
        self.is_analytic = all(p.is_analytic for p in self.paths)
        self.period_s = None
        self.center_m = np.asarray(self.paths[0].center_m, float)
        self.t_start_s = self.paths[0].t_start_s
        self.t_end_s = self.paths[-1].t_end_s

    def _pieces(self, t):
        idx = np.searchsorted(self.switch_times_s, t, side="right")
        return [(i, idx == i) for i in range(len(self.paths)) if np.any(idx == i)]

    def derivative(self, t, order):
        """The drogue position's time derivative of `order`, ENU (k, 3)."""
        t = np.atleast_1d(np.asarray(t, float))
        out = np.empty(t.shape + (3,))
        for i, sel in self._pieces(t):
            out[sel] = self.paths[i].derivative(t[sel], order)
        return out

    def frame_phase(self, t, order=0):
        """The reference frame's phase or its derivative of `order`."""
        t = np.atleast_1d(np.asarray(t, float))
        out = np.empty(t.shape)
        for i, sel in self._pieces(t):
            out[sel] = self.paths[i].frame_phase(t[sel], order)
        return out

    def jumps(self, max_order: int = 4) -> np.ndarray:
        """Largest jump |left - right| of derivatives 0..max_order at each switch, (switches, orders)."""
        out = np.zeros((len(self.switch_times_s), max_order + 1))
        for k, ts in enumerate(self.switch_times_s):
            t = np.array([ts])
            for m in range(max_order + 1):
                left = self.paths[k].derivative(t, m)
                right = self.paths[k + 1].derivative(t, m)
                out[k, m] = float(np.max(np.abs(left - right)))
        return out

    def to_dict(self):
        """The path's parameters as a JSON-ready dict."""
        return {
            "kind": "sequence",
            "switch_times_s": self.switch_times_s.tolist(),
            "segments": [p.to_dict() for p in self.paths],
        }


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


# ---------------------------------------------------------------------------------------- equilibria


def equilibrium_at_airspeed(
    model,
    drogue_radius_m: float,
    airspeed_m_s: float,
    towplane_altitude_m: float,
    *,
    omega_bracket_rad_s: tuple[float, float] = (0.02, 1.5),
):
    """The lumped relative equilibrium with a given drogue radius whose tow point flies at `airspeed_m_s`.

    Solves omega * R_t(drogue_radius, omega) = V for omega (Brent's method on
    :func:`cosim.physics.equilibrium.lumped_from_drogue`), taking the slowest rotation in the bracket
    whose airspeed matches.

    Parameters
    ----------
    model : CableModel
        Calm-wind cable model.
    drogue_radius_m, airspeed_m_s, towplane_altitude_m : float
        Drogue circle radius [m], tow-point speed [m/s], tow-point altitude [m].
    omega_bracket_rad_s : tuple of float
        Rates scanned for the first sign change.

    Returns
    -------
    RelativeEquilibrium
    """
    from scipy.optimize import brentq


    def speed_error(w: float) -> float:
        try:
            eq = lumped_from_drogue(model, drogue_radius_m, w, towplane_altitude_m)
        except ValueError:
            return math.nan
        return eq.towplane_airspeed_m_s - airspeed_m_s

    grid = np.geomspace(*omega_bracket_rad_s, 60)
    vals = [speed_error(w) for w in grid]
    for k in range(len(grid) - 1):
        a, b = vals[k], vals[k + 1]
        if math.isfinite(a) and math.isfinite(b) and a * b <= 0:
            w = brentq(speed_error, grid[k], grid[k + 1], xtol=1e-14, rtol=1e-14)
            return lumped_from_drogue(model, drogue_radius_m, w, towplane_altitude_m)
    raise ValueError(
        f"no relative equilibrium with drogue radius {drogue_radius_m} m at airspeed {airspeed_m_s} m/s"
    )


def equilibrium_circle(eq, *, phase_rad: float = 0.0, direction: int = 1) -> Circle:
    """The drogue circle of a relative equilibrium (period, radius, drogue altitude)."""
    return Circle(
        radius_m=eq.drogue_radius_m,
        period_s=abs(eq.period_s),
        altitude_m=eq.drogue_altitude_m,
        phase_rad=phase_rad,
        direction=direction,
    )


def equilibrium_transition(
    model,
    airspeed_m_s: float,
    start_drogue_radius_m: float,
    end_drogue_radius_m: float,
    t_begin_s: float,
    duration_s: float,
    blend: Blend | None = None,
    *,
    towplane_altitude_m: float = 2500.0,
    phase_rad: float = 0.0,
) -> CircleTransition:
    """A transition between the drogue circles of two relative equilibria at one towplane airspeed.

    Both end states (drogue radius, period, drogue altitude) come from
    :func:`equilibrium_at_airspeed`; radius, rate and altitude are blended together.

    Parameters
    ----------
    model : CableModel
        Calm-wind cable model.
    airspeed_m_s : float
        Towplane speed at both ends [m/s].
    start_drogue_radius_m, end_drogue_radius_m : float
        Drogue radii of the two equilibria [m].
    t_begin_s, duration_s : float
        The blend's start and length [s].
    blend : Blend, optional
        Default :class:`ErfBlend`.
    towplane_altitude_m : float
        Tow-point altitude of both equilibria [m].
    phase_rad : float
        Drogue angle at t = 0 on the start circle [rad].
    """
    e0 = equilibrium_at_airspeed(model, start_drogue_radius_m, airspeed_m_s, towplane_altitude_m)
    e1 = equilibrium_at_airspeed(model, end_drogue_radius_m, airspeed_m_s, towplane_altitude_m)
    path = CircleTransition(
        equilibrium_circle(e0, phase_rad=phase_rad),
        equilibrium_circle(e1),
        t_begin_s,
        duration_s,
        blend or ErfBlend(),
    )
    path.start_equilibrium = e0
    path.end_equilibrium = e1
    return path


# ---------------------------------------------------------------------------------------- reports


def blend_demand(
    blend: Blend,
    duration_s: float,
    amplitude: float = 1.0,
    *,
    max_order: int = 12,
    cutoff_rad_s: float | None = None,
    samples: int = 8192,
) -> dict:
    """What a blend asks for: peak time derivatives and spectral content above a cut-off.

    Parameters
    ----------
    blend : Blend
    duration_s : float
        Blend duration [s].
    amplitude : float
        Size of the step (e.g. the radius change) [m].
    max_order : int
        Highest derivative order reported.
    cutoff_rad_s : float, optional
        Report the fraction of the step's rate spectrum |F[b'](omega)| above this frequency
        (e.g. the cable's cut-off frequency near the drogue).
    samples : int
        Samples of the numerical spectrum (over 8 durations).

    Returns
    -------
    dict
        ``peak_derivative`` list of max |d^k/dt^k (amplitude b)| for k = 1..max_order (inf where
        the derivative does not exist: beyond the blend's smoothness it contains delta functions);
        ``spectrum_above_cutoff``: max over omega > cutoff of |F[b'](omega)| relative to its
        value at 0; ``smoothness``.
    """
    s = np.linspace(-0.5, 1.5, 4001)
    peaks = []
    for k in range(1, max_order + 1):
        if k > blend.smoothness + 1:
            peaks.append(math.inf)
        else:
            peaks.append(float(amplitude * np.max(np.abs(blend.value(s, k))) / duration_s**k))
    out = {"blend": blend.to_dict(), "smoothness": blend.smoothness, "peak_derivative": peaks}
    if cutoff_rad_s is not None:
        span = 8.0 * duration_s
        t = np.linspace(-3.5 * duration_s, 4.5 * duration_s, samples, endpoint=False)
        rate = blend.value((t) / duration_s, 1) / duration_s
        spec = np.abs(np.fft.rfft(rate)) * (span / samples)
        w = 2.0 * math.pi * np.fft.rfftfreq(samples, span / samples)
        above = spec[w > cutoff_rad_s]
        out["spectrum_above_cutoff"] = float(above.max() / spec[0]) if above.size else 0.0
        out["cutoff_rad_s"] = cutoff_rad_s
    return out


__all__ = [
    "BLENDS",
    "Blend",
    "Circle",
    "CircleTransition",
    "CosineBlend",
    "DroguePath",
    "ErfBlend",
    "ExpBlend",
    "PathSequence",
    "SampledPath",
    "SmoothstepBlend",
    "blend_demand",
    "equilibrium_at_airspeed",
    "equilibrium_circle",
    "equilibrium_transition",
    "make_blend",
]
