"""Each part of the autopilot design cache's key matters on its own (issue 24, item 9).

Every part is changed alone, the others held: the arguments, the aircraft's files, the code, the
package versions and the entry's format. A key that lost any part would fail one case here.
"""

from __future__ import annotations

import pytest

from cosim.flight import design_cache
from cosim.physics import storage


@pytest.fixture
def held(monkeypatch, tmp_path):
    """The key's parts held fixed (the aircraft a file of the test's own); returns the key function."""
    aircraft = tmp_path / "aircraft" / "towplane"
    aircraft.mkdir(parents=True)
    (aircraft / "towplane.xml").write_text("<fdm_config/>")
    monkeypatch.setattr(design_cache, "default_aircraft_dir", lambda: tmp_path / "aircraft")
    monkeypatch.setattr(design_cache, "_code_digest", lambda: "code")
    monkeypatch.setattr(design_cache, "_versions", lambda: {"jsbsim": "1"})
    arguments = design_cache.design_arguments()
    return lambda **changes: design_cache.design_key({**arguments, **changes})


def test_the_arguments_matter(held):
    assert held() != held(airspeed_m_s=design_cache.design_arguments()["airspeed_m_s"] + 1e-9)


def test_the_aircraft_files_matter(held, tmp_path):
    before = held()
    (tmp_path / "aircraft" / "towplane" / "engine.xml").write_text("<engine/>")
    assert held() != before


@pytest.mark.parametrize(
    ("name", "value"),
    [("_code_digest", lambda: "edited code"), ("_versions", lambda: {"jsbsim": "2"}), ("FORMAT_VERSION", -1)],
)
def test_the_code_the_versions_and_the_format_each_matter(held, monkeypatch, name, value):
    before = held()
    monkeypatch.setattr(design_cache, name, value)
    assert held() != before


def test_the_code_digest_covers_the_design_and_the_atmosphere():
    covered = {p for pattern in design_cache._SOURCE_GLOBS for p in storage.PACKAGE_ROOT.glob(pattern)}
    for module in ("flight/autopilot_design.py", "flight/trim.py", "flight/linearization.py",
                   "physics/atmosphere.py"):  # fmt: skip
        assert storage.PACKAGE_ROOT / module in covered
    assert set(design_cache._versions()) == {"jsbsim", "control", "numpy", "scipy"}


def test_an_entry_stored_under_another_key_is_not_used(monkeypatch, tmp_path, capsys):
    """An entry is used only under the key it claims: one copied to another design's name is redesigned."""
    import dataclasses
    import inspect

    from test_design_cache import ACCEPTED, _awkward_gains

    from cosim.flight import autopilot_design
    from cosim.flight.design_point import BASELINE

    monkeypatch.setenv(design_cache.CACHE_DIRECTORY_ENV, str(tmp_path))
    monkeypatch.delenv(design_cache.FRESH_DESIGN_ENV, raising=False)
    calls = []

    def design(*args, margins=True, **kwargs):
        calls.append(1)
        return _awkward_gains(float(len(calls))), ACCEPTED

    design.__signature__ = inspect.signature(autopilot_design.design)
    monkeypatch.setattr(autopilot_design, "design", design)
    design_cache.design_gains_at(BASELINE)
    other = dataclasses.replace(BASELINE, airspeed_m_s=BASELINE.airspeed_m_s + 1.0)
    source = next(tmp_path.rglob("*.json"))
    target = design_cache.entry_path(design_cache.design_arguments(
        "towplane", other.radius_m, other.airspeed_m_s, other.altitude_m, other.tow_tension_N,
        other.tow_depression_rad, other.tow_inward_rad, 1.0 / 120.0))  # fmt: skip
    target.write_text(source.read_text())  # another design's gains under this design's name
    design_cache.design_gains_at(other)
    assert len(calls) == 2 and "claims another key" in capsys.readouterr().err
