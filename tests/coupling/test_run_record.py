"""Run-record metrics and the golden comparison helper, against analytic data."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.coupling.compare import Tolerance, compare_tables
from cosim.coupling.metrics import fit_circle, revolution_window, run_metrics
from cosim.coupling.runlog import COLUMN_INDEX, RunLog, read_table, write_table


def test_circle_fit_exact_points():
    theta = np.linspace(0.3, 2.0, 40)  # a 100 deg arc only: the fit must not need a full circle
    fit = fit_circle(3.0 + 7.5 * np.cos(theta), -4.0 + 7.5 * np.sin(theta))
    assert fit.radius_m == pytest.approx(7.5, abs=1e-9)
    assert fit.center_m == pytest.approx((3.0, -4.0), abs=1e-9)
    assert fit.rms_m < 1e-9


def test_circle_fit_with_noise_is_unbiased_to_the_expected_precision():
    # Isotropic noise sigma on N points of a full circle: the radius and centre estimates have a
    # standard error of about sigma / sqrt(N) and sigma * sqrt(2 / N).
    rng = np.random.default_rng(7)
    n, sigma, radius = 2000, 0.2, 10.0
    theta = rng.uniform(0, 2 * math.pi, n)
    x = 120.0 + radius * np.cos(theta) + sigma * rng.standard_normal(n)
    y = -35.0 + radius * np.sin(theta) + sigma * rng.standard_normal(n)
    fit = fit_circle(x, y)
    assert abs(fit.radius_m - radius) < 4 * sigma / math.sqrt(n)
    assert abs(fit.center_m[0] - 120.0) < 4 * sigma * math.sqrt(2 / n)
    assert abs(fit.center_m[1] + 35.0) < 4 * sigma * math.sqrt(2 / n)
    assert fit.rms_m == pytest.approx(sigma, rel=0.1)


def test_revolution_window_takes_the_last_whole_turns():
    period = 32.0
    t = np.arange(0.0, 5.5 * period, 0.1)
    x, y = 50 * np.cos(2 * math.pi * t / period), 50 * np.sin(2 * math.pi * t / period)
    mask, revs = revolution_window(t, x, y, max_revolutions=3)
    assert revs == 3
    assert t[mask][-1] == t[-1]
    assert t[mask][0] == pytest.approx(t[-1] - 3 * period, abs=0.11)
    mask, revs = revolution_window(t, x, y, settle_s=4.0 * period, max_revolutions=3)
    assert revs == 1  # only 1.5 turns after settling
    mask, revs = revolution_window(t[:100], x[:100], y[:100])
    assert revs == 0 and mask.all()  # less than one turn: everything, flagged


def _synthetic_log(duration_s: float = 200.0, dt: float = 0.1) -> RunLog:
    """A towplane and drogue on exact circles; the drogue altitude oscillates by +-1.5 m."""
    log = RunLog(links=2, capacity=4)  # small capacity: exercises the buffer growth
    w = 2 * math.pi / 32.0
    for t in np.arange(0.0, duration_s + dt / 2, dt):
        row = log.next_row()
        row[COLUMN_INDEX["t_s"]] = t
        row[COLUMN_INDEX["hitch_x_m"]] = 178.0 * math.cos(w * t)
        row[COLUMN_INDEX["hitch_y_m"]] = 178.0 * math.sin(w * t)
        row[COLUMN_INDEX["drogue_x_m"]] = 20.0 + 10.0 * math.cos(w * t - 1.0)
        row[COLUMN_INDEX["drogue_y_m"]] = 5.0 + 10.0 * math.sin(w * t - 1.0)
        row[COLUMN_INDEX["drogue_z_m"]] = 300.0 + 1.5 * math.sin(w * t)
        row[COLUMN_INDEX["bank_deg"]] = -35.0 + math.sin(t)
        row[COLUMN_INDEX["airspeed_m_s"]] = 35.0 + 2.0 * math.cos(w * t)
        row[COLUMN_INDEX["tension_top_N"]] = 230.0 + 3.0 * math.sin(w * t)
    return log


def test_run_metrics_on_analytic_circles():
    log = _synthetic_log()
    m = run_metrics(log, wall_time_s=2.0)
    assert m["revolutions"] == 3
    assert m["drogue_radius_m"] == pytest.approx(10.0, abs=1e-9)
    assert m["drogue_center_m"] == pytest.approx([20.0, 5.0], abs=1e-9)
    assert m["drogue_altitude_excursion_m"] == pytest.approx(3.0, abs=1e-3)  # peak to peak of +-1.5
    assert m["max_bank_deg"] == pytest.approx(36.0, abs=1e-3)
    assert m["min_airspeed_m_s"] == pytest.approx(33.0, abs=1e-3)
    assert m["max_airspeed_m_s"] == pytest.approx(37.0, abs=1e-3)
    assert m["max_tension_N"] == pytest.approx(233.0, abs=1e-3)
    assert m["realtime_factor"] == pytest.approx(100.0)


def test_csv_round_trip_is_exact(tmp_path):
    log = _synthetic_log(20.0)
    path = log.write_timeseries(tmp_path / "timeseries.csv")
    back = read_table(path)
    for name, column in log.table().items():
        np.testing.assert_array_equal(back[name], column)
    assert "tension_top_N" in path.read_text().splitlines()[0]


def _table(t, **cols):
    return {"t_s": t, **cols}


def test_compare_reports_the_column_and_time_of_the_largest_difference():
    t = np.arange(0.0, 10.0, 0.1)
    ref = _table(t, a=np.sin(t), b=100 + t, c=np.cos(t))
    cand = {k: v.copy() for k, v in ref.items()}
    cand["a"] += 1e-4  # everywhere, inside its tolerance
    cand["b"][37] += 0.5  # one spike at t = 3.7 s in b
    cand["c"][80] += 0.02  # a smaller spike in c, relative to c's tolerance
    result = compare_tables(ref, cand, {"a": 1e-3, "b": Tolerance(0.01, 1e-3), "c": 0.1})
    assert not result.passed
    assert result.worst.column == "b"
    assert result.worst.time_s == pytest.approx(3.7)
    assert result.worst.max_difference == pytest.approx(0.5)
    assert result.worst.ratio == pytest.approx(0.5 / (0.01 + 1e-3 * 103.7))
    assert result.columns["a"].ratio == pytest.approx(0.1, rel=1e-6)
    assert result.columns["c"].time_s == pytest.approx(8.0)
    assert "b" in result.report() and "3.700" in result.report()
    ok = compare_tables(ref, cand, {"a": 1e-3, "c": 0.1})
    assert ok.passed and ok.worst.column == "c"


def test_compare_interpolates_other_rates_and_flags_missing_and_nan():
    t_ref = np.arange(0.0, 10.0, 0.5)
    t_can = np.arange(0.0, 10.0, 0.1)
    ref = _table(t_ref, a=2 * t_ref)
    cand = _table(t_can, a=2 * t_can)
    assert compare_tables(ref, cand, {"a": 1e-9}).passed  # linear data interpolates exactly
    missing = compare_tables(ref, cand, {"a": 1e-9, "z": 1.0})
    assert not missing.passed and missing.missing == ["z"]
    cand["a"][50] = np.nan
    bad = compare_tables(ref, cand, {"a": 1.0})
    assert not bad.passed and math.isinf(bad.worst.max_difference)
    assert bad.worst.time_s == pytest.approx(5.0)


def test_write_table_and_compare_files(tmp_path):
    t = np.linspace(0, 1, 11)
    write_table(tmp_path / "g.csv", _table(t, a=t**2))
    assert compare_tables(read_table(tmp_path / "g.csv"), _table(t, a=t**2), {"a": 0.0}).passed
