"""A steady orbit starts steady: the coupled equilibrium start of the JSBSim run (issue 9).

The towplane is trimmed so that its hitch is on the equilibrium orbit with the equilibrium's
velocity and tow force, and the cable starts in the equilibrium hanging from that hitch. The
checks compare the flown run with the lumped relative equilibrium from the independent solver
(:func:`cosim.physics.equilibrium.lumped_from_drogue`) from the first frame on: before this
start-up the drogue started at 12.6 m instead of 10 m and the top tension at 275 N instead of
232 N, and the drogue's altitude swung by 2.1 m.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.app.run_job import run_scenario
from cosim.app.scenario import calm_cable_model, load_scenario
from cosim.coupling.metrics import fit_circle, revolution_window
from cosim.physics import equilibrium as eq

pytestmark = [pytest.mark.jsbsim, pytest.mark.physics]


def test_steady_orbit_starts_steady_against_the_equilibrium_solver(long_run):
    """Tension, drogue altitude and drogue radius at the equilibrium's from t = 0.

    Tolerances (measured over 40 s: 0.45 N, 0.03 m, 0.06 m): the top tension within 1 N of the
    equilibrium's 232.0 N at every sample (the first within 0.1 N), the drogue's altitude within
    0.06 m of the equilibrium's and its distance from the orbit's axis within 0.1 m of 10 m. The
    long form (COSIM_LONG=1) is the default 180 s run of issue 9's acceptance: the drogue's
    altitude moves less than 0.2 m over the whole run, and the reported drogue radius is within
    0.02 m of the lumped equilibrium of the orbit actually flown.
    """
    duration = 180.0 if long_run else 40.0
    s = load_scenario(None, [f"simulation.duration_s={duration:g}"])
    result, plan = run_scenario(s, host="jsbsim")
    assert result.completed, result.message
    command = s.path
    solution = eq.lumped_from_drogue(
        calm_cable_model(s), command.radius_m, 2 * math.pi / command.period_s, s.environment.altitude_m
    )
    log = result.log
    tension = log.column("tension_top_N")
    assert abs(tension[0] - solution.top_tension_N) < 0.1
    assert np.max(np.abs(tension - solution.top_tension_N)) < 1.0
    z = log.column("drogue_z_m")
    assert np.max(np.abs(z - solution.drogue_altitude_m)) < 0.06
    radius = np.hypot(log.column("drogue_x_m"), log.column("drogue_y_m"))
    assert np.max(np.abs(radius - command.radius_m)) < 0.1
    if not long_run:
        return
    assert np.ptp(z) < 0.2
    t = log.column("t_s")
    mask, revolutions = revolution_window(t, log.column("hitch_x_m"), log.column("hitch_y_m"))
    assert revolutions == 3
    flown = fit_circle(log.column("hitch_x_m")[mask], log.column("hitch_y_m")[mask])
    speed = float(np.mean(np.hypot(log.column("hitch_vx_m_s")[mask], log.column("hitch_vy_m_s")[mask])))
    altitude = float(np.mean(log.column("hitch_z_m")[mask]))
    expected = eq.solve_orbit(s.cable_model(), speed, flown.radius_m, altitude)
    target = min(expected, key=lambda e: abs(e.drogue_radius_m - command.radius_m))
    metrics = result.metrics()
    assert metrics["drogue_circle"]["status"] == "settled"
    assert abs(metrics["drogue_radius_m"] - target.drogue_radius_m) < 0.02
