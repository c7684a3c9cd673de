"""The compiled autopilot law against its reference (the same source run as plain Python).

The paper orbit (orbit mode) and the band-limited transition's plan (path mode) are flown with
the compiled law; at every frame the reference law is run on a copy of the buffer as it was
before the compiled call (the same inputs, reference, tow force and state), and the controls,
reports and updated state must agree to round-off. A second check flies a few seconds with the
reference law itself and compares the flown controls with the compiled flight's.
"""

from __future__ import annotations

import numpy as np
import pytest

from cosim.app.run_job import build_simulation, choose_plan
from cosim.app.scenario import load_scenario
from cosim.flight import autopilot_law as L


def _shadowed(scenario_name: str | None, seconds: float):
    scenario = load_scenario(scenario_name)
    co, _ = build_simulation(scenario, choose_plan(scenario), host="jsbsim")
    autopilot = co.host.autopilot
    compiled = autopilot._law
    worst = {"outputs": 0.0, "state": 0.0, "frames": 0}

    def update(buf, time_s, mode):
        before = buf.copy()
        dt = compiled.update(buf, time_s, mode)
        assert L.REFERENCE.update(before, time_s, mode) == dt
        for name, part in (("outputs", L.OUTPUTS), ("state", L.STATE)):
            a, b = buf[part], before[part]
            scale = np.maximum(1.0, np.abs(b))
            worst[name] = max(worst[name], float(np.nanmax(np.abs(a - b) / scale)))
        worst["frames"] += 1
        return dt

    autopilot._law = type(compiled)(**{**vars(compiled), "update": update})
    result = co.run(seconds)
    assert result.status == "completed", result.message
    return worst, co


@pytest.mark.parametrize("scenario", [None, "fig8_band_limited_transition"])
def test_compiled_law_equals_reference_frame_by_frame(scenario):
    worst, co = _shadowed(scenario, 5.0)
    assert worst["frames"] == 600
    assert worst["outputs"] < 1e-12
    assert worst["state"] < 1e-12
    assert co.host.autopilot._mode == ("orbit" if scenario is None else "path")


def test_a_flight_on_the_reference_law_flies_the_same_controls():
    scenario = load_scenario("paper_circle", ["simulation.duration_s=2"])
    controls = []
    for law in ("compiled", "reference"):
        co, _ = build_simulation(scenario, choose_plan(scenario), host="jsbsim")
        co.frames = "reference"  # every frame through update_values (the compiled frames: test_frame_kernel)
        autopilot = co.host.autopilot
        if law == "reference":
            autopilot._law = L.REFERENCE
        record = []
        update = autopilot.update_values

        def recording(time_s, update=update, record=record):
            values = update(time_s)
            record.append(values)
            return values

        autopilot.update_values = recording
        co.host._update = recording
        assert co.run(2.0).status == "completed"
        controls.append(np.array(record))
    assert controls[0].shape == (240, 4)
    np.testing.assert_allclose(controls[0], controls[1], rtol=0, atol=1e-9)
