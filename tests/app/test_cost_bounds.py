"""Bounds on every cost (issue 24, item 6), each over-bound input refused within a second, naming the key.

The sweep's size (its cases counted before one is built), its workers (at most the machine's cores
unless forced, never more than its cases), the wind-orbit optimiser's work (estimated like a run's
link-steps). The plan folder's size is bounded before it is read (tests/app/test_plan_folder_and_animate.py).
"""

from __future__ import annotations

import time

import pytest
from refusals import EQ_SWEEP, refused, write_file
from sweep_texts import PLAN_SWEEP

from cosim.app import cli


def test_a_sweep_of_a_million_cases_is_refused_before_one_is_built(tmp_path, capsys):
    keys = ("cable.drag_normal", "cable.drag_tangential", "cable.length_m", "cable.diameter_m",
            "drogue.mass_kg", "drogue.diameter_m", "drogue.drag_coefficient", "towplane.airspeed_m_s",
            "towplane.max_bank_deg")  # fmt: skip
    grid = "".join(f'"{key}" = [1.0, 1.1, 1.2, 1.3]\n' for key in keys)  # 4^10 with path.radius_m's 4
    radius = '"path.radius_m" = [9, 10, 11, 12]\n'
    body = PLAN_SWEEP.replace('"path.radius_m" = [9.0, 10.0, 11.0]\n', grid + radius)
    sweep = write_file(tmp_path / "big.toml", body)
    start = time.monotonic()
    line = refused(["sweep", str(sweep), "-o", str(tmp_path / "out"), "--quiet"], capsys)
    assert time.monotonic() - start < 1.0
    assert "1.05e+06 cases" in line and "path.radius_m (4)" in line
    assert not (tmp_path / "out").exists()


def test_more_workers_than_cores_are_refused_unless_forced(tmp_path, capsys):
    sweep = write_file(tmp_path / "s.toml", EQ_SWEEP)
    args = ["sweep", str(sweep), "-o", str(tmp_path / "out"), "--workers", "10000"]
    line = refused([*args, "--quiet"], capsys)
    assert "--workers 10000" in line and "cores" in line
    code = cli.main([*args, "--force-workers"])
    assert code == 0
    assert "on 1 local worker process(es)" in capsys.readouterr().err  # no more workers than cases


@pytest.mark.parametrize(
    ("sets", "named"),
    [
        (["path.harmonics=32", "path.samples_per_period=4096", "path.iterations=10000"], "path.harmonics"),
        (["path.iterations=10000", "path.samples_per_period=1024"], "path.iterations"),
    ],
    ids=["every-key-at-its-maximum", "many-long-iterations"],
)
def test_a_wind_orbit_optimisation_of_hours_is_refused_before_it_starts(tmp_path, capsys, sets, named):
    args = ["plan", "wind_compensated_orbit", "-o", str(tmp_path / "out")]
    for item in sets:
        args += ["--set", item]
    start = time.monotonic()
    line = refused(args, capsys)
    assert time.monotonic() - start < 5.0
    assert named in line and "link-steps" in line
    assert not (tmp_path / "out").exists()


def test_the_shipped_wind_orbit_is_within_the_optimiser_bound():
    from cosim.app.resources import MAX_OPTIMISER_LINK_STEPS, optimiser_link_steps
    from cosim.app.scenario import load_scenario

    for name in ("wind_compensated_orbit", "fig6_wind_switch"):
        assert 0 < optimiser_link_steps(load_scenario(name)) < MAX_OPTIMISER_LINK_STEPS / 10
    assert optimiser_link_steps(load_scenario("paper_orbit")) == 0  # nothing optimised
