"""The engine's range in the towplane limits: it cannot push backwards, and the throttle leads its lags.

* The planning model's idle thrust and thrust lags (``TowplaneModel``) against the JSBSim towplane
  they stand for: the thrust after the throttle is closed, and the lags identified by a throttle
  step (``cosim.flight.design_point.thrust_response``).
* The thrust command T + (t1 + t2) T' + t1 t2 T'' against its definition: fed through the two
  lags (an independent ODE solve), it gives back the wanted thrust.
* A steady straight descent whose thrust required is negative: the analytic T = D - m g sin|gamma|
  and the floor check that flags it.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cosim.physics.atmosphere import GRAVITY_M_S2
from cosim.planning.limits import Limits, TowplaneModel, check_limits, thrust_command


def test_thrust_command_fed_through_the_two_lags_gives_back_the_wanted_thrust():
    t1, t2 = TowplaneModel().thrust_time_constants_s
    period = 32.0
    omega = 2 * math.pi / period

    def wanted(t):
        return 900.0 + 600.0 * np.sin(omega * t) + 250.0 * np.cos(3 * omega * t)

    t = np.linspace(0.0, period, 640, endpoint=False)
    command = thrust_command(t, wanted(t), (t1, t2), periodic=True)
    # the engine: t1 t2 T'' + (t1 + t2) T' + T = T_c, started on the wanted thrust's own state
    rate0 = 600.0 * omega

    def engine(time, y):
        c = np.interp(time % period, t, command, period=period)
        return [y[1], (c - y[0] - (t1 + t2) * y[1]) / (t1 * t2)]

    out = solve_ivp(
        engine, (0.0, period), [wanted(0.0), rate0], t_eval=t, rtol=1e-9, atol=1e-6, max_step=0.02
    )
    # the differences over +-0.25 s are accurate to O(step^2) of the derivatives: a few newtons
    assert np.max(np.abs(out.y[0] - wanted(t))) < 5.0
    # the lead is not negligible: the command differs from the thrust by hundreds of newtons
    assert np.max(np.abs(command - wanted(t))) > 300.0
    # without periodicity: the same 0.25 s differences inside (near the ends those 0.25 s inside)
    open_command = thrust_command(t, wanted(t), (t1, t2))
    inside = (t > 0.3) & (t < period - 0.3)
    assert np.max(np.abs(open_command[inside] - command[inside])) < 1e-6
    # the lead step is the autopilot's own (the command the planner checks is the one it flies)
    from cosim.flight.autopilot_law import LEAD_STEP_S
    from cosim.planning.limits import THRUST_COMMAND_STEP_S

    assert THRUST_COMMAND_STEP_S == LEAD_STEP_S


def test_floor_flags_a_descent_steeper_than_drag_allows():
    model = TowplaneModel()
    speed, gamma = 30.0, math.radians(-8.0)
    t = np.linspace(0.0, 10.0, 51)
    direction = np.array([math.cos(gamma), 0.0, math.sin(gamma)])
    p = speed * t[:, None] * direction + np.array([0.0, 0.0, 2500.0])
    v = np.broadcast_to(speed * direction, p.shape)
    a = np.zeros_like(p)
    limits = Limits(min_thrust=lambda v_, z_, rho_: np.zeros_like(v_), max_climb_rate_m_s=None)
    report = check_limits(t, p, v, a, limits=limits)
    state = report.state
    # straight steady descent: lift m g cos(gamma), thrust D - m g sin|gamma|
    weight = model.mass_kg * GRAVITY_M_S2
    lift = weight * math.cos(gamma)
    drag = model.drag_N(speed, np.full(t.size, lift), state.density_kg_m3)
    expected = drag + weight * math.sin(gamma)
    assert np.all(expected < 0.0)
    np.testing.assert_allclose(state.thrust_required_N, expected, rtol=1e-9)
    floor = report.checks["thrust_min_N"]
    assert not floor.ok
    assert floor.worst_margin == pytest.approx(expected.min(), rel=1e-9)
    # a gentle descent needs thrust and passes
    gentle = math.radians(-2.0)
    direction = np.array([math.cos(gentle), 0.0, math.sin(gentle)])
    p = speed * t[:, None] * direction + np.array([0.0, 0.0, 2500.0])
    v = np.broadcast_to(speed * direction, p.shape)
    assert check_limits(t, p, v, a, limits=limits).checks["thrust_min_N"].ok


@pytest.mark.jsbsim
def test_planning_models_idle_thrust_and_lags_are_the_jsbsim_towplanes(new_towplane):
    from cosim.flight.design_point import thrust_response
    from cosim.flight.frames import N_PER_LBF
    from cosim.flight.trim import initialize_orbit

    model = TowplaneModel()
    towplane = new_towplane()
    # on the wind orbit's circle (178.25 m at 2500 m) with the cable's 232 N pull (49.5 deg below
    # the horizontal, its horizontal part 46.5 deg inward of straight aft; the hitch east of the
    # centre flies north): at 30 m/s the model's lags, faster ones up to 40 m/s (the model is
    # conservative over the band the wind orbits fly)
    down, inward = math.radians(49.53), math.radians(46.46)
    horizontal = np.array([-math.sin(inward), -math.cos(inward), 0.0]) * math.cos(down)
    force = 232.04 * (horizontal + np.array([0.0, 0.0, -math.sin(down)]))
    for airspeed in (30.0, 35.0, 40.0):
        initialize_orbit(towplane, 178.25, airspeed, 2500.0, tow_force_enu_N=force)
        t1, t2 = sorted(thrust_response(towplane))
        if airspeed == 30.0:
            assert t1 == pytest.approx(model.thrust_time_constants_s[0], rel=0.15)
            assert t2 == pytest.approx(model.thrust_time_constants_s[1], rel=0.15)
        else:
            assert t1 + t2 < sum(model.thrust_time_constants_s)
    # throttle closed from the trim: the thrust falls to idle within a few seconds
    initialize_orbit(towplane, math.inf, 35.0, 2500.0)
    controls = towplane.controls
    closed = replace(controls, throttle=0.0)
    for _ in range(int(8.0 / towplane.dt_s)):
        towplane.set_controls(closed)
        towplane.run()
    idle = towplane.fdm["propulsion/engine/thrust-lbs"] * N_PER_LBF
    assert idle == pytest.approx(model.idle_thrust_N, abs=30.0)
