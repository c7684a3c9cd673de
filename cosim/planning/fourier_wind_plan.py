"""Wind plans by a Fourier-series correction of the drogue circle (issue 5, part 2).

A test and benchmark method beside the project's wind orbit (:mod:`cosim.planning.wind_orbit`).

Wind (:func:`wind_plan`)
    In a known steady wind the drogue cannot fly a perfect circle with a real towplane
    (docs/architecture.md section 5). The drogue path is the desired circle plus a periodic correction, a
    Fourier series in time over the circle's period::

        q(t) = circle(t) + a_0 + sum_{k=1..K} (a_k cos(k w t) + b_k sin(k w t)),   a_k, b_k in R^3

    (:class:`FourierCircle`, exact derivatives of any order). The coefficients minimise the
    mean square drogue deviation from the circle, radial (distance from the centre minus the
    radius) and vertical, subject to the towplane limits and a taut cable at every sample:
    SLSQP (scipy) with the limit margins as inequality constraints, scaled to order one, and
    forward-difference gradients. The best feasible point visited is kept, should SLSQP end
    outside the limits. Because the perfect circle is far from feasible in wind, the
    wind is brought in by continuation (a sequence of growing wind scales, each solved from the
    previous solution), starting from the calm circle, which is the exact calm optimum.

Trade-off (:func:`bank_tradeoff`)
    The constrained wind plan for a sequence of bank limits (from loose to tight, each warm
    started from the last): the drogue error that each bank limit costs.

Reference (:func:`plain_orbit_deviation`)
    The drogue's deviation when the towplane simply flies the calm-air orbit in the wind: the
    forward cable model under prescribed circular top motion, settled to its periodic state.

Each candidate is scored by :func:`cosim.planning.planner.evaluate_path` (flatness inverse and
limits), with the planner's margin scales.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cosim.physics.cable import CableModel
from cosim.planning.flatness import invert
from cosim.planning.limits import Limits, TowplaneModel
from cosim.planning.paths import Circle, DroguePath
from cosim.planning.planner import (
    DEFAULT_CHECKS,
    MARGIN_SCALES,
    TENSION_SCALE_N,
    PathEvaluation,
    evaluate_path,
)

__all__ = [
    "FourierCircle",
    "WindPlan",
    "bank_tradeoff",
    "circle_offsets",
    "plain_orbit_deviation",
    "wind_plan",
]


class FourierCircle(DroguePath):
    """A circle plus a periodic correction: a Fourier series over the circle's period.

    Parameters
    ----------
    circle : Circle
        The desired drogue circle (also the reference rotating frame).
    coefficients : array (K + 1, 2, 3)
        ``[k, 0]`` the cosine and ``[k, 1]`` the sine vector of harmonic k (ENU, metres);
        ``[0, 0]`` is a constant offset and ``[0, 1]`` is ignored.
    """

    def __init__(self, circle: Circle, coefficients: np.ndarray) -> None:
        self.circle = circle
        self.coefficients = np.asarray(coefficients, float)
        if self.coefficients.ndim != 3 or self.coefficients.shape[1:] != (2, 3):
            raise ValueError("coefficients must have shape (K + 1, 2, 3)")
        self.period_s = circle.period_s
        self.center_m = np.asarray(circle.center_m, float)
        self.is_analytic = True

    @property
    def harmonics(self) -> int:
        """K, the highest harmonic."""
        return self.coefficients.shape[0] - 1

    def frame_phase(self, t, order=0):
        """The reference frame's phase or its derivative of `order`."""
        return self.circle.frame_phase(t, order)

    def derivative(self, t, order):
        """The drogue position's time derivative of `order`, ENU (k, 3)."""
        t = np.atleast_1d(np.asarray(t, float))
        out = self.circle.derivative(t, order)
        w = self.circle.omega_rad_s
        if order == 0:
            out += self.coefficients[0, 0]
        for k in range(1, self.coefficients.shape[0]):
            phase = k * w * t + order * math.pi / 2
            cos_k, sin_k = self.coefficients[k]
            out += (k * w) ** order * (np.cos(phase)[:, None] * cos_k + np.sin(phase)[:, None] * sin_k)
        return out

    def to_dict(self):
        """The path's parameters as a JSON-ready dict."""
        return {
            "kind": "fourier_circle",
            "circle": self.circle.to_dict(),
            "harmonics": self.harmonics,
            "coefficients_m": self.coefficients.tolist(),
        }


def circle_offsets(circle: Circle, positions_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Radial and vertical deviation (k,) of drogue positions (k, 3) from a circle [m]."""
    rel = positions_m[:, :2] - np.asarray(circle.center_m, float)
    return np.hypot(rel[:, 0], rel[:, 1]) - circle.radius_m, positions_m[:, 2] - circle.altitude_m


@dataclass
class WindPlan:
    """Result of :func:`wind_plan`.

    Attributes
    ----------
    path : FourierCircle
    evaluation : PathEvaluation
    deviation_rms_m, deviation_max_m : float
        RMS and largest drogue deviation sqrt(radial^2 + vertical^2) over the period [m].
    radial_range_m, vertical_range_m : (float, float)
        Extremes of the radial and vertical deviation [m].
    success : bool
        The optimiser converged and the plan is feasible.
    message : str
    evaluations : int
        Inverses computed (the cost, with the gradient's finite differences).
    wall_time_s : float
    stages : list of dict
        Per wind-continuation stage: scale, deviation, optimiser status.
    parameters : ndarray
        The optimised coefficients (a warm start for a related plan).
    wind_scale_reached : float
        The largest wind scale at which a feasible plan was found (1 when successful).
    """

    path: FourierCircle
    evaluation: PathEvaluation
    deviation_rms_m: float
    deviation_max_m: float
    radial_range_m: tuple[float, float]
    vertical_range_m: tuple[float, float]
    success: bool
    message: str
    evaluations: int
    wall_time_s: float
    stages: list[dict[str, Any]] = field(default_factory=list)
    parameters: np.ndarray | None = None
    wind_scale_reached: float = 1.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready facts."""
        return {
            "deviation_rms_m": self.deviation_rms_m,
            "deviation_max_m": self.deviation_max_m,
            "radial_range_m": list(self.radial_range_m),
            "vertical_range_m": list(self.vertical_range_m),
            "success": self.success,
            "message": self.message,
            "wind_scale_reached": self.wind_scale_reached,
            "evaluations": self.evaluations,
            "wall_time_s": self.wall_time_s,
            "harmonics": self.path.harmonics,
            "plan": self.evaluation.to_dict(),
            "stages": self.stages,
        }


def _with_wind_scale(model: CableModel, scale: float) -> CableModel:
    wind = model.wind.scaled(scale)
    return CableModel(model.cable, model.drogue, model.atmosphere, wind, gravity=model.gravity)


def _coefficients(x: np.ndarray, harmonics: int) -> np.ndarray:
    return np.concatenate([x[:3], np.zeros(3), x[3:]]).reshape(harmonics + 1, 2, 3)


def wind_plan(
    model: CableModel,
    circle: Circle,
    limits: Limits,
    *,
    harmonics: int = 3,
    dt_s: float = 0.2,
    checks: Iterable[str] | str = DEFAULT_CHECKS,
    wind_scales: Sequence[float] = (0.25, 0.5, 0.75, 1.0),
    start: np.ndarray | None = None,
    maxiter: int = 100,
    ftol: float = 1e-7,
    regularisation: float = 1e-8,
    safety: float = 1e-3,
    max_refinements: int = 6,
    aircraft: TowplaneModel | None = None,
) -> WindPlan:
    """The drogue path nearest a circle, in the model's wind, that the towplane can fly.

    Parameters
    ----------
    model : CableModel
        Cable, air and the (known, steady) wind.
    circle : Circle
        The desired drogue circle (radius, period, altitude, centre).
    limits : Limits
    harmonics : int
        K, the highest harmonic of the correction (3 + 6 K parameters).
    dt_s : float
        Sample step over the period [s] (the period must be a whole number of steps, nearly).
    checks : iterable of str or "all"
        Towplane checks imposed as constraints (the cable must stay taut as well).
    wind_scales : sequence of float
        Continuation: the wind is multiplied by each in turn (the last should be 1). When a
        stage finds no feasible point, a stage halfway from the last feasible scale is inserted
        (at most `max_refinements` times).
    start : array, optional
        Initial parameters (e.g. a previous plan's ``parameters``); zero (the circle) by default.
    maxiter, ftol : int, float
        SLSQP settings.
    regularisation : float
        Weight of |x|^2 [1/m^2 relative to m^2], which removes the objective's flat directions.
    safety : float
        Each scaled margin must exceed this (0.005 deg of bank with the default scales), so that
        the optimiser's constraint tolerance cannot leave the plan a hair outside a limit.
    aircraft : TowplaneModel, optional

    Returns
    -------
    WindPlan
        ``success`` is False when no feasible plan was found at the full wind; the continuation
        then stops at the first wind scale it cannot reach (``wind_scale_reached`` is the last
        one it did), and the plan returned is the optimiser's best effort at the full wind.
    """
    from scipy.optimize import minimize

    names = tuple(checks) if checks != "all" else tuple(MARGIN_SCALES)
    steps = max(int(round(circle.period_s / dt_s)), 8)
    t = np.arange(steps) * (circle.period_s / steps)
    n_par = 3 + 6 * harmonics
    x = np.zeros(n_par) if start is None else np.asarray(start, float).copy()
    if x.size != n_par:
        raise ValueError(f"start must have {n_par} parameters for {harmonics} harmonics")
    count = 0
    stages = []
    begin = time.perf_counter()
    evaluation = None
    result = None

    def solve_stage(scale: float, x0: np.ndarray):
        """Optimise at one wind scale from x0: (x, objective, feasible, evaluation, result)."""
        nonlocal count
        stage_model = _with_wind_scale(model, scale)
        cache: dict[bytes, tuple[float, np.ndarray, PathEvaluation]] = {}
        best: list[Any] = [math.inf, None]  # the best feasible point of this stage

        def evaluate(x: np.ndarray):
            nonlocal count
            key = x.tobytes()
            if key not in cache:
                count += 1
                path = FourierCircle(circle, _coefficients(x, harmonics))
                ev = evaluate_path(path, stage_model, t, limits, checks=names, aircraft=aircraft)
                radial, vertical = circle_offsets(circle, ev.trajectory.drogue_m)
                objective = float(np.mean(radial**2 + vertical**2)) + regularisation * float(x @ x)
                checked = [c for c in names if c in ev.report.checks]
                margins = [ev.report.checks[c].margin / MARGIN_SCALES.get(c, 1.0) for c in checked]
                margins.append(np.min(ev.trajectory.tensions_N, axis=1) / TENSION_SCALE_N)
                cons = np.concatenate(margins) - safety
                cons = np.where(np.isfinite(cons), cons, -1e6)
                cache[key] = (objective, cons, ev)
                if ev.feasible and objective < best[0]:
                    best[:] = [objective, x.copy()]
            return cache[key]

        result = minimize(
            lambda x: evaluate(x)[0],
            x0,
            method="SLSQP",
            constraints=[{"type": "ineq", "fun": lambda x: evaluate(x)[1]}],
            options={"maxiter": maxiter, "ftol": ftol},
        )
        x = result.x
        objective, cons, ev = evaluate(x)
        ok = ev.feasible
        if not ok and best[1] is not None:
            x = best[1]  # SLSQP ended outside the limits: keep the best feasible point it visited
            objective, cons, ev = evaluate(x)
            ok = True
        return x, objective, ok, ev, result

    pending = [float(s_) for s_ in wind_scales]
    if not pending:
        raise ValueError("wind_scales must not be empty")
    done_scale = 0.0
    evaluation = result = None
    refinements = 0
    message = ""
    while pending:
        scale = pending[0]
        x_new, objective, ok, ev, res = solve_stage(scale, x)
        stages.append(
            {
                "wind_scale": scale,
                "deviation_rms_m": math.sqrt(max(objective - regularisation * float(x_new @ x_new), 0.0)),
                "feasible": ok,
                "status": int(res.status),
                "message": str(res.message),
                "evaluations": count,
            }
        )
        if ok:
            pending.pop(0)
            x, evaluation, result, done_scale = x_new, ev, res, scale
            message = str(res.message)
        elif refinements < max_refinements and scale - done_scale >= 1e-3:
            refinements += 1  # no feasible point at this scale from here: a smaller wind step first
            pending.insert(0, 0.5 * (done_scale + scale))
        else:  # stuck: stop the continuation, report the best plan found at the full wind
            final = float(wind_scales[-1])
            if evaluation is None or scale == final:
                x, evaluation, result = x_new, ev, res
            else:
                x, _, _, evaluation, result = solve_stage(final, x)
            message = f"continuation stopped: feasible up to {done_scale:g} x the wind, not at {scale:g} x"
            break
    reached = done_scale
    radial, vertical = circle_offsets(circle, evaluation.trajectory.drogue_m)
    deviation = np.hypot(radial, vertical)
    return WindPlan(
        path=evaluation.path,  # type: ignore[arg-type]
        evaluation=evaluation,
        deviation_rms_m=float(np.sqrt(np.mean(deviation**2))),
        deviation_max_m=float(np.max(deviation)),
        radial_range_m=(float(radial.min()), float(radial.max())),
        vertical_range_m=(float(vertical.min()), float(vertical.max())),
        success=reached == float(wind_scales[-1]) and evaluation.feasible,
        message=message,
        wind_scale_reached=reached,
        evaluations=count,
        wall_time_s=time.perf_counter() - begin,
        stages=stages,
        parameters=x,
    )


def bank_tradeoff(
    model: CableModel,
    circle: Circle,
    limits: Limits,
    bank_limits_rad: Sequence[float],
    **options: Any,
) -> list[dict[str, Any]]:
    """The constrained wind plan for each bank limit: what each limit costs in drogue error.

    The bank limits are solved from the loosest to the tightest, each started from the
    previous solution (the first with the full wind continuation of :func:`wind_plan`).
    `options` go to :func:`wind_plan`.

    Returns
    -------
    list of dict
        Per bank limit (in the order given): ``bank_limit_deg``, ``deviation_rms_m``,
        ``deviation_max_m``, ``max_bank_deg``, ``feasible``, ``evaluations``.
    """
    from dataclasses import replace

    order = sorted(range(len(bank_limits_rad)), key=lambda i: -bank_limits_rad[i])
    rows: dict[int, dict[str, Any]] = {}
    start = options.pop("start", None)
    scales = options.pop("wind_scales", (0.25, 0.5, 0.75, 1.0))
    for n, i in enumerate(order):
        plan = wind_plan(
            model,
            circle,
            replace(limits, max_bank_rad=float(bank_limits_rad[i])),
            start=start,
            wind_scales=scales if n == 0 else (scales[-1],),
            **options,
        )
        start = plan.parameters
        summary = plan.evaluation.to_dict()
        rows[i] = {
            "bank_limit_deg": math.degrees(bank_limits_rad[i]),
            "deviation_rms_m": plan.deviation_rms_m,
            "deviation_max_m": plan.deviation_max_m,
            "max_bank_deg": summary["max_bank_deg"],
            "min_airspeed_m_s": summary["min_airspeed_m_s"],
            "max_airspeed_m_s": summary["max_airspeed_m_s"],
            "feasible": plan.evaluation.feasible,
            "evaluations": plan.evaluations,
        }
    return [rows[i] for i in range(len(bank_limits_rad))]


# --------------------------------------------------------------------------- the plain orbit
def plain_orbit_deviation(
    model: CableModel,
    circle: Circle,
    *,
    settle_s: float = 640.0,
    dt_s: float = 0.05,
) -> dict[str, Any]:
    """Drogue deviation from `circle` when the towplane flies the calm-air orbit in the wind.

    The calm-air inverse of `circle` gives the towplane's circular orbit and the initial cable
    state; that orbit is prescribed as top motion to the forward model (with the model's wind)
    for `settle_s` plus one period, and the deviation is measured over the last period.

    Returns
    -------
    dict
        ``deviation_rms_m``, ``deviation_max_m``, ``radial_range_m``, ``vertical_range_m``,
        ``towplane_radius_m``, ``status``.
    """
    calm = _with_wind_scale(model, 0.0)
    steps = max(int(round(circle.period_s / 0.1)), 8)
    t = np.arange(steps) * (circle.period_s / steps)
    plan = invert(circle, calm, t)
    p0 = plan.tow_position_m[0]
    radius = float(np.hypot(p0[0] - circle.center_m[0], p0[1] - circle.center_m[1]))
    phase0 = math.atan2(p0[1] - circle.center_m[1], p0[0] - circle.center_m[0])
    w = circle.omega_rad_s
    cx, cy, z = circle.center_m[0], circle.center_m[1], p0[2]

    def orbit(tt: np.ndarray):
        c, s = np.cos(w * tt + phase0), np.sin(w * tt + phase0)
        zero = np.zeros_like(tt)
        return (
            np.stack([cx + radius * c, cy + radius * s, zero + z], axis=1),
            np.stack([-radius * w * s, radius * w * c, zero], axis=1),
            np.stack([-radius * w * w * c, -radius * w * w * s, zero], axis=1),
        )

    q0, v0 = plan.initial_cable_state()
    p, v, a = orbit(np.zeros(1))
    forward = CableModel(model.cable, model.drogue, model.atmosphere, model.wind, gravity=model.gravity)
    forward.init(p[0], v[0], q0, v0, time_s=0.0, tow_acceleration=a[0])
    every = max(1, int(round(0.1 / dt_s)))
    duration = settle_s + circle.period_s
    history = forward.simulate(orbit, duration, dt_s, output_every=every, stop_on_slack=False)
    last = history.time_s >= history.time_s[-1] - circle.period_s
    radial, vertical = circle_offsets(circle, history.drogue_m[last])
    deviation = np.hypot(radial, vertical)
    return {
        "deviation_rms_m": float(np.sqrt(np.mean(deviation**2))),
        "deviation_max_m": float(np.max(deviation)),
        "radial_range_m": [float(radial.min()), float(radial.max())],
        "vertical_range_m": [float(vertical.min()), float(vertical.max())],
        "towplane_radius_m": radius,
        "status": history.status,
    }
