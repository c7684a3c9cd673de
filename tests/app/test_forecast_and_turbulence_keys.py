"""[planning.wind] and [environment.turbulence] read into typed objects (issue 22 items 1 and 2)."""

from __future__ import annotations

import pytest

from cosim.app.scenario import load_scenario
from cosim.physics.turbulence import TurbulenceSpec


def test_a_forecast_inherits_the_keys_it_does_not_give() -> None:
    scenario = load_scenario("wind_plain_orbit", ["planning.wind.scale=0.77"])
    env = scenario.setup.environment
    assert env.wind.table_east_m_s == (1.52, 5.01, 8.0)  # the flight's
    assert env.forecast.table_east_m_s == pytest.approx((1.52 * 0.77, 5.01 * 0.77, 8.0 * 0.77))
    planned = scenario.setup.for_planning()
    assert planned.environment.wind == env.forecast and planned.environment.forecast is None
    assert planned.fingerprint["environment"]["wind"]["scale"] == 0.77  # the planners' caches


def test_no_forecast_and_no_turbulence_leave_the_setup_and_its_cache_key_as_before() -> None:
    scenario = load_scenario("wind_plain_orbit")
    setup = scenario.setup
    assert setup.environment.forecast is None and not setup.environment.turbulence.enabled
    assert setup.for_planning() is setup
    assert "turbulence" not in setup.fingerprint["environment"]
    assert setup.fingerprint["environment"]["wind"] == scenario.data["environment"]["wind"]


def test_turbulence_keys_and_the_planner_never_sees_them() -> None:
    scenario = load_scenario("wind_turbulent_orbit", ["environment.turbulence.length_scale_m=400"])
    env = scenario.setup.environment
    assert env.turbulence == TurbulenceSpec("von_karman", "light", None, 400.0, 1, None)
    assert not scenario.setup.for_planning().environment.turbulence.enabled
    field = env.turbulence_field()
    assert field.scales.length_vertical_m == 400.0
    assert tuple(field.convection_m_s) == (8.0, 0.0, 0.0)  # carried by the wind at 2500 m
    assert "turbulence" not in scenario.setup.fingerprint["environment"]
    off = load_scenario("wind_turbulent_orbit", ["environment.turbulence.sigma_m_s=0"])
    assert off.setup.environment.turbulence_field() is None
