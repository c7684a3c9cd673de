"""The one-period propagator: the compiled and plain-Python paths agree.

The kernels of :mod:`cosim.planning.periodic_state.propagator` run compiled (the forward model's
path) and as plain Python over the cable's reference kernels; a short run of a 5-link cable in the
paper's light wind under a two-harmonic orbit must give the same drogue, tow force and final state
to round-off.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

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
    # writable copies, as the forward model passes them: a read-only array is another numba type,
    # and its compilation would cost this test as much again as the kernel's first one
    fixed = (w, steps, 0.2, np.array(model.masses_kg), np.array(model.kernel_parameters), *model.wind_table,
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



def test_a_batch_spread_over_threads_equals_the_serial_batch_bit_for_bit(monkeypatch):
    """The forward model's batch in chunks over threads: each run's rows are its own, whatever the threads.

    Seven runs of the 5-link cable: one thread (one compiled call) against three (chunks of at
    most three runs each, spread over the threads) give identical arrays, and each run equals the
    same run made on its own.
    """
    from cosim.physics.processors import set_batch_threads
    from cosim.planning.periodic_state.forward_model import PeriodicForwardModel

    (q0s, v0s, coefs, w, steps, dt, *_), _ = _arguments(7)
    model = load_scenario("wind_compensated_orbit", ["cable.links=5"]).cable_model()
    calls = []
    real = COMPILED.propagate_batch

    def counted(*args):
        calls.append(args[0].shape[0])
        return real(*args)

    monkeypatch.setattr(COMPILED, "propagate_batch", counted)
    runs = {}
    try:
        for threads in (1, 3):
            set_batch_threads(threads)
            calls.clear()
            forward = PeriodicForwardModel(model, dt, steps, w)
            runs[threads] = forward.run_batch(q0s, v0s, coefs)
            assert sum(calls) == 7 and forward.runs == 7
            assert len(calls) == (1 if threads == 1 else 3), calls  # at least a chunk per thread
        single = PeriodicForwardModel(model, dt, steps, w).run(q0s[4], v0s[4], coefs[4])
    finally:
        set_batch_threads(None)
    for serial, threaded in zip(runs[1], runs[3], strict=True):
        assert np.array_equal(serial, threaded)
    for whole, alone in zip(runs[3], single, strict=True):
        assert np.array_equal(np.asarray(whole)[4], alone)
    assert np.isfinite(runs[3].drogue_m).all()


def test_the_threads_come_from_cosim_threads_and_a_bad_value_is_refused(monkeypatch):
    from cosim.errors import InputError
    from cosim.physics.processors import THREADS_ENV, batch_threads, cores

    monkeypatch.delenv(THREADS_ENV, raising=False)
    assert batch_threads() == cores() >= 1
    monkeypatch.setenv(THREADS_ENV, "2")
    assert batch_threads() == 2
    for bad in ("0", "-1", "two", "1.5"):
        monkeypatch.setenv(THREADS_ENV, bad)
        with pytest.raises(InputError, match=THREADS_ENV):
            batch_threads()
