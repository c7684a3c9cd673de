"""Units and frames of the JSBSim boundary: ft/lbf/slug to SI, WGS84 geodetic/ECEF, ENU, NED, body.

This is the one place where JSBSim's units and axes are converted (docs/architecture.md section 4).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba.extending import register_jitable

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


@numba.njit(cache=True)
def enu_axes_in_ecef(lat_rad: float, lon_rad: float) -> tuple:
    """Unit east, north and up vectors at geodetic (lat, lon), in ECEF: three 3-tuples.

    They are the rows of the ECEF-to-ENU rotation; both :func:`ecef_to_enu_matrix` and
    :func:`ecef_to_ned_matrix` are built from them. Compiled, for the hitch kinematics.
    """
    sl, cl = math.sin(lat_rad), math.cos(lat_rad)
    so, co = math.sin(lon_rad), math.cos(lon_rad)
    return (-so, co, 0.0), (-sl * co, -sl * so, cl), (cl * co, cl * so, sl)


@numba.njit(cache=True)
def ecef_to_enu_matrix(lat_rad: float, lon_rad: float) -> np.ndarray:
    """Rotation matrix taking ECEF vectors to ENU at geodetic (lat, lon)."""
    e, n, u = enu_axes_in_ecef(lat_rad, lon_rad)
    return np.array([[e[0], e[1], e[2]], [n[0], n[1], n[2]], [u[0], u[1], u[2]]])


@register_jitable
def ecef_to_ned_rows(lat_rad: float, lon_rad: float) -> tuple:
    """:func:`ecef_to_ned_matrix` as three row 3-tuples (north, east, down axes in ECEF)."""
    e, n, u = enu_axes_in_ecef(lat_rad, lon_rad)
    return n, e, (-u[0], -u[1], -u[2])


@numba.njit(cache=True)
def ecef_to_ned_matrix(lat_rad: float, lon_rad: float) -> np.ndarray:
    """Rotation matrix taking ECEF vectors to NED at geodetic (lat, lon)."""
    e, n, u = enu_axes_in_ecef(lat_rad, lon_rad)
    return np.array([[n[0], n[1], n[2]], [e[0], e[1], e[2]], [-u[0], -u[1], -u[2]]])


def enu_to_ned_components(east: float, north: float, up: float) -> tuple[float, float, float]:
    """ENU components to NED (north, east, down): the axis swap, on plain floats."""
    return north, east, -up


def enu_to_ned(v: np.ndarray) -> np.ndarray:
    """ENU vector to NED (:func:`enu_to_ned_components` on an array)."""
    return np.array(enu_to_ned_components(*np.asarray(v, dtype=float).tolist()))


class EnuFrame:
    """The project's flat-earth ENU frame: the tangent plane at a geodetic origin (height 0, WGS84).

    Parameters
    ----------
    origin_lat_rad, origin_lon_rad : float
        Geodetic latitude and longitude of the origin [rad].

    Attributes
    ----------
    origin_ecef_m : numpy.ndarray (3,)
        The origin in ECEF [m].
    ecef_to_enu : numpy.ndarray (3, 3)
        The constant rotation from ECEF to these ENU axes.
    """

    def __init__(self, origin_lat_rad: float, origin_lon_rad: float) -> None:
        self.origin_lat_rad = float(origin_lat_rad)
        self.origin_lon_rad = float(origin_lon_rad)
        self.origin_ecef_m = geodetic_to_ecef(self.origin_lat_rad, self.origin_lon_rad, 0.0)
        self.ecef_to_enu = ecef_to_enu_matrix(self.origin_lat_rad, self.origin_lon_rad)

    def vector_to_ecef(self, vector_enu: np.ndarray) -> np.ndarray:
        """An ENU vector (a direction or a velocity) in ECEF axes."""
        return self.ecef_to_enu.T @ np.asarray(vector_enu, dtype=float)

    def to_geodetic(self, position_enu_m: np.ndarray) -> tuple[float, float, float]:
        """ENU position [m] to geodetic (lat [rad], lon [rad], ellipsoidal height [m])."""
        return ecef_to_geodetic(self.origin_ecef_m + self.vector_to_ecef(position_enu_m))


@register_jitable
def local_to_body_rows(roll_rad: float, pitch_rad: float, heading_rad: float) -> tuple:
    """:func:`local_to_body` as three row 3-tuples (no array: the per-frame kinematics allocate nothing)."""
    sf, cf = math.sin(roll_rad), math.cos(roll_rad)
    st, ct = math.sin(pitch_rad), math.cos(pitch_rad)
    sp, cp = math.sin(heading_rad), math.cos(heading_rad)
    return (
        (ct * cp, ct * sp, -st),
        (sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct),
        (cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct),
    )


@numba.njit(cache=True)
def local_to_body(roll_rad: float, pitch_rad: float, heading_rad: float) -> np.ndarray:
    """Rotation matrix taking NED vectors to body axes for Euler angles (phi, theta, psi).

    The 3-2-1 (yaw, pitch, roll) sequence (:func:`local_to_body_rows`); compiled, so that the
    hitch kinematics at the host rate use this same matrix.
    """
    a, b, c = local_to_body_rows(roll_rad, pitch_rad, heading_rad)
    return np.array([[a[0], a[1], a[2]], [b[0], b[1], b[2]], [c[0], c[1], c[2]]])


@register_jitable
def air_velocity_body_components(airspeed_m_s: float, alpha_rad: float, beta_rad: float) -> tuple:
    """:func:`air_velocity_body` as a 3-tuple (x forward, y right, z down)."""
    ca, sa = math.cos(alpha_rad), math.sin(alpha_rad)
    cb, sb = math.cos(beta_rad), math.sin(beta_rad)
    return airspeed_m_s * ca * cb, airspeed_m_s * sb, airspeed_m_s * sa * cb


@numba.njit(cache=True)
def air_velocity_body(airspeed_m_s: float, alpha_rad: float, beta_rad: float) -> np.ndarray:
    """Air-relative velocity in body axes from airspeed, angle of attack and side-slip (wind to body axes).

    V (cos a cos b, sin b, sin a cos b): x forward, y right, z down.
    """
    x, y, z = air_velocity_body_components(airspeed_m_s, alpha_rad, beta_rad)
    return np.array([x, y, z])


@numba.njit(cache=True)
def air_velocity_enu(
    airspeed_m_s: float,
    alpha_rad: float,
    beta_rad: float,
    roll_rad: float,
    pitch_rad: float,
    heading_rad: float,
) -> tuple[float, float, float]:
    """Air-relative velocity (east, north, up) [m/s] from the air data and the Euler angles.

    :func:`air_velocity_body` rotated by the transpose of :func:`local_to_body` (body to NED),
    then NED to ENU. Compiled and on plain floats: the autopilot calls it at every frame.
    """
    v = air_velocity_body_components(airspeed_m_s, alpha_rad, beta_rad)
    m0, m1, m2 = local_to_body_rows(roll_rad, pitch_rad, heading_rad)
    north = m0[0] * v[0] + m1[0] * v[1] + m2[0] * v[2]
    east = m0[1] * v[0] + m1[1] * v[1] + m2[1] * v[2]
    down = m0[2] * v[0] + m1[2] * v[1] + m2[2] * v[2]
    return east, north, -down


def steady_flight_attitude(
    alpha_rad: float, beta_rad: float, roll_rad: float, track_rad: float, flight_path_rad: float = 0.0
) -> tuple[float, float]:
    """Pitch and heading [rad] for flight along an air-relative track, level or climbing.

    The air velocity in body axes is V (cos a cos b, sin b, sin a cos b). Its vertical NED
    component is -V sin(gamma) for A sin(theta) - B cos(theta) = sin(gamma), with A = cos a cos b
    and B = sin(phi) sin(b) + cos(phi) sin(a) cos(b): theta = atan2(B, A) + asin(sin(gamma) / |(A, B)|)
    (level flight, gamma = 0: tan(theta) = B / A). The heading then rotates the air velocity's
    horizontal direction onto `track_rad` (from north, clockwise).

    Parameters
    ----------
    alpha_rad, beta_rad, roll_rad : float
        Angle of attack, side-slip and roll.
    track_rad : float
        Air-relative track, from north, clockwise.
    flight_path_rad : float
        Air-relative flight-path angle gamma, positive climbing (default level).
    """
    ca, sa = math.cos(alpha_rad), math.sin(alpha_rad)
    cb, sb = math.cos(beta_rad), math.sin(beta_rad)
    a = ca * cb
    b = math.sin(roll_rad) * sb + math.cos(roll_rad) * sa * cb
    theta = math.atan2(b, a) + math.asin(math.sin(flight_path_rad) / math.hypot(a, b))
    d = local_to_body(roll_rad, theta, 0.0).T @ air_velocity_body(1.0, alpha_rad, beta_rad)
    psi = (track_rad - math.atan2(d[1], d[0])) % (2.0 * math.pi)
    return theta, psi
