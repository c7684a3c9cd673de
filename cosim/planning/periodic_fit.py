"""Optimisation-based inverse for periodic records: fit the towplane orbit through the forward model.

The flatness inverse (:mod:`cosim.planning.flatness`) runs the cable *up*, which amplifies content near
the links' cut-off frequencies exponentially (DESIGN.md section 3). In wind, a drogue record
carries real content there, and that inverse loses the towplane orbit. The forward direction
attenuates and is well conditioned, so this module fits the towplane orbit such that the
*forward* model :class:`cosim.physics.cable.CableModel` reproduces the drogue record: periodic shooting
solved by Levenberg-Marquardt (Gauss-Newton with damping).

Unknowns
    the tow point as a truncated Fourier series over one orbit period T (a mean and K
    harmonics in each of x, y, z): :class:`FourierOrbit`. The cable's state X0 at the record's
    first time is not a free unknown: for every orbit it is the periodic response,
    X(P T) = X0 over the record's P periods, solved by chord Newton in exact chain coordinates
    (:class:`ChainCoordinates`; the length constraints hold by construction).

Residuals (metres)
    drogue(t_k) - record(t_k) at every record sample, scaled by 1/sqrt(N) (their sum of
    squares is the mean-square drogue misfit), and Tikhonov rows
    ``regularisation * (k/K)^2 * c_k`` on harmonics k >= 2, which hold the harmonics the drogue
    cannot see near zero.

Solver
    Gauss-Newton with Levenberg-Marquardt damping on the *reduced* Jacobian
    ``D_c - D_x (Phi - I)^-1 Psi_c`` (drogue sensitivity to the orbit with the periodic state
    eliminated; Phi the period map's state Jacobian, Psi_c its orbit Jacobian). A first attempt
    with X0 as joint unknowns and periodicity as residual rows stalled: its curvature along the
    state directions defeated Gauss-Newton. The initial guess is the best (smallest forward
    misfit, after a mean-offset correction) of several spectral flatness inverses of the record.

The forward model is the same RK4 of the same compiled kernels as
:meth:`cosim.physics.cable.CableModel.simulate` (same stage times, same sub-step rule), driven by the
Fourier orbit's exact position, velocity and acceleration; a record made by ``simulate`` is
reproduced to round-off when the orbit is right. The Jacobian is by forward differences, all
columns in one compiled call.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numba
import numpy as np

from cosim.physics.cable import CableModel, straight_hanging_state, substeps
from cosim.physics.cable import kernels as K
from cosim.physics.cable.stepping import fastest_rate_rad_s
from cosim.planning.flatness import invert
from cosim.planning.paths import SampledPath

#: Default number of harmonics of the tow-point orbit.
DEFAULT_HARMONICS = 8
#: Default Tikhonov weight on harmonics >= 2 [dimensionless, metres of drogue per metre of coefficient].
REGULARISATION = 1e-6
#: Forward-difference step of the Jacobian (every unknown is in metres) [m].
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
        basis = _basis(harmonics, 2.0 * math.pi / period_s, t - t[0])[0]
        coef, *_ = np.linalg.lstsq(basis, np.asarray(positions_m, float), rcond=None)
        return cls(float(t[0]), float(period_s), coef)


def _basis(K: int, w: float, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fourier basis (N, 2K+1) and its first and second time derivatives."""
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
    B, dB, ddB = _basis((coef.shape[0] - 1) // 2, w, s)
    return B @ coef, dB @ coef, ddB @ coef


# ---------------------------------------------------------------------------------------- forward model


def _build_propagator():
    rk4 = K.COMPILED.rk4

    @numba.njit(cache=True)
    def top_at(coef, w, s, out_p, out_v, out_a, stage):
        nh = (coef.shape[0] - 1) // 2
        for k in range(3):
            out_p[stage, k] = coef[0, k]
            out_v[stage, k] = 0.0
            out_a[stage, k] = 0.0
        for h in range(1, nh + 1):
            kw = h * w
            c = math.cos(kw * s)
            sn = math.sin(kw * s)
            for k in range(3):
                a = coef[2 * h - 1, k]
                b = coef[2 * h, k]
                out_p[stage, k] += a * c + b * sn
                out_v[stage, k] += kw * (b * c - a * sn)
                out_a[stage, k] -= kw * kw * (a * c + b * sn)

    @numba.njit(cache=True)
    def propagate(q0, v0, coef, w, steps, dt, masses, par, tz, te, tn, rate0, drogue, qT, vT):
        """Fill drogue (steps, 3) at s = k dt (k = 0..steps-1) and the state at s = steps dt.

        Returns (minimum tension [N], total RK4 steps). Sub-steps follow CableModel.simulate.
        """
        n = q0.shape[0]
        q = q0.copy()
        v = v0.copy()
        tau = np.empty(n)
        work_v = np.empty((K.N_WORK_VECTORS, n, 3))
        work_s = np.empty((K.N_WORK_SCALARS, n))
        tp = np.empty((3, 3))
        tv = np.empty((3, 3))
        ta = np.empty((3, 3))
        rate = rate0
        l = par[K.P_LINK_LENGTH]
        baumgarte = par[K.P_BAUMGARTE_OMEGA]
        min_tau = np.inf
        total = 0
        for step in range(steps):
            for k in range(3):
                drogue[step, k] = q[n - 1, k]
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
        for j in range(n):
            for k in range(3):
                qT[j, k] = q[j, k]
                vT[j, k] = v[j, k]
        return min_tau, total

    @numba.njit(cache=True)
    def propagate_batch(q0s, v0s, coefs, w, steps, dt, masses, par, tz, te, tn, rate0, drogues, qTs, vTs):
        total = 0
        for b in range(q0s.shape[0]):
            _, c = propagate(
                q0s[b], v0s[b], coefs[b], w, steps, dt, masses, par, tz, te, tn, rate0,
                drogues[b], qTs[b], vTs[b],
            )  # fmt: skip
            total += c
        return total

    return propagate, propagate_batch


_PROPAGATE, _PROPAGATE_BATCH = _build_propagator()


class PeriodicForwardModel:
    """One forward run over the record's whole periods from a cable state under a Fourier orbit.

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

    def run(self, q0: np.ndarray, v0: np.ndarray, coef: np.ndarray):
        """(drogue (N, 3), final positions (n, 3), final velocities (n, 3), minimum tension)."""
        n = q0.shape[0]
        drogue = np.empty((self.steps, 3))
        qT, vT = np.empty((n, 3)), np.empty((n, 3))
        min_tau, total = _PROPAGATE(
            np.ascontiguousarray(q0), np.ascontiguousarray(v0), np.ascontiguousarray(coef),
            self.omega_rad_s, self.steps, self.dt_s, *self._args, self._rate0, drogue, qT, vT,
        )  # fmt: skip
        self.runs += 1
        self.rk4_steps += int(total)
        return drogue, qT, vT, float(min_tau)

    def run_batch(self, q0s: np.ndarray, v0s: np.ndarray, coefs: np.ndarray):
        """Many runs in one compiled call: (drogues (B, N, 3), final q (B, n, 3), final v (B, n, 3))."""
        B, n = q0s.shape[:2]
        drogues = np.empty((B, self.steps, 3))
        qT, vT = np.empty((B, n, 3)), np.empty((B, n, 3))
        total = _PROPAGATE_BATCH(
            np.ascontiguousarray(q0s), np.ascontiguousarray(v0s), np.ascontiguousarray(coefs),
            self.omega_rad_s, self.steps, self.dt_s, *self._args, self._rate0, drogues, qT, vT,
        )  # fmt: skip
        self.runs += B
        self.rk4_steps += int(total)
        return drogues, qT, vT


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


# ---------------------------------------------------------------------------------------- the fit


@dataclass
class PeriodicFit:
    """Result of :func:`fit_periodic_towplane`.

    Attributes
    ----------
    time_s : numpy.ndarray, shape (N,)
        The record's times.
    tow_position_m, tow_velocity_m_s, tow_acceleration_m_s2 : numpy.ndarray, shape (N, 3)
        The fitted tow-point orbit on the record's times.
    orbit : FourierOrbit
        The fitted orbit itself (callable as prescribed top motion).
    initial_positions_m, initial_velocities_m_s : numpy.ndarray, shape (n, 3)
        Fitted cable state at ``time_s[0]`` (nodes 1..n).
    drogue_m : numpy.ndarray, shape (N, 3)
        The forward model's drogue under the fitted orbit.
    drogue_residual_m : numpy.ndarray, shape (N,)
        |forward drogue - record| at each sample [m].
    periodicity_error_m : float
        Largest |X(P T) - X0| over node positions [m].
    min_tension_N : float
        Smallest link tension over the fitted run [N].
    harmonics : int
    iterations : int
        Jacobian evaluations of the optimiser (outer iterations).
    forward_simulations : int
        Whole-record forward runs, Jacobian columns included (the cost counter).
    rk4_steps : int
        RK4 steps of all those runs.
    wall_time_s : float
    status : int
        ``scipy.optimize.least_squares`` status (> 0: converged).
    message : str
    initial_drogue_residual_rms_m : float
        RMS drogue misfit of the initial guess [m].
    initial_guess : str
        Which candidate the fit started from.
    """

    time_s: np.ndarray
    tow_position_m: np.ndarray
    tow_velocity_m_s: np.ndarray
    tow_acceleration_m_s2: np.ndarray
    orbit: FourierOrbit
    initial_positions_m: np.ndarray
    initial_velocities_m_s: np.ndarray
    drogue_m: np.ndarray
    drogue_residual_m: np.ndarray
    periodicity_error_m: float
    min_tension_N: float
    harmonics: int
    iterations: int
    forward_simulations: int
    rk4_steps: int
    wall_time_s: float
    status: int
    message: str
    initial_drogue_residual_rms_m: float
    initial_guess: str = ""

    @property
    def drogue_residual_rms_m(self) -> float:
        """RMS of :attr:`drogue_residual_m` [m]."""
        return float(np.sqrt(np.mean(self.drogue_residual_m**2)))

    @property
    def drogue_residual_max_m(self) -> float:
        """Largest :attr:`drogue_residual_m` [m]."""
        return float(self.drogue_residual_m.max())

    @property
    def converged(self) -> bool:
        """True when the fit met its tolerance."""
        return self.status > 0

    def to_dict(self) -> dict:
        """Scalar facts (JSON-ready)."""
        return {
            "harmonics": self.harmonics,
            "drogue_residual_rms_m": self.drogue_residual_rms_m,
            "drogue_residual_max_m": self.drogue_residual_max_m,
            "initial_drogue_residual_rms_m": self.initial_drogue_residual_rms_m,
            "periodicity_error_m": self.periodicity_error_m,
            "min_tension_N": self.min_tension_N,
            "iterations": self.iterations,
            "forward_simulations": self.forward_simulations,
            "rk4_steps": self.rk4_steps,
            "wall_time_s": self.wall_time_s,
            "status": self.status,
            "message": self.message,
        }


def record_period_count(record_t: np.ndarray, record_drogue: np.ndarray) -> int:
    """Whole periods in a record, from the strongest horizontal Fourier term (at least 1)."""
    d = np.asarray(record_drogue, float)
    spec = np.abs(np.fft.rfft(d[:, 0] - d[:, 0].mean())) + np.abs(np.fft.rfft(d[:, 1] - d[:, 1].mean()))
    return max(1, int(np.argmax(spec[1:]) + 1))


#: Fixed low-pass frequencies [rad/s] of the extra flatness-inverse candidates for the initial guess.
GUESS_CUTOFFS_RAD_S = (1.25, 0.8, 0.5)


def _candidates(initial, record_t, record_drogue, model, period_s, harmonics):
    """Initial guesses [(label, FourierOrbit, q0, v0)] (None: spectral inverses of the record)."""
    if isinstance(initial, PeriodicFit):
        return [("fit", _resize(initial.orbit, harmonics), initial.initial_positions_m,
                 initial.initial_velocities_m_s)]  # fmt: skip
    if isinstance(initial, FourierOrbit):
        orbit = _resize(initial, harmonics)
        p, v, _ = orbit(np.array([record_t[0]]))
        q0, v0 = straight_hanging_state(p[0], model.cable)
        return [("orbit", orbit, q0, v0 + v[0])]
    if initial is not None:  # a FlatnessTrajectory on record_t
        q0, v0 = initial.initial_cable_state()
        orbit = FourierOrbit.from_samples(record_t, initial.tow_position_m, period_s, harmonics)
        return [("trajectory", orbit, q0, v0)]

    path = SampledPath(record_t, record_drogue, periodic=True)
    out = []
    for cut in (None, *GUESS_CUTOFFS_RAD_S):
        kw = {} if cut is None else {"cutoff_rad_s": cut, "passband": 0.9}
        tr = invert(path, model, record_t, **kw)
        q0, v0 = tr.initial_cable_state()
        label = "inverse per-link" if cut is None else f"inverse {cut} rad/s"
        for k in sorted({1, harmonics}):
            orbit = _resize(FourierOrbit.from_samples(record_t, tr.tow_position_m, period_s, k), harmonics)
            out.append((f"{label}, {k} harmonics", orbit, q0, v0))
    return out


def _settle(candidate, record, spin: PeriodicForwardModel, one: PeriodicForwardModel, corrections: int):
    """Spin a candidate up to its periodic response and shift it so the mean drogue matches the record.

    A horizontal or vertical shift of the orbit moves the drogue by about as much (the wind only
    varies with altitude), so ``corrections`` fixed-point steps remove the guess's offset.
    Returns (misfit RMS [m], orbit, q0, v0).
    """
    label, orbit, q0, v0 = candidate
    coef = orbit.coefficients_m.copy()
    best = None
    for i in range(corrections + 1):
        _, q1, v1, _ = spin.run(q0, v0, coef)
        drogue, q2, v2, _ = one.run(q1, v1, coef)
        rms = float(np.sqrt(np.mean(np.sum((drogue - record) ** 2, axis=1))))
        if not np.isfinite(rms):
            break
        if best is None or rms < best[0]:
            best = (rms, FourierOrbit(orbit.t0_s, orbit.period_s, coef.copy()), q2, v2)
        if i < corrections:
            shift = record.mean(axis=0) - drogue.mean(axis=0)
            coef[0] += shift
            q0, v0 = q2 + shift, v2
    return best


def _resize(orbit: FourierOrbit, harmonics: int) -> FourierOrbit:
    coef = np.zeros((2 * harmonics + 1, 3))
    keep = min(coef.shape[0], orbit.coefficients_m.shape[0])
    coef[:keep] = orbit.coefficients_m[:keep]
    return FourierOrbit(orbit.t0_s, orbit.period_s, coef)


def fit_periodic_towplane(
    record_t: np.ndarray,
    record_drogue: np.ndarray,
    model: CableModel,
    *,
    period_s: float | None = None,
    harmonics: int = DEFAULT_HARMONICS,
    initial=None,
    spinup_periods: int = 10,
    offset_corrections: int = 3,
    periodic_tolerance_m: float = 1e-9,
    max_periodic_iterations: int = 12,
    regularisation: float = REGULARISATION,
    max_iterations: int = 20,
    tolerance: float = 1e-3,
    step_tolerance_m: float = 1e-5,
    verbose: bool = False,
) -> PeriodicFit:
    """Fit the tow-point orbit whose forward simulation reproduces a periodic drogue record.

    Parameters
    ----------
    record_t : numpy.ndarray, shape (N,)
        Uniform sample times covering whole orbit periods (the sample after the last would be
        the first again), as for ``SampledPath(..., periodic=True)``.
    record_drogue : numpy.ndarray, shape (N, 3)
        Drogue positions (ENU) [m].
    model : CableModel
        The cable, its atmosphere and wind.
    period_s : float, optional
        Orbit period T; default: the record's duration over its number of periods
        (:func:`record_period_count`).
    harmonics : int
        Harmonics K of the tow-point Fourier series.
    initial : FlatnessTrajectory, PeriodicFit or FourierOrbit, optional
        Initial guess. Default: the spectral flatness inverse of the record
        (:func:`cosim.planning.flatness.invert` on a periodic :class:`cosim.planning.paths.SampledPath`), its
        tow path projected onto the K harmonics and its initial cable state.
    spinup_periods : int
        Before fitting, the initial cable state is replaced by the state after this many periods
        under the initial orbit (close to that orbit's periodic response).
    offset_corrections : int
        Shifts of each initial orbit by the mean drogue misfit before the best guess (smallest
        forward misfit) is chosen.
    periodic_tolerance_m : float
        The cable state is periodic when X(P T) - X0 is below this in every chain coordinate [m].
    max_periodic_iterations : int
        Largest number of chord-Newton runs per periodic-state solve.
    regularisation : float
        Tikhonov weight on harmonics >= 2, growing as (k/K)^2.
    max_iterations : int
        Largest number of Jacobian evaluations.
    tolerance : float
        Stop when an iteration lowers the misfit by less than this fraction.
    step_tolerance_m : float
        ... or changes no Fourier coefficient by more than this [m].

    Returns
    -------
    PeriodicFit
    """
    start = time.perf_counter()
    t = np.asarray(record_t, float)
    rec = np.asarray(record_drogue, float)
    if t.ndim != 1 or rec.shape != (t.size, 3) or t.size < 8:
        raise ValueError("need record_t (N,) and record_drogue (N, 3) with N >= 8")
    dts = np.diff(t)
    dt = float(dts.mean())
    if np.ptp(dts) > 1e-9 * dt:
        raise ValueError("record_t must be uniformly spaced")
    N = t.size
    if period_s is None:
        period_s = N * dt / record_period_count(t, rec)
    periods = N * dt / period_s
    if abs(periods - round(periods)) > 1e-6 or round(periods) < 1:
        raise ValueError(f"the record spans {periods:.6f} periods of {period_s} s; it must be whole periods")
    n = model.links
    nc = 3 * (2 * harmonics + 1)
    omega = 2.0 * math.pi / period_s
    vel_scale = 1.0 / omega  # velocities enter the unknowns and periodicity rows in metres

    fm = PeriodicForwardModel(model, dt, N, omega)
    spin = PeriodicForwardModel(model, dt, max(1, int(round(spinup_periods * period_s / dt))), omega)
    guesses = []
    for cand in _candidates(initial, t, rec, model, period_s, harmonics):
        cand = (cand[0], FourierOrbit(float(t[0]), float(period_s), cand[1].coefficients_m), *cand[2:])
        settled = _settle(cand, rec, spin, fm, offset_corrections)
        if settled is not None:
            guesses.append((settled[0], cand[0], *settled[1:]))
    if not guesses:
        raise ValueError("no initial guess gives a finite forward run")
    _, initial_label, orbit0, q0, v0 = min(guesses, key=lambda g: g[0])
    runs_spin = spin.runs
    k_of_row = np.repeat(np.r_[0, np.repeat(np.arange(1, harmonics + 1), 2)], 3)
    reg_w = regularisation * np.where(k_of_row >= 2, (k_of_row / max(harmonics, 1)) ** 2, 0.0)
    w_d = 1.0 / math.sqrt(N)
    chain = ChainCoordinates(orbit0(t[:1])[0][0], q0, model.link_length_m)
    basis0 = _basis(harmonics, omega, np.zeros(1))
    ny = 4 * n

    def period_map(C, Y):
        """Drogue records (B, N, 3) and end states in chain coordinates (B, 4n) for (B, nc), (B, 4n)."""
        coefs = C.reshape(-1, 2 * harmonics + 1, 3)
        top_p = np.einsum("k,bki->bi", basis0[0][0], coefs)
        top_v = np.einsum("k,bki->bi", basis0[1][0], coefs)
        yq = Y[:, : 2 * n].reshape(-1, n, 2)
        yv = Y[:, 2 * n :].reshape(-1, n, 2) / vel_scale
        q, v = chain.to_state(top_p, top_v, yq, yv)
        drogues, qT, vT = fm.run_batch(q, v, coefs)
        YT = np.empty_like(Y)
        for b in range(Y.shape[0]):
            eq, ev = chain.from_state(top_p[b], top_v[b], qT[b], vT[b])
            YT[b] = np.concatenate([eq.ravel(), (ev * vel_scale).ravel()])
        return drogues, YT, q, v

    def jacobian(c, y):
        """Forward-difference Jacobians of the drogue rows and of the period map, at (c, y)."""
        X = np.concatenate([c, y])
        nx = X.size
        Xs = np.repeat(X[None, :], nx + 1, axis=0)
        Xs[np.arange(1, nx + 1), np.arange(nx)] += FD_STEP_M
        drogues, YT, _, _ = period_map(Xs[:, :nc], Xs[:, nc:])
        D = ((drogues[1:] - drogues[0]).reshape(nx, -1) / FD_STEP_M).T * w_d
        P = ((YT[1:] - YT[0]) / FD_STEP_M).T
        return D[:, :nc], D[:, nc:], P[:, :nc], P[:, nc:] - np.eye(ny)

    def periodic_state(c, y, Pc_inv):
        """Chord-Newton solve of X(P T) = X0 for the cable state under orbit c (one run per iteration)."""
        best = None
        for _ in range(max_periodic_iterations):
            drogue, YT, _, _ = period_map(c[None, :], y[None, :])
            gap = YT[0] - y
            size = float(np.max(np.abs(gap)))
            if best is None or size < best[0]:
                best = (size, y, drogue[0])
            if size < periodic_tolerance_m or size > 10.0 * best[0]:
                break
            y = y - Pc_inv @ gap
        return best

    def misfit(c, drogue):
        return np.concatenate([w_d * (drogue - rec).ravel(), reg_w * c])

    c = orbit0.coefficients_m.ravel().copy()
    yq0, yv0 = chain.from_state(*[arr[0] for arr in orbit0(t[:1])[:2]], q0, v0)
    y = np.concatenate([yq0.ravel(), (yv0 * vel_scale).ravel()])
    drogue0, _, _, _ = period_map(c[None, :], y[None, :])
    initial_rms = float(np.sqrt(np.mean(np.sum((drogue0[0] - rec) ** 2, axis=1))))
    mu = 1e-6
    iterations, status, message = 0, 0, "maximum number of Jacobian evaluations reached"
    cost = None
    for _ in range(max_iterations):
        Dc, Dy, Pc, Py = jacobian(c, y)
        iterations += 1
        Py_inv = np.linalg.inv(Py)
        if cost is None:  # first pass: make the initial state periodic
            gap, y, drogue = periodic_state(c, y, Py_inv)
            r = misfit(c, drogue)
            cost = 0.5 * float(r @ r)
            continue
        # reduced Jacobian of the drogue rows with the periodic state eliminated: dy = -Py^-1 Pc dc
        J = np.vstack([Dc - Dy @ (Py_inv @ Pc), np.diag(reg_w)])
        d = np.linalg.norm(J, axis=0)
        d[d == 0] = 1.0
        U, S, Vt = np.linalg.svd(J / d, full_matrices=False)
        g = U.T @ r
        improved = False
        for _attempt in range(10):
            dc = -(Vt.T @ (S * g / (S * S + mu * S[0] ** 2))) / d
            c_new = c + dc
            gap, y_new, drogue_new = periodic_state(c_new, y - Py_inv @ (Pc @ dc), Py_inv)
            r_new = misfit(c_new, drogue_new)
            cost_new = 0.5 * float(r_new @ r_new)
            if np.isfinite(cost_new) and cost_new < cost:
                improved = True
                break
            mu *= 10.0
        if verbose:
            print(
                f"GN {iterations}: cost {cost:.6e} -> {cost_new:.6e}, mu {mu:.1e}, periodic gap {gap:.1e}, "
                f"cond {S[0] / S[-1]:.2e}, |dc| {np.abs(dc).max():.3g}"
            )
        if not improved:
            status, message = 2, "no step lowers the misfit (round-off floor)"
            break
        gain = (cost - cost_new) / cost
        c, y, r, cost, drogue = c_new, y_new, r_new, cost_new, drogue_new
        mu = max(mu / 10.0, 1e-15)
        if gain < tolerance or np.max(np.abs(dc)) < step_tolerance_m:
            status, message = 1, "converged (misfit reduction or step below tolerance)"
            break
    coef = c.reshape(2 * harmonics + 1, 3)
    _, _, qf, vf = period_map(c[None, :], y[None, :])
    qf, vf = qf[0], vf[0]
    orbit = FourierOrbit(float(t[0]), float(period_s), coef)
    drogue, qT, vT, min_tau = fm.run(qf, vf, coef)
    p, v, a = orbit(t)
    return PeriodicFit(
        time_s=t,
        tow_position_m=p,
        tow_velocity_m_s=v,
        tow_acceleration_m_s2=a,
        orbit=orbit,
        initial_positions_m=qf,
        initial_velocities_m_s=vf,
        drogue_m=drogue,
        drogue_residual_m=np.linalg.norm(drogue - rec, axis=1),
        periodicity_error_m=float(np.max(np.linalg.norm(qT - qf, axis=1))),
        min_tension_N=min_tau,
        harmonics=harmonics,
        iterations=iterations,
        forward_simulations=fm.runs + runs_spin,
        rk4_steps=fm.rk4_steps + spin.rk4_steps,
        wall_time_s=time.perf_counter() - start,
        status=status,
        message=message,
        initial_drogue_residual_rms_m=initial_rms,
        initial_guess=initial_label,
    )
