"""Hitch kinematics: the CG and tow-hitch position and velocity in ENU from JSBSim's raw properties.

One compiled call per frame (:func:`hitch_kinematics`) on the values of :data:`HITCH_PROPERTIES`,
read in that order: this runs at every frame of the coupled loop.

- Position: the CG (ECEF) plus the body-to-ECEF rotation of the hitch offset.
- Velocity: the CG's earth-relative velocity plus omega x r_hitch, with omega the body rate relative
  to the earth (``velocities/p|q|r-rad_sec``).
- The structural frame of the XML is x aft, y right, z up (inches); the body frame is x forward,
  y right, z down: the hitch offset from the CG in body axes is r_b = (-dx, dy, -dz) * m/in.
"""

from __future__ import annotations

import numba
import numpy as np

from cosim.flight.frames import M_PER_FT, M_PER_IN, ecef_to_ned_matrix, local_to_body

#: JSBSim properties read for :func:`hitch_kinematics`, in the order it expects.
HITCH_PROPERTIES = (
    "position/ecef-x-ft",
    "position/ecef-y-ft",
    "position/ecef-z-ft",
    "velocities/ecef-x-fps",
    "velocities/ecef-y-fps",
    "velocities/ecef-z-fps",
    "position/lat-geod-rad",
    "position/long-gc-rad",
    "attitude/phi-rad",
    "attitude/theta-rad",
    "attitude/psi-rad",
    "velocities/p-rad_sec",
    "velocities/q-rad_sec",
    "velocities/r-rad_sec",
    "external_reactions/tow/location-x-in",
    "external_reactions/tow/location-y-in",
    "external_reactions/tow/location-z-in",
    "inertia/cg-x-in",
    "inertia/cg-y-in",
    "inertia/cg-z-in",
)
#: Where the Euler angles (roll, pitch, heading [rad]) and the body rates (p, q, r [rad/s]) stand
#: in the values of :data:`HITCH_PROPERTIES`.
EULER_ANGLES = slice(8, 11)
BODY_RATES = slice(11, 14)
EULER_ANGLES_AND_BODY_RATES = slice(8, 14)


@numba.njit(cache=True)
def hitch_kinematics(reads, origin_ecef, ecef_to_enu, out):
    """CG and hitch position and velocity in ENU [m, m/s] from raw JSBSim values (ft, rad, in).

    Parameters
    ----------
    reads : numpy.ndarray (20,)
        The values of :data:`HITCH_PROPERTIES`, in its order.
    origin_ecef : numpy.ndarray (3,)
        Origin of the ENU frame in ECEF [m].
    ecef_to_enu : numpy.ndarray (3, 3)
        Rotation from ECEF to the ENU axes.
    out : numpy.ndarray (4, 3)
        Written: rows CG position, CG velocity, hitch position, hitch velocity.

    Notes
    -----
    Body-to-ECEF = (L2B @ ECEF2NED)^T with the frames of :func:`cosim.flight.frames.local_to_body`
    and :func:`cosim.flight.frames.ecef_to_ned_matrix`; v_hitch = v_cg + B (omega x r_b).
    """
    ned = ecef_to_ned_matrix(reads[6], reads[7])
    l2b = local_to_body(reads[8], reads[9], reads[10])
    r = np.array(
        [
            -(reads[14] - reads[17]) * M_PER_IN,
            (reads[15] - reads[18]) * M_PER_IN,
            -(reads[16] - reads[19]) * M_PER_IN,
        ]
    )
    w = np.array([reads[11], reads[12], reads[13]])
    wxr = np.array([w[1] * r[2] - w[2] * r[1], w[2] * r[0] - w[0] * r[2], w[0] * r[1] - w[1] * r[0]])
    b2e = (l2b @ ned).T
    cg_p = np.empty(3)
    cg_v = np.empty(3)
    p_ecef = np.empty(3)
    v_ecef = np.empty(3)
    for i in range(3):
        cg_p[i] = reads[i] * M_PER_FT - origin_ecef[i]
        cg_v[i] = reads[3 + i] * M_PER_FT
        p_ecef[i] = cg_p[i]
        v_ecef[i] = cg_v[i]
        for k in range(3):
            p_ecef[i] += b2e[i, k] * r[k]
            v_ecef[i] += b2e[i, k] * wxr[k]
    for i in range(3):
        for row in range(4):
            out[row, i] = 0.0
        for k in range(3):
            out[0, i] += ecef_to_enu[i, k] * cg_p[k]
            out[1, i] += ecef_to_enu[i, k] * cg_v[k]
            out[2, i] += ecef_to_enu[i, k] * p_ecef[k]
            out[3, i] += ecef_to_enu[i, k] * v_ecef[k]
