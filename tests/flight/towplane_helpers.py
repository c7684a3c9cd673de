"""Shared by the JSBSim towplane and autopilot tests: the baseline orbit, tow loads, a circle fit.

The circle fit here is a plain algebraic (Kasa) fit, deliberately independent of
``cosim.coupling.metrics.fit_circle``, so that the towplane tests do not lean on the code they help check.
"""

from __future__ import annotations

import math

import numpy as np

RADIUS_M = 178.25  # docs/architecture.md section 7: 35 m/s, 32 s per revolution
AIRSPEED_M_S = 35.0
ALTITUDE_M = 2500.0


def baseline_tow_force(azimuth_rad: float) -> np.ndarray:
    """About the baseline cable's pull (233 N top tension) on a counter-clockwise orbit.

    The cable leaves the hitch 80 deg below the horizontal; its small horizontal part points
    mostly aft and a little outward.
    """
    tension = 233.0
    down = math.radians(80.0)
    outward = np.array([math.cos(azimuth_rad), math.sin(azimuth_rad), 0.0])
    forward = np.array([-math.sin(azimuth_rad), math.cos(azimuth_rad), 0.0])
    horizontal = (-0.8 * forward + 0.6 * outward) * math.cos(down)
    return tension * (horizontal + np.array([0.0, 0.0, -math.sin(down)]))


def rotate_z(v: np.ndarray, angle: float) -> np.ndarray:
    """`v` rotated by `angle` about the vertical."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])


def fit_circle(xy: np.ndarray) -> tuple[np.ndarray, float]:
    """Algebraic (Kasa) least-squares circle: centre and radius."""
    A = np.column_stack([2 * xy[:, 0], 2 * xy[:, 1], np.ones(len(xy))])
    b = (xy**2).sum(axis=1)
    cx, cy, c = np.linalg.lstsq(A, b, rcond=None)[0]
    return np.array([cx, cy]), math.sqrt(c + cx**2 + cy**2)


def fly_open_loop(towplane, force0: np.ndarray, seconds: float, every: int = 12) -> list:
    """Fly `seconds` with the controls held, the tow force `force0` turning with the CG's track.

    Returns the towplane's state (:meth:`cosim.flight.towplane.Towplane.state`) every `every` frames.
    """
    _, v0 = towplane.cg_state()
    chi0 = math.atan2(v0[1], v0[0])
    states = []
    for k in range(int(seconds / towplane.dt_s)):
        _, v = towplane.cg_state()
        towplane.set_tow_force(rotate_z(force0, math.atan2(v[1], v[0]) - chi0))
        towplane.run()
        if k % every == 0:
            states.append(towplane.state())
    return states


def trimmed_at(point, new_towplane):
    """A towplane trimmed with its hitch on an operating point's orbit, as the autopilot design trims it.

    `point` is a :class:`cosim.flight.design_point.OperatingPoint`; `new_towplane` the fixture.
    """
    tp = new_towplane()
    tp.initialize_tow_point_orbit(
        point.radius_m, point.airspeed_m_s / point.radius_m, point.altitude_m, 0.0, point.tow_force(0.0, 1)
    )
    return tp
