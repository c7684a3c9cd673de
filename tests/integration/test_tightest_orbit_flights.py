"""Two cases of the bank x airspeed map (scenarios/sweep_bank_airspeed_run.toml) flown in short form.

Each case flies the JSBSim towplane on the tightest plain orbit within its limits in the paper's
light wind (``[towplane] orbit = "tightest"``), for two revolutions, with 10 cable links instead
of 20 (the tow force changes by a few per cent; the orbit's choice and the flight's limits are
what is checked). The two cases sit on different limits:

* 45 deg at 30 m/s: the old sweep's stall. C_L binds before the bank does: at 30 m/s and 2500 m
  a level turn needs C_L = 1.07 / cos(bank) against the 1.35 allowed (1.6 less the 0.25 flying
  margin), so the chosen orbit's worst bank stays well below 43 deg, and one step tighter exceeds C_L.
* 40 deg at 35 m/s: the bank binds: the chosen orbit's worst bank is within a degree of the
  limit less its 2 deg margin, and one step tighter exceeds it.

Both are flown to the end within every limit: the flown bank below the limit, the airspeed in
its band, the drogue settled (drift below 1 m per revolution) and its excursion within 10 % of
its prescribed-motion prediction.
"""

from __future__ import annotations

import math

import pytest

from cosim.app.run_job import choose_plan, run_scenario
from cosim.app.scenario import load_scenario
from cosim.coupling.metrics import revolution_drift
from cosim.errors import InfeasibleError
from cosim.planning.orbit_limits import orbit_limits
from cosim.planning.periodic_plan import nominal_equilibrium
from cosim.planning.tightest_orbit import FLYING_MARGINS, SEARCH_TOLERANCE, flying_limits

SHORT = ["towplane.orbit=tightest", "cable.links=10"]


def _case(bank_deg: float, airspeed: float, *extra: str):
    return load_scenario(
        "wind_plain_orbit",
        [*SHORT, f"towplane.max_bank_deg={bank_deg}", f"towplane.airspeed_m_s={airspeed}", *extra],
    )


@pytest.mark.slow
@pytest.mark.jsbsim
@pytest.mark.parametrize(
    "bank_deg, airspeed, binding", [(45.0, 30.0, "lift_coefficient"), (40.0, 35.0, "bank_deg")]
)
def test_tightest_orbit_is_flown_within_its_limits(bank_deg, airspeed, binding):
    scenario = _case(bank_deg, airspeed)
    plan = choose_plan(scenario)
    choice = plan.choice
    margin = math.degrees(FLYING_MARGINS.bank_margin_rad)
    assert choice["feasible"] and choice["active_limit"] == binding
    assert choice["max_bank_deg"] <= bank_deg - margin + 1e-9
    # one step tighter the periodic state's limit check fails, on the binding limit
    step = choice["tighter_infeasible_radius_m"]
    tighter = [c for c in choice["checks"] if c["exact"] and c["radius_m"] == step]
    assert tighter and not tighter[0]["feasible"] and binding in tighter[0]["violated"]
    assert choice["radius_m"] / tighter[0]["radius_m"] == pytest.approx(1 + SEARCH_TOLERANCE)
    if binding == "bank_deg":
        assert choice["max_bank_deg"] > bank_deg - margin - 1.0
    else:  # C_L = 1.07 / cos(bank) <= 1.35 caps a level turn's bank near 38 deg at 30 m/s
        assert choice["max_bank_deg"] < 40.0
    # an independent look at the same orbit: the calm equilibrium's pull turned with the towplane
    # (the search's predictor, not its verdict) agrees on the worst bank within a degree and a half
    setup = scenario.setup
    sol = nominal_equilibrium(setup.calm_cable_model(), airspeed, choice["radius_m"], 2500.0)
    rough = orbit_limits(
        sol, radius_m=choice["radius_m"], airspeed_m_s=airspeed, altitude_m=2500.0, direction=1,
        limits=flying_limits(setup.limits, setup.aircraft), wind=setup.environment.wind,
    )  # fmt: skip
    assert rough.to_dict()["max_bank_deg"] == pytest.approx(choice["max_bank_deg"], abs=1.5)

    result, _ = run_scenario(scenario, plan=plan, duration_s=2 * plan.period_s)
    assert result.completed, result.message
    metrics = result.metrics()
    assert metrics["max_bank_deg"] <= bank_deg
    assert 28.0 <= metrics["min_airspeed_m_s"] and metrics["max_airspeed_m_s"] <= 60.0
    drift = revolution_drift(result.log, plan.period_s)
    assert max(drift["drift_m"]) < 1.0, drift["drift_m"]
    flown = drift["drogue_excursion_m"][-1]
    assert flown == pytest.approx(plan.state.drogue_excursion_m, rel=0.10)


def test_no_orbit_fits_below_the_airspeed_band():
    scenario = _case(40.0, 29.0)  # 29 m/s: inside 28-60 m/s, not inside its 2 m/s flying margin
    with pytest.raises(InfeasibleError, match="airspeed_min_m_s"):
        choose_plan(scenario)
