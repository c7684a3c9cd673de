"""Shared by the light-wind flights: the shipped plain orbit flown for some revolutions."""

from __future__ import annotations

from cosim.app.run_job import choose_plan, run_scenario
from cosim.app.scenario import load_scenario


def fly_plain_orbit(timing: str, host: str, revolutions: int, overrides: tuple[str, ...] = ()):
    """The shipped plain orbit (`wind_plain_orbit`) with `timing`, flown by `host` for whole revolutions.

    `overrides` are further ``key=value`` settings of the scenario.
    """
    scenario = load_scenario("wind_plain_orbit", [f"path.timing={timing}", *overrides])
    plan = choose_plan(scenario)
    result, _ = run_scenario(scenario, host=host, plan=plan, duration_s=revolutions * plan.period_s)
    assert result.completed, result.message
    return plan, result
