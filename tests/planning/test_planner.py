"""Planner (cosim.planning.planner): fastest feasible transition, constrained wind plan, Figure 7 limits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.physics.atmosphere import WindField
from cosim.physics.cable import CableModel, CableParameters, DrogueParameters
from cosim.planning.fourier_wind_plan import FourierCircle, circle_offsets, plain_orbit_deviation, wind_plan
from cosim.planning.limits import Limits, flight_state
from cosim.planning.paths import Circle
from cosim.planning.planner import evaluate_path, fastest_transition
from cosim.planning.replay import replay

# The paper's drogue circle under the baseline towplane (docs/architecture.md section 7): the 20-link
# lumped equilibrium puts a 10 m, 32 s drogue circle at about 306 m above sea level.
CIRCLE = Circle(radius_m=9.973, period_s=32.0, altitude_m=306.36)
LIMITS = Limits(max_bank_rad=math.radians(45.0), min_airspeed_m_s=28.0, max_airspeed_m_s=60.0)


def model(wind: WindField | None = None) -> CableModel:
    return CableModel(CableParameters(lumping="paper"), DrogueParameters(), wind=wind)


def test_fourier_circle_derivatives_match_finite_differences():
    rng = np.random.default_rng(1)
    path = FourierCircle(CIRCLE, rng.normal(scale=0.5, size=(4, 2, 3)))
    t = np.linspace(0.0, 40.0, 9)
    h = 1e-4
    for order in range(4):
        numeric = (path.derivative(t + h, order) - path.derivative(t - h, order)) / (2 * h)
        np.testing.assert_allclose(path.derivative(t, order + 1), numeric, rtol=1e-6, atol=1e-6)
    # periodic over the circle's period
    np.testing.assert_allclose(path.position(t + 32.0), path.position(t), atol=1e-9)
    radial, vertical = circle_offsets(CIRCLE, Circle(radius_m=12.0, altitude_m=300.0).position(t))
    np.testing.assert_allclose(radial, 12.0 - 9.973, atol=1e-12)
    np.testing.assert_allclose(vertical, 300.0 - 306.36, atol=1e-12)


def test_figure7_perfect_circle_in_light_wind_violates_bank_and_airspeed():
    # Paper Figure 7 (docs/architecture.md section 7): light wind, 1.5 m/s at the ground to 8 m/s at
    # 2500 m; a perfect drogue circle asks the towplane for airspeeds far beyond any aircraft's
    # (section 7 quotes about 10 to 280 m/s).
    wind = WindField(
        "table", table_altitude_m=(0.0, 2500.0), table_east_m_s=(1.5, 8.0), table_north_m_s=(0.0, 0.0)
    )
    t = np.arange(0.0, 32.0, 0.1)
    ev = evaluate_path(CIRCLE, model(wind), t, LIMITS)
    assert not ev.feasible
    assert {"bank_deg", "airspeed_max_m_s"} <= set(ev.violated)
    speed = ev.report.state.airspeed_m_s
    assert speed.max() > 2 * LIMITS.max_airspeed_m_s
    bank = ev.report.checks["bank_deg"]
    assert bank.violations and all(v.start_s <= v.worst_time_s <= v.end_s for v in bank.violations)
    # ... while in calm air the same circle is the paper's feasible orbit (about 34-35 deg bank)
    calm = evaluate_path(CIRCLE, model(), t, LIMITS)
    assert calm.feasible
    assert np.degrees(np.abs(calm.report.state.bank_rad)).max() == pytest.approx(34.5, abs=1.5)


def test_fastest_transition_respects_the_limits_and_a_faster_one_does_not():
    m = model()
    plan = fastest_transition(m, 35.0, 20.0, 10.0, LIMITS, blends=("erf",), rel_tol=0.02)
    ev = plan.evaluation
    assert ev.feasible and ev.violated == []
    # an independent look at the planned towplane path: bank and airspeed inside the limits
    traj = ev.trajectory
    state = flight_state(
        traj.time_s, traj.tow_position_m, traj.tow_velocity_m_s, traj.tow_acceleration_m_s2,
        traj.force_on_towplane_N,
    )  # fmt: skip
    assert np.degrees(np.abs(state.bank_rad)).max() <= 45.0
    assert 28.0 <= state.airspeed_m_s.min() and state.airspeed_m_s.max() <= 60.0
    assert np.min(traj.tensions_N) > 0
    # the same blend, slightly faster (2 % shorter): infeasible, and evaluated afresh here
    faster = plan.duration_s * (1 - 0.02)
    assert plan.faster_duration_s >= faster - 1e-9
    assert plan.faster_violated
    from cosim.planning.paths import CircleTransition

    path = CircleTransition(plan.path.start, plan.path.end, 0.0, faster, plan.path.blend)
    pad = max(60.0, 0.5 * faster)
    check = evaluate_path(path, m, np.arange(-pad, faster + pad + 0.05, 0.1), LIMITS)
    assert not check.feasible
    # the search bracketed the boundary from both sides
    assert any(f for _, _, f in plan.tried) and any(not f for _, _, f in plan.tried)
    assert 171.9 / 2 < plan.duration_s < 171.9 * 2  # README: 171.9 s with the erf blend


def test_constrained_wind_plan_beats_the_plain_orbit_under_the_bank_limit(record_property):
    wind = WindField("uniform", east_m_s=0.25)
    m = model(wind)
    limits = Limits(max_bank_rad=math.radians(37.0), min_airspeed_m_s=28.0, max_airspeed_m_s=60.0)
    t = np.arange(0.0, 32.0, 0.4)
    # the perfect circle is not flyable in this wind: the bank limit binds
    perfect = evaluate_path(CIRCLE, m, t, limits)
    assert "bank_deg" in perfect.violated
    plan = wind_plan(m, CIRCLE, limits, harmonics=2, dt_s=0.4, wind_scales=(0.5, 1.0))
    assert plan.success and plan.evaluation.feasible
    traj = plan.evaluation.trajectory
    state = flight_state(
        traj.time_s, traj.tow_position_m, traj.tow_velocity_m_s, traj.tow_acceleration_m_s2,
        traj.force_on_towplane_N, wind=wind,
    )  # fmt: skip
    assert np.degrees(np.abs(state.bank_rad)).max() <= 37.0  # everywhere on the period
    plain = plain_orbit_deviation(m, CIRCLE, settle_s=320.0)
    record_property("wind_plan_deviation_rms_m", plan.deviation_rms_m)
    record_property("plain_orbit_deviation_rms_m", plain["deviation_rms_m"])
    assert plan.deviation_rms_m < 0.1 * plain["deviation_rms_m"]
    # docs/architecture.md section 7: a uniform 0.5 m/s wind gives about 18 m of bobbing on the plain
    # orbit; at 0.25 m/s the drogue is still metres off its circle
    assert plain["deviation_rms_m"] > 2.0
    # the plan is real: the forward cable model flown along the planned towplane path keeps the
    # drogue near the planned path (replay), so its circle error stays far below the plain orbit's
    rep = replay(traj, model(wind), dt_s=0.05)
    assert rep.status == "ok" and rep.error_max_m < 0.1
    radial, vertical = circle_offsets(CIRCLE, rep.history.drogue_m)
    assert np.max(np.hypot(radial, vertical)) < 0.1 * plain["deviation_max_m"]


def test_unreachable_wind_plan_is_reported_not_passed_off():
    # Figure 7's light wind is far beyond what a two-harmonic correction can absorb in a few
    # iterations: the plan must say so (no feasible plan, wind scale reached 0).
    wind = WindField(
        "table", table_altitude_m=(0.0, 2500.0), table_east_m_s=(1.5, 8.0), table_north_m_s=(0.0, 0.0)
    )
    plan = wind_plan(
        model(wind), CIRCLE, LIMITS, harmonics=2, dt_s=0.4, wind_scales=(1.0,), max_refinements=0, maxiter=5
    )
    assert not plan.success
    assert plan.wind_scale_reached == 0.0
    assert plan.evaluation.violated
    assert "continuation stopped" in plan.message
