"""Relative equilibria of a towed cable whose top circles at a constant rate.

In a relative equilibrium the whole cable turns rigidly at the towplane's rate omega about the
vertical axis through the orbit centre: every node moves on a horizontal circle, with velocity
omega z x q and acceleration -omega^2 (x, y, 0). Such states exist only without wind (a wind
breaks the rotational symmetry).

Two models are solved, both from the drogue up, as in the flatness recursion of docs/architecture.md
section 5:

- **lumped**: exactly the model of :mod:`cosim.physics.cable` (its lumping, the same force
  kernel). Node by node, T_j = m_j a_j + T_{j+1} - f_j(t_j) with t_j = T_j/|T_j|, a small
  fixed point in the drag direction solved by Newton's method, then q_{j-1} = q_j + l t_j (with
  the split lumping f_j also holds half of link j + 1's drag, known from the level below).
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
time, ready for :meth:`cosim.physics.cable.CableModel.init`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba.extending import register_jitable

#: Tolerance on the top altitude when solving for the drogue altitude [m].
ALTITUDE_TOLERANCE_M = 1e-9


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
        Tension at the tow point [N] (lumped: the top link's tension tau_1). With the paper's
        lumping and in the continuum it is the magnitude of the force on the towplane; with the
        split one that force also carries half of link 1 (:attr:`tow_force_N`).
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
    tow_force_N : numpy.ndarray, shape (3,)
        The force of the cable on the towplane in the solution's frame [N] (:meth:`tow_force_at`).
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
    tow_force_N: np.ndarray = field(default_factory=lambda: np.zeros(3))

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
            Node positions and velocities, ready for :meth:`cosim.physics.cable.CableModel.init`.
        """
        w = self.omega_rad_s
        angle = w * time_s + phase_rad
        c, s = math.cos(angle), math.sin(angle)
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        top_p = rot @ self.top_position_m
        q = self.positions_m @ rot.T
        return top_p, rigid_velocity(w, top_p), rigid_acceleration(w, top_p), q, rigid_velocity(w, q)

    def tow_force_at(self, time_s: float | np.ndarray, phase_rad: float = 0.0) -> np.ndarray:
        """The force on the towplane at `time_s` (a scalar: (3,); (k,): (k, 3)), turning with the cable."""
        angle = self.omega_rad_s * np.asarray(time_s, float) + phase_rad
        c, s = np.cos(angle), np.sin(angle)
        f = self.tow_force_N
        return np.stack([c * f[0] - s * f[1], s * f[0] + c * f[1], np.full_like(c, f[2])], axis=-1)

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
            return p, rigid_velocity(w, p), rigid_acceleration(w, p)

        return motion


@register_jitable
def rigid_velocity_xy(omega, x, y):
    """Horizontal velocity omega z x q of a point (x, y) turning at `omega` about z (scalars or arrays)."""
    return -omega * y, omega * x


@register_jitable
def rigid_mass_acceleration_xy(mass, omega, x, y):
    """`mass` times the acceleration -omega^2 (x, y) of a point turning at `omega` about z.

    Scalars or numpy arrays (compiled into compiled callers, like :mod:`cosim.physics.cable.forces`).
    """
    return -mass * omega * omega * x, -mass * omega * omega * y


def rigid_velocity(omega: float, q: np.ndarray) -> np.ndarray:
    """Omega z x q for points q (..., 3)."""
    v = np.zeros_like(q, dtype=float)
    v[..., 0], v[..., 1] = rigid_velocity_xy(omega, q[..., 0], q[..., 1])
    return v


def rigid_acceleration(omega: float, q: np.ndarray) -> np.ndarray:
    """-omega^2 (x, y, 0) for points q (..., 3)."""
    a = np.zeros_like(q, dtype=float)
    a[..., 0], a[..., 1] = rigid_mass_acceleration_xy(1.0, omega, q[..., 0], q[..., 1])
    return a


def solve_drogue_altitude(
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


def equilibrium_from_arrays(
    kind: str,
    omega: float,
    q: np.ndarray,
    tension_vectors: np.ndarray,
    top: np.ndarray,
    residual: float,
    top_tension: np.ndarray | None = None,
) -> RelativeEquilibrium:
    """Assemble a solution; `top_tension` is the tension vector at the tow point (default T_1).

    The force on the towplane is set to -`top_tension` (the lumped split solution adds its share
    of link 1 afterwards).
    """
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
        tow_force_N=-np.array(top_t, float),
    )


