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


def test_the_trade_off_sweep_plans_seven_limit_pairs_at_three_wind_scales():
    """Issue 23 item 2's sweep: the bank limit at 5 m/s of climb and the climb limit at 45 deg, each
    at 0.25, 0.5 and 1 x the light wind, planned (no flight) with the shipped orbit's margins; its
    metrics are plan metrics or limit checks of the plan's payload."""
    import math

    from cosim.app.scenario import load_scenario
    from cosim.app.sweep_definition import load_sweep
    from cosim.planning.planner import MARGIN_SCALES

    sweep = load_sweep(Path(__file__).parents[2] / "scenarios" / "sweep_wind_tradeoff.toml")
    assert sweep.mode == "plan"
    seen = set()
    for spec in sweep.specs(Path("x")):
        scenario = load_scenario(sweep.scenario, list(spec.overrides))
        path = scenario.data["path"]
        assert path["kind"] == "wind_orbit" and path["iterations"] == 60
        assert path["bank_margin_deg"] == 2.0 and path["thrust_margin"] == 0.2
        tp = scenario.towplane
        seen.add((round(math.degrees(tp.max_bank_rad), 6), tp.max_climb_rate_m_s,
                  scenario.data["environment"]["wind"]["scale"]))  # fmt: skip
    pairs = {(b, 5.0) for b in (35.0, 40.0, 45.0, 50.0, 60.0)} | {(45.0, 2.0), (45.0, 10.0)}
    assert seen == {(b, c, s) for b, c in pairs for s in (0.25, 0.5, 1.0)}
    for name in sweep.metrics:
        if "." in name:
            head, check, field = name.split(".")
            assert head == "limits" and check in MARGIN_SCALES and field == "worst_value", name
        else:
            assert name in METRICS and "plan" in METRICS[name].paths, name


def test_a_list_of_names_is_one_cell_and_other_tables_are_none():
    from cosim.app.metrics_table import metric_value

    payload = {"active_limits": ["bank_deg", "climb_rate_m_s"], "polar": {"radius_m": [1.0, 2.0]}}
    assert metric_value(payload, "active_limits", "plan") == "bank_deg climb_rate_m_s"
    assert metric_value({"active_limits": []}, "active_limits", "plan") == ""
    assert metric_value(payload, "polar.radius_m", "plan") is None


def test_the_trade_off_figure_is_drawn_from_the_sweep_folder(tmp_path: Path):
    """scripts/wind_tradeoff.py --from-sweep: 45 deg / 5 m/s is a point of both curves, a case not
    ``ok`` is left out, and the table and figure are written."""
    import csv
    import importlib.util

    file = Path(__file__).parents[2] / "scripts" / "wind_tradeoff.py"
    spec = importlib.util.spec_from_file_location("wind_tradeoff_script", file)
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    columns = ["case_id", "towplane.max_bank_deg", "towplane.max_climb_rate_m_s", "environment.wind.scale",
               "status", "error", "elapsed_s", "feasible", "excursion_m", "start_excursion_m", "reduction",
               "active_limits", "circle_deviation_rms_m", "start_circle_deviation_rms_m",
               "optimiser_iterations", "limits.bank_deg.worst_value", "limits.airspeed_min_m_s.worst_value",
               "limits.climb_rate_m_s.worst_value"]  # fmt: skip
    values = {"elapsed_s": 60.0, "feasible": True, "excursion_m": 150.0, "start_excursion_m": 230.0,
              "reduction": 0.35, "active_limits": "bank_deg", "circle_deviation_rms_m": 50.0,
              "start_circle_deviation_rms_m": 80.0, "optimiser_iterations": 40,
              "limits.bank_deg.worst_value": 43.0, "limits.airspeed_min_m_s.worst_value": 30.0,
              "limits.climb_rate_m_s.worst_value": 4.5, "error": ""}  # fmt: skip
    with open(tmp_path / "results.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns)
        writer.writeheader()
        cases = [(45.0, 5.0, "ok"), (35.0, 5.0, "ok"), (45.0, 2.0, "error")]
        for k, (bank, climb, status) in enumerate(cases):
            writer.writerow({**values, "case_id": f"c{k}", "towplane.max_bank_deg": bank,
                             "towplane.max_climb_rate_m_s": climb, "environment.wind.scale": 0.5,
                             "status": status})  # fmt: skip
    rows = script.rows_from_sweep(tmp_path)
    assert sorted((r["sweep"], r["bank_limit_deg"], r["climb_limit_m_s"]) for r in rows) == [
        ("bank", 35.0, 5.0), ("bank", 45.0, 5.0), ("climb", 45.0, 5.0)]  # fmt: skip
    assert all(r["plain_excursion_m"] == 230.0 and r["feasible"] is True for r in rows)
    script.write_tradeoff(rows, tmp_path / "out")
    assert (tmp_path / "out" / "tradeoff.png").stat().st_size > 10_000
    assert len((tmp_path / "out" / "tradeoff.csv").read_text().splitlines()) == 4
