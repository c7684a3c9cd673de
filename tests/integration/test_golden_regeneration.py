"""tests/integration/golden/regenerate.py writes goldens only from completed runs and says why it refuses."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from cosim.coupling.runlog import read_table
from cosim.coupling.status import RunStatus


@pytest.fixture
def regenerate(tmp_path, monkeypatch):
    """The script as a module, writing into `tmp_path`, with runs that a test chooses."""
    script = Path(__file__).parent / "golden" / "regenerate.py"
    spec = importlib.util.spec_from_file_location("regenerate", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    monkeypatch.setattr(module, "HERE", tmp_path)
    outcomes = {}

    def fake_run_scenario(scenario, host):
        status, message = outcomes[host]
        table = {"t_s": np.array([0.0, 1.0]), "drogue_x_m": np.array([10.0, 9.0])}
        log = SimpleNamespace(table=lambda: table)
        return SimpleNamespace(status=status, message=message, log=log), None

    monkeypatch.setattr(module, "run_scenario", fake_run_scenario)
    return module, outcomes


def test_a_run_that_did_not_complete_is_refused_and_nothing_is_written(regenerate, tmp_path, capsys):
    module, outcomes = regenerate
    golden = tmp_path / "paper_orbit_prescribed.csv"
    golden.write_text("t_s\n0.0\n")
    outcomes["prescribed"] = (RunStatus.COMPLETED, "")
    outcomes["jsbsim"] = (RunStatus.STALL, "angle of attack 16.7 deg at t = 12.00 s")
    assert module.main() == 1
    err = capsys.readouterr().err
    assert "jsbsim run did not complete" in err and "stall" in err and "angle of attack 16.7 deg" in err
    assert golden.read_text() == "t_s\n0.0\n"  # the completed run's golden was not overwritten either
    assert not (tmp_path / "paper_orbit_jsbsim.csv").exists()


def test_completed_runs_are_written(regenerate, tmp_path):
    module, outcomes = regenerate
    outcomes["prescribed"] = outcomes["jsbsim"] = (RunStatus.COMPLETED, "")
    assert module.main() == 0
    for host in ("prescribed", "jsbsim"):
        table = read_table(tmp_path / f"paper_orbit_{host}.csv")
        np.testing.assert_array_equal(table["drogue_x_m"], [10.0, 9.0])
