"""``kind = "wind_orbit"``: the towplane path optimised for the wind (paper Figures 4-6).

The optimised orbit (:func:`cosim.planning.wind_orbit_plan.wind_orbit_plan`, cached on disk),
from the start or switched on part-way through the plain ground-timed orbit, started in its
periodic state. ``cosim plan`` optimises it (``plan_method`` ``"wind_orbit"``).

With ``[towplane] orbit = "tightest"`` the optimiser starts not from the ``[towplane]`` orbit
timed over the ground but from the tightest plain airspeed-held orbit within the limits
(:func:`cosim.coupling.plan_kinds.orbit.tightest`, the search of ``kind = "orbit"``), whose
period it keeps: the optimum is then no worse than the plain orbit it starts from whenever that
start is inside the optimiser's limits (the tightest search's limits are the same, less the
same flying margins; the start's worst scaled margin is recorded in ``orbit_choice``). No
orbit within the limits, or an optimum outside them, is refused before flying
(:class:`cosim.errors.InfeasibleError`) naming the reason.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

from cosim.coupling.periodic_run import PeriodicRun
from cosim.coupling.plan_kinds import orbit as orbit_kind
from cosim.coupling.settings import FlightSetup
from cosim.errors import InfeasibleError, InputError
from cosim.planning.commands import OrbitCommand, WindOrbitCommand
from cosim.planning.engine_limits import emptied_limits, wind_orbit_limits
from cosim.planning.limits import Limits
from cosim.planning.wind_orbit import WindOrbit
from cosim.planning.wind_orbit_plan import NominalOrbit, wind_orbit_plan

__all__ = [
    "chosen_nominal",
    "nominal_orbit",
    "optimiser_limits",
    "plan",
    "plan_method",
    "start_report",
    "target_problem",
]


def nominal_orbit(setup: FlightSetup, radius_m: float | None = None, timing: str = "ground") -> NominalOrbit:
    """The set-up's nominal orbit and cable, what the optimiser starts from.

    `radius_m` replaces ``[towplane] orbit_radius_m``; `timing` is the start's
    (:class:`~cosim.planning.wind_orbit_plan.NominalOrbit`).
    """
    tp = setup.towplane
    radius = tp.orbit_radius_m if radius_m is None else float(radius_m)
    return NominalOrbit(
        setup.cable_model, setup.calm_cable_model(), tp.airspeed_m_s, radius,
        setup.environment.altitude_m, tp.direction, setup.source, setup.fingerprint, timing,
    )  # fmt: skip


def chosen_nominal(
    command: WindOrbitCommand, setup: FlightSetup, *, log: Callable[[str], None] | None = None
) -> tuple[NominalOrbit, dict[str, object] | None]:
    """The orbit the optimiser starts from, and the tightest search's answer (None for the nominal one).

    Raises
    ------
    InfeasibleError
        With ``[towplane] orbit = "tightest"``, when no plain orbit fits the limits (naming the
        limit that forbids it).
    """
    if setup.towplane.orbit != "tightest":
        return nominal_orbit(setup), None
    _, answer = orbit_kind.tightest(OrbitCommand(center_m=command.center_m), setup, log=log)
    line = answer.line(setup.towplane.airspeed_m_s)
    if not answer.feasible:
        raise InfeasibleError(f"{setup.where('towplane.orbit', 'towplane.airspeed_m_s')}: {line}")
    if log is not None:
        log(f"{line}; the wind orbit's optimiser starts from it, airspeed held")
    return nominal_orbit(setup, answer.radius_m, "airspeed"), answer.to_dict()


def start_report(result: WindOrbit) -> dict[str, object]:
    """The optimiser's start against its optimum (``orbit_choice`` of a ``tightest`` wind orbit).

    ``start_worst_margin`` is the start's worst scaled limit margin on the optimiser's grid (the
    first entry of the optimiser's history): at or above zero, the start is inside the limits and
    the optimum is no worse than it.
    """
    first = result.history[0] if result.history else {}
    margin = float(first.get("worst_margin", float("nan")))
    return {
        "plain_excursion_m": result.start_excursion_m,
        "optimised_excursion_m": result.excursion_m,
        "start_worst_margin": margin,
        "start_feasible": bool(margin >= 0.0),
        "no_worse_than_start": bool(result.excursion_m <= result.start_excursion_m),
        "optimiser_message": result.message,
    }


_BAND = ("path.airspeed_margin_m_s", "towplane.min_airspeed_m_s", "towplane.max_airspeed_m_s")
#: Each limit the path's margins narrow: (the margin's key, the keys of the limit it narrows).
MARGIN_KEYS = {
    "max_bank_rad": ("path.bank_margin_deg", "towplane.max_bank_deg"),
    "min_airspeed_m_s": _BAND,
    "max_airspeed_m_s": _BAND,
    "max_climb_rate_m_s": ("path.climb_margin_m_s", "towplane.max_climb_rate_m_s"),
    "max_lift_coefficient": ("path.lift_margin", "towplane.model"),
    "min_thrust": ("path.thrust_margin", "towplane.model"),
}


def optimiser_limits(command: WindOrbitCommand, setup: FlightSetup) -> Limits:
    """The towplane's limits less the command's margins, the thrust of the aircraft flown.

    Raises
    ------
    InputError
        When a margin exceeds or inverts the limit it narrows (:func:`~cosim.planning.engine_limits.
        emptied_limits`), naming the margin's key and the limit's.
    """
    limits = wind_orbit_limits(setup.limits, command, setup.aircraft)
    altitude = setup.environment.altitude_m
    empty = emptied_limits(limits, altitude, float(setup.environment.atmosphere.density(altitude)))
    if empty:
        keys = list(dict.fromkeys(k for name in empty for k in MARGIN_KEYS.get(name, (f"towplane.{name}",))))
        raise InputError(
            f"{setup.where(*keys)}: the path's margins leave nothing of the limits they narrow "
            f"({', '.join(empty)} after margins; keys {', '.join(keys)})"
        )
    return limits


def plan_method(command: WindOrbitCommand, setup: FlightSetup) -> str:
    """``cosim plan`` optimises the orbit."""
    return "wind_orbit"


def target_problem(command: WindOrbitCommand) -> str | None:
    """The optimised orbit flown from the start moves over a target; one switched on part-way does not.

    A switched run flies two periodic states (the plain orbit's, then the optimum's), and one
    shift cannot put both drogue means on the target.
    """
    if command.start_s > 0.0:
        return (f"path.kind = 'wind_orbit' switched on part-way (path.start_s = {command.start_s:g} s) "
                "cannot be placed over a target; set path.start_s = 0")  # fmt: skip
    return None


def plan(
    command: WindOrbitCommand, setup: FlightSetup, *, strict: bool = False,
    log: Callable[[str], None] | None = None,
) -> PeriodicRun:  # fmt: skip
    """The optimised orbit as a run plan (module docstring)."""
    limits = optimiser_limits(command, setup)
    nominal, choice = chosen_nominal(command, setup, log=log)
    run = PeriodicRun.of(wind_orbit_plan(nominal, command, limits, log=log))
    if choice is None:
        return run
    result = run.wind_orbit
    choice = {**choice, **start_report(result)}
    if not result.feasible:
        violated = ", ".join(result.report.violated) or "cable tension"
        raise InfeasibleError(
            f"{setup.where('towplane.orbit', 'path.kind')}: the wind orbit's optimiser ({result.message}) "
            f"found no orbit within the limits from the tightest plain orbit ({choice['radius_m']:.1f} m): "
            f"violated {violated}"
        )
    return dataclasses.replace(run, choice=choice)
