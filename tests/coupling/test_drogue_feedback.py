"""``[control] drogue_feedback`` (issue 22 item 4): the path's centre corrected from the measured drogue.

The physics check (a short form of the issue's acceptance, prescribed motion): the forecast is the
paper's light wind, the flight meets 1.3 times it veered 15 deg. Open loop, where the drogue
settles is the periodic steady state of the placed path in the *true* wind, solved from scratch
(the cable hanging straight down, spin-up, Newton on X(T) = X0): hundreds of metres off the target.
With the feedback the flown revolution means (the simulation's true drogue) and the controller's
own estimates (from the noisy measurements) converge to the target within a few metres. A loop
with the wrong sign, no integral action or a broken path move fails it.

Then the parts: the quintic blend's speed and acceleration bounds against finite differences,
the boxcar's removal of a periodic motion, and the controller reading only the sensor.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cosim.app import cli
from cosim.app.run_job import choose_plan
from cosim.app.scenario import load_scenario
from cosim.coupling.drogue_feedback import (
    BLEND_PEAK_ACCELERATION,
    BLEND_PEAK_SPEED,
    DrogueFeedback,
    DrogueSensor,
    FeedbackConfig,
    PathOffset,
    window_mean,
)
from cosim.planning.periodic_state import periodic_steady_state

TARGET = np.array([30.0, 40.0])
#: The short form: a 1000 m cable of 10 links, whose lag (measured by scripts/feedback_step_response.py
#: --links 10 --duration-s 300 --set cable.length_m=1000: 47 s, 18 s dead time after the blend's
#: middle) is a quarter of the 2250 m cable's; the internal model set to it, a lead to 35 s, and a
#: faster speed bound.
SHORT = ["cable.links=10", "cable.length_m=1000", "control.feedback_max_speed_m_s=4.0",
         "control.feedback_model_lag_s=47", "control.feedback_model_delay_s=18",
         "control.feedback_response_s=35"]


def test_open_loop_in_the_wrong_wind_settles_hundreds_of_metres_off_by_an_independent_solve():
    scenario = load_scenario("wind_target_feedback", SHORT)
    plan = choose_plan(scenario)
    assert math.hypot(*(plan.target.predicted_mean_m[:2] - TARGET)) < 0.01  # placed for the forecast
    true_wind = scenario.setup.cable_model()  # the flight's air: 1.3 x, veered 15 deg
    state = periodic_steady_state(true_wind, plan.state.orbit, steps_per_period=plan.state.time_s.size,
                                  initial=None)  # fmt: skip
    assert state.converged
    assert math.hypot(*(state.drogue_mean_m[:2] - TARGET)) > 150.0


def test_feedback_brings_the_true_and_the_estimated_revolution_means_onto_the_target(tmp_path, capsys):
    keys = [*SHORT, "simulation.host=prescribed", "simulation.duration_s=600"]
    sets = [a for key in keys for a in ("--set", key)]
    args = ["run", "wind_target_feedback", *sets, "-o", str(tmp_path), "--json"]
    code = cli.main(args)
    out = capsys.readouterr().out
    assert code == 0, out
    payload = json.loads(out)
    target = payload["drogue_target"]
    true_last = target["flown_to_target_per_revolution_m"][-3:]
    assert max(true_last) < 3.0, true_last
    feedback = payload["drogue_feedback"]
    corrections = feedback["corrections"]
    assert corrections[0]["estimated_miss_m"] > 20.0  # the drogue first walks off (the cable's lag)
    assert max(c["estimated_miss_m"] for c in corrections) > 100.0
    assert all(c["estimated_miss_m"] < 3.0 for c in corrections[-3:])
    # the centre moved across the wind's error; every move within the speed bound
    assert math.hypot(*feedback["centre_offset_m"]) > 150.0
    assert feedback["max_added_speed_m_s"] <= 4.0 + 1e-9
    # the tow point followed the moved path (the report measures it against the moved path)
    assert payload["tracking"]["tow_point"]["max_m"] < 1e-6


def test_the_blend_is_c2_and_keeps_its_speed_and_acceleration_bounds():
    offset = PathOffset(40.0)
    offset.add(10.0, (30.0, -40.0))  # a 50 m step
    t = np.linspace(0.0, 60.0, 60001)
    d, v, a = offset.arrays(t)
    h = t[1] - t[0]
    assert np.allclose(np.gradient(d[:, 0], h), v[:, 0], atol=1e-5)
    assert np.allclose(np.gradient(v[:, 1], h), a[:, 1], atol=1e-5)
    speed, accel = np.hypot(v[:, 0], v[:, 1]), np.hypot(a[:, 0], a[:, 1])
    assert speed.max() == pytest.approx(BLEND_PEAK_SPEED * 50.0 / 40.0, rel=1e-6)
    assert accel.max() == pytest.approx(BLEND_PEAK_ACCELERATION * 50.0 / 40.0**2, rel=1e-4)
    assert d[0, 0] == 0.0 and d[-1, 0] == pytest.approx(30.0) and speed[0] == 0.0 and speed[-1] == 0.0


def test_the_boxcar_over_one_period_removes_a_periodic_motion_whatever_the_phase():
    period = 40.187
    t = np.arange(0.0, 200.0, 1.0)  # 1 Hz: not a whole number of samples per period
    x = 7.0 + 50.0 * np.cos(2 * np.pi * t / period + 0.3) + 20.0 * np.sin(4 * np.pi * t / period)
    for end in (60, 101, 199):
        mean = window_mean(t[: end + 1], x[: end + 1, None], period)
        assert mean[0] == pytest.approx(7.0, abs=0.25)  # 70 m of periodic motion, linear interpolation


def test_the_controller_sees_only_the_sensor_and_corrects_towards_the_target():
    truth = {"t": 0.0}
    drogue = np.array([130.0, 40.0, 700.0])  # 100 m east of the target, held still
    sensor = DrogueSensor(lambda: (truth["t"], drogue), noise_m=2.0, seed=3)
    for speed, expected in ((10.0, -100.0), (2.0, -2.0 * 40.0 / BLEND_PEAK_SPEED)):
        config = FeedbackConfig(model_lag_s=0.0, model_delay_s=0.0, max_shift_speed_m_s=speed)
        controller = DrogueFeedback(tuple(TARGET), 40.0, config)
        for k in range(42):
            truth["t"] = float(k)
            controller.measure(sensor())
        assert len(controller.corrections) == 1  # one a revolution, the first after a whole period
        step = controller.corrections[0]["centre_step_m"]
        # west, towards the target, by the whole miss (gain 1) or as far as the speed bound lets it
        assert step[0] == pytest.approx(expected, abs=1.0) and abs(step[1]) < 1.0
