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


def test_the_climb_limit_leaves_the_altitude_loop_its_authority_until_the_climb_rate_nears_it():
    """The altitude loop's offset while its virtual climb-rate command is clipped (issue 20).

    A design at 45 m/s has k_h = 0.0093 rad/m and k_hdot = 0.0002 rad s/m: the virtual command
    hdot_ref - (k_h / k_hdot) e reaches the 5 m/s limit at 0.1 m of altitude error. In a
    quasi-steady climb a pitch offset d theta changes the climb rate by about V d theta, so the
    offset may ask for at most the climb rate left below the limit, and otherwise is the
    unconstrained PD's.
    """
    from cosim.flight.autopilot_law import climb_limited_offset

    kp, kd, speed, limit = 0.0093, 0.0002, 45.0, 5.0

    def offset(e, hvz):
        climb_raw = -kp / kd * e
        command = min(max(climb_raw, -limit), limit)
        free = -(kp * e + kd * hvz)
        return free, climb_limited_offset(free, -kd * (hvz - command), command - hvz, kd, speed, command > 0)

    # 8 m low and level: the PD asks for 0.074 rad (3.3 m/s of climb at 45 m/s, inside the limit)
    free, got = offset(-8.0, 0.0)
    assert got == free and speed * got < limit  # not 0.06 deg (k_hdot * 5 m/s)
    # climbing at 4.9 m/s: only the 0.1 m/s left below the limit
    free, got = offset(-8.0, 4.9)
    assert got < free and speed * got == pytest.approx(0.1)
    # beyond the limit: the climb-rate loop on the limit, k_hdot (limit - hdot) < 0, as before
    assert offset(-8.0, 6.0)[1] == pytest.approx(-kd * 1.0)
    # and the same, mirrored, below the descent limit
    free, got = offset(8.0, 0.0)
    assert got == free
    free, got = offset(8.0, -4.9)
    assert got > free and speed * got == pytest.approx(-0.1)
    # continuous at the clip: 0.1 m of error, the virtual command just at the limit
    e = -limit * kd / kp
    free, got = offset(e * (1 + 1e-9), 1.0)
    assert got == pytest.approx(free, rel=1e-6) and got == pytest.approx(kd * (limit - 1.0), rel=1e-6)
