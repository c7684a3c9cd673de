"""The orbit search against the closed-form rotating chain (no drag, with and without a tip mass).

References, derived here from the Bessel-function solution of the heavy chain (as in
tests/physics/test_chain_analytic.py, independently of the package):

- Small-amplitude whirl. With the tension tau(s) = g (M + mu s), s measured up from the tip, the
  steady radius obeys mu omega^2 r + (tau r')' = 0, whose solution with the tip condition is
  r(s) = A [c_Y J0(z) - c_J Y0(z)], z = 2 omega sqrt((s + M/mu)/g). A tow point on a circle of
  radius R_t gives the drogue R_d = R_t r(0)/r(L): beyond 1 in size near a critical speed, of
  either sign (the drogue on the towplane's side of the axis, or on the other).
- Critical speeds omega_k: the zeros of r(L) (hanging-chain frequencies). Above omega_k the chain
  can whirl freely in its k-th mode with the top on the axis, a finite-amplitude solution whose
  shape has k - 1 crossings of the axis (the k-th Sturm-Liouville eigenfunction). A tow point on
  a small circle R_t next to the axis therefore meets two equilibria near each such free whirl,
  with the top just on one side of the axis or the other: k - 1 or k crossings. So at a rate
  omega with K critical speeds below it there are exactly 1 + 2K equilibria for a small R_t.

The old scan (drogue radii up to 2 R_t) found only the first of them.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import j0, j1, jn_zeros, y0, y1

from cosim.physics.cable import CableModel, CableParameters, DrogueParameters
from cosim.physics.equilibrium import solve_orbit

G = 9.81
LENGTH = 2250.0
MU = 0.0095
TOP_Z = 2500.0
TOWPLANE_RADIUS = 1.0  # a small circle next to the axis [m]
#: For the comparison with the linear (small-amplitude) theory: its error is O((r')^2).
SMALL_RADIUS = 0.1


def bessel_shape(omega: float, tip_mass: float, s: float) -> float:
    """The whirl's radius r(s) (arbitrary scale), s up from the tip."""
    a = tip_mass / MU
    z_a = 2 * omega * math.sqrt(a / G)
    z = 2 * omega * math.sqrt((s + a) / G)
    if tip_mass == 0.0:
        return float(j0(z))  # regular at a free end: J0 only
    c_j, c_y = 2 * j1(z_a) / z_a - j0(z_a), 2 * y1(z_a) / z_a - y0(z_a)
    return float(c_y * j0(z) - c_j * y0(z))


def critical_speeds(tip_mass: float, count: int) -> np.ndarray:
    """The first `count` critical speeds [rad/s]: zeros of r(L)."""
    if tip_mass == 0.0:
        return jn_zeros(0, count) / 2 * math.sqrt(G / LENGTH)
    grid = np.linspace(1e-3, 1.2, 6000)
    values = [bessel_shape(w, tip_mass, LENGTH) for w in grid]
    roots = [
        brentq(lambda w: bessel_shape(w, tip_mass, LENGTH), a, b, xtol=1e-14)
        for a, b, va, vb in zip(grid[:-1], grid[1:], values[:-1], values[1:], strict=True)
        if va * vb < 0
    ]
    return np.array(roots[:count])


def cable(links: int) -> CableParameters:
    return CableParameters(length_m=LENGTH, links=links, linear_density_kg_m=MU, lumping="paper",
                           drag_normal=0.0, drag_tangential=0.0)  # fmt: skip


def axis_crossings(eq) -> int:
    """Sign changes of the chain's x coordinate from the tow point to the drogue (drag-free: planar)."""
    x = np.concatenate([[eq.top_position_m[0]], eq.positions_m[:, 0]])
    return int(np.sum(np.sign(x[1:]) != np.sign(x[:-1])))


def signed_ratio(eq) -> float:
    """R_d / R_t with the sign of the side: + when the drogue is on the towplane's side of the axis."""
    return eq.drogue_radius_m / eq.towplane_radius_m * (1.0 if math.cos(eq.phase_lead_rad) > 0 else -1.0)


def rate_between(tip_mass: float, k: int) -> float:
    """A rate midway between the k-th and (k+1)-th critical speeds (k = 0: below the first)."""
    w = np.concatenate([[0.0], critical_speeds(tip_mass, k + 1)])
    return 0.5 * (w[k] + w[k + 1])


def check_branches(solutions, expected_pairs: int, towplane_radius: float = TOWPLANE_RADIUS) -> None:
    assert len(solutions) == 1 + 2 * expected_pairs, [s.drogue_radius_m for s in solutions]
    for eq in solutions:
        assert eq.towplane_radius_m == pytest.approx(towplane_radius, rel=1e-8)
    radii = [s.drogue_radius_m for s in solutions]
    assert radii == sorted(radii)
    # the whirling pairs, largest first: mode 1 (no crossing of the axis), mode 2, ...
    pairs = [solutions[-2 * k - 2 : len(solutions) - 2 * k] for k in range(expected_pairs)]
    for k, pair in enumerate(pairs, start=1):
        assert sorted(axis_crossings(eq) for eq in pair) == [k - 1, k], k
        a, b = (eq.drogue_radius_m for eq in pair)
        assert abs(a - b) < 0.01 * LENGTH  # both next to the same free whirl
        assert {math.cos(eq.phase_lead_rad) > 0 for eq in pair} == {True, False}  # the top on either side
        assert min(a, b) > 2 * towplane_radius  # far outside the old scan


@pytest.mark.parametrize("tip_mass", [0.0, 5.0])
@pytest.mark.parametrize("pairs", [1, 2])
def test_lumped_orbit_search_finds_every_whirling_branch(tip_mass, pairs):
    omega = rate_between(tip_mass, pairs)
    model = CableModel(cable(50), DrogueParameters(mass_kg=tip_mass, drag_coefficient=0.0))
    solutions = solve_orbit(model, omega * TOWPLANE_RADIUS, TOWPLANE_RADIUS, TOP_Z, stability=False)
    check_branches(solutions, pairs)


@pytest.mark.parametrize(("tip_mass", "pairs"), [(0.0, 3), (5.0, 2)])
def test_continuum_orbit_search_matches_the_bessel_whirl(tip_mass, pairs):
    """A rate just above a critical speed: the small-amplitude drogue circle is several times wider
    than the towplane's, and 2K more equilibria whirl in the lower modes."""
    w = critical_speeds(tip_mass, pairs + 1)
    omega = w[pairs - 1] + 0.1 * (w[pairs] - w[pairs - 1])
    exact = bessel_shape(omega, tip_mass, 0.0) / bessel_shape(omega, tip_mass, LENGTH)
    assert abs(exact) > 2.0  # the case: a drogue circle wider than twice the towplane's
    drogue = DrogueParameters(mass_kg=tip_mass, drag_coefficient=0.0)
    solutions = solve_orbit((cable(20), drogue), omega * SMALL_RADIUS, SMALL_RADIUS, TOP_Z,
                            kind="continuum")  # fmt: skip
    check_branches(solutions, pairs, SMALL_RADIUS)
    # the smallest is the forced whirl: R_d / R_t of the Bessel solution, side included
    assert signed_ratio(solutions[0]) == pytest.approx(exact, rel=1e-4)


def test_a_drogue_circle_wider_than_the_towplane_below_the_first_critical_speed():
    """Below the first critical speed with a tip mass the drogue swings outside the towplane
    (ratio > 1, same side), the only equilibrium."""
    omega = 0.95 * critical_speeds(5.0, 1)[0]
    exact = bessel_shape(omega, 5.0, 0.0) / bessel_shape(omega, 5.0, LENGTH)
    assert exact > 1.0
    model = CableModel(cable(100), DrogueParameters(mass_kg=5.0, drag_coefficient=0.0))
    solutions = solve_orbit(model, omega * TOWPLANE_RADIUS, TOWPLANE_RADIUS, TOP_Z, stability=False)
    assert len(solutions) == 1
    assert solutions[0].drogue_radius_m > TOWPLANE_RADIUS
    assert signed_ratio(solutions[0]) == pytest.approx(exact, rel=0.05)  # n = 100: lumping error
