"""Both lumpings against the continuum: their order of convergence and Richardson's estimate.

The case is the issue's independent check (constant density 0.957 kg/m^3, the baseline cable and
drogue, a 178.25 m towplane orbit at 32 s), where an independent code found the continuum drogue
circle at 12.751 m and -11.3 %, -5.6 %, -2.7 % (paper) and -3.7 %, -0.95 %, -0.24 % (split) at
n = 20, 40, 80. The references here are the continuum solver (an independent discretisation, the
arclength ODE) and the orders the two lumpings must have (first and second in 1/n).
"""

from __future__ import annotations

import math

import pytest

from cosim.physics.atmosphere import Atmosphere
from cosim.physics.cable import CableModel, CableParameters, DrogueParameters
from cosim.physics.equilibrium import nearest_orbit_solution, solve_orbit
from cosim.physics.equilibrium.convergence import richardson

AIR = Atmosphere("constant", 0.957)
RADIUS = 178.25
SPEED = 2 * math.pi * RADIUS / 32.0
ALTITUDE = 2500.0
LINKS = (20, 40, 80)


@pytest.fixture(scope="module")
def continuum_radius() -> float:
    (sol,) = solve_orbit((CableParameters(), DrogueParameters(), AIR), SPEED, RADIUS, ALTITUDE,
                         kind="continuum", scan_points=12, max_drogue_radius_m=30.0)  # fmt: skip
    return sol.drogue_radius_m


def _drogue_radius(links: int, lumping: str) -> float:
    model = CableModel(CableParameters(links=links, lumping=lumping), DrogueParameters(), AIR)
    return nearest_orbit_solution(model, SPEED, RADIUS, ALTITUDE, 12.0).drogue_radius_m


@pytest.fixture(scope="module", params=["paper", "split"])
def series(request) -> tuple[str, list[float]]:
    return request.param, [_drogue_radius(n, request.param) for n in LINKS]


def test_continuum_is_the_independent_value(continuum_radius):
    assert continuum_radius == pytest.approx(12.751, abs=2e-3)


def test_paper_lumping_at_20_links_is_the_independent_value():
    # the independent code's 20-link paper-lumping answer for this case
    assert _drogue_radius(20, "paper") == pytest.approx(11.3097, abs=1e-3)


def test_order_of_convergence(series, continuum_radius):
    """The error falls by 2^p per doubling of n: p = 1 for the paper's lumping, 2 for the split one."""
    lumping, radii = series
    errors = [continuum_radius - r for r in radii]
    assert all(e > 0 for e in errors), errors  # both approach the continuum from below
    ratios = [a / b for a, b in zip(errors, errors[1:], strict=False)]
    if lumping == "paper":
        assert all(1.8 < r < 2.3 for r in ratios), ratios  # measured 2.03, 2.03
    else:
        # the acceptance: at least 3.3x per doubling, 4.5 % at n = 20, 1.2 % at n = 40
        assert all(r >= 3.3 for r in ratios), ratios  # measured 3.83, 3.96
        assert errors[0] <= 0.045 * continuum_radius  # measured 3.66 %
        assert errors[1] <= 0.012 * continuum_radius  # measured 0.95 %


def test_richardson_estimate_against_the_continuum(series, continuum_radius):
    """Richardson from 20 and 40 links at the lumping's order: near the continuum, its error estimate true."""
    lumping, radii = series
    order = CableModel(CableParameters(lumping=lumping), DrogueParameters()).convergence_order
    extrapolated, estimate = richardson(radii[0], radii[1], order=order)
    assert extrapolated == pytest.approx(continuum_radius, rel=3e-3)  # split measured -0.05 %, paper +0.16 %
    # the estimated error of the 20-link answer against its true error (the continuum's), and
    # against a finer n: the 40-link answer's estimate from 40 and 80
    assert estimate == pytest.approx(continuum_radius - radii[0], rel=0.05)
    _, fine_estimate = richardson(radii[1], radii[2], order=order)
    assert fine_estimate == pytest.approx(continuum_radius - radii[1], rel=0.05)
