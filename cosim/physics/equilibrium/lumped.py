"""Lumped relative equilibria: the recursion from the drogue up, with the cable's own force kernel."""

from __future__ import annotations

import math

import numba
import numpy as np

from cosim.physics.cable import CableModel
from cosim.physics.cable import kernels as K
from cosim.physics.equilibrium.solution import (
    RelativeEquilibrium,
    equilibrium_from_arrays,
    rigid_acceleration,
    rigid_mass_acceleration_xy,
    rigid_velocity,
    rigid_velocity_xy,
    solve_drogue_altitude,
)
from cosim.physics.equilibrium.stability import is_stable, lumped_stability

#: Relative tolerance of the per-node drag-direction fixed point (Newton).
NODE_TOLERANCE = 1e-13
#: A recursion whose node balances leave a larger relative residual is rejected (no solution).
ACCEPT_RESIDUAL = 1e-9

# ---------------------------------------------------------------------- lumped recursion kernel
# The recursion is compiled with numba and calls the cable's own compiled force kernel, so that
# the forces are exactly those that CableModel integrates.
_single_node_force = K.COMPILED.single_node_force
_single_node_scratch = K.COMPILED.single_node_scratch
_njit = numba.njit(cache=True, fastmath=False)


@_njit
def _norm3(x):
    return math.sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2])


@_njit
def _node_force(u, node, out):
    """External force on one node whose link has unit tangent `u`, into `out` (3,).

    `node` is (position, velocity, link length l, mass, the kernels' parameters and wind table,
    the scratch of the single-node kernel); the node above is at position + l u.
    """
    qi, vi, l, mass, par, tz, te, tn, scratch = node
    _single_node_force(qi, vi, l * u[0], l * u[1], l * u[2], mass, par, tz, te, tn, scratch, out)


@_njit
def _perpendicular(u, b, node, fu, g):
    """For a link direction `u`, F = B - f(u): returns (tension F.u, |F - (F.u) u|).

    `node` as for :func:`_node_force`. `fu` receives f(u) and `g` the part of F perpendicular
    to u; the node balance T = B - f(T/|T|) holds exactly when that part vanishes and the
    tension F.u is positive.
    """
    _node_force(u, node, fu)
    tau = 0.0
    for k in range(3):
        g[k] = b[k] - fu[k]
        tau += g[k] * u[k]
    for k in range(3):
        g[k] -= tau * u[k]
    return tau, _norm3(g)


@_njit
def _solve_node(u, b, node, fu):
    """Solve T = B - f(T/|T|) for the link direction `u` (in place, starting from its value).

    Newton's method on the unit sphere, in a chart of two tangent coordinates, with a
    finite-difference Jacobian and a backtracking line search that keeps the tension
    positive. Returns (tension, relative residual |T - B + f(u)| / max(|B|, |f|, tension)).
    """
    g = np.empty(3)
    gk = np.empty(3)
    uk = np.empty(3)
    ut = np.empty(3)
    fk = np.empty(3)
    e1 = np.empty(3)
    e2 = np.empty(3)
    jac = np.empty((2, 2))
    rhs = np.empty(2)
    # one fixed-point sweep from the guess: u <- (B - f(u)) / |B - f(u)|
    _node_force(u, node, fu)
    for k in range(3):
        uk[k] = b[k] - fu[k]
    nk = _norm3(uk)
    if nk > 0.0:
        for k in range(3):
            u[k] = uk[k] / nk
    tau, res = _perpendicular(u, b, node, fu, g)
    for _ in range(60):
        scale = max(_norm3(b), _norm3(fu), abs(tau))
        if res <= NODE_TOLERANCE * scale and tau > 0.0:
            break
        # tangent basis e1, e2 of the sphere at u
        ax = 0
        if abs(u[1]) < abs(u[ax]):
            ax = 1
        if abs(u[2]) < abs(u[ax]):
            ax = 2
        for k in range(3):
            e1[k] = -u[ax] * u[k]
        e1[ax] += 1.0
        n1 = _norm3(e1)
        for k in range(3):
            e1[k] /= n1
        e2[0] = u[1] * e1[2] - u[2] * e1[1]
        e2[1] = u[2] * e1[0] - u[0] * e1[2]
        e2[2] = u[0] * e1[1] - u[1] * e1[0]
        r0 = g[0] * e1[0] + g[1] * e1[1] + g[2] * e1[2]
        r1 = g[0] * e2[0] + g[1] * e2[1] + g[2] * e2[2]
        h = 1e-7
        for c in range(2):
            for k in range(3):
                uk[k] = u[k] + h * (e1[k] if c == 0 else e2[k])
            nk = _norm3(uk)
            for k in range(3):
                uk[k] /= nk
            _perpendicular(uk, b, node, fk, gk)
            jac[0, c] = (gk[0] * e1[0] + gk[1] * e1[1] + gk[2] * e1[2] - r0) / h
            jac[1, c] = (gk[0] * e2[0] + gk[1] * e2[1] + gk[2] * e2[2] - r1) / h
        rhs[0] = -r0
        rhs[1] = -r1
        det = jac[0, 0] * jac[1, 1] - jac[0, 1] * jac[1, 0]
        if det == 0.0:
            break
        da = (rhs[0] * jac[1, 1] - rhs[1] * jac[0, 1]) / det
        db = (jac[0, 0] * rhs[1] - jac[1, 0] * rhs[0]) / det
        size = math.sqrt(da * da + db * db)
        alpha = 1.0 if size < 0.5 else 0.5 / size
        accepted = False
        for _ls in range(40):
            for k in range(3):
                ut[k] = u[k] + alpha * (da * e1[k] + db * e2[k])
            nk = _norm3(ut)
            for k in range(3):
                ut[k] /= nk
            tau_t, res_t = _perpendicular(ut, b, node, fk, gk)
            if tau_t > 0.0 and res_t < (1.0 - 1e-4 * alpha) * res:
                accepted = True
                break
            alpha *= 0.5
        if not accepted:
            break  # stagnated at round-off level, or no solution near this branch
        for k in range(3):
            u[k] = ut[k]
            fu[k] = fk[k]
            g[k] = gk[k]
        tau = tau_t
        res = res_t
    return tau, res / max(_norm3(b), _norm3(fu), abs(tau))


@_njit
def _chain_up(qn, omega, l, masses, par_link, par_end, par_below, tz, te, tn, q_out, t_out, top_out):
    """Relative equilibrium from the drogue position `qn` up to the tow point.

    `par_below` are the parameters of a node's part of the link below it (the kernels' share set
    to 1 - s, no drogue; share 0 with the paper's lumping, where there is none): known before
    the node's own link is solved, it is moved to the right-hand side. Fills `q_out` (n, 3) node
    positions, `t_out` (n, 3) tension vectors T_j = tau_j t_j and
    `top_out` (3,). Returns the largest relative residual of the node force balances, or
    infinity when a tension vanishes (no equilibrium).
    """
    n = q_out.shape[0]
    qi = np.empty(3)
    vi = np.empty(3)
    b = np.empty(3)
    u = np.empty(3)
    fu = np.empty(3)
    scratch = _single_node_scratch()
    below_share = par_below[K.P_LOWER_SHARE]
    u[0] = 0.0
    u[1] = 0.0
    u[2] = 1.0
    worst = 0.0
    for k in range(3):
        qi[k] = qn[k]
    for i in range(n - 1, -1, -1):
        par = par_end if i == n - 1 else par_link
        vi[0], vi[1] = rigid_velocity_xy(omega, qi[0], qi[1])
        vi[2] = 0.0
        b[0], b[1] = rigid_mass_acceleration_xy(masses[i], omega, qi[0], qi[1])
        b[2] = 0.0
        if i < n - 1:
            for k in range(3):
                b[k] += t_out[i + 1, k]
            if below_share > 0.0:  # u still holds the link below's direction
                _node_force(u, (qi, vi, l, 0.0, par_below, tz, te, tn, scratch), fu)
                for k in range(3):
                    b[k] -= fu[k]
        # start from the direction of the link below (u still holds it)
        node = (qi, vi, l, masses[i], par, tz, te, tn, scratch)
        tau, res = _solve_node(u, b, node, fu)
        if res > worst:
            worst = res
        if not (tau > 0.0 and u[2] > 0.0):
            return np.inf
        for k in range(3):
            t_out[i, k] = tau * u[k]
            q_out[i, k] = qi[k]
            qi[k] = qi[k] + l * u[k]
    for k in range(3):
        top_out[k] = qi[k]
    return worst


class LumpedProblem:
    """The lumped recursion for one :class:`CableModel` (its masses, force kernel and parameters)."""

    def __init__(self, model: CableModel) -> None:
        if not model.wind.is_calm:
            raise ValueError("a relative equilibrium exists only without wind (the wind field is not calm)")
        self.model = model
        # The packed parameters of the cable's own force kernel, so that the recursion uses
        # exactly the forces that CableModel integrates; the drogue drag only acts on the last node.
        self.par_end = np.array(model.kernel_parameters)
        self.par_link = np.array(model.kernel_parameters)
        self.par_link[K.P_DROGUE_CDA] = 0.0
        self.par_below = np.array(self.par_link)
        self.par_below[K.P_LOWER_SHARE] = 1.0 - self.par_link[K.P_LOWER_SHARE]
        self.table = model.wind_table
        n = model.links
        self.q = np.empty((n, 3))
        self.t = np.empty((n, 3))
        self.top = np.empty(3)
        self.evaluations = 0

    def chain(self, drogue_radius_m: float, drogue_altitude_m: float, omega: float) -> float:
        """Run the recursion from the drogue at (r_d, 0, z_d); returns the worst residual."""
        self.evaluations += 1
        qn = np.array([drogue_radius_m, 0.0, drogue_altitude_m])
        m = self.model
        return _chain_up(
            qn, float(omega), m.link_length_m, m.masses_kg, self.par_link, self.par_end, self.par_below,
            *self.table, self.q, self.t, self.top,
        )  # fmt: skip

    def height(self, drogue_radius_m: float, drogue_altitude_m: float, omega: float) -> float:
        """Height of the tow point above the drogue [m] (NaN without an accepted solution)."""
        res = self.chain(drogue_radius_m, drogue_altitude_m, omega)
        return self.top[2] - drogue_altitude_m if res <= ACCEPT_RESIDUAL else math.nan


def lumped_from_drogue(
    model: CableModel,
    drogue_radius_m: float,
    omega_rad_s: float,
    towplane_altitude_m: float,
    *,
    stability: bool = False,
) -> RelativeEquilibrium:
    """Lumped relative equilibrium with the drogue on a given circle.

    Parameters
    ----------
    model : CableModel
        The cable (its lumping, forces, atmosphere and gravity are used as they are). Its wind
        must be calm.
    drogue_radius_m : float
        Drogue circle radius [m] (>= 0).
    omega_rad_s : float
        Rotation rate [rad/s].
    towplane_altitude_m : float
        Altitude of the tow point [m]; the drogue altitude is solved for.
    stability : bool
        Also compute the eigenvalues and the stability flag (:func:`lumped_stability`).

    Returns
    -------
    RelativeEquilibrium

    Raises
    ------
    ValueError
        If the wind is not calm, or no equilibrium with positive tensions exists.
    """
    problem = LumpedProblem(model)
    eq = lumped_solution(problem, drogue_radius_m, omega_rad_s, towplane_altitude_m, model.cable.length_m)
    if eq is None:
        raise ValueError(
            f"no lumped relative equilibrium with positive tensions for drogue radius {drogue_radius_m} m "
            f"at omega {omega_rad_s} rad/s"
        )
    if stability:
        eq.eigenvalues = lumped_stability(model, eq)
        eq.stable = is_stable(eq.eigenvalues)
    return eq


def lumped_solution(
    problem: LumpedProblem, r_d: float, omega: float, z_t: float, guess_height: float
) -> RelativeEquilibrium | None:
    """The lumped equilibrium with drogue radius `r_d` and its top at `z_t` (None if none)."""
    z_d = solve_drogue_altitude(lambda z: problem.height(r_d, z, omega), z_t, guess_height)
    if not math.isfinite(z_d):
        return None
    res = problem.chain(r_d, z_d, omega)
    top = problem.top
    tension = np.linalg.norm(problem.t[0])
    force = problem.model.force_on_towplane(
        top, rigid_velocity(omega, top), rigid_acceleration(omega, top), problem.q[0], tension
    )
    sol = equilibrium_from_arrays("lumped", omega, problem.q, problem.t, top, res)
    sol.tow_force_N = force
    return sol


