"""Least-squares circles: the drogue's (or the towplane's) circle fitted to its horizontal track."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CircleFit:
    """A least-squares circle: centre, radius and RMS radial residual [m]."""

    center_m: tuple[float, float]
    radius_m: float
    rms_m: float


def fit_circle(x: np.ndarray, y: np.ndarray, iterations: int = 20) -> CircleFit:
    """Least-squares (geometric) circle through points (x, y).

    The algebraic (Kasa) fit gives the start; Gauss-Newton iterations then minimise the sum of
    squared radial distances sum (|p_i - c| - R)^2.

    Parameters
    ----------
    x, y : array_like, shape (N,)
        Points [m], N >= 3, not all on a line.
    iterations : int
        Gauss-Newton iterations at most (it stops when the update is below 1e-12 m).

    Returns
    -------
    CircleFit
    """
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    if x.size < 3:
        raise ValueError("a circle fit needs at least 3 points")
    # Algebraic fit: x^2 + y^2 = 2 a x + 2 b y + c, in coordinates centred on the mean (conditioning).
    mx, my = float(np.mean(x)), float(np.mean(y))
    u, v = x - mx, y - my
    design = np.column_stack([2 * u, 2 * v, np.ones_like(u)])
    (a, b, c), *_ = np.linalg.lstsq(design, u * u + v * v, rcond=None)
    radius = math.sqrt(max(c + a * a + b * b, 0.0))
    for _ in range(iterations):
        du, dv = u - a, v - b
        dist = np.hypot(du, dv)
        dist = np.where(dist > 0, dist, 1e-300)
        resid = dist - radius
        jac = np.column_stack([-du / dist, -dv / dist, -np.ones_like(dist)])
        step, *_ = np.linalg.lstsq(jac, -resid, rcond=None)
        a, b, radius = a + step[0], b + step[1], radius + step[2]
        if np.max(np.abs(step)) < 1e-12:
            break
    resid = np.hypot(u - a, v - b) - radius
    return CircleFit((float(a + mx), float(b + my)), float(abs(radius)), float(np.sqrt(np.mean(resid**2))))
