"""The one-period propagator of the cable under a Fourier tow-point orbit: compiled kernels and a reference.

The source is used twice (:func:`cosim.physics.dual_source.compiled_and_reference`): compiled by
numba (:data:`COMPILED`, the path :class:`~.forward_model.PeriodicForwardModel` runs) and as
plain Python over the cable's reference kernels (:data:`REFERENCE`, for the tests). The kernels
are module-level functions calling module-level compiled kernels, so numba's on-disk cache is
found again by the next process: a kernel built inside a function (a closure over compiled
kernels) is keyed on the pickled closure, which changes from process to process, and was compiled
afresh (about 20 s) by every process that ran the optimiser. The caches are dropped when a source
of :mod:`cosim.physics` (the cable kernels compiled in) or this file changes
(:func:`cosim.physics.kernel_cache.drop_stale_cache`).

:func:`propagate` follows :meth:`cosim.physics.cable.CableModel.simulate`: the same RK4 kernel,
stage times and sub-step rule, with the tow point's exact position, velocity and acceleration
from the Fourier series.
"""

from __future__ import annotations

import math

import numpy as np

from cosim.physics.cable.kernel_indices import (
    N_WORK_SCALARS,
    N_WORK_VECTORS,
    P_BAUMGARTE_OMEGA,
    P_LINK_LENGTH,
)
from cosim.physics.cable.stepping import fastest_rate_rad_s, substeps
from cosim.physics.dual_source import compiled_and_reference

if globals().get("_REFERENCE_MODE"):
    from cosim.physics.cable.kernels import REFERENCE as _CABLE

    def _jit(func):
        return func

    _jit_nogil = _jit

else:
    import numba

    from cosim.physics.cable.kernels import COMPILED as _CABLE

    _jit = numba.njit(cache=True)
    # the batch releases the GIL: a batch's runs are spread over threads (forward_model.py)
    _jit_nogil = numba.njit(cache=True, nogil=True)

rk4 = _CABLE.rk4
accelerations = _CABLE.accelerations
tow_point_force = _CABLE.tow_point_force


@_jit
def top_at(coef, w, s, out_p, out_v, out_a, stage):
    """The tow point of the series `coef` (2K + 1, 3) at s: rows `stage` of `out_p`, `out_v`, `out_a`."""
    nh = (coef.shape[0] - 1) // 2
    for k in range(3):
        out_p[stage, k] = coef[0, k]
        out_v[stage, k] = 0.0
        out_a[stage, k] = 0.0
    # cos(h w s), sin(h w s) by the angle-addition recurrence from the first harmonic
    c1 = math.cos(w * s)
    s1 = math.sin(w * s)
    c = 1.0
    sn = 0.0
    for h in range(1, nh + 1):
        c, sn = c * c1 - sn * s1, sn * c1 + c * s1
        kw = h * w
        for k in range(3):
            a = coef[2 * h - 1, k]
            b = coef[2 * h, k]
            out_p[stage, k] += a * c + b * sn
            out_v[stage, k] += kw * (b * c - a * sn)
            out_a[stage, k] -= kw * kw * (a * c + b * sn)


@_jit
def propagate(q0, v0, coef, w, steps, dt, masses, par, tz, te, tn, rate0, drogue, force, qT, vT):
    """Fill drogue and tow force (steps, 3) at s = k dt (k = 0..steps-1) and the state at s = steps dt.

    Returns (minimum tension [N], total RK4 steps). Sub-steps follow CableModel.simulate.
    """
    n = q0.shape[0]
    q = q0.copy()
    v = v0.copy()
    tau = np.empty(n)
    acc = np.empty((n, 3))
    work_v = np.empty((N_WORK_VECTORS, n, 3))
    work_s = np.empty((N_WORK_SCALARS, n))
    tp = np.empty((3, 3))
    tv = np.empty((3, 3))
    ta = np.empty((3, 3))
    top = np.empty((3, 3))  # the tow point's position, velocity and acceleration now
    top_at(coef, w, 0.0, tp, tv, ta, 0)
    accelerations(q, v, tp[0], tv[0], ta[0], masses, par, tz, te, tn, acc, tau, work_v, work_s)
    for k in range(3):
        top[0, k], top[1, k], top[2, k] = tp[0, k], tv[0, k], ta[0, k]
    rate = rate0
    l = par[P_LINK_LENGTH]
    baumgarte = par[P_BAUMGARTE_OMEGA]
    min_tau = np.inf
    total = 0
    for step in range(steps):
        for k in range(3):
            drogue[step, k] = q[n - 1, k]
        tow_point_force(top[0], top[1], top[2], q[0], tau[0], par, tz, te, tn, force[step])
        sub = substeps(dt, rate)
        h = dt / sub
        for i in range(sub):
            s0 = step * dt + i * h
            top_at(coef, w, s0, tp, tv, ta, 0)
            top_at(coef, w, s0 + 0.5 * h, tp, tv, ta, 1)
            top_at(coef, w, s0 + h, tp, tv, ta, 2)
            m, drag_rate = rk4(q, v, tp, tv, ta, h, masses, par, tz, te, tn, tau, work_v, work_s)
            total += 1
            if m < min_tau:
                min_tau = m
            rate = fastest_rate_rad_s(tau, masses, l, drag_rate, baumgarte)
        for k in range(3):
            top[0, k], top[1, k], top[2, k] = tp[2, k], tv[2, k], ta[2, k]
    for j in range(n):
        for k in range(3):
            qT[j, k] = q[j, k]
            vT[j, k] = v[j, k]
    return min_tau, total


@_jit_nogil
def propagate_batch(
    q0s, v0s, coefs, w, steps, dt, masses, par, tz, te, tn, rate0, drogues, forces, qTs, vTs, min_taus
):
    """:func:`propagate` for each run of a batch (leading axis); returns the total RK4 steps."""
    total = 0
    for b in range(q0s.shape[0]):
        m, c = propagate(
            q0s[b], v0s[b], coefs[b], w, steps, dt, masses, par, tz, te, tn, rate0,
            drogues[b], forces[b], qTs[b], vTs[b],
        )  # fmt: skip
        min_taus[b] = m
        total += c
    return total


def _drop_stale_caches() -> None:
    """Drop the kernels' numba caches when a source they compile in (cosim.physics, this file) changed."""
    from pathlib import Path

    from cosim.physics.kernel_cache import drop_stale_cache, sources_digest

    package = Path(__file__).resolve().parents[2]
    digest = sources_digest([Path(__file__).resolve(), *sorted((package / "physics").rglob("*.py"))], package)
    for kernel in (propagate, propagate_batch):
        drop_stale_cache(kernel, f"propagator.{kernel.__name__}.sources.sha256", digest)


if not globals().get("_REFERENCE_MODE"):
    _drop_stale_caches()

# COMPILED: the kernels compiled by numba; REFERENCE: the same source as plain Python over the
# cable's reference kernels.
COMPILED, REFERENCE = compiled_and_reference(
    globals(),
    "cosim.planning.periodic_state._propagator_reference",
    ("top_at", "propagate", "propagate_batch"),
)
