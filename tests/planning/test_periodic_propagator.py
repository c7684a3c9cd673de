"""The one-period propagator: the compiled and plain-Python paths agree.

The kernels of :mod:`cosim.planning.periodic_state.propagator` run compiled (the forward model's
path) and as plain Python over the cable's reference kernels; a short run of a 5-link cable in the
paper's light wind under a two-harmonic orbit must give the same drogue, tow force and final state
to round-off.
"""

from __future__ import annotations

import math

import numpy as np

from cosim.app.scenario import load_scenario
from cosim.physics.cable import kernels as K
from cosim.physics.cable import straight_hanging_state
from cosim.planning.periodic_state.propagator import COMPILED, REFERENCE


def _arguments(batch):
    model = load_scenario("wind_compensated_orbit", ["cable.links=5"]).cable_model()
    coef = np.zeros((5, 3))
    coef[0, 2], coef[1, 0], coef[2, 1], coef[2, 2], coef[3, 0] = 2500.0, 178.0, 178.0, 3.0, -4.0
    q, v = straight_hanging_state(coef[0] + coef[1], model.cable)
    w = 2 * math.pi / 32.0
    v = v + np.array([0.0, 178.0 * w, 3.0 * w])
    steps, n = 6, model.links
    rng = np.random.default_rng(3)
    q0s = q[None] + 0.1 * rng.standard_normal((batch, n, 3))
    v0s = np.repeat(v[None], batch, axis=0)
    coefs = coef[None] + 0.5 * rng.standard_normal((batch, 5, 3))
    fixed = (w, steps, 0.2, np.array(model.masses_kg), model.kernel_parameters, *model.wind_table,
             2.0 * model.kernel_parameters[K.P_BAUMGARTE_OMEGA])  # fmt: skip
    outputs = (np.empty((batch, steps, 3)), np.empty((batch, steps, 3)), np.empty((batch, n, 3)),
               np.empty((batch, n, 3)), np.empty(batch))  # fmt: skip
    return (q0s, v0s, coefs, *fixed), outputs


def test_compiled_propagator_agrees_with_its_plain_python_reference():
    inputs, compiled = _arguments(2)
    _, reference = _arguments(2)
    steps_c = COMPILED.propagate_batch(*inputs, *compiled)
    steps_r = REFERENCE.propagate_batch(*inputs, *reference)
    assert steps_c == steps_r > 12
    for a, b in zip(compiled, reference, strict=True):
        assert np.allclose(a, b, rtol=1e-9, atol=1e-9), np.max(np.abs(a - b))

