"""The cable's discretisation on request: cable.links = "auto" to cable.tolerance, and its report.

The references: the continuum equilibrium (the arclength ODE, an independent discretisation) of
the same orbit, and the tolerance itself.
"""

from __future__ import annotations

import json
import math

import pytest

from cosim.app.cli import main
from cosim.app.equilibrium_job import equilibrium_job
from cosim.app.scenario import cable_discretisation, load_scenario
from cosim.physics import equilibrium as eq

AUTO = ["cable.links=auto", "cable.lumping=split"]
KEYS = ("links", "lumping", "links_setting", "relative_error_estimate", "extrapolated_drogue_radius_m")


@pytest.fixture(scope="module")
def auto():
    return load_scenario(None, AUTO)


@pytest.fixture(scope="module")
def continuum(auto):
    """The continuum equilibrium of the scenario's nominal towplane orbit (35 m/s, 178.25 m, ISA)."""
    tp = auto.towplane
    (sol,) = eq.solve_orbit((auto.cable, auto.drogue, auto.environment.atmosphere), tp.airspeed_m_s,
                            tp.orbit_radius_m, auto.environment.altitude_m, kind="continuum", scan_points=12,
                            max_drogue_radius_m=30.0)  # fmt: skip
    return sol


def test_auto_links_give_the_drogue_circle_within_the_tolerance_of_the_continuum(auto, continuum):
    found = auto.discretisation
    assert found.setting == "auto" and auto.cable.links == found.links
    assert found.relative_error_estimate <= auto.data["cable"]["tolerance"] == 0.01
    # the answer at the chosen n against the continuum: within the 1 % asked for
    assert abs(found.drogue_radius_m / continuum.drogue_radius_m - 1) < 0.01
    assert found.extrapolated_drogue_radius_m == pytest.approx(continuum.drogue_radius_m, rel=3e-3)
    # the smallest n of the ladder: half as many links would not do
    half = load_scenario(None, ["cable.lumping=split", f"cable.links={found.links // 2}"])
    coarser = cable_discretisation(half)
    assert coarser.exceeds_tolerance


def test_auto_links_drogue_radius_10_towplane_orbit_within_3_percent_of_the_continuum(auto):
    lumped = equilibrium_job(auto, drogue_radius_m=10.0).payload
    continuum = equilibrium_job(auto, drogue_radius_m=10.0, model="continuum").payload
    radius = lumped["solutions"][0]["towplane_radius_m"]
    assert radius == pytest.approx(continuum["solutions"][0]["towplane_radius_m"], rel=0.03)  # measured 1.1 %
    assert lumped["cable_discretisation"]["links"] == auto.cable.links
    assert continuum["cable_discretisation"] is None  # no n for the continuum


def test_equilibrium_reports_n_lumping_estimate_and_warns_in_one_line(capsys):
    """The paper's 20 links: reported as such, and one warning line: the estimate exceeds the tolerance."""
    assert main(["equilibrium", "paper_circle", "--json"]) == 0
    captured = capsys.readouterr()
    payload = json.loads(captured.out)
    report = payload["cable_discretisation"]
    assert all(key in report for key in KEYS)
    assert (report["links"], report["lumping"], report["links_setting"]) == (20, "paper", "fixed")
    assert report["within_tolerance"] is False
    lines = [line for line in captured.err.splitlines() if "exceeds cable.tolerance" in line]
    assert len(lines) == 1
    # the estimate is the paper lumping's first-order Richardson from 20 and 40 links
    r20, r40 = report["drogue_radius_m"], report["refined_drogue_radius_m"]
    assert report["extrapolated_drogue_radius_m"] == pytest.approx(2 * r40 - r20, rel=1e-12)
    assert main(["equilibrium", "paper_circle"]) == 0
    assert "20 links (fixed), paper lumping" in capsys.readouterr().out


def test_a_tolerance_beyond_the_run_bounds_is_refused_naming_it(capsys):
    code = main(["run", "paper_circle", "--set", "cable.links=auto", "--set", "cable.lumping=split",
                 "--set", "simulation.duration_s=4e6"])  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert "cable.tolerance" in err[0] and "Traceback" not in err[0]


def test_richardson_order_follows_the_lumping(auto):
    found = auto.discretisation
    r_n, r_2n = found.drogue_radius_m, found.refined_drogue_radius_m
    assert found.extrapolated_drogue_radius_m == pytest.approx((4 * r_2n - r_n) / 3, rel=1e-12)
    assert math.isfinite(found.relative_error_estimate)


def test_run_and_plan_print_n_lumping_and_estimate_and_warn_in_one_line(tmp_path, capsys):
    """The printed reports of `cosim run` and `cosim plan` state the cable's discretisation."""
    code = main(["run", "paper_circle", "--set", "simulation.host=prescribed",
                 "--set", "simulation.duration_s=10", "-o", str(tmp_path / "run"), "--quiet"])  # fmt: skip
    captured = capsys.readouterr()
    assert code == 0
    assert "20 links (fixed), paper lumping" in captured.out and "continuum-extrapolated" in captured.out
    assert sum("exceeds cable.tolerance" in line for line in captured.err.splitlines()) == 1
    code = main(["plan", "paper_circle", "--set", "simulation.duration_s=32", "-o", str(tmp_path / "plan")])
    captured = capsys.readouterr()
    assert code == 0
    assert "20 links (fixed), paper lumping" in captured.out
    assert sum("exceeds cable.tolerance" in line for line in captured.err.splitlines()) == 1
