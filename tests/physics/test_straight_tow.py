"""Straight tow at constant velocity: the cable settles to the critical angle.

With no tangential drag (C_t = 0) and no end body, a straight cable inclined at phi to the
horizontal is an exact steady solution when the normal components of weight and drag balance,

    mu g cos(phi) = 1/2 rho C_n d V^2 sin^2(phi),

and the tension then grows linearly up the cable, tau(s) = mu g sin(phi) s (s measured from
the free end), carrying the tangential weight. Both are checked against a forward simulation of
cable.py (constant density, top moving in a straight line) that starts hanging vertically.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.physics.atmosphere import GRAVITY_M_S2, Atmosphere
from cosim.physics.cable import CableModel, CableParameters, DrogueParameters

DENSITY = 1.0
ALTITUDE = 1500.0


def critical_angle(cable: CableParameters, speed: float, mass_per_length: float | None = None) -> float:
    """Root of mu g cos(phi) = 1/2 rho Cn d V^2 sin^2(phi), in (0, pi/2)."""
    mu = cable.linear_density_kg_m if mass_per_length is None else mass_per_length
    k = 0.5 * DENSITY * cable.drag_normal * cable.diameter_m * speed**2 / (mu * GRAVITY_M_S2)
    c = (-1.0 + math.sqrt(1.0 + 4.0 * k * k)) / (2.0 * k)  # k cos^2 + cos - k = 0
    return math.acos(c)


def tow(cable: CableParameters, drogue: DrogueParameters, speed: float, duration: float, start_deg: float):
    """Tow from a straight cable trailing at `start_deg` below the horizontal, moving with the top."""
    model = CableModel(cable, drogue, Atmosphere("constant", DENSITY))
    top0 = np.array([0.0, 0.0, ALTITUDE])
    depth = cable.link_length_m * np.arange(1, cable.links + 1)
    start = math.radians(start_deg)
    q = top0 + np.outer(depth, [-math.cos(start), 0.0, -math.sin(start)])
    v = np.tile([speed, 0.0, 0.0], (cable.links, 1))  # consistent with the length constraints
    model.init(top0, np.array([speed, 0.0, 0.0]), q, v, tow_acceleration=np.zeros(3))

    def motion(t):
        t = np.asarray(t, float)
        p = np.zeros(t.shape + (3,))
        p[..., 0] = speed * t
        p[..., 2] = ALTITUDE
        vel = np.zeros_like(p)
        vel[..., 0] = speed
        return p, vel, np.zeros_like(p)

    history = model.simulate(motion, duration, 1.0 / 120.0, output_every=120)
    assert history.status == "ok"
    chain = np.vstack([history.top_position_m[-1][None, :], history.positions_m[-1]])
    d = chain[:-1] - chain[1:]
    # angle below the horizontal of each link, the cable trailing behind (-x) the top
    angles = np.arctan2(d[:, 2], d[:, 0])
    assert np.all(np.abs(d[:, 1]) < 1e-9)
    return angles, history.tensions_N[-1], model


# (speed, initial angle, settling time): slower tows settle more slowly (weaker drag damping).
# Started far from equilibrium in a fast flow (60 m/s from 20 deg) the free end of the
# inextensible cable goes slack during the transient, which cable.py reports; not used here.
CASES = [(15.0, 45.0, 160.0), (30.0, 89.0, 60.0), (40.0, 45.0, 60.0)]


@pytest.mark.slow
@pytest.mark.parametrize("speed, start_deg, duration", CASES)
def test_settles_to_critical_angle(speed, start_deg, duration):
    cable = CableParameters(length_m=500.0, links=25, drag_tangential=0.0, lumping="paper")
    no_body = DrogueParameters(mass_kg=0.0, diameter_m=0.0, drag_coefficient=0.0)
    phi = critical_angle(cable, speed)
    angles, tensions, model = tow(cable, no_body, speed, 2 * duration, start_deg)
    # Every link, the lower ones included, lies at the critical angle, and the tension carries the
    # tangential weight of the cable below, tau_j = mu g sin(phi) (L - s_j): this lumping puts each
    # link's own drag and mass on its lower node, so the lumped cable's equilibrium is exact.
    # Measured after the settling time: 1e-10 deg and 1e-11 relative (half of it: 5e-5 deg).
    np.testing.assert_allclose(np.degrees(angles), math.degrees(phi), rtol=0, atol=1e-8)
    below = model.masses_kg[::-1].cumsum()[::-1]
    np.testing.assert_allclose(tensions, below * GRAVITY_M_S2 * math.sin(phi), rtol=1e-9)


@pytest.mark.slow
def test_long_cable_with_tiny_drogue_lower_links():
    """A 2.25 km cable with a 10 g body: the lower links settle at the critical angle."""
    speed = 30.0
    cable = CableParameters(length_m=2250.0, links=40, drag_tangential=0.0, lumping="paper")
    tiny = DrogueParameters(mass_kg=0.01, diameter_m=0.01, drag_coefficient=0.0)
    phi = critical_angle(cable, speed)
    angles, _, _ = tow(cable, tiny, speed, 500.0, 89.0)
    # The last node carries mu l + 10 g and the drag of link n only, so the last link sits
    # exactly at the critical angle of mu_eff = mu + M/l (measured after 500 s: 6e-11 deg); the
    # links above at the cable's own.
    mu_eff = cable.linear_density_kg_m + tiny.mass_kg / cable.link_length_m
    assert math.degrees(angles[-1]) == pytest.approx(
        math.degrees(critical_angle(cable, speed, mu_eff)), abs=1e-8
    )
    np.testing.assert_allclose(np.degrees(angles[-10:-1]), math.degrees(phi), atol=0.02)
    np.testing.assert_allclose(np.degrees(angles), math.degrees(phi), atol=0.2)
