"""Forward runs of the cable under a Fourier orbit: the model's RK4, compiled and batched.

A batch is run in chunks of compiled calls spread over threads
(:func:`cosim.physics.processors.batch_threads`; the calls release the GIL). Every run writes
only its own rows, so the result is the same, bit for bit, with any number of threads.
"""

from __future__ import annotations

import math
from concurrent.futures import Future, ThreadPoolExecutor
from typing import NamedTuple

import numpy as np

from cosim.physics.cable import CableModel
from cosim.physics.cable import kernels as K
from cosim.physics.processors import batch_threads
from cosim.planning.periodic_state.propagator import COMPILED as _PROPAGATOR

#: Most output steps times links of one compiled call of :meth:`PeriodicForwardModel.run_batch` (each some
#: microseconds with its RK4 sub-steps: a call of at most a few tenths of a second).
CHUNK_LINK_STEPS = 100_000

_pools: dict[int, ThreadPoolExecutor] = {}


def _pool(threads: int) -> ThreadPoolExecutor:
    """The process's pool of `threads` threads for the batches (made once)."""
    if threads not in _pools:
        _pools[threads] = ThreadPoolExecutor(max_workers=threads, thread_name_prefix="cosim-batch")
    return _pools[threads]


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
        # batch within a fraction of a second; at least one chunk per thread
        threads = batch_threads()
        largest = max(1, int(CHUNK_LINK_STEPS // (self.steps * n)))
        chunks = threads * math.ceil(math.ceil(B / largest) / threads)  # a multiple of the threads
        chunk = math.ceil(B / chunks)
        spans = [(a, min(B, a + chunk)) for a in range(0, B, chunk)]

        def call(span: tuple[int, int]) -> int:
            a, b = span
            return int(_PROPAGATOR.propagate_batch(
                q0s[a:b], v0s[a:b], coefs[a:b], self.omega_rad_s, self.steps, self.dt_s, *self._args,
                self._rate0, drogues[a:b], forces[a:b], qT[a:b], vT[a:b], min_tau[a:b],
            ))  # fmt: skip

        if threads == 1 or len(spans) == 1:
            totals = [call(span) for span in spans]
        else:
            futures: list[Future[int]] = [_pool(threads).submit(call, span) for span in spans]
            try:
                totals = [future.result() for future in futures]
            except BaseException:  # Ctrl-C: the queued chunks are not started
                for future in futures:
                    future.cancel()
                raise
        self.runs += B
        self.rk4_steps += sum(totals)
        return ForwardRun(drogues, forces, qT, vT, min_tau)
