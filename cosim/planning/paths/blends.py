"""Blends b(s): smooth steps from 0 (s <= 0) to 1 (s >= 1) with exact derivatives of any order."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
from scipy.special import erf, eval_hermite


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
