"""Optimisation-based inverse for periodic records: fit the towplane orbit through the forward model.

The flatness inverse (:mod:`cosim.planning.flatness`) runs the cable *up*, which amplifies content near
the links' cut-off frequencies exponentially (docs/architecture.md section 5). In wind, a drogue record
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

import numpy as np

from cosim.physics.cable import CableModel, straight_hanging_state
from cosim.planning.flatness import invert
from cosim.planning.paths import SampledPath
from cosim.planning.periodic_state import (
    ChainCoordinates,
    FourierOrbit,
    PeriodicForwardModel,
    PeriodMap,
)

__all__ = [
    "ChainCoordinates",
    "FourierOrbit",
    "PeriodicFit",
    "PeriodicForwardModel",
    "fit_in_rising_wind",
    "fit_periodic_towplane",
    "record_period_count",
]

#: Default number of harmonics of the tow-point orbit.
DEFAULT_HARMONICS = 8
#: Default Tikhonov weight on harmonics >= 2 [dimensionless, metres of drogue per metre of coefficient].
REGULARISATION = 1e-6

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
        return [("fit", initial.orbit.resized(harmonics), initial.initial_positions_m,
                 initial.initial_velocities_m_s)]  # fmt: skip
    if isinstance(initial, FourierOrbit):
        orbit = initial.resized(harmonics)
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
            orbit = FourierOrbit.from_samples(record_t, tr.tow_position_m, period_s, k).resized(harmonics)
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
        spun = spin.run(q0, v0, coef)
        drogue, _, q2, v2, _ = one.run(spun.final_positions_m, spun.final_velocities_m_s, coef)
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
    omega = 2.0 * math.pi / period_s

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
    k_of_row = np.repeat(np.r_[0, np.repeat(np.arange(1, harmonics + 1), 2)], 3)
    reg_w = regularisation * np.where(k_of_row >= 2, (k_of_row / max(harmonics, 1)) ** 2, 0.0)
    w_d = 1.0 / math.sqrt(N)
    chain = ChainCoordinates(orbit0(t[:1])[0][0], q0, model.link_length_m)
    pmap = PeriodMap(model, period_s, harmonics, dt, N, chain)

    def periodic_state(c, y, Py_inv):
        """Chord-Newton solve of X(P T) = X0 under orbit c: (gap, y, drogue)."""
        gap, y, run, _ = pmap.periodic(
            c, y, Py_inv, tolerance_m=periodic_tolerance_m, max_iterations=max_periodic_iterations
        )
        return gap, y, run.drogue_m[0]

    def misfit(c, drogue):
        return np.concatenate([w_d * (drogue - rec).ravel(), reg_w * c])

    c = orbit0.coefficients_m.ravel().copy()
    y = pmap.coordinates(c, q0, v0)
    drogue0 = pmap.run(c, y).drogue_m
    initial_rms = float(np.sqrt(np.mean(np.sum((drogue0[0] - rec) ** 2, axis=1))))
    mu = 1e-6
    iterations, status, message = 0, 0, "maximum number of Jacobian evaluations reached"
    cost = None
    for _ in range(max_iterations):
        if cost is None:  # first pass: make the initial state periodic (its coefficient columns unused)
            jac = pmap.jacobian(c, y, coefficients=False)
            iterations += 1
            gap, y, drogue = periodic_state(c, y, np.linalg.inv(jac.state_y))
            r = misfit(c, drogue)
            cost = 0.5 * float(r @ r)
            continue
        jac = pmap.jacobian(c, y)
        Dc, Dy, Pc, Py = w_d * jac.drogue_c, w_d * jac.drogue_y, jac.state_c, jac.state_y
        iterations += 1
        Py_inv = np.linalg.inv(Py)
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
    qf, vf = (x[0] for x in pmap.state(c, y))
    orbit = FourierOrbit(float(t[0]), float(period_s), coef)
    drogue, _, qT, _, min_tau = fm.run(qf, vf, coef)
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
        min_tension_N=float(min_tau),
        harmonics=harmonics,
        iterations=iterations,
        forward_simulations=fm.runs + spin.runs + pmap.forward.runs,
        rk4_steps=fm.rk4_steps + spin.rk4_steps + pmap.forward.rk4_steps,
        wall_time_s=time.perf_counter() - start,
        status=status,
        message=message,
        initial_drogue_residual_rms_m=initial_rms,
        initial_guess=initial_label,
    )


def fit_in_rising_wind(
    record_t: np.ndarray,
    record_drogue: np.ndarray,
    model: CableModel,
    *,
    wind_scales: tuple[float, ...] = (0.25, 0.4, 0.55, 0.7, 0.85, 1.0),
    stage_iterations: int = 5,
    max_iterations: int = 15,
    log=None,
    **options,
) -> tuple[PeriodicFit, list[dict]]:
    """:func:`fit_periodic_towplane` in the model's wind, reached by continuation from a weaker wind.

    In a strong wind the spectral inverse is too far from the answer for the fit to start from it
    (docs/architecture.md section 5). The fit is made first with the wind scaled by ``wind_scales[0]``, and
    each later scale starts from the previous fit (orbit and cable state); the last should be 1.
    The intermediate fits take at most `stage_iterations` Jacobians (they need only be close),
    the last at most `max_iterations`; `options` go to :func:`fit_periodic_towplane`.

    Returns
    -------
    (PeriodicFit, list of dict)
        The fit at the last scale, and one summary per stage (``wind_scale``, ``residual_rms_m``,
        ``residual_max_m``, ``converged``, ``iterations``, ``wall_time_s``).
    """
    fit = None
    stages = []
    for k, scale in enumerate(wind_scales):
        scaled = CableModel(model.cable, model.drogue, model.atmosphere, model.wind.scaled(scale),
                            gravity=model.gravity)  # fmt: skip
        iterations = max_iterations if k == len(wind_scales) - 1 else stage_iterations
        fit = fit_periodic_towplane(record_t, record_drogue, scaled, initial=fit, max_iterations=iterations,
                                    **options)  # fmt: skip
        stages.append(
            {
                "wind_scale": float(scale),
                "residual_rms_m": fit.drogue_residual_rms_m,
                "residual_max_m": fit.drogue_residual_max_m,
                "converged": fit.converged,
                "iterations": fit.iterations,
                "wall_time_s": fit.wall_time_s,
            }
        )
        if log is not None:
            log(
                f"forward fit at {scale:g} x the wind: drogue residual {fit.drogue_residual_rms_m:.2g} m "
                f"rms, {fit.drogue_residual_max_m:.2g} m max ({fit.iterations} Jacobians, "
                f"{fit.wall_time_s:.0f} s)"
            )
    return fit, stages
