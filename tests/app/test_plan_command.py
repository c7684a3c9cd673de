"""`cosim plan`: files and keys of the contract, replay quality, infeasibility reporting, --strict."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from cosim.app.cli import main

TOWPLANE_COLUMNS = ["t_s", "x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s", "ax_m_s2", "ay_m_s2", "az_m_s2"]
PLAN_KEYS = [
    "replay_error_max_m",
    "replay_error_rms_m",
    "request_deviation_max_m",
    "min_tension_N",
    "max_tension_N",
    "airspeed_range_m_s",
    "bank_range_deg",
]


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    with open(path) as handle:
        rows = list(csv.reader(handle))
    return rows[0], np.array(rows[1:], dtype=float)


def test_default_plan_writes_the_contract_and_replays(tmp_path: Path, capsys):
    out = tmp_path / "plan"
    assert main(["plan", "paper_circle", "--set", "simulation.duration_s=64", "-o", str(out), "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    for key in PLAN_KEYS:
        assert key in payload
    # the cable's n, lumping and discretisation estimate (issue 21)
    assert {"links", "lumping", "relative_error_estimate"} <= set(payload["cable_discretisation"])
    assert payload == json.loads((out / "plan.json").read_text()) | {"files": payload["files"]}
    # docs/architecture.md section 5 asks for centimetres at the drogue; a circle replays far better
    assert payload["replay_error_max_m"] < 0.05
    header, towplane = read_csv(out / "towplane_path.csv")
    assert header[:10] == TOWPLANE_COLUMNS
    assert "top_tension_N" in header
    header, drogue = read_csv(out / "drogue_path.csv")
    assert header == ["t_s", "x_m", "y_m", "z_m"]
    # the drogue follows the commanded 10 m circle
    np.testing.assert_allclose(np.hypot(drogue[:, 1], drogue[:, 2]), 10.0, atol=1e-6)
    header, cable = read_csv(out / "initial_cable.csv")
    assert header[0] == "node" and cable.shape[0] == 21
    # a coordinated turn: |bank| close to atan(v^2/(g R)) of the planned orbit (tow force shifts it)
    radius = float(np.mean(np.hypot(towplane[:, 1], towplane[:, 2])))
    speed = float(np.mean(np.linalg.norm(towplane[:, 4:7], axis=1)))
    bank = math.degrees(math.atan(speed**2 / (9.81 * radius)))
    lo, hi = payload["bank_range_deg"]
    assert abs(abs(lo) - bank) < 2.0 and abs(hi - lo) < 1e-6
    assert (out / "plan.png").stat().st_size > 10_000
    # paper Figure 2: the inverse of the circle is the relative equilibrium of the independent
    # recursion in cosim.physics.equilibrium (docs/architecture.md section 9: to about 1e-6 relative)
    comparison = payload["equilibrium_comparison"]
    assert comparison["node_error_relative_to_length"] < 1e-6
    assert (
        abs(comparison["towplane_radius_difference_m"]) < 1e-6 * comparison["equilibrium_towplane_radius_m"]
    )
    assert (out / "shape_vs_equilibrium.png").exists()


def test_figure7_perfect_circle_in_wind_is_reported_infeasible(tmp_path: Path, capsys):
    """The paper's Figure 7 by the flatness inverse: computed without NaN, infeasibility named with times
    and margins (the forward-model fit, the default in wind, is tested in test_wind_orbit.py)."""
    out = tmp_path / "fig7"
    code = main(
        [
            "plan",
            "scenarios/fig7_wind_circle.toml",
            "--set",
            "path.method=flatness",
            "--set",
            "simulation.duration_s=64",
            "-o",
            str(out),
            "--json",
        ]
    )
    assert code == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["status"] == "infeasible"
    assert "airspeed_max_m_s" in payload["violated_limits"] or "bank_deg" in payload["violated_limits"]
    # docs/architecture.md section 7: a perfect circle in light wind asks for airspeeds up to ~280 m/s
    assert payload["airspeed_range_m_s"][1] > 100.0
    assert math.isfinite(payload["replay_error_max_m"])
    _, towplane = read_csv(out / "towplane_path.csv")
    assert np.all(np.isfinite(towplane))
    worst = payload["limits"]["airspeed_max_m_s"]
    assert worst["worst_time_s"] >= 0.0


def test_strict_infeasible_plan_exits_2_with_one_line(tmp_path: Path, capsys):
    code = main(
        [
            "plan",
            "scenarios/fig7_wind_circle.toml",
            "--set",
            "path.method=flatness",
            "--set",
            "simulation.duration_s=64",
            "-o",
            str(tmp_path),
            "--strict",
        ]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert err[-1].startswith("cosim: error: plan infeasible:")
    assert "t=" in err[-1]
    assert not any("Traceback" in line for line in err)


def test_orbit_kind_is_not_a_drogue_command(tmp_path: Path, capsys):
    assert main(["plan", "paper_circle", "--set", "path.kind=orbit", "-o", str(tmp_path)]) == 2
    assert "path.kind" in capsys.readouterr().err


@pytest.mark.slow
def test_band_limited_figure8_transition_is_feasible_and_replays(tmp_path: Path, capsys):
    """The 20 m -> 10 m transition over 200 s (exp blend) is flyable and replays to 6e-6 m (README)."""
    assert main(["plan", "scenarios/fig8_band_limited_transition.toml", "-o", str(tmp_path), "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["status"] == "feasible"
    assert payload["replay_error_max_m"] < 1.2e-5  # within 2x of the README's 6e-6 m
    lo, hi = payload["airspeed_range_m_s"]
    assert 28.0 < lo and hi < 60.0
