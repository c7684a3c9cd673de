"""Towplane orbits for a steady wind: the plain orbits and the optimised orbit that keeps the drogue level.

In a wind that varies with height, a towplane on a plain circle makes the drogue bob: the top of
the cable sees its airspeed modulated once per orbit, and the tow-point-to-drogue distance
changes around the orbit (paper section 4.2; DESIGN.md section 3). Moving the orbit's centre
moves the drogue with it and changes nothing; what changes the bobbing is the orbit's shape and
timing over a revolution.

Plain orbits (two ways to fly a circle in wind)
    :func:`ground_timed_circle`: constant angular rate over the ground (the paper's prescribed
    kinematics; the airspeed then varies by twice the wind). :func:`airspeed_held_circle`: the
    ground circle flown at a constant airspeed (what a pilot or the autopilot's orbit mode does;
    the angular rate varies, the period is longer than 2 pi R / V). Both are returned as
    :class:`cosim.planning.periodic_state.FourierOrbit` paths.

The optimised orbit (:func:`optimise_wind_orbit`)
    A periodic tow-point path over the period T, the Cartesian Fourier series of
    :class:`~cosim.planning.periodic_state.FourierOrbit` with K harmonics in east, north and up
    (radius, altitude and phase-rate variations up to harmonic K - 1 are combinations of these;
    :func:`polar_reading` gives them back). Its coefficients are chosen through the forward cable
    model: the objective is evaluated on the *periodic steady state* of the cable under the path
    (:mod:`cosim.planning.periodic_state`), and its gradient is the reduced Jacobian
    ``D_c - D_x (P_x - I)^-1 P_c`` of the drogue with respect to the coefficients, the periodic
    state eliminated. Objectives:

    - ``"excursion"``: the drogue's peak-to-peak altitude over the period, minimised in epigraph
      form (bounds u >= z_k >= l at every sample, minimise u - l: smooth for SLSQP);
    - ``"circle"``: the mean square distance of the drogue from a horizontal circle whose centre,
      radius and altitude are free, with the vertical part weighted by ``vertical_weight``.

    Constraints: every check of :func:`cosim.planning.limits.check_limits` (bank, airspeed band,
    load factor, lift coefficient, dV/dt, climb rate, thrust up to full throttle and down to
    idle, led by the engine's lags when the limits give them) at every sample, with the tow
    force of the periodic state; their gradients by finite differences of the point-mass check
    with the tow force moved along its reduced Jacobian. The optimiser is SLSQP
    (:func:`scipy.optimize.minimize`) with these exact-model gradients. Free coefficients: all
    but the horizontal mean (translation invariance), the mean altitude (the towplane's altitude
    is given; left free, the optimiser lowers the whole orbit into weaker wind, the drogue below
    the ground) and the sine term of the east first harmonic (the time origin: a time shift of
    a periodic path changes nothing).

    The optimum is verified independently on a fine grid: one period at T / ``fine_steps`` from
    its periodic state, every limit checked by :func:`~cosim.planning.limits.check_limits`; the
    report lists the active limits (those within ``active_tolerance`` of their bound).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cosim.physics.atmosphere import WindField
from cosim.physics.cable import CableModel
from cosim.planning.circle_fit import fit_circle
from cosim.planning.limits import Limits, LimitsReport, TowplaneModel, check_limits
from cosim.planning.periodic_state import (
    ChainCoordinates,
    FourierOrbit,
    PeriodicForwardModel,
    PeriodicState,
    PeriodMap,
    periodic_steady_state,
)
from cosim.planning.planner import MARGIN_SCALES

#: The optimiser's objectives.
OBJECTIVES = ("excursion", "circle")
#: Scale of the drogue-altitude bound rows of the excursion objective [m].
ALTITUDE_BOUND_SCALE_M = 10.0
#: Finite-difference step of the limit margins in the orbit's coefficients [m].
MARGIN_FD_STEP_M = 1e-3


# --------------------------------------------------------------------------- plain orbits
@dataclass(frozen=True)
class CircleGeometry:
    """A ground circle, optionally tilted: the shape of a plain orbit, without its timing.

    Position at orbit phase theta (from east about the centre)::

        (cx + R cos theta, cy + R sin theta, z0 + A cos(theta - theta_A))

    Parameters
    ----------
    radius_m, altitude_m : float
        R and the mean altitude z0 [m].
    center_m : tuple of float
        (cx, cy) [m].
    tilt_amplitude_m, tilt_phase_rad : float
        A [m] and theta_A, the phase where the orbit is highest [rad].
    """

    radius_m: float
    altitude_m: float
    center_m: tuple[float, float] = (0.0, 0.0)
    tilt_amplitude_m: float = 0.0
    tilt_phase_rad: float = 0.0

    def positions(self, theta: np.ndarray) -> np.ndarray:
        """Points (k, 3) at phases `theta` (k,)."""
        theta = np.asarray(theta, float)
        return np.stack(
            [
                self.center_m[0] + self.radius_m * np.cos(theta),
                self.center_m[1] + self.radius_m * np.sin(theta),
                self.altitude_m + self.tilt_amplitude_m * np.cos(theta - self.tilt_phase_rad),
            ],
            axis=1,
        )

    def tangents(self, theta: np.ndarray) -> np.ndarray:
        """The derivative of the position with respect to the phase, (k, 3)."""
        theta = np.asarray(theta, float)
        return np.stack(
            [
                -self.radius_m * np.sin(theta),
                self.radius_m * np.cos(theta),
                -self.tilt_amplitude_m * np.sin(theta - self.tilt_phase_rad),
            ],
            axis=1,
        )


def ground_timed_circle(
    geometry: CircleGeometry,
    period_s: float,
    *,
    direction: int = 1,
    phase_rad: float = 0.0,
    t0_s: float = 0.0,
) -> FourierOrbit:
    """The orbit flown at a constant angular rate (phase `phase_rad` at `t0_s`): one harmonic, exactly.

    Parameters
    ----------
    geometry : CircleGeometry
    period_s : float
        One revolution [s].
    direction : {+1, -1}
        +1 counter-clockwise seen from above.
    phase_rad : float
        Phase of the tow point at `t0_s`.
    t0_s : float
        Time origin of the series.
    """
    s = np.arange(8) * (period_s / 8)
    theta = phase_rad + direction * 2 * math.pi * s / period_s
    orbit = FourierOrbit.from_samples(s, geometry.positions(theta), period_s, 1)
    return FourierOrbit(float(t0_s), float(period_s), orbit.coefficients_m)


def airspeed_phase_rate(
    geometry: CircleGeometry, theta: np.ndarray, airspeed_m_s: float, wind_m_s: np.ndarray, direction: int = 1
) -> np.ndarray:
    """The phase rate d theta / dt [rad/s] of an orbit flown at constant airspeed in a uniform wind.

    With the unit tangent t of the path in the direction of flight, the ground speed s along it
    solves ``|s t - w| = V``: ``s = w.t + sqrt(V^2 - |w|^2 + (w.t)^2)``, and
    d theta / dt = direction s / |d position / d theta|.

    Raises
    ------
    ValueError
        If the wind is as fast as the airspeed (the orbit cannot be flown).
    """
    tangent = geometry.tangents(theta)
    length = np.linalg.norm(tangent, axis=1)
    wind = np.asarray(wind_m_s, float)[:3]
    along = direction * (tangent @ wind) / length
    disc = airspeed_m_s**2 - float(wind @ wind) + along * along
    if np.any(disc <= 0):
        raise ValueError("the wind is faster than the airspeed: the orbit cannot be flown")
    return direction * (along + np.sqrt(disc)) / length


def airspeed_held_circle(
    geometry: CircleGeometry,
    airspeed_m_s: float,
    wind: WindField,
    *,
    direction: int = 1,
    phase_rad: float = 0.0,
    t0_s: float = 0.0,
    harmonics: int = 16,
) -> FourierOrbit:
    """The orbit flown at a constant airspeed in the wind at its mean altitude.

    The time per radian, 1 / |d theta / dt| from :func:`airspeed_phase_rate`, is a smooth periodic
    function of the phase; its Fourier series integrates exactly to the time law t(theta) and the
    period. The phase at uniform times follows by Newton's method on that law, and the path is the
    least-squares Fourier series of `harmonics` harmonics through those samples (16 harmonics
    hold the airspeed to 1e-10 m/s in the paper's light wind).
    """
    wind_top = wind.velocity(geometry.altitude_m)

    def time_per_radian(u: np.ndarray) -> np.ndarray:
        theta = phase_rad + direction * u
        return 1.0 / np.abs(airspeed_phase_rate(geometry, theta, airspeed_m_s, wind_top, direction))

    m = 512
    spectrum = np.fft.rfft(time_per_radian(2 * math.pi * np.arange(m) / m)) / m
    mean = float(spectrum[0].real)
    k = np.arange(1, spectrum.size)
    weights = np.where(k < m / 2, 2.0, 1.0) * spectrum[1:]

    def elapsed(u: np.ndarray) -> np.ndarray:  # t(u): the time per radian integrated from 0 to u
        waves = (np.exp(1j * np.outer(u, k)) - 1.0) / (1j * k)
        return mean * u + (waves @ weights).real

    period = 2 * math.pi * mean
    samples = 8 * harmonics + 8
    t = np.arange(samples) * period / samples
    u = t / mean
    for _ in range(20):
        step = (t - elapsed(u)) / time_per_radian(u)
        u = u + step
        if np.max(np.abs(step)) < 1e-14:
            break
    orbit = FourierOrbit.from_samples(t, geometry.positions(phase_rad + direction * u), period, harmonics)
    return FourierOrbit(float(t0_s), period, orbit.coefficients_m)


# --------------------------------------------------------------------------- measures of a drogue record
def circle_deviation(drogue_m: np.ndarray, vertical_weight: float = 1.0) -> dict[str, Any]:
    """The drogue's deviation from its best horizontal circle over a record (N, 3).

    The circle is the least-squares circle of the horizontal track (:func:`fit_circle`) at the
    mean altitude; the deviation at a sample is sqrt(radial^2 + w vertical^2).
    """
    fit = fit_circle(drogue_m[:, 0], drogue_m[:, 1])
    radial = np.hypot(drogue_m[:, 0] - fit.center_m[0], drogue_m[:, 1] - fit.center_m[1]) - fit.radius_m
    vertical = drogue_m[:, 2] - drogue_m[:, 2].mean()
    deviation = np.sqrt(radial**2 + vertical_weight * vertical**2)
    return {
        "circle_deviation_rms_m": float(np.sqrt(np.mean(deviation**2))),
        "circle_radius_m": fit.radius_m,
        "circle_center_m": list(fit.center_m),
        "radial_deviation_rms_m": float(np.sqrt(np.mean(radial**2))),
        "vertical_deviation_rms_m": float(np.sqrt(np.mean(vertical**2))),
    }


def polar_reading(orbit: FourierOrbit, samples: int = 720) -> dict[str, list[float]]:
    """Radius, altitude and phase rate of a tow-point path about its mean centre: [min, max] of each."""
    t = orbit.t0_s + np.arange(samples) * orbit.period_s / samples
    p, v, _ = orbit(t)
    rel = p[:, :2] - orbit.coefficients_m[0, :2]
    radius = np.hypot(rel[:, 0], rel[:, 1])
    rate = (rel[:, 0] * v[:, 1] - rel[:, 1] * v[:, 0]) / radius**2
    return {
        "radius_m": [float(radius.min()), float(radius.max())],
        "altitude_m": [float(p[:, 2].min()), float(p[:, 2].max())],
        "phase_rate_rad_s": [float(rate.min()), float(rate.max())],
    }


# --------------------------------------------------------------------------- the optimised orbit
def limit_margins(report: LimitsReport, names: tuple[str, ...]) -> np.ndarray:
    """The scaled margins (:data:`cosim.planning.planner.MARGIN_SCALES`) of the named checks, concatenated."""
    rows = [report.checks[name].margin / MARGIN_SCALES.get(name, 1.0) for name in names]
    out = np.concatenate(rows)
    return np.where(np.isfinite(out), out, -1e6)


@dataclass
class WindOrbit:
    """Result of :func:`optimise_wind_orbit`.

    Attributes
    ----------
    orbit : FourierOrbit
        The optimised tow-point path.
    state : PeriodicState
        The cable's periodic response to it (the optimiser's grid).
    start_state : PeriodicState
        The response to the starting (plain) orbit.
    objective : str
    limits : Limits
    report : LimitsReport
        Every limit on the fine grid (one period at T / ``fine_steps``, tow force of a forward
        run at that step from the periodic state).
    fine_drogue_m : numpy.ndarray
        The drogue on the fine grid.
    active_limits : list of str
        Checks whose worst margin is within the active tolerance of the bound.
    success : bool
        SLSQP converged and the fine-grid check holds.
    message : str
    iterations, jacobians, forward_runs : int
        SLSQP iterations, full Jacobians (one batch of nc + 4n + 1 one-period runs each) and
        one-period forward runs in all.
    wall_time_s : float
    history : list of dict
        Per SLSQP iteration: excursion, circle deviation, worst scaled margin.
    """

    orbit: FourierOrbit
    state: PeriodicState
    start_state: PeriodicState
    objective: str
    limits: Limits
    report: LimitsReport
    fine_drogue_m: np.ndarray
    active_limits: list[str]
    success: bool
    message: str
    iterations: int
    jacobians: int
    forward_runs: int
    wall_time_s: float
    history: list[dict[str, float]] = field(default_factory=list)

    @property
    def excursion_m(self) -> float:
        """The drogue's peak-to-peak altitude on the fine grid [m]."""
        return float(np.ptp(self.fine_drogue_m[:, 2]))

    @property
    def start_excursion_m(self) -> float:
        """The same for the starting orbit (the optimiser's grid) [m]."""
        return self.start_state.drogue_excursion_m

    @property
    def reduction(self) -> float:
        """1 - excursion / starting excursion."""
        return 1.0 - self.excursion_m / self.start_excursion_m

    @property
    def feasible(self) -> bool:
        """Every limit holds on the fine grid and the cable stays taut."""
        return bool(self.report.feasible and self.state.min_tension_N > 0)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready facts (the orbit's coefficients included)."""
        checks = {}
        for name, c in self.report.checks.items():
            checks[name] = {
                "limit": float(c.limit) if np.ndim(c.limit) == 0 else None,
                "worst_value": c.worst_value,
                "worst_time_s": c.worst_time_s,
                "worst_margin": c.worst_margin,
                "ok": c.ok,
                "active": name in self.active_limits,
            }
        return {
            "objective": self.objective,
            "success": self.success,
            "feasible": self.feasible,
            "message": self.message,
            "excursion_m": self.excursion_m,
            "start_excursion_m": self.start_excursion_m,
            "reduction": self.reduction,
            **circle_deviation(self.fine_drogue_m),
            "start_circle_deviation_rms_m": circle_deviation(self.start_state.drogue_m)[
                "circle_deviation_rms_m"
            ],
            "active_limits": self.active_limits,
            "limits": checks,
            "min_tension_N": self.state.min_tension_N,
            "polar": polar_reading(self.orbit),
            "orbit": self.orbit.to_dict(),
            "periodic_state": self.state.to_dict(),
            "iterations": self.iterations,
            "jacobians": self.jacobians,
            "forward_runs": self.forward_runs,
            "wall_time_s": self.wall_time_s,
        }


@dataclass
class _Point:
    """One evaluated orbit: coefficients, periodic state, limit margins (and gradients, once asked)."""

    c: np.ndarray
    y: np.ndarray
    drogue: np.ndarray
    force: np.ndarray
    margins: np.ndarray
    min_tension: float
    finite: bool
    drogue_jacobian: np.ndarray | None = None
    margin_jacobian: np.ndarray | None = None


def optimise_wind_orbit(
    model: CableModel,
    start: FourierOrbit,
    limits: Limits,
    *,
    objective: str = "excursion",
    harmonics: int = 4,
    steps_per_period: int = 160,
    vertical_weight: float = 1.0,
    aircraft: TowplaneModel | None = None,
    start_state: PeriodicState | tuple[np.ndarray, np.ndarray] | None = None,
    maxiter: int = 80,
    ftol: float = 1e-6,
    safety: float = 0.01,
    fine_steps_per_period: int = 1600,
    active_tolerance: float = 0.05,
    periodic_tolerance_m: float = 1e-7,
    variable_scale_m: float = 10.0,
    state_jacobian_every: int = 3,
    log: Callable[[str], None] | None = None,
) -> WindOrbit:
    """The periodic towplane path of period ``start.period_s`` that keeps the drogue most level.

    Parameters
    ----------
    model : CableModel
        The cable, its air and the steady wind.
    start : FourierOrbit
        The starting path (a plain orbit: :func:`ground_timed_circle`); its period is kept, its
        harmonics are resized to `harmonics`.
    limits : Limits
        The towplane's limits; every check that is not None is a constraint at every sample.
    objective : {"excursion", "circle"}
        Peak-to-peak drogue altitude, or mean square deviation from a free horizontal circle.
    harmonics : int
        K of the optimised series (3 (2K + 1) - 4 free coefficients).
    steps_per_period : int
        Samples N of the optimiser's grid (objective rows, constraint rows, the forward model's
        record step T / N).
    vertical_weight : float
        Weight of the vertical deviation in the circle objective.
    aircraft : TowplaneModel, optional
        The point-mass towplane of the limit checks.
    start_state : PeriodicState or (positions, velocities), optional
        The periodic state of `start` (or a cable state to spin up from) if known.
    maxiter, ftol : int, float
        SLSQP's iteration limit and its tolerance on the scaled objective.
    safety : float
        Each scaled margin must exceed this (0.05 deg of bank with the default scales), so that the
        fine-grid check between the optimiser's samples holds.
    fine_steps_per_period : int
        Samples of the independent check of the optimum.
    active_tolerance : float
        A limit is reported active when its worst scaled margin on the fine grid is below this.
    periodic_tolerance_m : float
        Tolerance of the periodic state at each evaluated orbit (chain coordinates) [m].
    variable_scale_m : float
        SLSQP's unit step in a first-harmonic coefficient (harmonic k: this over k) [m].
    state_jacobian_every : int
        The state columns of the Jacobian (4n of the nc + 4n runs) are recomputed every this
        many gradients and kept in between (1: always fresh, exact reduced gradients).
    log : callable, optional
        Progress lines (one per SLSQP iteration).

    Returns
    -------
    WindOrbit
    """
    from scipy.optimize import minimize

    if objective not in OBJECTIVES:
        raise ValueError(f"objective must be one of {', '.join(OBJECTIVES)}, not {objective!r}")
    begin = time.perf_counter()
    say = log or (lambda _line: None)
    period = float(start.period_s)
    steps = int(steps_per_period)
    dt = period / steps
    shape = (2 * harmonics + 1, 3)
    coef0 = FourierOrbit(start.t0_s, period, start.resized(harmonics).coefficients_m).coefficients_m.ravel()
    free = np.ones(coef0.size, bool)
    free[[0, 1]] = False  # the horizontal mean: moving the orbit moves the drogue with it
    free[2] = False  # the mean altitude: the towplane's altitude is given
    free[2 * 3 + 0] = False  # the east sine of harmonic 1: the time origin
    index = np.flatnonzero(free)
    orbit0 = FourierOrbit(start.t0_s, period, coef0.reshape(shape))
    if not isinstance(start_state, PeriodicState) or start_state.orbit.harmonics != harmonics:
        start_state = periodic_steady_state(
            model, orbit0, steps_per_period=steps,
            initial=start_state if start_state is not None else None,
            tolerance_m=periodic_tolerance_m,
        )  # fmt: skip
    top0 = orbit0(np.array([start.t0_s]))[0][0]
    chain = ChainCoordinates(top0, start_state.positions_m, model.link_length_m)
    pmap = PeriodMap(model, period, harmonics, dt, steps, chain)
    t = start.t0_s + dt * np.arange(steps)
    B, dB, ddB = orbit0.basis(t)
    names = tuple(_check_names(limits))
    count = {"jacobians": 0, "since_state": 0}

    def margins_of(c: np.ndarray, force: np.ndarray) -> np.ndarray:
        C = c.reshape(shape)
        report = check_limits(
            t, B @ C, dB @ C, ddB @ C, force, limits=limits, wind=model.wind, atmosphere=model.atmosphere,
            aircraft=aircraft, gravity=model.gravity, periodic=True,
        )  # fmt: skip
        return limit_margins(report, names) - safety

    y0 = pmap.coordinates(coef0, start_state.positions_m, start_state.velocities_m_s)
    reference = {"c": coef0.copy(), "y": y0}
    first = pmap.jacobian(coef0, reference["y"], coefficients=False)
    reference["inverse"] = np.linalg.inv(first.state_y)
    reference["state"] = (reference["inverse"], first.drogue_y, first.force_y)
    reference["sensitivity"] = np.zeros((first.state_y.shape[0], coef0.size))  # dy/dc, once known
    count["jacobians"] += 1
    cache: dict[bytes, _Point] = {}

    def point(x: np.ndarray) -> _Point:
        key = x.tobytes()
        if key in cache:
            return cache[key]
        c = coef0.copy()
        c[index] = x[: index.size]
        y_guess = reference["y"] + reference["sensitivity"] @ (c - reference["c"])
        try:
            gap, y, run, _ = pmap.periodic(
                c, y_guess, reference["inverse"], tolerance_m=periodic_tolerance_m, max_iterations=12
            )
            if gap > 1e3 * periodic_tolerance_m:  # the chord stalled: a fresh state Jacobian here
                fresh = pmap.jacobian(c, y, coefficients=False)
                count["jacobians"] += 1
                gap, y, run, _ = pmap.periodic(
                    c, y, np.linalg.inv(fresh.state_y), tolerance_m=periodic_tolerance_m, max_iterations=12
                )
            finite = bool(np.all(np.isfinite(run.drogue_m)) and gap < 1e-3)
        except (FloatingPointError, np.linalg.LinAlgError):
            finite, run, y = False, None, y_guess
        if finite:
            drogue, force = run.drogue_m[0], run.tow_force_N[0]
            margins = margins_of(c, force)
            pt = _Point(c, y, drogue, force, margins, float(run.min_tension_N[0]), True)
        else:
            nan = np.full((steps, 3), np.nan)
            pt = _Point(c, y, nan, nan, np.full(steps * len(names), -1e6), -math.inf, False)
        cache[key] = pt
        return pt

    def gradients(x: np.ndarray) -> _Point:
        pt = point(x)
        if pt.drogue_jacobian is not None or not pt.finite:
            return pt
        fresh = count["since_state"] + 1 >= state_jacobian_every
        jac = pmap.jacobian(pt.c, pt.y, state=fresh)
        count["jacobians"] += 1
        if fresh:  # the state blocks: kept for the next iterations (they change slowly with the path)
            reference.update(state=(np.linalg.inv(jac.state_y), jac.drogue_y, jac.force_y))
            count["since_state"] = 0
        else:
            count["since_state"] += 1
        inverse, drogue_y, force_y = reference["state"]
        sensitivity = -inverse @ jac.state_c
        reference.update(c=pt.c.copy(), y=pt.y.copy(), inverse=inverse, sensitivity=sensitivity)
        drogue_j = (jac.drogue_c + drogue_y @ sensitivity)[:, index]
        force_j = (jac.force_c + force_y @ sensitivity)[:, index]
        columns = []
        for i, k in enumerate(index):
            c = pt.c.copy()
            c[k] += MARGIN_FD_STEP_M
            force = pt.force + MARGIN_FD_STEP_M * force_j[:, i].reshape(-1, 3)
            columns.append((margins_of(c, force) - pt.margins) / MARGIN_FD_STEP_M)
        pt.drogue_jacobian = drogue_j
        pt.margin_jacobian = np.stack(columns, axis=1)
        return pt

    nx = index.size
    z_rows = np.arange(steps) * 3 + 2
    scale = max(start_state.drogue_excursion_m, 1.0)

    if objective == "excursion":
        extra0 = np.array([start_state.drogue_m[:, 2].max(), start_state.drogue_m[:, 2].min()])

        def fun(z):
            return (z[nx] - z[nx + 1]) / scale

        def fun_grad(z):
            g = np.zeros(z.size)
            g[nx], g[nx + 1] = 1.0 / scale, -1.0 / scale
            return g

        def extra_rows(z, pt):
            alt = pt.drogue[:, 2]
            return np.concatenate(
                [(z[nx] - alt) / ALTITUDE_BOUND_SCALE_M, (alt - z[nx + 1]) / ALTITUDE_BOUND_SCALE_M]
            )

        def extra_jac(z, pt):
            jz = pt.drogue_jacobian[z_rows] / ALTITUDE_BOUND_SCALE_M
            upper = np.hstack([-jz, np.ones((steps, 1)) / ALTITUDE_BOUND_SCALE_M, np.zeros((steps, 1))])
            lower = np.hstack([jz, np.zeros((steps, 1)), -np.ones((steps, 1)) / ALTITUDE_BOUND_SCALE_M])
            return np.vstack([upper, lower])

    else:
        fit0 = circle_deviation(start_state.drogue_m)
        extra0 = np.array(
            [*fit0["circle_center_m"], fit0["circle_radius_m"], start_state.drogue_m[:, 2].mean()]
        )
        w = float(vertical_weight)

        def residuals(z, pt):
            rel = pt.drogue[:, :2] - z[nx : nx + 2]
            rho = np.hypot(rel[:, 0], rel[:, 1])
            return rel, rho, rho - z[nx + 2], pt.drogue[:, 2] - z[nx + 3]

        def fun(z):
            pt = point(z[:nx])
            if not pt.finite:
                return 1e6
            _, _, radial, vertical = residuals(z, pt)
            return float(np.mean(radial**2 + w * vertical**2)) / scale**2

        def fun_grad(z):
            pt = gradients(z[:nx])
            g = np.zeros(z.size)
            if not pt.finite:
                return g
            rel, rho, radial, vertical = residuals(z, pt)
            J = pt.drogue_jacobian
            unit = rel / rho[:, None]
            d_radial = unit[:, :1] * J[0::3] + unit[:, 1:] * J[1::3]
            g[:nx] = 2.0 * (radial @ d_radial + w * vertical @ J[2::3]) / steps
            g[nx : nx + 2] = -2.0 * (radial @ unit) / steps
            g[nx + 2] = -2.0 * radial.mean()
            g[nx + 3] = -2.0 * w * vertical.mean()
            return g / scale**2

        def extra_rows(z, pt):
            return np.zeros(0)

        def extra_jac(z, pt):
            return np.zeros((0, z.size))

    def constraints(z):
        pt = point(z[:nx])
        return np.concatenate([extra_rows(z, pt), pt.margins])

    def constraints_jac(z):
        pt = gradients(z[:nx])
        if not pt.finite:
            return np.zeros((constraints(z).size, z.size))
        limit_rows = np.hstack([pt.margin_jacobian, np.zeros((pt.margins.size, z.size - nx))])
        return np.vstack([extra_jac(z, pt), limit_rows])

    history: list[dict[str, float]] = []
    best: dict[str, Any] = {"value": math.inf, "z": None}

    def record(z):
        pt = point(z[:nx])
        worst = float(pt.margins.min() + safety) if pt.finite else -math.inf
        value = float(np.ptp(pt.drogue[:, 2])) if pt.finite else math.nan
        deviation = circle_deviation(pt.drogue)["circle_deviation_rms_m"] if pt.finite else math.nan
        history.append({"excursion_m": value, "circle_deviation_rms_m": deviation, "worst_margin": worst})
        if pt.finite and worst >= 0.0 and fun(z) < best["value"]:
            best.update(value=fun(z), z=z.copy())
        say(
            f"wind orbit: iteration {len(history)}: drogue excursion {value:.2f} m, circle deviation "
            f"{deviation:.2f} m rms, worst limit margin {worst:+.3f} ({count['jacobians']} Jacobians)"
        )

    z0 = np.concatenate([coef0[index], extra0])
    # SLSQP starts from an identity Hessian: scale the unknowns so that a unit step is a sensible
    # change of the path (variable_scale_m / k for harmonic k) and of the bounds (the excursion)
    harmonic = np.repeat(np.r_[0, np.repeat(np.arange(1, harmonics + 1), 2)], 3)[index]
    scales = np.concatenate([variable_scale_m / np.maximum(harmonic, 1), np.full(extra0.size, scale)])
    record(z0)
    result = minimize(
        lambda u: fun(z0 + scales * u), np.zeros(z0.size), jac=lambda u: fun_grad(z0 + scales * u) * scales,
        method="SLSQP", callback=lambda u: record(z0 + scales * u),
        constraints=[{"type": "ineq", "fun": lambda u: constraints(z0 + scales * u),
                      "jac": lambda u: constraints_jac(z0 + scales * u) * scales}],
        options={"maxiter": maxiter, "ftol": ftol},
    )  # fmt: skip
    z = z0 + scales * result.x
    pt = point(z[:nx])
    message = str(result.message)
    if not (pt.finite and pt.margins.min() + safety >= 0.0) and best["z"] is not None:
        z = best["z"]  # SLSQP ended outside the limits: the best feasible iterate it visited
        pt = point(z[:nx])
        message += "; the best feasible iterate is returned"
    orbit = FourierOrbit(start.t0_s, period, pt.c.reshape(shape))
    q, v = (a[0] for a in pmap.state(pt.c[None], pt.y[None]))
    return evaluate_wind_orbit(
        model, orbit, limits, start_state=start_state, initial=(q, v), objective=objective,
        steps_per_period=steps, fine_steps_per_period=fine_steps_per_period, aircraft=aircraft,
        active_tolerance=active_tolerance, periodic_tolerance_m=periodic_tolerance_m,
        success=bool(result.success), message=message, iterations=int(result.nit),
        jacobians=count["jacobians"], forward_runs=pmap.forward.runs + start_state.forward_runs,
        wall_time_s=time.perf_counter() - begin, history=history,
    )  # fmt: skip


def evaluate_wind_orbit(
    model: CableModel,
    orbit: FourierOrbit,
    limits: Limits,
    *,
    start_state: PeriodicState,
    initial: tuple[np.ndarray, np.ndarray] | PeriodicState | None = None,
    objective: str = "excursion",
    steps_per_period: int = 160,
    fine_steps_per_period: int = 1600,
    aircraft: TowplaneModel | None = None,
    active_tolerance: float = 0.05,
    periodic_tolerance_m: float = 1e-7,
    **facts: Any,
) -> WindOrbit:
    """The :class:`WindOrbit` of a given path: periodic state, fine-grid limit check, active limits.

    :func:`optimise_wind_orbit` ends here; a path read back from a file (a cached plan) is
    checked the same way. `initial` is a cable state near the path's periodic state; `facts` are
    the optimiser's counters (``success``, ``message``, ``iterations``, ``jacobians``,
    ``forward_runs``, ``wall_time_s``, ``history``), zero when not given.
    """
    begin = time.perf_counter()
    state = periodic_steady_state(
        model, orbit, steps_per_period=steps_per_period, initial=initial,
        spinup_periods=0 if initial is not None else 6, tolerance_m=periodic_tolerance_m,
    )  # fmt: skip
    report, fine_drogue = fine_check(model, orbit, state, limits, fine_steps_per_period, aircraft=aircraft)
    active = [
        name for name, c in report.checks.items()
        if c.worst_margin / MARGIN_SCALES.get(name, 1.0) < active_tolerance
    ]  # fmt: skip
    return WindOrbit(
        orbit=orbit,
        state=state,
        start_state=start_state,
        objective=objective,
        limits=limits,
        report=report,
        fine_drogue_m=fine_drogue,
        active_limits=active,
        success=bool(facts.get("success", True) and report.feasible),
        message=str(facts.get("message", "")),
        iterations=int(facts.get("iterations", 0)),
        jacobians=int(facts.get("jacobians", 0)) + state.jacobians,
        forward_runs=int(facts.get("forward_runs", 0)) + state.forward_runs,
        wall_time_s=float(facts.get("wall_time_s", 0.0)) + time.perf_counter() - begin,
        history=list(facts.get("history", [])),
    )


def _check_names(limits: Limits) -> list[str]:
    """The :func:`check_limits` checks that `limits` switches on, in the report's order."""
    names = []
    pairs = (
        ("bank_deg", limits.max_bank_rad),
        ("airspeed_min_m_s", limits.min_airspeed_m_s),
        ("airspeed_max_m_s", limits.max_airspeed_m_s),
        ("load_factor", limits.max_load_factor),
        ("lift_coefficient", limits.max_lift_coefficient),
        ("longitudinal_acceleration_m_s2", limits.max_longitudinal_acceleration_m_s2),
        ("climb_rate_m_s", limits.max_climb_rate_m_s),
        ("thrust_N", 0.0),
        ("thrust_min_N", limits.min_thrust),
    )
    for name, value in pairs:
        if value is not None:
            names.append(name)
    return names


def fine_check(
    model: CableModel,
    orbit: FourierOrbit,
    state: PeriodicState,
    limits: Limits,
    steps_per_period: int,
    *,
    aircraft: TowplaneModel | None = None,
) -> tuple[LimitsReport, np.ndarray]:
    """Every limit along one period of `orbit` on a fine grid, with the tow force of a forward run.

    The run starts from the periodic state and records the tow force and the drogue at
    T / `steps_per_period` (which is also its RK4 step before the stability rule), so the check
    shares neither the optimiser's grid nor its step. Returns the report and the drogue.
    """
    dt = orbit.period_s / steps_per_period
    forward = PeriodicForwardModel(model, dt, steps_per_period, orbit.omega_rad_s)
    run = forward.run(state.positions_m, state.velocities_m_s, orbit.coefficients_m)
    t = orbit.t0_s + dt * np.arange(steps_per_period)
    p, v, a = orbit(t)
    report = check_limits(
        t, p, v, a, run.tow_force_N, limits=limits, wind=model.wind, atmosphere=model.atmosphere,
        aircraft=aircraft, gravity=model.gravity, periodic=True,
    )  # fmt: skip
    return report, run.drogue_m


# --------------------------------------------------------------------------- switching orbits
@dataclass(frozen=True)
class SwitchedOrbit:
    """One periodic path, then another, blended over ``[start_s, start_s + duration_s]`` (paper Fig. 6).

    ``p(t) = (1 - b) p_before(t) + b p_after(t)`` with the blend b((t - start) / duration) and
    its exact derivatives, so velocity and acceleration stay continuous (as smooth as the blend).

    Parameters
    ----------
    before, after : FourierOrbit
        The two paths (same period, so that they stay in phase).
    start_s, duration_s : float
        The blend's start and length [s].
    blend : cosim.planning.paths.Blend
        Its shape (0 before, 1 after).
    """

    before: FourierOrbit
    after: FourierOrbit
    start_s: float
    duration_s: float
    blend: Any

    def __call__(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity, acceleration at times `t` (k,), each (k, 3)."""
        t = np.atleast_1d(np.asarray(t, float))
        p0, v0, a0 = self.before(t)
        p1, v1, a1 = self.after(t)
        s = (t - self.start_s) / self.duration_s
        b = self.blend.value(s, 0)[:, None]
        db = self.blend.value(s, 1)[:, None] / self.duration_s
        ddb = self.blend.value(s, 2)[:, None] / self.duration_s**2
        dp, dv = p1 - p0, v1 - v0
        return (
            p0 + b * dp,
            v0 + b * dv + db * dp,
            a0 + b * (a1 - a0) + 2.0 * db * dv + ddb * dp,
        )
