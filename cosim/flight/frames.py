"""Units and frames of the JSBSim boundary: ft/lbf/slug to SI, WGS84 geodetic/ECEF, ENU, NED, body.

This is the one place where JSBSim's units and axes are converted (DESIGN.md section 2).
"""

from __future__ import annotations

import math

import numba
import numpy as np

# ---------------------------------------------------------------------------------------------
# Units and frames: the only place where JSBSim's units and axes are converted.
# ---------------------------------------------------------------------------------------------
M_PER_FT = 0.3048
N_PER_LBF = 4.4482216152605
KG_PER_SLUG = 14.593902937206364
M_PER_IN = 0.0254

#: WGS84 ellipsoid (JSBSim's default planet model).
WGS84_A_M = 6378137.0
WGS84_F = 1.0 / 298.257223563
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)

#: Default geodetic origin of the ENU frame (an arbitrary mid-latitude site, on the ellipsoid).
DEFAULT_ORIGIN_LAT_DEG = 45.0
DEFAULT_ORIGIN_LON_DEG = 0.0


def geodetic_to_ecef(lat_rad: float, lon_rad: float, height_m: float) -> np.ndarray:
    """WGS84 geodetic latitude, longitude and ellipsoidal height to ECEF [m]."""
    s, c = math.sin(lat_rad), math.cos(lat_rad)
    n = WGS84_A_M / math.sqrt(1.0 - WGS84_E2 * s * s)
    return np.array(
        [
            (n + height_m) * c * math.cos(lon_rad),
            (n + height_m) * c * math.sin(lon_rad),
            (n * (1.0 - WGS84_E2) + height_m) * s,
        ]
    )


def ecef_to_geodetic(r_ecef_m: np.ndarray) -> tuple[float, float, float]:
    """ECEF [m] to WGS84 geodetic (latitude [rad], longitude [rad], height [m]).

    Fixed-point iteration on the latitude; converges to 1e-12 rad in a few steps near the surface.
    """
    x, y, z = (float(v) for v in r_ecef_m)
    lon = math.atan2(y, x)
    p = math.hypot(x, y)
    lat = math.atan2(z, p * (1.0 - WGS84_E2))
    for _ in range(10):
        s = math.sin(lat)
        n = WGS84_A_M / math.sqrt(1.0 - WGS84_E2 * s * s)
        h = p / math.cos(lat) - n
        new = math.atan2(z, p * (1.0 - WGS84_E2 * n / (n + h)))
        if abs(new - lat) < 1e-13:
            lat = new
            break
        lat = new
    s = math.sin(lat)
    n = WGS84_A_M / math.sqrt(1.0 - WGS84_E2 * s * s)
    return lat, lon, p / math.cos(lat) - n


def ecef_to_enu_matrix(lat_rad: float, lon_rad: float) -> np.ndarray:
    """Rotation matrix taking ECEF vectors to ENU at geodetic (lat, lon)."""
    sl, cl = math.sin(lat_rad), math.cos(lat_rad)
    so, co = math.sin(lon_rad), math.cos(lon_rad)
    return np.array([[-so, co, 0.0], [-sl * co, -sl * so, cl], [cl * co, cl * so, sl]])


def enu_to_ned(v: np.ndarray) -> np.ndarray:
    """ENU vector to NED (axis swap)."""
    v = np.asarray(v, dtype=float)
    return np.array([v[1], v[0], -v[2]])


@numba.njit(cache=True)
def local_to_body(roll_rad: float, pitch_rad: float, heading_rad: float) -> np.ndarray:
    """Rotation matrix taking NED vectors to body axes for Euler angles (phi, theta, psi).

    The 3-2-1 (yaw, pitch, roll) sequence; compiled, so that the hitch kinematics at the host
    rate call this same matrix.
    """
    sf, cf = math.sin(roll_rad), math.cos(roll_rad)
    st, ct = math.sin(pitch_rad), math.cos(pitch_rad)
    sp, cp = math.sin(heading_rad), math.cos(heading_rad)
    return np.array(
        [
            [ct * cp, ct * sp, -st],
            [sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct],
            [cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct],
        ]
    )


def level_flight_attitude(
    alpha_rad: float, beta_rad: float, roll_rad: float, track_rad: float
) -> tuple[float, float]:
    """Pitch and heading [rad] for level flight (gamma = 0) along an air-relative track.

    The air velocity in body axes is V (cos a cos b, sin b, sin a cos b). Its vertical NED
    component vanishes for tan(theta) = (sin(phi) sin(b) + cos(phi) sin(a) cos(b)) / (cos a cos b);
    the heading then rotates its horizontal direction onto `track_rad` (from north, clockwise).
    """
    ca, sa = math.cos(alpha_rad), math.sin(alpha_rad)
    cb, sb = math.cos(beta_rad), math.sin(beta_rad)
    v_b = np.array([ca * cb, sb, sa * cb])
    theta = math.atan2(math.sin(roll_rad) * sb + math.cos(roll_rad) * sa * cb, ca * cb)
    d = local_to_body(roll_rad, theta, 0.0).T @ v_b
    psi = (track_rad - math.atan2(d[1], d[0])) % (2.0 * math.pi)
    return theta, psi
