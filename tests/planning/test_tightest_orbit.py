"""The tightest plain orbit within the limits in a wind (cosim.planning.tightest_orbit), checked by hand.

Without a cable and with only a bank limit, an airspeed-held level circle of radius R in a
uniform wind w has a closed form: its ground speed along the unit tangent e is
V_g = e.w + sqrt(V^2 - |w|^2 + (e.w)^2), independent of R; the airspeed is constant, so the
acceleration is normal to the air velocity and horizontal, and the coordinated bank is
tan(bank) = |a| / g with |a| = (V_g^2 / R) sqrt(1 + (dV_g/dtheta / V_g)^2). The tightest radius
within a bank limit is then max over theta of V_g^2 sqrt(1 + (V_g'/V_g)^2) / (g tan(limit)),
computed here on its own and compared with the search, which finds it through the limit check of
the sampled airspeed-held orbit, led by a predictor that is deliberately wrong by 8 %.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.physics.atmosphere import GRAVITY_M_S2, WindField
from cosim.planning.limits import Limits, check_limits
from cosim.planning.tightest_orbit import (
    SEARCH_TOLERANCE,
    calm_radius,
    flying_limits,
    tightest_radius,
)
from cosim.planning.wind_orbit import CircleGeometry, airspeed_held_circle

ALTITUDE_M = 2500.0
BANK_ONLY = Limits(
    max_bank_rad=math.radians(30.0), min_airspeed_m_s=None, max_airspeed_m_s=None, max_load_factor=None,
    max_longitudinal_acceleration_m_s2=None, max_climb_rate_m_s=None, max_lift_coefficient=None,
)  # fmt: skip


def closed_form_radius(airspeed: float, wind_east: float, bank_rad: float) -> float:
    """The module docstring's tightest radius, on a fine phase grid."""
    theta = np.linspace(0.0, 2 * math.pi, 20001)
    along = -np.sin(theta) * wind_east  # e = (-sin, cos): counter-clockwise; w = (wind_east, 0)
    ground = along + np.sqrt(airspeed**2 - wind_east**2 + along**2)
    slope = np.gradient(ground, theta)
    need = ground**2 * np.sqrt(1.0 + (slope / ground) ** 2)
    return float(need.max() / (GRAVITY_M_S2 * math.tan(bank_rad)))


def orbit_check(airspeed: float, wind: WindField, limits: Limits):
    """The limit check of the sampled airspeed-held circle of radius R (no cable)."""

    def check(radius_m: float):
        orbit = airspeed_held_circle(CircleGeometry(radius_m, ALTITUDE_M), airspeed, wind)
        t = np.linspace(0.0, orbit.period_s, 720, endpoint=False)
        p, v, a = orbit(t)
        return check_limits(t, p, v, a, limits=limits, wind=wind, periodic=True)

    return check


@pytest.mark.parametrize("airspeed, wind_east", [(35.0, 8.0), (30.0, 8.0), (45.0, 0.0)])
def test_search_finds_the_closed_form_radius_through_a_wrong_predictor(airspeed, wind_east):
    wind = WindField("uniform", east_m_s=wind_east) if wind_east else WindField()
    exact = orbit_check(airspeed, wind, BANK_ONLY)
    calls = []

    def counted(radius_m):
        calls.append(radius_m)
        return exact(radius_m)

    def predict(radius_m):  # 8 % optimistic: it calls feasible what is 8 % too tight
        return exact(radius_m * 1.08)

    start = calm_radius(airspeed, BANK_ONLY.max_bank_rad)
    answer = tightest_radius(counted, predict, start)
    needed = closed_form_radius(airspeed, wind_east, BANK_ONLY.max_bank_rad)
    assert answer.feasible and answer.active_limit == "bank_deg"
    # the answer is feasible and one step tighter is not: needed lies in (R / (1 + tol), R]
    assert needed / (1 + SEARCH_TOLERANCE) < answer.radius_m <= needed * (1 + SEARCH_TOLERANCE) ** 2
    assert answer.radius_m >= needed * (1 - 1e-3)  # never tighter than the closed form
    assert answer.tighter_radius_m == pytest.approx(answer.radius_m / (1 + SEARCH_TOLERANCE))
    worst = answer.report.checks["bank_deg"].worst_value
    assert worst <= 30.0 and worst > 30.0 - 1.0  # the tightest: within a degree of the limit
    assert len(calls) <= 8  # the predictor does the bisection; the exact check only the last steps
    if wind_east:  # the wind asks for a wider orbit than calm air, by the ground speed's swing
        assert needed > start * ((airspeed + 0.8 * wind_east) / airspeed) ** 2


def test_no_orbit_below_the_airspeed_band_names_the_airspeed_limit():
    wind = WindField("uniform", east_m_s=8.0)
    limits = flying_limits(Limits(max_bank_rad=math.radians(40.0), min_airspeed_m_s=28.0))
    assert limits.min_airspeed_m_s == pytest.approx(30.0, abs=1e-5)  # the 2 m/s flying margin
    check = orbit_check(29.0, wind, limits)  # 29 m/s is inside the band, not inside its margin
    answer = tightest_radius(check, check, calm_radius(29.0, limits.max_bank_rad))
    assert not answer.feasible and math.isnan(answer.radius_m)
    assert answer.active_limit == "airspeed_min_m_s"
    assert "airspeed_min_m_s" in answer.line(29.0)
    # at the band's edge the held airspeed's ripple is no violation: an orbit exists
    edge = orbit_check(30.0, wind, limits)
    assert tightest_radius(edge, edge, calm_radius(30.0, limits.max_bank_rad)).feasible
