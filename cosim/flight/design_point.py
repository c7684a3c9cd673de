"""Where the autopilot is designed: the operating point, the trimmed aircraft there, and its linear model.

:class:`OperatingPoint` is the tow point's level orbit and the cable's pull there, magnitude and
direction. :func:`linearize_design_point` trims a private towplane so that its tow hitch is on
that orbit with that pull, measures the feed-forward's aircraft model by a few more trims
(:class:`DesignPoint`) and linearizes it (:func:`cosim.flight.linearization.linearize`).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

import numpy as np
from scipy.optimize import least_squares

from cosim.flight.controls import Controls
from cosim.flight.frames import N_PER_LBF, enu_to_ned, local_to_body
from cosim.flight.kinematics import coordinated_attitude, point_mass_flight
from cosim.flight.linearization import LinearModel
from cosim.flight.towplane import Towplane


@dataclass(frozen=True)
class OperatingPoint:
    """A tow point's level, counter-clockwise orbit and the cable's pull on the towplane there.

    The defaults are the relative equilibrium of the default scenario (paper Figure 1: the 10 m
    drogue circle at 32 s under the 2250 m, 20-link baseline cable at 2500 m; the lumped
    equilibrium of :func:`cosim.physics.equilibrium.lumped_from_drogue`, checked by the tests).

    Attributes
    ----------
    radius_m, airspeed_m_s, altitude_m : float
        The tow point's orbit radius, speed (calm air: its airspeed) and altitude.
    tow_tension_N : float
        Magnitude of the tow force.
    tow_depression_rad : float
        Angle of the tow force below the horizontal.
    tow_inward_rad : float
        Angle of its horizontal part from straight aft, positive towards the orbit centre.
    """

    radius_m: float = 180.6878
    airspeed_m_s: float = 35.4780
    altitude_m: float = 2500.0
    tow_tension_N: float = 232.043
    tow_depression_rad: float = math.radians(49.532)
    tow_inward_rad: float = math.radians(46.462)

    def tow_force(self, azimuth_rad: float = 0.0, direction: int = 1) -> np.ndarray:
        """The tow force [N, ENU] at an azimuth on the orbit (`direction` +1: counter-clockwise)."""
        return design_tow_force(
            azimuth_rad, direction, self.tow_tension_N, self.tow_depression_rad, self.tow_inward_rad
        )

    @classmethod
    def of_tow_point(
        cls,
        position_m: np.ndarray,
        velocity_m_s: np.ndarray,
        force_N: np.ndarray,
        center_m: tuple[float, float] = (0.0, 0.0),
    ) -> OperatingPoint:
        """The operating point of a tow point on a circle about `center_m` with this tow force."""
        p, v, f = (np.asarray(a, dtype=float) for a in (position_m, velocity_m_s, force_N))
        outward = np.array([p[0] - center_m[0], p[1] - center_m[1], 0.0])
        radius = float(np.linalg.norm(outward))
        forward = np.array([v[0], v[1], 0.0]) / float(np.hypot(v[0], v[1]))
        tension = float(np.linalg.norm(f))
        return cls(
            radius_m=radius,
            airspeed_m_s=float(np.linalg.norm(v)),
            altitude_m=float(p[2]),
            tow_tension_N=tension,
            tow_depression_rad=math.asin(-f[2] / tension),
            tow_inward_rad=math.atan2(-float(f @ outward) / radius, -float(f @ forward)),
        )


#: The baseline operating point (the defaults of :class:`OperatingPoint`).
BASELINE = OperatingPoint()


@dataclass(frozen=True)
class DesignPoint:
    """What the design needs of the trimmed aircraft besides its linear model.

    Attributes
    ----------
    operating_point : OperatingPoint
    airspeed_m_s, alpha_rad, pitch_rad, bank_rad, heading_rad, throttle : float
        The trim (the CG's airspeed; bank negative for the counter-clockwise turn).
    cg_radius_m : float
        Radius of the CG's circle.
    mass_kg, gravity_m_s2, air_density_kg_m3 : float
    tow_force_N : tuple of float
        The tow force at the design point (azimuth 0: the hitch due east of the centre).
    hitch_offset_m : tuple of float
        Hitch minus CG at the trim (ENU).
    hitch_offset_body_m : tuple of float
        The same in body axes (x forward, y right, z down).
    thrust_per_throttle_N, thrust_per_airspeed_N_s_m, lift_slope_m2_rad, drag_area_m2,
    induced_drag_per_m2, rudder_per_side_N, aileron_per_side_N, bank_per_side_N : float
        The feed-forward's aircraft model (see :class:`cosim.flight.gains.AircraftModel`).
    thrust_time_constants_s : tuple of float
        The thrust's response to the throttle, two real lags (engine and propeller speed:
        :func:`thrust_response`).
    thrust_map : tuple of (throttle, thrust [N]) pairs
        The engine's static thrust against throttle at the design airspeed and altitude
        (steady trims, throttle increasing): far from linear, 1300 N per unit of throttle near
        0.4 and 5700 N near 0.9 at 30 m/s, the propeller on its governor above about 0.9.
    """

    operating_point: OperatingPoint
    airspeed_m_s: float
    alpha_rad: float
    pitch_rad: float
    bank_rad: float
    heading_rad: float
    throttle: float
    cg_radius_m: float
    mass_kg: float
    gravity_m_s2: float
    air_density_kg_m3: float
    tow_force_N: tuple[float, float, float]
    hitch_offset_m: tuple[float, float, float]
    hitch_offset_body_m: tuple[float, float, float]
    thrust_per_throttle_N: float
    lift_slope_m2_rad: float
    thrust_per_airspeed_N_s_m: float = 0.0
    drag_area_m2: float = 0.0
    induced_drag_per_m2: float = 0.0
    rudder_per_side_N: float = 0.0
    aileron_per_side_N: float = 0.0
    bank_per_side_N: float = 0.0
    thrust_time_constants_s: tuple[float, float] = (0.0, 0.0)
    thrust_map: tuple[tuple[float, float], ...] = ()

    def to_dict(self) -> dict:
        """JSON-ready form (the report's ``trim``)."""
        out = asdict(self)
        out["operating_point"] = asdict(self.operating_point)
        return out


@dataclass(frozen=True)
class _Steady:
    """One feed-forward trim (:func:`linearize_design_point`)."""

    lift_N: float
    alpha_rad: float
    throttle: float
    drag_N: float
    thrust_N: float
    roll_rad: float
    model_roll_rad: float
    rudder: float
    aileron: float


def design_tow_force(
    azimuth_rad: float,
    direction: int = 1,
    tension_N: float = BASELINE.tow_tension_N,
    depression_rad: float = BASELINE.tow_depression_rad,
    inward_rad: float = BASELINE.tow_inward_rad,
) -> np.ndarray:
    """The cable's pull at a point of the orbit [N, ENU].

    `tension_N` at `depression_rad` below the horizontal, its horizontal part `inward_rad` from
    straight aft towards the orbit centre.
    """
    forward = direction * np.array([-math.sin(azimuth_rad), math.cos(azimuth_rad), 0.0])
    inward = -np.array([math.cos(azimuth_rad), math.sin(azimuth_rad), 0.0])
    horizontal = -math.cos(inward_rad) * forward + math.sin(inward_rad) * inward
    return tension_N * (
        math.cos(depression_rad) * horizontal + np.array([0.0, 0.0, -math.sin(depression_rad)])
    )


#: The feed-forward trims: 5 % faster on the same circle (the lift per unit dynamic pressure
#: against the angle of attack, elevator trim included), a 10 % tighter circle at the same
#: airspeed (the induced drag: more lift at the same dynamic pressure), 150 N more aft pull
#: (thrust per unit throttle at the same lift) and 100 N more pull along the body's y axis (the
#: rudder and aileron that trim its moments, and the bank the rudder's side force then needs).
_FASTER = 0.05
_TIGHTER = 0.10
_EXTRA_PULL_N = 150.0
_EXTRA_SIDE_N = 100.0
#: The throttle step of :func:`thrust_response` and how long its thrust is recorded [s].
_THROTTLE_STEP = 0.02
_THRUST_RESPONSE_S = 6.0
#: The engine's static map (thrust against throttle at the design airspeed): trims of the CG on
#: the design circle with these extra aft pulls [N] (the cable's pull plus them spans the engine
#: from near idle to near full throttle); trims that do not converge (a throttle at its stop)
#: are left out.
_THRUST_MAP_PULLS_N = (-1000.0, -850.0, -700.0, -550.0, -400.0, -200.0, 0.0, 250.0, 500.0, 750.0,
                       1000.0, 1200.0, 1400.0, 1600.0)  # fmt: skip
#: Residual norm accepted of the feed-forward trims (the sensitivities are differences of trims
#: a few per cent apart: 1e-2 of residual acceleration moves them by well under a per cent).
_FEEDFORWARD_TRIM_TOLERANCE = 1e-2


def linearize_design_point(
    model: str = "towplane",
    point: OperatingPoint = BASELINE,
    dt_s: float = 1.0 / 120.0,
) -> tuple[LinearModel, DesignPoint]:
    """Trim a private :class:`Towplane` with its hitch on the operating point's orbit; linearize it.

    The hitch is put at azimuth 0 of the counter-clockwise orbit (due east of the centre,
    flying north) with the operating point's tow force
    (:func:`cosim.flight.trim.initialize_tow_point_orbit`). Two more trims of the CG on the same
    orbit measure the feed-forward's aircraft model: 5 % faster (lift per radian of angle of
    attack and unit dynamic pressure, with the elevator's trim lift; the thrust's change with
    airspeed at constant throttle), on a 10 % tighter circle (the drag polar
    D = q S C_D0 + k L^2 / (q S), from JSBSim's drag in the two trims), with 150 N more aft pull
    (thrust per unit throttle) and with 100 N more pull along the body's y axis (rudder and
    aileron per newton of side pull at the hitch, and the bank beyond the point mass's that the
    rudder's side force asks for). ``Towplane.linearize`` disturbs the state, so it never runs
    on the flying towplane.

    Returns
    -------
    LinearModel
    DesignPoint
    """
    tp = Towplane(model, dt_s=dt_s)
    force = point.tow_force(0.0, 1)
    turn_rate = point.airspeed_m_s / point.radius_m
    trim = tp.initialize_tow_point_orbit(point.radius_m, turn_rate, point.altitude_m, 0.0, force)
    if not trim.trim.success:
        raise RuntimeError(
            f"design trim failed: {trim.trim.message} (residual {trim.trim.residual_norm:.3g})"
        )
    base = trim.trim
    cg, _ = tp.cg_state()
    hitch, _ = tp.hitch_state()
    offset = hitch - cg
    offset_body = local_to_body(base.bank_rad, base.pitch_rad, base.heading_rad) @ enu_to_ned(offset)
    mass, gravity, rho = tp.mass_kg, tp.gravity_m_s2(), tp.air_density_kg_m3()
    V, R = trim.airspeed_m_s, trim.cg_radius_m

    def steady(radius: float, speed: float, extra: np.ndarray) -> _Steady:
        """Trim the CG on a circle with an extra pull; what the feed-forward model needs of it."""
        f = force + extra
        result = tp.initialize_orbit(
            radius, speed, trim.cg_altitude_m, trim.cg_azimuth_rad, f, initial_controls=base.controls
        )
        if result.residual_norm > _FEEDFORWARD_TRIM_TOLERANCE:
            raise RuntimeError(
                f"feed-forward trim failed: {result.message} (residual {result.residual_norm:.3g})"
            )
        a_in = speed * speed / radius
        bank, lift, _ = point_mass_flight(-a_in, 0.0, 0.0, 0.0, speed, 0.0, *f, mass, gravity)
        return _Steady(
            lift_N=lift,
            alpha_rad=result.alpha_rad,
            throttle=result.throttle,
            drag_N=tp.fdm["forces/fwx-aero-lbs"] * N_PER_LBF,  # JSBSim: positive aft along the air velocity
            thrust_N=tp.fdm["propulsion/engine/thrust-lbs"] * N_PER_LBF,
            roll_rad=result.bank_rad,
            model_roll_rad=coordinated_attitude(bank, result.alpha_rad, 0.0)[0],
            rudder=result.controls.rudder,
            aileron=result.controls.aileron,
        )

    s0 = steady(R, V, np.zeros(3))
    faster = (1.0 + _FASTER) * V
    s1 = steady(R, faster, np.zeros(3))
    s2 = steady(R / (1.0 + _TIGHTER), V, np.zeros(3))
    s3 = steady(R, V, np.array([0.0, -_EXTRA_PULL_N, 0.0]))
    # the body's y axis: a row of the local-to-body matrix, NED to ENU by the same axis swap
    body_y = enu_to_ned(local_to_body(base.bank_rad, base.pitch_rad, base.heading_rad)[1])
    s4 = steady(R, V, _EXTRA_SIDE_N * body_y)
    thrust_map = _static_thrust_map(tp, R, V, trim.cg_altitude_m, trim.cg_azimuth_rad, force, base.controls)
    # The last trims moved the aircraft: put the hitch back on the orbit before linearizing.
    trim = tp.initialize_tow_point_orbit(point.radius_m, turn_rate, point.altitude_m, 0.0, force)
    lags = thrust_response(tp)
    trim = tp.initialize_tow_point_orbit(point.radius_m, turn_rate, point.altitude_m, 0.0, force)
    lin = tp.linearize()
    q = 0.5 * rho * V * V
    lift_per_qbar = (s1.lift_N / faster**2 - s0.lift_N / V**2) / (0.5 * rho)
    induced = (s2.drag_N - s0.drag_N) * q / (s2.lift_N**2 - s0.lift_N**2)
    per_throttle = (s3.thrust_N - s0.thrust_N) / (s3.throttle - s0.throttle)
    design_point = DesignPoint(
        operating_point=point,
        airspeed_m_s=V,
        alpha_rad=base.alpha_rad,
        pitch_rad=base.pitch_rad,
        bank_rad=base.bank_rad,
        heading_rad=base.heading_rad,
        throttle=base.throttle,
        cg_radius_m=R,
        mass_kg=mass,
        gravity_m_s2=gravity,
        air_density_kg_m3=rho,
        tow_force_N=tuple(float(f) for f in force),
        hitch_offset_m=tuple(float(d) for d in offset),
        hitch_offset_body_m=tuple(float(d) for d in offset_body),
        thrust_per_throttle_N=per_throttle,
        thrust_per_airspeed_N_s_m=(s1.thrust_N - s0.thrust_N - per_throttle * (s1.throttle - s0.throttle))
        / (faster - V),
        lift_slope_m2_rad=lift_per_qbar / (s1.alpha_rad - s0.alpha_rad),
        drag_area_m2=(s0.drag_N - induced * s0.lift_N**2 / q) / q,
        induced_drag_per_m2=induced,
        rudder_per_side_N=(s4.rudder - s0.rudder) / _EXTRA_SIDE_N,
        aileron_per_side_N=(s4.aileron - s0.aileron) / _EXTRA_SIDE_N,
        bank_per_side_N=((s4.roll_rad - s4.model_roll_rad) - (s0.roll_rad - s0.model_roll_rad))
        / _EXTRA_SIDE_N,
        thrust_time_constants_s=lags,
        thrust_map=thrust_map,
    )
    return lin, design_point


def _static_thrust_map(
    tp: Towplane, radius_m: float, airspeed_m_s: float, altitude_m: float, azimuth_rad: float,
    force: np.ndarray, controls: Controls,
) -> tuple[tuple[float, float], ...]:  # fmt: skip
    """(throttle, thrust) of steady trims on the design circle with the extra aft pulls of the map.

    The hitch flies north at azimuth 0, so an aft pull is along -north. The trims go outward
    from the pull nearest the cable's own, each started from its neighbour's controls; in each
    direction the scan ends at the first trim that does not converge or ends with the throttle
    at a stop (the engine cannot give a larger pull, or a smaller one, there). Sorted by
    throttle, strictly increasing in both.
    """

    def trim_at(pull: float, guess: Controls) -> tuple[Controls, tuple[float, float] | None]:
        result = tp.initialize_orbit(
            radius_m, airspeed_m_s, altitude_m, azimuth_rad, force + np.array([0.0, -pull, 0.0]),
            initial_controls=guess, fallback_guesses=False,
        )  # fmt: skip
        if result.residual_norm <= _FEEDFORWARD_TRIM_TOLERANCE and 0.0 < result.throttle < 1.0:
            thrust = float(tp.fdm["propulsion/engine/thrust-lbs"] * N_PER_LBF)
            return result.controls, (float(result.throttle), thrust)
        return guess, None

    pulls = sorted(_THRUST_MAP_PULLS_N)
    centre = min(range(len(pulls)), key=lambda k: abs(pulls[k]))
    centre_controls, centre_pair = trim_at(pulls[centre], controls)
    pairs = [centre_pair] if centre_pair else []
    for branch in (pulls[centre + 1 :], pulls[:centre][::-1]):
        guess = centre_controls
        for pull in branch:
            guess, pair = trim_at(pull, guess)
            if pair is None:
                break
            pairs.append(pair)
    pairs.sort()
    increasing = [pairs[0]] if pairs else []
    for throttle, thrust in pairs[1:]:
        if throttle > increasing[-1][0] + 1e-6 and thrust > increasing[-1][1]:
            increasing.append((throttle, thrust))
    return tuple(increasing)


def thrust_response(tp: Towplane) -> tuple[float, float]:
    """The two time constants [s] of the thrust's response to a throttle step, from the trimmed state.

    JSBSim's piston engine and propeller make the thrust follow the throttle with a lag (the
    intake manifold and the propeller's speed: about 0.3 s and 1.7 s at the baseline, where the
    propeller runs below its governor's 2700 rpm; on the governor, at 50 m/s, about 0.8 s), which
    its linearization does not show (the engine-speed state feeds no other state). The trimmed
    aircraft is flown for ``_THRUST_RESPONSE_S`` with its throttle stepped by ``_THROTTLE_STEP``
    and the thrust's change is fitted by K (1 - (t1 exp(-t/t1) - t2 exp(-t/t2)) / (t1 - t2)), one
    frame of delay included. The towplane is left off its trim.
    """
    controls = tp.controls
    stepped = replace(controls, throttle=min(1.0, controls.throttle + _THROTTLE_STEP))
    thrust0 = tp.fdm["propulsion/engine/thrust-lbs"] * N_PER_LBF
    frames = int(round(_THRUST_RESPONSE_S / tp.dt_s))
    rise = np.empty(frames)
    for k in range(frames):
        tp.set_controls(stepped)
        tp.run()
        rise[k] = tp.fdm["propulsion/engine/thrust-lbs"] * N_PER_LBF - thrust0
    time = (np.arange(frames) + 1) * tp.dt_s - tp.dt_s  # acting from the next frame

    def step(x: np.ndarray) -> np.ndarray:
        gain, t1, t2 = x
        if abs(t1 - t2) < 1e-6:
            t2 = t1 + 1e-6
        return gain * (1.0 - (t1 * np.exp(-time / t1) - t2 * np.exp(-time / t2)) / (t1 - t2))

    fit = least_squares(
        lambda x: step(x) - rise, [rise[-1], 0.3, 1.5], bounds=([-np.inf, 1e-3, 1e-3], [np.inf, 10.0, 10.0])
    )
    t1, t2 = sorted(float(v) for v in fit.x[1:])
    return (t1, t2)
