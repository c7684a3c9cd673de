"""The period map: a cable state to the state one period later, with its forward-difference Jacobians."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from cosim.physics.cable import CableModel
from cosim.planning.periodic_state.chain_coordinates import ChainCoordinates
from cosim.planning.periodic_state.forward_model import PeriodicForwardModel
from cosim.planning.periodic_state.fourier_orbit import fourier_basis

#: Forward-difference step of the Jacobians (every unknown is in metres) [m].
FD_STEP_M = 1e-4


class PeriodRun(NamedTuple):
    """Runs of :class:`PeriodMap` for a batch of (coefficients, coordinates) (leading axis B).

    ``drogue_m``, ``tow_force_N`` (B, N, 3); ``end_coordinates`` (B, 4n): the state after the
    run in chain coordinates; ``positions_m``, ``velocities_m_s`` (B, n, 3): the start state;
    ``min_tension_N`` (B,).
    """

    drogue_m: np.ndarray
    tow_force_N: np.ndarray
    end_coordinates: np.ndarray
    positions_m: np.ndarray
    velocities_m_s: np.ndarray
    min_tension_N: np.ndarray


class MapJacobian(NamedTuple):
    """Forward-difference Jacobians of one period at (c, y) (see :meth:`PeriodMap.jacobian`).

    ``drogue_c`` (3N, nc) and ``drogue_y`` (3N, 4n): the drogue samples (rows ``3 k + axis``);
    ``force_c``, ``force_y``: the same for the tow force [N/m]; ``state_c`` (4n, nc) and
    ``state_y`` (4n, 4n): the period map's end state, with the identity already subtracted from
    ``state_y`` (the Jacobian of X(T) - X0). ``run`` is the unperturbed run.
    """

    drogue_c: np.ndarray
    drogue_y: np.ndarray
    force_c: np.ndarray
    force_y: np.ndarray
    state_c: np.ndarray
    state_y: np.ndarray
    run: PeriodRun


class PeriodMap:
    """The cable's state after `steps` samples of a Fourier tow-point orbit, in chain coordinates.

    Unknowns are in metres: the orbit's coefficients ``c`` (flattened (2K + 1, 3)) and the cable
    state ``y`` at s = 0 in the coordinates of `chain` (positions as they are, velocities times
    1/omega), so that one finite-difference step fits every column.

    Parameters
    ----------
    model : CableModel
    period_s : float
        The orbit's period T.
    harmonics : int
        K.
    dt_s : float
        Record step (the RK4 step, sub-divided by the stability rule).
    steps : int
        Record samples; ``steps * dt_s`` must be whole periods for the map to be a period map.
    chain : ChainCoordinates
        Reference shape of the coordinates.
    """

    def __init__(
        self,
        model: CableModel,
        period_s: float,
        harmonics: int,
        dt_s: float,
        steps: int,
        chain: ChainCoordinates,
    ):
        self.model = model
        self.harmonics = int(harmonics)
        self.omega_rad_s = 2.0 * math.pi / float(period_s)
        self.forward = PeriodicForwardModel(model, dt_s, steps, self.omega_rad_s)
        self.chain = chain
        self.links = model.links
        self.velocity_scale_s = 1.0 / self.omega_rad_s
        b, db, _ = fourier_basis(self.harmonics, self.omega_rad_s, np.zeros(1))
        self._b0, self._db0 = b[0], db[0]

    @property
    def coefficient_count(self) -> int:
        """Number of orbit coefficients, 3 (2K + 1)."""
        return 3 * (2 * self.harmonics + 1)

    @property
    def state_count(self) -> int:
        """4 n chain coordinates."""
        return 4 * self.links

    def _coefs(self, C: np.ndarray) -> np.ndarray:
        return np.asarray(C, float).reshape(-1, 2 * self.harmonics + 1, 3)

    def state(self, C: np.ndarray, Y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Node positions and velocities (B, n, 3) of coordinates Y (B, 4n) under orbits C (B, nc), s = 0."""
        coefs = self._coefs(C)
        top_p = np.einsum("k,bki->bi", self._b0, coefs)
        top_v = np.einsum("k,bki->bi", self._db0, coefs)
        n = self.links
        Y = np.atleast_2d(Y)
        yq = Y[:, : 2 * n].reshape(-1, n, 2)
        yv = Y[:, 2 * n :].reshape(-1, n, 2) / self.velocity_scale_s
        return self.chain.to_state(top_p, top_v, yq, yv)

    def coordinates(self, c: np.ndarray, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Chain coordinates (4n,) of the cable state (q, v) (n, 3) under orbit c at s = 0."""
        coef = self._coefs(c)[0]
        eq, ev = self.chain.from_state(self._b0 @ coef, self._db0 @ coef, q, v)
        return np.concatenate([eq.ravel(), (ev * self.velocity_scale_s).ravel()])

    def run(self, C: np.ndarray, Y: np.ndarray) -> PeriodRun:
        """Forward runs of a batch: drogue, tow force, end coordinates, start state, minimum tension."""
        C, Y = np.atleast_2d(C), np.atleast_2d(Y)
        coefs = self._coefs(C)
        q, v = self.state(C, Y)
        out = self.forward.run_batch(q, v, coefs)
        top_p = np.einsum("k,bki->bi", self._b0, coefs)  # the orbit is periodic: same top at the end
        top_v = np.einsum("k,bki->bi", self._db0, coefs)
        end = np.empty_like(Y)
        for b in range(Y.shape[0]):
            qT, vT = out.final_positions_m[b], out.final_velocities_m_s[b]
            eq, ev = self.chain.from_state(top_p[b], top_v[b], qT, vT)
            end[b] = np.concatenate([eq.ravel(), (ev * self.velocity_scale_s).ravel()])
        return PeriodRun(out.drogue_m, out.tow_force_N, end, q, v, out.min_tension_N)

    def jacobian(
        self, c: np.ndarray, y: np.ndarray, *, coefficients: bool = True, state: bool = True
    ) -> MapJacobian:
        """Forward-difference Jacobians at (c, y), all columns in one compiled batch.

        ``coefficients=False`` leaves out the coefficient columns (the ``*_c`` blocks are empty),
        which is all :func:`periodic_steady_state` needs; ``state=False`` leaves out the state
        columns (``*_y`` blocks empty: a caller that keeps an earlier state Jacobian).
        """
        X = np.concatenate([c, y])
        cols = np.concatenate(
            [
                np.arange(c.size) if coefficients else np.zeros(0, int),
                np.arange(c.size, X.size) if state else [],
            ]
        ).astype(int)
        nc = c.size if coefficients else 0
        Xs = np.repeat(X[None, :], cols.size + 1, axis=0)
        Xs[np.arange(1, cols.size + 1), cols] += FD_STEP_M
        runs = self.run(Xs[:, : c.size], Xs[:, c.size :])
        base = PeriodRun(*(x[:1] for x in runs))

        def rows(values: np.ndarray) -> np.ndarray:
            return ((values[1:] - values[0]).reshape(cols.size, -1) / FD_STEP_M).T

        D, F, P = rows(runs.drogue_m), rows(runs.tow_force_N), rows(runs.end_coordinates)
        if state:
            P[:, nc:] -= np.eye(y.size)
        return MapJacobian(D[:, :nc], D[:, nc:], F[:, :nc], F[:, nc:], P[:, :nc], P[:, nc:], base)

    def periodic(
        self,
        c: np.ndarray,
        y: np.ndarray,
        state_y_inverse: np.ndarray,
        *,
        tolerance_m: float,
        max_iterations: int,
    ) -> tuple[float, np.ndarray, PeriodRun, int]:
        """Chord-Newton solve of X(T) = X0 under orbit c from y, one run per iteration.

        Returns (largest coordinate gap [m], y, the run from y, runs made). It stops at the
        tolerance, at `max_iterations`, or when the gap grows tenfold (the best point is kept).
        """
        best = None
        runs = 0
        for _ in range(max_iterations):
            run = self.run(c[None, :], y[None, :])
            runs += 1
            gap = run.end_coordinates[0] - y
            size = float(np.max(np.abs(gap)))
            if not math.isfinite(size):
                break
            if best is None or size < best[0]:
                best = (size, y, run)
            if size < tolerance_m or size > 10.0 * best[0]:
                break
            y = y - state_y_inverse @ gap
        if best is None:
            raise FloatingPointError("the cable's forward run is not finite under this orbit")
        return best[0], best[1], best[2], runs
