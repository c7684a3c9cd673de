"""Cost of the cable's host step by operation count, and the reuse of the end state it rests on.

- Each host step costs four force-and-tension evaluations per RK4 step (the end state of one step
  is the start of the next), and each evaluation visits every node once: force-law calls per
  host step = 4 n (sub-steps 1), so the cost is linear in n. Counted on the reference path (the
  same source as the compiled one), no timing.
- The reused start (the end state's tensions shifted to the new tow-point acceleration, which
  enters the tension system affinely) equals a fresh evaluation: a run that evaluates every start
  afresh gives the same trajectory to round-off, with a tow point whose acceleration jumps at
  every host step (a cubic interpolant through positions and velocities).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from cosim.physics.cable import CableModel, CableParameters, DrogueParameters
from cosim.physics.cable import kernels as K
from cosim.physics.equilibrium import lumped_from_drogue

OMEGA = 2 * math.pi / 32.0
DT = 1 / 120


def _orbiting(links: int, kernel: str) -> tuple[CableModel, callable]:
    """A cable in its relative equilibrium under the baseline orbit, and the tow point at time t."""
    model = CableModel(dataclasses.replace(CableParameters(), links=links), DrogueParameters(), kernel=kernel)
    eq = lumped_from_drogue(model, 10.0, OMEGA, 2500.0)
    top_p, top_v, top_a, q, v = eq.inertial_state(0.0)
    model.init(top_p, top_v, q, v, tow_acceleration=top_a)
    radius, phase, z = eq.towplane_radius_m, math.atan2(top_p[1], top_p[0]), top_p[2]

    def tow(t: float) -> tuple[np.ndarray, np.ndarray]:
        a = OMEGA * t + phase
        return (
            np.array([radius * math.cos(a), radius * math.sin(a), z]),
            np.array([-radius * OMEGA * math.sin(a), radius * OMEGA * math.cos(a), 0.0]),
        )

    return model, tow


@pytest.fixture
def force_law_calls(monkeypatch):
    """Count the reference kernels' calls of the force law (one per node and evaluation)."""
    namespace = K.REFERENCE.host_step.__globals__
    original = namespace["node_force"]
    calls = [0]

    def counted(*args):
        calls[0] += 1
        return original(*args)

    monkeypatch.setitem(namespace, "node_force", counted)
    return calls


@pytest.mark.parametrize("links", [5, 10, 20])
def test_host_step_costs_four_evaluations_of_every_node(links, force_law_calls):
    model, tow = _orbiting(links, "reference")
    steps = 6
    before = force_law_calls[0]
    for k in range(steps):
        model.advance(model.time_s, DT, *tow((k + 1) * DT))
    assert model.rk4_steps_taken == steps  # no sub-steps at the JSBSim rate
    fresh = int(model._counters[K.C_FULL_STARTS])
    assert fresh == 1  # only the first start is evaluated afresh
    assert force_law_calls[0] - before == links * (4 * steps + fresh)


def test_reused_start_equals_a_fresh_evaluation():
    runs = []
    for reuse in (True, False):
        model, tow = _orbiting(20, "compiled")
        for k in range(240):
            if not reuse:
                model._counters[K.C_END_KEPT] = 0.0  # forget the end state: evaluate the start afresh
            model.advance(model.time_s, DT, *tow((k + 1) * DT))
        fresh = int(model._counters[K.C_FULL_STARTS])
        runs.append((model.positions_m.copy(), model.tensions_N.copy(), fresh))
    (q_reuse, tau_reuse, fresh_reuse), (q_fresh, tau_fresh, fresh_fresh) = runs
    assert (fresh_reuse, fresh_fresh) == (1, 240)
    np.testing.assert_allclose(q_reuse, q_fresh, rtol=0, atol=1e-9)
    np.testing.assert_allclose(tau_reuse, tau_fresh, rtol=1e-10)
