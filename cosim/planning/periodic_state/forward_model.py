"""Forward runs of the cable under a Fourier orbit: the model's RK4, compiled and batched."""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

from cosim.physics.cable import CableModel, substeps
from cosim.physics.cable import kernels as K
from cosim.physics.cable.stepping import fastest_rate_rad_s

#: Most output steps times links of one compiled call of :meth:`PeriodicForwardModel.run_batch` (each some
#: microseconds with its RK4 sub-steps: a call of at most a few tenths of a second).
CHUNK_LINK_STEPS = 100_000


def _build_propagator():
    rk4 = K.COMPILED.rk4
    accelerations = K.COMPILED.accelerations
    tow_point_force = K.COMPILED.tow_point_force

    @numba.njit(cache=True)
    def top_at(coef, w, s, out_p, out_v, out_a, stage):
        nh = (coef.shape[0] - 1) // 2
        for k in range(3):
            out_p[stage, k] = coef[0, k]
            out_v[stage, k] = 0.0
            out_a[stage, k] = 0.0
        # cos(h w s), sin(h w s) by the angle-addition recurrence from the first harmonic
        c1 = math.cos(w * s)
        s1 = math.sin(w * s)
        c = 1.0
        sn = 0.0
        for h in range(1, nh + 1):
            c, sn = c * c1 - sn * s1, sn * c1 + c * s1
            kw = h * w
            for k in range(3):
                a = coef[2 * h - 1, k]
                b = coef[2 * h, k]
                out_p[stage, k] += a * c + b * sn
                out_v[stage, k] += kw * (b * c - a * sn)
                out_a[stage, k] -= kw * kw * (a * c + b * sn)

    @numba.njit(cache=True)
    def propagate(q0, v0, coef, w, steps, dt, masses, par, tz, te, tn, rate0, drogue, force, qT, vT):
        """Fill drogue and tow force (steps, 3) at s = k dt (k = 0..steps-1) and the state at s = steps dt.

        Returns (minimum tension [N], total RK4 steps). Sub-steps follow CableModel.simulate.
        """
        n = q0.shape[0]
        q = q0.copy()
        v = v0.copy()
        tau = np.empty(n)
        acc = np.empty((n, 3))
        work_v = np.empty((K.N_WORK_VECTORS, n, 3))
        work_s = np.empty((K.N_WORK_SCALARS, n))
        tp = np.empty((3, 3))
        tv = np.empty((3, 3))
        ta = np.empty((3, 3))
        top = np.empty((3, 3))  # the tow point's position, velocity and acceleration now
        top_at(coef, w, 0.0, tp, tv, ta, 0)
        accelerations(q, v, tp[0], tv[0], ta[0], masses, par, tz, te, tn, acc, tau, work_v, work_s)
        for k in range(3):
            top[0, k], top[1, k], top[2, k] = tp[0, k], tv[0, k], ta[0, k]
        rate = rate0
        l = par[K.P_LINK_LENGTH]
        baumgarte = par[K.P_BAUMGARTE_OMEGA]
        min_tau = np.inf
        total = 0
        for step in range(steps):
            for k in range(3):
                drogue[step, k] = q[n - 1, k]
            tow_point_force(top[0], top[1], top[2], q[0], tau[0], par, tz, te, tn, force[step])
            sub = substeps(dt, rate)
            h = dt / sub
            for i in range(sub):
                s0 = step * dt + i * h
                top_at(coef, w, s0, tp, tv, ta, 0)
                top_at(coef, w, s0 + 0.5 * h, tp, tv, ta, 1)
                top_at(coef, w, s0 + h, tp, tv, ta, 2)
                m, drag_rate = rk4(q, v, tp, tv, ta, h, masses, par, tz, te, tn, tau, work_v, work_s)
                total += 1
                if m < min_tau:
                    min_tau = m
                rate = fastest_rate_rad_s(tau, masses, l, drag_rate, baumgarte)
            for k in range(3):
                top[0, k], top[1, k], top[2, k] = tp[2, k], tv[2, k], ta[2, k]
        for j in range(n):
            for k in range(3):
                qT[j, k] = q[j, k]
                vT[j, k] = v[j, k]
        return min_tau, total

    @numba.njit(cache=True)
    def propagate_batch(
        q0s, v0s, coefs, w, steps, dt, masses, par, tz, te, tn, rate0, drogues, forces, qTs, vTs, min_taus
    ):
        total = 0
        for b in range(q0s.shape[0]):
            m, c = propagate(
                q0s[b], v0s[b], coefs[b], w, steps, dt, masses, par, tz, te, tn, rate0,
                drogues[b], forces[b], qTs[b], vTs[b],
            )  # fmt: skip
            min_taus[b] = m
            total += c
        return total

    return propagate, propagate_batch


_PROPAGATE, _PROPAGATE_BATCH = _build_propagator()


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
            total = _PROPAGATE_BATCH(
                q0s[a:b], v0s[a:b], coefs[a:b], self.omega_rad_s, self.steps, self.dt_s, *self._args,
                self._rate0, drogues[a:b], forces[a:b], qT[a:b], vT[a:b], min_tau[a:b],
            )  # fmt: skip
            self.runs += b - a
            self.rk4_steps += int(total)
        return ForwardRun(drogues, forces, qT, vT, min_tau)
