"""Air at a point and the force on the towplane, in the kernels' packed parameters.

Scalar functions registered with numba like :mod:`.forces`: compiled into the cable kernels
(:mod:`.kernels`), plain Python in their reference path. (After editing this module, delete the
cached kernels: ``find cosim -name '*.nb[ic]' -delete``.)
"""

from __future__ import annotations

import math

from numba.extending import register_jitable

from cosim.physics.atmosphere import WIND_TABLE_CODE, analytic_wind_formula, isa_density_scalar, wind_formula
from cosim.physics.cable.forces import link_drag_coefficients, tow_point_load
from cosim.physics.cable.kernel_indices import (
    P_CONSTANT_DENSITY,
    P_DIAMETER,
    P_DRAG_NORMAL,
    P_DRAG_TANGENTIAL,
    P_GRAVITY,
    P_GUST,
    P_LINK_LENGTH,
    P_LINK_MASS,
    P_LOWER_SHARE,
    P_TOW_GUST_X,
    P_TOW_GUST_Y,
    P_TOW_GUST_Z,
    P_WIND_CODE,
    P_WIND_EAST,
    P_WIND_EXPONENT,
    P_WIND_FLOOR,
    P_WIND_NORTH,
    P_WIND_REF_ALT,
)


@register_jitable
def air_formula(
    z, vx, vy, vz, code, constant_density, east, north, reference_altitude, exponent, floor, tz, te, tn
):
    """Density and air-relative velocity at altitude `z` of a point moving at (vx, vy, vz).

    The air's parameters as the kernels unpack them from ``par`` (:func:`air_at_formula`), once
    per loop. Returns (rho [kg/m^3], the air-relative velocity's three components [m/s]).
    """
    rho = constant_density if constant_density > 0.0 else isa_density_scalar(z)
    if code == WIND_TABLE_CODE:
        we, wn = wind_formula(z, code, 0.0, 0.0, 1.0, 0.0, 0.0, tz, te, tn)
    else:
        we, wn = analytic_wind_formula(z, code, east, north, reference_altitude, exponent, floor)
    return rho, vx - we, vy - wn, vz


@register_jitable
def air_parameters(par):
    """The air's parameters of :func:`air_formula` from the packed ``par``."""
    return (int(par[P_WIND_CODE]), par[P_CONSTANT_DENSITY], par[P_WIND_EAST], par[P_WIND_NORTH],
            par[P_WIND_REF_ALT], par[P_WIND_EXPONENT], par[P_WIND_FLOOR])  # fmt: skip


@register_jitable
def air_at_formula(z, vx, vy, vz, par, tz, te, tn):
    """:func:`air_formula` with the air's parameters read from ``par``."""
    code, constant_density, east, north, reference_altitude, exponent, floor = air_parameters(par)
    return air_formula(z, vx, vy, vz, code, constant_density, east, north, reference_altitude, exponent,
                       floor, tz, te, tn)  # fmt: skip


@register_jitable
def tow_force_formula(top, first, tension, out):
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


@register_jitable
def tow_point_force_formula(top_p, top_v, top_a, first, tension, par, tz, te, tn, out):
    """The force on the towplane, into `out` (3,): -tau_1 u_1 and the part of link 1 at the tow point.

    `top_p`, `top_v`, `top_a` (3,) are the tow point's position, velocity and acceleration,
    `first` node 1 and `tension` tau_1. With the split lumping the towplane carries 1 - s of
    link 1 (:func:`cosim.physics.cable.forces.tow_point_load`: its drag at the tow point's
    air-relative velocity, its weight and inertia); with the paper's, nothing. The air at the tow
    point is the wind there plus, when ``par[P_GUST]`` is set, the gust ``par[P_TOW_GUST_*]``.
    """
    tow_force_formula(top_p, first, tension, out)
    rest = 1.0 - par[P_LOWER_SHARE]
    if rest > 0.0:
        l = par[P_LINK_LENGTH]
        dx = top_p[0] - first[0]
        dy = top_p[1] - first[1]
        dz = top_p[2] - first[2]
        length = math.sqrt(dx * dx + dy * dy + dz * dz)
        rho, rx, ry, rz = air_at_formula(top_p[2], top_v[0], top_v[1], top_v[2], par, tz, te, tn)
        if par[P_GUST] > 0.0:
            rx -= par[P_TOW_GUST_X]
            ry -= par[P_TOW_GUST_Y]
            rz -= par[P_TOW_GUST_Z]
        c_n, c_t = link_drag_coefficients(rho, par[P_DIAMETER], par[P_DRAG_NORMAL], par[P_DRAG_TANGENTIAL], l)
        fx, fy, fz = tow_point_load(
            rest * c_n, rest * c_t, rest * par[P_LINK_MASS], par[P_GRAVITY], rx, ry, rz,
            dx / length, dy / length, dz / length, top_a[0], top_a[1], top_a[2],
        )  # fmt: skip
        out[0] += fx
        out[1] += fy
        out[2] += fz
