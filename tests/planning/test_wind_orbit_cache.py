"""The wind-orbit cache: a bad entry is never used, each part of the key matters, writes are atomic.

The optimiser and the evaluation of a cached path are replaced by counting stand-ins: what is
tested is the cache's bookkeeping (how many optimisations a sequence of requests costs, and that
a corrupted entry gives the same result as a clean cache), not the optimum itself
(tests/planning/test_wind_orbit.py).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace

import numpy as np
import pytest

from cosim.physics import storage
from cosim.planning import wind_orbit_cache, wind_orbit_plan
from cosim.planning.commands import WindOrbitCommand
from cosim.planning.limits import Limits
from cosim.planning.periodic_state import FourierOrbit

LINKS = 4
HARMONICS = 2


@dataclass
class _State:
    positions_m: np.ndarray
    velocities_m_s: np.ndarray


@dataclass
class _Result:
    orbit: FourierOrbit
    state: _State
    success: bool = True
    message: str = "ok"
    iterations: int = 3
    jacobians: int = 1
    forward_runs: int = 10
    wall_time_s: float = 0.5
    history: list = None


class _Model:
    links = LINKS


def _optimum() -> _Result:
    """What the stand-in optimiser returns: awkward floats that must come back bit for bit."""
    coefficients = np.arange(3.0 * (2 * HARMONICS + 1)).reshape(-1, 3) / 3.0 + 0.1
    state = _State(np.full((LINKS, 3), 1.0 / 3.0), np.full((LINKS, 3), -2.0**-40))
    return _Result(FourierOrbit(0.25, 32.0, coefficients), state, history=[{"excursion_m": 1.5}])


def _nominal() -> wind_orbit_plan.NominalOrbit:
    return wind_orbit_plan.NominalOrbit(_Model, _Model(), 35.0, 178.0, 2500.0, fingerprint={"cable": 1})


@pytest.fixture
def cache(monkeypatch, tmp_path):
    """The cache in a temporary folder; the optimiser and the evaluation counted."""
    monkeypatch.setenv(storage.CACHE_DIRECTORY_ENV, str(tmp_path / "cache"))
    calls = {"optimise": 0, "evaluate": []}
    start = FourierOrbit(0.0, 32.0, np.ones((3, 3)))

    def optimise(*args, **kwargs):
        calls["optimise"] += 1
        return _optimum()

    def evaluate(model, orbit, limits, *, start_state, initial, **facts):
        calls["evaluate"].append((orbit, initial, facts))
        return "evaluated"

    monkeypatch.setattr(wind_orbit_plan, "nominal_start", lambda *a, **k: (start, None, "equilibrium"))
    monkeypatch.setattr(wind_orbit_plan, "optimise_wind_orbit", optimise)
    monkeypatch.setattr(wind_orbit_plan, "evaluate_wind_orbit", evaluate)
    nominal = _nominal()
    command = WindOrbitCommand(harmonics=HARMONICS)

    def request(lines: list[str] | None = None):
        sink = lines if lines is not None else []
        return wind_orbit_plan.optimised_orbit(nominal, command, Limits(), log=sink.append)

    file = wind_orbit_plan.cache_file(nominal, command, Limits(), start)
    return request, calls, file


def test_a_second_request_reads_the_entry_bit_for_bit(cache):
    request, calls, file = cache
    request()
    assert calls["optimise"] == 1 and file.is_file()
    assert request()[0] == "evaluated"
    assert calls["optimise"] == 1
    orbit, (positions, velocities), facts = calls["evaluate"][0]
    clean = _optimum()
    assert np.array_equal(orbit.coefficients_m, clean.orbit.coefficients_m)
    assert np.array_equal(positions, clean.state.positions_m)
    assert np.array_equal(velocities, clean.state.velocities_m_s)
    assert facts["iterations"] == clean.iterations and facts["history"] == clean.history
    assert not list(file.parent.glob("*.tmp"))  # written by rename: no temporary left


def _edit(entry: dict, path: str, value) -> dict:
    """`entry` with the item at the dotted `path` (list indices as digits) replaced or deleted."""
    keys = [int(k) if k.isdigit() else k for k in path.split(".")]
    target = entry
    for k in keys[:-1]:
        target = target[k]
    if value is _DELETE:
        del target[keys[-1]]
    else:
        target[keys[-1]] = value
    return entry


_DELETE = object()
#: Each kind of corruption: a function of the stored text giving the corrupted text.
CORRUPTIONS = {
    "truncated": lambda text: text[: len(text) // 2],
    "empty": lambda text: "",
    "not-json": lambda text: "\x00\xff garbage",
    "not-an-object": lambda text: "[1, 2, 3]",
    "nan-position": lambda text: json.dumps(_edit(json.loads(text), "positions_m.0.1", float("nan"))),
    "inf-coefficient": lambda text: json.dumps(
        _edit(json.loads(text), "orbit.coefficients_m.1.2", float("inf"))
    ),
    "null-velocity": lambda text: json.dumps(_edit(json.loads(text), "velocities_m_s.2.0", None)),
    "boolean-coefficient": lambda text: json.dumps(_edit(json.loads(text), "orbit.coefficients_m.0.0", True)),
    "string-period": lambda text: json.dumps(_edit(json.loads(text), "orbit.period_s", "32")),
    "zero-period": lambda text: json.dumps(_edit(json.loads(text), "orbit.period_s", 0.0)),
    "short-cable-state": lambda text: json.dumps(_edit(json.loads(text), "positions_m.3", _DELETE)),
    "missing-counter": lambda text: json.dumps(_edit(json.loads(text), "iterations", _DELETE)),
    "negative-counter": lambda text: json.dumps(_edit(json.loads(text), "forward_runs", -1)),
    "boolean-counter": lambda text: json.dumps(_edit(json.loads(text), "jacobians", True)),
    "another-key": lambda text: json.dumps(_edit(json.loads(text), "key", "0" * 64)),
    "old-format": lambda text: json.dumps(_edit(json.loads(text), "format", 3)),
    "other-harmonics": lambda text: json.dumps(_edit(json.loads(text), "orbit.harmonics", HARMONICS + 1)),
}


@pytest.mark.parametrize("kind", sorted(CORRUPTIONS))
def test_a_corrupted_entry_is_reported_removed_and_computed_again_like_a_clean_one(cache, kind):
    request, calls, file = cache
    request()
    clean_text = file.read_text()
    file.write_text(CORRUPTIONS[kind](clean_text))
    lines: list[str] = []
    request(lines)
    assert calls["optimise"] == 2 and not calls["evaluate"]  # never used, optimised again
    reports = [line for line in lines if "not valid" in line]
    assert len(reports) == 1 and file.name in reports[0] and "\n" not in reports[0]
    assert json.loads(file.read_text()) == json.loads(clean_text)  # replaced by a clean entry
    request()
    assert calls["optimise"] == 2 and len(calls["evaluate"]) == 1


def test_an_unwritable_cache_is_reported_and_the_optimum_still_returned(cache, monkeypatch, tmp_path):
    request, calls, _ = cache
    blocked = tmp_path / "a-file"
    blocked.write_text("")
    monkeypatch.setenv(storage.CACHE_DIRECTORY_ENV, str(blocked))
    lines: list[str] = []
    result, _ = request(lines)
    assert calls["optimise"] == 1
    assert np.array_equal(result.orbit.coefficients_m, _optimum().orbit.coefficients_m)
    assert any("cannot write the cache" in line for line in lines)


# --------------------------------------------------------------------------- the key, part by part
INPUTS = {"cable": {"links": 20}, "limits": {"max_bank_rad": 0.7}, "thrust": ["a", "b"], "path": {"k": 4},
          "start": [[0.0, 1.0, 2.0]]}  # fmt: skip


@pytest.mark.parametrize("part", sorted(INPUTS))
def test_each_input_of_the_key_matters(part):
    changed = {**INPUTS, part: {"another": "value"}}
    assert wind_orbit_cache.cache_key(changed) != wind_orbit_cache.cache_key(INPUTS)


def test_the_code_the_versions_and_the_format_each_matter(monkeypatch):
    before = wind_orbit_cache.cache_key(INPUTS)
    monkeypatch.setattr(wind_orbit_cache, "source_digest", lambda globs: "edited code")
    code = wind_orbit_cache.cache_key(INPUTS)
    monkeypatch.undo()
    monkeypatch.setattr(wind_orbit_cache, "package_versions", lambda names: {"numpy": "0.0"})
    versions = wind_orbit_cache.cache_key(INPUTS)
    monkeypatch.undo()
    monkeypatch.setattr(wind_orbit_cache, "CACHE_VERSION", wind_orbit_cache.CACHE_VERSION + 1)
    layout = wind_orbit_cache.cache_key(INPUTS)
    assert len({before, code, versions, layout}) == 4


def test_the_key_covers_the_optimiser_the_limits_and_the_cable_sources():
    root = storage.PACKAGE_ROOT
    covered = {p for pattern in wind_orbit_cache.SOURCE_GLOBS for p in root.glob(pattern)}
    for module in ("planning/wind_orbit/optimiser.py", "planning/limits.py", "planning/engine_limits.py",
                   "planning/periodic_state/steady_state.py", "physics/cable/kernels.py"):  # fmt: skip
        assert root / module in covered


def test_the_source_digest_follows_an_edit_of_any_file(monkeypatch, tmp_path):
    package = tmp_path / "pkg"
    (package / "planning" / "deep").mkdir(parents=True)
    (package / "planning" / "deep" / "a.py").write_text("x = 1\n")
    (package / "planning" / "b.py").write_text("y = 2\n")
    monkeypatch.setattr(storage, "PACKAGE_ROOT", package)
    storage.source_digest.cache_clear()
    globs = ("planning/**/*.py",)
    digests = [storage.source_digest(globs)]
    for name, text in (("deep/a.py", "x = 2\n"), ("b.py", "y = 3\n")):
        (package / "planning" / name).write_text(text)
        storage.source_digest.cache_clear()
        digests.append(storage.source_digest(globs))
    storage.source_digest.cache_clear()
    assert len(set(digests)) == 3


def test_the_limits_and_command_enter_the_inputs():
    nominal = _nominal()
    start = FourierOrbit(0.0, 32.0, np.ones((3, 3)))
    command = WindOrbitCommand(harmonics=HARMONICS)

    def key(**changes):
        return wind_orbit_cache.cache_key(wind_orbit_plan.cache_inputs(
            changes.get("nominal", nominal), changes.get("command", command), changes.get("limits", Limits()),
            changes.get("start", start)))  # fmt: skip

    variants = [
        key(),
        key(limits=Limits(max_bank_rad=0.5)),
        key(command=replace(command, iterations=command.iterations + 1)),
        key(nominal=replace(nominal, fingerprint={"cable": 2})),
        key(start=FourierOrbit(0.0, 32.0, 2 * np.ones((3, 3)))),
    ]
    assert len(set(variants)) == len(variants)
