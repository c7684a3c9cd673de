"""Towplane feasibility along a planned path, from a point-mass model in coordinated flight.

The planner (and ``cosim plan``) gives the towplane's inertial path p(t), v(t), a(t) in ENU and
the force F_tow(t) that the cable puts on the towplane. This module answers: can the towplane fly
it? It never runs JSBSim; it uses the aircraft's mass, wing and drag polar and its engine power.

Model
-----
Symbols: m the towplane mass, g the gravity (the ``gravity`` argument, by default the model's
:data:`cosim.physics.atmosphere.GRAVITY_M_S2`), z-hat the unit vector up, w(z) the steady
horizontal wind at the towplane's altitude, rho(z) the air density.

1. **Air-relative velocity.** v_a = v - w(z), airspeed V = |v_a|, unit vector e_v = v_a / V.
2. **Required force.** Newton's law for the point mass, m a = m g_vec + F_tow + R, gives the
   force the aircraft itself must make (aerodynamic plus thrust)::

       R = m a + m g z-hat - F_tow

3. **Split along the air path.** The thrust is taken along v_a (small angle of attack and
   thrust-line angle). In coordinated flight there is no side force, so every part of R normal
   to v_a is lift::

       X = R . e_v            (thrust minus drag, T - D)
       L = R - X e_v          (lift vector, normal to v_a)

4. **Bank angle.** Let e_up be z-hat made normal to e_v (the "wings-level lift direction" in the
   vertical plane containing v_a) and e_right = e_v x e_up (the right wing). The bank angle is
   the angle of the lift vector from that vertical plane, about e_v::

       phi = atan2(L . e_right, L . e_up)

   positive right wing down (a turn to the right); a counter-clockwise orbit seen from above
   therefore has a negative bank. The limit applies to |phi|. On a level circle of radius R_c
   at speed V, with no tow force and no wind, this gives exactly tan|phi| = V^2 / (g R_c).
5. **Load factor** n = |L| / (m g) (1 in straight level flight); **lift coefficient**
   C_L = |L| / (q S) with q = rho V^2 / 2 and wing area S, against C_L,max (stall).
6. **Thrust and power.** Drag from the parabolic polar D = q S (C_D0 + k C_L^2); thrust required
   T = X + D; power required P = T V. The available power is the engine's sea-level power times
   the Gagg-Ferrar altitude lapse (1.132 sigma - 0.132, sigma = rho/rho_0) times a constant
   propeller efficiency; the available thrust is that power over V (taken at no less than
   `TowplaneModel.min_thrust_speed_m_s`, so that it stays finite). The margin is T_avail - T.
   The engine cannot push backwards either: at idle the towplane's propeller makes about 0 N
   (JSBSim: -8 N at 28-45 m/s and 2500 m for every throttle below 0.18), so a path whose
   thrust required is negative (a descent or a deceleration steeper than drag alone gives) is
   not flyable; :attr:`Limits.min_thrust` checks T >= T_min.
6a. **Thrust command.** The engine's thrust follows the throttle with two lags t1, t2 (the
   manifold and the propeller's speed); to make the thrust T(t) the throttle must ask for
   T_c = T + (t1 + t2) dT/dt + t1 t2 d2T/dt2 (what the autopilot's feed-forward commands).
   With :attr:`Limits.thrust_lags_s` set, both thrust checks apply to T_c instead of T, so that
   the throttle stays inside its range while it leads the lags (derivatives by central
   differences over the autopilot's 0.25 s lead step, wrapped around for a periodic path).
7. **Climb rate** is dz/dt = v_z (inertial; the wind is horizontal). The limit is on |v_z|
   (climb and descent).
8. **Longitudinal acceleration** is dV/dt = e_v . (a - (dw/dz) v_z), the rate of change of the
   airspeed; the limit is on |dV/dt|.

Limits
------
:class:`Limits` holds one bound per quantity; its defaults come from the towplane model
(:class:`TowplaneModel`, the project's ``aircraft/towplane`` tug) and the scenario's
``[towplane]`` table (:func:`cosim.app.scenario.limits_from_scenario`). :func:`check_limits` returns a
:class:`LimitsReport`: for each limit the margin over time (positive = inside the limit), the
worst value and when it occurs, and the violations as time spans.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from cosim.physics.atmosphere import GRAVITY_M_S2, Atmosphere, WindField

#: ISA sea-level density [kg/m^3], the reference of the engine's altitude lapse.
SEA_LEVEL_DENSITY_KG_M3 = 1.225


@dataclass(frozen=True)
class TowplaneModel:
    """Point-mass description of the towplane (defaults: the project's ``aircraft/towplane`` tug).

    Parameters
    ----------
    mass_kg : float
        Flying mass: 700 kg empty (with pilot) plus 50 kg of fuel.
    wing_area_m2 : float
        Reference wing area S.
    zero_lift_drag : float
        C_D0 of the parabolic polar.
    induced_drag_factor : float
        k in C_D = C_D0 + k C_L^2 (1 / (pi e A) with e = 0.78, A = 7.56), as in
        ``aircraft/towplane/towplane.xml`` (docs/towplane.md).
    max_lift_coefficient : float
        C_L,max (stall).
    sea_level_power_W : float
        Engine shaft power at sea level (180 hp).
    propeller_efficiency : float
        Constant propeller efficiency (thrust power / shaft power). 0.65 is what the JSBSim
        model delivers at 35 m/s and 2500 m (1960 N from about 105 kW, docs/towplane.md); it
        rises to about 0.8 at 60 m/s, so the constant is conservative at the higher speeds.
    min_thrust_speed_m_s : float
        The available thrust P/V is evaluated at no less than this airspeed.
    idle_thrust_N : float
        Thrust at idle (the least the engine makes): JSBSim's towplane makes -8 N at 28-45 m/s
        and 2500 m for any throttle below 0.18; 0 N here.
    thrust_time_constants_s : tuple of float
        The thrust's two lags behind the throttle (t1, t2) [s]: JSBSim's towplane at 30 m/s and
        2500 m with the cable's pull (``cosim.flight.design_point.thrust_response``: 0.29 and
        2.19 s), where they are slowest in the band the wind orbits fly (0.35 / 1.68 s at 35 m/s,
        0.41 / 1.35 s at 40 m/s); checked in ``tests/planning/test_engine_range.py``.
    """

    mass_kg: float = 750.0
    wing_area_m2: float = 16.0
    zero_lift_drag: float = 0.030
    induced_drag_factor: float = 0.054
    max_lift_coefficient: float = 1.6
    sea_level_power_W: float = 134_000.0
    propeller_efficiency: float = 0.65
    min_thrust_speed_m_s: float = 15.0
    idle_thrust_N: float = 0.0
    thrust_time_constants_s: tuple[float, float] = (0.29, 2.19)

    def __post_init__(self) -> None:
        for name in ("mass_kg", "wing_area_m2", "sea_level_power_W", "propeller_efficiency"):
            if not getattr(self, name) > 0:
                raise ValueError(f"TowplaneModel.{name} must be positive")

    def available_power_W(self, altitude_m: np.ndarray, density_kg_m3: np.ndarray) -> np.ndarray:
        """Thrust power available [W] at full throttle (Gagg-Ferrar lapse, constant efficiency)."""
        sigma = np.asarray(density_kg_m3, float) / SEA_LEVEL_DENSITY_KG_M3
        lapse = np.clip(1.132 * sigma - 0.132, 0.0, None)
        return self.propeller_efficiency * self.sea_level_power_W * lapse

    def available_thrust_N(
        self, airspeed_m_s: np.ndarray, altitude_m: np.ndarray, density_kg_m3: np.ndarray
    ) -> np.ndarray:
        """Thrust available [N] at full throttle: available power over airspeed."""
        speed = np.maximum(np.asarray(airspeed_m_s, float), self.min_thrust_speed_m_s)
        return self.available_power_W(altitude_m, density_kg_m3) / speed

    def drag_N(self, airspeed_m_s: np.ndarray, lift_N: np.ndarray, density_kg_m3: np.ndarray) -> np.ndarray:
        """Parabolic-polar drag [N] at the given airspeed and lift."""
        qs = 0.5 * np.asarray(density_kg_m3) * np.asarray(airspeed_m_s) ** 2 * self.wing_area_m2
        cl = np.divide(lift_N, qs, out=np.full_like(qs, np.inf), where=qs > 0)
        return qs * (self.zero_lift_drag + self.induced_drag_factor * cl**2)


#: Thrust available as a function of (airspeed [m/s], altitude [m], density [kg/m^3]) -> [N].
ThrustFunction = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Limits:
    """The towplane's operating limits (SI, radians). ``None`` switches a limit off.

    Parameters
    ----------
    max_bank_rad : float
        Largest |bank angle|.
    min_airspeed_m_s, max_airspeed_m_s : float
        Airspeed band (against the wind).
    max_load_factor : float
        Largest n = L / (m g); 3.8 is the CS-23 normal-category limit load.
    max_longitudinal_acceleration_m_s2 : float
        Largest |dV/dt|.
    max_climb_rate_m_s : float
        Largest |dz/dt| (climb or descent).
    max_lift_coefficient : float, optional
        Stall limit on C_L; the towplane model's C_L,max by default.
    available_thrust : callable, optional
        ``f(airspeed_m_s, altitude_m, density_kg_m3) -> thrust_N``; the towplane model's full
        throttle thrust by default. Checked as thrust required <= available.
    min_thrust : callable, optional
        ``f(airspeed_m_s, altitude_m, density_kg_m3) -> thrust_N``, the least thrust the path may
        ask for (idle plus any margin); checked as thrust required >= it. None: not checked.
    thrust_lags_s : tuple of float, optional
        (t1, t2) [s]: when given, the thrust checks apply to the thrust command that leads the
        engine's two lags (module docstring, step 6a) instead of the thrust required.
    """

    max_bank_rad: float | None = math.radians(45.0)
    min_airspeed_m_s: float | None = 28.0
    max_airspeed_m_s: float | None = 60.0
    max_load_factor: float | None = 3.8
    max_longitudinal_acceleration_m_s2: float | None = 3.0
    max_climb_rate_m_s: float | None = 5.0
    max_lift_coefficient: float | None = TowplaneModel.max_lift_coefficient
    available_thrust: ThrustFunction | None = None
    min_thrust: ThrustFunction | None = None
    thrust_lags_s: tuple[float, float] | None = None

    def with_bank_deg(self, bank_deg: float) -> Limits:
        """A copy with another bank limit given in degrees."""
        return replace(self, max_bank_rad=math.radians(bank_deg))


# --------------------------------------------------------------------------- flight state
@dataclass
class FlightState:
    """The point-mass flight state along a path (all arrays of shape (k,), SI).

    Attributes
    ----------
    time_s, airspeed_m_s, bank_rad (signed, + right wing down), load_factor, lift_N,
    lift_coefficient, thrust_minus_drag_N, drag_N, thrust_required_N, power_required_W,
    thrust_available_N, climb_rate_m_s, longitudinal_acceleration_m_s2, flight_path_angle_rad,
    altitude_m, density_kg_m3.
    """

    time_s: np.ndarray
    altitude_m: np.ndarray
    airspeed_m_s: np.ndarray
    bank_rad: np.ndarray
    load_factor: np.ndarray
    lift_N: np.ndarray
    lift_coefficient: np.ndarray
    thrust_minus_drag_N: np.ndarray
    drag_N: np.ndarray
    thrust_required_N: np.ndarray
    power_required_W: np.ndarray
    thrust_available_N: np.ndarray
    climb_rate_m_s: np.ndarray
    longitudinal_acceleration_m_s2: np.ndarray
    flight_path_angle_rad: np.ndarray
    density_kg_m3: np.ndarray


def flight_state(
    time_s: np.ndarray,
    position_m: np.ndarray,
    velocity_m_s: np.ndarray,
    acceleration_m_s2: np.ndarray,
    tow_force_N: np.ndarray | None = None,
    *,
    wind: WindField | None = None,
    atmosphere: Atmosphere | None = None,
    aircraft: TowplaneModel | None = None,
    available_thrust: ThrustFunction | None = None,
    gravity: float = GRAVITY_M_S2,
) -> FlightState:
    """Evaluate the coordinated-flight point-mass model (see the module docstring) along a path.

    Parameters
    ----------
    time_s : array (k,)
    position_m, velocity_m_s, acceleration_m_s2 : arrays (k, 3)
        The towplane's inertial path in ENU.
    tow_force_N : array (k, 3), optional
        The force the cable puts on the towplane (zero when omitted).
    wind : WindField, optional
        Steady wind (calm when omitted).
    atmosphere : Atmosphere, optional
        Density model (ISA when omitted).
    aircraft : TowplaneModel, optional
        Mass, polar and engine (the project's towplane when omitted).
    available_thrust : callable, optional
        Overrides the aircraft's full-throttle thrust, ``f(V, z, rho) -> N``.
    gravity : float
        [m/s^2].

    Returns
    -------
    FlightState
    """
    aircraft = aircraft or TowplaneModel()
    atmosphere = atmosphere or Atmosphere()
    wind = wind or WindField()
    t = np.asarray(time_s, float).reshape(-1)
    p = _as_path(position_m, t.size, "position_m")
    v = _as_path(velocity_m_s, t.size, "velocity_m_s")
    a = _as_path(acceleration_m_s2, t.size, "acceleration_m_s2")
    f_tow = np.zeros_like(p) if tow_force_N is None else _as_path(tow_force_N, t.size, "tow_force_N")
    m = aircraft.mass_kg
    z = p[:, 2]

    v_air = v - wind.velocity(z)
    speed = np.linalg.norm(v_air, axis=1)
    if np.any(speed <= 0):
        raise ValueError("airspeed is zero somewhere on the path: the bank angle is undefined")
    e_v = v_air / speed[:, None]
    required = m * a + m * gravity * np.array([0.0, 0.0, 1.0]) - f_tow
    along, lift_vec, bank = coordinated_flight(required, v_air)
    lift = np.linalg.norm(lift_vec, axis=1)

    rho = atmosphere.density(z)
    qs = 0.5 * rho * speed**2 * aircraft.wing_area_m2
    cl = lift / qs
    drag = aircraft.drag_N(speed, lift, rho)
    thrust = along + drag
    thrust_fn = available_thrust or aircraft.available_thrust_N
    thrust_available = np.broadcast_to(np.asarray(thrust_fn(speed, z, rho), float), t.shape).copy()

    dz = 1.0
    dw_dz = (wind.velocity(z + dz) - wind.velocity(z - dz)) / (2 * dz)
    dv_air = a - dw_dz * v[:, 2:3]
    return FlightState(
        time_s=t,
        altitude_m=z.copy(),
        airspeed_m_s=speed,
        bank_rad=bank,
        load_factor=lift / (m * gravity),
        lift_N=lift,
        lift_coefficient=cl,
        thrust_minus_drag_N=along,
        drag_N=drag,
        thrust_required_N=thrust,
        power_required_W=thrust * speed,
        thrust_available_N=thrust_available,
        climb_rate_m_s=v[:, 2].copy(),
        longitudinal_acceleration_m_s2=np.einsum("ij,ij->i", dv_air, e_v),
        flight_path_angle_rad=np.arcsin(np.clip(e_v[:, 2], -1.0, 1.0)),
        density_kg_m3=np.broadcast_to(np.asarray(rho, float), t.shape).copy(),
    )


def coordinated_flight(required_force_N: np.ndarray, air_velocity_m_s: np.ndarray):
    """Split the force an aircraft must make into thrust-minus-drag, lift and bank (steps 3-4).

    Parameters
    ----------
    required_force_N : array (k, 3)
        R = m a + m g z-hat - F_tow, ENU.
    air_velocity_m_s : array (k, 3)
        v - w, ENU (non-zero, not vertical).

    Returns
    -------
    along : array (k,)
        R . e_v, thrust minus drag [N].
    lift : array (k, 3)
        The part of R normal to the air velocity [N].
    bank_rad : array (k,)
        Angle of the lift from the vertical plane through the air velocity, about e_v,
        positive right wing down.
    """
    required = np.atleast_2d(np.asarray(required_force_N, float))
    v_air = np.atleast_2d(np.asarray(air_velocity_m_s, float))
    speed = np.linalg.norm(v_air, axis=1)
    if np.any(speed <= 0):
        raise ValueError("airspeed is zero somewhere on the path: the bank angle is undefined")
    e_v = v_air / speed[:, None]
    along = np.einsum("ij,ij->i", required, e_v)
    lift_vec = required - along[:, None] * e_v
    e_up = np.array([0.0, 0.0, 1.0]) - e_v[:, 2:3] * e_v
    norm_up = np.linalg.norm(e_up, axis=1)
    if np.any(norm_up < 1e-9):
        raise ValueError("the path is vertical somewhere: the bank angle is undefined")
    e_up /= norm_up[:, None]
    e_right = np.cross(e_v, e_up)
    bank = np.arctan2(np.einsum("ij,ij->i", lift_vec, e_right), np.einsum("ij,ij->i", lift_vec, e_up))
    return along, lift_vec, bank


def _as_path(values: np.ndarray, k: int, name: str) -> np.ndarray:
    arr = np.asarray(values, float)
    if arr.shape != (k, 3):
        raise ValueError(f"{name} must have shape ({k}, 3), not {arr.shape}")
    return arr


# --------------------------------------------------------------------------- checking
@dataclass(frozen=True)
class LimitViolation:
    """One time span in which a limit is exceeded."""

    start_s: float
    end_s: float
    worst_value: float
    worst_time_s: float

    def to_dict(self) -> dict[str, float]:
        """JSON-ready form."""
        return {
            "start_s": self.start_s,
            "end_s": self.end_s,
            "worst_value": self.worst_value,
            "worst_time_s": self.worst_time_s,
        }


@dataclass
class LimitCheck:
    """One limit checked along the path.

    Attributes
    ----------
    name : str
        e.g. ``"bank_deg"`` (the unit is in the name; angles are reported in degrees).
    kind : {"max", "min"}
        An upper bound (value <= limit) or a lower bound (value >= limit).
    limit : float or ndarray
        The bound (an array when it varies along the path, as the available thrust does).
    values : ndarray (k,)
        The checked quantity (already made absolute where the limit is on a magnitude).
    margin : ndarray (k,)
        Distance inside the limit, in the quantity's unit; negative where violated.
    worst_value, worst_time_s, worst_margin : float
        At the smallest margin.
    violations : list of LimitViolation
    """

    name: str
    kind: str
    limit: float | np.ndarray
    values: np.ndarray
    margin: np.ndarray
    worst_value: float
    worst_time_s: float
    worst_margin: float
    violations: list[LimitViolation] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """True when the limit holds everywhere."""
        return not self.violations

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (no time series)."""
        limit = self.limit
        return {
            "kind": self.kind,
            "limit": float(limit) if np.ndim(limit) == 0 else None,
            "worst_value": self.worst_value,
            "worst_time_s": self.worst_time_s,
            "worst_margin": self.worst_margin,
            "ok": self.ok,
            "violations": [v.to_dict() for v in self.violations],
        }


@dataclass
class LimitsReport:
    """Result of :func:`check_limits`: the flight state and one :class:`LimitCheck` per limit."""

    state: FlightState
    checks: dict[str, LimitCheck]

    @property
    def feasible(self) -> bool:
        """True when no limit is violated anywhere."""
        return all(c.ok for c in self.checks.values())

    @property
    def violated(self) -> list[str]:
        """Names of the violated limits."""
        return [name for name, c in self.checks.items() if not c.ok]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary: feasibility, extremes of the flight state and every check."""
        s = self.state
        return {
            "feasible": self.feasible,
            "violated": self.violated,
            "max_bank_deg": float(np.degrees(np.max(np.abs(s.bank_rad)))),
            "min_airspeed_m_s": float(np.min(s.airspeed_m_s)),
            "max_airspeed_m_s": float(np.max(s.airspeed_m_s)),
            "max_load_factor": float(np.max(s.load_factor)),
            "max_power_required_W": float(np.max(s.power_required_W)),
            "checks": {name: c.to_dict() for name, c in self.checks.items()},
        }

    def text(self) -> str:
        """A human-readable table of the checks."""
        lines = [f"{'limit':<28} {'bound':>9} {'worst':>10} {'at [s]':>8} {'margin':>10}  status"]
        for name, c in self.checks.items():
            bound = f"{float(c.limit):9.3g}" if np.ndim(c.limit) == 0 else f"{'varies':>9}"
            status = "ok" if c.ok else f"VIOLATED in {len(c.violations)} span(s)"
            worst = f"{c.worst_value:10.4g} {c.worst_time_s:8.2f} {c.worst_margin:10.4g}"
            lines.append(f"{name:<28} {bound} {worst}  {status}")
        return "\n".join(lines)


def limit_check(
    name: str, time_s: np.ndarray, values: np.ndarray, limit: float | np.ndarray, kind: str = "max"
) -> LimitCheck:
    """Check one quantity against a bound and find the violated time spans.

    A span runs from the first to the last sample with a negative margin; samples are not
    interpolated, so span ends are accurate to the sample spacing.
    """
    if kind not in ("max", "min"):
        raise ValueError(f"kind must be 'max' or 'min', not {kind!r}")
    t = np.asarray(time_s, float)
    values = np.asarray(values, float)
    margin = (limit - values) if kind == "max" else (values - limit)
    margin = np.where(np.isnan(margin), -np.inf, margin)
    i = int(np.argmin(margin))
    bad = margin < 0
    violations = []
    if np.any(bad):
        edges = np.diff(np.concatenate([[0], bad.astype(np.int8), [0]]))
        starts = np.flatnonzero(edges == 1)
        ends = np.flatnonzero(edges == -1) - 1
        for s, e in zip(starts, ends, strict=True):
            j = s + int(np.argmin(margin[s : e + 1]))
            violations.append(LimitViolation(float(t[s]), float(t[e]), float(values[j]), float(t[j])))
    return LimitCheck(
        name=name,
        kind=kind,
        limit=limit,
        values=values,
        margin=margin,
        worst_value=float(values[i]),
        worst_time_s=float(t[i]),
        worst_margin=float(margin[i]),
        violations=violations,
    )


def check_limits(
    time_s: np.ndarray,
    position_m: np.ndarray,
    velocity_m_s: np.ndarray,
    acceleration_m_s2: np.ndarray,
    tow_force_N: np.ndarray | None = None,
    *,
    limits: Limits | None = None,
    wind: WindField | None = None,
    atmosphere: Atmosphere | None = None,
    aircraft: TowplaneModel | None = None,
    gravity: float = GRAVITY_M_S2,
    periodic: bool = False,
) -> LimitsReport:
    """Check a towplane path against the towplane's limits.

    Parameters are those of :func:`flight_state`, plus `limits` (:class:`Limits` defaults when
    omitted) and `periodic` (the samples are one period of a periodic path, evenly spaced: the
    thrust command's derivatives wrap around). Limits set to ``None`` are not checked.

    Returns
    -------
    LimitsReport
        Checks named ``bank_deg``, ``airspeed_min_m_s``, ``airspeed_max_m_s``, ``load_factor``,
        ``lift_coefficient``, ``longitudinal_acceleration_m_s2``, ``climb_rate_m_s`` and
        ``thrust_N`` (required, or commanded when ``limits.thrust_lags_s`` is set, against
        available) and ``thrust_min_N`` (the same against ``limits.min_thrust``).
    """
    limits = limits or Limits()
    state = flight_state(
        time_s,
        position_m,
        velocity_m_s,
        acceleration_m_s2,
        tow_force_N,
        wind=wind,
        atmosphere=atmosphere,
        aircraft=aircraft,
        available_thrust=limits.available_thrust,
        gravity=gravity,
    )
    t = state.time_s
    checks: dict[str, LimitCheck] = {}

    def add(name: str, values: np.ndarray, limit: float | np.ndarray | None, kind: str = "max") -> None:
        if limit is not None:
            checks[name] = limit_check(name, t, values, limit, kind)

    add(
        "bank_deg",
        np.degrees(np.abs(state.bank_rad)),
        None if limits.max_bank_rad is None else math.degrees(limits.max_bank_rad),
    )
    add("airspeed_min_m_s", state.airspeed_m_s, limits.min_airspeed_m_s, "min")
    add("airspeed_max_m_s", state.airspeed_m_s, limits.max_airspeed_m_s)
    add("load_factor", state.load_factor, limits.max_load_factor)
    add("lift_coefficient", state.lift_coefficient, limits.max_lift_coefficient)
    add(
        "longitudinal_acceleration_m_s2",
        np.abs(state.longitudinal_acceleration_m_s2),
        limits.max_longitudinal_acceleration_m_s2,
    )
    add("climb_rate_m_s", np.abs(state.climb_rate_m_s), limits.max_climb_rate_m_s)
    thrust = state.thrust_required_N
    if limits.thrust_lags_s is not None:
        thrust = thrust_command(t, thrust, limits.thrust_lags_s, periodic=periodic)
    add("thrust_N", thrust, state.thrust_available_N)
    if limits.min_thrust is not None:
        floor = limits.min_thrust(state.airspeed_m_s, state.altitude_m, state.density_kg_m3)
        floor = np.asarray(floor, float)
        add("thrust_min_N", thrust, np.broadcast_to(floor, t.shape).copy(), "min")
    return LimitsReport(state, checks)


#: Half-width [s] of the central differences of the thrust command: the autopilot's own lead step
#: (``cosim.flight.autopilot_law.LEAD_STEP_S``). The engine answers over seconds; differences over
#: a finer grid would only amplify the cable's fast ripple in the tow force (a hundredth of a
#: newton over 0.02 s is 10 N of second derivative).
THRUST_COMMAND_STEP_S = 0.25


def thrust_command(
    time_s: np.ndarray,
    thrust_N: np.ndarray,
    lags_s: tuple[float, float],
    *,
    periodic: bool = False,
    step_s: float = THRUST_COMMAND_STEP_S,
) -> np.ndarray:
    """The throttle's thrust command T + (t1 + t2) dT/dt + t1 t2 d2T/dt2 that makes the thrust T(t).

    Parameters
    ----------
    time_s, thrust_N : arrays (k,)
        Sample times (increasing; evenly spaced when `periodic`) and the thrust wanted there.
    lags_s : (float, float)
        The engine's two lags behind the throttle [s].
    periodic : bool
        The samples are one period (the last sample is one step before the first again): the
        differences wrap around, over the whole number of samples nearest `step_s`. Otherwise
        the thrust is interpolated at t +- `step_s`, and within `step_s` of either end the
        derivatives are those of the point `step_s` inside.
    step_s : float
        Half-width of the central differences [s].

    Returns
    -------
    ndarray (k,)
    """
    t = np.asarray(time_s, float)
    thrust = np.asarray(thrust_N, float)
    t1, t2 = (float(x) for x in lags_s)
    if periodic:
        h = (t[-1] - t[0]) / (t.size - 1)
        k = max(1, int(round(step_s / h)))
        step = k * h
        ahead, behind = np.roll(thrust, -k), np.roll(thrust, k)
        middle = thrust
    else:
        step = min(float(step_s), 0.5 * (t[-1] - t[0]))
        if not step > 0.0:
            return thrust.copy()
        centre = np.clip(t, t[0] + step, t[-1] - step)
        ahead, behind = np.interp(centre + step, t, thrust), np.interp(centre - step, t, thrust)
        middle = np.interp(centre, t, thrust)
    first = (ahead - behind) / (2.0 * step)
    second = (ahead - 2.0 * middle + behind) / step**2
    return thrust + (t1 + t2) * first + t1 * t2 * second

