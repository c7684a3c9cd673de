"""Forward runs of the cable under a Fourier orbit: the model's RK4, compiled and batched."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from cosim.physics.cable import CableModel
from cosim.physics.cable import kernels as K
from cosim.planning.periodic_state.propagator import COMPILED as _PROPAGATOR

#: Most output steps times links of one compiled call of :meth:`PeriodicForwardModel.run_batch` (each some
#: microseconds with its RK4 sub-steps: a call of at most a few tenths of a second).
CHUNK_LINK_STEPS = 100_000


class ForwardRun(NamedTuple):
    """One forward run of :class:`PeriodicForwardModel` (arrays of one run, or stacked over a batch)."""

    drogue_m: np.ndarray
    tow_force_N: np.ndarray
    final_positions_m: np.ndarray
    final_velocities_m_s: np.ndarray
    min_tension_N: float | np.ndarray


class PeriodicForwardModel:
    """Forward runs of the cable from a state under a Fourier tow-point orbit (compiled, batched).

    Parameters
    ----------
    model : CableModel
        The cable (its wind, atmosphere and kernels' parameters are used as they are).
    dt_s : float
        Record step; the RK4 step (sub-divided by the model's stability rule).
    steps : int
        Record samples N (the run covers N dt_s).
    omega_rad_s : float
        Fundamental frequency of the orbit.
    """

    def __init__(self, model: CableModel, dt_s: float, steps: int, omega_rad_s: float):
        self.model = model
        self.dt_s = float(dt_s)
        self.steps = int(steps)
        self.omega_rad_s = float(omega_rad_s)
        self.runs = 0
        self.rk4_steps = 0
        m = model
        # writable copies: a read-only array is another numba type, and the kernels compiled for the
        # cable model's own (writable) arrays serve these calls too
        self._args = (np.array(m.masses_kg), np.array(m.kernel_parameters), *m.wind_table)
        self._rate0 = 2.0 * m.kernel_parameters[K.P_BAUMGARTE_OMEGA]

    def run(self, q0: np.ndarray, v0: np.ndarray, coef: np.ndarray) -> ForwardRun:
        """One run from the state (q0, v0) at s = 0 under the orbit's coefficients `coef` (2K + 1, 3)."""
        return ForwardRun(*(x[0] for x in self.run_batch(q0[None], v0[None], coef[None])))

    def run_batch(self, q0s: np.ndarray, v0s: np.ndarray, coefs: np.ndarray) -> ForwardRun:
        """Many runs in one compiled call: drogues and tow forces (B, N, 3), final q and v (B, n, 3)."""
        B, n = q0s.shape[:2]
        drogues, forces = np.empty((B, self.steps, 3)), np.empty((B, self.steps, 3))
        qT, vT, min_tau = np.empty((B, n, 3)), np.empty((B, n, 3)), np.empty(B)
        q0s, v0s = np.ascontiguousarray(q0s, dtype=float), np.ascontiguousarray(v0s, dtype=float)
        coefs = np.ascontiguousarray(coefs, dtype=float)
        # in chunks of a bounded cost, so that Ctrl-C (raised between compiled calls) stops a long
        # batch within a fraction of a second
        chunk = max(1, int(CHUNK_LINK_STEPS // (self.steps * n)))
        for a in range(0, B, chunk):
            b = min(B, a + chunk)
            total = _PROPAGATOR.propagate_batch(
                q0s[a:b], v0s[a:b], coefs[a:b], self.omega_rad_s, self.steps, self.dt_s, *self._args,
                self._rate0, drogues[a:b], forces[a:b], qT[a:b], vT[a:b], min_tau[a:b],
            )  # fmt: skip
            self.runs += b - a
            self.rk4_steps += int(total)
        return ForwardRun(drogues, forces, qT, vT, min_tau)
