"""The cable's one force law (docs/architecture.md section 4): link drag, drogue drag and weight, per node.

Node j carries its share of the drag of link j (all of it with the paper's lumping; half with
the split one, and half of link j + 1's as well: :mod:`cosim.physics.cable.lumping`). With v the
air-relative velocity of node j (inertial velocity minus the wind at its altitude) and u the unit
tangent of the link (pointing up the cable), v is split into v_t = (v . u) u and v_n = v - v_t,
and the link's drag, lumped over its length l, is::

    D = -c_n |v_n| v_n - c_t |v_t| v_t,     c_n = rho d C_n l / 2,   c_t = rho pi d C_t l / 2,

the normal drag -1/2 rho d C_n |v_n| v_n and the tangential drag -1/2 rho pi d C_t |v_t| v_t per
unit length (a share s of a link's drag: s times these c). The drogue (node n) adds
-1/2 rho C_D A |v| v, and every node its weight -m g z.

Every function here is scalar, in plain ``math`` arithmetic, and registered with numba
(:func:`numba.extending.register_jitable`): compiled code that calls it (the cable kernels, the
equilibrium solvers through them, the flatness inverse) compiles it in, while a call from plain
Python (the kernels' reference path) runs exactly the Python written here.

numba's on-disk cache of a compiled caller is keyed on the caller's own file only: after editing
this module, delete the cached kernels (``find cosim -name '*.nb[ic]' -delete``) or they keep the
old arithmetic while the reference path runs the new.
"""

from __future__ import annotations

import math

import numpy as np
from numba.extending import register_jitable


@register_jitable
def link_drag_coefficients(rho, diameter_m, drag_normal, drag_tangential, link_length_m):
    """The drag coefficients of one link at air density `rho` (scalars or numpy arrays).

    Parameters
    ----------
    rho : float or numpy.ndarray
        Air density [kg/m^3].
    diameter_m : float
        Line diameter d [m].
    drag_normal, drag_tangential : float
        Drag coefficients C_n and C_t.
    link_length_m : float
        Link length l [m].

    Returns
    -------
    c_n, c_t : float or numpy.ndarray
        rho d C_n l / 2 and rho pi d C_t l / 2 [kg/m], the factors of |v_n| v_n and |v_t| v_t.
    """
    return (
        0.5 * rho * diameter_m * drag_normal * link_length_m,
        0.5 * rho * math.pi * diameter_m * drag_tangential * link_length_m,
    )


@register_jitable
def _split(vx: float, vy: float, vz: float, ux: float, uy: float, uz: float):
    """V . u, the normal part v_n = v - (v . u) u and |v_n|."""
    vt = vx * ux + vy * uy + vz * uz
    nx = vx - vt * ux
    ny = vy - vt * uy
    nz = vz - vt * uz
    return vt, nx, ny, nz, math.sqrt(nx * nx + ny * ny + nz * nz)


@register_jitable
def link_drag(
    c_n: float, c_t: float, vx: float, vy: float, vz: float, ux: float, uy: float, uz: float
) -> tuple[float, float, float]:
    """Drag of one link on its lower node, -c_n |v_n| v_n - c_t |v_t| v_t.

    Parameters
    ----------
    c_n, c_t : float
        The link's drag coefficients at the node's density (:func:`link_drag_coefficients`).
    vx, vy, vz : float
        Air-relative velocity of the node [m/s].
    ux, uy, uz : float
        Unit tangent of the link (either sign: the drag is even in u).

    Returns
    -------
    tuple of float
        The force (x, y, z) [N].
    """
    vt, nx, ny, nz, vn = _split(vx, vy, vz, ux, uy, uz)
    avt = abs(vt)
    return (
        -c_n * vn * nx - c_t * avt * vt * ux,
        -c_n * vn * ny - c_t * avt * vt * uy,
        -c_n * vn * nz - c_t * avt * vt * uz,
    )


@register_jitable
def link_drag_tangent_derivative(
    c_n: float,
    c_t: float,
    vx: float,
    vy: float,
    vz: float,
    ux: float,
    uy: float,
    uz: float,
    jac: np.ndarray,
) -> None:
    """The derivative of :func:`link_drag` with respect to the tangent, dD_i/du_k, into `jac` (3, 3).

    u is taken as a free vector (the formula of :func:`link_drag` differentiated as written,
    with v_n = v - (v . u) u and v_t = (v . u) u), so a caller on the unit sphere projects it.
    With it: d(|v_n| v_n)/dv_n = |v_n| I + v_n v_n^T / |v_n|, dv_n/du = -((v . u) I + u v^T) and
    d(|v_t| v_t)/du = |v . u| (v . u) I + 2 |v . u| u v^T.

    Parameters
    ----------
    c_n, c_t, vx, vy, vz, ux, uy, uz : float
        As for :func:`link_drag`.
    jac : numpy.ndarray, shape (3, 3)
        Receives dD_i/du_k [N].
    """
    vt, nx, ny, nz, vn = _split(vx, vy, vz, ux, uy, uz)
    avt = abs(vt)
    inv = 1.0 / vn if vn > 0.0 else 0.0
    nv = (nx, ny, nz)
    uv = (ux, uy, uz)
    vv = (vx, vy, vz)
    for i in range(3):
        for k in range(3):
            s = 0.0
            for m in range(3):
                dn = (vn if i == m else 0.0) + nv[i] * nv[m] * inv
                dvn = -((vt if m == k else 0.0) + uv[m] * vv[k])
                s += dn * dvn
            dtan = (avt * vt if i == k else 0.0) + 2.0 * avt * uv[i] * vv[k]
            jac[i, k] = -c_n * s - c_t * dtan


@register_jitable
def drogue_drag(
    rho: float, drag_area_m2: float, vx: float, vy: float, vz: float
) -> tuple[float, float, float]:
    """Drag of the drogue, -1/2 rho C_D A |v| v.

    Parameters
    ----------
    rho : float
        Air density [kg/m^3].
    drag_area_m2 : float
        C_D A [m^2] (:attr:`cosim.physics.cable.DrogueParameters.drag_area_m2`).
    vx, vy, vz : float
        Air-relative velocity [m/s].

    Returns
    -------
    tuple of float
        The force (x, y, z) [N].
    """
    c = 0.5 * rho * drag_area_m2 * math.sqrt(vx * vx + vy * vy + vz * vz)
    return -c * vx, -c * vy, -c * vz


@register_jitable
def node_force(
    c_n: float,
    c_t: float,
    rho: float,
    drogue_area_m2: float,
    weight_N: float,
    vx: float,
    vy: float,
    vz: float,
    ux: float,
    uy: float,
    uz: float,
) -> tuple[float, float, float]:
    """External force on one node: its link's drag, its weight and, on the drogue's node, the drogue drag.

    Parameters
    ----------
    c_n, c_t : float
        The link's drag coefficients at the node's density (:func:`link_drag_coefficients`).
    rho : float
        Air density at the node [kg/m^3] (for the drogue).
    drogue_area_m2 : float
        C_D A of the drogue on this node [m^2]; 0 elsewhere.
    weight_N : float
        m g of the node [N].
    vx, vy, vz : float
        Air-relative velocity of the node [m/s].
    ux, uy, uz : float
        Unit tangent of the node's link.

    Returns
    -------
    tuple of float
        The force (x, y, z) [N].
    """
    fx, fy, fz = link_drag(c_n, c_t, vx, vy, vz, ux, uy, uz)
    fz -= weight_N
    if drogue_area_m2 > 0.0:
        ex, ey, ez = drogue_drag(rho, drogue_area_m2, vx, vy, vz)
        fx += ex
        fy += ey
        fz += ez
    return fx, fy, fz


@register_jitable
def tow_point_load(
    c_n: float,
    c_t: float,
    mass_kg: float,
    gravity: float,
    vx: float,
    vy: float,
    vz: float,
    ux: float,
    uy: float,
    uz: float,
    ax: float,
    ay: float,
    az: float,
) -> tuple[float, float, float]:
    """What the tow point carries of link 1 besides its tension: that part's drag, weight and inertia.

    With the ``split`` lumping (:mod:`cosim.physics.cable.lumping`) half of link 1 sits at the tow
    point; the towplane carries it, so the force on the towplane is -tau_1 t_1 plus this:
    D - m g z - m a, with D the drag of that part (:func:`link_drag`, the tow point's air-relative
    velocity and t_1) and a the tow point's acceleration. Zero for the ``paper`` lumping (m = 0,
    c = 0).

    Parameters
    ----------
    c_n, c_t : float
        Drag coefficients of the part at the tow point (its share of :func:`link_drag_coefficients`).
    mass_kg : float
        Its mass [kg].
    gravity : float
        [m/s^2].
    vx, vy, vz : float
        Air-relative velocity of the tow point [m/s].
    ux, uy, uz : float
        Unit tangent of link 1.
    ax, ay, az : float
        Acceleration of the tow point [m/s^2].

    Returns
    -------
    tuple of float
        The force (x, y, z) [N].
    """
    fx, fy, fz = link_drag(c_n, c_t, vx, vy, vz, ux, uy, uz)
    return fx - mass_kg * ax, fy - mass_kg * ay, fz - mass_kg * (az + gravity)
