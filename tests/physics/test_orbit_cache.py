"""The disk cache of an orbit's equilibria (cosim.physics.equilibrium.orbit_cache).

A warm solve must give the cold scan's equilibria bit for bit (every node, tension and
eigenvalue), at a small fraction of the recursions; a damaged entry (not JSON, another key, a
drogue radius that is not an equilibrium of the orbit) is reported, removed and scanned again,
never trusted. Each test has its own cache folder, so that what it finds is what it wrote.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from cosim.physics.cable import CableModel, CableParameters, DrogueParameters
from cosim.physics.equilibrium import lumped as lumped_module
from cosim.physics.equilibrium import orbit_cache, solve_orbit

SPEED, RADIUS, ALTITUDE = 35.0, 178.25, 2500.0
#: A short chain: what is cached, read back and refused does not depend on the number of links,
#: and each test scans the orbit cold at least once (801 radii; at 8 links a third of the paper's
#: 20 links' cost).
LINKS = 8


@pytest.fixture
def model(tmp_path, monkeypatch) -> CableModel:
    monkeypatch.setenv("COSIM_CACHE_DIR", str(tmp_path))
    return CableModel(CableParameters(links=LINKS, lumping="paper"), DrogueParameters())


@pytest.fixture
def chains(monkeypatch) -> list[int]:
    """Counts the lumped recursions (from the drogue up) run."""
    count = [0]
    original = lumped_module.LumpedProblem.chain

    def counted(self, *args):
        count[0] += 1
        return original(self, *args)

    monkeypatch.setattr(lumped_module.LumpedProblem, "chain", counted)
    return count


def _entry(model: CableModel):
    key = orbit_cache.orbit_key(model, SPEED / RADIUS, ALTITUDE, RADIUS + model.cable.length_m, 800)
    return orbit_cache.entry_path(key)


def _same(a, b) -> None:
    assert len(a) == len(b) >= 1
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x.positions_m, y.positions_m)
        np.testing.assert_array_equal(x.tensions_N, y.tensions_N)
        np.testing.assert_array_equal(x.eigenvalues, y.eigenvalues)
        assert (x.drogue_radius_m, x.height_m, x.stable) == (y.drogue_radius_m, y.height_m, y.stable)


@pytest.fixture
def stability_solves(monkeypatch) -> list[int]:
    """Counts the eigenvalue problems solved (lumped_stability)."""
    from cosim.physics.equilibrium import orbit as orbit_module

    count = [0]
    original = orbit_module.lumped_stability

    def counted(*args):
        count[0] += 1
        return original(*args)

    monkeypatch.setattr(orbit_module, "lumped_stability", counted)
    return count


def test_a_warm_solve_gives_the_cold_scans_equilibria_bit_for_bit_with_few_recursions(
    model, chains, stability_solves
):
    cold = solve_orbit(model, SPEED, RADIUS, ALTITUDE)
    cold_chains = chains[0]
    assert _entry(model).is_file()
    assert stability_solves[0] == len(cold)
    chains[0] = 0
    warm = solve_orbit(model, SPEED, RADIUS, ALTITUDE)
    warm_chains = chains[0]
    _same(warm, cold)
    assert stability_solves[0] == len(cold)  # the eigenvalues read back, not solved again
    uncached = solve_orbit(model, SPEED, RADIUS, ALTITUDE, cache=False)
    _same(uncached, cold)
    assert stability_solves[0] == 2 * len(cold)
    # the scan: 801 radii, each a drogue-altitude search of a few recursions; warm: one search each
    assert cold_chains > 2000
    assert warm_chains < 20 * len(cold)


def test_another_orbit_is_another_entry(model):
    first = solve_orbit(model, SPEED, RADIUS, ALTITUDE)
    other = solve_orbit(model, SPEED, RADIUS + 20.0, ALTITUDE)
    # a wider towplane orbit at the same speed, a wider drogue circle
    assert other[0].drogue_radius_m > first[0].drogue_radius_m + 0.5
    assert len(list(_entry(model).parent.glob("*.json"))) == 2


@pytest.mark.parametrize(
    "damage",
    [
        lambda data: "{ not json",
        lambda data: json.dumps({**data, "key": "0" * 64}),
        lambda data: json.dumps({**data, "drogue_radii_m": ["ten"]}),
        lambda data: json.dumps({**data, "drogue_radii_m": [r * 1.01 for r in data["drogue_radii_m"]]}),
        lambda data: json.dumps({**data, "eigenvalues": [[[1, "x"], [0, 0]] for _ in data["eigenvalues"]]}),
        lambda data: json.dumps({**data, "eigenvalues": data["eigenvalues"][:-1] + [None]}),
    ],
    ids=["not-json", "other-key", "not-a-number", "not-an-equilibrium", "eigenvalue-not-a-number",
         "eigenvalues-missing-one"],
)
def test_a_damaged_entry_is_reported_removed_and_scanned_again(model, chains, capsys, damage):
    cold = solve_orbit(model, SPEED, RADIUS, ALTITUDE)
    path = _entry(model)
    path.write_text(damage(json.loads(path.read_text())))
    chains[0] = 0
    again = solve_orbit(model, SPEED, RADIUS, ALTITUDE)
    _same(again, cold)
    assert chains[0] > 2000  # scanned again, not rebuilt from the damaged entry
    err = capsys.readouterr().err
    assert "orbit equilibria: cached entry" in err and "not valid" in err
    assert json.loads(path.read_text())["drogue_radii_m"] == [s.drogue_radius_m for s in cold]
