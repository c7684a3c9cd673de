"""Loop-style kernels of the lumped-mass cable, compiled with numba or run as plain Python.

The same source is used twice: :data:`REFERENCE` runs it as ordinary Python (slow, readable,
debuggable) and :data:`COMPILED` runs it compiled by numba. Tests compare the two.

Conventions (docs/architecture.md section 4): node 0 is the tow point (prescribed), nodes 1..n are
stored at rows 0..n-1. Link j joins node j-1 to node j; its unit tangent
u_j = (q_{j-1} - q_j)/|q_{j-1} - q_j| points up the cable. Node j carries its share of the mass
and the drag of link j and of link j + 1 (:mod:`cosim.physics.cable.lumping`, ``par[P_LOWER_SHARE]``);
node n also carries the drogue, the towplane the rest of link 1 (:func:`tow_point_force`).

Packed scalar parameters ``par`` (indices given by the ``P_*`` constants) keep the call
signatures short. The host-rate entry point :func:`host_step` goes further: everything the model
owns (state, tow-point samples, masses, parameters, wind table, outputs and work arrays) lives in
one float array, the model's *buffer* (:func:`buffer_views` names its parts), so that a host step
is one dispatch with one array argument besides the tow point (numba's dispatch costs about
0.1 us per array argument, against a few us for the whole step). No kernel allocates: the work
arrays (``work_v`` (N_WORK_VECTORS, n, 3), ``work_s`` (N_WORK_SCALARS, n)) are the caller's.

The last evaluation of an RK4 step (the end state, for the tensions and the tow force) is the
first of the next one: within a host step's sub-steps it is used as it is, across host steps it
is kept in the buffer and shifted to the new tow-point acceleration (:func:`_keep_end`,
:func:`_start_from_end`: the tensions are affine in it), so a host step costs four force and
tension evaluations per RK4 step, not five.

Compiled with ``error_model="numpy"`` (a division by zero gives inf or NaN, which the coupling
loop reports as a non-finite state, instead of a test and a Python exception at every division)
and ``fastmath={"contract"}`` only (fused multiply-adds; no reassociation, NaN and inf are kept),
so the compiled and reference paths agree to round-off, not bit for bit.
"""

from __future__ import annotations

import math

import numpy as np

from cosim.physics.cable.forces import link_drag, link_drag_coefficients, node_force
from cosim.physics.cable.hermite_basis import quintic_basis_formula
from cosim.physics.cable.kernel_indices import (
    C_END_DRAG_RATE,
    C_END_KEPT,
    C_FULL_STARTS,
    C_HAS_ACCELERATION,
    C_RATE,
    C_RK4_STEPS,
    C_STEPS,
    N_COUNTERS,
    N_PARAMS,
    N_WORK_SCALARS,
    N_WORK_VECTORS,
    P_ALLOW_SLACK,
    P_BAUMGARTE_OMEGA,
    P_DIAMETER,
    P_DRAG_NORMAL,
    P_DRAG_TANGENTIAL,
    P_DROGUE_CDA,
    P_GRAVITY,
    P_GUST,
    P_LINK_LENGTH,
    P_LOWER_SHARE,
    S_DIAG,
    S_INVERSE_MASS,
    S_LENGTH,
    S_LOWER,
    S_RHS,
    S_SWEEP_C,
    S_SWEEP_D,
    S_TENSION,
    S_UNIT_RESPONSE,
    S_UPPER,
    W_ACCELERATION,
    W_FORCE,
    W_GUST,
    W_SAVED_Q,
    W_SAVED_V,
    W_STAGE_Q,
    W_STAGE_V,
    W_SUM_Q,
    W_SUM_V,
    W_TANGENT,
)
from cosim.physics.cable.stepping import fastest_rate_rad_s, substeps
from cosim.physics.cable.tow_point import (
    air_formula,
    air_parameters,
    tow_force_formula,
    tow_point_force_formula,
)
from cosim.physics.dual_source import compiled_and_reference

# This file is executed twice: once as ``cosim.physics.cable.kernels`` with every kernel compiled by numba
# (module-level functions, so numba's on-disk cache is reused across processes), and once by
# :func:`cosim.physics.dual_source.compiled_and_reference` as a separate module with
# ``_REFERENCE_MODE`` set, where ``_jit`` is the identity and the very same source runs as plain
# Python. The force law and the rate rule (:mod:`.forces`, :mod:`.stepping`) are numba
# ``register_jitable`` functions: compiled into the compiled kernels, plain Python in the reference ones.
if globals().get("_REFERENCE_MODE"):

    def _jit(func):
        return func

    _jit_inline = _jit

else:
    import numba

    _jit = numba.njit(cache=True, fastmath={"contract"}, error_model="numpy")
    # small helpers of the hot loops, inlined by numba itself (a plain call of a compiled helper
    # that takes arrays costs about as much as the helper's work: measured 1.8 -> 2.3 us per
    # node_forces at n = 20). Not the large kernels: inlining node_forces and accelerations into
    # the RK4 saves 5 % of a host step's instructions but doubles the first compilation (to 27 s).
    _jit_inline = numba.njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")

#: The cable's fastest rate (:func:`cosim.physics.cable.stepping.fastest_rate_rad_s`), for callers in Python.
fastest_rate = _jit(fastest_rate_rad_s)



@_jit_inline
def link_vector(x, top, j):
    """The difference up one link: the node above minus the node in row j of `x` (nodes 1..n).

    Node 0, above row 0, is `top`. For positions or velocities.
    """
    if j == 0:
        return top[0] - x[0, 0], top[1] - x[0, 1], top[2] - x[0, 2]
    return x[j - 1, 0] - x[j, 0], x[j - 1, 1] - x[j, 1], x[j - 1, 2] - x[j, 2]


#: Density and air-relative velocity at a point (:func:`cosim.physics.cable.tow_point.air_formula`).
air = _jit_inline(air_formula)


@_jit
def node_forces(q, v, q0, masses, par, tz, te, tn, f, u, dlen, gust):
    """External force on each node (weight, cable drag, drogue drag) and link geometry.

    The air at node j moves with the wind at its altitude plus, when ``par[P_GUST]`` is set, the
    gust ``gust[j]`` (n, 3) (turbulence sampled at the node; untouched otherwise).

    The force law is :func:`cosim.physics.cable.forces.node_force`, with the lumping's share s
    (``par[P_LOWER_SHARE]``, :mod:`cosim.physics.cable.lumping`): node j carries s of link j's drag
    (its tangent) and 1 - s of link j + 1's (that link's tangent), both with node j's air-relative
    velocity. Fills `u` (n, 3) unit tangents and `dlen` (n,) link lengths first, then `f` (n, 3).
    Returns the largest drag rate rho*Cn*d*l*|v_rel|/m over the nodes [1/s] (for step-size
    control).
    """
    n = q.shape[0]
    l = par[P_LINK_LENGTH]
    share = par[P_LOWER_SHARE]
    rest = 1.0 - share
    code, constant_density, east, north, reference_altitude, exponent, floor = air_parameters(par)
    gusty = par[P_GUST] > 0.0
    drag_rate = 0.0
    for j in range(n):
        dx, dy, dz = link_vector(q, q0, j)
        length = math.sqrt(dx * dx + dy * dy + dz * dz)
        dlen[j] = length
        u[j, 0] = dx / length
        u[j, 1] = dy / length
        u[j, 2] = dz / length
    for j in range(n):
        ux, uy, uz = u[j, 0], u[j, 1], u[j, 2]
        rho, rx, ry, rz = air(q[j, 2], v[j, 0], v[j, 1], v[j, 2], code, constant_density, east, north,
                              reference_altitude, exponent, floor, tz, te, tn)  # fmt: skip
        if gusty:
            rx -= gust[j, 0]
            ry -= gust[j, 1]
            rz -= gust[j, 2]
        c_n, c_t = link_drag_coefficients(rho, par[P_DIAMETER], par[P_DRAG_NORMAL], par[P_DRAG_TANGENTIAL], l)
        drogue_area = par[P_DROGUE_CDA] if j == n - 1 else 0.0
        weight = masses[j] * par[P_GRAVITY]
        fx, fy, fz = node_force(share * c_n, share * c_t, rho, drogue_area, weight, rx, ry, rz, ux, uy, uz)
        if rest > 0.0 and j < n - 1:
            bx, by, bz = link_drag(rest * c_n, rest * c_t, rx, ry, rz, u[j + 1, 0], u[j + 1, 1], u[j + 1, 2])
            fx += bx
            fy += by
            fz += bz
        f[j, 0] = fx
        f[j, 1] = fy
        f[j, 2] = fz
        speed = math.sqrt(rx * rx + ry * ry + rz * rz)
        rate = 2.0 * c_n * speed / masses[j]
        if rate > drag_rate:
            drag_rate = rate
    return drag_rate


@_jit
def single_node_scratch():
    """Work arrays of :func:`single_node_force`: allocate once, reuse for every call."""
    one_row = (np.empty((1, 3)), np.empty((1, 3)))
    geometry = (np.empty(3), np.empty(1), np.empty((1, 3)), np.empty((1, 3)), np.empty(1))
    return one_row + geometry + (np.zeros((1, 3)),)


@_jit
def single_node_force(qi, vi, dx, dy, dz, mass, par, tz, te, tn, scratch, out):
    """:func:`node_forces` for one node alone, into `out` (3,).

    The node is at `qi` (3,) with velocity `vi` (3,), the node above it at qi + (dx, dy, dz); it is
    the last node, so it carries the drogue of `par` (set its C_D A to 0 for none) and, of the
    links' drag, only its share of the link above (with the split lumping, the other half of the
    link below is the caller's). `scratch` is :func:`single_node_scratch`'s (its gust is zero).
    """
    qq, vv, q0, m, f, uu, dl, gust = scratch
    for k in range(3):
        qq[0, k] = qi[k]
        vv[0, k] = vi[k]
    q0[0] = qi[0] + dx
    q0[1] = qi[1] + dy
    q0[2] = qi[2] + dz
    m[0] = mass
    node_forces(qq, vv, q0, m, par, tz, te, tn, f, uu, dl, gust)
    for k in range(3):
        out[k] = f[0, k]


@_jit
def accelerations(q, v, q0, v0, a0, masses, par, tz, te, tn, acc, tau, work_v, work_s):
    """Node accelerations and link tensions of the inextensible cable.

    Solves the tridiagonal system from the twice-differentiated constraints
    |q_{j-1} - q_j|^2 = l^2, with Baumgarte stabilisation, in O(n) (Thomas algorithm).
    Fills `acc` (n, 3) and `tau` (n,); uses rows ``W_FORCE``, ``W_TANGENT`` of `work_v` and
    ``S_LENGTH`` .. ``S_SWEEP_D`` and ``S_INVERSE_MASS`` of `work_s`. Returns (minimum raw tension
    [N], drag rate [1/s]).
    A negative raw tension means a slack link; with ``par[P_ALLOW_SLACK]`` set, such links
    are re-solved with zero tension (active set) instead.
    """
    n = q.shape[0]
    f = work_v[W_FORCE]
    u = work_v[W_TANGENT]
    dlen = work_s[S_LENGTH]
    lower = work_s[S_LOWER]
    diag = work_s[S_DIAG]
    upper = work_s[S_UPPER]
    rhs = work_s[S_RHS]
    drag_rate = node_forces(q, v, q0, masses, par, tz, te, tn, f, u, dlen, work_v[W_GUST])
    l = par[P_LINK_LENGTH]
    w = par[P_BAUMGARTE_OMEGA]
    inverse_mass = work_s[S_INVERSE_MASS]
    for j in range(n):
        inverse_mass[j] = 1.0 / masses[j]
    for j in range(n):
        # d_j = q_{j-1} - q_j and its rate
        ddx, ddy, ddz = link_vector(v, v0, j)
        dl = dlen[j]
        dx = dl * u[j, 0]
        dy = dl * u[j, 1]
        dz = dl * u[j, 2]
        e = 0.5 * (dl * dl - l * l)
        edot = dx * ddx + dy * ddy + dz * ddz
        r = -(ddx * ddx + ddy * ddy + ddz * ddz) - 2.0 * w * edot - w * w * e
        inv_m = inverse_mass[j]
        # - d_j . a_j contribution from the external force on node j
        r += (dx * f[j, 0] + dy * f[j, 1] + dz * f[j, 2]) * inv_m
        if j == 0:
            r -= dx * a0[0] + dy * a0[1] + dz * a0[2]
            diag[j] = -dl * inv_m
            lower[j] = 0.0
        else:
            inv_mp = inverse_mass[j - 1]
            r -= (dx * f[j - 1, 0] + dy * f[j - 1, 1] + dz * f[j - 1, 2]) * inv_mp
            diag[j] = -dl * (inv_mp + inv_m)
            lower[j] = (dx * u[j - 1, 0] + dy * u[j - 1, 1] + dz * u[j - 1, 2]) * inv_mp
        if j < n - 1:
            upper[j] = (dx * u[j + 1, 0] + dy * u[j + 1, 1] + dz * u[j + 1, 2]) * inv_m
        else:
            upper[j] = 0.0
        rhs[j] = r
    sweep_c = work_s[S_SWEEP_C]
    sweep_d = work_s[S_SWEEP_D]
    solve_tridiagonal(lower, diag, upper, rhs, tau, sweep_c, sweep_d)
    min_tau = tau[0]
    for j in range(n):
        if tau[j] < min_tau:
            min_tau = tau[j]
    if par[P_ALLOW_SLACK] > 0.0 and min_tau < 0.0:
        for _ in range(n):
            changed = False
            for j in range(n):
                if tau[j] < 0.0:
                    lower[j] = 0.0
                    upper[j] = 0.0
                    diag[j] = 1.0
                    rhs[j] = 0.0
                    changed = True
            if not changed:
                break
            solve_tridiagonal(lower, diag, upper, rhs, tau, sweep_c, sweep_d)
        for j in range(n):
            if tau[j] < 0.0:
                tau[j] = 0.0
    for j in range(n):
        inv_m = inverse_mass[j]
        for k in range(3):
            below = tau[j + 1] * u[j + 1, k] if j < n - 1 else 0.0
            acc[j, k] = (f[j, k] + tau[j] * u[j, k] - below) * inv_m
    return min_tau, drag_rate


@_jit_inline
def solve_tridiagonal(lower, diag, upper, rhs, x, c, d):
    """Thomas algorithm: lower[j] x[j-1] + diag[j] x[j] + upper[j] x[j+1] = rhs[j].

    `c` and `d` (n,) are its work arrays.
    """
    n = diag.shape[0]
    c[0] = upper[0] / diag[0]
    d[0] = rhs[0] / diag[0]
    for j in range(1, n):
        den = diag[j] - lower[j] * c[j - 1]
        c[j] = upper[j] / den
        d[j] = (rhs[j] - lower[j] * d[j - 1]) / den
    x[n - 1] = d[n - 1]
    for j in range(n - 2, -1, -1):
        x[j] = d[j] - c[j] * x[j + 1]


@_jit
def rk4(q, v, top_p, top_v, top_a, dt, masses, par, tz, te, tn, tau_out, work_v, work_s):
    """One classical RK4 step of the cable under prescribed top motion.

    `top_p`, `top_v`, `top_a` are (3, 3): the tow point at t, t + dt/2 and t + dt.
    Updates `q`, `v` in place and fills `tau_out` with the tensions at the end state.
    `work_v` (N_WORK_VECTORS, n, 3) and `work_s` (N_WORK_SCALARS, n) are the work arrays.
    Returns (minimum raw tension over all stages [N], largest drag rate [1/s]).
    """
    acc = work_v[W_ACCELERATION]
    tau = work_s[S_TENSION]
    m1, r1 = accelerations(
        q, v, top_p[0], top_v[0], top_a[0], masses, par, tz, te, tn, acc, tau, work_v, work_s
    )
    low, rate, _, _ = rk4_from_start(
        q, v, top_p, top_v, top_a, dt, masses, par, tz, te, tn, tau_out, work_v, work_s
    )
    return min(m1, low), max(r1, rate)


@_jit
def rk4_from_start(q, v, top_p, top_v, top_a, dt, masses, par, tz, te, tn, tau_out, work_v, work_s):
    """:func:`rk4` with the accelerations at the start state already in ``work_v[W_ACCELERATION]``.

    Returns (minimum raw tension [N], largest drag rate [1/s]) over the stages after the first,
    and the same two of the end state alone. The end state's evaluation is left in the work
    arrays (forces, tangents, link lengths, the tension system, its accelerations in
    ``W_ACCELERATION``): the start of a following step from the same state
    (:func:`_start_from_end`).

    The stage derivatives are summed as they come (q: v + 2 k2 + 2 k3 + k4 with k_i the stage
    velocities; v: the same with the stage accelerations), in the order of the classical formula.
    """
    n = q.shape[0]
    qs = work_v[W_STAGE_Q]
    vs = work_v[W_STAGE_V]
    acc = work_v[W_ACCELERATION]
    sum_q = work_v[W_SUM_Q]
    sum_v = work_v[W_SUM_V]
    tau = work_s[S_TENSION]
    h = 0.5 * dt
    for j in range(n):
        for k in range(3):
            vs[j, k] = v[j, k] + h * acc[j, k]
            qs[j, k] = q[j, k] + h * v[j, k]
            sum_q[j, k] = v[j, k] + 2.0 * vs[j, k]
            sum_v[j, k] = acc[j, k]
    m2, r2 = accelerations(
        qs, vs, top_p[1], top_v[1], top_a[1], masses, par, tz, te, tn, acc, tau, work_v, work_s
    )
    for j in range(n):
        for k in range(3):
            qs[j, k] = q[j, k] + h * vs[j, k]
            vs[j, k] = v[j, k] + h * acc[j, k]
            sum_q[j, k] += 2.0 * vs[j, k]
            sum_v[j, k] += 2.0 * acc[j, k]
    m3, r3 = accelerations(
        qs, vs, top_p[1], top_v[1], top_a[1], masses, par, tz, te, tn, acc, tau, work_v, work_s
    )
    for j in range(n):
        for k in range(3):
            qs[j, k] = q[j, k] + dt * vs[j, k]
            vs[j, k] = v[j, k] + dt * acc[j, k]
            sum_q[j, k] += vs[j, k]
            sum_v[j, k] += 2.0 * acc[j, k]
    m4, r4 = accelerations(
        qs, vs, top_p[2], top_v[2], top_a[2], masses, par, tz, te, tn, acc, tau, work_v, work_s
    )
    s = dt / 6.0
    for j in range(n):
        for k in range(3):
            q[j, k] += s * sum_q[j, k]
            v[j, k] += s * (sum_v[j, k] + acc[j, k])
    m5, r5 = accelerations(
        q, v, top_p[2], top_v[2], top_a[2], masses, par, tz, te, tn, acc, tau_out, work_v, work_s
    )
    return min(m2, m3, m4, m5), max(r2, r3, r4, r5), m5, r5


@_jit_inline
def _keep_end(q, v, tau, par, work_v, work_s, low):
    """After the end state's evaluation: keep what the next step's start needs; True if it can.

    The start of the next host step is the same state under the same tow point, but for the
    tow point's acceleration (a cubic interpolant is only continuous in velocity): the tensions
    are affine in that acceleration (it enters row 1 of the tension system alone), so the start
    is the end state's tensions plus a multiple of the system's response to a unit right-hand
    side in row 1, kept here with a copy of the state. Not when the active set of a slack link
    changed the system (`low` < 0 with slack allowed).
    """
    if par[P_ALLOW_SLACK] > 0.0 and low < 0.0:
        return False
    n = q.shape[0]
    saved_q = work_v[W_SAVED_Q]
    saved_v = work_v[W_SAVED_V]
    for j in range(n):
        for k in range(3):
            saved_q[j, k] = q[j, k]
            saved_v[j, k] = v[j, k]
    lower = work_s[S_LOWER]
    diag = work_s[S_DIAG]
    c = work_s[S_SWEEP_C]
    d = work_s[S_SWEEP_D]
    z = work_s[S_UNIT_RESPONSE]
    d[0] = 1.0 / diag[0]
    for j in range(1, n):
        d[j] = -lower[j] * d[j - 1] / (diag[j] - lower[j] * c[j - 1])
    z[n - 1] = d[n - 1]
    for j in range(n - 2, -1, -1):
        z[j] = d[j] - c[j] * z[j + 1]
    for j in range(n):
        work_s[S_TENSION, j] = tau[j]
    return True


@_jit_inline
def _start_from_end(q, v, a0, a_end, masses, par, work_v, work_s):
    """The start of a host step from the end state of the previous one (see :func:`_keep_end`).

    `a0` is the tow point's acceleration at the start of this step, `a_end` the one the end
    state was evaluated with. Fills ``work_v[W_ACCELERATION]`` and ``work_s[S_TENSION]``;
    returns the minimum raw tension, or NaN when the state was changed since (or a link would be
    slack with slack allowed): then evaluate it afresh.
    """
    n = q.shape[0]
    saved_q = work_v[W_SAVED_Q]
    saved_v = work_v[W_SAVED_V]
    for j in range(n):
        for k in range(3):
            if q[j, k] != saved_q[j, k] or v[j, k] != saved_v[j, k]:
                return np.nan
    u = work_v[W_TANGENT]
    f = work_v[W_FORCE]
    dl = work_s[S_LENGTH, 0]
    # the change of row 1's right-hand side, -d_1 . (a0 - a_end), d_1 = l_1 u_1
    shift = 0.0
    for k in range(3):
        shift -= dl * u[0, k] * (a0[k] - a_end[k])
    tau = work_s[S_TENSION]
    z = work_s[S_UNIT_RESPONSE]
    low = np.inf
    for j in range(n):
        tau[j] += shift * z[j]
        if tau[j] < low:
            low = tau[j]
    if par[P_ALLOW_SLACK] > 0.0 and low < 0.0:
        return np.nan
    acc = work_v[W_ACCELERATION]
    inverse_mass = work_s[S_INVERSE_MASS]  # the end state's evaluation left them
    for j in range(n):
        inv_m = inverse_mass[j]
        for k in range(3):
            below = tau[j + 1] * u[j + 1, k] if j < n - 1 else 0.0
            acc[j, k] = (f[j, k] + tau[j] * u[j, k] - below) * inv_m
    return low


quintic_basis = _jit_inline(quintic_basis_formula)


@_jit_inline
def hermite(top0, top1, has_acc, T, s, out):
    """Tow point at fraction `s` of a host step of length T, into `out` (3, 3) = [p, v, a].

    `top0`, `top1` are (3, 3) = [position, velocity, acceleration] at the two ends. Cubic
    Hermite through positions and velocities, or quintic when `has_acc` (end accelerations
    known).
    """
    if has_acc:
        b, db, ddb = quintic_basis(s, T)
    else:
        s2 = s * s
        s3 = s2 * s
        b = (2 * s3 - 3 * s2 + 1, (s3 - 2 * s2 + s) * T, 0.0, -2 * s3 + 3 * s2, (s3 - s2) * T, 0.0)
        db = ((6 * s2 - 6 * s) / T, 3 * s2 - 4 * s + 1, 0.0, (-6 * s2 + 6 * s) / T, 3 * s2 - 2 * s, 0.0)
        ddb = ((12 * s - 6) / T**2, (6 * s - 4) / T, 0.0, (-12 * s + 6) / T**2, (6 * s - 2) / T, 0.0)
    for k in range(3):
        c0 = top0[0, k]
        c1 = top0[1, k]
        c2 = top0[2, k]
        c3 = top1[0, k]
        c4 = top1[1, k]
        c5 = top1[2, k]
        out[0, k] = b[0] * c0 + b[1] * c1 + b[2] * c2 + b[3] * c3 + b[4] * c4 + b[5] * c5
        out[1, k] = db[0] * c0 + db[1] * c1 + db[2] * c2 + db[3] * c3 + db[4] * c4 + db[5] * c5
        out[2, k] = ddb[0] * c0 + ddb[1] * c1 + ddb[2] * c2 + ddb[3] * c3 + ddb[4] * c4 + ddb[5] * c5


@_jit
def host_step(buf, tow_p, tow_v, tow_a, T):
    """Advance the cable of the model buffer `buf` over one host step of length T.

    `tow_p`, `tow_v` (3,) are the tow point at the end of the step, `tow_a` (3,) its
    acceleration, NaN if not known (an array, never None: one type, one compile). The tow point
    follows a quintic Hermite interpolant over the step when its acceleration is known at both
    ends, else a cubic one through the positions and velocities (whose end acceleration is then
    kept as the tow point's). The step is split into the fewest RK4 sub-steps that keep it stable
    at the rate the previous step left (:func:`cosim.physics.cable.stepping.substeps`). Updates the
    buffer's state, tensions, force on the towplane (:func:`tow_point_force` at the end), tow-point
    samples and counters; returns the minimum raw tension over the step [N] (negative: slack).
    """
    if tow_p.shape[0] != 3 or tow_v.shape[0] != 3 or tow_a.shape[0] != 3:
        raise ValueError("the tow point's position, velocity and acceleration must have shape (3,)")
    (q, v, top0, top1, masses, par, tau_out, force, counters, tz, te, tn, work_v, work_s, samples) = (
        buffer_views(buf)
    )
    for k in range(3):
        top1[0, k] = tow_p[k]
        top1[1, k] = tow_v[k]
    has_acc = False
    if not math.isnan(tow_a[0]):
        has_acc = counters[C_HAS_ACCELERATION] > 0.0
        if has_acc:
            for k in range(3):
                top1[2, k] = tow_a[k]
        counters[C_HAS_ACCELERATION] = 1.0
    else:
        counters[C_HAS_ACCELERATION] = 0.0
    sub = substeps(T, counters[C_RATE])
    tp = samples[0]
    tv = samples[1]
    ta = samples[2]
    point = samples[3]
    acc = work_v[W_ACCELERATION]
    tau = work_s[S_TENSION]
    h = T / sub
    min_tau = np.inf
    rate = 0.0
    end_tau = np.nan
    end_rate = 0.0
    for i in range(sub):
        for stage in range(3):
            hermite(top0, top1, has_acc, T, (i + 0.5 * stage) / sub, point)
            for k in range(3):
                tp[stage, k] = point[0, k]
                tv[stage, k] = point[1, k]
                ta[stage, k] = point[2, k]
        # The start: the end of the previous sub-step as it is (same state, same tow point), the
        # end of the previous host step shifted to this step's tow-point acceleration, or afresh.
        if i == 0:
            end_tau = np.nan
            if counters[C_END_KEPT] > 0.0:
                end_tau = _start_from_end(q, v, ta[0], top0[2], masses, par, work_v, work_s)
                end_rate = counters[C_END_DRAG_RATE]
            if not end_tau == end_tau:
                end_tau, end_rate = accelerations(
                    q, v, tp[0], tv[0], ta[0], masses, par, tz, te, tn, acc, tau, work_v, work_s
                )
                counters[C_FULL_STARTS] += 1.0
        m, r, end_tau_next, end_rate_next = rk4_from_start(
            q, v, tp, tv, ta, h, masses, par, tz, te, tn, tau_out, work_v, work_s
        )
        min_tau = min(min_tau, m, end_tau)
        rate = max(rate, r, end_rate)
        end_tau, end_rate = end_tau_next, end_rate_next
    counters[C_END_KEPT] = 1.0 if _keep_end(q, v, tau_out, par, work_v, work_s, end_tau) else 0.0
    counters[C_END_DRAG_RATE] = end_rate
    if not has_acc:
        for k in range(3):
            top1[2, k] = ta[2, k]
    counters[C_RATE] = fastest_rate_rad_s(tau_out, masses, par[P_LINK_LENGTH], rate, par[P_BAUMGARTE_OMEGA])
    counters[C_STEPS] += 1.0
    counters[C_RK4_STEPS] += sub
    tow_point_force(top1[0], top1[1], top1[2], q[0], tau_out[0], par, tz, te, tn, force)
    for row in range(3):
        for k in range(3):
            top0[row, k] = top1[row, k]
    return min_tau


@_jit_inline
def buffer_layout(n, k):
    """Offsets of the parts of a model buffer for n links and a wind table of k rows (see buffer_views)."""
    o_state = 2
    o_top = o_state + 6 * n
    o_mass = o_top + 18
    o_par = o_mass + n
    o_tau = o_par + N_PARAMS
    o_force = o_tau + n
    o_count = o_force + 3
    o_table = o_count + N_COUNTERS
    o_work_v = o_table + 3 * k
    o_work_s = o_work_v + 3 * n * N_WORK_VECTORS
    o_samples = o_work_s + n * N_WORK_SCALARS
    size = o_samples + 36
    return (o_state, o_top, o_mass, o_par, o_tau, o_force, o_count, o_table, o_work_v, o_work_s, o_samples,
            size)  # fmt: skip


def new_buffer(links: int, table_rows: int) -> np.ndarray:
    """A zeroed model buffer for `links` links and a wind table of `table_rows` rows."""
    buf = np.zeros(buffer_layout(links, table_rows)[-1])
    buf[0] = links
    buf[1] = table_rows
    return buf


@_jit_inline
def buffer_views(buf):
    """The named parts of a model buffer (views; ``buf[0]`` is n, ``buf[1]`` the wind table's rows k).

    Returns (positions (n, 3), velocities (n, 3), tow point at the start of the step (3, 3) and at
    its end (3, 3), rows [position, velocity, acceleration], masses (n,), par (N_PARAMS,),
    tensions (n,), force on the tow point (3,), counters (N_COUNTERS,), wind table altitude,
    east and north (k,), work_v (N_WORK_VECTORS, n, 3), work_s (N_WORK_SCALARS, n), the
    tow-point samples of a sub-step (4, 3, 3)).
    """
    n = int(buf[0])
    k = int(buf[1])
    o_state, o_top, o_mass, o_par, o_tau, o_force, o_count, o_table, o_work_v, o_work_s, o_samples, size = (
        buffer_layout(n, k)
    )
    state = buf[o_state:o_top].reshape((2, n, 3))
    tops = buf[o_top:o_mass].reshape((2, 3, 3))
    table = buf[o_table:o_work_v].reshape((3, k))
    return (
        state[0],
        state[1],
        tops[0],
        tops[1],
        buf[o_mass:o_par],
        buf[o_par:o_tau],
        buf[o_tau:o_force],
        buf[o_force:o_count],
        buf[o_count:o_table],
        table[0],
        table[1],
        table[2],
        buf[o_work_v:o_work_s].reshape((N_WORK_VECTORS, n, 3)),
        buf[o_work_s:o_samples].reshape((N_WORK_SCALARS, n)),
        buf[o_samples:size].reshape((4, 3, 3)),
    )


@_jit
def state_is_finite(buf):
    """True if the node positions and velocities of the model buffer `buf` are all finite."""
    q, v = buffer_views(buf)[:2]
    for j in range(q.shape[0]):
        for k in range(3):
            if not (math.isfinite(q[j, k]) and math.isfinite(v[j, k])):
                return False
    return True


tow_point_force = _jit_inline(tow_point_force_formula)


@_jit
def tow_point_forces(top_p, top_v, top_a, first, tension, par, tz, te, tn, out):
    """:func:`tow_point_force` over a history: rows (k, 3) of the tow point and node 1, `tension` (k,)."""
    for i in range(top_p.shape[0]):
        tow_point_force(top_p[i], top_v[i], top_a[i], first[i], tension[i], par, tz, te, tn, out[i])


tow_force = _jit_inline(tow_force_formula)


_KERNELS = (
    "node_forces",
    "single_node_scratch",
    "single_node_force",
    "accelerations",
    "rk4",
    "solve_tridiagonal",
    "hermite",
    "host_step",
    "buffer_views",
    "tow_force",
    "tow_point_force",
    "tow_point_forces",
    "state_is_finite",
    "fastest_rate",
)


# COMPILED: the kernels compiled by numba (the default path of :class:`cosim.physics.cable.CableModel`);
# REFERENCE: the same source run as ordinary Python, the readable reference path.
COMPILED, REFERENCE = compiled_and_reference(globals(), "cosim.physics.cable._kernels_reference", _KERNELS)
