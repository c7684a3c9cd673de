"""Towplane point-mass feasibility (cosim.planning.limits) against closed-form flight mechanics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.physics.atmosphere import Atmosphere, WindField, isa_density
from cosim.planning.limits import Limits, TowplaneModel, check_limits, flight_state, limit_check

G = 9.81


def circle(t, radius, speed, altitude=2500.0, direction=1.0):
    """A level circle about the z axis flown at constant speed (counter-clockwise for +1)."""
    w = direction * speed / radius
    c, s = np.cos(w * t), np.sin(w * t)
    z = np.full_like(t, altitude)
    p = np.stack([radius * c, radius * s, z], axis=1)
    v = np.stack([-radius * w * s, radius * w * c, 0 * t], axis=1)
    a = np.stack([-radius * w**2 * c, -radius * w**2 * s, 0 * t], axis=1)
    return p, v, a


def straight(t, speed, heading=0.0, gamma=0.0, altitude=2500.0):
    """A straight path at constant speed, heading from east, flight path angle gamma."""
    e = np.array([math.cos(gamma) * math.cos(heading), math.cos(gamma) * math.sin(heading), math.sin(gamma)])
    p = np.array([0.0, 0.0, altitude]) + speed * t[:, None] * e
    v = np.tile(speed * e, (t.size, 1))
    return p, v, np.zeros_like(v)


def test_coordinated_turn_bank_is_atan_v2_over_gR():
    t = np.linspace(0.0, 60.0, 601)
    for radius, speed in [(178.25, 35.0), (300.0, 45.0), (120.0, 30.0)]:
        for direction in (1.0, -1.0):
            p, v, a = circle(t, radius, speed, direction=direction)
            s = flight_state(t, p, v, a)
            expected = math.atan(speed**2 / (G * radius))
            # counter-clockwise (left turn) is a negative bank: right wing up
            np.testing.assert_allclose(s.bank_rad, -direction * expected, rtol=0, atol=1e-12)
            np.testing.assert_allclose(s.load_factor, 1.0 / math.cos(expected), rtol=1e-12)
            np.testing.assert_allclose(s.airspeed_m_s, speed, rtol=1e-12)
            np.testing.assert_allclose(s.longitudinal_acceleration_m_s2, 0.0, atol=1e-12)
            np.testing.assert_allclose(s.thrust_minus_drag_N, 0.0, atol=1e-9)


def test_paper_orbit_bank_is_35_degrees():
    # docs/architecture.md section 7: 35 m/s on R_t = 178.25 m gives a 35.0 deg bank.
    t = np.linspace(0.0, 32.0, 321)
    p, v, a = circle(t, 178.25, 35.0)
    s = flight_state(t, p, v, a)
    assert np.degrees(np.abs(s.bank_rad)) == pytest.approx(35.0, abs=0.02)


def test_straight_level_flight():
    t = np.linspace(0.0, 10.0, 11)
    craft = TowplaneModel()
    p, v, a = straight(t, 40.0, heading=0.7)
    s = flight_state(t, p, v, a, aircraft=craft)
    np.testing.assert_allclose(s.bank_rad, 0.0, atol=1e-15)
    np.testing.assert_allclose(s.load_factor, 1.0, rtol=1e-13)
    rho = float(isa_density(2500.0))
    q_s = 0.5 * rho * 40.0**2 * craft.wing_area_m2
    cl = craft.mass_kg * G / q_s
    drag = q_s * (craft.zero_lift_drag + craft.induced_drag_factor * cl**2)
    np.testing.assert_allclose(s.lift_coefficient, cl, rtol=1e-12)
    np.testing.assert_allclose(s.thrust_required_N, drag, rtol=1e-12)
    np.testing.assert_allclose(s.power_required_W, drag * 40.0, rtol=1e-12)
    np.testing.assert_allclose(s.climb_rate_m_s, 0.0, atol=1e-15)


def test_steady_climb_splits_weight_into_lift_and_thrust():
    t = np.linspace(0.0, 10.0, 11)
    gamma = math.radians(6.0)
    speed = 36.0
    craft = TowplaneModel()
    atm = Atmosphere("constant", 1.0)
    p, v, a = straight(t, speed, heading=2.0, gamma=gamma)
    s = flight_state(t, p, v, a, aircraft=craft, atmosphere=atm)
    w = craft.mass_kg * G
    np.testing.assert_allclose(s.climb_rate_m_s, speed * math.sin(gamma), rtol=1e-12)
    np.testing.assert_allclose(s.flight_path_angle_rad, gamma, rtol=1e-12)
    np.testing.assert_allclose(s.lift_N, w * math.cos(gamma), rtol=1e-12)
    np.testing.assert_allclose(s.load_factor, math.cos(gamma), rtol=1e-12)
    np.testing.assert_allclose(s.bank_rad, 0.0, atol=1e-14)
    q_s = 0.5 * 1.0 * speed**2 * craft.wing_area_m2
    drag = q_s * (craft.zero_lift_drag + craft.induced_drag_factor * (w * math.cos(gamma) / q_s) ** 2)
    np.testing.assert_allclose(s.thrust_required_N, drag + w * math.sin(gamma), rtol=1e-12)


def test_turn_in_uniform_wind_is_the_calm_turn_in_the_air_mass():
    # A circle flown in the air mass drifts with the wind over the ground: same bank and airspeed.
    t = np.linspace(0.0, 64.0, 641)
    radius, speed = 200.0, 38.0
    wind = WindField("uniform", east_m_s=6.0, north_m_s=-3.0)
    p, v, a = circle(t, radius, speed)
    drift = wind.velocity(2500.0)
    s = flight_state(t, p + t[:, None] * drift, v + drift, a, wind=wind)
    np.testing.assert_allclose(s.airspeed_m_s, speed, rtol=1e-12)
    np.testing.assert_allclose(s.bank_rad, -math.atan(speed**2 / (G * radius)), atol=1e-12)
    # the same ground track without the wind correction sees airspeed swing by twice the wind
    s_ground = flight_state(t, p, v, a, wind=wind)
    wind_speed = math.hypot(6.0, 3.0)
    assert s_ground.airspeed_m_s.max() == pytest.approx(speed + wind_speed, rel=1e-4)
    assert s_ground.airspeed_m_s.min() == pytest.approx(speed - wind_speed, rel=1e-4)


def test_tow_force_components():
    t = np.linspace(0.0, 5.0, 6)
    craft = TowplaneModel()
    w = craft.mass_kg * G
    p, v, a = straight(t, 35.0)  # flying east
    # Backward pull: thrust required grows by the pull, lift unchanged.
    calm = flight_state(t, p, v, a)
    back = flight_state(t, p, v, a, np.tile([-400.0, 0.0, 0.0], (6, 1)))
    np.testing.assert_allclose(back.thrust_required_N - calm.thrust_required_N, 400.0, rtol=1e-12)
    np.testing.assert_allclose(back.load_factor, 1.0, rtol=1e-12)
    # Downward pull: the wing carries it.
    down = flight_state(t, p, v, a, np.tile([0.0, 0.0, -300.0], (6, 1)))
    np.testing.assert_allclose(down.load_factor, (w + 300.0) / w, rtol=1e-12)
    # Pull to the left (north): the wing tilts right to hold the line, tan(phi) = F / W.
    side = flight_state(t, p, v, a, np.tile([0.0, 500.0, 0.0], (6, 1)))
    np.testing.assert_allclose(side.bank_rad, math.atan(500.0 / w), rtol=1e-12)
    np.testing.assert_allclose(side.lift_N, math.hypot(w, 500.0), rtol=1e-12)


def test_baseline_orbit_with_cable_is_feasible():
    # docs/architecture.md section 7: top tension about 233 N; take it pointing down and inwards.
    t = np.linspace(0.0, 64.0, 641)
    p, v, a = circle(t, 178.25, 35.0)
    inward = -p[:, :2] / np.linalg.norm(p[:, :2], axis=1, keepdims=True)
    direction = np.column_stack([0.1 * inward, -np.ones(t.size)])
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    report = check_limits(t, p, v, a, 233.0 * direction)
    assert report.feasible, report.text()
    assert report.violated == []
    for check in report.checks.values():
        assert check.worst_margin > 0 and not check.violations
    summary = report.to_dict()
    assert summary["feasible"] is True
    # the cable pulls down (more vertical lift) and inwards (less centripetal lift): less bank
    f_h, f_v = 233.0 * 0.1 / math.hypot(0.1, 1.0), 233.0 / math.hypot(0.1, 1.0)
    m = TowplaneModel().mass_kg
    expected = math.degrees(math.atan((m * 35.0**2 / 178.25 - f_h) / (m * G + f_v)))
    assert summary["max_bank_deg"] == pytest.approx(expected, rel=1e-9)
    assert expected < 35.0


def test_violations_report_bank_spans_at_the_right_times():
    # Level flight at constant speed with a turn rate r(t) = r0 (1 + 0.5 sin(w t)): the bank
    # tan(phi) = V r / g exceeds 45 deg where V r > g, i.e. sin(w t) > 2 (g/(V r0) - 1).
    speed, r0, om = 35.0, 0.24, 2 * math.pi / 40.0
    t = np.linspace(0.0, 40.0, 40001)
    rate = r0 * (1 + 0.5 * np.sin(om * t))
    heading = r0 * (t - 0.5 * (np.cos(om * t) - 1) / om)
    v = speed * np.column_stack([np.cos(heading), np.sin(heading), 0 * t])
    a = speed * rate[:, None] * np.column_stack([-np.sin(heading), np.cos(heading), 0 * t])
    p = np.column_stack([0 * t, 0 * t, np.full(t.size, 2500.0)])
    report = check_limits(t, p, v, a, limits=Limits(max_bank_rad=math.radians(45.0)))
    bank = report.checks["bank_deg"]
    assert not report.feasible and "bank_deg" in report.violated
    s = 2 * (G / (speed * r0) - 1)
    t_start, t_end = math.asin(s) / om, (math.pi - math.asin(s)) / om
    assert len(bank.violations) == 1
    span = bank.violations[0]
    assert span.start_s == pytest.approx(t_start, abs=2e-3)
    assert span.end_s == pytest.approx(t_end, abs=2e-3)
    assert span.worst_time_s == pytest.approx(10.0, abs=2e-3)  # sin = 1 at a quarter period
    assert span.worst_value == pytest.approx(math.degrees(math.atan(speed * 1.5 * r0 / G)), rel=1e-6)
    assert bank.worst_margin == pytest.approx(45.0 - span.worst_value, rel=1e-9)
    # the other limits hold on this path
    assert report.violated == ["bank_deg"]


def test_airspeed_and_acceleration_violations():
    # Straight level flight with V(t) = 35 + 30 sin(w t): V > 60 where sin > 5/6, V < 28 where
    # sin < -7/30; |dV/dt| = 30 w |cos(w t)| exceeds 3 m/s^2 near the zero crossings.
    om = 2 * math.pi / 20.0
    t = np.linspace(0.0, 20.0, 20001)
    speed = 35 + 30 * np.sin(om * t)
    dspeed = 30 * om * np.cos(om * t)
    zeros = np.zeros_like(t)
    v = np.column_stack([speed, zeros, zeros])
    a = np.column_stack([dspeed, zeros, zeros])
    p = np.column_stack([zeros, zeros, zeros + 2500.0])
    report = check_limits(t, p, v, a)
    fast = report.checks["airspeed_max_m_s"].violations
    assert len(fast) == 1
    assert fast[0].start_s == pytest.approx(math.asin(5 / 6) / om, abs=2e-3)
    assert fast[0].end_s == pytest.approx((math.pi - math.asin(5 / 6)) / om, abs=2e-3)
    assert fast[0].worst_value == pytest.approx(65.0, abs=1e-6)
    slow = report.checks["airspeed_min_m_s"].violations
    assert len(slow) == 1
    assert slow[0].start_s == pytest.approx((math.pi + math.asin(7 / 30)) / om, abs=2e-3)
    assert slow[0].end_s == pytest.approx((2 * math.pi - math.asin(7 / 30)) / om, abs=2e-3)
    acc = report.checks["longitudinal_acceleration_m_s2"]
    c = 3.0 / (30 * om)
    first = acc.violations[0]
    assert first.start_s == 0.0
    assert first.end_s == pytest.approx(math.acos(c) / om, abs=2e-3)
    assert "thrust_N" in report.violated  # 65 m/s at full throttle is beyond a 180 hp tug
    assert "lift_coefficient" in report.violated  # 5 m/s is far below the stall speed


def test_thrust_limit_under_a_growing_backward_pull():
    # Straight level at 35 m/s, pull F(t) = 100 t backwards: thrust required = D + F, available
    # from the engine model; the span starts where F = T_avail - D.
    craft = TowplaneModel()
    t = np.linspace(0.0, 40.0, 4001)
    p, v, a = straight(t, 35.0)
    pull = np.column_stack([-100.0 * t, 0 * t, 0 * t])
    report = check_limits(t, p, v, a, pull, aircraft=craft)
    rho = float(isa_density(2500.0))
    q_s = 0.5 * rho * 35.0**2 * craft.wing_area_m2
    drag = q_s * (craft.zero_lift_drag + craft.induced_drag_factor * (craft.mass_kg * G / q_s) ** 2)
    sigma = rho / 1.225
    available = craft.propeller_efficiency * craft.sea_level_power_W * (1.132 * sigma - 0.132) / 35.0
    spans = report.checks["thrust_N"].violations
    assert len(spans) == 1
    assert spans[0].start_s == pytest.approx((available - drag) / 100.0, abs=0.011)
    assert spans[0].end_s == 40.0


def test_limit_check_minimum_and_nan():
    t = np.arange(6.0)
    check = limit_check("x", t, np.array([5.0, 4.0, np.nan, 6.0, 1.0, 7.0]), 3.0, kind="min")
    assert [(v.start_s, v.end_s) for v in check.violations] == [(2.0, 2.0), (4.0, 4.0)]
    with pytest.raises(ValueError):
        limit_check("x", t, t, 1.0, kind="between")


def test_limits_from_scenario_uses_the_towplane_table():
    from cosim.app.scenario import limits_from_scenario, load_scenario

    scenario = load_scenario("paper_circle", ["towplane.max_bank_deg=30", "towplane.min_airspeed_m_s=31"])
    limits = limits_from_scenario(scenario)
    assert limits.max_bank_rad == pytest.approx(math.radians(30.0))
    assert limits.min_airspeed_m_s == 31.0
    assert limits.max_load_factor == 3.8
