"""Paper Figures 3-6: the plain orbit in light wind, and the tilted orbit that reduces the drogue's bobbing.

The compensated orbit's tilt (scenarios/wind_compensated_orbit.toml) was chosen by
cosim.app.run_job.compensate_orbit on prescribed-motion runs; these tests fly both orbits and check
that the compensation really reduces the drogue's vertical excursion, in prescribed motion and in
closed loop with the JSBSim towplane. The numbers are recorded (``record_property``) and quoted
in the README.
"""

from __future__ import annotations

import pytest

from cosim.app.run_job import run_scenario
from cosim.app.scenario import load_scenario


def _fly(name: str, host: str) -> dict:
    scenario = load_scenario(f"scenarios/{name}.toml")
    result, _ = run_scenario(scenario, host=host)
    assert result.status == "completed", result.message
    return result.metrics(settle_s=scenario.simulation.settle_s)


@pytest.mark.physics
@pytest.mark.parametrize("host", ["prescribed", pytest.param("jsbsim", marks=pytest.mark.jsbsim)])
def test_tilted_orbit_reduces_the_drogue_vertical_excursion(host, record_property):
    plain = _fly("wind_plain_orbit", host)
    tilted = _fly("wind_compensated_orbit", host)
    # The light wind blows east: the drogue circle is carried far downwind (paper Figure 3).
    assert plain["drogue_center_m"][0] > 100.0
    reduction = 1.0 - tilted["drogue_altitude_excursion_m"] / plain["drogue_altitude_excursion_m"]
    record_property("plain_excursion_m", plain["drogue_altitude_excursion_m"])
    record_property("compensated_excursion_m", tilted["drogue_altitude_excursion_m"])
    record_property("reduction", reduction)
    # Measured: 19 % in prescribed motion, 12 % closed loop. Asked: a real reduction, > 5 %.
    assert reduction > 0.05
