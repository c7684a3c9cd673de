"""The cable's force law over whole time histories, with each link's tangent given.

The force law is that of the cable model, :mod:`cosim.physics.cable.forces`, applied here sample
by sample over whole time histories with the tangent given (not computed from the node above),
and the Newton solve of a link's tension from the tension below it.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from cosim.physics.cable import CableModel
from cosim.physics.cable.forces import (
    drogue_drag,
    link_drag,
    link_drag_coefficients,
    link_drag_tangent_derivative,
    node_force,
)

_jit = numba.njit(cache=True)


def _air(model: CableModel, z: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Density and air-relative velocity at node altitudes `z` (k,) with velocities `v` (k, 3)."""
    return model.atmosphere.density(z), v - model.wind.velocity(z)


def _drag_coefficients(
    model: CableModel, rho: np.ndarray, share: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """The drag coefficients of `share` of one link at densities `rho`."""
    c = model.cable
    c_n, c_t = link_drag_coefficients(rho, c.diameter_m, c.drag_normal, c.drag_tangential, c.link_length_m)
    return share * c_n, share * c_t


def _node_loads(model: CableModel, node: int) -> tuple[float, float]:
    """(C_D A of a drogue on node `node` or 0, the node's weight m g)."""
    area = model.drogue.drag_area_m2 if node == model.links else 0.0
    return area, float(model.masses_kg[node - 1] * model.gravity)


@_jit
def _node_forces_loop(cn, ct, rho, drogue_area, weight, vrel, u, out):
    for k in range(u.shape[0]):
        out[k, 0], out[k, 1], out[k, 2] = node_force(
            cn[k], ct[k], rho[k], drogue_area, weight,
            vrel[k, 0], vrel[k, 1], vrel[k, 2], u[k, 0], u[k, 1], u[k, 2],
        )  # fmt: skip


@_jit
def _link_drag_loop(cn, ct, vrel, u, out):
    for k in range(u.shape[0]):
        out[k, 0], out[k, 1], out[k, 2] = link_drag(
            cn[k], ct[k], vrel[k, 0], vrel[k, 1], vrel[k, 2], u[k, 0], u[k, 1], u[k, 2]
        )


@_jit
def _drogue_drag_loop(rho, drogue_area, vrel, out):
    for k in range(vrel.shape[0]):
        out[k, 0], out[k, 1], out[k, 2] = drogue_drag(rho[k], drogue_area, vrel[k, 0], vrel[k, 1], vrel[k, 2])


@_jit
def _tension_loop(cn, ct, vrel, rhs, guess, tol, out):
    """Newton's method on T = rhs - D(T/|T|) at every sample; returns the largest iteration count."""
    jac = np.empty((3, 3))
    J = np.empty((3, 3))
    worst = 0
    for k in range(rhs.shape[0]):
        bx, by, bz = rhs[k, 0], rhs[k, 1], rhs[k, 2]
        scale = max(math.sqrt(bx * bx + by * by + bz * bz), 1e-300)
        ux, uy, uz = guess[k, 0], guess[k, 1], guess[k, 2]
        vx, vy, vz = vrel[k, 0], vrel[k, 1], vrel[k, 2]
        dx, dy, dz = link_drag(cn[k], ct[k], vx, vy, vz, ux, uy, uz)
        tx, ty, tz = bx - dx, by - dy, bz - dz
        it = 0
        while it < 60:
            it += 1
            norm = math.sqrt(tx * tx + ty * ty + tz * tz)
            if norm > 1e-12 * scale:
                ux, uy, uz = tx / norm, ty / norm, tz / norm
            else:
                norm = 1e-12 * scale
            dx, dy, dz = link_drag(cn[k], ct[k], vx, vy, vz, ux, uy, uz)
            rx, ry, rz = tx - bx + dx, ty - by + dy, tz - bz + dz
            if math.sqrt(rx * rx + ry * ry + rz * rz) <= tol * scale:
                break
            # J = I + dD/du (I - u u^T)/|T|
            link_drag_tangent_derivative(cn[k], ct[k], vx, vy, vz, ux, uy, uz, jac)
            uu = (ux, uy, uz)
            for i in range(3):
                for m in range(3):
                    s = jac[i, m] - (jac[i, 0] * ux + jac[i, 1] * uy + jac[i, 2] * uz) * uu[m]
                    J[i, m] = (1.0 if i == m else 0.0) + s / norm
            # solve J step = -r by Cramer's rule
            a, b, c = J[0, 0], J[0, 1], J[0, 2]
            d, e, f = J[1, 0], J[1, 1], J[1, 2]
            g, h, i2 = J[2, 0], J[2, 1], J[2, 2]
            c0 = e * i2 - f * h
            c1 = f * g - d * i2
            c2 = d * h - e * g
            det = a * c0 + b * c1 + c * c2
            if det == 0.0:
                break
            sx = (-rx * c0 - ry * (c * h - b * i2) - rz * (b * f - c * e)) / det
            sy = (-rx * c1 - ry * (a * i2 - c * g) - rz * (c * d - a * f)) / det
            sz = (-rx * c2 - ry * (b * g - a * h) - rz * (a * e - b * d)) / det
            step = math.sqrt(sx * sx + sy * sy + sz * sz)
            if step > 0.5 * norm:  # damp steps that would swing T through the origin
                fac = 0.5 * norm / step
                sx, sy, sz = sx * fac, sy * fac, sz * fac
            tx, ty, tz = tx + sx, ty + sy, tz + sz
        out[k, 0], out[k, 1], out[k, 2] = tx, ty, tz
        if it > worst:
            worst = it
    return worst


def below_link_drag(
    model: CableModel, rho: np.ndarray, vrel: np.ndarray, tangents_below: np.ndarray
) -> np.ndarray:
    """A node's part 1 - s of the drag of the link below it, over a history (k, 3) (paper lumping: zero).

    `rho` (k,) and `vrel` (k, 3) are the node's density and air-relative velocity, `tangents_below`
    (k, 3) the tangent of the link below (:mod:`cosim.physics.cable.lumping`).
    """
    rest = 1.0 - model.cable.lower_share
    out = np.zeros_like(vrel)
    if rest > 0.0:
        cn, ct = _drag_coefficients(model, rho, rest)
        _link_drag_loop(
            np.ascontiguousarray(cn), np.ascontiguousarray(ct), np.ascontiguousarray(vrel),
            np.ascontiguousarray(tangents_below), out,
        )  # fmt: skip
    return out


def node_external_forces(
    model: CableModel, node: int, positions_m: np.ndarray, velocities_m_s: np.ndarray, tangents: np.ndarray
) -> np.ndarray:
    """External force on node `node` (weight, its share of its link's drag, drogue drag) over a history.

    The vectorised (over time) counterpart of :meth:`cosim.physics.cable.CableModel.external_forces`,
    with the tangent of link `node` given instead of computed from the node above; with the split
    lumping the node's part of the link below is :func:`below_link_drag`, not in this.

    Parameters
    ----------
    model : CableModel
    node : int
        Node index j in 1..n (node n carries the drogue).
    positions_m, velocities_m_s : numpy.ndarray, shape (k, 3)
        The node's position and velocity.
    tangents : numpy.ndarray, shape (k, 3)
        Unit tangent of link j, pointing up the cable.

    Returns
    -------
    numpy.ndarray, shape (k, 3)
    """
    q = np.atleast_2d(np.asarray(positions_m, float))
    rho, vrel = _air(model, q[:, 2], np.atleast_2d(np.asarray(velocities_m_s, float)))
    cn, ct = _drag_coefficients(model, rho, model.cable.lower_share)
    u = np.atleast_2d(np.asarray(tangents, float))
    out = np.empty_like(vrel)
    _node_forces_loop(
        np.ascontiguousarray(cn), np.ascontiguousarray(ct), np.ascontiguousarray(rho),
        *_node_loads(model, node), np.ascontiguousarray(vrel), np.ascontiguousarray(u), out,
    )  # fmt: skip
    return out


def _drogue_drag(model: CableModel, rho: np.ndarray, vrel: np.ndarray) -> np.ndarray:
    """The drogue's drag over a history (k, 3) (:func:`cosim.physics.cable.forces.drogue_drag`)."""
    out = np.empty_like(vrel)
    _drogue_drag_loop(np.ascontiguousarray(rho), model.drogue.drag_area_m2, np.ascontiguousarray(vrel), out)
    return out


def _solve_tension(
    cn: np.ndarray, ct: np.ndarray, vrel: np.ndarray, rhs: np.ndarray, guess_u: np.ndarray, tol: float
) -> tuple[np.ndarray, int]:
    """Solve T = rhs - D(T/|T|) for the tension force T at every time (Newton's method).

    D is the link drag of :func:`cosim.physics.cable.forces.link_drag`; D(u) = D(-u), so the
    solution does not depend on the sign chosen for the tangent. Returns (T (k, 3), the largest
    iteration count).
    """
    out = np.empty_like(rhs)
    its = _tension_loop(
        np.ascontiguousarray(cn),
        np.ascontiguousarray(ct),
        np.ascontiguousarray(vrel),
        np.ascontiguousarray(rhs),
        np.ascontiguousarray(guess_u),
        float(tol),
        out,
    )
    return out, int(its)
