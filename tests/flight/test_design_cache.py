"""The autopilot's design cache: a warm start designs nothing, the key tells inputs apart, fresh on request.

The design itself (trim, linearization, loop shaping) is replaced by a counting stand-in: what is
tested is the cache's bookkeeping (a cost assertion: how many designs a sequence of requests
costs) and that a stored design comes back bit for bit.
"""

from __future__ import annotations

import dataclasses
import inspect
import math

import pytest

from cosim.flight import autopilot_design, design_cache
from cosim.flight.design_point import BASELINE
from cosim.flight.design_verdict import DesignRejectedError, DesignVerdict
from cosim.flight.gains import AircraftModel, AutopilotTuning, LoopGains

#: The verdict of a design that may fly (the stand-in's).
ACCEPTED = DesignVerdict(closed_loop_max_real_s=-0.07, open_loop_max_real_s=0.003)


def _awkward_gains(seed: float) -> AutopilotTuning:
    """Gains whose floats do not survive a short decimal form (1/3, 0.1 + 0.2, subnormals, ...)."""
    values = (1.0 / 3.0, 0.1 + 0.2, 5e-324, -math.pi, 1e300, 2.0**-40, seed)
    loop_names = [f.name for f in dataclasses.fields(LoopGains)]
    model_names = [f.name for f in dataclasses.fields(AircraftModel) if f.name != "thrust_map"]
    numbers = {n: values[i % len(values)] * (1 + i) for i, n in enumerate(loop_names + model_names)}
    engine_map = ((1.0 / 3.0, 0.1 + 0.2), (0.5 + 2.0**-40, 1e300 * seed))  # the engine's (throttle, thrust)
    return AutopilotTuning(
        LoopGains(**{n: numbers[n] for n in loop_names}),
        AircraftModel(**{n: numbers[n] for n in model_names}, thrust_map=engine_map),
    )


@pytest.fixture
def counted_design(monkeypatch, tmp_path):
    """A stand-in for autopilot_design.design that counts its calls; the cache in a temporary folder."""
    monkeypatch.setenv(design_cache.CACHE_DIRECTORY_ENV, str(tmp_path))
    monkeypatch.delenv(design_cache.FRESH_DESIGN_ENV, raising=False)
    calls = []

    def design(*args, margins=True, **kwargs):
        assert margins is False, "flying needs no margin analysis"
        calls.append(design_cache.design_arguments(*args, **kwargs))
        return _awkward_gains(float(len(calls))), ACCEPTED

    design.__signature__ = inspect.signature(autopilot_design.design)
    monkeypatch.setattr(autopilot_design, "design", design)
    return calls


def test_a_second_request_designs_nothing_and_returns_the_same_floats(counted_design):
    first = design_cache.design_gains_at(BASELINE)
    second = design_cache.design_gains_at(BASELINE)
    assert len(counted_design) == 1
    assert dataclasses.astuple(first) == dataclasses.astuple(second)  # exact, not approximate
    assert design_cache.is_cached(*counted_design[0].values())


def test_the_key_tells_tow_force_and_trim_condition_apart(counted_design):
    design_cache.design_gains_at(BASELINE)
    design_cache.design_gains_at(dataclasses.replace(BASELINE, tow_tension_N=BASELINE.tow_tension_N + 1e-9))
    design_cache.design_gains_at(dataclasses.replace(BASELINE, airspeed_m_s=BASELINE.airspeed_m_s + 1.0))
    design_cache.design_gains_at(BASELINE, dt_s=1.0 / 60.0)
    assert len(counted_design) == 4
    design_cache.design_gains_at(BASELINE)
    assert len(counted_design) == 4


def test_fresh_design_by_argument_and_by_environment(counted_design, monkeypatch):
    design_cache.design_gains_at(BASELINE)
    design_cache.design_gains_at(BASELINE, fresh=True)
    assert len(counted_design) == 2
    monkeypatch.setenv(design_cache.FRESH_DESIGN_ENV, "1")
    design_cache.design_gains_at(BASELINE)
    assert len(counted_design) == 3
    monkeypatch.delenv(design_cache.FRESH_DESIGN_ENV)
    replaced = design_cache.design_gains_at(BASELINE)
    assert len(counted_design) == 3
    assert replaced.gains.roll_rad == _awkward_gains(3.0).gains.roll_rad  # the fresh design replaced it


def test_the_key_follows_the_aircraft_file_and_the_code(counted_design, monkeypatch, tmp_path):
    aircraft = tmp_path / "aircraft" / "towplane"
    aircraft.mkdir(parents=True)
    (aircraft / "towplane.xml").write_text("<fdm_config/>")
    monkeypatch.setattr(design_cache, "default_aircraft_dir", lambda: tmp_path / "aircraft")
    arguments = design_cache.design_arguments()
    before = design_cache.design_key(arguments)
    (aircraft / "towplane.xml").write_text("<fdm_config name='changed'/>")
    assert design_cache.design_key(arguments) != before
    monkeypatch.setattr(design_cache, "_code_digest", lambda: "another version of the code")
    assert len({before, design_cache.design_key(arguments)}) == 2


def test_an_unwritable_cache_still_flies(counted_design, monkeypatch, tmp_path):
    blocked = tmp_path / "file"
    blocked.write_text("not a folder")
    monkeypatch.setenv(design_cache.CACHE_DIRECTORY_ENV, str(blocked))
    gains = design_cache.design_gains_at(BASELINE)
    assert dataclasses.astuple(gains) == dataclasses.astuple(_awkward_gains(1.0))


def test_run_fresh_design_flag_asks_the_cache_for_a_fresh_design(monkeypatch):
    from cosim.app import cli
    from cosim.app.output import JobResult

    monkeypatch.setenv(design_cache.FRESH_DESIGN_ENV, "0")  # restored after the test
    seen = []

    def fake_run_job(scenario, **options):
        seen.append(design_cache.fresh_requested())
        return JobResult({})

    monkeypatch.setattr(cli, "run_job", fake_run_job)
    assert cli.main(["run", "paper_circle", "--quiet"]) == 0
    assert cli.main(["run", "paper_circle", "--quiet", "--fresh-design"]) == 0
    assert seen == [False, True]


def _entry(counted_design) -> design_cache.Path:
    return design_cache.entry_path(counted_design[0])


@pytest.mark.parametrize(
    "corrupt",
    [
        lambda e: e["gains"].update(roll_rad=True),  # a boolean is not a gain
        lambda e: e["gains"].update(roll_rad=float("nan")),  # written as NaN by json
        lambda e: e["gains"].update(pitch="3.5"),
        lambda e: e["gains"].pop("pitch"),
        lambda e: e["aircraft"].update(lift_slope_m2_rad=float("inf")),
        lambda e: e["aircraft"].update(thrust_map=[[0.5, None]]),
        lambda e: e.pop("verdict"),
        lambda e: e["verdict"].update(closed_loop_max_real_s=0.1),  # a stored unstable design
        lambda e: e.update(format=2),
    ],
    ids=["boolean", "nan", "string", "missing", "aircraft-inf", "map-null", "no-verdict", "unstable",
         "old-format"],  # fmt: skip
)
def test_an_invalid_entry_is_removed_and_designed_again(counted_design, corrupt, capsys):
    import json

    first = design_cache.design_gains_at(BASELINE)
    path = _entry(counted_design)
    entry = json.loads(path.read_text())
    corrupt(entry)
    path.write_text(json.dumps(entry))
    again = design_cache.design_gains_at(BASELINE)
    assert len(counted_design) == 2, "the invalid entry must not be flown"
    assert "not valid" in capsys.readouterr().err
    assert again.gains.roll_rad == _awkward_gains(2.0).gains.roll_rad
    assert first.gains.roll_rad == _awkward_gains(1.0).gains.roll_rad
    assert json.loads(path.read_text())["verdict"]["accepted"] is True  # replaced by the new design


def test_a_truncated_entry_is_designed_again(counted_design):
    design_cache.design_gains_at(BASELINE)
    path = _entry(counted_design)
    path.write_text(path.read_text()[:40])
    design_cache.design_gains_at(BASELINE)
    assert len(counted_design) == 2


def test_a_refused_design_raises_and_is_not_cached(monkeypatch, tmp_path):
    monkeypatch.setenv(design_cache.CACHE_DIRECTORY_ENV, str(tmp_path))
    monkeypatch.delenv(design_cache.FRESH_DESIGN_ENV, raising=False)
    refused = DesignVerdict(closed_loop_max_real_s=0.117, open_loop_max_real_s=2.156)

    def design(*args, margins=True, **kwargs):
        refused.require()  # as autopilot_design.design does

    design.__signature__ = inspect.signature(autopilot_design.design)
    monkeypatch.setattr(autopilot_design, "design", design)
    with pytest.raises(DesignRejectedError, match=r"unstable.*\+0\.117.*\+2\.16 /s"):
        design_cache.design_gains_at(BASELINE)
    assert not list(tmp_path.rglob("*.json"))


def test_the_verdict_refuses_an_unstable_or_unphysical_design():
    assert ACCEPTED.accepted and ACCEPTED.message() == ""
    unstable = DesignVerdict(closed_loop_max_real_s=0.0, open_loop_max_real_s=0.003)
    unphysical = DesignVerdict(closed_loop_max_real_s=-0.1, open_loop_max_real_s=0.5)
    assert not unstable.accepted and "closed loop is unstable" in unstable.message()
    assert not unphysical.accepted and "faster than any physical mode" in unphysical.message()
    assert DesignVerdict.from_dict(unphysical.to_dict()) == unphysical
