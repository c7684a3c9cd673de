"""Reduced sensitivities of the periodic response to the orbit's coefficients, one run per coefficient.

Under the orbit c the periodic state y(c) solves X(T; c, y) = y. A response R (the drogue or the
tow force over the period) of the periodic motion has the reduced Jacobian

    dR/dc = D_c + D_y S,    S = dy/dc = -(P_y - I)^-1 P_c,

with D, P the Jacobians of the one-period run (response and end state) in c and in y. Forming it
from columns costs nc + 4n runs (the coefficient and the state columns). :class:`PeriodicSensitivity`
instead runs the combined direction (e_k, S_k) of each coefficient k, with S from the last point
(S changes slowly along an optimiser's path), so that one run per coefficient gives

    D_c e_k + D_y S_k                          the response along the direction, and
    r_k = P_c e_k + (P_y - I) S_k              the residual of the sensitivity equation.

The true column differs by D_y (S*_k - S_k) = -D_y (P_y - I)^-1 r_k, which a state Jacobian
(D_y, (P_y - I)^-1, kept from an earlier point) gives to first order; the same correction updates
S. The error left is of the order of the state Jacobian's change times the residual, both small,
where the old columns' error was the state Jacobian's change times S itself. The state Jacobian is
formed once (4n + 1 runs) and again only when asked (:meth:`PeriodicSensitivity.refresh_state`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from cosim.planning.periodic_state.period_map import FD_STEP_M, PeriodMap, PeriodRun


class ReducedJacobian(NamedTuple):
    """Reduced Jacobians at one point (rows ``3 k + axis`` of the N samples; columns the free coefficients).

    ``drogue`` (3N, m) [m/m] and ``force`` (3N, m) [N/m]; ``sensitivity`` (4n, m): dy/dc of the
    periodic state; ``residual`` : the largest scaled residual |r_k| / max(1, |S_k|) of the
    sensitivity equation before its correction (how far S had moved since the last point);
    ``run`` : the unperturbed run.
    """

    drogue: np.ndarray
    force: np.ndarray
    sensitivity: np.ndarray
    residual: float
    run: PeriodRun


class PeriodicSensitivity:
    """Reduced sensitivities of the periodic response at successive points of an optimiser's path.

    Parameters
    ----------
    pmap : PeriodMap
        The period map (its chain coordinates are the state's).
    free : numpy.ndarray of int
        The coefficients varied (m of them), in their order.
    """

    def __init__(self, pmap: PeriodMap, free: np.ndarray):
        self.pmap = pmap
        self.free = np.asarray(free, int)
        self.sensitivity = np.zeros((pmap.state_count, self.free.size))
        self.inverse: np.ndarray | None = None  # (P_y - I)^-1
        self.drogue_y: np.ndarray | None = None
        self.force_y: np.ndarray | None = None
        self.state_jacobians = 0

    def refresh_state(self, c: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Form the state Jacobian at (c, y) (4n + 1 runs) and keep it; returns (P_y - I)^-1."""
        jac = self.pmap.jacobian(c, y, coefficients=False)
        self.inverse = np.linalg.inv(jac.state_y)
        self.drogue_y, self.force_y = jac.drogue_y, jac.force_y
        self.state_jacobians += 1
        return self.inverse

    def at(self, c: np.ndarray, y: np.ndarray) -> ReducedJacobian:
        """The reduced Jacobians at the periodic point (c, y): m + 1 runs in one compiled batch."""
        if self.inverse is None:
            self.refresh_state(c, y)
        m = self.free.size
        S = self.sensitivity
        C = np.repeat(c[None, :], m + 1, axis=0)
        C[np.arange(1, m + 1), self.free] += FD_STEP_M
        Y = y[None, :] + FD_STEP_M * np.vstack([np.zeros((1, y.size)), S.T])
        runs = self.pmap.run(C, Y)

        def rows(values: np.ndarray) -> np.ndarray:
            return ((values[1:] - values[0]).reshape(m, -1) / FD_STEP_M).T

        residual = rows(runs.end_coordinates) - S  # r_k = P_c e_k + (P_y - I) S_k
        correction = -self.inverse @ residual  # S*_k - S_k to first order
        drogue = rows(runs.drogue_m) + self.drogue_y @ correction
        force = rows(runs.tow_force_N) + self.force_y @ correction
        self.sensitivity = S + correction
        size = np.max(np.abs(residual), axis=0) / np.maximum(1.0, np.max(np.abs(S), axis=0))
        base = PeriodRun(*(x[:1] for x in runs))
        return ReducedJacobian(drogue, force, self.sensitivity.copy(), float(np.max(size, initial=0.0)), base)
