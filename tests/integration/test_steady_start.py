"""The default job starts steady and reports a converged drogue circle (issues 9 and 21).

The default scenario flies the paper's towplane orbit (35 m/s, 178.25 m, 32 s) with the cable
converged in its discretisation (split lumping, ``links = "auto"`` at 1 %). The towplane is
trimmed so that its tow hitch is on the equilibrium orbit with the equilibrium's velocity and
tow force, and the cable starts in the equilibrium hanging from that hitch. The checks compare
the flown run with independent solvers: the lumped relative equilibrium
(:func:`cosim.physics.equilibrium.solve_orbit`) from the first frame on, and the continuum
equilibrium (the arclength ODE) of the orbit actually flown.
"""

from __future__ import annotations

import contextlib
import io
import json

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


@pytest.fixture(scope="module")
def flown(default_run):
    """The orbit flown: a circle fitted to the hitch over the last three revolutions, mean speed, altitude."""
    _, log = default_run
    mask, revolutions = revolution_window(log["t_s"], log["hitch_x_m"], log["hitch_y_m"])
    assert revolutions == 3
    circle = fit_circle(log["hitch_x_m"][mask], log["hitch_y_m"][mask])
    speed = float(np.mean(np.hypot(log["hitch_vx_m_s"][mask], log["hitch_vy_m_s"][mask])))
    return speed, circle.radius_m, float(np.mean(log["hitch_z_m"][mask]))


def test_default_orbit_starts_steady_against_the_equilibrium_solver(default_run):
    """Tension and drogue at the nominal orbit's equilibrium from t = 0, for 180 s.

    README (co-simulation, the default job): 248.570 N at t = 0 against the equilibrium's 248.569 N,
    within 0.020 N of it over the run; the drogue's altitude within 0.024 m of the equilibrium's
    (0.037 m peak to peak) and its radius within 0.034 m. Asserted within 2x of those (issue 9
    asks 2 N and 0.2 m).
    """
    payload, log = default_run
    s = load_scenario(None)
    tp = s.towplane
    (solution,) = eq.solve_orbit(calm_cable_model(s), tp.airspeed_m_s, tp.orbit_radius_m,
                                 s.environment.altitude_m, stability=False)  # fmt: skip
    tension = log["tension_top_N"]
    assert abs(tension[0] - solution.top_tension_N) < 0.01
    assert np.max(np.abs(tension - solution.top_tension_N)) < 0.04
    assert abs(payload["initial_tension_N"] - tension[0]) < 1e-9
    z = log["drogue_z_m"]
    assert np.max(np.abs(z - solution.drogue_altitude_m)) < 0.05
    assert np.ptp(z) < 0.075
    radius = np.hypot(log["drogue_x_m"], log["drogue_y_m"])
    assert np.max(np.abs(radius - solution.drogue_radius_m)) < 0.07


def test_drogue_radius_against_the_equilibria_of_the_orbit_flown(default_run, flown):
    """The reported drogue radius against the lumped and the continuum equilibrium of the orbit flown.

    Lumped (the same n and lumping): within 2 mm (measured 0.9 mm). Continuum (an independent
    discretisation): within 1 % (issue 21; measured 11.308 m against 11.338 m, -0.27 %), and the
    run's own continuum-extrapolated radius too (11.3381 m). The tow point within 0.086 m of its
    orbit (measured 0.041 m).
    """
    payload, _ = default_run
    s = load_scenario(None)
    speed, radius, altitude = flown
    (lumped,) = eq.solve_orbit(s.cable_model(), speed, radius, altitude, stability=False)
    (continuum,) = eq.solve_orbit((s.cable, s.drogue, s.environment.atmosphere), speed, radius, altitude,
                                  kind="continuum", scan_points=12, max_drogue_radius_m=30.0)  # fmt: skip
    assert payload["drogue_circle"]["status"] == "settled"
    assert abs(payload["drogue_radius_m"] - lumped.drogue_radius_m) < 0.002
    assert abs(payload["drogue_radius_m"] / continuum.drogue_radius_m - 1) < 0.01
    report = payload["cable_discretisation"]
    assert (report["lumping"], report["links_setting"]) == ("split", "auto")
    assert report["within_tolerance"] is True
    assert report["extrapolated_drogue_radius_m"] == pytest.approx(continuum.drogue_radius_m, rel=0.01)
    assert payload["tracking"]["tow_point"]["radial_max_m"] < 0.086
