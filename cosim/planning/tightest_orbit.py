"""The tightest plain orbit inside the towplane's limits in its wind (``[towplane] orbit = "tightest"``).

A plain orbit here is a ground circle of radius R flown at a held airspeed V
(:func:`cosim.planning.wind_orbit.airspeed_held_circle`). For given limits, V and wind, the
search finds the smallest R whose whole revolution keeps the bank, the airspeed band, the load
factor, the lift coefficient and the thrust (both ends of the engine's range, leading its lags)
inside the limits *less the flying margins* (:data:`FLYING_MARGINS`, the margins the optimised
wind orbit flies with: 2 deg of bank, 2 m/s of airspeed, 0.25 of C_L, 20 % of thrust), judged by
the planner's limit check (:func:`cosim.planning.limits.check_limits`) on the periodic state of
that orbit, before anything is flown.

What is monotone
----------------
In a wind that varies only with height, the ground speed of an airspeed-held level circle at
each phase, V_g(theta) = e.w + sqrt(V^2 - |w|^2 + (e.w)^2), does not depend on R, so every
acceleration of the path (V_g^2 / R towards the centre, V_g dV_g/dtheta / R along it) scales as
1 / R. The force the aircraft must make departs from that of straight level flight by m a, so
the bank, the load factor, C_L, the induced drag, the thrust and the thrust command's rates all
fall as R grows, towards their straight-flight values; the airspeed does not depend on R at all.
The cable's pull changes little with R (a few newtons against 7.4 kN of weight). So feasibility
is one threshold in R: infeasible below R*, feasible above. When it is infeasible at
:data:`MAX_RADIUS_FACTOR` times the calm-air radius at the bank limit, no orbit within the limits
exists at that airspeed (the airspeed band, or a thrust or lift limit of straight flight).

The search
----------
1. *Predict*: bracket and bisect R (geometric steps) on :func:`cosim.planning.orbit_limits.
   orbit_limits`, the same kinematics with one relative equilibrium's tow force turning with
   the towplane (milliseconds a check).
2. *Decide*: the exact check on the periodic state (seconds a check) at the predicted R, then
   steps of :data:`SEARCH_TOLERANCE` (relative) up while infeasible or down while feasible, so
   that the answer R has a feasible exact check and R / (1 + tolerance) an infeasible one.

:func:`tightest_radius` is the search on two callables; the run plan of the ``orbit`` kind
(:mod:`cosim.coupling.plan_kinds.orbit`) supplies them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

from cosim.physics.atmosphere import GRAVITY_M_S2
from cosim.planning.commands import WindOrbitCommand
from cosim.planning.engine_limits import wind_orbit_limits
from cosim.planning.limits import Limits, LimitsReport, TowplaneModel
from cosim.planning.planner import MARGIN_SCALES

__all__ = [
    "FLYING_MARGINS",
    "MAX_RADIUS_FACTOR",
    "SEARCH_TOLERANCE",
    "RadiusCheck",
    "TightestOrbit",
    "active_limit",
    "calm_radius",
    "flying_limits",
    "tightest_radius",
]

#: The margins a flown orbit keeps inside the towplane's limits (those of the optimised wind orbit).
FLYING_MARGINS = WindOrbitCommand()
#: The held airspeed's numerical ripple (1e-10 m/s with 16 harmonics): an airspeed on the edge of
#: the band after margins is inside it.
AIRSPEED_RIPPLE_M_S = 1e-6
#: Relative step of the exact checks: the answer is within this fraction of the tightest radius.
SEARCH_TOLERANCE = 0.02
#: The predictor's bisection stops at this relative width.
PREDICTOR_TOLERANCE = 0.002
#: The widest orbit tried, as a multiple of the calm-air radius at the bank limit after margins.
MAX_RADIUS_FACTOR = 20.0
#: Exact checks at most on the way down from a feasible prediction (the predictor is within a few
#: per cent of the answer; beyond, the answer is feasible but may not be the tightest, and
#: ``tighter_infeasible_radius_m`` is NaN). On the way up the checks go on to the widest orbit.
MAX_EXACT_CHECKS = 12


def flying_limits(base: Limits, aircraft: TowplaneModel | None = None) -> Limits:
    """The towplane's limits `base` less :data:`FLYING_MARGINS`, with the engine's whole range."""
    limits = wind_orbit_limits(base, FLYING_MARGINS, aircraft)
    low, high = limits.min_airspeed_m_s, limits.max_airspeed_m_s
    return replace(
        limits,
        min_airspeed_m_s=None if low is None else low - AIRSPEED_RIPPLE_M_S,
        max_airspeed_m_s=None if high is None else high + AIRSPEED_RIPPLE_M_S,
    )


def calm_radius(airspeed_m_s: float, bank_rad: float, gravity: float = GRAVITY_M_S2) -> float:
    """The level coordinated turn's radius V^2 / (g tan(bank)) [m] in calm air."""
    return airspeed_m_s**2 / (gravity * math.tan(bank_rad))


def active_limit(report: LimitsReport) -> tuple[str, float]:
    """The check nearest its bound: (name, worst margin over its scale of :data:`MARGIN_SCALES`)."""
    scaled = {name: c.worst_margin / MARGIN_SCALES.get(name, 1.0) for name, c in report.checks.items()}
    name = min(scaled, key=lambda k: scaled[k])
    return name, float(scaled[name])


@dataclass(frozen=True)
class RadiusCheck:
    """One radius tried: feasible or not, by the predictor or by the exact check."""

    radius_m: float
    feasible: bool
    exact: bool
    report: LimitsReport = field(repr=False)

    def to_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        name, margin = active_limit(self.report)
        return {"radius_m": self.radius_m, "feasible": self.feasible, "exact": self.exact,
                "active_limit": name, "scaled_margin": margin, "violated": self.report.violated}  # fmt: skip


@dataclass
class TightestOrbit:
    """The answer of :func:`tightest_radius`.

    Attributes
    ----------
    feasible : bool
        Some orbit up to the widest radius tried keeps inside the limits.
    radius_m : float
        The chosen radius (NaN when infeasible).
    active_limit : str
        The limit that forbids a tighter orbit: the one violated most (scaled) by the exact check
        one step tighter (the nearest its bound at the chosen radius if there is none); when
        infeasible, the limit that forbids the widest orbit.
    checks : list of RadiusCheck
        Every radius tried, in order.
    """

    feasible: bool
    radius_m: float
    active_limit: str
    checks: list[RadiusCheck]

    @property
    def report(self) -> LimitsReport:
        """The exact check of the chosen radius (the widest tried when infeasible)."""
        exact = [c for c in self.checks if c.exact] or self.checks
        if self.feasible:
            return next(c.report for c in exact if c.radius_m == self.radius_m)
        return max(exact, key=lambda c: c.radius_m).report

    @property
    def tighter_radius_m(self) -> float:
        """The widest radius below the chosen one that the exact check found infeasible (NaN if none)."""
        below = [c.radius_m for c in self.checks if c.exact and not c.feasible and c.radius_m < self.radius_m]
        return max(below) if below else math.nan

    def to_dict(self) -> dict[str, object]:
        """JSON-ready form (``summary.json``'s ``orbit_choice``)."""
        report = self.report
        return {
            "rule": "tightest",
            "feasible": self.feasible,
            "radius_m": self.radius_m,
            "tighter_infeasible_radius_m": self.tighter_radius_m,
            "active_limit": self.active_limit,
            "max_bank_deg": report.to_dict()["max_bank_deg"],
            "violated": report.violated,
            "exact_checks": sum(c.exact for c in self.checks),
            "checks": [c.to_dict() for c in self.checks],
        }

    def line(self, airspeed_m_s: float) -> str:
        """One line: the radius and its active limit, or why no orbit fits."""
        if self.feasible:
            return (
                f"tightest orbit within the limits at {airspeed_m_s:g} m/s: {self.radius_m:.1f} m "
                f"(active limit {self.active_limit})"
            )
        widest = max(c.radius_m for c in self.checks)
        return (
            f"no orbit within the limits at {airspeed_m_s:g} m/s: {self.active_limit} is exceeded even on "
            f"a {widest:.0f} m orbit (violated: {', '.join(self.report.violated)})"
        )


def _forbidding(report: LimitsReport) -> str:
    """The violated limit with the most negative scaled margin."""
    return active_limit(report)[0]


def tightest_radius(
    exact: Callable[[float], LimitsReport],
    predict: Callable[[float], LimitsReport],
    start_radius_m: float,
    *,
    tolerance: float = SEARCH_TOLERANCE,
    max_radius_m: float | None = None,
    log: Callable[[str], None] | None = None,
) -> TightestOrbit:
    """The smallest radius whose exact limit check passes (module docstring: what is monotone).

    Parameters
    ----------
    exact : callable
        ``exact(radius_m) -> LimitsReport``: the limit check of the orbit's periodic state.
    predict : callable
        ``predict(radius_m) -> LimitsReport``: a cheap check of the same orbit.
    start_radius_m : float
        Where the bracket starts (the calm-air radius at the bank limit).
    tolerance : float
        Relative step of the exact checks.
    max_radius_m : float, optional
        The widest orbit tried (default :data:`MAX_RADIUS_FACTOR` times `start_radius_m`).
    log : callable, optional
        One line per exact check.
    """
    say = log or (lambda message: None)
    widest = MAX_RADIUS_FACTOR * start_radius_m if max_radius_m is None else float(max_radius_m)
    checks: list[RadiusCheck] = []

    def check(radius: float, is_exact: bool) -> RadiusCheck:
        report = (exact if is_exact else predict)(radius)
        result = RadiusCheck(float(radius), report.feasible, is_exact, report)
        checks.append(result)
        if is_exact:
            name, margin = active_limit(report)
            say(f"tightest orbit: {radius:.1f} m {'feasible' if result.feasible else 'infeasible'} "
                f"(nearest limit {name}, scaled margin {margin:.3g})")  # fmt: skip
        return result

    def infeasible() -> TightestOrbit:
        last = max((c for c in checks if c.exact), key=lambda c: c.radius_m, default=checks[-1])
        return TightestOrbit(False, math.nan, _forbidding(last.report), checks)

    # 1. the predictor: a bracket [low infeasible, high feasible], then bisection
    low = high = None
    radius = float(start_radius_m)
    if check(radius, False).feasible:
        high = radius
        while low is None and radius > 1.0:
            radius *= 0.7
            if check(radius, False).feasible:
                high = radius
            else:
                low = radius
        low = low or radius
    else:
        low = radius
        while high is None:
            radius = min(radius * 1.5, widest)
            if check(radius, False).feasible:
                high = radius
            elif radius >= widest:
                check(widest, True)  # the verdict is the exact check's
                return infeasible() if not checks[-1].feasible else TightestOrbit(
                    True, widest, active_limit(checks[-1].report)[0], checks
                )
            else:
                low = radius
    while high / low > 1.0 + PREDICTOR_TOLERANCE:
        middle = math.sqrt(low * high)
        if check(middle, False).feasible:
            high = middle
        else:
            low = middle
    # 2. the exact check: step up while infeasible, down while feasible
    radius = high
    first = check(radius, True)
    step = 1.0 + tolerance
    if first.feasible:
        for _ in range(MAX_EXACT_CHECKS - 1):
            if not check(radius / step, True).feasible:
                break
            radius /= step
    else:  # monotone: the first feasible step is the answer, and none up to the widest means none at all
        while not check(radius := min(radius * step, widest), True).feasible:
            if radius >= widest:
                return infeasible()
    chosen = next(c for c in checks if c.exact and c.radius_m == radius)
    tighter = [c for c in checks if c.exact and not c.feasible and c.radius_m < radius]
    binding = _forbidding(max(tighter, key=lambda c: c.radius_m).report) if tighter else None
    return TightestOrbit(True, radius, binding or active_limit(chosen.report)[0], checks)
