"""Replay verification: the tow-point interpolant and the replay's sensitivity to a wrong plan."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.physics.cable import CableModel, CableParameters, DrogueParameters
from cosim.physics.equilibrium import lumped_from_drogue
from cosim.planning.flatness import HermiteTrajectory, invert
from cosim.planning.paths import Circle
from cosim.planning.replay import replay


def test_hermite_interpolant_is_exact_for_quintics():
    rng = np.random.default_rng(1)
    c = rng.normal(size=(6, 3))
    t = np.linspace(0.0, 3.0, 7)

    def poly(x, d):
        out = np.zeros((x.size, 3))
        for k in range(d, 6):
            out += (math.factorial(k) / math.factorial(k - d)) * np.outer(x ** (k - d), c[k])
        return out

    h = HermiteTrajectory(t, poly(t, 0), poly(t, 1), poly(t, 2))
    x = np.linspace(0.0, 3.0, 101)
    p, v, a = h(x)
    np.testing.assert_allclose(p, poly(x, 0), atol=1e-10)
    np.testing.assert_allclose(v, poly(x, 1), atol=1e-9)
    np.testing.assert_allclose(a, poly(x, 2), atol=1e-8)


@pytest.fixture(scope="module", params=["paper", "split"])
def plan(request):
    model = CableModel(CableParameters(lumping=request.param), DrogueParameters())
    eq = lumped_from_drogue(model, 10.0, 2 * math.pi / 32.0, 2500.0)
    traj = invert(Circle(10.0, 32.0, eq.drogue_altitude_m), model, 0.1 * np.arange(640))
    return model, traj


def test_replay_of_an_exact_plan_stays_on_the_drogue_circle(plan):
    model, traj = plan
    rep = replay(traj, model)
    assert rep.status == "ok"
    assert rep.error_max_m < 1e-3
    assert rep.error_rms_m <= rep.error_max_m
    assert rep.rk4_steps >= traj.time_s.size - 1
    d = rep.history.drogue_m
    np.testing.assert_allclose(np.linalg.norm(d[:, :2], axis=1), 10.0, atol=1e-3)


def test_replay_detects_a_wrong_plan(plan):
    # Fly the tow point 1 m further out than planned: the drogue must leave the planned path
    # (by roughly 1/85 m, the leverage of the baseline, and growing at the pendulum modes).
    model, traj = plan
    wrong = invert(Circle(10.0, 32.0, traj.drogue_m[0, 2]), model, traj.time_s)
    radial = wrong.tow_position_m.copy()
    radial[:, :2] *= 1.0 + 1.0 / np.linalg.norm(radial[:, :2], axis=1, keepdims=True)
    wrong.positions_m[:, 0] = radial
    wrong.velocities_m_s[:, 0] *= 1.0 + 1.0 / 180.0
    wrong.accelerations_m_s2[:, 0] *= 1.0 + 1.0 / 180.0
    rep = replay(wrong, model)
    assert rep.error_max_m > 5e-3
