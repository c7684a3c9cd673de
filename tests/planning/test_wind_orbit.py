"""The optimised wind orbit: it respects every towplane limit, it keeps the drogue more level, it flies.

* The optimiser's optimum is checked independently: the path on a fine time grid, the tow force
  from ``CableModel.simulate`` (its own driver loop) started in the optimum's periodic state, and
  every check of ``cosim.planning.limits.check_limits``. The drogue's excursion in that run is
  below the plain orbit's, and the limits the optimiser reports active are at their bounds.
* Flown closed loop in JSBSim from its periodic state, the optimised orbit's drogue excursion
  matches the prescribed-motion prediction (the issue's 15 %).

Short forms by default (two harmonics, a coarse grid, a few SLSQP iterations, a few revolutions
flown); ``COSIM_LONG=1`` runs the shipped scenario's optimisation (4 harmonics) and a longer flight.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.app.scenario import limits_from_scenario, load_scenario
from cosim.app.wind_plan import engine_limits
from cosim.planning.limits import check_limits
from cosim.planning.paths import equilibrium_at_airspeed
from cosim.planning.planner import MARGIN_SCALES
from cosim.planning.wind_orbit import CircleGeometry, ground_timed_circle, optimise_wind_orbit


@pytest.fixture(scope="module")
def optimum(long_run):
    """A short optimisation in the paper's light wind from the ground-timed plain orbit."""
    scenario = load_scenario("wind_compensated_orbit")
    calm = load_scenario("paper_circle").cable_model()
    eq = equilibrium_at_airspeed(calm, 10.0, 35.0, 2500.0)
    top_p, _, _, q, v = eq.inertial_state(0.0)
    geometry = CircleGeometry(eq.towplane_radius_m, float(top_p[2]))
    start = ground_timed_circle(geometry, eq.period_s, phase_rad=math.atan2(top_p[1], top_p[0]))
    # flying margins: in the short form 2 deg of bank, 3 m/s of airspeed, 1 m/s of climb, 0.3 of
    # C_L and 15 % of thrust at both ends of the engine's range; in the long form the shipped
    # scenario's (2 deg, 2 m/s, 0.5 m/s, 0.25, 20 %). With the short form's margins the long form's
    # flight completed or saturated for 10 s depending on which of two optima it flew, 0.11 m apart
    # in every coefficient and the same excursion to 1 mm: a knife edge, not a test. (The shipped
    # margins on the short form's two-harmonic optimum stall at 55 s)
    if long_run:
        margins = {"max_bank_rad": math.radians(43.0), "max_climb_rate_m_s": 4.5, "min_airspeed_m_s": 30.0,
                   "max_lift_coefficient": 1.35}  # fmt: skip
        limits = engine_limits(scenario, 0.2, **margins)
    else:
        margins = {"max_bank_rad": math.radians(43.0), "max_climb_rate_m_s": 4.0, "min_airspeed_m_s": 31.0,
                   "max_lift_coefficient": 1.3}  # fmt: skip
        limits = engine_limits(scenario, 0.15, **margins)
    result = optimise_wind_orbit(
        scenario.cable_model(), start, limits, harmonics=4 if long_run else 2,
        steps_per_period=160 if long_run else 80, maxiter=100 if long_run else 12, start_state=(q, v),
    )  # fmt: skip
    return scenario, result


@pytest.mark.slow
def test_optimum_respects_every_limit_on_a_fine_grid(optimum):
    scenario, result = optimum
    orbit, state = result.orbit, result.state
    model = scenario.cable_model()
    fine = 2000
    p0, v0, a0 = orbit(np.array([orbit.t0_s]))
    model.init(p0[0], v0[0], state.positions_m, state.velocities_m_s, time_s=orbit.t0_s,
               tow_acceleration=a0[0])  # fmt: skip
    hist = model.simulate(orbit, orbit.period_s, orbit.period_s / fine, stop_on_slack=False)
    assert hist.status == "ok"
    # one period without its last sample (the first again): the thrust command's derivatives wrap
    # around the period, as they do in flight, instead of being held within 0.25 s of the ends
    t = hist.time_s[:-1]
    up = hist.top_position_m[:-1] - hist.positions_m[:-1, 0]
    force = -hist.tensions_N[:-1, :1] * up / np.linalg.norm(up, axis=1)[:, None]
    p, v, a = orbit(t)
    report = check_limits(
        t, p, v, a, force, limits=result.limits, wind=model.wind, atmosphere=model.atmosphere,
        gravity=model.gravity, periodic=True,
    )  # fmt: skip
    assert set(report.checks) == set(MARGIN_SCALES)  # every limit of cosim.planning.limits is checked
    assert report.feasible, report.text()
    assert np.min(hist.tensions_N) > 0.0
    # the objective: the drogue bobs less than on the plain orbit (measured in this independent run)
    excursion = np.ptp(hist.drogue_m[:, 2])
    assert excursion < 0.85 * result.start_excursion_m
    assert excursion == pytest.approx(result.excursion_m, rel=0.01)
    # the active limits are at their bounds (within the optimiser's safety margin and tolerance)
    assert result.active_limits
    for name in result.active_limits:
        assert report.checks[name].worst_margin / MARGIN_SCALES[name] < 0.06


@pytest.mark.slow
@pytest.mark.jsbsim
def test_flown_optimised_orbit_matches_its_prescribed_motion_prediction(optimum, long_run):
    from cosim.app.run_job import run_scenario
    from cosim.app.wind_plan import PeriodicPlan, steady_start
    from cosim.coupling.metrics import revolution_drift
    from cosim.planning.wind_orbit import evaluate_wind_orbit

    scenario, result = optimum
    settled = evaluate_wind_orbit(
        scenario.cable_model(), result.orbit, result.limits, start_state=result.start_state,
        initial=result.state, steps_per_period=640,
    )  # fmt: skip
    # flown from where the path is nearest a steady level turn, as `cosim run` flies it
    wind = scenario.environment.wind
    state = settled.state.advanced(scenario.cable_model(), steady_start(settled.state, wind))
    geometry = CircleGeometry(178.5, 2500.0)
    plan = PeriodicPlan(state.orbit, state, result.orbit.period_s, 1, "optimised", 35.0, geometry,
                        "test: optimised wind orbit", wind_orbit=settled)  # fmt: skip
    revolutions = 6 if long_run else 3
    flown, _ = run_scenario(scenario, plan=plan, duration_s=revolutions * result.orbit.period_s)
    assert flown.completed, flown.message
    drift = revolution_drift(flown.log, result.orbit.period_s)
    flown_excursion = drift["drogue_excursion_m"][-1]
    assert flown_excursion == pytest.approx(settled.excursion_m, rel=0.15)
    metrics = flown.metrics()
    assert metrics["max_bank_deg"] <= math.degrees(scenario.towplane.max_bank_rad)
    assert metrics["min_airspeed_m_s"] >= scenario.towplane.min_airspeed_m_s
    assert np.abs(flown.log.column("vz_m_s")).max() <= scenario.towplane.max_climb_rate_m_s


@pytest.mark.slow
def test_circle_objective_brings_the_drogue_nearer_a_horizontal_circle():
    """The other objective: the drogue's mean square distance from a free horizontal circle."""
    from cosim.planning.wind_orbit import circle_deviation

    scenario = load_scenario("wind_compensated_orbit", ["environment.wind.scale=0.5"])
    calm = load_scenario("paper_circle").cable_model()
    eq = equilibrium_at_airspeed(calm, 10.0, 35.0, 2500.0)
    top_p, _, _, q, v = eq.inertial_state(0.0)
    start = ground_timed_circle(CircleGeometry(eq.towplane_radius_m, float(top_p[2])), eq.period_s,
                                phase_rad=math.atan2(top_p[1], top_p[0]))  # fmt: skip
    limits = limits_from_scenario(scenario)
    result = optimise_wind_orbit(
        scenario.cable_model(), start, limits, objective="circle", harmonics=2, steps_per_period=80,
        maxiter=8, start_state=(q, v),
    )  # fmt: skip
    before = circle_deviation(result.start_state.drogue_m)["circle_deviation_rms_m"]
    after = circle_deviation(result.fine_drogue_m)["circle_deviation_rms_m"]
    assert after < 0.8 * before
    assert result.report.feasible, result.report.text()


@pytest.mark.slow
def test_cosim_plan_of_a_wind_orbit_writes_its_files_and_reuses_its_cache(tmp_path, monkeypatch, capsys):
    """`cosim plan` optimises (a tiny problem here), writes the plan and fills the cache; a second plan
    reads the cache (no optimiser iterations, same path)."""
    import json

    from cosim.app.cli import main

    monkeypatch.setenv("COSIM_CACHE_DIR", str(tmp_path / "cache"))
    args = ["plan", "wind_compensated_orbit", "--set", "path.harmonics=1", "--set", "path.iterations=2",
            "--set", "path.samples_per_period=40", "--json"]  # fmt: skip
    assert main([*args, "-o", str(tmp_path / "a")]) == 0
    first = json.loads(capsys.readouterr().out)
    for name in ("towplane_path.csv", "drogue_path.csv", "plan.json", "wind_orbit.png"):
        assert (tmp_path / "a" / name).exists()
    assert first["status"] in ("feasible", "infeasible")
    assert set(first["limits"]) == set(MARGIN_SCALES)
    assert first["limits_used"]["max_bank_deg"] == pytest.approx(43.0)  # the scenario's 2 deg margin
    assert len(list((tmp_path / "cache" / "wind_orbits").glob("*.json"))) == 1
    assert main([*args, "-o", str(tmp_path / "b")]) == 0
    captured = capsys.readouterr()
    second = json.loads(captured.out)
    assert "read from the cache" in captured.err
    assert second["orbit"] == first["orbit"]
    assert second["excursion_m"] == pytest.approx(first["excursion_m"], rel=1e-6)
