"""``kind = "wind_orbit"``: the towplane path optimised for the wind (paper Figures 4-6).

The optimised orbit (:func:`cosim.planning.wind_orbit_plan.wind_orbit_plan`, cached on disk),
from the start or switched on part-way through the plain ground-timed orbit, started in its
periodic state. ``cosim plan`` optimises it (``plan_method`` ``"wind_orbit"``).
"""

from __future__ import annotations

from collections.abc import Callable

from cosim.coupling.periodic_run import PeriodicRun
from cosim.coupling.settings import FlightSetup
from cosim.errors import InputError
from cosim.planning.commands import WindOrbitCommand
from cosim.planning.engine_limits import emptied_limits, wind_orbit_limits
from cosim.planning.limits import Limits
from cosim.planning.wind_orbit_plan import NominalOrbit, wind_orbit_plan

__all__ = ["nominal_orbit", "optimiser_limits", "plan", "plan_method", "target_problem"]


def nominal_orbit(setup: FlightSetup) -> NominalOrbit:
    """The set-up's nominal orbit and cable, what the optimiser starts from."""
    tp = setup.towplane
    return NominalOrbit(
        setup.cable_model, setup.calm_cable_model(), tp.airspeed_m_s, tp.orbit_radius_m,
        setup.environment.altitude_m, tp.direction, setup.source, setup.fingerprint,
    )  # fmt: skip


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
    return PeriodicRun.of(wind_orbit_plan(nominal_orbit(setup), command, limits, log=log))
