"""Analytic chains against the lumped and continuum cable (drag off).

The references are the classical Bessel-function solutions of the heavy chain, derived here
independently of the package:

- Hanging chain, tension tau(s) = g (M + mu s) with s measured up from the tip. Small transverse
  motion obeys mu y_tt = (tau y_s)_s. With sigma = s + M/mu and z = 2 omega sqrt(sigma/g) the
  mode shapes are y = A J0(z) + B Y0(z). The top (sigma = L + M/mu) is fixed; at the tip the
  mass M obeys -M omega^2 y = tau y_s, i.e. A (2 J1(z_a)/z_a - J0(z_a)) + B (2 Y1(z_a)/z_a -
  Y0(z_a)) = 0 with z_a = 2 omega sqrt(M/(mu g)). Without a tip mass B = 0 and
  omega_k = (j_{0,k}/2) sqrt(g/L).
- Rotating chain (top driven on a small circle at rate omega, no drag): the steady radius r(s)
  obeys exactly the same equation with the top radius prescribed, so R_d/R_t = y(0)/y(L), and
  the critical speeds (R_t -> 0 for a finite drogue radius) are the hanging-chain frequencies.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import j0, j1, jn_zeros, y0, y1

from cosim.physics.cable import CableModel, CableParameters, DrogueParameters
from cosim.physics.equilibrium import continuum_from_drogue, lumped_from_drogue, lumped_stability

G = 9.81
LENGTH = 2250.0
MU = 0.0095
TIP = 5.0
TOP_Z = 2500.0
NO_DRAG = dict(drag_normal=0.0, drag_tangential=0.0)


def _tip_condition(z_a: float) -> tuple[float, float]:
    return 2 * j1(z_a) / z_a - j0(z_a), 2 * y1(z_a) / z_a - y0(z_a)


def bessel_shape(omega: float, tip_mass: float, s: np.ndarray | float) -> np.ndarray:
    """Mode/rotation shape y(s) (arbitrary scale), s measured up from the tip."""
    a = tip_mass / MU
    z_a = 2 * omega * math.sqrt(a / G)
    cj, cy = _tip_condition(z_a)
    z = 2 * omega * np.sqrt((np.asarray(s) + a) / G)
    return cy * j0(z) - cj * y0(z)


def bessel_frequencies(tip_mass: float, count: int) -> np.ndarray:
    """First `count` natural frequencies [rad/s] of the hanging chain."""
    if tip_mass == 0.0:
        return jn_zeros(0, count) / 2 * math.sqrt(G / LENGTH)
    grid = np.linspace(1e-3, 1.0, 4000)
    values = bessel_shape(grid, tip_mass, LENGTH)
    roots = [
        brentq(lambda w: float(bessel_shape(w, tip_mass, LENGTH)), a, b, xtol=1e-14)
        for a, b, va, vb in zip(grid[:-1], grid[1:], values[:-1], values[1:], strict=True)
        if va * vb < 0
    ]
    return np.array(roots[:count])


def hanging_model(links: int, tip_mass: float, lumping: str = "paper") -> CableModel:
    cable = CableParameters(length_m=LENGTH, links=links, linear_density_kg_m=MU, lumping=lumping, **NO_DRAG)
    return CableModel(cable, DrogueParameters(mass_kg=tip_mass, drag_coefficient=0.0))


def lumped_frequencies(links: int, tip_mass: float, count: int, lumping: str = "paper") -> np.ndarray:
    """Natural frequencies of the linearised lumped chain hanging from a fixed top."""
    model = hanging_model(links, tip_mass, lumping)
    eq = lumped_from_drogue(model, 0.0, 0.0, TOP_Z)  # omega = 0: a chain hanging at rest
    lam = lumped_stability(model, eq)
    assert np.max(np.abs(lam.real)) < 1e-8 * np.max(np.abs(lam))  # conservative: no growth or decay
    w = np.sort(np.abs(lam.imag))
    # each mode appears four times: +-i omega, in two perpendicular planes
    np.testing.assert_allclose(w[0::4], w[3::4], rtol=1e-6)
    return w[0::4][:count]


def test_bessel_reference_reproduces_design_periods():
    # docs/architecture.md section 7 quotes the baseline cable's pendulum periods (tip mass included) as
    # "about 85 s and 31.5 s": a check of the reference solution itself.
    w = bessel_frequencies(TIP, 2)
    periods = 2 * math.pi / w
    assert periods[0] == pytest.approx(85.0, abs=0.5)
    assert periods[1] == pytest.approx(31.5, abs=0.1)


@pytest.mark.parametrize(
    "lumping, counts, order, bound",
    [
        ("paper", (10, 20, 50, 100), 1, [3e-3, 5e-3, 1e-2]),  # at n = 100
        ("split", (10, 20, 40), 2, [3e-4, 3e-3, 1e-2]),  # at n = 40 (measured 1.8e-4, 2.4e-3, 9.7e-3)
    ],
)
@pytest.mark.parametrize("tip_mass", [0.0, TIP])
def test_hanging_chain_frequencies_converge_to_bessel(tip_mass, lumping, counts, order, bound):
    """The paper's lumping converges at first order in 1/n, the split one at second."""
    exact = bessel_frequencies(tip_mass, 3)
    errors = []
    for n in counts:
        errors.append(np.abs(lumped_frequencies(n, tip_mass, 3, lumping) / exact - 1))
    errors = np.array(errors)
    # monotone convergence, mode by mode, and close at the finest n
    assert np.all(np.diff(errors, axis=0) < 0), errors
    assert np.all(errors[-1] < bound), errors[-1]
    # the order: refining the links by r divides the error by about r^order
    expected = (counts[-1] / counts[-2]) ** order
    ratio = errors[-2] / errors[-1]
    assert np.all((ratio > 0.8 * expected) & (ratio < 1.3 * expected)), ratio


def test_hanging_chain_without_tip_mass_matches_bessel_zeros_formula():
    # the closed form omega_k = (j0k / 2) sqrt(g/L) against the lumped chain at n = 100
    w = lumped_frequencies(100, 0.0, 3)
    exact = jn_zeros(0, 3) / 2 * math.sqrt(G / LENGTH)
    np.testing.assert_allclose(w, exact, rtol=1e-2)


def _signed_top_radius(eq) -> float:
    # Without drag the cable stays in the plane through the axis and the drogue: the top is at
    # (x, 0) with x < 0 when it is on the opposite side of the axis from the drogue.
    assert abs(eq.top_position_m[1]) < 1e-9 * max(1.0, abs(eq.top_position_m[0]))
    return float(eq.top_position_m[0])


DROGUE_RADIUS = 0.01  # small amplitude: the nonlinear correction is O((R/L)^2)


@pytest.mark.parametrize("omega", [0.03, 0.1, 0.15, 0.3])
def test_rotating_chain_radius_ratio(omega):
    exact = float(bessel_shape(omega, TIP, 0.0) / bessel_shape(omega, TIP, LENGTH))
    cable = CableParameters(length_m=LENGTH, linear_density_kg_m=MU, lumping="paper", **NO_DRAG)
    drogue = DrogueParameters(mass_kg=TIP, drag_coefficient=0.0)
    cont = continuum_from_drogue(cable, drogue, None, DROGUE_RADIUS, omega, TOP_Z)
    assert DROGUE_RADIUS / _signed_top_radius(cont) == pytest.approx(exact, rel=1e-6)
    errors = []
    for n in (10, 20, 50, 100):
        eq = lumped_from_drogue(hanging_model(n, TIP), DROGUE_RADIUS, omega, TOP_Z)
        errors.append(abs(DROGUE_RADIUS / _signed_top_radius(eq) / exact - 1))
    assert np.all(np.diff(errors) < 0), errors
    assert errors[-1] < 0.03


@pytest.mark.parametrize("k, bracket", [(0, (0.06, 0.09)), (1, (0.18, 0.22))])
def test_rotating_chain_critical_speeds(k, bracket):
    """The rate at which the top radius vanishes for a finite drogue radius (resonance)."""
    exact = bessel_frequencies(TIP, 2)[k]
    cable = CableParameters(length_m=LENGTH, linear_density_kg_m=MU, lumping="paper", **NO_DRAG)
    drogue = DrogueParameters(mass_kg=TIP, drag_coefficient=0.0)

    def top_continuum(w):
        return _signed_top_radius(continuum_from_drogue(cable, drogue, None, DROGUE_RADIUS, w, TOP_Z))

    assert brentq(top_continuum, *bracket, xtol=1e-12) == pytest.approx(exact, rel=1e-7)
    errors = []
    for n in (20, 50, 100):
        model = hanging_model(n, TIP)
        w_c = brentq(
            lambda w, model=model: _signed_top_radius(lumped_from_drogue(model, DROGUE_RADIUS, w, TOP_Z)),
            *bracket,
            xtol=1e-12,
        )
        errors.append(abs(w_c / exact - 1))
        # the lumped critical speed is the lumped chain's own natural frequency
        assert w_c == pytest.approx(lumped_frequencies(n, TIP, k + 1)[k], rel=1e-6)
    assert np.all(np.diff(errors) < 0), errors
    assert errors[-1] < 5e-3
