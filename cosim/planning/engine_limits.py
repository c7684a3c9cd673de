"""Thrust limits of the engine flown: full throttle and idle, as fractions of its thrust.

:class:`EngineThrust` is a fraction of the towplane model's full-throttle thrust (over its idle
thrust at the low end); :func:`engine_limits` keeps a margin inside both ends of the engine's
range and leads the thrust by the engine's lags; :func:`wind_orbit_limits` is what the wind-orbit
optimiser is held to (the towplane's limits less the path's margins); :func:`emptied_limits`
names the limits that margins have narrowed to nothing.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

import numpy as np

from cosim.planning.commands import WindOrbitCommand
from cosim.planning.limits import Limits, TowplaneModel

__all__ = ["EngineThrust", "emptied_limits", "engine_limits", "wind_orbit_limits"]


@dataclass(frozen=True)
class EngineThrust:
    """A fraction of the aircraft's full-throttle thrust, over its idle thrust when `above_idle`.

    The ``available_thrust`` (``EngineThrust(1 - margin)``) and ``min_thrust``
    (``EngineThrust(margin, above_idle=True)``) of a :class:`~cosim.planning.limits.Limits`.

    Attributes
    ----------
    fraction : float
        Of the full-throttle thrust.
    above_idle : bool
        Add the idle thrust (the low end of the engine's range).
    aircraft : TowplaneModel
        The aircraft flown (its engine's thrust).
    """

    fraction: float
    above_idle: bool = False
    aircraft: TowplaneModel = field(default_factory=TowplaneModel)

    def __call__(
        self, airspeed_m_s: np.ndarray, altitude_m: np.ndarray, density_kg_m3: np.ndarray
    ) -> np.ndarray:
        """The thrust [N] at these airspeeds, altitudes and densities."""
        model = self.aircraft
        idle = model.idle_thrust_N if self.above_idle else 0.0
        return idle + self.fraction * model.available_thrust_N(airspeed_m_s, altitude_m, density_kg_m3)


def engine_limits(
    base: Limits, thrust_margin: float = 0.0, aircraft: TowplaneModel | None = None, **changes: float
) -> Limits:
    """`base` with the engine's whole range: full throttle, idle and its lags.

    The thrust (led by the engine's two lags, :func:`cosim.planning.limits.thrust_command`) is
    kept `thrust_margin` of the full-throttle thrust inside both ends, full throttle and idle;
    `changes` replace any other field.

    Parameters
    ----------
    base : Limits
        The towplane's limits.
    thrust_margin : float
        Fraction of the full-throttle thrust kept in hand at both ends.
    aircraft : TowplaneModel, optional
        The aircraft flown (default the project's towplane).
    """
    aircraft = aircraft or TowplaneModel()
    return replace(
        base,
        available_thrust=EngineThrust(1.0 - thrust_margin, aircraft=aircraft),
        min_thrust=EngineThrust(thrust_margin, above_idle=True, aircraft=aircraft),
        thrust_lags_s=aircraft.thrust_time_constants_s,
        **changes,
    )


def wind_orbit_limits(
    base: Limits, command: WindOrbitCommand, aircraft: TowplaneModel | None = None
) -> Limits:
    """The towplane's limits `base` less the path's margins (the optimiser's constraints).

    The margins apply to the bank, the airspeed band, the climb rate, the lift coefficient
    (C_L,max of the towplane model) and the thrust at both ends of the engine's range (full
    throttle and idle, the thrust command leading the engine's lags: :func:`engine_limits`);
    dV/dt and the load factor keep their bounds.
    """
    return engine_limits(
        base,
        command.thrust_margin,
        aircraft,
        max_lift_coefficient=base.max_lift_coefficient - command.lift_margin,
        max_bank_rad=base.max_bank_rad - command.bank_margin_rad,
        min_airspeed_m_s=base.min_airspeed_m_s + command.airspeed_margin_m_s,
        max_airspeed_m_s=base.max_airspeed_m_s - command.airspeed_margin_m_s,
        max_climb_rate_m_s=base.max_climb_rate_m_s - command.climb_margin_m_s,
    )


def emptied_limits(limits: Limits, altitude_m: float, density_kg_m3: float) -> list[str]:
    """The fields of `limits` that bound nothing any more (margins that exceed or invert a limit).

    Every field: a ``max_*`` bound must be positive, and above its ``min_*`` counterpart when it
    has one (the airspeed band after its margins); a ``min_*`` bound must not be negative. The
    thrust band (``min_thrust`` up to ``available_thrust``) must be open at some airspeed of the
    airspeed band, at `altitude_m` and `density_kg_m3`.

    Returns
    -------
    list of str
        The names of the fields, in the order of :class:`~cosim.planning.limits.Limits`.
    """
    values = {f.name: getattr(limits, f.name) for f in fields(limits)}
    empty = []
    for name, value in values.items():
        if not isinstance(value, int | float) or value is None:
            continue
        if name.startswith("max_"):
            low = values.get("min_" + name[4:])
            if not value > 0.0 or (isinstance(low, int | float) and not value > low):
                empty.append(name)
        elif name.startswith("min_") and not value >= 0.0:
            empty.append(name)
    top, bottom = limits.available_thrust, limits.min_thrust
    low, high = limits.min_airspeed_m_s, limits.max_airspeed_m_s
    if top is not None and bottom is not None and low is not None and high is not None and high > low:
        speeds = np.linspace(low, high, 17)
        z, rho = np.full_like(speeds, altitude_m), np.full_like(speeds, density_kg_m3)
        if not np.any(np.asarray(top(speeds, z, rho)) > np.asarray(bottom(speeds, z, rho))):
            empty.append("min_thrust")
    return empty
