"""Relative equilibria of a towed cable whose top circles at a constant rate.

In a relative equilibrium the whole cable turns rigidly at the towplane's rate omega about the
vertical axis through the orbit centre: every node moves on a horizontal circle, with velocity
omega z x q and acceleration -omega^2 (x, y, 0). Such states exist only without wind (a wind
breaks the rotational symmetry).

Two models are solved, both from the drogue up, as in the flatness recursion of DESIGN.md
section 3:

- **lumped**: exactly the model of :mod:`cosim.cable` (the paper's lumping, the same force
  kernel). Node by node, T_j = m_j a_j + T_{j+1} - f_j(t_j) with t_j = T_j/|T_j|, a small
  fixed point in the drag direction solved by Newton's method, then q_{j-1} = q_j + l t_j.
- **continuum** (Skop and Choo): the arclength ODE of the inextensible string,
  dr/ds = T/|T| and dT/ds = mu a - f', integrated with :func:`scipy.integrate.solve_ivp` from
  the drogue (s = 0) up to the tow point (s = L), with the same force laws per unit length and
  the same drogue boundary condition.

The drogue altitude is not known in advance (the ISA density varies with altitude): it is
found by a 1-D root so that the top of the cable ends at the towplane's altitude.

Given the towplane orbit, :func:`solve_orbit` finds **every** drogue radius that matches it, by
scanning the drogue radius and bracketing sign changes (the top radius is not monotone in the
drogue radius, and several equilibria can coexist). :func:`lumped_stability` linearises the
lumped dynamics in the rotating frame and returns its eigenvalues.

Frame of a solution: co-rotating, at t = 0, with the drogue on the +x axis and the orbit centre
at the origin; :meth:`RelativeEquilibrium.inertial_state` gives the inertial (ENU) state at any
time, ready for :meth:`cosim.cable.CableModel.init`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import null_space
from scipy.optimize import brentq, minimize_scalar

from . import cable_kernels as K
from .atmosphere import Atmosphere
from .cable import CableModel, CableParameters, DrogueParameters

#: Relative tolerance of the per-node drag-direction fixed point (Newton).
NODE_TOLERANCE = 1e-13
#: A recursion whose node balances leave a larger relative residual is rejected (no solution).
ACCEPT_RESIDUAL = 1e-9
#: Tolerance on the top altitude when solving for the drogue altitude [m].
ALTITUDE_TOLERANCE_M = 1e-9
#: Default upper end of the drogue-radius scan, as a multiple of the towplane radius.
SCAN_RANGE_FACTOR = 2.0
#: Default number of drogue-radius samples in the :func:`solve_orbit` scan (lumped model).
SCAN_POINTS_LUMPED = 600
#: Default number of samples for the continuum scan (each sample is an ODE solve).
SCAN_POINTS_CONTINUUM = 150
#: A real part above ``STABILITY_TOLERANCE * max|lambda|`` counts as unstable.
STABILITY_TOLERANCE = 1e-7


@dataclass
class RelativeEquilibrium:
    """A cable turning rigidly at rate omega about the vertical axis through the orbit centre.

    Positions are given in the co-rotating frame at t = 0, with the drogue on the +x axis and
    the orbit centre at the origin (ENU axes, z altitude above sea level).

    Attributes
    ----------
    model : {"lumped", "continuum"}
        Which cable model the solution belongs to.
    omega_rad_s : float
        Rotation rate about +z [rad/s] (positive: counter-clockwise seen from above).
    drogue_radius_m, towplane_radius_m : float
        Horizontal distances of the drogue and the tow point from the axis [m].
    towplane_airspeed_m_s : float
        omega * R_t, the tow point's speed (equal to its airspeed: there is no wind) [m/s].
    towplane_altitude_m, drogue_altitude_m : float
        Altitudes above sea level [m].
    height_m : float
        Towplane altitude minus drogue altitude [m].
    top_tension_N : float
        Tension at the tow point, the magnitude of the force on the towplane [N] (lumped: the
        top link's tension tau_1).
    top_tension_elevation_deg : float
        Angle of the cable at the tow point below the horizontal [deg].
    tensions_N : numpy.ndarray, shape (n,)
        Tension of link j at node j, j = 1..n (continuum: tension at the sampled nodes).
    positions_m : numpy.ndarray, shape (n, 3)
        Nodes 1..n (continuum: the points at arclength j L/n below the tow point).
    top_position_m : numpy.ndarray, shape (3,)
        The tow point (node 0).
    stable : bool or None
        Stability of the lumped equilibrium: no eigenvalue with a real part above the
        finite-difference noise (see :func:`is_stable`; a conservative, drag-free chain counts
        as stable). None for continuum solutions or when not computed.
    eigenvalues : numpy.ndarray or None
        Eigenvalues [1/s] of the linearised lumped dynamics in the rotating frame, restricted to
        the tangent space of the length constraints.
    phase_lead_rad : float
        Angle by which the tow point leads the drogue about +z [rad].
    residual : float
        Largest relative force residual of the recursion (lumped) or the ODE's relative
        tolerance (continuum).
    """

    model: str
    omega_rad_s: float
    drogue_radius_m: float
    towplane_radius_m: float
    towplane_airspeed_m_s: float
    towplane_altitude_m: float
    drogue_altitude_m: float
    height_m: float
    top_tension_N: float
    top_tension_elevation_deg: float
    tensions_N: np.ndarray
    positions_m: np.ndarray
    top_position_m: np.ndarray
    stable: bool | None = None
    eigenvalues: np.ndarray | None = field(default=None, repr=False)
    phase_lead_rad: float = 0.0
    residual: float = 0.0

    @property
    def period_s(self) -> float:
        """Orbit period 2 pi / omega [s] (infinite for omega = 0)."""
        return 2.0 * math.pi / self.omega_rad_s if self.omega_rad_s != 0 else math.inf

    def inertial_state(
        self, time_s: float, phase_rad: float = 0.0
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The rigidly rotating state at `time_s` in the inertial ENU frame.

        Parameters
        ----------
        time_s : float
            Time [s]; the frame is rotated by ``omega * time_s + phase_rad`` about +z.
        phase_rad : float
            Extra rotation about +z [rad].

        Returns
        -------
        top_p, top_v, top_a : numpy.ndarray, shape (3,)
            Tow point position, velocity, acceleration.
        q, v : numpy.ndarray, shape (n, 3)
            Node positions and velocities, ready for :meth:`cosim.cable.CableModel.init`.
        """
        w = self.omega_rad_s
        angle = w * time_s + phase_rad
        c, s = math.cos(angle), math.sin(angle)
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        top_p = rot @ self.top_position_m
        q = self.positions_m @ rot.T
        return top_p, _rigid_velocity(w, top_p), _rigid_acceleration(w, top_p), q, _rigid_velocity(w, q)

    def top_motion(self, phase_rad: float = 0.0):
        """The tow point's circle as a callable ``t -> (p, v, a)`` for :meth:`CableModel.simulate`."""
        w = self.omega_rad_s
        radius = self.towplane_radius_m
        angle0 = math.atan2(self.top_position_m[1], self.top_position_m[0]) + phase_rad
        z = self.top_position_m[2]

        def motion(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            t = np.asarray(t, float)
            a = w * t + angle0
            c, s = np.cos(a), np.sin(a)
            p = np.stack([radius * c, radius * s, np.full_like(t, z)], axis=-1)
            v = np.stack([-w * radius * s, w * radius * c, np.zeros_like(t)], axis=-1)
            acc = np.stack([-w * w * radius * c, -w * w * radius * s, np.zeros_like(t)], axis=-1)
            return p, v, acc

        return motion


def _rigid_velocity(omega: float, q: np.ndarray) -> np.ndarray:
    """omega z x q for points q (..., 3)."""
    v = np.zeros_like(q, dtype=float)
    v[..., 0] = -omega * q[..., 1]
    v[..., 1] = omega * q[..., 0]
    return v


def _rigid_acceleration(omega: float, q: np.ndarray) -> np.ndarray:
    """-omega^2 (x, y, 0) for points q (..., 3)."""
    a = np.zeros_like(q, dtype=float)
    a[..., 0] = -omega * omega * q[..., 0]
    a[..., 1] = -omega * omega * q[..., 1]
    return a


# ---------------------------------------------------------------------- lumped recursion kernel
# The recursion is compiled with numba and calls the cable's own compiled force kernel, so that
# the forces are exactly those that CableModel integrates.
_node_forces = K.COMPILED.node_forces


def _njit(func):
    import numba

    return numba.njit(cache=True, fastmath=False)(func)


@_njit
def _norm3(x):
    return math.sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2])


@_njit
def _node_force(qi, vi, u, l, mass, par, tz, te, tn, qq, vv, q0, f, uu, dl, out):
    """External force on one node whose link has unit tangent `u`, into `out` (3,)."""
    for k in range(3):
        qq[0, k] = qi[k]
        vv[0, k] = vi[k]
        q0[k] = qi[k] + l * u[k]
    _node_forces(qq, vv, q0, mass, par, tz, te, tn, f, uu, dl)
    for k in range(3):
        out[k] = f[0, k]


@_njit
def _perpendicular(u, b, qi, vi, l, mass, par, tz, te, tn, qq, vv, q0, f, uu, dl, fu, g):
    """For a link direction `u`, F = B - f(u): returns (tension F.u, |F - (F.u) u|).

    `fu` receives f(u) and `g` the part of F perpendicular to u; the node balance
    T = B - f(T/|T|) holds exactly when that part vanishes and the tension F.u is positive.
    """
    _node_force(qi, vi, u, l, mass, par, tz, te, tn, qq, vv, q0, f, uu, dl, fu)
    tau = 0.0
    for k in range(3):
        g[k] = b[k] - fu[k]
        tau += g[k] * u[k]
    for k in range(3):
        g[k] -= tau * u[k]
    return tau, _norm3(g)


@_njit
def _solve_node(u, b, qi, vi, l, mass, par, tz, te, tn, qq, vv, q0, f, uu, dl, fu):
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
    _node_force(qi, vi, u, l, mass, par, tz, te, tn, qq, vv, q0, f, uu, dl, fu)
    for k in range(3):
        uk[k] = b[k] - fu[k]
    nk = _norm3(uk)
    if nk > 0.0:
        for k in range(3):
            u[k] = uk[k] / nk
    tau, res = _perpendicular(u, b, qi, vi, l, mass, par, tz, te, tn, qq, vv, q0, f, uu, dl, fu, g)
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
            _perpendicular(uk, b, qi, vi, l, mass, par, tz, te, tn, qq, vv, q0, f, uu, dl, fk, gk)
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
            tau_t, res_t = _perpendicular(
                ut, b, qi, vi, l, mass, par, tz, te, tn, qq, vv, q0, f, uu, dl, fk, gk
            )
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
def _chain_up(qn, omega, l, masses, par_link, par_end, tz, te, tn, q_out, t_out, top_out):
    """Relative equilibrium from the drogue position `qn` up to the tow point.

    Fills `q_out` (n, 3) node positions, `t_out` (n, 3) tension vectors T_j = tau_j t_j and
    `top_out` (3,). Returns the largest relative residual of the node force balances, or
    infinity when a tension vanishes (no equilibrium).
    """
    n = q_out.shape[0]
    qq = np.empty((1, 3))
    vv = np.empty((1, 3))
    q0 = np.empty(3)
    f = np.empty((1, 3))
    uu = np.empty((1, 3))
    dl = np.empty(1)
    mass = np.empty(1)
    qi = np.empty(3)
    vi = np.empty(3)
    b = np.empty(3)
    u = np.empty(3)
    fu = np.empty(3)
    u[0] = 0.0
    u[1] = 0.0
    u[2] = 1.0
    worst = 0.0
    for k in range(3):
        qi[k] = qn[k]
    for i in range(n - 1, -1, -1):
        par = par_end if i == n - 1 else par_link
        mass[0] = masses[i]
        vi[0] = -omega * qi[1]
        vi[1] = omega * qi[0]
        vi[2] = 0.0
        b[0] = -masses[i] * omega * omega * qi[0]
        b[1] = -masses[i] * omega * omega * qi[1]
        b[2] = 0.0
        if i < n - 1:
            for k in range(3):
                b[k] += t_out[i + 1, k]
        # start from the direction of the link below (u still holds it)
        tau, res = _solve_node(u, b, qi, vi, l, mass, par, tz, te, tn, qq, vv, q0, f, uu, dl, fu)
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


@_njit
def _string_rhs(y, omega, mu, par, tz, te, tn, out):
    """Right-hand side of the arclength ODE: dr/ds = T/|T|, dT/ds = mu a - f'(r, v, t).

    f' is the cable's force per unit length, from the force kernel with a unit link
    (`par` has link length 1 and no drogue).
    """
    qq = np.empty((1, 3))
    vv = np.empty((1, 3))
    q0 = np.empty(3)
    f = np.empty((1, 3))
    uu = np.empty((1, 3))
    dl = np.empty(1)
    mass = np.empty(1)
    mass[0] = mu
    tension = math.sqrt(y[3] * y[3] + y[4] * y[4] + y[5] * y[5])
    for k in range(3):
        qq[0, k] = y[k]
        q0[k] = y[k] + y[3 + k] / tension
    vv[0, 0] = -omega * y[1]
    vv[0, 1] = omega * y[0]
    vv[0, 2] = 0.0
    _node_forces(qq, vv, q0, mass, par, tz, te, tn, f, uu, dl)
    for k in range(3):
        out[k] = y[3 + k] / tension
    out[3] = -mu * omega * omega * y[0] - f[0, 0]
    out[4] = -mu * omega * omega * y[1] - f[0, 1]
    out[5] = -f[0, 2]


class _LumpedProblem:
    """The lumped recursion for one :class:`CableModel` (its masses, force kernel and parameters)."""

    def __init__(self, model: CableModel) -> None:
        if not model.wind.is_calm:
            raise ValueError("a relative equilibrium exists only without wind (the wind field is not calm)")
        self.model = model
        # The packed parameters of the cable's own force kernel, so that the recursion uses
        # exactly the forces of cable.py; the drogue drag only acts on the last node.
        self.par_end = np.array(model.kernel_parameters)
        self.par_link = np.array(model.kernel_parameters)
        self.par_link[K.P_DROGUE_CDA] = 0.0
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
            qn, float(omega), m.link_length_m, m.masses_kg, self.par_link, self.par_end,
            *self.table, self.q, self.t, self.top,
        )  # fmt: skip

    def height(self, drogue_radius_m: float, drogue_altitude_m: float, omega: float) -> float:
        res = self.chain(drogue_radius_m, drogue_altitude_m, omega)
        return self.top[2] - drogue_altitude_m if res <= ACCEPT_RESIDUAL else math.nan


def _solve_drogue_altitude(
    height, towplane_altitude_m: float, guess_height_m: float, tolerance_m: float = ALTITUDE_TOLERANCE_M
) -> float:
    """Drogue altitude z with z + height(z) = towplane altitude.

    `height(z)` depends on z only through the density, so g(z) = z + height(z) - z_t has a slope
    near 1 and the secant method converges in a few steps. The iteration is safeguarded: a
    step into a region where `height` has no solution (NaN) is halved, and once a sign change
    is bracketed, steps leaving the bracket are replaced by bisection. `tolerance_m` must
    exceed the noise of `height` (an ODE solution is only as exact as its tolerance).
    """
    z_t = towplane_altitude_m

    def g(z: float) -> float:
        return z + height(z) - z_t

    z0 = math.nan
    for h0 in (guess_height_m, 0.5 * guess_height_m, 0.0):
        g0 = g(z_t - h0)
        if math.isfinite(g0):
            z0 = z_t - h0
            break
    if not math.isfinite(z0):
        return math.nan
    if abs(g0) <= tolerance_m:
        return z0
    lo = hi = math.nan  # bracket: g(lo) < 0 < g(hi)
    if g0 < 0:
        lo = z0
    else:
        hi = z0
    z1 = z0 - g0
    for _ in range(100):
        g1 = g(z1)
        halvings = 0
        while not math.isfinite(g1) and halvings < 40:
            z1 = z0 + 0.5 * (z1 - z0)
            g1 = g(z1)
            halvings += 1
        if not math.isfinite(g1):
            return math.nan
        if abs(g1) <= tolerance_m:
            return z1
        if g1 < 0:
            lo = z1 if not (lo > z1) else lo
        else:
            hi = z1 if not (hi < z1) else hi
        z2 = z1 - g1 * (z1 - z0) / (g1 - g0) if g1 != g0 else z1 - g1
        if math.isfinite(lo) and math.isfinite(hi) and not (min(lo, hi) < z2 < max(lo, hi)):
            z2 = 0.5 * (lo + hi)
        if abs(z2 - z1) <= 1e-14 * max(1.0, abs(z1)):
            return z1 if abs(g1) <= 1e3 * tolerance_m else math.nan  # stagnated at round-off
        z0, g0, z1 = z1, g1, z2
    return math.nan


def _equilibrium_from_arrays(
    kind: str,
    omega: float,
    q: np.ndarray,
    tension_vectors: np.ndarray,
    top: np.ndarray,
    residual: float,
    top_tension: np.ndarray | None = None,
) -> RelativeEquilibrium:
    """Assemble a solution; `top_tension` is the tension vector at the tow point (default T_1)."""
    tau = np.linalg.norm(tension_vectors, axis=1)
    top_t = tension_vectors[0] if top_tension is None else np.asarray(top_tension)
    top_tau = float(np.linalg.norm(top_t))
    t1 = top_t / top_tau
    r_t = math.hypot(top[0], top[1])
    r_d = math.hypot(q[-1, 0], q[-1, 1])
    lead = math.atan2(top[1], top[0]) - math.atan2(q[-1, 1], q[-1, 0])
    return RelativeEquilibrium(
        model=kind,
        omega_rad_s=float(omega),
        drogue_radius_m=r_d,
        towplane_radius_m=r_t,
        towplane_airspeed_m_s=abs(omega) * r_t,
        towplane_altitude_m=float(top[2]),
        drogue_altitude_m=float(q[-1, 2]),
        height_m=float(top[2] - q[-1, 2]),
        top_tension_N=top_tau,
        top_tension_elevation_deg=math.degrees(math.atan2(t1[2], math.hypot(t1[0], t1[1]))),
        tensions_N=tau,
        positions_m=np.array(q),
        top_position_m=np.array(top),
        phase_lead_rad=(lead + math.pi) % (2 * math.pi) - math.pi,
        residual=float(residual),
    )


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
    problem = _LumpedProblem(model)
    eq = _lumped_solution(problem, drogue_radius_m, omega_rad_s, towplane_altitude_m, model.cable.length_m)
    if eq is None:
        raise ValueError(
            f"no lumped relative equilibrium with positive tensions for drogue radius {drogue_radius_m} m "
            f"at omega {omega_rad_s} rad/s"
        )
    if stability:
        eq.eigenvalues = lumped_stability(model, eq)
        eq.stable = is_stable(eq.eigenvalues)
    return eq


def _lumped_solution(
    problem: _LumpedProblem, r_d: float, omega: float, z_t: float, guess_height: float
) -> RelativeEquilibrium | None:
    z_d = _solve_drogue_altitude(lambda z: problem.height(r_d, z, omega), z_t, guess_height)
    if not math.isfinite(z_d):
        return None
    res = problem.chain(r_d, z_d, omega)
    return _equilibrium_from_arrays("lumped", omega, problem.q, problem.t, problem.top, res)


# ---------------------------------------------------------------------- continuum (Skop & Choo)
class _ContinuumProblem:
    """The arclength ODE of the inextensible string, with the cable model's force laws.

    The force per unit length is that of a one-link :class:`CableModel` of unit length
    (weight mu g and the normal/tangential drag of cable.py), and the drogue's weight and drag
    come from a zero-diameter unit link carrying the drogue, so both force laws are exactly
    those of :mod:`cosim.cable`.
    """

    def __init__(
        self,
        cable: CableParameters,
        drogue: DrogueParameters,
        atmosphere: Atmosphere | None,
        gravity: float,
        rtol: float = 1e-11,
    ) -> None:
        atmosphere = atmosphere or Atmosphere()
        unit = CableParameters(
            length_m=1.0,
            links=1,
            linear_density_kg_m=cable.linear_density_kg_m,
            diameter_m=cable.diameter_m,
            drag_normal=cable.drag_normal,
            drag_tangential=cable.drag_tangential,
        )
        bare = CableParameters(
            length_m=1.0, links=1, linear_density_kg_m=cable.linear_density_kg_m, diameter_m=0.0
        )
        no_drogue = DrogueParameters(mass_kg=0.0, diameter_m=0.0, drag_coefficient=0.0)
        self.per_length = CableModel(unit, no_drogue, atmosphere, gravity=gravity)
        # the unit link's packed kernel parameters (see _LumpedProblem), for the compiled RHS
        self._par = np.array(self.per_length.kernel_parameters)
        self._table = self.per_length.wind_table
        self.end = CableModel(bare, drogue, atmosphere, gravity=gravity)
        self.mu = cable.linear_density_kg_m
        self.length = cable.length_m
        self.links = cable.links
        self.drogue_mass = drogue.mass_kg
        self.gravity = gravity
        self.rtol = rtol
        self.evaluations = 0

    def drogue_tension(self, qn: np.ndarray, omega: float) -> np.ndarray:
        """T(0) = M a_d - f_drogue (the drogue's weight and drag, no cable)."""
        v = _rigid_velocity(omega, qn)
        f, _ = self.end.external_forces(qn + np.array([0.0, 0.0, 1.0]), qn[None, :], v[None, :])
        f_drogue = f[0] + np.array([0.0, 0.0, self.mu * self.gravity])  # remove the unit link's weight
        return self.drogue_mass * _rigid_acceleration(omega, qn) - f_drogue

    def rhs(self, _s: float, y: np.ndarray, omega: float) -> np.ndarray:
        out = np.empty(6)
        _string_rhs(y, omega, self.mu, self._par, *self._table, out)
        return out

    def integrate(self, r_d: float, z_d: float, omega: float, dense: bool = False, rtol: float | None = None):
        self.evaluations += 1
        qn = np.array([r_d, 0.0, z_d])
        y0 = np.concatenate([qn, self.drogue_tension(qn, omega)])
        rtol = self.rtol if rtol is None else rtol
        s_eval = np.linspace(0.0, self.length, self.links + 1) if dense else None

        def slack(_s, y, _omega):
            return y[5]

        slack.terminal = True
        sol = solve_ivp(
            self.rhs, (0.0, self.length), y0, method="DOP853", rtol=rtol, atol=rtol * 1e-3,
            args=(omega,), t_eval=s_eval, events=slack,
        )  # fmt: skip
        if sol.status != 0:
            return None
        return sol

    def height(self, r_d: float, z_d: float, omega: float, rtol: float | None = None) -> float:
        sol = self.integrate(r_d, z_d, omega, rtol=rtol)
        return math.nan if sol is None else sol.y[2, -1] - z_d

    def solution(
        self, r_d: float, omega: float, z_t: float, guess_height: float, rtol: float | None = None
    ) -> RelativeEquilibrium | None:
        tolerance = max(ALTITUDE_TOLERANCE_M, 10.0 * (self.rtol if rtol is None else rtol) * self.length)
        z_d = _solve_drogue_altitude(lambda z: self.height(r_d, z, omega, rtol), z_t, guess_height, tolerance)
        if not math.isfinite(z_d):
            return None
        sol = self.integrate(r_d, z_d, omega, dense=True, rtol=rtol)
        if sol is None:
            return None
        y = sol.y[:, ::-1]  # top first: index k = node k (0 = tow point)
        return _equilibrium_from_arrays(
            "continuum",
            omega,
            y[:3, 1:].T,
            y[3:, 1:].T,
            y[:3, 0],
            self.rtol if rtol is None else rtol,
            y[3:, 0],
        )


def continuum_from_drogue(
    cable: CableParameters,
    drogue: DrogueParameters,
    atmosphere: Atmosphere | None,
    drogue_radius_m: float,
    omega_rad_s: float,
    towplane_altitude_m: float,
    *,
    gravity: float | None = None,
    rtol: float = 1e-11,
) -> RelativeEquilibrium:
    """Continuum (Skop and Choo) relative equilibrium with the drogue on a given circle.

    Parameters
    ----------
    cable, drogue : CableParameters, DrogueParameters
        The line and the end body (``cable.links`` only sets how many points are reported).
    atmosphere : Atmosphere or None
        Density model (ISA if None).
    drogue_radius_m, omega_rad_s, towplane_altitude_m : float
        Drogue circle radius [m], rotation rate [rad/s], tow point altitude [m].
    gravity : float, optional
        [m/s^2]; 9.81 by default.
    rtol : float
        Relative tolerance of the ODE solver.

    Returns
    -------
    RelativeEquilibrium
        Points sampled at arclength L/n apart; ``stable`` is None.
    """
    from .atmosphere import GRAVITY_M_S2

    problem = _ContinuumProblem(cable, drogue, atmosphere, GRAVITY_M_S2 if gravity is None else gravity, rtol)
    eq = problem.solution(drogue_radius_m, omega_rad_s, towplane_altitude_m, cable.length_m)
    if eq is None:
        raise ValueError(f"no continuum relative equilibrium for drogue radius {drogue_radius_m} m")
    return eq


# ---------------------------------------------------------------------- orbits
def _problem_for(model_or_params, kind: str):
    if kind not in ("lumped", "continuum"):
        raise ValueError(f"kind must be 'lumped' or 'continuum', not {kind!r}")
    if isinstance(model_or_params, CableModel):
        model = model_or_params
        params = (model.cable, model.drogue, model.atmosphere, model.gravity)
        if not model.wind.is_calm:
            raise ValueError("a relative equilibrium exists only without wind (the wind field is not calm)")
    else:
        cable, drogue, *rest = model_or_params
        atmosphere = rest[0] if rest else None
        model = CableModel(cable, drogue, atmosphere)
        params = (cable, drogue, model.atmosphere, model.gravity)
    if kind == "lumped":
        return model, _LumpedProblem(model)
    return model, _ContinuumProblem(*params)


def _solve_at(problem, kind: str, r_d: float, omega: float, z_t: float, guess: float, rtol=None):
    if kind == "lumped":
        return _lumped_solution(problem, r_d, omega, z_t, guess)
    return problem.solution(r_d, omega, z_t, guess, rtol)


def solve_orbit(
    model_or_params,
    airspeed_m_s: float,
    orbit_radius_m: float,
    towplane_altitude_m: float,
    kind: str = "lumped",
    *,
    scan_points: int | None = None,
    max_drogue_radius_m: float | None = None,
    stability: bool = True,
) -> list[RelativeEquilibrium]:
    """Every relative equilibrium whose tow point flies a given circle.

    The towplane's rate is omega = V / R_t. The drogue radius r_d is scanned on a uniform grid
    over [0, r_max], the top radius R_t(r_d) is computed at each point, and every sign change
    of R_t(r_d) - R_t is refined with Brent's method. The default r_max = 2 R_t: with the
    baseline's drag the drogue circles far inside the towplane (R_d/R_t ~ 0.06), but with
    little cable drag the curve R_t(r_d) folds and equilibria with the drogue near or outside
    the towplane's circle exist (a grid of 600 points, 0.6 m apart for the baseline; 150 for
    the continuum, whose every sample is an ODE solve). Between samples where the residual has a
    local extremum, the extremum is located (bounded minimisation) so that a pair of close
    roots that the grid straddles is not missed. R_t(0) = 0 (a cable hanging on the axis),
    so the scan starts below the target.

    Parameters
    ----------
    model_or_params : CableModel or tuple
        A :class:`CableModel` (calm wind), or ``(cable, drogue[, atmosphere])``.
    airspeed_m_s : float
        Towplane speed V (equal to its airspeed: no wind) [m/s].
    orbit_radius_m : float
        Towplane orbit radius R_t [m].
    towplane_altitude_m : float
        Tow point altitude [m].
    kind : {"lumped", "continuum"}
        Which cable model.
    scan_points : int, optional
        Grid size (400 lumped, 120 continuum by default).
    max_drogue_radius_m : float, optional
        Upper end of the scan (default R_t).
    stability : bool
        For lumped solutions, compute eigenvalues and the stability flag.

    Returns
    -------
    list of RelativeEquilibrium
        Sorted by drogue radius; empty if no equilibrium exists.
    """
    if not (airspeed_m_s > 0 and orbit_radius_m > 0):
        raise ValueError("airspeed_m_s and orbit_radius_m must be positive")
    model, problem = _problem_for(model_or_params, kind)
    omega = airspeed_m_s / orbit_radius_m
    z_t = towplane_altitude_m
    r_max = SCAN_RANGE_FACTOR * orbit_radius_m if max_drogue_radius_m is None else max_drogue_radius_m
    points = scan_points or (SCAN_POINTS_LUMPED if kind == "lumped" else SCAN_POINTS_CONTINUUM)
    # Scanning with a looser ODE tolerance is enough to bracket; roots are refined tightly.
    scan_rtol = 1e-8 if kind == "continuum" else None
    guess = [model.cable.length_m]

    def residual(r_d: float, rtol=None) -> float:
        eq = _solve_at(problem, kind, r_d, omega, z_t, guess[0], rtol)
        if eq is None:
            return math.nan
        guess[0] = eq.height_m
        return eq.towplane_radius_m - orbit_radius_m

    radii = np.linspace(0.0, r_max, points + 1)
    values = np.array([residual(r, scan_rtol) for r in radii])
    brackets: list[tuple[float, float]] = []
    for k in range(points):
        a, b = values[k], values[k + 1]
        if not (math.isfinite(a) and math.isfinite(b)):
            continue
        if a == 0.0:
            brackets.append((radii[k], radii[k]))
        elif a * b < 0:
            brackets.append((radii[k], radii[k + 1]))
    # close pairs of roots inside one grid interval: look at interior extrema of the residual
    for k in range(1, points):
        a, b, c = values[k - 1], values[k], values[k + 1]
        if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(c)):
            continue
        if (b - a) * (c - b) < 0 and abs(b) < 2.0 * max(abs(b - a), abs(c - b)):
            sign = 1.0 if b > 0 else -1.0  # look for the minimum of |residual| towards zero
            opt = minimize_scalar(
                lambda r, sign=sign: sign * residual(r, scan_rtol),
                bounds=(radii[k - 1], radii[k + 1]),
                method="bounded",
                options={"xatol": 1e-9 * r_max},
            )
            r_ext, v_ext = opt.x, sign * opt.fun
            if math.isfinite(v_ext) and v_ext * b < 0:
                brackets.append((radii[k - 1], r_ext))
                brackets.append((r_ext, radii[k + 1]))
    roots: list[float] = []
    for lo, hi in sorted(set(brackets)):
        if lo == hi:
            r = lo
        else:
            try:
                r = brentq(residual, lo, hi, xtol=1e-12 * max(r_max, 1.0), rtol=1e-14)
            except ValueError:  # the tight-tolerance residual did not change sign after all
                continue
        if r > 0 and not any(abs(r - x) <= 1e-9 * max(r_max, 1.0) for x in roots):
            roots.append(r)
    solutions = []
    for r in sorted(roots):
        eq = _solve_at(problem, kind, r, omega, z_t, guess[0])
        if eq is None:
            continue
        if kind == "lumped" and stability:
            eq.eigenvalues = lumped_stability(model, eq)
            eq.stable = is_stable(eq.eigenvalues)
        solutions.append(eq)
    return solutions


def orbit_for_drogue(
    model_or_params,
    drogue_radius_m: float,
    towplane_altitude_m: float,
    *,
    omega_rad_s: float | None = None,
    period_s: float | None = None,
    kind: str = "lumped",
    stability: bool = True,
) -> RelativeEquilibrium:
    """The towplane orbit that holds the drogue on a given circle (the inverse direction).

    Parameters
    ----------
    model_or_params : CableModel or tuple
        As for :func:`solve_orbit`.
    drogue_radius_m : float
        Drogue circle radius [m].
    towplane_altitude_m : float
        Tow point altitude [m].
    omega_rad_s, period_s : float
        The rotation rate, or the period 2 pi / omega (exactly one).
    kind : {"lumped", "continuum"}
    stability : bool
        For the lumped model, compute eigenvalues and the stability flag.
    """
    if (omega_rad_s is None) == (period_s is None):
        raise ValueError("give exactly one of omega_rad_s and period_s")
    omega = omega_rad_s if omega_rad_s is not None else 2.0 * math.pi / period_s
    model, problem = _problem_for(model_or_params, kind)
    eq = _solve_at(problem, kind, drogue_radius_m, omega, towplane_altitude_m, model.cable.length_m)
    if eq is None:
        raise ValueError(f"no {kind} relative equilibrium for drogue radius {drogue_radius_m} m")
    if kind == "lumped" and stability:
        eq.eigenvalues = lumped_stability(model, eq)
        eq.stable = is_stable(eq.eigenvalues)
    return eq


# ---------------------------------------------------------------------- stability
def constraint_jacobian(top_position: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """Jacobian (n, 3n) of the link constraints 1/2 (|q_{j-1} - q_j|^2 - l^2) in the node positions."""
    n = positions.shape[0]
    chain = np.vstack([np.asarray(top_position, float)[None, :], positions])
    d = chain[:-1] - chain[1:]
    g = np.zeros((n, 3 * n))
    for j in range(n):
        g[j, 3 * j : 3 * j + 3] = -d[j]
        if j > 0:
            g[j, 3 * (j - 1) : 3 * j] = d[j]
    return g


def rotating_frame_accelerations(
    model: CableModel, eq: RelativeEquilibrium, positions: np.ndarray, velocities: np.ndarray
) -> np.ndarray:
    """Node accelerations in the frame rotating at eq.omega, with the tow point on its circle.

    The dynamics are invariant under rotations about +z (calm wind, density and gravity depend
    on altitude only), so the rotating frame is evaluated at t = 0 where it coincides with the
    inertial frame: A = a(q, V + w z x Q) - 2 w z x V + w^2 (x, y, 0).
    """
    w = eq.omega_rad_s
    top = eq.top_position_m
    v_in = velocities + _rigid_velocity(w, positions)
    acc, _ = model.accelerations(top, _rigid_velocity(w, top), _rigid_acceleration(w, top), positions, v_in)
    coriolis = 2.0 * _rigid_velocity(w, velocities)
    return acc - coriolis - _rigid_acceleration(w, positions)


def lumped_stability(model: CableModel, eq: RelativeEquilibrium) -> np.ndarray:
    """Eigenvalues of the lumped dynamics linearised about a relative equilibrium.

    The linearisation is taken in the rotating frame (where the equilibrium is a fixed point
    and the dynamics are autonomous), with the tow point held on its circle, by central finite
    differences of :meth:`CableModel.accelerations`. It is restricted to the tangent space of
    the length constraints: positions and velocities are perturbed only along an orthonormal
    basis N of the null space of the constraint Jacobian G (at the equilibrium the velocity
    constraint G V = 0 has the same null space). That space is invariant under the linearised
    flow, so the 4n eigenvalues of [[0, I], [N^T dA/dQ N, N^T dA/dV N]] are the physical ones;
    the Baumgarte (constraint) modes are excluded.

    Parameters
    ----------
    model : CableModel
        The model the equilibrium was computed for (same n and parameters).
    eq : RelativeEquilibrium
        A lumped equilibrium.

    Returns
    -------
    numpy.ndarray
        4n complex eigenvalues [1/s], sorted by decreasing real part.
    """
    q0 = eq.positions_m
    n = q0.shape[0]
    if n != model.links:
        raise ValueError("the equilibrium and the model have different link counts")
    basis = null_space(constraint_jacobian(eq.top_position_m, q0))  # (3n, 2n)
    v0 = np.zeros_like(q0)
    h_q = 1e-8 * model.cable.length_m
    h_v = 1e-8 * max(1.0, eq.towplane_airspeed_m_s)
    m = basis.shape[1]
    dq = np.empty((3 * n, m))
    dv = np.empty((3 * n, m))
    for k in range(m):
        e = basis[:, k].reshape(n, 3)
        plus = rotating_frame_accelerations(model, eq, q0 + h_q * e, v0)
        minus = rotating_frame_accelerations(model, eq, q0 - h_q * e, v0)
        dq[:, k] = (plus - minus).ravel() / (2 * h_q)
        plus = rotating_frame_accelerations(model, eq, q0, h_v * e)
        minus = rotating_frame_accelerations(model, eq, q0, -h_v * e)
        dv[:, k] = (plus - minus).ravel() / (2 * h_v)
    a = np.zeros((2 * m, 2 * m))
    a[:m, m:] = np.eye(m)
    a[m:, :m] = basis.T @ dq
    a[m:, m:] = basis.T @ dv
    lam = np.linalg.eigvals(a)
    return lam[np.argsort(-lam.real)]


def is_stable(eigenvalues: np.ndarray, tolerance: float = STABILITY_TOLERANCE) -> bool:
    """All real parts below ``tolerance * max|lambda|`` (finite-difference noise allowance)."""
    lam = np.asarray(eigenvalues)
    return bool(np.max(lam.real) < tolerance * max(1.0, float(np.max(np.abs(lam)))))
