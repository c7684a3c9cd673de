"""A case of the optimised-orbit map (scenarios/sweep_bank_airspeed_optimised.toml) in short form.

``[towplane] orbit = "tightest"`` with ``path.kind = "wind_orbit"``: the optimiser starts from the
tightest plain airspeed-held orbit within the case's limits and keeps its period. Short form: 10
cable links, 3 harmonics, 8 SLSQP iterations (the shipped map: 20 links, 4 harmonics, up to 100),
planned, not flown (the map flies it). The case is 40 deg at 35 m/s, where the plain orbit's bank binds.

Checked against things the optimiser does not report about itself:

* the plain orbit at the same limits, built afresh from the ``kind = "orbit"`` scenario at the
  chosen radius (its 16-harmonic airspeed-held periodic state, the orbit the plain map flies):
  the optimised orbit's drogue excursion is no larger than that orbit's;
* the optimised orbit's worst bank, from a limit check of the flown plan's own periodic state
  (the point-mass towplane of :func:`cosim.planning.limits.check_limits` with the periodic tow
  force, against the scenario's limits, not the optimiser's narrowed ones), is within the case's
  bank limit less its flying margin.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.app.run_job import choose_plan
from cosim.app.scenario import load_scenario
from cosim.coupling.orbit_run import orbit_run_plan
from cosim.planning.limits import check_limits
from cosim.planning.periodic_plan import nominal_equilibrium
from cosim.planning.tightest_orbit import FLYING_MARGINS

BANK_DEG, AIRSPEED = 40.0, 35.0
CASE = [f"towplane.max_bank_deg={BANK_DEG}", f"towplane.airspeed_m_s={AIRSPEED}", "towplane.orbit=tightest",
        "cable.links=10"]  # fmt: skip
SHORT = ["path.harmonics=3", "path.iterations=8"]


@pytest.mark.slow
def test_the_optimised_orbit_is_no_worse_than_the_plain_one_and_inside_the_bank_limit():
    scenario = load_scenario("wind_compensated_orbit", [*CASE, *SHORT])
    plan = choose_plan(scenario)
    choice = plan.choice
    assert choice["rule"] == "tightest" and choice["feasible"]
    assert choice["start_worst_margin"] >= 0.0  # the optimiser starts inside its limits
    # the plain orbit of the plain map at the same limits and radius, built afresh
    plain_setup = load_scenario("wind_plain_orbit", CASE).setup
    sol = nominal_equilibrium(plain_setup.calm_cable_model(), AIRSPEED, choice["radius_m"], 2500.0)
    plain = orbit_run_plan(plain_setup, sol, "plain", (0.0, 0.0), timing="airspeed")
    assert plain.period_s == pytest.approx(plan.period_s, rel=1e-9)  # the optimiser kept its period
    assert plan.state.drogue_excursion_m <= plain.state.drogue_excursion_m
    # the optimised path's own limit check, on its periodic state
    state = plan.state
    p, v, a = state.orbit(state.time_s)
    setup = scenario.setup
    model = setup.cable_model()
    report = check_limits(
        state.time_s, p, v, a, state.tow_force_N, limits=setup.limits, wind=model.wind,
        atmosphere=model.atmosphere, gravity=model.gravity, periodic=True, aircraft=setup.aircraft,
    )  # fmt: skip
    worst_bank = float(np.degrees(np.abs(report.state.bank_rad)).max())
    assert worst_bank <= BANK_DEG - math.degrees(FLYING_MARGINS.bank_margin_rad) + 0.1
