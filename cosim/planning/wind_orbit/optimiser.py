"""The optimised wind orbit: SLSQP on the orbit's Fourier coefficients through the forward model."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from cosim.physics.cable import CableModel
from cosim.planning.limits import Limits, TowplaneModel, check_limits
from cosim.planning.periodic_state import (
    ChainCoordinates,
    FourierOrbit,
    PeriodicState,
    PeriodMap,
    periodic_steady_state,
)
from cosim.planning.planner import MARGIN_SCALES
from cosim.planning.wind_orbit.limit_checks import _check_names, fine_check, limit_margins
from cosim.planning.wind_orbit.readings import circle_deviation
from cosim.planning.wind_orbit.result import WindOrbit

#: The optimiser's objectives.
OBJECTIVES = ("excursion", "circle")


#: Scale of the drogue-altitude bound rows of the excursion objective [m].
ALTITUDE_BOUND_SCALE_M = 10.0


#: Finite-difference step of the limit margins in the orbit's coefficients [m].
MARGIN_FD_STEP_M = 1e-3

#: New points (each a periodic solve) one SLSQP iteration may evaluate before the optimiser stops
#: and returns the best feasible iterate: an iteration of a healthy run evaluates one to a few (its
#: line search); the optimised map's 45 deg / 40 m/s case, its 57th iterate outside the limits,
#: spent over 30 min in the 58th, one periodic solve after another.
MAX_POINTS_PER_ITERATION = 200


class _IterationBudgetError(Exception):
    """One SLSQP iteration evaluated more than :data:`MAX_POINTS_PER_ITERATION` new points."""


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
    variable_scale_m: float = 50.0,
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
        SLSQP's iteration limit and its tolerance on the scaled objective (the objective over the
        starting orbit's).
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
        SLSQP's unit step in a first-harmonic coefficient (harmonic k: this over k) [m]. SLSQP
        starts from an identity Hessian in these units, so this sets its first steps: at 10 m
        the shipped orbit's optimisation took 63 iterations, at 50 m 26 (the excursion 0.04 %
        higher, the climb rate no longer at its limit).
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
    count = {"jacobians": 0, "since_state": 0, "points": 0, "budget": MAX_POINTS_PER_ITERATION}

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
        count["points"] += 1
        if count["points"] > count["budget"]:
            raise _IterationBudgetError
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
    least_violating: dict[str, Any] = {"worst": -math.inf, "z": None}  # when no iterate is feasible
    last: dict[str, Any] = {"z": None}

    def record(z):
        count["points"] = 0  # a new iteration: its budget of new points starts here
        last["z"] = z.copy()
        pt = point(z[:nx])
        worst = float(pt.margins.min() + safety) if pt.finite else -math.inf
        value = float(np.ptp(pt.drogue[:, 2])) if pt.finite else math.nan
        deviation = circle_deviation(pt.drogue)["circle_deviation_rms_m"] if pt.finite else math.nan
        history.append({"excursion_m": value, "circle_deviation_rms_m": deviation, "worst_margin": worst})
        if pt.finite and worst >= 0.0 and fun(z) < best["value"]:
            best.update(value=fun(z), z=z.copy())
        if pt.finite and worst > least_violating["worst"]:
            least_violating.update(worst=worst, z=z.copy())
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
    try:
        result = minimize(
            lambda u: fun(z0 + scales * u), np.zeros(z0.size),
            jac=lambda u: fun_grad(z0 + scales * u) * scales, method="SLSQP",
            callback=lambda u: record(z0 + scales * u),
            constraints=[{"type": "ineq", "fun": lambda u: constraints(z0 + scales * u),
                          "jac": lambda u: constraints_jac(z0 + scales * u) * scales}],
            options={"maxiter": maxiter, "ftol": ftol},
        )  # fmt: skip
        z, success, iterations = z0 + scales * result.x, bool(result.success), int(result.nit)
        message = str(result.message)
    except _IterationBudgetError:
        z, success, iterations = last["z"], False, len(history) - 1
        message = (f"SLSQP's iteration {len(history)} evaluated more than {MAX_POINTS_PER_ITERATION} "
                   "new points: stopped at the last iterate")  # fmt: skip
    count["budget"] = math.inf  # what follows evaluates freely
    pt = point(z[:nx])
    if not (pt.finite and pt.margins.min() + safety >= 0.0) and best["z"] is not None:
        z = best["z"]  # SLSQP ended outside the limits: the best feasible iterate it visited
        pt = point(z[:nx])
        message += "; the best feasible iterate is returned"
    elif not pt.finite and least_violating["z"] is not None:
        z = least_violating["z"]  # SLSQP ended where the cable's run is not finite, none feasible
        pt = point(z[:nx])
        message += "; no iterate was within the limits: the least violating one is returned"
    orbit = FourierOrbit(start.t0_s, period, pt.c.reshape(shape))
    q, v = (a[0] for a in pmap.state(pt.c[None], pt.y[None]))
    return evaluate_wind_orbit(
        model, orbit, limits, start_state=start_state, initial=(q, v), objective=objective,
        steps_per_period=steps, fine_steps_per_period=fine_steps_per_period, aircraft=aircraft,
        active_tolerance=active_tolerance, periodic_tolerance_m=periodic_tolerance_m,
        success=success, message=message, iterations=iterations,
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
