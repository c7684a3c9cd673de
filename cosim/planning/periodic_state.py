"""The periodic steady state of the cable under a periodic tow-point path (prescribed motion).

A towplane that repeats its path every T seconds (a circle flown at a constant angular rate, an
airspeed-held circle in wind, an optimised wind orbit) drives the cable towards a periodic
response: the state X0 whose forward run over one period returns to itself, X(T) = X0. Wind
transients decay slowly (about 0.6 per revolution, DESIGN.md section 3), so a run started from
the calm equilibrium is still drifting after twenty revolutions; a run started from X0 is
periodic from its first revolution.

The path
    a truncated Fourier series of the tow point over one period, :class:`FourierOrbit` (exact
    position, velocity and acceleration; any smooth periodic path to the accuracy of its
    harmonics, :meth:`FourierOrbit.from_samples`).

The forward model
    :class:`PeriodicForwardModel`: the RK4 of :meth:`cosim.physics.cable.CableModel.simulate` (same
    compiled kernels, stage times and sub-step rule) driven by the series' exact motion, batched
    in one compiled call, recording the drogue and the force of the cable on the tow point.

The periodic state
    :class:`PeriodMap` maps a cable state, in exact chain coordinates (:class:`ChainCoordinates`:
    the length constraints hold by construction), to the state one period later, with the
    forward-difference Jacobians of that map and of the recorded drogue and tow force with respect
    to the state and to the orbit's coefficients. :func:`periodic_steady_state` spins the cable
    up under the path and solves X(T) = X0 by chord Newton on that Jacobian. The same map
    serves the forward-model fit of a drogue record (:mod:`cosim.planning.periodic_fit`) and the
    wind-orbit optimiser (:mod:`cosim.planning.wind_orbit`), which eliminate the periodic state
    from their Jacobians: ``d response / d c = D_c - D_x (P_x - I)^-1 P_c``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import NamedTuple

import numba
import numpy as np

from cosim.physics.cable import CableModel, straight_hanging_state, substeps
from cosim.physics.cable import kernels as K
from cosim.physics.cable.stepping import fastest_rate_rad_s

#: Forward-difference step of the Jacobians (every unknown is in metres) [m].
FD_STEP_M = 1e-4


# ---------------------------------------------------------------------------------------- the orbit


@dataclass
class FourierOrbit:
    """A periodic tow-point path: ``p(t) = c_0 + sum_k a_k cos(k w s) + b_k sin(k w s)``, s = t - t0.

    Attributes
    ----------
    t0_s : float
        Time origin of the series [s].
    period_s : float
        Period T [s]; w = 2 pi / T.
    coefficients_m : numpy.ndarray, shape (2K + 1, 3)
        Rows ``c_0, a_1, b_1, a_2, b_2, ...`` [m].
    """

    t0_s: float
    period_s: float
    coefficients_m: np.ndarray

    @property
    def harmonics(self) -> int:
        """Number of harmonics K."""
        return (self.coefficients_m.shape[0] - 1) // 2

    @property
    def omega_rad_s(self) -> float:
        """Fundamental frequency 2 pi / T [rad/s]."""
        return 2.0 * math.pi / self.period_s

    def __call__(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity, acceleration at times `t` (k,), each (k, 3) (the ``simulate`` form)."""
        t = np.atleast_1d(np.asarray(t, float))
        return _fourier_eval(self.coefficients_m, self.omega_rad_s, t - self.t0_s)

    def basis(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:func:`fourier_basis` of this series at times `t` (its values and two derivatives)."""
        s = np.atleast_1d(np.asarray(t, float)) - self.t0_s
        return fourier_basis(self.harmonics, self.omega_rad_s, s)

    def resized(self, harmonics: int) -> FourierOrbit:
        """The same series with `harmonics` harmonics (higher ones dropped, missing ones zero)."""
        coef = np.zeros((2 * harmonics + 1, 3))
        keep = min(coef.shape[0], self.coefficients_m.shape[0])
        coef[:keep] = self.coefficients_m[:keep]
        return FourierOrbit(self.t0_s, self.period_s, coef)

    def advanced(self, delay_s: float) -> FourierOrbit:
        """The same path `delay_s` later: ``advanced(d)(t) = self(t + d)``, with the same time origin."""
        coef = self.coefficients_m.copy()
        for k in range(1, self.harmonics + 1):
            c, s = math.cos(k * self.omega_rad_s * delay_s), math.sin(k * self.omega_rad_s * delay_s)
            a, b = self.coefficients_m[2 * k - 1], self.coefficients_m[2 * k]
            coef[2 * k - 1], coef[2 * k] = a * c + b * s, b * c - a * s
        return FourierOrbit(self.t0_s, self.period_s, coef)

    def to_dict(self) -> dict:
        """JSON-ready form (``from_dict`` reads it back)."""
        return {
            "t0_s": self.t0_s,
            "period_s": self.period_s,
            "harmonics": self.harmonics,
            "coefficients_m": self.coefficients_m.tolist(),
        }

    @classmethod
    def from_dict(cls, data: dict) -> FourierOrbit:
        """The series of a :meth:`to_dict` form."""
        return cls(float(data["t0_s"]), float(data["period_s"]), np.asarray(data["coefficients_m"], float))

    @classmethod
    def from_samples(
        cls, time_s: np.ndarray, positions_m: np.ndarray, period_s: float, harmonics: int
    ) -> FourierOrbit:
        """Least-squares Fourier fit of `harmonics` harmonics to samples of a periodic path.

        Parameters
        ----------
        time_s : numpy.ndarray, shape (N,)
        positions_m : numpy.ndarray, shape (N, 3)
        period_s : float
        harmonics : int
        """
        t = np.asarray(time_s, float)
        basis = fourier_basis(harmonics, 2.0 * math.pi / period_s, t - t[0])[0]
        coef, *_ = np.linalg.lstsq(basis, np.asarray(positions_m, float), rcond=None)
        return cls(float(t[0]), float(period_s), coef)


def fourier_basis(K: int, w: float, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fourier basis (N, 2K+1) and its first and second time derivatives.

    Columns ``1, cos(w s), sin(w s), ..., cos(K w s), sin(K w s)`` at the times `s` (N,) from the
    series' origin; a series' position is ``basis @ coefficients``.
    """
    B = np.empty((s.size, 2 * K + 1))
    dB = np.empty_like(B)
    ddB = np.empty_like(B)
    B[:, 0], dB[:, 0], ddB[:, 0] = 1.0, 0.0, 0.0
    for k in range(1, K + 1):
        kw = k * w
        c, sn = np.cos(kw * s), np.sin(kw * s)
        B[:, 2 * k - 1], B[:, 2 * k] = c, sn
        dB[:, 2 * k - 1], dB[:, 2 * k] = -kw * sn, kw * c
        ddB[:, 2 * k - 1], ddB[:, 2 * k] = -kw * kw * c, -kw * kw * sn
    return B, dB, ddB


def _fourier_eval(coef: np.ndarray, w: float, s: np.ndarray):
    B, dB, ddB = fourier_basis((coef.shape[0] - 1) // 2, w, s)
    return B @ coef, dB @ coef, ddB @ coef


# ---------------------------------------------------------------------------------------- forward model


def _build_propagator():
    rk4 = K.COMPILED.rk4
    accelerations = K.COMPILED.accelerations
    tow_force = K.COMPILED.tow_force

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
        top = np.empty(3)
        top_at(coef, w, 0.0, tp, tv, ta, 0)
        accelerations(q, v, tp[0], tv[0], ta[0], masses, par, tz, te, tn, acc, tau, work_v, work_s)
        for k in range(3):
            top[k] = tp[0, k]
        rate = rate0
        l = par[K.P_LINK_LENGTH]
        baumgarte = par[K.P_BAUMGARTE_OMEGA]
        min_tau = np.inf
        total = 0
        for step in range(steps):
            for k in range(3):
                drogue[step, k] = q[n - 1, k]
            tow_force(top, q[0], tau[0], force[step])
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
                top[k] = tp[2, k]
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
        self._args = (m.masses_kg, m.kernel_parameters, *m.wind_table)
        self._rate0 = 2.0 * m.kernel_parameters[K.P_BAUMGARTE_OMEGA]

    def run(self, q0: np.ndarray, v0: np.ndarray, coef: np.ndarray) -> ForwardRun:
        """One run from the state (q0, v0) at s = 0 under the orbit's coefficients `coef` (2K + 1, 3)."""
        return ForwardRun(*(x[0] for x in self.run_batch(q0[None], v0[None], coef[None])))

    def run_batch(self, q0s: np.ndarray, v0s: np.ndarray, coefs: np.ndarray) -> ForwardRun:
        """Many runs in one compiled call: drogues and tow forces (B, N, 3), final q and v (B, n, 3)."""
        B, n = q0s.shape[:2]
        drogues, forces = np.empty((B, self.steps, 3)), np.empty((B, self.steps, 3))
        qT, vT, min_tau = np.empty((B, n, 3)), np.empty((B, n, 3)), np.empty(B)
        total = _PROPAGATE_BATCH(
            np.ascontiguousarray(q0s, dtype=float), np.ascontiguousarray(v0s, dtype=float),
            np.ascontiguousarray(coefs, dtype=float), self.omega_rad_s, self.steps, self.dt_s,
            *self._args, self._rate0, drogues, forces, qT, vT, min_tau,
        )  # fmt: skip
        self.runs += B
        self.rk4_steps += int(total)
        return ForwardRun(drogues, forces, qT, vT, min_tau)


class ChainCoordinates:
    """Minimal coordinates of the inextensible chain near a reference shape.

    Link j's unit tangent (up the cable) is ``u_j = normalise(r_j + (alpha_j e1_j + beta_j e2_j)/l)``
    with r_j the reference tangent and e1_j, e2_j a fixed orthonormal pair perpendicular to it;
    the relative velocity of its ends is ``v_{j-1} - v_j = P_j (a_j e1_j + b_j e2_j)`` with P_j
    the projector perpendicular to u_j. The length constraints hold exactly, so the fit never
    moves along the stiff (Baumgarte-damped) constraint directions, and the chain hangs from the
    tow point wherever the orbit puts it. Coordinates are in metres (alpha, beta) and m/s (a, b).

    Parameters
    ----------
    top_m : numpy.ndarray, shape (3,)
        Reference tow point.
    positions_m : numpy.ndarray, shape (n, 3)
        Reference nodes 1..n.
    link_length_m : float
    """

    def __init__(self, top_m: np.ndarray, positions_m: np.ndarray, link_length_m: float):
        chain = np.vstack([np.asarray(top_m, float)[None, :], np.asarray(positions_m, float)])
        d = chain[:-1] - chain[1:]
        self.reference = d / np.linalg.norm(d, axis=1)[:, None]
        helper = np.where(np.abs(self.reference[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
        e1 = np.cross(helper, self.reference)
        self.e1 = e1 / np.linalg.norm(e1, axis=1)[:, None]
        self.e2 = np.cross(self.reference, self.e1)
        self.l = float(link_length_m)

    def to_state(self, top_p, top_v, yq, yv):
        """Node positions and velocities (B, n, 3) from tow states (B, 3) and coordinates (B, n, 2)."""
        u = self.reference + (yq[..., :1] * self.e1 + yq[..., 1:] * self.e2) / self.l
        u /= np.linalg.norm(u, axis=-1, keepdims=True)
        w = yv[..., :1] * self.e1 + yv[..., 1:] * self.e2
        w -= np.sum(w * u, axis=-1, keepdims=True) * u
        q = top_p[:, None, :] - self.l * np.cumsum(u, axis=1)
        v = top_v[:, None, :] - np.cumsum(w, axis=1)
        return q, v

    def from_state(self, top_p, top_v, q, v):
        """Coordinates (n, 2), (n, 2) of a cable state (its links' directions and relative velocities)."""
        chain = np.vstack([top_p[None, :], q])
        vel = np.vstack([top_v[None, :], v])
        d = chain[:-1] - chain[1:]
        u = d / np.linalg.norm(d, axis=1)[:, None]
        scale = self.l / np.sum(u * self.reference, axis=1)
        yq = np.stack([scale * np.sum(u * self.e1, axis=1), scale * np.sum(u * self.e2, axis=1)], axis=1)
        w = vel[:-1] - vel[1:]
        w -= np.sum(w * u, axis=1)[:, None] * u
        p1 = self.e1 - np.sum(self.e1 * u, axis=1)[:, None] * u
        p2 = self.e2 - np.sum(self.e2 * u, axis=1)[:, None] * u
        g11, g12, g22 = np.sum(p1 * p1, 1), np.sum(p1 * p2, 1), np.sum(p2 * p2, 1)
        r1, r2 = np.sum(p1 * w, 1), np.sum(p2 * w, 1)
        det = g11 * g22 - g12 * g12
        yv = np.stack([(g22 * r1 - g12 * r2) / det, (g11 * r2 - g12 * r1) / det], axis=1)
        return yq, yv


# ---------------------------------------------------------------------------------------- the period map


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


# ---------------------------------------------------------------------------------------- the steady state


@dataclass
class PeriodicState:
    """The periodic response of the cable to a periodic tow-point path.

    Attributes
    ----------
    orbit : FourierOrbit
        The tow-point path.
    time_s : numpy.ndarray, shape (N,)
        Sample times over one period from ``orbit.t0_s``.
    positions_m, velocities_m_s : numpy.ndarray, shape (n, 3)
        The periodic cable state at ``orbit.t0_s`` (nodes 1..n).
    drogue_m : numpy.ndarray, shape (N, 3)
        The drogue over the period.
    tow_force_N : numpy.ndarray, shape (N, 3)
        The force of the cable on the tow point over the period (ENU).
    min_tension_N : float
        Smallest link tension over the period.
    periodicity_error_m : float
        Largest node position change over one period from the state.
    drogue_drift_m : float
        Drogue position change over one period from the state.
    converged : bool
        The chain coordinates close to within the tolerance.
    jacobians, forward_runs, rk4_steps : int
        Cost counters (state Jacobians, one-period runs including spin-up and Jacobian columns,
        RK4 steps).
    wall_time_s : float
    """

    orbit: FourierOrbit
    time_s: np.ndarray
    positions_m: np.ndarray
    velocities_m_s: np.ndarray
    drogue_m: np.ndarray
    tow_force_N: np.ndarray
    min_tension_N: float
    periodicity_error_m: float
    drogue_drift_m: float
    converged: bool
    jacobians: int
    forward_runs: int
    rk4_steps: int
    wall_time_s: float

    @property
    def drogue_excursion_m(self) -> float:
        """Peak-to-peak drogue altitude over the period [m]."""
        return float(np.ptp(self.drogue_m[:, 2]))

    def advanced(self, model: CableModel, samples: int) -> PeriodicState:
        """The same periodic motion seen from `samples` record steps later, at the same time origin.

        The path becomes ``orbit.advanced(samples dt)`` and the cable state is the forward run of
        `samples` steps from this one (the same RK4 grid, so it stays periodic); the records are
        rotated to match.
        """
        steps = self.time_s.size
        dt = self.orbit.period_s / steps
        k = int(samples) % steps
        if k == 0:
            return self
        forward = PeriodicForwardModel(model, dt, k, self.orbit.omega_rad_s)
        out = forward.run(self.positions_m, self.velocities_m_s, self.orbit.coefficients_m)
        return PeriodicState(
            orbit=self.orbit.advanced(k * dt),
            time_s=self.time_s.copy(),
            positions_m=out.final_positions_m,
            velocities_m_s=out.final_velocities_m_s,
            drogue_m=np.roll(self.drogue_m, -k, axis=0),
            tow_force_N=np.roll(self.tow_force_N, -k, axis=0),
            min_tension_N=self.min_tension_N,
            periodicity_error_m=self.periodicity_error_m,
            drogue_drift_m=self.drogue_drift_m,
            converged=self.converged,
            jacobians=self.jacobians,
            forward_runs=self.forward_runs + 1,
            rk4_steps=self.rk4_steps + forward.rk4_steps,
            wall_time_s=self.wall_time_s,
        )

    def to_dict(self) -> dict:
        """Scalar facts (JSON-ready)."""
        mean = self.drogue_m.mean(axis=0)
        return {
            "period_s": self.orbit.period_s,
            "harmonics": self.orbit.harmonics,
            "samples_per_period": int(self.time_s.size),
            "drogue_excursion_m": self.drogue_excursion_m,
            "drogue_mean_m": [float(x) for x in mean],
            "min_tension_N": self.min_tension_N,
            "periodicity_error_m": self.periodicity_error_m,
            "drogue_drift_m": self.drogue_drift_m,
            "converged": self.converged,
            "jacobians": self.jacobians,
            "forward_runs": self.forward_runs,
            "rk4_steps": self.rk4_steps,
            "wall_time_s": self.wall_time_s,
        }


def periodic_steady_state(
    model: CableModel,
    orbit: FourierOrbit,
    *,
    steps_per_period: int = 320,
    initial: tuple[np.ndarray, np.ndarray] | PeriodicState | None = None,
    spinup_periods: int = 6,
    tolerance_m: float = 1e-8,
    max_jacobians: int = 4,
    max_iterations: int = 15,
) -> PeriodicState:
    """The cable state at ``orbit.t0_s`` that repeats itself after one period of the path.

    Parameters
    ----------
    model : CableModel
        The cable, its atmosphere and wind.
    orbit : FourierOrbit
        The periodic tow-point path.
    steps_per_period : int
        Record samples N per period (dt = T / N, the RK4 step before the stability rule).
    initial : (positions, velocities) or PeriodicState, optional
        A cable state at ``orbit.t0_s`` to start from (e.g. the calm relative equilibrium of the
        orbit's mean circle, or the periodic state of a nearby path). Default: hanging straight
        down from the tow point, moving with it.
    spinup_periods : int
        Periods flown from the initial state before the Newton solve.
    tolerance_m : float
        Largest change of a chain coordinate over one period [m] (velocities scaled by T/2pi).
    max_jacobians : int
        State Jacobians (4n + 1 runs each) at most; a new one is computed when the chord
        iterations on the last stall.
    max_iterations : int
        Chord-Newton runs per Jacobian.

    Returns
    -------
    PeriodicState
    """
    start = time.perf_counter()
    steps = int(steps_per_period)
    dt = orbit.period_s / steps
    coef = np.ascontiguousarray(orbit.coefficients_m, dtype=float)
    p0, v0, _ = orbit(np.array([orbit.t0_s]))
    if isinstance(initial, PeriodicState):
        q, v = initial.positions_m.copy(), initial.velocities_m_s.copy()
    elif initial is None:
        q, v = straight_hanging_state(p0[0], model.cable)
        v = v + v0[0]
    else:
        q, v = (np.array(x, float) for x in initial)
    counters = []
    if spinup_periods > 0:
        spin = PeriodicForwardModel(model, dt, steps * int(spinup_periods), 2.0 * math.pi / orbit.period_s)
        out = spin.run(q, v, coef)
        q, v = out.final_positions_m, out.final_velocities_m_s
        counters.append(spin)
    chain = ChainCoordinates(p0[0], q, model.link_length_m)
    pmap = PeriodMap(model, orbit.period_s, orbit.harmonics, dt, steps, chain)
    c = coef.ravel()
    y = pmap.coordinates(c, q, v)
    jacobians, gap, run = 0, math.inf, None
    for _ in range(max_jacobians):
        jac = pmap.jacobian(c, y, coefficients=False)
        jacobians += 1
        gap, y, run, _ = pmap.periodic(
            c, y, np.linalg.inv(jac.state_y), tolerance_m=tolerance_m, max_iterations=max_iterations
        )
        if gap < tolerance_m:
            break
    counters.append(pmap.forward)
    q0, v0s = run.positions_m[0], run.velocities_m_s[0]
    end = pmap.forward.run(q0, v0s, coef)
    drogue = end.drogue_m
    return PeriodicState(
        orbit=orbit,
        time_s=orbit.t0_s + dt * np.arange(steps),
        positions_m=q0,
        velocities_m_s=v0s,
        drogue_m=drogue,
        tow_force_N=end.tow_force_N,
        min_tension_N=float(end.min_tension_N),
        periodicity_error_m=float(np.max(np.linalg.norm(end.final_positions_m - q0, axis=1))),
        drogue_drift_m=float(np.linalg.norm(end.final_positions_m[-1] - q0[-1])),
        converged=bool(gap < tolerance_m),
        jacobians=jacobians,
        forward_runs=sum(m.runs for m in counters),
        rk4_steps=sum(m.rk4_steps for m in counters),
        wall_time_s=time.perf_counter() - start,
    )
