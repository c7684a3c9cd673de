"""The disk cache of the cable's discretisation (cosim.app.discretisation_cache).

A warm answer must be the cold one bit for bit, without solving an equilibrium; a damaged
entry (not JSON, another key, a NaN radius, an n the request cannot give, an ``auto`` answer
over its tolerance) is reported, removed and solved again, never trusted. Each test has its own
cache folder. A tolerance of 5 % stops ``auto`` at 20 links (at most four equilibria to 40).
"""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from cosim.app import discretisation as discretisation_module
from cosim.app import discretisation_cache
from cosim.app.discretisation import converged_links, estimate_discretisation
from cosim.app.scenario import load_scenario, nominal_orbit

TOLERANCE = 0.05
MAX_LINKS = 1000


def _origin(*keys: str) -> str:
    return ", ".join(keys)


@pytest.fixture
def problem(tmp_path, monkeypatch):
    monkeypatch.setenv("COSIM_CACHE_DIR", str(tmp_path))
    s = load_scenario(None, ["cable.links=20", "cable.lumping=split"])
    orbit = nominal_orbit(s.towplane, s.environment.altitude_m, s.path)
    return s.cable, s.drogue, s.environment.atmosphere, orbit


@pytest.fixture
def solves(monkeypatch) -> list[int]:
    """Counts the equilibria the ladder solves."""
    count = [0]
    original = discretisation_module.nearest_orbit_solution

    def counted(*args, **kwargs):
        count[0] += 1
        return original(*args, **kwargs)

    monkeypatch.setattr(discretisation_module, "nearest_orbit_solution", counted)
    return count


def _auto(problem):
    return converged_links(*problem, TOLERANCE, MAX_LINKS, _origin)


def _auto_entry(problem):
    key = discretisation_cache.discretisation_key(*problem, TOLERANCE, ("auto", MAX_LINKS))
    return discretisation_cache.entry_path(key)


def test_a_warm_answer_is_the_cold_one_bit_for_bit_without_solving(problem, solves):
    cold = _auto(problem)
    assert cold.links == 20 and cold.relative_error_estimate <= TOLERANCE  # the ladder's own answer
    assert solves[0] == 3  # 10, 20 and 40 links
    assert _auto_entry(problem).is_file()
    warm = _auto(problem)
    assert warm == cold and solves[0] == 3
    fixed_cold = estimate_discretisation(*problem, TOLERANCE)
    assert solves[0] == 5  # a fixed n is another request: 20 and 40 links again
    assert estimate_discretisation(*problem, TOLERANCE) == fixed_cold and solves[0] == 5
    assert (fixed_cold.links, fixed_cold.setting) == (20, "fixed")
    # the same equilibrium by two requests (from other starting guesses: to the root finder's last digits)
    assert fixed_cold.drogue_radius_m == pytest.approx(cold.drogue_radius_m, rel=1e-9)


def test_another_tolerance_or_cable_is_another_entry(problem, solves):
    _auto(problem)
    converged_links(*problem, 0.9 * TOLERANCE, MAX_LINKS, _origin)
    assert solves[0] == 6
    cable, drogue, air, orbit = problem
    longer = replace(cable, length_m=cable.length_m + 10.0)
    assert converged_links(longer, drogue, air, orbit, TOLERANCE, MAX_LINKS, _origin) != _auto(problem)
    assert solves[0] == 9


DAMAGE = {
    "not-json": lambda text: text[: len(text) // 2],
    "other-key": lambda text: json.dumps({**json.loads(text), "key": "0" * 64}),
    "nan-radius": lambda text: text.replace('"drogue_radius_m": ', '"drogue_radius_m": NaN, "x": '),
    "null-estimate": lambda text: json.dumps({**json.loads(text), "relative_error_estimate": None}),
    "links-off-the-ladder": lambda text: json.dumps({**json.loads(text), "links": 30}),
    "over-its-tolerance": lambda text: json.dumps({**json.loads(text), "relative_error_estimate": 0.5}),
    "other-lumping": lambda text: json.dumps({**json.loads(text), "lumping": "paper"}),
}


@pytest.mark.parametrize("damage", sorted(DAMAGE))
def test_a_damaged_entry_is_reported_removed_and_solved_again(problem, solves, damage, capsys):
    cold = _auto(problem)
    entry = _auto_entry(problem)
    entry.write_text(DAMAGE[damage](entry.read_text()))
    capsys.readouterr()
    again = _auto(problem)
    assert again == cold and solves[0] == 6  # solved again, the same answer
    err = capsys.readouterr().err
    assert "discretisation: cached entry" in err and "not valid" in err and len(err.splitlines()) == 1
    assert json.loads(entry.read_text())["links"] == cold.links  # rewritten whole


def test_a_cache_folder_that_is_a_file_is_not_used_nor_reported_here(problem, tmp_path, monkeypatch, capsys):
    """The job refuses such a folder in one line naming COSIM_CACHE_DIR (tests/app/test_bad_input.py);
    the discretisation, worked out when the scenario is loaded before that, neither reads nor
    writes it, and says nothing."""
    not_a_folder = tmp_path / "file"
    not_a_folder.write_text("")
    monkeypatch.setenv("COSIM_CACHE_DIR", str(not_a_folder))
    assert _auto(problem).links == 20 and capsys.readouterr().err == ""
    assert not_a_folder.read_text() == ""


def test_a_cache_that_cannot_be_written_is_said_in_one_line_and_the_answer_kept(problem, tmp_path, capsys):
    (tmp_path / "discretisation").write_text("")  # the entries' folder is a file: no entry can be written
    found = _auto(problem)
    assert found.links == 20
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2  # reading the entry fails, then writing it: each said in one line
    assert err[1].startswith("discretisation: cannot write the cache") and err[1].endswith("not cached")
