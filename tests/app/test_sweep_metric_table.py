"""Sweep metrics come from a declared table: an unknown name is refused before any case runs."""

from __future__ import annotations

from pathlib import Path

from cosim.app import cli
from cosim.app.metrics_table import METRICS
from cosim.app.sweep_job import DEFAULT_METRICS


def test_an_unknown_metric_exits_2_naming_it_and_the_known_ones(tmp_path: Path, capsys):
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(
        'scenario = "paper_circle.toml"\nmode = "equilibrium"\nmetrics = ["no_such_metric"]\n'
        '[grid]\n"towplane.airspeed_m_s" = [35.0]\n'
    )
    code = cli.main(["sweep", str(sweep), "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1
    assert "no_such_metric" in err[0] and "known:" in err[0] and "drogue_radius_m" in err[0]
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_every_default_metric_is_declared_with_a_unit():
    for names in DEFAULT_METRICS.values():
        for name in names:
            assert name in METRICS, name
            assert isinstance(METRICS[name].unit, str)


def test_a_metric_is_read_from_its_declared_path():
    from cosim.app.metrics_table import metric_value

    payload = {"limits": {"feasible": False, "max_load_factor": 1.4}, "settled": {"first_drift_m": 0.2}}
    assert metric_value(payload, "feasible", "run") is False
    assert metric_value(payload, "max_load_factor", "run") == 1.4
    assert metric_value(payload, "first_drift_m", "run") == 0.2
    assert metric_value(payload, "settled.first_drift_m", "run") == 0.2  # an explicit payload path
    assert metric_value(payload, "max_load_factor", "plan") is None


def test_the_wind_map_flies_the_tightest_orbit_and_its_metrics_are_declared():
    from cosim.app.sweep_definition import load_sweep

    sweep = load_sweep(Path(__file__).parents[2] / "scenarios" / "sweep_bank_airspeed_run.toml")
    assert len(sweep.cases) == 24 and sweep.orbit_bank_fraction is None
    assert all('towplane.orbit="tightest"' in spec.overrides for spec in sweep.specs(Path("x")))
    for name in sweep.metrics:
        assert name in METRICS and "run" in METRICS[name].paths, name
    units = {name: METRICS[name].unit for name in sweep.metrics}
    assert units["drogue_downwind_m"] == "m" and units["planned_max_bank_deg"] == "deg"


def test_the_optimised_map_flies_the_wind_orbit_from_the_tightest_plain_orbit_on_the_same_grid():
    from cosim.app.scenario import load_scenario
    from cosim.app.sweep_definition import load_sweep

    folder = Path(__file__).parents[2] / "scenarios"
    optimised = load_sweep(folder / "sweep_bank_airspeed_optimised.toml")
    plain = load_sweep(folder / "sweep_bank_airspeed_run.toml")
    assert optimised.grid_keys == plain.grid_keys and len(optimised.cases) == len(plain.cases) == 24
    spec = optimised.specs(Path("x"))[0]
    assert 'towplane.orbit="tightest"' in spec.overrides
    scenario = load_scenario(optimised.scenario, list(spec.overrides))
    assert scenario.path.kind == "wind_orbit" and scenario.towplane.orbit == "tightest"
    for name in optimised.metrics:
        assert name in METRICS and "run" in METRICS[name].paths, name


def test_the_turbulence_sweep_flies_the_forecast_right_with_the_feedback_on_and_off():
    """Issue 22 item 5's sweep: every case's scenario has the steady wind the planner believes
    (the forecast right), a target, von Karman turbulence of its severity and seed, and the
    feedback as its case says; its metrics are declared run metrics."""
    from cosim.app.scenario import load_scenario
    from cosim.app.sweep_definition import load_sweep

    sweep = load_sweep(Path(__file__).parents[2] / "scenarios" / "sweep_turbulence_feedback.toml")
    assert len(sweep.cases) == 12
    seen = set()
    for case, spec in zip(sweep.cases, sweep.specs(Path("x")), strict=True):
        scenario = load_scenario(sweep.scenario, list(spec.overrides))
        assert scenario.data["planning"]["wind"]["table_east_m_s"] == scenario.data["environment"]["wind"][
            "table_east_m_s"] and scenario.data["environment"]["wind"]["scale"] == 1.0  # fmt: skip
        turbulence = scenario.data["environment"]["turbulence"]
        assert turbulence["model"] == "von_karman"
        assert turbulence["seed"] == case["environment.turbulence.seed"]
        assert (scenario.feedback is not None) == case["control.drogue_feedback"]
        assert scenario.drogue_target_m == (30.0, 40.0)
        seen.add((turbulence["severity"], case["control.drogue_feedback"]))
    assert seen == {(s, f) for s in ("light", "moderate") for f in (True, False)}
    for name in sweep.metrics:
        assert name in METRICS and "run" in METRICS[name].paths, name
