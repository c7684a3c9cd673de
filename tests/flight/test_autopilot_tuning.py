"""The autopilot's tuning: loop gains apart from the aircraft model, read by name, cached by layout."""

from __future__ import annotations

import ast
import dataclasses
import json
from pathlib import Path

import pytest

import cosim.flight.autopilot as autopilot_module
from cosim.flight import autopilot_law, design_cache
from cosim.flight.design_verdict import DesignVerdict
from cosim.flight.gains import AircraftModel, AutopilotTuning, LoopGains


def _numbered_tuning() -> AutopilotTuning:
    """Every scalar a different number (its position among the fields), so that order shows."""
    loop = {f.name: float(i + 1) for i, f in enumerate(dataclasses.fields(LoopGains))}
    scalars = [f for f in dataclasses.fields(AircraftModel) if f.name != "thrust_map"]
    model = {f.name: 100.0 + i for i, f in enumerate(scalars)}
    return AutopilotTuning(LoopGains(**loop), AircraftModel(**model, thrust_map=((0.5, 500.0),)))


def test_the_law_reads_each_number_by_its_name_in_its_own_order():
    tuning = _numbered_tuning()
    values = tuning.law_values(autopilot_law.GAIN_NAMES)
    for name, value in zip(autopilot_law.GAIN_NAMES, values, strict=True):
        record = tuning.gains if hasattr(tuning.gains, name) else tuning.aircraft
        assert value == getattr(record, name)
    assert len(values) == autopilot_law.N_GAINS
    with pytest.raises(KeyError, match="no_such_gain"):
        tuning.law_values(["roll_rad", "no_such_gain"])


def test_no_name_is_in_both_records():
    loop = {f.name for f in dataclasses.fields(LoopGains)}
    model = {f.name for f in dataclasses.fields(AircraftModel)}
    assert not loop & model


def test_an_entry_of_another_layout_is_not_read(tmp_path):
    tuning = _numbered_tuning()
    path = tmp_path / "entry.json"
    accepted = DesignVerdict(closed_loop_max_real_s=-0.07, open_loop_max_real_s=0.003)
    assert design_cache._write(path, tuning, accepted, {})
    assert design_cache._read(path) == tuning
    entry = json.loads(path.read_text())
    flat = {"format": design_cache.FORMAT_VERSION - 1, "gains": entry["gains"] | entry["aircraft"],
            "verdict": entry["verdict"]}
    path.write_text(json.dumps(flat))  # the earlier layout: one record of gains and aircraft data
    assert design_cache._read(path) is None
    entry["format"] = design_cache.FORMAT_VERSION - 1
    path.write_text(json.dumps(entry))
    assert design_cache._read(path) is None


def test_the_run_time_autopilot_does_not_import_the_design():
    tree = ast.parse(Path(autopilot_module.__file__).read_text())
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            imported.add(node.module)
            imported.update(f"{node.module}.{alias.name}" for alias in node.names)
        elif isinstance(node, ast.Import):
            imported.update(alias.name for alias in node.names)
    assert not {"cosim.flight.autopilot_design", "control"} & imported
