"""Loop-style kernels of the lumped-mass cable, compiled with numba or run as plain Python.

The same source is used twice: :data:`REFERENCE` runs it as ordinary Python (slow, readable,
debuggable) and :data:`COMPILED` runs it compiled by numba. Tests compare the two.

Conventions (DESIGN.md section 2): node 0 is the tow point (prescribed), nodes 1..n are
stored at rows 0..n-1. Link j joins node j-1 to node j; its unit tangent
u_j = (q_{j-1} - q_j)/|q_{j-1} - q_j| points up the cable. Node j carries the mass and the drag
of link j; node n also carries the drogue.

Packed scalar parameters ``par`` (indices given by the ``P_*`` constants) keep the call
signature short, which matters for numba's dispatch cost at 120 Hz.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from cosim.physics.atmosphere import density_formula, wind_formula
from cosim.physics.cable.forces import link_drag_coefficients, node_force
from cosim.physics.cable.stepping import fastest_rate_rad_s

# This file is executed twice: once as ``cosim.physics.cable.kernels`` with every kernel compiled by numba
# (module-level functions, so numba's on-disk cache is reused across processes), and once by
# :func:`_reference_kernels` as a separate module with ``_REFERENCE_MODE`` set, where ``_jit`` is
# the identity and the very same source runs as plain Python. The force law and the rate rule
# (:mod:`.forces`, :mod:`.stepping`) are numba ``register_jitable`` functions: compiled into the
# compiled kernels, plain Python in the reference ones.
if globals().get("_REFERENCE_MODE"):

    def _jit(func):
        return func

    _jit_inline = _jit

else:
    import numba

    _jit = numba.njit(cache=True, fastmath=False)
    # small helpers of the hot loops, inlined by numba itself (a plain call of a compiled helper
    # that takes arrays costs about as much as the helper's work: measured 1.8 -> 2.3 us per
    # node_forces at n = 20)
    _jit_inline = numba.njit(cache=True, fastmath=False, inline="always")

density = _jit(density_formula)
wind = _jit(wind_formula)
#: The cable's fastest rate (:func:`cosim.physics.cable.stepping.fastest_rate_rad_s`), for callers in Python.
fastest_rate = _jit(fastest_rate_rad_s)

P_LINK_LENGTH = 0
P_DIAMETER = 1
P_DRAG_NORMAL = 2
P_DRAG_TANGENTIAL = 3
P_DROGUE_CDA = 4
P_GRAVITY = 5
P_CONSTANT_DENSITY = 6
P_BAUMGARTE_OMEGA = 7
P_ALLOW_SLACK = 8
P_WIND_CODE = 9
P_WIND_EAST = 10
P_WIND_NORTH = 11
P_WIND_REF_ALT = 12
P_WIND_EXPONENT = 13
P_WIND_FLOOR = 14
N_PARAMS = 15


@_jit_inline
def link_vector(x, top, j):
    """The difference up one link: the node above minus the node in row j of `x` (nodes 1..n).

    Node 0, above row 0, is `top`. For positions or velocities.
    """
    if j == 0:
        return top[0] - x[0, 0], top[1] - x[0, 1], top[2] - x[0, 2]
    return x[j - 1, 0] - x[j, 0], x[j - 1, 1] - x[j, 1], x[j - 1, 2] - x[j, 2]


@_jit
def node_forces(q, v, q0, masses, par, tz, te, tn, f, u, dlen):
    """External force on each node (weight, cable drag, drogue drag) and link geometry.

    The force law is :func:`cosim.physics.cable.forces.node_force`. Fills `f` (n, 3), `u` (n, 3)
    unit tangents and `dlen` (n,) link lengths. Returns the largest drag rate
    rho*Cn*d*l*|v_rel|/m over the nodes [1/s] (for step-size control).
    """
    n = q.shape[0]
    l = par[P_LINK_LENGTH]
    code = int(par[P_WIND_CODE])
    drag_rate = 0.0
    for j in range(n):
        dx, dy, dz = link_vector(q, q0, j)
        length = math.sqrt(dx * dx + dy * dy + dz * dz)
        dlen[j] = length
        ux = dx / length
        uy = dy / length
        uz = dz / length
        u[j, 0] = ux
        u[j, 1] = uy
        u[j, 2] = uz
        z = q[j, 2]
        rho = density(z, par[P_CONSTANT_DENSITY])
        we, wn = wind(
            z,
            code,
            par[P_WIND_EAST],
            par[P_WIND_NORTH],
            par[P_WIND_REF_ALT],
            par[P_WIND_EXPONENT],
            par[P_WIND_FLOOR],
            tz,
            te,
            tn,
        )
        rx = v[j, 0] - we
        ry = v[j, 1] - wn
        rz = v[j, 2]
        c_n, c_t = link_drag_coefficients(rho, par[P_DIAMETER], par[P_DRAG_NORMAL], par[P_DRAG_TANGENTIAL], l)
        drogue_area = par[P_DROGUE_CDA] if j == n - 1 else 0.0
        weight = masses[j] * par[P_GRAVITY]
        f[j, 0], f[j, 1], f[j, 2] = node_force(c_n, c_t, rho, drogue_area, weight, rx, ry, rz, ux, uy, uz)
        speed = math.sqrt(rx * rx + ry * ry + rz * rz)
        rate = 2.0 * c_n * speed / masses[j]
        if rate > drag_rate:
            drag_rate = rate
    return drag_rate


@_jit
def single_node_scratch():
    """Work arrays of :func:`single_node_force`: allocate once, reuse for every call."""
    one_row = (np.empty((1, 3)), np.empty((1, 3)))
    return one_row + (np.empty(3), np.empty(1), np.empty((1, 3)), np.empty((1, 3)), np.empty(1))


@_jit
def single_node_force(qi, vi, dx, dy, dz, mass, par, tz, te, tn, scratch, out):
    """:func:`node_forces` for one node alone, into `out` (3,).

    The node is at `qi` (3,) with velocity `vi` (3,), the node above it at qi + (dx, dy, dz); it is
    the last node, so it carries the drogue of `par` (set its C_D A to 0 for none). `scratch` is
    :func:`single_node_scratch`'s.
    """
    qq, vv, q0, m, f, uu, dl = scratch
    for k in range(3):
        qq[0, k] = qi[k]
        vv[0, k] = vi[k]
    q0[0] = qi[0] + dx
    q0[1] = qi[1] + dy
    q0[2] = qi[2] + dz
    m[0] = mass
    node_forces(qq, vv, q0, m, par, tz, te, tn, f, uu, dl)
    for k in range(3):
        out[k] = f[0, k]


@_jit
def accelerations(q, v, q0, v0, a0, masses, par, tz, te, tn, acc, tau):
    """Node accelerations and link tensions of the inextensible cable.

    Solves the tridiagonal system from the twice-differentiated constraints
    |q_{j-1} - q_j|^2 = l^2, with Baumgarte stabilisation, in O(n) (Thomas algorithm).
    Fills `acc` (n, 3) and `tau` (n,). Returns (minimum raw tension [N], drag rate [1/s]).
    A negative raw tension means a slack link; with ``par[P_ALLOW_SLACK]`` set, such links
    are re-solved with zero tension (active set) instead.
    """
    n = q.shape[0]
    f = np.empty((n, 3))
    u = np.empty((n, 3))
    dlen = np.empty(n)
    drag_rate = node_forces(q, v, q0, masses, par, tz, te, tn, f, u, dlen)
    l = par[P_LINK_LENGTH]
    w = par[P_BAUMGARTE_OMEGA]
    lower = np.zeros(n)
    diag = np.zeros(n)
    upper = np.zeros(n)
    rhs = np.zeros(n)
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
        inv_m = 1.0 / masses[j]
        # - d_j . a_j contribution from the external force on node j
        r += (dx * f[j, 0] + dy * f[j, 1] + dz * f[j, 2]) * inv_m
        if j == 0:
            r -= dx * a0[0] + dy * a0[1] + dz * a0[2]
            diag[j] = -dl * inv_m
        else:
            inv_mp = 1.0 / masses[j - 1]
            r -= (dx * f[j - 1, 0] + dy * f[j - 1, 1] + dz * f[j - 1, 2]) * inv_mp
            diag[j] = -dl * (inv_mp + inv_m)
            lower[j] = (dx * u[j - 1, 0] + dy * u[j - 1, 1] + dz * u[j - 1, 2]) * inv_mp
        if j < n - 1:
            upper[j] = (dx * u[j + 1, 0] + dy * u[j + 1, 1] + dz * u[j + 1, 2]) * inv_m
        rhs[j] = r
    solve_tridiagonal(lower, diag, upper, rhs, tau)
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
            solve_tridiagonal(lower, diag, upper, rhs, tau)
        for j in range(n):
            if tau[j] < 0.0:
                tau[j] = 0.0
    for j in range(n):
        inv_m = 1.0 / masses[j]
        for k in range(3):
            below = tau[j + 1] * u[j + 1, k] if j < n - 1 else 0.0
            acc[j, k] = (f[j, k] + tau[j] * u[j, k] - below) * inv_m
    return min_tau, drag_rate


@_jit
def solve_tridiagonal(lower, diag, upper, rhs, x):
    """Thomas algorithm: lower[j] x[j-1] + diag[j] x[j] + upper[j] x[j+1] = rhs[j]."""
    n = diag.shape[0]
    c = np.empty(n)
    d = np.empty(n)
    c[0] = upper[0] / diag[0]
    d[0] = rhs[0] / diag[0]
    for j in range(1, n):
        den = diag[j] - lower[j] * c[j - 1]
        c[j] = upper[j] / den
        d[j] = (rhs[j] - lower[j] * d[j - 1]) / den
    x[n - 1] = d[n - 1]
    for j in range(n - 2, -1, -1):
        x[j] = d[j] - c[j] * x[j + 1]


@_jit_inline
def _stage(q, v, dq, dv, h, qs, vs):
    """An RK4 stage state: qs = q + h dq, vs = v + h dv."""
    for j in range(q.shape[0]):
        for k in range(3):
            qs[j, k] = q[j, k] + h * dq[j, k]
            vs[j, k] = v[j, k] + h * dv[j, k]


@_jit
def rk4(q, v, top_p, top_v, top_a, dt, masses, par, tz, te, tn, tau_out):
    """One classical RK4 step of the cable under prescribed top motion.

    `top_p`, `top_v`, `top_a` are (3, 3): the tow point at t, t + dt/2 and t + dt.
    Updates `q`, `v` in place and fills `tau_out` with the tensions at the end state.
    Returns (minimum raw tension over all stages [N], largest drag rate [1/s]).
    """
    n = q.shape[0]
    k1v = np.empty((n, 3))
    k2v = np.empty((n, 3))
    k3v = np.empty((n, 3))
    k4v = np.empty((n, 3))
    tau = np.empty(n)
    qs = np.empty((n, 3))
    vs = np.empty((n, 3))
    m1, r1 = accelerations(q, v, top_p[0], top_v[0], top_a[0], masses, par, tz, te, tn, k1v, tau)
    h = 0.5 * dt
    _stage(q, v, v, k1v, h, qs, vs)
    k2q = vs.copy()
    m2, r2 = accelerations(qs, vs, top_p[1], top_v[1], top_a[1], masses, par, tz, te, tn, k2v, tau)
    _stage(q, v, k2q, k2v, h, qs, vs)
    k3q = vs.copy()
    m3, r3 = accelerations(qs, vs, top_p[1], top_v[1], top_a[1], masses, par, tz, te, tn, k3v, tau)
    _stage(q, v, k3q, k3v, dt, qs, vs)
    k4q = vs.copy()
    m4, r4 = accelerations(qs, vs, top_p[2], top_v[2], top_a[2], masses, par, tz, te, tn, k4v, tau)
    s = dt / 6.0
    for j in range(n):
        for k in range(3):
            q[j, k] += s * (v[j, k] + 2.0 * k2q[j, k] + 2.0 * k3q[j, k] + k4q[j, k])
            v[j, k] += s * (k1v[j, k] + 2.0 * k2v[j, k] + 2.0 * k3v[j, k] + k4v[j, k])
    m5, r5 = accelerations(q, v, top_p[2], top_v[2], top_a[2], masses, par, tz, te, tn, k1v, tau_out)
    return min(m1, m2, m3, m4, m5), max(r1, r2, r3, r4, r5)


def quintic_basis_formula(s, T):
    """Quintic Hermite basis on an interval of length T at fraction `s` (scalar or array).

    Returns (b, db, ddb): the weights of (p0, v0, a0, p1, v1, a1) for the position, velocity and
    acceleration. Plain arithmetic, so it serves numpy arrays and compiles under numba.
    """
    s2 = s * s
    s3 = s2 * s
    s4 = s3 * s
    s5 = s4 * s
    b = (
        1 - 10 * s3 + 15 * s4 - 6 * s5,
        (s - 6 * s3 + 8 * s4 - 3 * s5) * T,
        (0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5) * T * T,
        10 * s3 - 15 * s4 + 6 * s5,
        (-4 * s3 + 7 * s4 - 3 * s5) * T,
        (0.5 * s3 - s4 + 0.5 * s5) * T * T,
    )
    db = (
        (-30 * s2 + 60 * s3 - 30 * s4) / T,
        1 - 18 * s2 + 32 * s3 - 15 * s4,
        (s - 4.5 * s2 + 6 * s3 - 2.5 * s4) * T,
        (30 * s2 - 60 * s3 + 30 * s4) / T,
        -12 * s2 + 28 * s3 - 15 * s4,
        (1.5 * s2 - 4 * s3 + 2.5 * s4) * T,
    )
    ddb = (
        (-60 * s + 180 * s2 - 120 * s3) / T**2,
        (-36 * s + 96 * s2 - 60 * s3) / T,
        1 - 9 * s + 18 * s2 - 10 * s3,
        (60 * s - 180 * s2 + 120 * s3) / T**2,
        (-24 * s + 84 * s2 - 60 * s3) / T,
        3 * s - 12 * s2 + 10 * s3,
    )
    return b, db, ddb


quintic_basis = _jit(quintic_basis_formula)


@_jit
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
def host_step(q, v, top0, top1, has_acc, T, substeps, masses, par, tz, te, tn, tau_out, force_out):
    """Advance the cable over one host step T in `substeps` RK4 steps (tow point interpolated).

    When the end acceleration is unknown (`has_acc` false) it is taken from the cubic
    interpolant and written into ``top1[2]``. Returns (minimum raw tension [N], the
    fastest rate of the cable [1/s] for choosing the next step's sub-step count). `force_out`
    receives the force on the tow point, -tau_1 u_1, at the end of the step.
    """
    tp = np.empty((3, 3))
    tv = np.empty((3, 3))
    ta = np.empty((3, 3))
    sample = np.empty((3, 3))
    h = T / substeps
    min_tau = np.inf
    rate = 0.0
    for i in range(substeps):
        for stage in range(3):
            hermite(top0, top1, has_acc, T, (i + 0.5 * stage) / substeps, sample)
            for k in range(3):
                tp[stage, k] = sample[0, k]
                tv[stage, k] = sample[1, k]
                ta[stage, k] = sample[2, k]
        m, r = rk4(q, v, tp, tv, ta, h, masses, par, tz, te, tn, tau_out)
        if m < min_tau:
            min_tau = m
        if r > rate:
            rate = r
    if not has_acc:
        for k in range(3):
            top1[2, k] = ta[2, k]
    rate = fastest_rate_rad_s(tau_out, masses, par[P_LINK_LENGTH], rate, par[P_BAUMGARTE_OMEGA])
    tow_force(top1[0], q[0], tau_out[0], force_out)
    return min_tau, rate


@_jit
def tow_force(top, first, tension, out):
    """The cable's force on the tow point, F_tow = -tau_1 u_1, into `out` (3,).

    `top` is the tow point, `first` node 1 and `tension` tau_1; u_1 points from node 1 to the
    tow point.
    """
    dx = top[0] - first[0]
    dy = top[1] - first[1]
    dz = top[2] - first[2]
    scale = -tension / math.sqrt(dx * dx + dy * dy + dz * dz)
    out[0] = scale * dx
    out[1] = scale * dy
    out[2] = scale * dz


_KERNELS = (
    "node_forces",
    "single_node_scratch",
    "single_node_force",
    "accelerations",
    "rk4",
    "solve_tridiagonal",
    "hermite",
    "host_step",
    "tow_force",
    "fastest_rate",
)


def _reference_kernels() -> SimpleNamespace:
    """The kernels of this same file executed as plain Python (a second module, no numba)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("cosim.physics.cable._kernels_reference", __file__)
    module = importlib.util.module_from_spec(spec)
    module._REFERENCE_MODE = True
    spec.loader.exec_module(module)
    return SimpleNamespace(**{name: getattr(module, name) for name in _KERNELS})


#: The kernels compiled by numba (the default path of :class:`cosim.physics.cable.CableModel`).
COMPILED = SimpleNamespace(**{name: globals()[name] for name in _KERNELS})
if globals().get("_REFERENCE_MODE"):
    REFERENCE = COMPILED
else:
    #: The same source run as ordinary Python: the readable reference path.
    REFERENCE = _reference_kernels()
