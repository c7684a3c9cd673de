"""The autopilot's throttle lead is the planner's thrust command (issue 24, item 10).

The law leads its thrust feed-forward by the engine's two lags, T + (t1 + t2) T' + t1 t2 T''
(:func:`cosim.flight.autopilot_law.throttle_lead`, central differences over ``LEAD_STEP_S``); the
planner checks the same command against the engine's range (:func:`cosim.planning.limits.
thrust_command`). On a thrust history with real curvature the two agree to round-off, and the
second-derivative term is a large part of the lead, so that leaving it out of either fails here.
"""

from __future__ import annotations

import numpy as np
import pytest

from cosim.flight.autopilot_law import LEAD_STEP_S, throttle_lead
from cosim.planning.limits import TowplaneModel, thrust_command


@pytest.mark.parametrize("lags", [TowplaneModel().thrust_time_constants_s, (1.5, 0.4)])
def test_the_law_s_throttle_lead_is_the_planner_s_thrust_command(lags):
    h = LEAD_STEP_S
    t = np.arange(0.0, 60.0 + h / 2, h)
    period = 20.0
    thrust = 2000.0 + 800.0 * np.sin(2 * np.pi * t / period) + 3.0 * t**2
    t1, t2 = lags
    law = np.array([throttle_lead(thrust[k - 1], thrust[k], thrust[k + 1], h, t1 + t2, t1 * t2)
                    for k in range(1, t.size - 1)])  # fmt: skip
    planned = thrust_command(t, thrust, lags, step_s=h)[1:-1]
    assert np.allclose(law, planned, rtol=1e-12, atol=1e-9)
    # the second-derivative term: t1 t2 T'' of the exact history, a large share of the lead
    w = 2 * np.pi / period
    curvature = -800.0 * w**2 * np.sin(w * t[1:-1]) + 6.0
    rate = 800.0 * w * np.cos(w * t[1:-1]) + 6.0 * t[1:-1]
    first_order = thrust[1:-1] + (t1 + t2) * rate
    second = t1 * t2 * curvature
    assert np.max(np.abs(law - first_order - second)) < 0.02 * np.max(np.abs(second))
    assert np.max(np.abs(second)) > 10.0  # newtons: what leaving it out would lose
