"""Continuum (Skop and Choo) relative equilibria: the arclength ODE of the inextensible string."""

from __future__ import annotations

import math

import numba
import numpy as np

from cosim.physics.atmosphere import GRAVITY_M_S2, Atmosphere
from cosim.physics.cable import CableModel, CableParameters, DrogueParameters
from cosim.physics.cable import kernels as K
from cosim.physics.equilibrium.solution import (
    ALTITUDE_TOLERANCE_M,
    RelativeEquilibrium,
    equilibrium_from_arrays,
    rigid_acceleration,
    rigid_mass_acceleration_xy,
    rigid_velocity,
    rigid_velocity_xy,
    solve_drogue_altitude,
)

_single_node_force = K.COMPILED.single_node_force
_single_node_scratch = K.COMPILED.single_node_scratch
_njit = numba.njit(cache=True, fastmath=False)

#: Without a drogue the integration starts this fraction of the cable length above the free end.
FREE_END_START = 1e-7


@_njit
def _string_rhs(y, omega, mu, par, tz, te, tn, out):
    """Right-hand side of the arclength ODE: dr/ds = T/|T|, dT/ds = mu a - f'(r, v, t).

    f' is the cable's force per unit length, from the force kernel with a unit link
    (`par` has link length 1 and no drogue).
    """
    tension = math.sqrt(y[3] * y[3] + y[4] * y[4] + y[5] * y[5])
    v = np.zeros(3)
    v[0], v[1] = rigid_velocity_xy(omega, y[0], y[1])
    f = np.empty(3)
    up = (y[3] / tension, y[4] / tension, y[5] / tension)
    _single_node_force(y[:3], v, up[0], up[1], up[2], mu, par, tz, te, tn, _single_node_scratch(), f)
    for k in range(3):
        out[k] = y[3 + k] / tension
    ax, ay = rigid_mass_acceleration_xy(mu, omega, y[0], y[1])
    out[3] = ax - f[0]
    out[4] = ay - f[1]
    out[5] = -f[2]


# ---------------------------------------------------------------------- continuum (Skop & Choo)
class ContinuumProblem:
    """The arclength ODE of the inextensible string, with the cable model's force laws.

    The force per unit length is that of a one-link :class:`CableModel` of unit length
    (weight mu g and the normal/tangential drag of cable.py), and the drogue's weight and drag
    come from a zero-diameter unit link carrying the drogue, so both force laws are exactly
    those of :mod:`cosim.physics.cable`.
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
            lumping="paper",  # the whole unit link's drag and mass on its one node: the per-length law
        )
        mu = cable.linear_density_kg_m
        bare = CableParameters(length_m=1.0, links=1, linear_density_kg_m=mu, diameter_m=0.0, lumping="paper")
        no_drogue = DrogueParameters(mass_kg=0.0, diameter_m=0.0, drag_coefficient=0.0)
        self.per_length = CableModel(unit, no_drogue, atmosphere, gravity=gravity)
        # the unit link's packed kernel parameters (see LumpedProblem), for the compiled RHS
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
        v = rigid_velocity(omega, qn)
        f, _ = self.end.external_forces(qn + np.array([0.0, 0.0, 1.0]), qn[None, :], v[None, :])
        f_drogue = f[0] + np.array([0.0, 0.0, self.mu * self.gravity])  # remove the unit link's weight
        return self.drogue_mass * rigid_acceleration(omega, qn) - f_drogue

    def rhs(self, _s: float, y: np.ndarray, omega: float) -> np.ndarray:
        """Right-hand side of the arclength ODE in the state (r, T)."""
        out = np.empty(6)
        _string_rhs(y, omega, self.mu, self._par, *self._table, out)
        return out

    def integrate(self, r_d: float, z_d: float, omega: float, dense: bool = False, rtol: float | None = None):
        """Integrate from the drogue at (r_d, 0, z_d) up the cable (None if it goes slack).

        Without a drogue (no mass and no drag) the tension vanishes at the free end, where the
        ODE's direction T/|T| is undefined. The integration then starts a short arclength s0 up
        the cable with the first term of the series T(s) = s (mu a - f'(t0)), whose direction t0
        is the fixed point t0 = (mu a - f'(t0)) / |mu a - f'(t0)| (:meth:`free_end_start`); the
        error of that start is O(s0^2).

        Returns
        -------
        scipy.integrate.OdeResult or None
            With `dense`, ``y`` holds the n + 1 points at arclength j L / n (j = 0 the drogue).
        """
        self.evaluations += 1
        qn = np.array([r_d, 0.0, z_d])
        y0 = np.concatenate([qn, self.drogue_tension(qn, omega)])
        rtol = self.rtol if rtol is None else rtol
        s0 = 0.0
        if not np.linalg.norm(y0[3:]) > 0.0:
            s0, y0 = self.free_end_start(qn, omega)
        s_eval = np.linspace(0.0, self.length, self.links + 1) if dense else None
        if s_eval is not None and s0 > 0.0:
            s_eval = s_eval[1:]

        def slack(_s, y, _omega):
            return y[5]

        slack.terminal = True
        from scipy.integrate import solve_ivp  # here: its 0.3 s import is not every command's

        sol = solve_ivp(
            self.rhs, (s0, self.length), y0, method="DOP853", rtol=rtol, atol=rtol * 1e-3,
            args=(omega,), t_eval=s_eval, events=slack,
        )  # fmt: skip
        if sol.status != 0:
            return None
        if dense and s0 > 0.0:  # put the free end itself back as the first point
            end = np.concatenate([qn, np.zeros(3)])
            sol.y = np.column_stack([end, sol.y])
            sol.t = np.concatenate([[0.0], sol.t])
        return sol

    def free_end_start(self, qn: np.ndarray, omega: float) -> tuple[float, np.ndarray]:
        """Start of the integration at a free end (no drogue): arclength s0 and the state there."""
        s0 = FREE_END_START * self.length
        t = np.array([0.0, 0.0, 1.0])
        for _ in range(100):  # the fixed point of the direction (the drag depends on it)
            slope = self.rhs(0.0, np.concatenate([qn, t]), omega)[3:]
            norm = float(np.linalg.norm(slope))
            if not norm > 0.0:
                break
            t_new = slope / norm
            if np.linalg.norm(t_new - t) < 1e-14:
                t = t_new
                break
            t = t_new
        slope = self.rhs(0.0, np.concatenate([qn, t]), omega)[3:]
        return s0, np.concatenate([qn + s0 * t, s0 * slope])

    def height(self, r_d: float, z_d: float, omega: float, rtol: float | None = None) -> float:
        """Height of the top above the drogue [m] (NaN without a solution)."""
        sol = self.integrate(r_d, z_d, omega, rtol=rtol)
        return math.nan if sol is None else sol.y[2, -1] - z_d

    def solution(
        self, r_d: float, omega: float, z_t: float, guess_height: float, rtol: float | None = None
    ) -> RelativeEquilibrium | None:
        """The equilibrium with the drogue radius `r_d` whose top is at `z_t` (None if none)."""
        tolerance = max(ALTITUDE_TOLERANCE_M, 10.0 * (self.rtol if rtol is None else rtol) * self.length)
        z_d = solve_drogue_altitude(lambda z: self.height(r_d, z, omega, rtol), z_t, guess_height, tolerance)
        if not math.isfinite(z_d):
            return None
        sol = self.integrate(r_d, z_d, omega, dense=True, rtol=rtol)
        if sol is None:
            return None
        y = sol.y[:, ::-1]  # top first: index k = node k (0 = tow point)
        return equilibrium_from_arrays(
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
        [m/s^2]; :data:`cosim.physics.atmosphere.GRAVITY_M_S2` by default.
    rtol : float
        Relative tolerance of the ODE solver.

    Returns
    -------
    RelativeEquilibrium
        Points sampled at arclength L/n apart; ``stable`` is None.
    """
    problem = ContinuumProblem(cable, drogue, atmosphere, GRAVITY_M_S2 if gravity is None else gravity, rtol)
    eq = problem.solution(drogue_radius_m, omega_rad_s, towplane_altitude_m, cable.length_m)
    if eq is None:
        raise ValueError(f"no continuum relative equilibrium for drogue radius {drogue_radius_m} m")
    return eq


