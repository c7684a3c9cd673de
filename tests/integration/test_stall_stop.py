"""A closed-loop run that stalls stops with a clear status, exit code 1, and keeps its data."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from cosim.app.cli import main
from cosim.coupling.runlog import read_table


@pytest.mark.jsbsim
def test_orbit_below_the_stall_speed_stops_with_stall_and_keeps_the_log(tmp_path: Path, capsys):
    """24 m/s on a 178 m orbit needs C_L above the towplane's 1.6 (stall 24.5 m/s wings level at 2500 m,
    docs/towplane.md), so the run must stop on stall rather than fly on or crash."""
    code = main(
        [
            "run",
            "--set",
            "path.kind=orbit",
            "--set",
            "towplane.airspeed_m_s=24",
            "--set",
            "towplane.min_airspeed_m_s=20",
            "--set",
            "simulation.duration_s=30",
            "-o",
            str(tmp_path),
            "--json",
            "--quiet",
        ]
    )
    payload = json.loads(capsys.readouterr().out)
    assert code == 1
    assert payload["status"] == "stall"
    assert "angle of attack" in payload["message"]
    table = read_table(tmp_path / "timeseries.csv")
    assert table["t_s"].size >= 1
    assert table["t_s"][-1] < 30.0
    assert (tmp_path / "summary.json").exists()
