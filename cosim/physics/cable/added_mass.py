"""The tow force's added mass: how the force on the towplane answers the tow point's acceleration.

Part of the tow force answers the tow point's acceleration at once: the top link's tension comes
from the tension solve, whose right-hand side holds the tow point's acceleration along the link,
and with the split lumping the towplane carries half of link 1's mass itself. Near a state,

    F = S - M_a a,

with `S` independent of the tow point's acceleration `a` and the added mass ``M_a = -dF/da``
(3 x 3, kg). Both parts are affine in `a` (the tension solve is linear in it; the drag does not
depend on it), so one unit step of each component gives ``M_a`` exactly up to round-off
(:func:`added_mass`).

The coupling needs it for the force-lag compensation (:mod:`cosim.coupling.frame_kernel`): it
extrapolates ``S`` across JSBSim's one-frame lag and leaves the added-mass part at the frame's
own acceleration, because extrapolating the added-mass part is the staggered scheme's added-mass
instability (docs/architecture.md section 4).

This file, like :mod:`.kernels`, is run twice: compiled by numba, and as plain Python over the
cable's reference kernels (:data:`REFERENCE`, for the tests).
"""

from __future__ import annotations

import numpy as np

from cosim.physics.dual_source import compiled_and_reference

if globals().get("_REFERENCE_MODE"):
    from cosim.physics.cable.kernels import REFERENCE as _CABLE

    def _jit(func):
        return func

else:
    import numba

    from cosim.physics.cable.kernels import COMPILED as _CABLE

    _jit = numba.njit(cache=True, fastmath={"contract"}, error_model="numpy")

_accelerations = _CABLE.accelerations
_tow_point_force = _CABLE.tow_point_force
_buffer_views = _CABLE.buffer_views

__all__ = ["COMPILED", "REFERENCE", "added_mass"]


@_jit
def added_mass(buf, out):
    """The added mass ``M_a = -dF/da`` of the model buffer `buf` at the end of its last host step.

    The state, the tow point (position, velocity, acceleration: the buffer's tow point at the start
    of the next step) and the air are the buffer's; the buffer is not changed. `out` (9,) gets
    ``M_a`` row by row [kg] (its ``[3 i + j]`` is ``-dF_i/da_j``).
    """
    q, v, top, _, masses, par, _, _, _, tz, te, tn, work_v, work_s, _ = _buffer_views(buf)
    n = q.shape[0]
    acc = np.empty((n, 3))
    tau = np.empty(n)
    scratch_v = work_v.copy()  # copies: the work arrays also hold inputs (the nodes' gusts)
    scratch_s = work_s.copy()
    a = np.empty(3)
    base = np.empty(3)
    stepped = np.empty(3)
    for k in range(3):
        a[k] = top[2, k]
    _accelerations(q, v, top[0], top[1], a, masses, par, tz, te, tn, acc, tau, scratch_v, scratch_s)
    _tow_point_force(top[0], top[1], a, q[0], tau[0], par, tz, te, tn, base)
    for j in range(3):
        a[j] = top[2, j] + 1.0
        _accelerations(q, v, top[0], top[1], a, masses, par, tz, te, tn, acc, tau, scratch_v, scratch_s)
        _tow_point_force(top[0], top[1], a, q[0], tau[0], par, tz, te, tn, stepped)
        a[j] = top[2, j]
        for i in range(3):
            out[3 * i + j] = base[i] - stepped[i]


# COMPILED: the kernel compiled by numba; REFERENCE: the same source as plain Python.
COMPILED, REFERENCE = compiled_and_reference(
    globals(), "cosim.physics.cable._added_mass_reference", ("added_mass",)
)
