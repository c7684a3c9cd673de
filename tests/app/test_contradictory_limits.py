"""Limits that contradict each other are refused before any work (issue 24, item 7).

A margin that exceeds or inverts the limit it narrows, a bank protection at or beyond the bank
limit, an airspeed band that the margins close: exit code 2, one line naming the keys, within
30 s. Margins that leave a usable limit, however narrow, are not refused
(:func:`cosim.planning.engine_limits.emptied_limits` on its own).
"""

from __future__ import annotations

import math
import time

import pytest

from cosim.app import cli
from cosim.planning.engine_limits import EngineThrust, emptied_limits
from cosim.planning.limits import Limits

WIND = "wind_compensated_orbit"

# (id, command line, the keys the one line must name)
CONTRADICTIONS = [
    ("protection-beyond-bank", ["run", "--quiet", "--set", "towplane.max_bank_deg=5",
                                "--set", "towplane.bank_protection_deg=8"],
     ["towplane.bank_protection_deg", "towplane.max_bank_deg"]),
    ("protection-at-bank", ["run", "--quiet", "--set", "towplane.max_bank_deg=6",
                            "--set", "towplane.bank_protection_deg=6"], ["towplane.bank_protection_deg"]),
    ("path-protection-beyond-bank", ["run", "--quiet", WIND, "--set", "towplane.max_bank_deg=3",
                                     "--set", "path.bank_margin_deg=4"], ["path.bank_margin_deg"]),
    ("bank-margin-beyond-bank", ["plan", WIND, "--set", "towplane.max_bank_deg=20", "--set",
                                 "towplane.bank_protection_deg=1", "--set", "path.bank_margin_deg=25"],
     ["path.bank_margin_deg", "towplane.max_bank_deg"]),
    ("airspeed-band-closed", ["plan", WIND, "--set", "path.airspeed_margin_m_s=16"],
     ["path.airspeed_margin_m_s", "towplane.min_airspeed_m_s"]),
    ("airspeed-band-inverted", ["plan", WIND, "--set", "towplane.min_airspeed_m_s=30", "--set",
                                "towplane.max_airspeed_m_s=33", "--set", "path.airspeed_margin_m_s=2"],
     ["path.airspeed_margin_m_s"]),
    ("climb-margin-beyond-climb", ["plan", WIND, "--set", "path.climb_margin_m_s=6"],
     ["path.climb_margin_m_s"]),
    ("thrust-band-closed", ["plan", WIND, "--set", "path.thrust_margin=0.5"], ["path.thrust_margin"]),
]  # fmt: skip


@pytest.mark.parametrize(("argv", "named"), [pytest.param(a, n, id=i) for i, a, n in CONTRADICTIONS])
def test_contradictory_limits_are_refused_in_one_line(argv, named, tmp_path, capsys):
    start = time.monotonic()
    code = cli.main([*argv, "-o", str(tmp_path / "out")])
    elapsed = time.monotonic() - start
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith("cosim: error: ") and "Traceback" not in err, err
    assert all(key in lines[0] for key in named), lines[0]
    assert elapsed < 30.0
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").glob("*.csv"))


def test_each_emptied_bound_is_named_and_a_narrow_one_is_not():
    ok = Limits()
    assert emptied_limits(ok, 2500.0, 0.957) == []
    narrow = Limits(max_bank_rad=math.radians(0.5), min_airspeed_m_s=34.9, max_airspeed_m_s=35.0,
                    max_climb_rate_m_s=0.01)  # fmt: skip
    assert emptied_limits(narrow, 2500.0, 0.957) == []
    cases = {
        "max_bank_rad": Limits(max_bank_rad=-0.01),
        "max_airspeed_m_s": Limits(min_airspeed_m_s=40.0, max_airspeed_m_s=39.0),
        "max_climb_rate_m_s": Limits(max_climb_rate_m_s=0.0),
        "max_lift_coefficient": Limits(max_lift_coefficient=-0.1),
        "max_load_factor": Limits(max_load_factor=0.0),
        "min_airspeed_m_s": Limits(min_airspeed_m_s=-1.0),
    }
    for name, limits in cases.items():
        assert emptied_limits(limits, 2500.0, 0.957) == [name]
    # the thrust band: open with a 0.2 margin at both ends, closed at 0.5 (full - margin <= idle + margin)
    for margin, closed in ((0.2, False), (0.5, True)):
        ends = EngineThrust(1 - margin), EngineThrust(margin, above_idle=True)
        thrust = Limits(available_thrust=ends[0], min_thrust=ends[1])
        assert (emptied_limits(thrust, 2500.0, 0.957) == ["min_thrust"]) is closed
