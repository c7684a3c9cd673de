"""Paper Figures 3-6 in the light wind: the profile, the plain orbits in prescribed motion, one flown.

(The airspeed-held plain orbit and the optimised orbit flown in JSBSim:
``tests/integration/test_flown_wind_orbits.py``.)

* The light-wind scenarios carry the paper's profile: "3.4 mph at ground, 11.2 mph at 1000 ft",
  about 8 m/s at the towplane (converted here from the paper's units, not read from the code).
* Both plain orbits start in their periodic state: the drogue's mean position drifts by less than
  a few centimetres per revolution from the first revolution in prescribed motion, and less than
  1 m per revolution flown in JSBSim (the issue's acceptance). The ground-timed circle keeps its
  angular rate (its airspeed swings by twice the wind at the towplane), the airspeed-held one
  keeps its airspeed (its period is longer than 2 pi R / V). Their drogue bobs about 230 m and
  215 m (docs/architecture.md section 7: about 231 m prescribed ground-timed, about 214 m JSBSim).
* The shipped optimised orbit (wind_compensated_orbit.toml; its optimisation takes about 1.5 min
  on a cold cache) flown in JSBSim cuts the plain orbit's excursion by at least 25 % within 45 deg
  of bank, 28-60 m/s and 5 m/s of climb, and agrees with its prescribed-motion prediction within
  15 % (the issue's acceptance).
"""

from __future__ import annotations

import math

import pytest
from light_wind import fly_plain_orbit

from cosim.app.run_job import choose_plan, run_scenario
from cosim.app.scenario import load_scenario
from cosim.coupling.status import RunStatus

MPH_M_S = 0.44704  # the international mile per hour
FOOT_M = 0.3048
LIGHT_WIND_SCENARIOS = (
    "wind_plain_orbit", "wind_compensated_orbit", "fig6_wind_switch", "fig7_wind_circle",
)  # fmt: skip


@pytest.mark.parametrize("name", LIGHT_WIND_SCENARIOS)
def test_light_wind_scenarios_use_the_papers_profile(name):
    wind = load_scenario(name).environment.wind
    assert wind.velocity(0.0)[0] == pytest.approx(3.4 * MPH_M_S, abs=0.3)
    assert wind.velocity(1000 * FOOT_M)[0] == pytest.approx(11.2 * MPH_M_S, abs=0.3)
    assert wind.velocity(2500.0)[0] == pytest.approx(8.0, abs=0.5)  # "8 m/s at the top of the cable"
    assert wind.velocity(1000.0)[1] == 0.0  # blowing along +x


@pytest.mark.slow
@pytest.mark.parametrize("timing", ["ground", "airspeed"])
def test_plain_orbits_start_settled_in_prescribed_motion(timing):
    from cosim.coupling.metrics import revolution_drift

    plan, result = fly_plain_orbit(timing, "prescribed", 4)
    drift = revolution_drift(result.log, plan.period_s)
    assert max(drift["drift_m"]) < 0.05, drift["drift_m"]
    excursion = drift["drogue_excursion_m"]
    assert max(excursion) - min(excursion) < 0.05
    assert excursion[-1] == pytest.approx(plan.state.drogue_excursion_m, rel=1e-3)
    speed = result.log.column("airspeed_m_s")
    wind_top = 8.0
    radius = plan.geometry.radius_m
    if timing == "ground":
        assert plan.period_s == pytest.approx(2 * math.pi * radius / 35.0, rel=1e-9)
        assert speed.max() - speed.min() == pytest.approx(2 * wind_top, abs=0.3)
        assert 215.0 < excursion[-1] < 250.0
    else:
        assert speed.max() - speed.min() < 0.01
        assert plan.period_s > 2 * math.pi * radius / 35.0 + 1.0
        assert 200.0 < excursion[-1] < 235.0


@pytest.mark.slow
@pytest.mark.jsbsim
def test_ground_timed_plain_orbit_cannot_be_flown_within_the_limits_as_the_readme_says():
    """The paper's prescribed kinematics cannot be flown within the towplane's limits (README).

    The ground-timed circle asks for 27 m/s of airspeed downwind (below the 28 m/s limit), a lift
    coefficient over C_L,max and more thrust than the engine gives. README reports the flown run
    (`cosim run scenarios/wind_plain_orbit.toml --set path.timing=ground`): the airspeed falls to
    27.3 m/s and the towplane stalls at t = 16.6 s (before issue 18's design change the autopilot
    saturated from t = 42.0 s instead). Asserted over three revolutions: below the airspeed limit,
    and the run does not complete (a stall or the autopilot's saturation stops it).
    """
    scenario = load_scenario("wind_plain_orbit", ["path.timing=ground"])
    plan = choose_plan(scenario)
    result, _ = run_scenario(scenario, host="jsbsim", plan=plan, duration_s=3 * plan.period_s)
    log = result.log
    assert log.column("airspeed_m_s").min() < scenario.towplane.min_airspeed_m_s
    assert result.status in (RunStatus.STALL, RunStatus.SATURATION), (result.status, result.message)
