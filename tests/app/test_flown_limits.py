"""The flight's own limit check (``flown_limits`` in summary.json, ``flown_within_limits`` in a sweep).

A towplane log on a circle whose altitude swings as z0 + A sin(w t): its largest climb or sink
rate is A w (analytic), and the check calls the flight within its limits only if the bank, the
airspeed band and that climb rate are each inside theirs. Found by the optimised wind orbit stopped
at 25 SLSQP iterations: flown with 5.33 m/s of climb against the 5 m/s limit, the check (bank and
airspeed only) said ``within``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.app.run_report import flown_limits
from cosim.coupling.metrics import run_metrics
from cosim.coupling.runlog import COLUMN_INDEX, RunLog
from cosim.coupling.settings import TowplaneConfig

RADIUS, SPEED, BANK_DEG = 178.25, 35.0, 35.0
AMPLITUDE_M, PERIOD_S = 40.0, 32.0  # the climb rate peaks at A w = 7.85 m/s


def helix_log() -> RunLog:
    """A towplane circling at 35 m/s and 35 deg of bank, its altitude swinging 40 m once a period."""
    t = np.arange(0.0, 3 * PERIOD_S, 0.01)
    w = 2 * math.pi / PERIOD_S
    log = RunLog(5, capacity=t.size)
    for time_s in t:
        row = log.next_row()
        row[:] = 0.0
        row[COLUMN_INDEX["t_s"]] = time_s
        x, y = RADIUS * math.cos(w * time_s), RADIUS * math.sin(w * time_s)
        for name, value in (("hitch_x_m", x), ("hitch_y_m", y), ("drogue_x_m", 0.1 * x),
                            ("drogue_y_m", 0.1 * y), ("drogue_z_m", 2000.0)):  # fmt: skip
            row[COLUMN_INDEX[name]] = value
        row[COLUMN_INDEX["vz_m_s"]] = AMPLITUDE_M * w * math.cos(w * time_s)
        row[COLUMN_INDEX["bank_deg"]] = BANK_DEG
        row[COLUMN_INDEX["airspeed_m_s"]] = SPEED
        row[COLUMN_INDEX["tension_top_N"]] = 240.0
    return log


def test_the_largest_climb_rate_of_a_swinging_orbit_is_its_amplitude_times_its_rate():
    metrics = run_metrics(helix_log())
    peak = AMPLITUDE_M * 2 * math.pi / PERIOD_S
    assert metrics["max_climb_rate_m_s"] == pytest.approx(peak, rel=1e-9)


@pytest.mark.parametrize(("limit", "within"), [(8.0, True), (7.5, False)])
def test_a_flight_over_its_climb_rate_limit_is_not_within_its_limits(limit, within):
    towplane = TowplaneConfig(max_bank_rad=math.radians(45.0), min_airspeed_m_s=28.0, max_airspeed_m_s=60.0,
                              max_climb_rate_m_s=limit)  # fmt: skip
    report = flown_limits(run_metrics(helix_log()), towplane)
    assert report["max_bank_deg"] < 45.0 and 28.0 < report["airspeed_range_m_s"][0]  # both inside
    assert report["max_climb_rate_limit_m_s"] == limit
    assert report["within"] is within


def test_an_unknown_climb_rate_is_not_within():
    towplane = TowplaneConfig()
    metrics = {"max_bank_deg": 10.0, "min_airspeed_m_s": towplane.min_airspeed_m_s + 1.0,
               "max_airspeed_m_s": towplane.min_airspeed_m_s + 2.0}  # fmt: skip
    assert flown_limits(metrics, towplane)["within"] is False
    assert flown_limits({**metrics, "max_climb_rate_m_s": 0.5}, towplane)["within"] is True
