"""The optimised wind orbit of a ``wind_orbit`` command, cached on disk, as a periodic plan.

The optimiser (:func:`cosim.planning.wind_orbit.optimise_wind_orbit`) starts from the nominal
orbit, ground-timed or airspeed-held (:func:`nominal_start`, ``NominalOrbit.timing``), and takes
minutes, so its result is cached on disk, keyed by everything it depends on (the cable, drogue,
air, wind, limits, the command's optimiser keys, the code and the package versions;
:mod:`cosim.planning.wind_orbit_cache`, which checks every entry before it is used). ``cosim plan``
fills the cache and ``cosim run`` reuses it.
:func:`wind_orbit_plan` makes the :class:`~cosim.planning.periodic_plan.PeriodicPlan` flown: the
optimised orbit from the start, or switched on at ``start_s`` after the plain ground-timed orbit of
the same period.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from cosim.errors import stderr_line
from cosim.physics.cable import CableModel
from cosim.physics.equilibrium import RelativeEquilibrium
from cosim.planning import paths
from cosim.planning.commands import BLEND_NAMES, WindOrbitCommand, command_table
from cosim.planning.limits import Limits
from cosim.planning.periodic_plan import (
    PeriodicPlan,
    nominal_equilibrium,
    plain_orbit,
    settled_state,
    steady_start,
)
from cosim.planning.periodic_state import FourierOrbit, PeriodicState
from cosim.planning.wind_orbit import (
    CircleGeometry,
    SwitchedOrbit,
    WindOrbit,
    evaluate_wind_orbit,
    ground_timed_circle,
    optimise_wind_orbit,
)
from cosim.planning.wind_orbit_cache import CACHE_VERSION, cache_key, entry_path, read_entry, write_entry

__all__ = [
    "CACHE_VERSION",
    "NominalOrbit",
    "cache_file",
    "cache_inputs",
    "nominal_start",
    "optimised_orbit",
    "wind_orbit_plan",
]


@dataclass(frozen=True)
class NominalOrbit:
    """The towplane's nominal orbit and the cable it tows (what a wind orbit starts from).

    Attributes
    ----------
    make_model : callable
        ``make_model()`` -> a fresh :class:`CableModel` of the cable in the wind.
    calm_model : CableModel
        The same cable in calm air (for the nominal equilibrium).
    airspeed_m_s, orbit_radius_m, altitude_m : float
        The nominal orbit [m/s, m, m].
    direction : int
        +1 counter-clockwise, -1 clockwise.
    source : str
        Named in messages.
    fingerprint : mapping
        Plain data identifying the cable, drogue and air (part of the cache key).
    timing : {"ground", "airspeed"}
        How the optimiser's starting orbit is timed (:func:`nominal_start`): at a constant angular
        rate, or at the held airspeed (the plain orbit a pilot flies; ``[towplane] orbit =
        "tightest"`` starts there).
    """

    make_model: Callable[[], CableModel]
    calm_model: CableModel
    airspeed_m_s: float
    orbit_radius_m: float
    altitude_m: float
    direction: int = 1
    source: str = "<setup>"
    fingerprint: Mapping[str, object] = field(default_factory=dict)
    timing: str = "ground"

    def equilibrium(self) -> RelativeEquilibrium:
        """The orbit's calm relative equilibrium (:func:`~.periodic_plan.nominal_equilibrium`)."""
        return nominal_equilibrium(
            self.calm_model, self.airspeed_m_s, self.orbit_radius_m, self.altitude_m, self.direction,
            source=self.source,
        )  # fmt: skip


def cache_inputs(
    nominal: NominalOrbit, command: WindOrbitCommand, limits: Limits, start: FourierOrbit
) -> dict[str, object]:
    """The inputs an optimum depends on, as plain data (part of its cache key)."""
    table = {k: v for k, v in command_table(command).items() if k not in ("start_s", "duration_s", "blend")}
    return {
        **dict(nominal.fingerprint),
        "limits": {k: v for k, v in limits.__dict__.items() if k not in ("available_thrust", "min_thrust")},
        "thrust": [repr(limits.available_thrust), repr(limits.min_thrust)],
        "path": table,
        "start": np.round(start.coefficients_m, 9).tolist(),
    }


def cache_file(nominal: NominalOrbit, command: WindOrbitCommand, limits: Limits, start: FourierOrbit) -> Path:
    """The cache file of the optimised orbit for these inputs."""
    return entry_path(cache_key(cache_inputs(nominal, command, limits, start)))


def nominal_start(
    nominal: NominalOrbit, command: WindOrbitCommand, *, warn: Callable[[str], None] | None = None
) -> tuple[FourierOrbit, PeriodicState, RelativeEquilibrium]:
    """The optimiser's start: the nominal orbit, its periodic state, the calm equilibrium.

    The orbit is the nominal circle (its calm relative equilibrium's radius and tow-point
    altitude, about the command's ``center_m``), timed by ``nominal.timing``: at a constant
    angular rate over the command's ``period_s`` (default 2 pi R / V), or at the held airspeed in
    the wind at its altitude (:func:`cosim.planning.periodic_plan.plain_orbit`, whose period is its
    own). The periodic state, of the orbit cut to the command's harmonics, is found from the calm
    equilibrium's cable.
    """
    equilibrium = nominal.equilibrium()
    top_p, _, _, q, v = equilibrium.inertial_state(0.0)
    geometry = CircleGeometry(equilibrium.towplane_radius_m, float(top_p[2]), tuple(command.center_m))
    phase = math.atan2(top_p[1], top_p[0])
    if nominal.timing == "airspeed":
        wind = nominal.make_model().wind
        start = plain_orbit(geometry, equilibrium.towplane_airspeed_m_s, "airspeed", wind,
                            direction=nominal.direction, phase_rad=phase)  # fmt: skip
    else:
        period = command.period_s or (2 * math.pi * geometry.radius_m / equilibrium.towplane_airspeed_m_s)
        start = ground_timed_circle(geometry, period, direction=nominal.direction, phase_rad=phase)
    shift = start(np.zeros(1))[0][0] - top_p
    state = settled_state(
        nominal.make_model(), start.resized(command.harmonics), (q + shift, v), command.samples_per_period,
        warn=warn,
    )  # fmt: skip
    return start, state, equilibrium


def optimised_orbit(
    nominal: NominalOrbit,
    command: WindOrbitCommand,
    limits: Limits,
    *,
    use_cache: bool = True,
    log: Callable[[str], None] | None = None,
) -> tuple[WindOrbit, RelativeEquilibrium]:
    """The optimised wind orbit of `command` under `limits` (cached) and the nominal equilibrium.

    Parameters
    ----------
    nominal : NominalOrbit
    command : WindOrbitCommand
    limits : Limits
        The optimiser's constraints (:func:`cosim.planning.engine_limits.wind_orbit_limits`).
    use_cache : bool
        Read the cache when it holds the result (it is written in any case).
    log : callable, optional
        Progress lines (default: none).
    """
    say = log or (lambda message: None)
    start, start_state, equilibrium = nominal_start(nominal, command, warn=log)
    model = nominal.make_model()
    options = {"objective": command.objective, "steps_per_period": command.samples_per_period}
    key = cache_key(cache_inputs(nominal, command, limits, start))
    file = entry_path(key)
    cached = None
    if use_cache:
        report = log or stderr_line
        cached = read_entry(file, key, links=model.links, harmonics=command.harmonics, report=report)
    if cached is not None:
        orbit = FourierOrbit.from_dict(cached["orbit"])
        initial = (cached["positions_m"], cached["velocities_m_s"])
        names = ("success", "message", "iterations", "jacobians", "forward_runs", "wall_time_s", "history")
        facts = {k: cached[k] for k in names}
        say(f"wind orbit: optimised path read from the cache {file}")
        result = evaluate_wind_orbit(
            model, orbit, limits, start_state=start_state, initial=initial, **options, **facts
        )
        return result, equilibrium
    say(
        f"wind orbit: optimising {command.harmonics} harmonics ({command.objective}) through the forward "
        f"cable model, at most {command.iterations} SLSQP iterations"
    )
    result = optimise_wind_orbit(
        model, start, limits, harmonics=command.harmonics, vertical_weight=command.vertical_weight,
        start_state=start_state, maxiter=command.iterations, log=say, **options,
    )  # fmt: skip
    cached = {
        "orbit": result.orbit.to_dict(),
        "positions_m": result.state.positions_m.tolist(),
        "velocities_m_s": result.state.velocities_m_s.tolist(),
        "success": result.success,
        "message": result.message,
        "iterations": result.iterations,
        "jacobians": result.jacobians,
        "forward_runs": result.forward_runs,
        "wall_time_s": result.wall_time_s,
        "history": result.history,
    }
    write_entry(file, key, cached, log or stderr_line)
    return result, equilibrium



def wind_orbit_plan(
    nominal: NominalOrbit,
    command: WindOrbitCommand,
    limits: Limits,
    *,
    log: Callable[[str], None] | None = None,
) -> PeriodicPlan:
    """The optimised orbit of a ``wind_orbit`` command, from the start or switched on part-way."""
    result, equilibrium = optimised_orbit(nominal, command, limits, log=log)
    plain = result.start_state.orbit.resized(1)
    geometry = CircleGeometry(
        equilibrium.towplane_radius_m, float(plain.coefficients_m[0, 2]), command.center_m
    )
    excursion = f"drogue excursion {result.start_excursion_m:.1f} -> {result.excursion_m:.1f} m predicted"
    wind = nominal.make_model().wind
    if command.start_s <= 0.0:
        state = result.state.advanced(nominal.make_model(), steady_start(result.state, wind))
        return PeriodicPlan(
            state.orbit, state, result.orbit.period_s, nominal.direction, "optimised",
            equilibrium.towplane_airspeed_m_s, geometry,
            f"optimised wind orbit ({command.objective}, {command.harmonics} harmonics; {excursion}), "
            "started in its periodic state where it is nearest a steady level turn",
            wind_orbit=result,
        )  # fmt: skip
    duration = command.duration_s or result.orbit.period_s
    blend = paths.make_blend(BLEND_NAMES[command.blend])
    motion = SwitchedOrbit(plain, result.orbit, command.start_s, duration, blend)
    return PeriodicPlan(
        motion, replace(result.start_state), result.orbit.period_s, nominal.direction, "optimised",
        equilibrium.towplane_airspeed_m_s, geometry,
        f"plain ground-timed orbit, the optimised wind orbit switched on at t = {command.start_s:g} s over "
        f"{duration:.1f} s ({excursion}), started in the plain orbit's periodic state",
        wind_orbit=result, switch_s=float(command.start_s),
    )  # fmt: skip
