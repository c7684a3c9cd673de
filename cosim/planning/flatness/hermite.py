"""Quintic Hermite interpolation of sampled position, velocity and acceleration (prescribed top motion)."""

from __future__ import annotations

import numpy as np

from cosim.physics.cable.hermite_basis import quintic_basis_formula


class HermiteTrajectory:
    """Piecewise quintic Hermite interpolant through samples of position, velocity and acceleration.

    Calling it with times (k,) returns (p, v, a), each (k, 3): the form
    :meth:`cosim.physics.cable.CableModel.simulate` expects for prescribed top motion. Outside the
    samples it holds the end interval's polynomial; with `period_s` the motion repeats instead
    (time wraps modulo the period, and the last interval closes onto the first sample).
    """

    def __init__(
        self, time_s: np.ndarray, p: np.ndarray, v: np.ndarray, a: np.ndarray, period_s: float | None = None
    ):
        self.t = np.asarray(time_s, float)
        self.data = np.stack([p, v, a], axis=1)  # (N, 3, 3)
        self.period_s = period_s
        if period_s is not None:
            self.t = np.append(self.t, self.t[0] + period_s)
            self.data = np.concatenate([self.data, self.data[:1]])
        self.calls = 0

    def __call__(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at times `t` (quintic Hermite)."""
        t = np.atleast_1d(np.asarray(t, float))
        if self.period_s is not None:
            t = self.t[0] + np.mod(t - self.t[0], self.period_s)
        self.calls += 1
        return self._at_one(t) if t.size == 1 else self._at_many(t)

    def _at_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`__call__` at the (wrapped) times `t` (k,), on arrays."""
        k = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, self.t.size - 2)
        t0 = self.t[k]
        T = (self.t[k + 1] - t0)[:, None]
        s = ((t - t0)[:, None]) / T
        y0, y1 = self.data[k], self.data[k + 1]
        coef = (y0[:, 0], y0[:, 1], y0[:, 2], y1[:, 0], y1[:, 1], y1[:, 2])
        return _weighted(quintic_basis_formula(s, T), coef)

    def _at_one(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`__call__` at one time (1,), in Python floats: the same numbers, a quarter of the cost.

        A flight or a replay asks for one time per step; on arrays of one element every operation
        of the basis is a numpy call (``benchmarks/bench_path_evaluation.py`` times both paths).
        """
        k = min(max(int(np.searchsorted(self.t, t[0], side="right")) - 1, 0), self.t.size - 2)
        t0 = float(self.t[k])
        T = float(self.t[k + 1]) - t0
        y0, y1 = self.data[k], self.data[k + 1]
        coef = (y0[0], y0[1], y0[2], y1[0], y1[1], y1[2])
        p, v, a = _weighted(quintic_basis_formula((float(t[0]) - t0) / T, T), coef)
        return p[None], v[None], a[None]


def _weighted(basis: tuple, coef: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity, acceleration: each basis's weights times (p0, v0, a0, p1, v1, a1), in order."""
    p, v, a = (sum(bi * ci for bi, ci in zip(weights, coef, strict=True)) for weights in basis)
    return p, v, a
