"""A steady orbit starts steady: the coupled equilibrium start of the JSBSim run (issue 9).

The towplane is trimmed so that its hitch is on the equilibrium orbit with the equilibrium's
velocity and tow force, and the cable starts in the equilibrium hanging from that hitch. The
checks compare the flown run with the lumped relative equilibrium from the independent solver
(:func:`cosim.physics.equilibrium.lumped_from_drogue`) from the first frame on: before this
start-up the drogue started at 12.6 m instead of 10 m and the top tension at 275 N instead of
232 N, and the drogue's altitude swung by 2.1 m.
"""

from __future__ import annotations

import contextlib
import io
import json
import math

import numpy as np
import pytest

from cosim.app import cli
from cosim.app.scenario import calm_cable_model, load_scenario
from cosim.coupling.metrics import fit_circle, revolution_window
from cosim.coupling.runlog import read_table
from cosim.physics import equilibrium as eq

pytestmark = [pytest.mark.jsbsim, pytest.mark.slow]


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    """The README's main job: the default scenario's 180 s `cosim run`, its summary and time series."""
    out = tmp_path_factory.mktemp("default_run")
    with contextlib.redirect_stdout(io.StringIO()) as printed:
        code = cli.main(["run", "-o", str(out), "--json", "--quiet"])
    payload = json.loads(printed.getvalue())
    assert code == 0, payload.get("message")
    return payload, read_table(out / "timeseries.csv")


def _equilibrium(scenario):
    command = scenario.path
    return eq.lumped_from_drogue(
        calm_cable_model(scenario), command.radius_m, 2 * math.pi / command.period_s,
        scenario.environment.altitude_m,
    )  # fmt: skip


def test_steady_orbit_starts_steady_against_the_equilibrium_solver(default_run):
    """Tension, drogue altitude and drogue radius at the equilibrium's from t = 0, for 180 s.

    README (co-simulation, the paper orbit) reports for this run: 232.04 N at t = 0 and at most
    232.06 N (the equilibrium's 232.04 N), the drogue's altitude moving 0.018 m. Asserted within
    2x of those figures (issue 13): the first tension within 0.01 N of the equilibrium's and every
    one within 0.04 N; the drogue's altitude within 0.04 m of the equilibrium's and its
    peak-to-peak under 0.036 m (issue 9 asks < 0.2 m), its distance from the orbit's axis within
    0.1 m of 10 m. Before the coupled start the drogue started at 12.6 m and the tension at 275 N.
    """
    payload, log = default_run
    solution = _equilibrium(load_scenario(None))
    tension = log["tension_top_N"]
    assert abs(tension[0] - solution.top_tension_N) < 0.01
    assert np.max(np.abs(tension - solution.top_tension_N)) < 0.04
    assert abs(payload["initial_tension_N"] - tension[0]) < 1e-9
    z = log["drogue_z_m"]
    assert np.max(np.abs(z - solution.drogue_altitude_m)) < 0.04
    assert np.ptp(z) < 0.036
    radius = np.hypot(log["drogue_x_m"], log["drogue_y_m"])
    assert np.max(np.abs(radius - 10.0)) < 0.1


def test_drogue_radius_against_the_equilibrium_of_the_orbit_flown(default_run):
    """The reported drogue radius against the lumped equilibrium of the orbit actually flown.

    The orbit flown (circle fitted to the hitch over the last three revolutions, its mean speed
    and altitude) is solved again by :func:`cosim.physics.equilibrium.solve_orbit`, independently
    of the run. README: 9.9991 m against 10.0000 m (0.9 mm; issue 9 asks 0.02 m), the tow point
    within 0.043 m of its orbit. Asserted within 2x: 2 mm and 0.086 m.
    """
    payload, log = default_run
    s = load_scenario(None)
    mask, revolutions = revolution_window(log["t_s"], log["hitch_x_m"], log["hitch_y_m"])
    assert revolutions == 3
    flown = fit_circle(log["hitch_x_m"][mask], log["hitch_y_m"][mask])
    speed = float(np.mean(np.hypot(log["hitch_vx_m_s"][mask], log["hitch_vy_m_s"][mask])))
    altitude = float(np.mean(log["hitch_z_m"][mask]))
    expected = eq.solve_orbit(s.cable_model(), speed, flown.radius_m, altitude)
    target = min(expected, key=lambda e: abs(e.drogue_radius_m - s.path.radius_m))
    assert payload["drogue_circle"]["status"] == "settled"
    assert abs(payload["drogue_radius_m"] - target.drogue_radius_m) < 0.002
    assert payload["tracking"]["tow_point"]["radial_max_m"] < 0.086
