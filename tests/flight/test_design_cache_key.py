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
