"""The autopilot's feed-forward: the point-mass kinematics, the coordinated attitude, the design point,
and the feed-forward against the JSBSim towplane's own trims at other flight conditions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cosim.flight.design_point import BASELINE
from cosim.flight.kinematics import coordinated_attitude, point_mass_flight
from cosim.physics import equilibrium as eq
from cosim.physics.atmosphere import GRAVITY_M_S2
from cosim.planning.limits import coordinated_flight


def test_point_mass_level_turn_without_tow_is_the_coordinated_turn():
    """tan(bank) = v^2 / (g R), lift = m g / cos(bank), no pull; a counter-clockwise turn banks negative."""
    V, R, m = 35.0, 178.25, 750.0
    bank, lift, along = point_mass_flight(-V * V / R, 0.0, 0.0, 0.0, V, 0.0, 0.0, 0.0, 0.0, m)
    expected = math.atan(V * V / (GRAVITY_M_S2 * R))
    assert bank == pytest.approx(-expected, abs=1e-12)
    assert lift == pytest.approx(m * GRAVITY_M_S2 / math.cos(expected), rel=1e-12)
    assert along == pytest.approx(0.0, abs=1e-9)


def test_point_mass_matches_the_planners_coordinated_flight():
    """The per-frame scalar form gives the planner's vectorized split (cosim.planning.limits)."""
    rng = np.random.default_rng(7)
    a, v, f = rng.normal(size=(50, 3)) * 3, rng.normal(size=(50, 3)) * 30, rng.normal(size=(50, 3)) * 200
    along, lift, bank = coordinated_flight(750.0 * (a + np.array([0.0, 0.0, GRAVITY_M_S2])) - f, v)
    for k in range(50):
        b, L, X = point_mass_flight(*a[k], *v[k], *f[k], 750.0)
        assert b == pytest.approx(bank[k], abs=1e-12)
        assert L == pytest.approx(np.linalg.norm(lift[k]), rel=1e-12)
        assert X == pytest.approx(along[k], abs=1e-9)


@pytest.mark.parametrize("bank, alpha, gamma", [(-0.6, 0.13, 0.05), (0.4, 0.05, -0.08), (-0.2, 0.18, 0.0)])
def test_coordinated_attitude_is_the_wind_axes_turned_up_by_alpha(bank, alpha, gamma):
    """Body = wind axes (heading, climb gamma, bank mu) rotated by alpha about the wind y axis (scipy)."""
    wind = Rotation.from_euler("ZYX", [0.3, gamma, bank])
    body = wind * Rotation.from_euler("Y", alpha)
    heading, pitch, roll = body.as_euler("ZYX")
    assert coordinated_attitude(bank, alpha, gamma) == pytest.approx((roll, pitch), abs=1e-12)
    if gamma == 0.0:  # level: tan(phi) = tan(mu) / cos(alpha)
        assert math.tan(roll) == pytest.approx(math.tan(bank) / math.cos(alpha), rel=1e-12)


def test_baseline_operating_point_is_the_default_scenarios_equilibrium():
    """The design point's defaults: the lumped equilibrium of the 10 m / 32 s drogue circle (the
    independent solver), tow force -tau_1 t_1 at its top; to the 4-5 digits they are written with."""
    from cosim.app.scenario import calm_cable_model, load_scenario

    s = load_scenario("paper_circle")
    sol = eq.lumped_from_drogue(calm_cable_model(s), 10.0, 2 * math.pi / 32.0, 2500.0)
    top_p, top_v, _, q, _ = sol.inertial_state(0.0)
    force = sol.top_tension_N * (q[0] - top_p) / np.linalg.norm(q[0] - top_p)
    from cosim.flight.design_point import OperatingPoint

    point = OperatingPoint.of_tow_point(top_p, top_v, force)
    assert BASELINE.radius_m == pytest.approx(point.radius_m, abs=1e-4)
    assert BASELINE.airspeed_m_s == pytest.approx(point.airspeed_m_s, abs=1e-4)
    assert BASELINE.tow_tension_N == pytest.approx(point.tow_tension_N, abs=1e-3)
    assert BASELINE.tow_depression_rad == pytest.approx(point.tow_depression_rad, abs=1e-5)
    assert BASELINE.tow_inward_rad == pytest.approx(point.tow_inward_rad, abs=1e-5)
    # and the force rebuilt from the angles is the cable's pull
    azimuth = math.atan2(top_p[1], top_p[0])
    assert np.allclose(point.tow_force(azimuth), force, atol=1e-9)


@pytest.mark.jsbsim
@pytest.mark.parametrize("airspeed, radius", [(45.0, 240.0), (30.0, 190.0)])
def test_feedforward_reproduces_the_trim_at_another_flight_condition(airspeed, radius, new_towplane):
    """Calibrated at the baseline trim, the feed-forward predicts JSBSim's own trim elsewhere.

    The towplane is re-trimmed with its hitch on another circle at another airspeed (same tow
    force); the autopilot, built at the baseline trim, is handed that steady turn as its reference.
    Its feed-forward roll, pitch and throttle must be the new trim's to 0.3 deg, 0.3 deg and 0.02
    (the point mass with the drag polar, lift slope and thrust model of the design, against the
    full aircraft).
    """
    pytest.importorskip("jsbsim")
    from cosim.flight.autopilot import Autopilot
    from cosim.flight.design_cache import design_gains

    tp = new_towplane()
    force = BASELINE.tow_force(0.0)
    tp.initialize_tow_point_orbit(BASELINE.radius_m, BASELINE.airspeed_m_s / BASELINE.radius_m,
                                  BASELINE.altitude_m, 0.0, force)  # fmt: skip
    gains = design_gains()  # the baseline design (the session's disk cache: designed once)
    ap = Autopilot(tp, gains=gains)
    rate = airspeed / radius
    trim = tp.initialize_tow_point_orbit(radius, rate, BASELINE.altitude_m, 0.0, force)
    assert trim.success
    ap.set_tow_force(force)
    hitch, v_hitch = tp.hitch_state()
    reference = (tuple(hitch), tuple(v_hitch), (-rate * v_hitch[1], rate * v_hitch[0], 0.0))
    ap.control_law(0.0, tp.guidance_inputs(), reference, (0.0, 0.0, 0.0), True, 0.0)
    assert math.degrees(ap.bank_feedforward_rad - trim.trim.bank_rad) == pytest.approx(0.0, abs=0.3)
    assert math.degrees(ap.pitch_feedforward_rad - trim.trim.pitch_rad) == pytest.approx(0.0, abs=0.3)
    assert ap.throttle_feedforward == pytest.approx(trim.trim.throttle, abs=0.02)


@pytest.mark.jsbsim
def test_thrust_lags_identified_by_a_step_predict_the_thrust_of_an_oscillating_throttle(new_towplane):
    """The engine's and propeller's lags behind the throttle (design_point.thrust_response, from a
    0.02 step) predict JSBSim's thrust under another input, a +-0.03 throttle oscillation at
    0.7 rad/s (the fastest transition's oscillations): amplitude within 10 %, phase within 10 deg
    (measured 3 % and 8 deg; the airspeed's own oscillation is not modelled here). The
    instantaneous thrust the design assumed before is 55 % too large and 56 deg early there."""
    from dataclasses import replace

    from cosim.flight.design_point import thrust_response
    from cosim.flight.frames import N_PER_LBF

    tp = new_towplane("towplane", dt_s=1.0 / 120.0)
    force = BASELINE.tow_force(0.0)
    tp.initialize_orbit(178.25, 35.0, 2500.0, 0.0, force)
    t1, t2 = thrust_response(tp)
    assert 0.1 < t1 < 0.6 and 1.2 < t2 < 2.2  # manifold and propeller speed, at 2250 rpm
    tp.initialize_orbit(178.25, 35.0, 2500.0, 0.0, force)
    trim = tp.controls
    thrust0 = tp.fdm["propulsion/engine/thrust-lbs"] * N_PER_LBF
    w, amp, dt = 0.7, 0.03, tp.dt_s
    n = int(round(4 * 2 * math.pi / w / dt))  # four periods
    time = np.arange(n) * dt
    thrust = np.empty(n)
    for k in range(n):
        tp.set_controls(replace(trim, throttle=trim.throttle + amp * math.sin(w * time[k])))
        tp.run()
        thrust[k] = tp.fdm["propulsion/engine/thrust-lbs"] * N_PER_LBF - thrust0
    # the last two periods against the first harmonic
    last = time >= time[-1] - 2 * 2 * math.pi / w
    basis = np.column_stack([np.sin(w * time[last]), np.cos(w * time[last]), np.ones(last.sum())])
    (s, c, _), *_ = np.linalg.lstsq(basis, thrust[last], rcond=None)
    flown = complex(s, c)  # thrust ~ Im(flown e^{j w t}) convention: s sin + c cos
    per_throttle = 4465.0  # the design point's thrust per unit throttle (trims, docs/autopilot.md)
    lagged = per_throttle * amp * np.exp(-1j * w * dt) / ((1 + 1j * w * t1) * (1 + 1j * w * t2))
    predicted = complex(lagged.real, lagged.imag)
    assert abs(flown) == pytest.approx(abs(predicted), rel=0.10)
    assert math.degrees(abs(np.angle(flown / predicted))) < 10.0
    assert abs(per_throttle * amp) > 1.4 * abs(flown)
    assert math.degrees(abs(np.angle(flown))) > 45.0
