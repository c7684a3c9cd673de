"""CLI contract: bad input gives exit code 2 and one line on stderr, with no traceback."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from cosim.app.cli import main

BAD_OVERRIDES = [
    (["--set", "cable.length_m=-5"], "cable.length_m"),
    (["--set", "cable.length_m=0"], "cable.length_m"),
    (["--set", "cable.links=0"], "cable.links"),
    (["--set", "cable.links=2.5"], "cable.links"),
    (["--set", "drogue.mass_kg=-1"], "drogue.mass_kg"),
    (["--set", "cable.lenght_m=2250"], "lenght_m"),
    (["--set", "cable.length_ft=7000"], "length_ft"),
    (["--set", "towplane.max_bank_deg=0.61"], "max_bank_deg"),
    (["--set", "towplane.airspeed_m_s=-35"], "airspeed_m_s"),
    (["--set", "cable.diameter_m=2.3"], "cable.diameter_m"),
    (["--set", "environment.atmosphere=mars"], "environment.atmosphere"),
    (["--set", "environment.wind.model=hurricane"], "environment.wind.model"),
    (["--set", "environment.wind.model=table"], "table"),
    (["--set", "cable.length_m=abc"], "cable.length_m"),
    (["--set", "nonsense"], "table.key=value"),
    (["--set", "bogus.key=1"], "bogus"),
    (["--set", "towplane.min_airspeed_m_s=70"], "min_airspeed_m_s"),
    (["--set", "simulation.dt_s=5"], "simulation.dt_s"),
    (["--set", "cable.links=auto", "--set", "cable.lumping=exact"], "cable.lumping"),
    (["--set", "cable.tolerance=0"], "cable.tolerance"),
    # a tolerance that would need more links than the model takes (1000): refused before any work
    (["--set", "cable.links=auto", "--set", "cable.tolerance=1e-6"], "cable.tolerance"),
]


@pytest.mark.parametrize(("extra", "named"), BAD_OVERRIDES)
@pytest.mark.parametrize("command", ["equilibrium", "plan", "run"])
def test_bad_scenario_values_exit_2_with_one_line(command, extra, named, capsys):
    code = main([command, *extra])
    err = capsys.readouterr().err
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert named in lines[0]
    assert "Traceback" not in err


def test_unknown_key_in_file_names_key_and_file(tmp_path: Path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n[cable]\nlength_m = 2250.0\nlinks_count = 20\n')
    assert main(["equilibrium", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert "links_count" in err and "bad.toml" in err and "\n" not in err


def test_invalid_toml_and_missing_file(tmp_path: Path, capsys):
    bad = tmp_path / "broken.toml"
    bad.write_text("[cable\nlength_m = 1\n")
    assert main(["equilibrium", str(bad)]) == 2
    assert "not valid TOML" in capsys.readouterr().err
    assert main(["equilibrium", str(tmp_path / "nope.toml")]) == 2
    assert "no such scenario" in capsys.readouterr().err


def test_unknown_option_is_bad_input(capsys):
    assert main(["equilibrium", "--no-such-option"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1


def test_process_level_exit_code_and_no_traceback():
    proc = subprocess.run([sys.executable, "-m", "cosim.app.cli", "equilibrium", "--set", "cable.links=-3"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert "Traceback" not in proc.stderr
    assert "cable.links" in proc.stderr
