"""Hitch kinematics: the CG and tow-hitch position and velocity in ENU from JSBSim's raw properties.

One compiled call per frame (:func:`hitch_kinematics`) on the values of :data:`FRAME_PROPERTIES`,
read in that order once per JSBSim frame (:meth:`cosim.flight.towplane.Towplane.run`): this runs at
every frame of the coupled loop.

- Position: the CG (ECEF) plus the body-to-ECEF rotation of the hitch offset.
- Velocity: the CG's earth-relative velocity plus omega x r_hitch, with omega the body rate relative
  to the earth (``velocities/p|q|r-rad_sec``).
- The structural frame of the XML is x aft, y right, z up (inches); the body frame is x forward,
  y right, z down: the hitch offset from the CG in body axes is r_b = (-dx, dy, -dz) * m/in.
"""

from __future__ import annotations

import numba
from numba.extending import register_jitable

from cosim.flight.frames import M_PER_FT, M_PER_IN, N_PER_LBF, ecef_to_ned_rows, local_to_body_rows

#: JSBSim properties read once per frame, in the order :func:`hitch_kinematics` expects: the CG's
#: position and velocity (ECEF), its geodetic latitude and longitude, the Euler angles, the body
#: rates, the CG's location in the structural frame (it moves as fuel burns), then the air data
#: the autopilot needs.
FRAME_PROPERTIES = (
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
    "inertia/cg-x-in",
    "inertia/cg-y-in",
    "inertia/cg-z-in",
    "velocities/vt-fps",
    "aero/alpha-rad",
    "aero/beta-rad",
)
#: The hitch's location in the structural frame [in]: a constant of the aircraft file, read once.
HITCH_LOCATION_PROPERTIES = (
    "external_reactions/tow/location-x-in",
    "external_reactions/tow/location-y-in",
    "external_reactions/tow/location-z-in",
)
#: Where the Euler angles (roll, pitch, heading [rad]), the body rates (p, q, r [rad/s]) and the air
#: data (true airspeed [ft/s], angle of attack and side-slip [rad]) stand in :data:`FRAME_PROPERTIES`.
EULER_ANGLES = slice(8, 11)
BODY_RATES = slice(11, 14)
EULER_ANGLES_AND_BODY_RATES = slice(8, 14)
AIR_DATA = slice(17, 20)

#: The towplane's *frame buffer* (:attr:`cosim.flight.towplane.Towplane.frame_buffer`), one float array:
#: the frame's reads (:data:`FRAME_PROPERTIES`), the kinematics computed from them (rows CG position,
#: CG velocity, hitch position, hitch velocity) and the frame geometry of :func:`hitch_kinematics`.
N_READS = len(FRAME_PROPERTIES)
FRAME_READS = slice(0, N_READS)
FRAME_KINEMATICS = slice(N_READS, N_READS + 12)
FRAME_GEOMETRY = slice(N_READS + 12, N_READS + 27)
FRAME_BUFFER_SIZE = N_READS + 27
#: Where the hitch's altitude (ENU z [m]) stands in the frame buffer.
FRAME_HITCH_ALTITUDE = N_READS + 8
#: Where the hitch's position (ENU [m]) stands in the frame buffer.
FRAME_HITCH_POSITION = slice(N_READS + 6, N_READS + 9)


@numba.njit(cache=True)
def hitch_kinematics(reads, frame, out):
    """CG and hitch position and velocity in ENU [m, m/s] from raw JSBSim values (ft, rad, in).

    Parameters
    ----------
    reads : tuple or numpy.ndarray
        The values of :data:`FRAME_PROPERTIES`, in its order (a tuple of floats: what the
        property reads give, with no array to fill).
    frame : numpy.ndarray (5, 3)
        Rows 0-2: the rotation from ECEF to the ENU axes; row 3: the ENU origin in ECEF [m];
        row 4: the hitch location in the structural frame [in] (:data:`HITCH_LOCATION_PROPERTIES`).
    out : numpy.ndarray (4, 3)
        Written: rows CG position, CG velocity, hitch position, hitch velocity.

    Notes
    -----
    Body-to-ECEF = (L2B @ ECEF2NED)^T with the frames of :func:`cosim.flight.frames.local_to_body`
    and :func:`cosim.flight.frames.ecef_to_ned_matrix` (as tuples: nothing allocated);
    v_hitch = v_cg + B (omega x r_b).
    """
    ned = ecef_to_ned_rows(reads[6], reads[7])
    l2b = local_to_body_rows(reads[8], reads[9], reads[10])
    rx = -(frame[4, 0] - reads[14]) * M_PER_IN
    ry = (frame[4, 1] - reads[15]) * M_PER_IN
    rz = -(frame[4, 2] - reads[16]) * M_PER_IN
    wx, wy, wz = reads[11], reads[12], reads[13]
    wxr = (wy * rz - wz * ry, wz * rx - wx * rz, wx * ry - wy * rx)
    r = (rx, ry, rz)
    cg_p0, cg_v0, p0, v0 = _in_ecef(reads, frame, ned, l2b, r, wxr, 0)
    cg_p1, cg_v1, p1, v1 = _in_ecef(reads, frame, ned, l2b, r, wxr, 1)
    cg_p2, cg_v2, p2, v2 = _in_ecef(reads, frame, ned, l2b, r, wxr, 2)
    cg_p, cg_v, p_ecef, v_ecef = (cg_p0, cg_p1, cg_p2), (cg_v0, cg_v1, cg_v2), (p0, p1, p2), (v0, v1, v2)
    for i in range(3):
        for row in range(4):
            out[row, i] = 0.0
        for k in range(3):
            out[0, i] += frame[i, k] * cg_p[k]
            out[1, i] += frame[i, k] * cg_v[k]
            out[2, i] += frame[i, k] * p_ecef[k]
            out[3, i] += frame[i, k] * v_ecef[k]


@register_jitable
def _in_ecef(reads, frame, ned, l2b, r, wxr, i):
    """Component i of the CG's and the hitch's position and velocity (ECEF, from the ENU origin)."""
    cg_p = reads[i] * M_PER_FT - frame[3, i]
    cg_v = reads[3 + i] * M_PER_FT
    p = cg_p
    v = cg_v
    for k in range(3):
        b2e = 0.0  # (L2B @ NED)[k, i]
        for m in range(3):
            b2e += l2b[k][m] * ned[m][i]
        p += b2e * r[k]
        v += b2e * wxr[k]
    return cg_p, cg_v, p, v


@numba.njit(cache=True)
def frame_views(buf):
    """The frame buffer's reads (N_READS,), kinematics (4, 3) and geometry (5, 3), as views."""
    return (
        buf[0:N_READS],
        buf[N_READS : N_READS + 12].reshape((4, 3)),
        buf[N_READS + 12 : N_READS + 27].reshape((5, 3)),
    )


@numba.njit(cache=True)
def read_frame(values, buf):
    """The frame's property values into the frame buffer, with their kinematics.

    `values` is a tuple in :data:`FRAME_PROPERTIES` order; the kinematics are :func:`hitch_kinematics`'s.
    The compiled form of ``Towplane._read_frame``.
    """
    reads, kin, geometry = frame_views(buf)
    for i in range(N_READS):
        reads[i] = values[i]
    hitch_kinematics(reads, geometry, kin)


def frame_reader(getters):
    """A function that calls the 20 property getters of :data:`FRAME_PROPERTIES` and returns their values.

    A tuple built in one expression (0.56 us for the 20 reads, against 0.87 us for a list comprehension
    and 1.7 us into an array); :func:`read_frame` takes it as it is.
    """
    (g0, g1, g2, g3, g4, g5, g6, g7, g8, g9, g10, g11, g12, g13, g14, g15, g16, g17, g18, g19) = getters

    def read() -> tuple[float, ...]:
        return (
            g0(), g1(), g2(), g3(), g4(), g5(), g6(), g7(), g8(), g9(),
            g10(), g11(), g12(), g13(), g14(), g15(), g16(), g17(), g18(), g19(),
        )  # fmt: skip

    return read


@register_jitable
def tow_force_components_lbf(east_N: float, north_N: float, up_N: float) -> tuple[float, float, float]:
    """A tow force in ENU [N] as the NED components [lbf] of JSBSim's ``external_reactions/tow/x|y|z``.

    Written with magnitude 1: JSBSim does not renormalise the direction.
    """
    return north_N / N_PER_LBF, east_N / N_PER_LBF, -up_N / N_PER_LBF


#: Length of the guidance inputs (:func:`guidance_values`).
N_GUIDANCE_INPUTS = 21


@numba.njit(cache=True)
def guidance_values(kin, reads, out):
    """The autopilot's per-frame inputs from the frame's kinematics and reads, into `out` (21,).

    Hitch position (x, y, z) and velocity, hitch minus CG, CG velocity (ENU, m and m/s), Euler
    angles, body rates, true airspeed [m/s], angle of attack and side-slip
    (:meth:`cosim.flight.towplane.Towplane.guidance_inputs` gives them as floats).

    Parameters
    ----------
    kin : numpy.ndarray (4, 3)
        Rows CG position, CG velocity, hitch position, hitch velocity (:func:`hitch_kinematics`).
    reads : numpy.ndarray
        The values of :data:`FRAME_PROPERTIES`.
    out : numpy.ndarray (21,)
        Written.
    """
    for i in range(3):
        out[i] = kin[2, i]
        out[3 + i] = kin[3, i]
        out[6 + i] = kin[2, i] - kin[0, i]
        out[9 + i] = kin[1, i]
    for i in range(6):
        out[12 + i] = reads[8 + i]  # Euler angles and body rates
    out[18] = reads[17] * M_PER_FT
    out[19] = reads[18]
    out[20] = reads[19]
