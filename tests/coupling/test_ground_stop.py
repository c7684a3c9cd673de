"""The coupling loop's own ground stop, against the kinematics of a cable lowered vertically.

A 50 m cable hangs straight below a tow point that descends at a constant 1 m/s in calm air (and
drifts east at 1 cm/s, so that the telemetry's coordinated-flight bank is defined). The cable stays
straight and all but vertical (gravity and the drag of the descent are collinear with it, and that
drag is far below the weight, so it stays taut), so the drogue sits one cable length below the tow
point: with the tow point starting at 60 m the drogue reaches the
ground at t = 10 s, and the tow point at t = 60 s. The loop must stop at the first recorded sample
at or after the drogue's touch-down, say why, and keep everything recorded up to it.
"""

from __future__ import annotations

import numpy as np
import pytest

from cosim.coupling.hosts import TrajectoryHost
from cosim.coupling.loop import CoSimulation
from cosim.coupling.status import RunStatus
from cosim.physics.cable import CableModel, CableParameters, DrogueParameters, straight_hanging_state

LENGTH_M = 50.0
START_ALTITUDE_M = 60.0
SINK_RATE_M_S = 1.0
DRIFT_M_S = 0.01
DT_S = 1.0 / 120.0
OUTPUT_DT_S = 0.1


def _descending(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.atleast_1d(np.asarray(t, dtype=float))
    position = np.zeros((t.size, 3))
    position[:, 0] = DRIFT_M_S * t
    position[:, 2] = START_ALTITUDE_M - SINK_RATE_M_S * t
    velocity = np.zeros((t.size, 3))
    velocity[:, 0] = DRIFT_M_S
    velocity[:, 2] = -SINK_RATE_M_S
    return position, velocity, np.zeros((t.size, 3))


@pytest.fixture(scope="module")
def lowered_run():
    cable = CableParameters(length_m=LENGTH_M, links=5)
    model = CableModel(cable, DrogueParameters())
    host = TrajectoryHost(_descending, DT_S)
    simulation = CoSimulation(host, model, output_dt_s=OUTPUT_DT_S, shape_dt_s=1.0)
    q, v = straight_hanging_state(host.position_m, cable)
    v[:] = host.velocity_m_s  # the whole cable already moving with the tow point
    simulation.initialize(q, v)
    return simulation.run(30.0)


def test_the_loop_stops_when_the_drogue_reaches_the_ground(lowered_run):
    assert lowered_run.status == RunStatus.GROUND
    assert "drogue" in lowered_run.message
    touch_down_s = (START_ALTITUDE_M - LENGTH_M) / SINK_RATE_M_S
    t = lowered_run.log.column("t_s")
    # the check runs at every recorded sample: the stop is the first sample at or after touch-down
    assert touch_down_s - DT_S <= t[-1] <= touch_down_s + OUTPUT_DT_S + DT_S
    assert lowered_run.steps * DT_S == pytest.approx(t[-1], abs=1e-9)


def test_the_stopped_run_keeps_its_record_and_the_drogue_hung_one_length_below(lowered_run):
    t = lowered_run.log.column("t_s")
    # every sample from the start to the stop is there, one per output interval
    assert t[0] == pytest.approx(0.0, abs=1e-12)
    assert np.allclose(np.diff(t), OUTPUT_DT_S, atol=1e-9)
    tow = np.column_stack([lowered_run.log.column(f"hitch_{a}_m") for a in "xyz"])
    drogue = np.column_stack([lowered_run.log.column(f"drogue_{a}_m") for a in "xyz"])
    # a straight, all but vertical cable: the drogue one length below the tow point
    assert np.max(np.abs(tow[:, 2] - drogue[:, 2] - LENGTH_M)) < 1e-3
    assert np.max(np.abs(drogue[:, :2] - tow[:, :2])) < 0.05
    # the last sample is the first one at or below the ground
    assert drogue[-1, 2] <= 0.0 < drogue[-2, 2]
    # the tension at the top carries the weight less the drag of the slow descent
    tension = lowered_run.log.column("tension_top_N")
    weight_N = (CableParameters().linear_density_kg_m * LENGTH_M + DrogueParameters().mass_kg) * 9.80665
    assert np.all(tension > 0.9 * weight_N) and np.all(tension < weight_N)
