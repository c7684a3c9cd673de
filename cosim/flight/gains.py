"""What the autopilot's design gives and its law flies: the loop gains and the feed-forward's aircraft model.

Two records, kept apart: :class:`LoopGains` (the feedback gains, chosen by loop shaping in
:mod:`cosim.flight.autopilot_design`) and :class:`AircraftModel` (the aircraft's sensitivities
at the design point that the feed-forward needs, measured by trims and read off the linear model).
:class:`AutopilotTuning` pairs them; the run-time law (:mod:`cosim.flight.autopilot_law`) reads
their numbers by name, in its own order (:meth:`AutopilotTuning.law_values`). This module needs
neither python-control nor JSBSim.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, fields


@dataclass(frozen=True)
class LoopGains:
    """Autopilot feedback gains (SI; control surfaces and throttle in normalized units).

    Inner loops (``u = u_trim - (k1 (e + w_i * integral e) + k2 * rate)``):

    roll_rad / roll_rate_s / roll_integral_rad_s : aileron per rad of bank error, per rad/s of
        phi-dot, and the integral corner [rad/s].
    sideslip / yaw_rate_s / sideslip_integral_rad_s : rudder per rad of side-slip, per rad/s of
        yaw-rate deviation from the coordinated turn's, and the integral corner.
    pitch / pitch_rate_s / pitch_integral_rad_s : elevator per rad of pitch error, per rad/s of
        theta-dot, and the integral corner.
    speed_per_m_s / speed_integral_rad_s : throttle per m/s of airspeed error, integral corner.

    Outer loops:

    altitude_rad_m / climb_rad_s_m / altitude_integral_rad_s : pitch command per m of altitude
        error, per m/s of climb-rate error, integral corner.
    cross_m_s2_m / cross_rate_s / cross_integral_rad_s : lateral acceleration command per m of
        cross-track error, per m/s of cross-track rate, integral corner.
    along_s / along_integral_rad_s : airspeed command per m of along-track error [1/s] and its
        integral corner.
    """

    roll_rad: float
    roll_rate_s: float
    roll_integral_rad_s: float
    sideslip: float
    yaw_rate_s: float
    sideslip_integral_rad_s: float
    pitch: float
    pitch_rate_s: float
    speed_per_m_s: float
    speed_integral_rad_s: float
    altitude_rad_m: float
    climb_rad_s_m: float
    altitude_integral_rad_s: float
    cross_m_s2_m: float
    cross_rate_s: float
    cross_integral_rad_s: float
    along_s: float
    along_integral_rad_s: float = 0.0
    pitch_integral_rad_s: float = 0.0


@dataclass(frozen=True)
class AircraftModel:
    """The feed-forward's aircraft model at the design point (SI; controls in normalized units).

    Measured by trims at the design point (:class:`cosim.flight.design_point.DesignPoint`) and
    read off its linear model:

    design_airspeed_m_s : the aircraft's airspeed at the design point [m/s].
    thrust_per_throttle_N, thrust_per_airspeed_N_s_m : the thrust's change per unit throttle [N]
        and per m/s of airspeed at constant throttle [N s/m] there (JSBSim's propeller thrust in
        the trims; the run-time law takes the thrust as linear in both).
    lift_slope_m2_rad : lift per radian of angle of attack and per unit dynamic pressure [m^2/rad]
        (S dC_L/d alpha, with the elevator's trim lift).
    drag_area_m2, induced_drag_per_m2 : the drag polar D = q S C_D0 + k L^2 / (q S): S C_D0 [m^2]
        and k / S [1/m^2].
    rudder_per_side_N, aileron_per_side_N, bank_per_side_N : the trim rudder and aileron [1/N] per
        newton of tow force along the body's y axis at the hitch (its yawing and rolling moments),
        and the bank [rad/N] beyond the point mass's that the rudder's side force asks for.
    aileron_per_roll_rate_s, elevator_per_pitch_rate_s : the aileron for a steady roll rate and the
        elevator for a steady pitch rate of the linear model, -L_p / L_da and -M_q / M_de [s/rad]:
        the feed-forward of the feed-forward attitude's rates.
    rudder_per_aileron, rudder_per_roll_rate_s : rudder per unit of aileron beyond its feed-forward
        and per rad/s of roll rate, -N_da / N_dr and -N_p / N_dr of the linear model: the rudder
        that cancels the aileron's adverse yaw and the yaw due to roll rate.
    thrust_lag_s, thrust_lag_product_s2 : the sum t1 + t2 [s] and the product t1 t2 [s^2] of the
        thrust's two lags behind the throttle (:func:`cosim.flight.design_point.thrust_response`):
        the design model's throttle acts through 1 / ((1 + t1 s)(1 + t2 s)), and the law's
        throttle feed-forward leads by its inverse, T + (t1 + t2) T' + t1 t2 T''.
    thrust_map : (throttle, thrust [N]) pairs, the engine's static map at the design airspeed
        (:class:`cosim.flight.design_point.DesignPoint`); the law turns thrust into throttle
        through it (empty: linearly, ``thrust_per_throttle_N``).
    """

    design_airspeed_m_s: float = 35.0
    thrust_per_throttle_N: float = 1.0e3
    thrust_per_airspeed_N_s_m: float = 0.0
    lift_slope_m2_rad: float = 80.0
    drag_area_m2: float = 0.0
    induced_drag_per_m2: float = 0.0
    rudder_per_side_N: float = 0.0
    aileron_per_side_N: float = 0.0
    bank_per_side_N: float = 0.0
    aileron_per_roll_rate_s: float = 0.0
    elevator_per_pitch_rate_s: float = 0.0
    rudder_per_aileron: float = 0.0
    rudder_per_roll_rate_s: float = 0.0
    thrust_lag_s: float = 0.0
    thrust_lag_product_s2: float = 0.0
    thrust_map: tuple[tuple[float, float], ...] = ()


@dataclass(frozen=True)
class AutopilotTuning:
    """The autopilot's design: its loop gains and the feed-forward's aircraft model.

    Attributes
    ----------
    gains : LoopGains
    aircraft : AircraftModel
    """

    gains: LoopGains
    aircraft: AircraftModel

    def law_values(self, names: Iterable[str]) -> list[float]:
        """The numbers called `names` (fields of :attr:`gains` or :attr:`aircraft`), in that order.

        Raises
        ------
        KeyError
            A name that is a field of neither record.
        """
        values = []
        for name in names:
            if name in _LOOP_FIELDS:
                values.append(float(getattr(self.gains, name)))
            elif name in _AIRCRAFT_FIELDS:
                values.append(float(getattr(self.aircraft, name)))
            else:
                raise KeyError(f"{name!r} is neither a loop gain nor a field of the aircraft model")
        return values

    def scalars(self) -> tuple[float, ...]:
        """Every scalar, the loop gains then the aircraft model in field order (the engine map left out)."""
        loop = [float(getattr(self.gains, f.name)) for f in fields(LoopGains)]
        model = [
            float(getattr(self.aircraft, f.name)) for f in fields(AircraftModel) if f.name != "thrust_map"
        ]
        return tuple(loop + model)


_LOOP_FIELDS = frozenset(f.name for f in fields(LoopGains))
_AIRCRAFT_FIELDS = frozenset(f.name for f in fields(AircraftModel))

__all__ = ["AircraftModel", "AutopilotTuning", "LoopGains"]
