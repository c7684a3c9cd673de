"""The tow force's effect on the trimmed JSBSim towplane, against a static balance of the aircraft.

The towplane is trimmed twice at the same point of the baseline orbit (35 m/s, 178.25 m, 2500 m):
without tow and with a tow force F (the baseline cable's own equilibrium pull, 233 N about 50 deg
below the horizontal, aft and inward; and 1 kN aft, 45 deg below the horizontal). Same position,
velocity and acceleration: whatever the trimmed state changes, it changes because of F, and the
earth's rotation, gravity and the turn's acceleration drop out of the differences.

Expected values come from the balance, with the aircraft's published data (docs/towplane.md,
``aircraft/towplane/towplane.xml``), not from the trim:

- **point mass**: the aerodynamic plus propulsive force must change by exactly -F;
- **thrust**: along the flight path, Delta(T cos a) = Delta D - F.v, where the drag follows the
  polar C_D = 0.030 + 0.054 c^2 and the lift coefficient c changes by Delta L / (q S), with
  Delta L = -F.l - Delta T sin a from the balance normal to the path in the plane of symmetry;
- **pitch**: the same Delta c shared between angle of attack and elevator as the pitching moment of
  F at the hitch (3.8 m aft of and 0.3 m below the CG) requires (C_L,a = 4.8, C_L,de = 0.43,
  C_m,a = -0.89, C_m,de = -1.28); level flight then gives sin(theta) = sin(a) cos(mu);
- **bank**: the rolling and yawing moments of F are taken by aileron and rudder (C_l,da = 0.178,
  C_l,dr = 0.0147, C_n,da = -0.053, C_n,dr = -0.0657, and the C_L-dependent C_l,r and C_n,p); the
  rudder's side force (C_Y,dr = 0.187) nearly cancels F's body-lateral part, since both act about
  3.8 m behind the CG; what is left of the lateral balance tilts the lift about the flight path.

The moments are taken about the CG, which the fuel lifts 3.3 cm above the aerodynamic reference
point: the changed side force and drag act on that arm too.

The propeller's moments (its torque reaction grows with the power the tow costs) are taken as
JSBSim reports them at each trim; they are the engine's, not the tow path's, and they move the
predicted bank by a few hundredths of a degree. JSBSim's forces are rotated with JSBSim's own
Tl2b matrix, and NED is turned into ENU here, so nothing in cosim.flight.frames is used to check
cosim.flight.towplane.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pytest
from towplane_helpers import AIRSPEED_M_S, ALTITUDE_M, RADIUS_M

from cosim.app.scenario import load_scenario
from cosim.flight.towplane import Towplane
from cosim.physics import equilibrium as eq

pytestmark = pytest.mark.jsbsim

N_PER_LBF = 4.4482216152605
M_PER_FT = 0.3048
KG_PER_SLUG = 14.593902937206364

# The aircraft's data (docs/towplane.md): wing-body lift slope between alpha = 0.10 and 0.20 rad,
# elevator lift, parabolic polar, pitch, roll, yaw and side-force derivatives [per rad].
CL_ALPHA, CL_ELEVATOR = 4.8, 0.43
CD_ZERO, CD_INDUCED = 0.030, 0.054
CM_ALPHA, CM_ELEVATOR = -0.89, -1.28
CY_RUDDER = 0.187
CL_AILERON, CL_RUDDER, CL_YAW_RATE_PER_CL = 0.178, 0.0147, 0.25
CN_AILERON, CN_RUDDER, CN_ROLL_RATE_PER_CL = -0.053, -0.0657, -0.075


def ned_to_enu(v: np.ndarray) -> np.ndarray:
    return np.array([v[1], v[0], -v[2]])


@dataclass(frozen=True)
class Trimmed:
    """What the tests read of a trimmed towplane (SI; body axes x forward, y right, z down)."""

    alpha: float
    pitch: float
    roll: float
    local_to_body: np.ndarray  # NED -> body
    aero_body_N: np.ndarray
    prop_body_N: np.ndarray
    drag_N: float
    side_force_N: float
    prop_moments_Nm: np.ndarray
    mass_kg: float
    gravity_m_s2: float
    qbar_S_N: float
    span_m: float
    chord_m: float
    hitch_arm_body_m: np.ndarray
    aero_arm_body_m: np.ndarray
    roll_rate: float
    yaw_rate: float
    airspeed_m_s: float

    @classmethod
    def read(cls, towplane: Towplane) -> Trimmed:
        f = towplane.fdm

        def vec(pattern: str, axes: str = "xyz") -> np.ndarray:
            return np.array([f[pattern.format(a)] for a in axes])

        with warnings.catch_warnings():  # jsbsim returns numpy.matrix
            warnings.simplefilter("ignore", PendingDeprecationWarning)
            local_to_body = np.asarray(f.get_propagate().get_Tl2b())

        # Structural frame (x aft, y right, z up, inches) to body axes (x forward, y right, z down).
        def arm(location: str) -> np.ndarray:
            d = 0.0254 * (vec(location) - vec("inertia/cg-{}-in"))
            return np.array([-d[0], d[1], -d[2]])

        return cls(
            alpha=f["aero/alpha-rad"],
            pitch=f["attitude/theta-rad"],
            roll=f["attitude/phi-rad"],
            local_to_body=local_to_body,
            aero_body_N=vec("forces/fb{}-aero-lbs") * N_PER_LBF,
            prop_body_N=vec("forces/fb{}-prop-lbs") * N_PER_LBF,
            drag_N=f["forces/fwx-aero-lbs"] * N_PER_LBF,
            side_force_N=f["forces/fwy-aero-lbs"] * N_PER_LBF,
            prop_moments_Nm=vec("moments/{}-prop-lbsft", "lmn") * N_PER_LBF * M_PER_FT,
            mass_kg=f["inertia/mass-slugs"] * KG_PER_SLUG,
            gravity_m_s2=f["accelerations/gravity-ft_sec2"] * M_PER_FT,
            qbar_S_N=f["aero/qbar-psf"] * f["metrics/Sw-sqft"] * N_PER_LBF,
            span_m=f["metrics/bw-ft"] * M_PER_FT,
            chord_m=f["metrics/cbarw-ft"] * M_PER_FT,
            hitch_arm_body_m=arm("external_reactions/tow/location-{}-in"),
            aero_arm_body_m=arm("metrics/aero-rp-{}-in"),  # the fuel lifts the CG 3.3 cm above it
            roll_rate=f["velocities/p-aero-rad_sec"],
            yaw_rate=f["velocities/r-aero-rad_sec"],
            airspeed_m_s=f["velocities/vt-fps"] * M_PER_FT,
        )

    @property
    def aircraft_force_enu_N(self) -> np.ndarray:
        """Aerodynamic plus propulsive force in ENU."""
        return ned_to_enu(self.local_to_body.T @ (self.aero_body_N + self.prop_body_N))

    @property
    def thrust_N(self) -> float:
        return float(self.prop_body_N[0])


@dataclass(frozen=True)
class Expected:
    thrust_N: float
    pitch: float
    roll: float


def _body_to_enu(trimmed: Trimmed, v_body: np.ndarray) -> np.ndarray:
    return ned_to_enu(trimmed.local_to_body.T @ v_body)


def balance(base: Trimmed, force_enu_N: np.ndarray, prop_moment_change_Nm: np.ndarray) -> Expected:
    """The trimmed thrust, pitch and roll with `force_enu_N` applied, from the no-tow trim `base`.

    Same orbit point, same velocity: the aircraft must supply P = P_0 - F, P_0 its force without
    tow. The flight path v is the same; the bank turns the lift direction l and the lateral axis y
    about it by d_mu; the angle of attack a sets the body axes in the plane (v, l). Solved by
    fixed-point iteration (it converges in a few passes: the tow changes the attitude by 1e-3 rad).
    """
    qS, a0 = base.qbar_S_N, base.alpha
    required = base.aircraft_force_enu_N - force_enu_N
    path = _body_to_enu(base, np.array([math.cos(a0), 0.0, math.sin(a0)]))  # no side-slip
    lift0 = _body_to_enu(base, np.array([math.sin(a0), 0.0, -math.cos(a0)]))
    lateral0 = _body_to_enu(base, np.array([0.0, 1.0, 0.0]))
    lift_N0 = float(base.aircraft_force_enu_N @ lift0 - base.thrust_N * math.sin(a0))
    c0 = math.sqrt((base.drag_N / qS - CD_ZERO) / CD_INDUCED)  # lift coefficient of the polar
    half_span_over_v = base.span_m / (2.0 * base.airspeed_m_s)
    d_mu, alpha, thrust, side = 0.0, a0, base.thrust_N, base.side_force_N
    for _ in range(30):
        # bank: rotate l and y about v (positive = right wing down, as JSBSim's roll)
        lift = math.cos(d_mu) * lift0 - math.sin(d_mu) * lateral0
        lateral = math.cos(d_mu) * lateral0 + math.sin(d_mu) * lift0
        x_body = math.cos(alpha) * path + math.sin(alpha) * lift
        z_body = math.sin(alpha) * path - math.cos(alpha) * lift
        F = np.array([force_enu_N @ x_body, force_enu_N @ lateral, force_enu_N @ z_body])
        # lift and drag normal to and along the path; c the lift coefficient of the polar
        lift_N = float(required @ lift) - thrust * math.sin(alpha)
        c = c0 + (lift_N - lift_N0) / qS
        drag = qS * (CD_ZERO + CD_INDUCED * c * c)
        thrust = (float(required @ path) + drag) / math.cos(alpha)
        # moments about the CG: the tow force at the hitch, the change of the aerodynamic force at
        # the aerodynamic reference point, the propeller's
        sa, ca = math.sin(alpha), math.cos(alpha)
        aero = np.array([-drag * ca + lift_N * sa, side, -drag * sa - lift_N * ca])
        moment = (
            np.cross(base.hitch_arm_body_m, F)
            + np.cross(base.aero_arm_body_m, aero - base.aero_body_N)
            + prop_moment_change_Nm
        )
        d_alpha, _ = np.linalg.solve(
            [[CL_ALPHA, CL_ELEVATOR], [CM_ALPHA, CM_ELEVATOR]], [c - c0, -moment[1] / (qS * base.chord_m)]
        )
        alpha = a0 + d_alpha
        rate_terms = (
            half_span_over_v
            * (c - c0)
            * np.array([CL_YAW_RATE_PER_CL * base.yaw_rate, CN_ROLL_RATE_PER_CL * base.roll_rate])
        )
        _, d_rudder = np.linalg.solve(
            [[CL_AILERON, CL_RUDDER], [CN_AILERON, CN_RUDDER]],
            -moment[[0, 2]] / (qS * base.span_m) - rate_terms,
        )
        # lateral balance: the side force (rudder) equals the required force along y
        side = base.side_force_N + qS * CY_RUDDER * d_rudder
        a_y, a_l = float(required @ lateral0), float(required @ lift0)
        # required . y(d_mu) = a_y cos(d_mu) + a_l sin(d_mu) = side
        radius, angle = math.hypot(a_y, a_l), math.atan2(a_l, a_y)
        d_mu = angle - math.acos(max(-1.0, min(1.0, side / radius)))
    up = np.array([0.0, 0.0, 1.0])
    pitch = math.asin(float(x_body @ up))
    return Expected(thrust_N=thrust, pitch=pitch, roll=math.asin(-float(lateral @ up) / math.cos(pitch)))


# --------------------------------------------------------------------------------------- fixtures
def cable_on_the_baseline_orbit() -> tuple[float, np.ndarray]:
    """Azimuth of the tow point and the force of the baseline cable's equilibrium on it (ENU)."""
    scenario = load_scenario("paper_circle")
    solutions = eq.solve_orbit(scenario.cable_model(), AIRSPEED_M_S, RADIUS_M, ALTITUDE_M)
    [sol] = [s for s in solutions if s.stable]
    top, _, _, q, _ = sol.inertial_state(0.0)
    up = top - q[0]
    return math.atan2(top[1], top[0]), -sol.top_tension_N * up / np.linalg.norm(up)


@pytest.fixture(scope="module")
def orbit_point():
    return cable_on_the_baseline_orbit()


def _trim(new_towplane: Callable[[], Towplane], azimuth: float, force_enu_N: np.ndarray) -> Trimmed:
    towplane = new_towplane()
    trim = towplane.initialize_orbit(RADIUS_M, AIRSPEED_M_S, ALTITUDE_M, azimuth, force_enu_N)
    assert trim.success, trim
    return Trimmed.read(towplane)


@pytest.fixture(scope="module")
def no_tow(orbit_point, new_towplane) -> Trimmed:
    return _trim(new_towplane, orbit_point[0], np.zeros(3))


def _heavy(azimuth: float) -> np.ndarray:
    forward = np.array([-math.sin(azimuth), math.cos(azimuth), 0.0])
    return 1000.0 * (-forward * math.cos(math.pi / 4) + np.array([0.0, 0.0, -math.sin(math.pi / 4)]))


@pytest.fixture(scope="module", params=["baseline cable", "1 kN at 45 deg"])
def towed(request, orbit_point, new_towplane):
    azimuth, cable_force = orbit_point
    force = cable_force if request.param == "baseline cable" else _heavy(azimuth)
    return force, _trim(new_towplane, azimuth, force)


# --------------------------------------------------------------------------------------- tests
def test_aircraft_force_changes_by_minus_the_tow_force(no_tow, towed):
    force, trimmed = towed
    change = trimmed.aircraft_force_enu_N - no_tow.aircraft_force_enu_N
    # Both trims hold the accelerations to 1e-3 m/s^2 (their success tolerance), 0.75 N on 750 kg.
    np.testing.assert_allclose(change, -force, rtol=0, atol=1.0)


def test_thrust_rises_by_the_aft_pull_and_the_induced_drag_of_the_extra_lift(no_tow, towed):
    force, trimmed = towed
    expected = balance(no_tow, force, trimmed.prop_moments_Nm - no_tow.prop_moments_Nm)
    # Tow effect +111 N (cable) and +764 N (1 kN); measured agreement 0.02 N for both.
    assert trimmed.thrust_N == pytest.approx(expected.thrust_N, abs=0.5)
    assert abs(expected.thrust_N - no_tow.thrust_N) > 100.0


def test_pitch_follows_the_longitudinal_balance(no_tow, towed):
    force, trimmed = towed
    expected = balance(no_tow, force, trimmed.prop_moments_Nm - no_tow.prop_moments_Nm)
    effect = expected.pitch - no_tow.pitch  # +0.011 deg (cable), +0.116 deg (1 kN)
    # Measured agreement: 0.4 % and 0.2 % of the effect.
    assert abs(trimmed.pitch - expected.pitch) <= 0.05 * abs(effect)


def test_bank_follows_the_lateral_balance(no_tow, towed):
    force, trimmed = towed
    expected = balance(no_tow, force, trimmed.prop_moments_Nm - no_tow.prop_moments_Nm)
    effect = expected.roll - no_tow.roll  # -0.081 deg (cable), -0.106 deg (1 kN): the rudder takes most
    # Measured agreement: 0.4 % and 2.4 % of the effect (the turn's body rates, which follow the
    # attitude, are left out of the balance).
    assert abs(trimmed.roll - expected.roll) <= 0.1 * abs(effect)


def report() -> None:
    """Print the figures the tests above assert (``python tests/flight/test_tow_force_effect.py``)."""
    azimuth, cable = cable_on_the_baseline_orbit()
    base = _trim(Towplane, azimuth, np.zeros(3))
    for name, force in (("baseline cable", cable), ("1 kN at 45 deg", _heavy(azimuth))):
        t = _trim(Towplane, azimuth, force)
        e = balance(base, force, t.prop_moments_Nm - base.prop_moments_Nm)
        residual = np.max(np.abs(t.aircraft_force_enu_N - base.aircraft_force_enu_N + force))
        pitch, roll = e.pitch - base.pitch, e.roll - base.roll
        print(
            f"{name}: force balance {residual:.2g} N; thrust {t.thrust_N:.2f} N against {e.thrust_N:.2f}"
            f" (tow effect {e.thrust_N - base.thrust_N:+.1f}); pitch effect {math.degrees(pitch):+.4f} deg,"
            f" off by {100 * abs(t.pitch - e.pitch) / abs(pitch):.2g} %; bank effect"
            f" {math.degrees(roll):+.4f} deg, off by {100 * abs(t.roll - e.roll) / abs(roll):.2g} %"
        )


if __name__ == "__main__":
    report()
