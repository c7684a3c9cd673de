"""The wind-orbit optimiser's budget of new points per SLSQP iteration.

An iteration whose line search keeps asking for new points (each a periodic solve of the cable)
is stopped at :data:`~cosim.planning.wind_orbit.optimiser.MAX_POINTS_PER_ITERATION`, and the last
iterate is returned with a message that says so: the optimised map's 45 deg / 40 m/s case spent
over 30 min in one iteration. Here the budget is cut to one point, so the first line search's
first new point stops it.
"""

from __future__ import annotations

import math

import numpy as np

from cosim.app.scenario import load_scenario
from cosim.app.wind_plan import engine_limits
from cosim.planning.paths import equilibrium_at_airspeed
from cosim.planning.wind_orbit import CircleGeometry, ground_timed_circle, optimise_wind_orbit
from cosim.planning.wind_orbit import optimiser as optimiser_module


def _short_problem():
    scenario = load_scenario("wind_compensated_orbit", ["cable.links=5"])
    calm = load_scenario("paper_circle", ["cable.links=5"]).cable_model()
    eq = equilibrium_at_airspeed(calm, 10.0, 35.0, 2500.0)
    top_p, _, _, q, v = eq.inertial_state(0.0)
    geometry = CircleGeometry(eq.towplane_radius_m, float(top_p[2]))
    start = ground_timed_circle(geometry, eq.period_s, phase_rad=math.atan2(top_p[1], top_p[0]))
    limits = engine_limits(scenario, 0.15, max_bank_rad=math.radians(43.0), max_climb_rate_m_s=4.0,
                           min_airspeed_m_s=31.0, max_lift_coefficient=1.3)  # fmt: skip
    return scenario.cable_model(), start, limits, (q, v)


def test_an_iteration_over_its_budget_of_new_points_stops_at_the_last_iterate(monkeypatch):
    model, start, limits, state = _short_problem()
    monkeypatch.setattr(optimiser_module, "MAX_POINTS_PER_ITERATION", 1)
    result = optimise_wind_orbit(model, start, limits, harmonics=1, steps_per_period=40, maxiter=5,
                                 start_state=state, fine_steps_per_period=200)  # fmt: skip
    assert not result.success
    assert "evaluated more than 1 new points" in result.message
    assert result.iterations == 0 and len(result.history) == 1  # stopped in the first iteration
    # the last iterate is the start: the returned path is the start's circle, to round-off
    t = np.linspace(start.t0_s, start.t0_s + start.period_s, 50)
    assert np.allclose(result.orbit(t)[0], start(t)[0], atol=1e-6)



def test_an_end_where_the_cable_run_is_not_finite_returns_the_least_violating_iterate(monkeypatch):
    """SLSQP's last iterate where the cable's run blows up, and no iterate within the limits: the
    least violating finite iterate (here the start, the only one) comes back, checked and said to
    be infeasible, instead of an error (the trade-off's 35 deg case in the full wind ended so).
    SLSQP is replaced by a stand-in that evaluates the start and ends far from it."""
    import scipy.optimize

    model, start, limits, state = _short_problem()
    limits = engine_limits(load_scenario("wind_compensated_orbit", ["cable.links=5"]), 0.15,
                           max_bank_rad=math.radians(20.0), max_climb_rate_m_s=4.0)  # fmt: skip
    original = optimiser_module.PeriodMap.periodic
    seen: list[np.ndarray] = []

    def blows_up_off_the_start(self, c, *args, **kwargs):
        seen.append(np.array(c))
        if not np.array_equal(c, seen[0]):
            raise FloatingPointError("not finite")
        return original(self, c, *args, **kwargs)

    def ends_far_away(fun, x0, jac, callback, constraints, **_):
        fun(x0), jac(x0), constraints[0]["fun"](x0), constraints[0]["jac"](x0)
        far = x0 + 5.0
        callback(far)
        return scipy.optimize.OptimizeResult(x=far, success=False, nit=1, message="stand-in")

    monkeypatch.setattr(optimiser_module.PeriodMap, "periodic", blows_up_off_the_start)
    monkeypatch.setattr(scipy.optimize, "minimize", ends_far_away)
    result = optimise_wind_orbit(model, start, limits, harmonics=1, steps_per_period=40, maxiter=3,
                                 start_state=state, fine_steps_per_period=200)  # fmt: skip
    assert len(seen) > 1 and math.isnan(result.history[-1]["excursion_m"])  # the end was not finite
    assert result.message == "stand-in; no iterate was within the limits: the least violating one is returned"
    assert not result.success and not result.report.feasible
    t = np.linspace(start.t0_s, start.t0_s + start.period_s, 50)
    assert np.allclose(result.orbit(t)[0], start(t)[0], atol=1e-6)
