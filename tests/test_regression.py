"""Regression of the co-simulated paper orbit: golden time series and the drogue radius.

Golden files (tests/golden/) were produced by ``cosim.run_io.run_scenario`` and reviewed:
``paper_orbit_prescribed.csv`` is the paper scenario (drogue commanded on the 10 m, 32 s circle)
with the tow point moved exactly on the equilibrium orbit, sampled at 1 s for 64 s. Review: the
drogue stays on r = 10.000 m at 308.2 m altitude with a top tension of 232.0 N, which matches
the independent numbers of DESIGN.md section 6 (R_d = 10.0 m, drogue about 306 m above sea level,
top tension about 233 N) and the equilibrium recursion of cosim.equilibrium to 1e-5 m.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cosim.results import Tolerance, compare_tables, read_table
from cosim.run_io import run_scenario
from cosim.scenario import load_scenario

GOLDEN = Path(__file__).parent / "golden"

#: Tolerances, per column. Positions 1 mm: the drogue holds the equilibrium circle to 1e-5 m in
#: this run, so 1 mm leaves room for floating-point differences between platforms and numba
#: versions, yet catches any change in the cable dynamics (a change of lumping, drag law or
#: density moves the drogue by centimetres to metres). Tension 0.01 N: 4e-5 of 232 N, the same
#: reasoning (a 1 mm shift of the shape changes the tension by far less).
TOLERANCES = {
    "hitch_x_m": Tolerance(1e-3),
    "hitch_y_m": Tolerance(1e-3),
    "hitch_z_m": Tolerance(1e-3),
    "drogue_x_m": Tolerance(1e-3),
    "drogue_y_m": Tolerance(1e-3),
    "drogue_z_m": Tolerance(1e-3),
    "tension_top_N": Tolerance(1e-2),
    "tow_fz_N": Tolerance(1e-2),
}


def test_paper_orbit_prescribed_matches_golden_column_by_column():
    s = load_scenario(None, ["simulation.duration_s=64", "simulation.output_dt_s=1.0"])
    result, _ = run_scenario(s, host="prescribed")
    golden = read_table(GOLDEN / "paper_orbit_prescribed.csv")
    comparison = compare_tables(golden, result.log.table(), TOLERANCES)
    assert comparison.passed, comparison.report()
    # The same run against published/independent numbers (DESIGN.md section 6), wider bands:
    m = result.metrics()
    assert m["drogue_radius_m"] == pytest.approx(10.0, abs=0.01)
    assert m["max_tension_N"] == pytest.approx(233.0, abs=3.0)
    assert m["drogue_mean_altitude_m"] == pytest.approx(306.0, abs=5.0)




@pytest.mark.jsbsim
@pytest.mark.physics
def test_closed_loop_orbit_settles_drogue_to_the_equilibrium_of_the_orbit_flown():
    pytest.importorskip("cosim.autopilot")
    from cosim import equilibrium as eq
    from cosim.results import fit_circle, revolution_window

    s = load_scenario(None, ["simulation.duration_s=192"])
    result, plan = run_scenario(s, host="jsbsim")
    assert result.status == "completed", result.message
    log = result.log
    t = log.column("t_s")
    mask, revs = revolution_window(t, log.column("hitch_x_m"), log.column("hitch_y_m"), settle_s=96.0)
    assert revs >= 2
    flown = fit_circle(log.column("hitch_x_m")[mask], log.column("hitch_y_m")[mask])
    speed = float(np.mean(np.hypot(log.column("hitch_vx_m_s")[mask], log.column("hitch_vy_m_s")[mask])))
    altitude = float(np.mean(log.column("hitch_z_m")[mask]))
    expected = eq.solve_orbit(s.cable_model(), speed, flown.radius_m, altitude)
    assert expected
    target = min(expected, key=lambda e: abs(e.drogue_radius_m - 10.0))
    m = result.metrics(settle_s=96.0)
    # Tolerance 0.5 m: the autopilot's residual radius and speed wander of a few tenths of a metre
    # and m/s over a revolution moves the lumped equilibrium's drogue radius by about as much
    # (R_d depends on R_t and V through the resonance of the long cable), and the cable's own
    # transient decays by about 0.6 per revolution.
    assert abs(m["drogue_radius_m"] - target.drogue_radius_m) < 0.5
    assert math.isfinite(m["max_bank_deg"]) and m["max_bank_deg"] < math.degrees(s.towplane.max_bank_rad)
