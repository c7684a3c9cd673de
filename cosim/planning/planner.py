"""Choosing drogue paths whose towplane path the towplane can fly (issue 5, part 2).

Every candidate drogue path goes through the flatness inverse (:func:`cosim.planning.flatness.invert`),
and the towplane path and tow force it implies go through the point-mass limits
(:func:`cosim.planning.limits.check_limits`). A candidate is *feasible* when the cable stays taut and the
selected towplane checks (by default bank and airspeed; any names of
:class:`cosim.planning.limits.LimitsReport` checks, or ``"all"``) hold at every sample.

Transitions (:func:`fastest_transition`)
    Between the drogue circles of two relative equilibria at one towplane airspeed (radius,
    period and drogue altitude change together), with a given blend shape. Feasibility is
    searched over the duration D: bracket by halving or doubling, then bisect until the
    bracket is narrower than ``rel_tol * D``. The result is the shortest feasible duration
    found, with the evidence that ``(1 - rel_tol) * D`` is not. Several blends may be tried;
    the fastest wins. (Feasibility need not be monotone in D; the bisection finds a boundary,
    and the report lists every duration tried.)

Wind plans by a Fourier-series correction of the circle (``wind_plan``, ``bank_tradeoff``,
``plain_orbit_deviation``) are in :mod:`cosim.planning.fourier_wind_plan`.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cosim.errors import InfeasibleError
from cosim.physics.cable import CableModel
from cosim.planning.flatness import FlatnessTrajectory
from cosim.planning.limits import Limits, LimitsReport, TowplaneModel
from cosim.planning.paths import (
    CircleTransition,
    DroguePath,
    equilibrium_at_airspeed,
    equilibrium_circle,
    make_blend,
)
from cosim.planning.plan import make_plan

#: Towplane checks a plan must pass by default (names of :class:`cosim.planning.limits.LimitsReport` checks).
DEFAULT_CHECKS: tuple[str, ...] = ("bank_deg", "airspeed_min_m_s", "airspeed_max_m_s")

#: Scales that make each limit margin of order one in the optimiser's constraints.
MARGIN_SCALES: dict[str, float] = {
    "bank_deg": 5.0,
    "airspeed_min_m_s": 5.0,
    "airspeed_max_m_s": 5.0,
    "load_factor": 0.5,
    "lift_coefficient": 0.2,
    "longitudinal_acceleration_m_s2": 1.0,
    "climb_rate_m_s": 1.0,
    "thrust_N": 500.0,
    "thrust_min_N": 500.0,
}
#: Scale of the cable's minimum-tension margin [N].
TENSION_SCALE_N = 50.0


# --------------------------------------------------------------------------- one candidate
@dataclass
class PathEvaluation:
    """A drogue path with its inverse and the towplane's limits along it.

    Attributes
    ----------
    path : DroguePath
    trajectory : FlatnessTrajectory
    report : LimitsReport
    checks : tuple of str
        The towplane checks that decide feasibility.
    """

    path: DroguePath
    trajectory: FlatnessTrajectory
    report: LimitsReport
    checks: tuple[str, ...]

    @property
    def cable_feasible(self) -> bool:
        """True when the cable stays taut and the inverse did not diverge.

        A ``band_limit`` report of the inverse (the request had content above the drogue link's
        cut-off and was filtered) does not count: the plan's own drogue path, which is what the
        planner measures, is the filtered one.
        """
        return not any(v.kind in ("slack", "diverged") for v in self.trajectory.feasibility.violations)

    @property
    def violated(self) -> list[str]:
        """The deciding checks that fail, plus ``"cable"`` when the cable goes slack."""
        names = [c for c in self.checks if c in self.report.checks and not self.report.checks[c].ok]
        return names + ([] if self.cable_feasible else ["cable"])

    @property
    def feasible(self) -> bool:
        """True when the cable is taut and every deciding check holds."""
        return not self.violated

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready facts: feasibility, the deciding checks and the towplane's extremes."""
        s = self.report.state
        return {
            "feasible": self.feasible,
            "violated": self.violated,
            "max_bank_deg": float(np.degrees(np.max(np.abs(s.bank_rad)))),
            "min_airspeed_m_s": float(np.min(s.airspeed_m_s)),
            "max_airspeed_m_s": float(np.max(s.airspeed_m_s)),
            "min_tension_N": float(self.trajectory.feasibility.min_tension_N),
            "request_band_limit_m": float(self.trajectory.feasibility.request_deviation_max_m),
            "checks": {c: self.report.checks[c].to_dict() for c in self.checks if c in self.report.checks},
        }


def evaluate_path(
    path: DroguePath,
    model: CableModel,
    time_s: np.ndarray,
    limits: Limits,
    *,
    checks: Iterable[str] | str = DEFAULT_CHECKS,
    aircraft: TowplaneModel | None = None,
) -> PathEvaluation:
    """Invert a drogue path and check the towplane path it implies.

    Parameters
    ----------
    path : DroguePath
        The drogue command.
    model : CableModel
        Cable, air and wind (the wind and density of the limits check come from it too).
    time_s : array (k,)
        Uniform sample times of the inverse and the check.
    limits : Limits
    checks : iterable of str or "all"
        The towplane checks that decide feasibility.
    aircraft : TowplaneModel, optional
    """
    plan = make_plan(path, model, limits, np.asarray(time_s, float), aircraft=aircraft, with_replay=False)
    trajectory, report = plan.trajectory, plan.limits
    names = tuple(report.checks) if checks == "all" else tuple(checks)
    return PathEvaluation(path, trajectory, report, names)


# --------------------------------------------------------------------------- transitions
@dataclass
class TransitionPlan:
    """Result of :func:`fastest_transition`.

    Attributes
    ----------
    duration_s : float
        Shortest feasible duration found.
    blend : str
    path : CircleTransition
    evaluation : PathEvaluation
        At `duration_s`.
    faster_duration_s : float
        The largest duration found infeasible (``(1 - rel_tol) * duration_s`` or closer).
    faster_violated : list of str
        What fails at `faster_duration_s`.
    tried : list of (duration_s, feasible)
        Every duration evaluated, for every blend tried.
    evaluations : int
        Number of inverses computed.
    """

    duration_s: float
    blend: str
    path: CircleTransition
    evaluation: PathEvaluation
    faster_duration_s: float
    faster_violated: list[str]
    tried: list[tuple[str, float, bool]] = field(default_factory=list)
    evaluations: int = 0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready facts."""
        return {
            "duration_s": self.duration_s,
            "blend": self.blend,
            "faster_duration_s": self.faster_duration_s,
            "faster_violated": self.faster_violated,
            "evaluations": self.evaluations,
            "plan": self.evaluation.to_dict(),
            "tried": [{"blend": b, "duration_s": d, "feasible": f} for b, d, f in self.tried],
        }


def fastest_transition(
    model: CableModel,
    airspeed_m_s: float,
    from_radius_m: float,
    to_radius_m: float,
    limits: Limits,
    *,
    towplane_altitude_m: float = 2500.0,
    blends: Sequence[str] = ("erf",),
    checks: Iterable[str] | str = DEFAULT_CHECKS,
    dt_s: float = 0.1,
    margin_s: float = 60.0,
    initial_duration_s: float = 100.0,
    max_duration_s: float = 3000.0,
    rel_tol: float = 0.01,
    aircraft: TowplaneModel | None = None,
) -> TransitionPlan:
    """The fastest feasible transition between two relative-equilibrium drogue orbits.

    Parameters
    ----------
    model : CableModel
        Calm-air cable model (relative equilibria need calm air).
    airspeed_m_s : float
        Towplane speed of both equilibria [m/s].
    from_radius_m, to_radius_m : float
        Drogue radii of the start and end orbits [m].
    limits : Limits
    towplane_altitude_m : float
        Tow-point altitude of both equilibria [m].
    blends : sequence of str
        Blend shapes to try (:func:`cosim.planning.paths.make_blend` names); the fastest is returned.
    checks : iterable of str or "all"
        The towplane checks that decide feasibility (the cable must stay taut as well).
    dt_s : float
        Sample step of the inverse [s].
    margin_s : float
        Steady orbit checked before and after the blend [s] (at least half the duration).
    initial_duration_s, max_duration_s : float
        Start of the bracket search, and the longest duration tried [s].
    rel_tol : float
        Relative width of the final bracket.
    aircraft : TowplaneModel, optional

    Raises
    ------
    InfeasibleError
        If no duration up to `max_duration_s` is feasible (e.g. an end orbit itself is not).
    """
    e0 = equilibrium_at_airspeed(model, from_radius_m, airspeed_m_s, towplane_altitude_m)
    e1 = equilibrium_at_airspeed(model, to_radius_m, airspeed_m_s, towplane_altitude_m)
    start, end = equilibrium_circle(e0), equilibrium_circle(e1)
    tried: list[tuple[str, float, bool]] = []
    best: TransitionPlan | None = None
    count = 0
    for name in blends:
        blend = make_blend(name)
        cache: dict[float, PathEvaluation] = {}

        def feasible(duration: float, blend=blend, cache=cache, name=name) -> bool:
            nonlocal count
            if duration not in cache:
                path = CircleTransition(start, end, 0.0, duration, blend)
                pad = max(margin_s, 0.5 * duration)
                t = np.arange(-pad, duration + pad + 0.5 * dt_s, dt_s)
                cache[duration] = evaluate_path(path, model, t, limits, checks=checks, aircraft=aircraft)
                count += 1
                tried.append((name, duration, cache[duration].feasible))
            return cache[duration].feasible

        hi = float(initial_duration_s)
        lo = None
        if feasible(hi):
            lo = hi / 2
            while feasible(lo):
                hi, lo = lo, lo / 2
                if lo < 1.0:
                    lo = 0.0  # feasible down to a second: call zero the infeasible end
                    break
        else:
            while not feasible(hi):
                lo, hi = hi, 2 * hi
                if hi > max_duration_s:
                    break
            if not cache[hi].feasible:
                continue
        while hi - lo > rel_tol * hi:
            mid = 0.5 * (lo + hi)
            if feasible(mid):
                hi = mid
            else:
                lo = mid
        if best is None or hi < best.duration_s:
            faster = cache.get(lo)
            best = TransitionPlan(
                duration_s=hi,
                blend=name,
                path=cache[hi].path,
                evaluation=cache[hi],
                faster_duration_s=lo,
                faster_violated=faster.violated if faster is not None else [],
            )
    if best is None:
        raise InfeasibleError(
            f"no feasible transition from {from_radius_m} m to {to_radius_m} m at {airspeed_m_s} m/s "
            f"within {max_duration_s} s (blends {', '.join(blends)})"
        )
    best.tried = tried
    best.evaluations = count
    return best
