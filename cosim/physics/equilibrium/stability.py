"""Stability of a lumped relative equilibrium: eigenvalues in the rotating frame on the constraints."""

from __future__ import annotations

import numpy as np
from scipy.linalg import null_space

from cosim.physics.cable import CableModel
from cosim.physics.equilibrium.solution import RelativeEquilibrium, rigid_acceleration, rigid_velocity

#: A real part above ``STABILITY_TOLERANCE * max|lambda|`` counts as unstable.
STABILITY_TOLERANCE = 1e-7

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
    v_in = velocities + rigid_velocity(w, positions)
    acc, _ = model.accelerations(top, rigid_velocity(w, top), rigid_acceleration(w, top), positions, v_in)
    coriolis = 2.0 * rigid_velocity(w, velocities)
    return acc - coriolis - rigid_acceleration(w, positions)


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
