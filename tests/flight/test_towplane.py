"""JSBSim towplane wrapper: physics checks of the tow force, the trim, the hitch read-out, the atmosphere."""

from __future__ import annotations

import math

import numpy as np
import pytest
from towplane_helpers import AIRSPEED_M_S, ALTITUDE_M, RADIUS_M, baseline_tow_force, fit_circle, fly_open_loop

from cosim.flight.frames import M_PER_FT, enu_to_ned
from cosim.flight.towplane import TOW_FORCE_LAG_FRAMES, Towplane
from cosim.physics.atmosphere import WindField, isa_density

pytestmark = pytest.mark.jsbsim


def heavy_tow_force(azimuth_rad: float) -> np.ndarray:
    """1 kN pulling aft and 45 deg below the horizontal."""
    forward = np.array([-math.sin(azimuth_rad), math.cos(azimuth_rad), 0.0])
    return 1000.0 * (-forward * math.cos(math.pi / 4) + np.array([0.0, 0.0, -math.sin(math.pi / 4)]))


@pytest.fixture(scope="module")
def towplane(new_towplane) -> Towplane:
    return new_towplane()


def test_density_at_2500_m_matches_isa(towplane):
    towplane.initialize_orbit(RADIUS_M, AIRSPEED_M_S, ALTITUDE_M)
    # 0.957 kg/m^3 (docs/architecture.md section 7). JSBSim's table is in geopotential altitude and the ENU
    # height differs from the ellipsoidal height by centimetres: 0.1 % covers both.
    assert towplane.air_density_kg_m3() == pytest.approx(float(isa_density(ALTITUDE_M)), rel=1e-3)
    assert towplane.air_density_kg_m3() == pytest.approx(0.957, abs=5e-4)


def _twin_trimmed(new_towplane, azimuth: float = 0.3) -> tuple[Towplane, Towplane]:
    a, b = new_towplane(), new_towplane()
    for t in (a, b):
        trim = t.initialize_orbit(RADIUS_M, AIRSPEED_M_S, ALTITUDE_M, azimuth)
        assert trim.success
    return a, b


def _body_acc(t: Towplane) -> np.ndarray:
    f = t.fdm
    return M_PER_FT * np.array(
        [f["accelerations/udot-ft_sec2"], f["accelerations/vdot-ft_sec2"], f["accelerations/wdot-ft_sec2"]]
    )


def test_tow_force_changes_acceleration_by_F_over_m(new_towplane):
    """Two runs from the same IC, one with a tow force: the accelerations differ by F/m."""
    a, b = _twin_trimmed(new_towplane)
    force = np.array([300.0, -200.0, -400.0])  # ENU [N]
    b.set_tow_force(force)
    a.run()
    b.run()
    # The states are still identical after this frame (see the lag test), so the difference
    # of the computed body accelerations is the tow force alone, rotated into body axes.
    expected = b.local_to_body_matrix() @ enu_to_ned(force) / b.mass_kg
    np.testing.assert_allclose(_body_acc(b) - _body_acc(a), expected, rtol=1e-6, atol=1e-9)
    # The same seen in the ENU velocities a few frames later: the slope of the velocity
    # difference over frames 2..4 (after the lag and the integrator's start-up step) is F/m
    # within 10 % (aerodynamic reaction to the changed speed and attitude).
    dv = []
    for _ in range(4):
        a.run()
        b.run()
        dv.append(b.cg_state()[1] - a.cg_state()[1])
    slope = (dv[3] - dv[1]) / (2 * a.dt_s)
    np.testing.assert_allclose(slope, force / b.mass_kg, rtol=0.1, atol=0.03)


def test_tow_force_acts_one_frame_late(new_towplane):
    """A force written before run() k moves the state first in run() k + 1 (TOW_FORCE_LAG_FRAMES)."""
    a, b = _twin_trimmed(new_towplane)
    b.set_tow_force(np.array([0.0, 0.0, -1000.0]))
    frames_identical = 0
    for _ in range(3):
        a.run()
        b.run()
        pa, va = a.cg_state()
        pb, vb = b.cg_state()
        if np.array_equal(va, vb) and np.array_equal(pa, pb):
            frames_identical += 1
        else:
            break
    assert frames_identical == TOW_FORCE_LAG_FRAMES == 1
    assert np.linalg.norm(vb - va) > 1e-3


@pytest.mark.parametrize(
    ("case", "force_of_azimuth"),
    [
        ("no tow", lambda az: np.zeros(3)),
        ("baseline 233 N", baseline_tow_force),
        ("1 kN at 45 deg", heavy_tow_force),
    ],
)
def test_trimmed_turn_holds_open_loop(towplane, case, force_of_azimuth):
    azimuth = 0.7
    force0 = force_of_azimuth(azimuth)
    trim = towplane.initialize_orbit(RADIUS_M, AIRSPEED_M_S, ALTITUDE_M, azimuth, force0)
    assert trim.success, trim
    assert trim.residual_norm < 1e-3
    # Thrust and stall margins: throttle below full, angle of attack well below C_L,max (16.6 deg).
    assert trim.throttle < 0.9
    assert math.degrees(trim.alpha_rad) < 11.0
    # Counter-clockwise orbit = left turn = negative bank. tan(phi) = v^2/(g R) for a level
    # coordinated turn; JSBSim's gravity at 2500 m and 45 deg latitude. Allowance: the rudder's
    # side force (it balances the yawing moment of the tow force at the aft hitch and the
    # propeller's torque) and the earth's rotation tilt the required lift a little; 0.3 deg
    # without tow, 0.5 deg with it.
    g = towplane.gravity_m_s2()
    expected_bank = -math.atan(AIRSPEED_M_S**2 / (g * RADIUS_M))
    tol = 0.3 if case == "no tow" else 0.5
    assert math.degrees(trim.bank_rad) == pytest.approx(math.degrees(expected_bank), abs=tol)

    # Fly 25 s open loop with the trimmed controls; the tow force turns with the track.
    states = fly_open_loop(towplane, force0, 25.0)
    xy = [s.position_enu_m[:2] for s in states]
    banks = [s.roll_rad for s in states]
    speeds = [s.airspeed_m_s for s in states]
    alts = [s.altitude_m for s in states]
    centre, radius = fit_circle(np.array(xy))
    assert radius == pytest.approx(RADIUS_M, rel=0.01)
    assert np.linalg.norm(centre) < 2.0
    assert np.max(np.abs(np.degrees(np.array(banks) - trim.bank_rad))) < 1.0
    assert np.max(np.abs(np.array(speeds) - AIRSPEED_M_S)) < 0.5
    assert np.max(np.abs(np.array(alts) - ALTITUDE_M)) < 3.0
    # The turn rate equals v/R.
    assert trim.turn_rate_rad_s == pytest.approx(AIRSPEED_M_S / RADIUS_M, rel=1e-12)


def test_hitch_velocity_is_derivative_of_hitch_position(towplane):
    towplane.initialize_orbit(RADIUS_M, AIRSPEED_M_S, ALTITUDE_M, 1.0, baseline_tow_force(1.0))
    # Stir the attitude so that omega x r is large: roll and pitch inputs.
    towplane.set_controls(aileron=0.5, elevator=towplane.controls.elevator - 0.2)
    positions, velocities, cg_velocities = [], [], []
    for _ in range(240):
        towplane.run()
        p, v = towplane.hitch_state()
        positions.append(p)
        velocities.append(v)
        cg_velocities.append(towplane.cg_state()[1])
    positions = np.array(positions)
    velocities = np.array(velocities)
    fd = (positions[2:] - positions[:-2]) / (2 * towplane.dt_s)
    # Skip the first 0.5 s: JSBSim integrates the attitude with a first-order (Euler) step, so
    # the position history lags omega x r by about dt/2 * (d omega/dt) * |r| during the
    # step response (0.02 m/s at the first frame, 2e-3 m/s once it has settled).
    skip = 60
    err = np.abs(fd - velocities[1:-1])[skip:].max()
    rotation_part = np.abs(velocities - np.array(cg_velocities))[skip:].max()
    assert rotation_part > 0.5  # omega x r matters here, so the check below can fail
    assert err < 1e-2


def test_set_wind_sets_airspeed_relative_to_the_field(towplane):
    wind = WindField(model="uniform", east_m_s=5.0, north_m_s=-2.0)
    trim = towplane.initialize_orbit(RADIUS_M, AIRSPEED_M_S, ALTITUDE_M, 0.0, wind=wind)
    assert trim.success
    s = towplane.state()
    w = wind.velocity(s.altitude_m)
    assert s.airspeed_m_s == pytest.approx(AIRSPEED_M_S, abs=1e-6)
    # JSBSim applies the wind in the NED frame at the aircraft, which is turned from the ENU axes
    # by 178 m / 6371 km = 2.8e-5 rad: |w| times that is 1.5e-4 m/s.
    assert np.linalg.norm(s.velocity_enu_m_s - w) == pytest.approx(AIRSPEED_M_S, abs=1e-3)
    # The ground track follows the orbit tangent (north at azimuth 0, counter-clockwise).
    assert abs(s.velocity_enu_m_s[0]) < 1e-6 and s.velocity_enu_m_s[1] > 0
    towplane.set_wind(None)
    towplane.run()
    assert towplane.state().airspeed_m_s == pytest.approx(np.linalg.norm(s.velocity_enu_m_s), abs=0.05)


def test_trim_in_wind_is_a_steady_turn_through_the_air(new_towplane):
    """Trimmed in a crosswind and flown 2 s with the controls held, the aircraft stays in its turn.

    In a steady turn through a steady wind the air velocity v_air turns at the rate omega, so the
    ground acceleration is omega z x v_air (not omega z x v_ground: that turn needs more bank
    downwind and does not stay trimmed). Checked against the finite-difference ground acceleration
    and the constancy of airspeed, bank and angle of attack.
    """
    towplane = new_towplane()
    wind = WindField(model="uniform", east_m_s=6.0, north_m_s=-4.0)
    trim = towplane.initialize_orbit(RADIUS_M, AIRSPEED_M_S, ALTITUDE_M, 0.0, wind=wind)
    assert trim.success
    w = np.asarray(wind.velocity(ALTITUDE_M))
    first = towplane.state()
    # (the first frames carry the multistep integrators' start-up: measure from 1/6 s on)
    states = []
    for _ in range(3):
        towplane.run(20 if not states else 30)
        states.append(towplane.state())
    acceleration = (states[2].velocity_enu_m_s - states[0].velocity_enu_m_s) / (60 * towplane.dt_s)
    v_air = states[1].velocity_enu_m_s - w
    expected = trim.turn_rate_rad_s * np.array([-v_air[1], v_air[0], 0.0])
    # omega |w| = 1.4 m/s^2 of the 6.9 m/s^2 separates the two turns.
    assert np.linalg.norm(acceleration - expected) < 0.02 * np.linalg.norm(expected)
    towplane.run(160)
    last = towplane.state()
    assert last.airspeed_m_s == pytest.approx(first.airspeed_m_s, abs=0.05)
    assert math.degrees(abs(last.roll_rad - first.roll_rad)) < 0.3
    assert math.degrees(abs(last.alpha_rad - first.alpha_rad)) < 0.1


def test_primed_tow_point_trim_lands_the_hitch_in_wind(new_towplane):
    """Primed in wind, the hitch ends within a millimetre of the requested point (ground drift fed back)."""
    from cosim.flight.trim import PRIMING_FRAMES

    towplane = new_towplane()
    wind = WindField(model="uniform", east_m_s=6.0, north_m_s=-4.0)
    rate = AIRSPEED_M_S / RADIUS_M
    trim = towplane.initialize_tow_point_orbit(
        RADIUS_M, rate, ALTITUDE_M, 0.7, tow_force_enu_N=baseline_tow_force(0.7), center_enu_m=(50.0, -20.0),
        wind=wind, prime_frames=PRIMING_FRAMES,
    )  # fmt: skip
    assert trim.success, trim.hitch_error_m
    target = np.array([50.0 + RADIUS_M * math.cos(0.7), -20.0 + RADIUS_M * math.sin(0.7), ALTITUDE_M])
    assert np.linalg.norm(trim.hitch_position_enu_m - target) < 1e-3


def test_linearization_in_si(towplane):
    towplane.initialize_orbit(RADIUS_M, AIRSPEED_M_S, ALTITUDE_M, 0.0, baseline_tow_force(0.0))
    before = towplane.state()
    lin = towplane.linearize()
    after = towplane.state()
    np.testing.assert_allclose(after.position_enu_m, before.position_enu_m, atol=1e-6)
    n = len(lin.x_names)
    assert lin.A.shape == (n, n) and lin.B.shape == (n, len(lin.u_names))
    # Kinematics fix this entry independently of the aerodynamics: with beta = 0,
    # dh/dt = V (cos a sin theta - cos phi sin a cos theta), so at fixed V, alpha and bank
    # d(dh/dt)/d(theta) = V (cos a cos theta + cos phi sin a sin theta); in ft/s per rad: 3.3x larger.
    i_alt, i_theta = lin.index("altitude_m"), lin.index("pitch_rad")
    a, th, ph = before.alpha_rad, before.pitch_rad, before.roll_rad
    expected = before.airspeed_m_s * (math.cos(a) * math.cos(th) + math.cos(ph) * math.sin(a) * math.sin(th))
    assert lin.A[i_alt, i_theta] == pytest.approx(expected, rel=0.02)
    # Control signs (Controls docstring): elevator TED pitches nose down, aileron rolls right.
    i_q, i_p = lin.index("q_rad_s"), lin.index("p_rad_s")
    assert lin.B[i_q, lin.u_names.index("elevator")] < 0
    assert lin.B[i_p, lin.u_names.index("aileron")] > 0
    # Throttle accelerates.
    assert lin.B[lin.index("airspeed_m_s"), lin.u_names.index("throttle")] > 0


@pytest.mark.jsbsim
def test_guidance_inputs_are_the_state_in_the_autopilots_order(new_towplane):
    """The autopilot's cheap per-frame read gives exactly the fields of Towplane.state(), the hitch first."""
    tp = new_towplane()
    tp.initialize_orbit(RADIUS_M, AIRSPEED_M_S, ALTITUDE_M, 0.3, tow_force_enu_N=baseline_tow_force(0.3))
    tp.run(30)
    st = tp.state()
    expected = (
        *st.hitch_position_enu_m,
        *st.hitch_velocity_enu_m_s,
        *(st.hitch_position_enu_m - st.position_enu_m),
        *st.velocity_enu_m_s,
        st.roll_rad,
        st.pitch_rad,
        st.heading_rad,
        *st.body_rates_rad_s,
        st.airspeed_m_s,
        st.alpha_rad,
        st.beta_rad,
    )
    assert tp.guidance_inputs() == pytest.approx(expected, rel=0, abs=0)


def test_the_engine_settled_by_the_trim_is_steady_at_the_flight_step(towplane):
    """The trim settles the engine at a coarse step (``cosim.flight.trim._SETTLE_DT_S``, 1/30 s),
    four times faster than at the flight's 1/120 s: right only if the engine's steady state does
    not depend on the step. Run on at the flight's step with the airframe frozen, the trimmed
    engine speed must stay where the trim left it (the settling's own tolerance is 1e-4 rpm per
    0.27 s; a step-dependent steady state would move it by much more)."""
    from cosim.flight import trim as trim_module

    assert trim_module._SETTLE_DT_S > towplane.dt_s  # else this checks nothing
    trim = towplane.initialize_orbit(RADIUS_M, AIRSPEED_M_S, ALTITUDE_M, 0.7, baseline_tow_force(0.7))
    assert trim.success, trim
    fdm = towplane.fdm
    rpm_trimmed = fdm["propulsion/engine/engine-rpm"]
    saved = [fdm[name] for name in trim_module._INTEGRATORS]
    try:
        for name in trim_module._INTEGRATORS:
            fdm[name] = 0
        fdm["propulsion/fuel_freeze"] = 1
        fdm.set_dt(towplane.dt_s)
        for _ in range(int(4.0 / towplane.dt_s)):
            fdm.run()
        rpm_after = fdm["propulsion/engine/engine-rpm"]
    finally:
        fdm["propulsion/fuel_freeze"] = 0
        for name, value in zip(trim_module._INTEGRATORS, saved, strict=True):
            fdm[name] = value
    assert 1000.0 < rpm_trimmed < 2800.0
    assert abs(rpm_after - rpm_trimmed) < 2e-3, (rpm_trimmed, rpm_after)
