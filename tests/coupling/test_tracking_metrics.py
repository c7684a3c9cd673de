"""What a run reports about its tracking and its drogue circle, on constructed logs with known answers.

- :func:`cosim.coupling.metrics.path_tracking`: a tow point displaced from a circular plan by known
  along-track, cross-track and vertical offsets, and a drogue displaced by a known distance;
- :func:`cosim.coupling.metrics.judge_circle` through :func:`run_metrics`: a settled circle, a
  drifting one, and a drifting drogue's arc (the Figure 7 run's "1155 m radius");
- :class:`cosim.planning.planned_path.PlannedPath`: its plan-folder tables round-trip exactly.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.coupling.metrics import path_tracking, run_metrics
from cosim.coupling.runlog import COLUMN_INDEX, RunLog
from cosim.planning.planned_path import PlannedPath

R_TOW, R_DROGUE, SPEED, Z_TOW, Z_DROGUE = 180.0, 10.0, 35.0, 2500.0, 306.0
OMEGA = SPEED / R_TOW
PERIOD = 2 * math.pi / OMEGA


def circle(radius: float, z: float, t: np.ndarray, phase: float = 0.0):
    """Position, velocity, acceleration on a counter-clockwise circle at the tow point's rate."""
    a = OMEGA * t + phase
    c, s = np.cos(a), np.sin(a)
    p = np.column_stack([radius * c, radius * s, np.full_like(t, z)])
    v = np.column_stack([-radius * OMEGA * s, radius * OMEGA * c, np.zeros_like(t)])
    acc = np.column_stack([-radius * OMEGA**2 * c, -radius * OMEGA**2 * s, np.zeros_like(t)])
    return p, v, acc


def planned_circle(periodic: bool = True) -> PlannedPath:
    t = np.arange(0.0, PERIOD, 0.05) if periodic else np.arange(0.0, 3 * PERIOD, 0.05)
    p, v, a = circle(R_TOW, Z_TOW, t)
    drogue, _, _ = circle(R_DROGUE, Z_DROGUE, t, phase=-0.3)
    force = np.tile([10.0, 0.0, -180.0], (len(t), 1))
    q0 = np.linspace(p[0], drogue[0], 21)
    return PlannedPath(
        time_s=t, tow_position_m=p, tow_velocity_m_s=v, tow_acceleration_m_s2=a, force_on_towplane_N=force,
        top_tension_N=np.full(len(t), 232.0), drogue_m=drogue, initial_positions_m=q0,
        initial_velocities_m_s=np.zeros_like(q0), period_s=PERIOD if periodic else None,
    )  # fmt: skip


def log_of(t: np.ndarray, tow: np.ndarray, tow_v: np.ndarray, drogue: np.ndarray) -> RunLog:
    log = RunLog(20, capacity=len(t))
    for k in range(len(t)):
        row = log.next_row()
        row[:] = 0.0
        row[COLUMN_INDEX["t_s"]] = t[k]
        for i, axis in enumerate("xyz"):
            row[COLUMN_INDEX[f"hitch_{axis}_m"]] = tow[k, i]
            row[COLUMN_INDEX[f"hitch_v{axis}_m_s"]] = tow_v[k, i]
            row[COLUMN_INDEX[f"drogue_{axis}_m"]] = drogue[k, i]
        row[COLUMN_INDEX["tension_top_N"]] = 232.0
    return log


@pytest.mark.parametrize("periodic", [True, False])
def test_path_tracking_splits_the_error_along_across_and_up(periodic):
    """The tow point 0.8 m ahead, 0.5 m left (inside) and 0.3 m high of the plan, at any time;
    the drogue 0.4 m off. A periodic plan is compared over three of its periods."""
    path = planned_circle(periodic)
    t = np.arange(0.0, 3 * PERIOD - 0.2, 0.1)
    p, v, _ = circle(R_TOW, Z_TOW, t)
    forward = v / SPEED
    left = np.column_stack([-forward[:, 1], forward[:, 0], np.zeros_like(t)])
    flown = p + 0.8 * forward + 0.5 * left + np.array([0.0, 0.0, 0.3])
    drogue, _, _ = circle(R_DROGUE, Z_DROGUE, t, phase=-0.3)
    drogue = drogue + np.array([0.0, 0.0, 0.4])
    tracking = path_tracking(log_of(t, flown, v, drogue), path)
    # The offsets are exact in the plan's local axes; the plan is interpolated between 0.05 s
    # samples (quintic Hermite for the tow point, linear for the drogue: 3e-4 m of chord sag).
    assert np.allclose(tracking.along_track_m, 0.8, atol=1e-6)
    assert np.allclose(tracking.cross_track_m, 0.5, atol=1e-6)
    assert np.allclose(tracking.vertical_m, 0.3, atol=1e-9)
    assert np.allclose(tracking.drogue_m, 0.4, atol=1e-3)
    summary = tracking.summary()
    assert summary["tow_point"]["rms_m"] == pytest.approx(math.sqrt(0.8**2 + 0.5**2 + 0.3**2), abs=1e-6)
    assert summary["tow_point"]["cross_track_max_m"] == pytest.approx(0.5, abs=1e-6)
    assert summary["drogue"]["max_m"] == pytest.approx(0.4, abs=1e-3)


def _orbit_log(drogue_of_t) -> RunLog:
    t = np.arange(0.0, 4 * PERIOD, 0.1)
    p, v, _ = circle(R_TOW, Z_TOW, t)
    return log_of(t, p, v, drogue_of_t(t))


def test_a_settled_circle_is_reported_with_its_radius():
    log = _orbit_log(lambda t: circle(R_DROGUE, Z_DROGUE, t)[0])
    m = run_metrics(log)
    assert m["drogue_circle"]["status"] == "settled"
    assert m["drogue_radius_m"] == pytest.approx(R_DROGUE, abs=1e-9)
    assert m["drogue_circle"]["center_drift_m"] < 1e-9


def test_a_drifting_circle_is_not_settled():
    """The drogue's circle moves 0.5 m per revolution: more than 1 % of its radius (0.1 m)."""
    drift = 0.5 / PERIOD
    log = _orbit_log(lambda t: circle(R_DROGUE, Z_DROGUE, t)[0] + np.column_stack([drift * t, 0 * t, 0 * t]))
    m = run_metrics(log)
    circle_report = m["drogue_circle"]
    assert circle_report["status"] == "not_settled"
    assert circle_report["center_drift_m"] == pytest.approx(1.0, abs=0.05)  # two revolutions apart
    assert "drifts" in circle_report["reason"]


def test_a_drogue_blown_along_an_arc_is_a_poor_fit_without_a_radius():
    """A drogue carried downwind and bobbing: its track is an arc of no circle about which it turns.

    A circle fitted to it has a large radius and a small residual; the fit is rejected because the
    drogue does not go round the fitted centre (the Figure 7 run's "1155 m radius")."""
    log = _orbit_log(lambda t: np.column_stack([500.0 + 30.0 * np.sin(OMEGA * t), 1200.0 + 0.0 * t,
                                                Z_DROGUE + 70.0 * np.cos(OMEGA * t)]))  # fmt: skip
    m = run_metrics(log)
    assert m["drogue_circle"]["status"] == "poor_fit"
    assert math.isnan(m["drogue_radius_m"])


def _ellipse(a: float, b: float):
    """A drogue tracing an ellipse of semi-axes a (east) and b (north) once per revolution."""
    w = OMEGA
    return lambda t: np.column_stack([a * np.cos(w * t), b * np.sin(w * t), np.full_like(t, Z_DROGUE)])


def test_an_ellipse_traced_once_per_revolution_is_a_poor_fit_not_a_settled_circle():
    """A 12 x 3 m ellipse repeats exactly every revolution (no drift, no spread), so only the
    fit's residual tells it from a circle: a circle fitted to it has some 8 m of radius and a
    residual of metres."""
    m = run_metrics(_orbit_log(_ellipse(12.0, 3.0)))
    report = m["drogue_circle"]
    assert report["status"] == "poor_fit" and "no circle" in report["reason"]
    assert report["fit_rms_m"] > 0.05 * 8.0 and math.isnan(m["drogue_radius_m"])
    # a nearly round one (10.2 x 9.8 m: 1.4 % of residual) is a settled circle of 10 m
    m = run_metrics(_orbit_log(_ellipse(10.2, 9.8)))
    assert m["drogue_circle"]["status"] == "settled"
    assert m["drogue_radius_m"] == pytest.approx(10.0, abs=0.05)


def test_planned_path_tables_round_trip_exactly():
    path = planned_circle(periodic=True)
    tables = path.tables()
    back = PlannedPath.from_tables(tables["towplane_path"], tables["drogue_path"], tables["initial_cable"],
                                   path.period_s)  # fmt: skip
    names = ("time_s", "tow_position_m", "tow_velocity_m_s", "tow_acceleration_m_s2", "force_on_towplane_N",
             "top_tension_N", "drogue_m", "initial_positions_m", "initial_velocities_m_s")  # fmt: skip
    for name in names:
        assert np.array_equal(getattr(back, name), getattr(path, name)), name
    assert back.links == 20 and back.period_s == path.period_s


def test_mean_offsets_are_along_and_across_the_wind_at_the_drogues_altitude():
    from cosim.coupling.metrics import mean_offsets
    from cosim.physics.atmosphere import WindField

    north = WindField("uniform", north_m_s=5.0)  # blowing towards +y: left of downwind is west (-x)
    offsets = mean_offsets([10.0 + 3.0, 100.0 - 4.0, 500.0], (3.0, -4.0), north)
    assert offsets["downwind_m"] == pytest.approx(100.0)
    assert offsets["crosswind_m"] == pytest.approx(-10.0)
    assert offsets["altitude_m"] == 500.0
    calm = mean_offsets([10.0, 100.0, 500.0], (0.0, 0.0), WindField())  # calm: east is "downwind"
    assert (calm["downwind_m"], calm["crosswind_m"]) == pytest.approx((10.0, 100.0))
