"""Regression of the co-simulated paper orbit: golden time series and the drogue radius.

Golden files (tests/integration/golden/) were produced by ``cosim.app.run_job.run_scenario`` and reviewed:
``paper_orbit_prescribed.csv`` is the paper scenario (drogue commanded on the 10 m, 32 s circle)
with the tow point moved exactly on the equilibrium orbit, sampled at 1 s for 64 s. Review: the
drogue stays on r = 10.000 m at 308.2 m altitude with a top tension of 232.0 N, which matches
the independent numbers of docs/architecture.md section 7 (R_d = 10.0 m, drogue about 306 m above sea level,
top tension about 233 N) and the equilibrium recursion of cosim.physics.equilibrium to 1e-5 m.

``paper_orbit_jsbsim.csv`` is the same scenario flown closed loop and started in the coupled
equilibrium (issue 9): the JSBSim towplane trimmed so that its tow hitch (not its CG) is on the
equilibrium orbit (180.69 m, 35.48 m/s) with the equilibrium tow force, the cable in the
equilibrium hanging from that hitch, the autopilot guiding the hitch in orbit mode, the cable
coupled at every 1/120 s frame. Review: the hitch stays within 0.07 m of the orbit radius and
0.01 m of its altitude, the CG 0.6 m inside and 0.73 m above it (the lever arm); bank -35.53 to
-35.55 deg (35.0 deg for the orbit's tan(phi) = v^2/(g R), plus the tow force and the Euler roll
of the bank at the trim's angle of attack), airspeed 35.37 m/s (the CG's: the hitch turns on a
0.6 m larger circle at 35.48 m/s); top tension 232.02-232.06 N from the first sample (the
equilibrium's 232.04 N; before the coupled start it began at 275 N), drogue at 9.998-10.013 m from
the axis and 308.18-308.23 m high (the equilibrium's 10 m and 308.20 m). It settles to the
equilibrium of the orbit flown to a millimetre (the test below).
Regenerate both with ``python tests/integration/golden/regenerate.py``, then review again.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cosim.app.run_job import run_scenario
from cosim.app.scenario import load_scenario
from cosim.coupling.compare import Tolerance, compare_tables
from cosim.coupling.runlog import read_table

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
    s = load_scenario("paper_circle", ["simulation.duration_s=64", "simulation.output_dt_s=1.0"])
    result, _ = run_scenario(s, host="prescribed")
    golden = read_table(GOLDEN / "paper_orbit_prescribed.csv")
    comparison = compare_tables(golden, result.log.table(), TOLERANCES)
    assert comparison.passed, comparison.report()
    # The same run against published/independent numbers (docs/architecture.md section 7), wider bands:
    m = result.metrics()
    assert m["drogue_radius_m"] == pytest.approx(10.0, abs=0.01)
    assert m["max_tension_N"] == pytest.approx(233.0, abs=3.0)
    assert m["drogue_mean_altitude_m"] == pytest.approx(306.0, abs=5.0)


#: Closed-loop tolerances. JSBSim and the cable are deterministic: on this platform the run stays
#: within 4e-7 m and 9e-4 N of the golden. The tolerances allow for other platforms and library
#: versions (round-off amplified by the slow, well-damped closed loop over 64 s) and sit below the
#: smallest physical change we know of, the one-frame force-lag compensation (off: 1.6 cm at the
#: towplane, 2.5 mm in its altitude, 1.7-2.3 mm at the drogue, 0.024 N of tension, 0.005 deg of
#: bank, 1 mm/s of airspeed; tests/coupling/test_lag_compensation.py); any change to the aircraft,
#: autopilot or cable model moves the run by centimetres to metres.
CLOSED_LOOP_TOLERANCES = {
    "x_m": Tolerance(0.005),
    "y_m": Tolerance(0.005),
    "z_m": Tolerance(0.001),
    "airspeed_m_s": Tolerance(0.0005),
    "bank_deg": Tolerance(0.002),
    "drogue_x_m": Tolerance(0.001),
    "drogue_y_m": Tolerance(0.001),
    "drogue_z_m": Tolerance(0.001),
    "tension_top_N": Tolerance(0.01),
}


@pytest.mark.jsbsim
def test_paper_orbit_closed_loop_matches_golden_column_by_column():
    s = load_scenario("paper_circle", ["simulation.duration_s=64", "simulation.output_dt_s=1.0"])
    result, _ = run_scenario(s, host="jsbsim")
    assert result.status == "completed", result.message
    golden = read_table(GOLDEN / "paper_orbit_jsbsim.csv")
    comparison = compare_tables(golden, result.log.table(), CLOSED_LOOP_TOLERANCES)
    assert comparison.passed, comparison.report()


@pytest.mark.jsbsim
@pytest.mark.slow
def test_closed_loop_orbit_settles_drogue_to_the_equilibrium_of_the_orbit_flown():
    from cosim.coupling.metrics import fit_circle, revolution_window
    from cosim.physics import equilibrium as eq

    s = load_scenario("paper_circle", ["simulation.duration_s=288"])
    result, plan = run_scenario(s, host="jsbsim")
    assert result.status == "completed", result.message
    log = result.log
    t = log.column("t_s")
    mask, revs = revolution_window(t, log.column("hitch_x_m"), log.column("hitch_y_m"), settle_s=192.0)
    assert revs >= 2
    flown = fit_circle(log.column("hitch_x_m")[mask], log.column("hitch_y_m")[mask])
    speed = float(np.mean(np.hypot(log.column("hitch_vx_m_s")[mask], log.column("hitch_vy_m_s")[mask])))
    altitude = float(np.mean(log.column("hitch_z_m")[mask]))
    expected = eq.solve_orbit(s.cable_model(), speed, flown.radius_m, altitude)
    assert expected
    target = min(expected, key=lambda e: abs(e.drogue_radius_m - 10.0))
    m = result.metrics(settle_s=192.0)
    # Tolerance 2 cm (measured: 2 mm). The autopilot holds the orbit to millimetres in radius
    # and centimetres per second in speed once trimmed out, and the cable's start-up transient
    # decays by about 0.6 per revolution, so after six revolutions it is a few millimetres at
    # the drogue. A model change (lumping, drag, density, the tow force's lag) moves R_d by
    # decimetres, which this catches.
    assert abs(m["drogue_radius_m"] - target.drogue_radius_m) < 0.02
    assert math.isfinite(m["max_bank_deg"]) and m["max_bank_deg"] < math.degrees(s.towplane.max_bank_rad)
