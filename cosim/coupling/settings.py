"""The typed set-up of a flight: environment, cable, drogue, towplane and time settings.

A scenario file is read into these objects by :mod:`cosim.app.scenario`; everything below the app
layer (planning a run, building the co-simulation) works on them alone, so that a library user
can plan and fly without a scenario file.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

from cosim.coupling.drogue_feedback import FeedbackConfig
from cosim.errors import InputError
from cosim.physics.atmosphere import Atmosphere, WindField
from cosim.physics.cable import CableModel, CableParameters, DrogueParameters
from cosim.physics.turbulence import TurbulenceField, TurbulenceSpec
from cosim.planning.limits import Limits, TowplaneModel

__all__ = ["EnvironmentConfig", "FlightSetup", "SimulationConfig", "TowplaneConfig", "limits_of"]


@dataclass(frozen=True)
class EnvironmentConfig:
    """Environment: the towplane altitude [m], the atmosphere, the wind, the turbulence, the forecast.

    Attributes
    ----------
    altitude_m : float
    atmosphere : Atmosphere
    wind : WindField
        The steady wind the flight meets (``[environment.wind]``).
    turbulence : TurbulenceSpec
        The turbulence the flight meets on top of it (``[environment.turbulence]``; off by default).
    forecast : WindField or None
        The wind the planner believes (``[planning.wind]``); None: the wind itself.
    """

    altitude_m: float
    atmosphere: Atmosphere = field(default_factory=Atmosphere)
    wind: WindField = field(default_factory=WindField)
    turbulence: TurbulenceSpec = field(default_factory=TurbulenceSpec)
    forecast: WindField | None = None

    @property
    def planning_wind(self) -> WindField:
        """The wind every plan is made with: the forecast, else the wind."""
        return self.wind if self.forecast is None else self.forecast

    def for_planning(self) -> EnvironmentConfig:
        """The air as the planner believes it: the forecast as the wind, no turbulence."""
        if self.forecast is None and not self.turbulence.enabled:
            return self
        return replace(self, wind=self.planning_wind, turbulence=TurbulenceSpec(), forecast=None)

    def air_report(self) -> dict[str, object]:
        """What the flight's air and the planner's were, for a run's summary (plain data)."""
        field = self.turbulence_field()
        turbulence: dict[str, object] | None = None
        if field is not None:
            spec, scales = self.turbulence, field.scales
            turbulence = {
                "model": spec.model, "severity": spec.severity, "seed": spec.seed,
                "sigma_horizontal_m_s": scales.sigma_horizontal_m_s,
                "sigma_vertical_m_s": scales.sigma_vertical_m_s,
                "length_horizontal_m": scales.length_horizontal_m,
                "length_vertical_m": scales.length_vertical_m,
                "convection_m_s": field.convection_m_s.tolist(), "modes": field.mode_count,
                "resolved_variance_fraction": field.resolved_fraction, "gust_rotation_rates": "none",
            }  # fmt: skip
        return {"turbulence": turbulence, "planned_with_forecast": self.forecast is not None}

    def turbulence_field(self) -> TurbulenceField | None:
        """The frozen turbulence field of the flight (None when off), carried by the wind.

        The field convects with the steady wind at its reference altitude (the towplane's unless
        ``reference_altitude_m`` says otherwise), and has that altitude's MIL scales.
        """
        spec = self.turbulence
        if not spec.enabled:
            return None
        height = self.altitude_m if spec.reference_altitude_m is None else spec.reference_altitude_m
        return TurbulenceField.from_spec(spec, self.altitude_m, self.wind.velocity(height))


@dataclass(frozen=True)
class TowplaneConfig:
    """The towplane, its nominal orbit and its limits (SI; angles in radians)."""

    model: str = "towplane"
    airspeed_m_s: float = 35.0
    orbit_radius_m: float = 178.25
    max_bank_rad: float = 0.7853981633974483
    min_airspeed_m_s: float = 28.0
    max_airspeed_m_s: float = 60.0
    max_acceleration_m_s2: float = 3.0
    max_climb_rate_m_s: float = 5.0
    direction: int = 1  # +1 counter-clockwise seen from above, -1 clockwise
    #: How far inside max_bank_rad the autopilot clips its bank command [rad].
    bank_protection_rad: float = 0.0
    #: The bank protection's look-ahead [s] (:class:`cosim.flight.autopilot.Autopilot`): the bank
    #: predicted this far ahead at the present roll rate is held inside max_bank_rad; 0: off.
    bank_lead_s: float = 0.5
    #: How the orbit's radius is chosen: ``"nominal"`` (``orbit_radius_m``) or ``"tightest"`` (the
    #: tightest plain orbit within the limits in the wind, :mod:`cosim.planning.tightest_orbit`).
    orbit: str = "nominal"

    @property
    def orbit_rate_rad_s(self) -> float:
        """Signed angular rate of the nominal orbit [rad/s]."""
        return self.direction * self.airspeed_m_s / self.orbit_radius_m


@dataclass(frozen=True)
class SimulationConfig:
    """Time settings of plan and run [s]."""

    duration_s: float = 180.0
    dt_s: float = 1.0 / 120.0
    output_dt_s: float = 0.1
    shape_dt_s: float = 2.0
    plan_dt_s: float = 0.05
    settle_s: float = 0.0
    host: str = "auto"


def limits_of(towplane: TowplaneConfig, **changes: object) -> Limits:
    """The :class:`cosim.planning.limits.Limits` of a towplane's settings.

    Keys the settings do not carry (load factor, C_L,max, thrust) keep the towplane model's
    defaults; `changes` replace any field.
    """
    values: dict[str, object] = {
        "max_bank_rad": towplane.max_bank_rad,
        "min_airspeed_m_s": towplane.min_airspeed_m_s,
        "max_airspeed_m_s": towplane.max_airspeed_m_s,
        "max_longitudinal_acceleration_m_s2": towplane.max_acceleration_m_s2,
        "max_climb_rate_m_s": towplane.max_climb_rate_m_s,
    }
    values.update(changes)
    return Limits(**values)


def _no_origin(*keys: str) -> str:
    return "<setup>"


@dataclass(frozen=True)
class FlightSetup:
    """Everything a run plan and a co-simulation are made from (no scenario object).

    Attributes
    ----------
    environment : EnvironmentConfig
    cable : CableParameters
    drogue : DrogueParameters
    towplane : TowplaneConfig
    simulation : SimulationConfig
    source : str
        Where the set-up came from, for messages (a scenario file, or ``"<setup>"``).
    origin : callable
        ``origin(*keys) -> str``: where the named keys were set, for a message.
    aircraft : TowplaneModel
        The point-mass description of the towplane flown (thrust, drag, C_L,max).
    fingerprint : dict
        Plain data that identifies the cable, drogue and air (for disk caches); default built
        from the typed objects.
    drogue_target_m : tuple of float or None
        ``[drogue] target_m``: the ground point (x, y) [m] the drogue's revolution mean is put
        over (:mod:`cosim.planning.drogue_target`); None: the path's own centre.
    feedback : FeedbackConfig or None
        ``[control] drogue_feedback``: the path's centre corrected in flight from the measured
        drogue (:mod:`cosim.coupling.drogue_feedback`); None: open loop.
    """

    environment: EnvironmentConfig
    cable: CableParameters
    drogue: DrogueParameters
    towplane: TowplaneConfig = field(default_factory=TowplaneConfig)
    simulation: SimulationConfig = field(default_factory=SimulationConfig)
    source: str = "<setup>"
    origin: Callable[..., str] = field(default=_no_origin, repr=False, compare=False)
    aircraft: TowplaneModel = field(default_factory=TowplaneModel)
    fingerprint: dict[str, object] = field(default_factory=dict, repr=False, compare=False)
    drogue_target_m: tuple[float, float] | None = None
    feedback: FeedbackConfig | None = None

    def for_planning(self) -> FlightSetup:
        """The set-up as the planner sees it (:meth:`EnvironmentConfig.for_planning`): plans use it."""
        environment = self.environment.for_planning()
        return self if environment is self.environment else replace(self, environment=environment)

    def cable_model(self, **options: object) -> CableModel:
        """A :class:`cosim.physics.cable.CableModel` of this cable, drogue and air (wind included)."""
        env = self.environment
        return CableModel(self.cable, self.drogue, env.atmosphere, env.wind, **options)

    def calm_cable_model(self) -> CableModel:
        """The same cable, drogue and atmosphere in calm air (for relative equilibria)."""
        return CableModel(self.cable, self.drogue, self.environment.atmosphere)

    @property
    def limits(self) -> Limits:
        """The towplane's limits (:func:`limits_of`)."""
        return limits_of(self.towplane)

    def where(self, *keys: str) -> str:
        """Where `keys` were set (the first override among them, else the source)."""
        return self.origin(*keys) if self.origin is not _no_origin else self.source

    def check_above_ground(self, drogue_altitude_m: float, what: str = "the drogue") -> None:
        """Refuse a computed drogue altitude at or below the ground (a cable longer than the drop to it).

        Raises
        ------
        InputError
            Naming ``cable.length_m`` and ``environment.altitude_m``.
        """
        if not drogue_altitude_m > 0.0:
            where = self.where("cable.length_m", "environment.altitude_m", "path.altitude_m")
            raise InputError(
                f"{where}: {what} would be {-drogue_altitude_m:.0f} m below the ground (cable.length_m = "
                f"{self.cable.length_m:g} m under a towplane at environment.altitude_m = "
                f"{self.environment.altitude_m:g} m)"
            )
