"""The drogue path interface: a position with time derivatives of any order, and its rotating frame."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence

import numpy as np
from scipy.special import comb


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
