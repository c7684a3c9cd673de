"""The cable's one force law (cosim.physics.cable.forces) against hand-computed drag, its tangent
derivative against finite differences, and the stable sub-step rule against its definition."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.physics.atmosphere import Atmosphere
from cosim.physics.cable import CableModel, CableParameters, DrogueParameters, substeps
from cosim.physics.cable.forces import (
    drogue_drag,
    link_drag,
    link_drag_coefficients,
    link_drag_tangent_derivative,
    node_force,
)
from cosim.physics.cable.stepping import RK4_STABILITY_FRACTION, stable_step_s

RHO = 1.2
LINE = {"diameter_m": 0.01, "drag_normal": 1.2, "drag_tangential": 0.01}


def _coefficients(length_m: float) -> tuple[float, float]:
    d, c_n, c_t = LINE["diameter_m"], LINE["drag_normal"], LINE["drag_tangential"]
    return link_drag_coefficients(RHO, d, c_n, c_t, length_m)


def test_link_drag_of_a_vertical_link_by_hand():
    # u = z, v = (3, 0, 4): v_n = (3, 0, 0), v_t = 4 z. Per unit length the normal drag is
    # -1/2 rho d C_n |v_n| v_n = -0.0648 N/m along x and the tangential -1/2 rho pi d C_t |v_t| v_t
    # = -6e-5 pi 16 N/m along z; a 10 m link carries ten times that.
    c_n, c_t = _coefficients(10.0)
    force = np.array(link_drag(c_n, c_t, 3.0, 0.0, 4.0, 0.0, 0.0, 1.0))
    np.testing.assert_allclose(force, [-0.648, 0.0, -6e-4 * math.pi * 16.0], rtol=1e-14, atol=1e-15)
    # the drag does not depend on which way the tangent points
    np.testing.assert_array_equal(link_drag(c_n, c_t, 3.0, 0.0, 4.0, 0.0, 0.0, -1.0), force)


def test_drogue_drag_and_weight_by_hand():
    # a 0.35 m sphere with C_D = 1 at v = (0, -6, 8) (|v| = 10): -1/2 rho C_D A |v| v, A = pi D^2/4
    drogue = DrogueParameters(mass_kg=5.0, diameter_m=0.35, drag_coefficient=1.0)
    area = math.pi * 0.35**2 / 4.0
    expected = -0.5 * RHO * area * 10.0 * np.array([0.0, -6.0, 8.0])
    np.testing.assert_allclose(drogue_drag(RHO, drogue.drag_area_m2, 0.0, -6.0, 8.0), expected, rtol=1e-14)
    # on the drogue's node the law adds the weight -m g z and the drogue drag to the link drag
    c_n, c_t = _coefficients(10.0)
    total = node_force(c_n, c_t, RHO, drogue.drag_area_m2, 5.0 * 9.81, 0.0, -6.0, 8.0, 0.0, 0.0, 1.0)
    link = np.array(link_drag(c_n, c_t, 0.0, -6.0, 8.0, 0.0, 0.0, 1.0))
    np.testing.assert_allclose(total, link + expected - [0.0, 0.0, 5.0 * 9.81], rtol=1e-14)


@pytest.mark.parametrize("lumping, share", [("paper", 1.0), ("split", 0.5)])
def test_cable_model_applies_the_law_with_air_relative_velocity(lumping, share):
    # one 10 m link, constant density, the drogue moving at v under the tow point straight above;
    # the node carries the share of the link that its lumping gives it (the rest is the tow point's)
    cable = CableParameters(length_m=10.0, links=1, linear_density_kg_m=0.1, lumping=lumping, **LINE)
    drogue = DrogueParameters(mass_kg=2.0, diameter_m=0.2, drag_coefficient=0.8)
    model = CableModel(cable, drogue, Atmosphere("constant", RHO))
    v = np.array([[3.0, 0.0, 4.0]])
    f, u = model.external_forces(np.array([0.0, 0.0, 10.0]), np.zeros((1, 3)), v)
    np.testing.assert_allclose(u, [[0.0, 0.0, 1.0]])
    link = [-0.5 * RHO * 0.01 * 1.2 * 3.0 * 3.0 * 10.0, 0.0, -0.5 * RHO * math.pi * 0.01 * 0.01 * 16.0 * 10.0]
    sphere = -0.5 * RHO * 0.8 * math.pi * 0.2**2 / 4.0 * 5.0 * v[0]
    weight = [0.0, 0.0, -(share * 0.1 * 10.0 + 2.0) * 9.81]
    np.testing.assert_allclose(f[0], share * np.array(link) + sphere + weight, rtol=1e-13)


@pytest.mark.parametrize("seed", range(4))
def test_tangent_derivative_matches_central_differences(seed):
    rng = np.random.default_rng(seed)
    v = rng.normal(0.0, 20.0, 3)
    u = rng.normal(0.0, 1.0, 3)
    u /= np.linalg.norm(u)
    c_n, c_t = 0.8, 0.05
    jac = np.empty((3, 3))
    link_drag_tangent_derivative(c_n, c_t, *v, *u, jac)
    h = 1e-6
    fd = np.empty((3, 3))
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        plus = np.array(link_drag(c_n, c_t, *v, *(u + e)))
        minus = np.array(link_drag(c_n, c_t, *v, *(u - e)))
        fd[:, k] = (plus - minus) / (2 * h)
    np.testing.assert_allclose(jac, fd, rtol=1e-6, atol=1e-6 * np.max(np.abs(fd)))


@pytest.mark.parametrize(
    "dt, rate", [(1 / 120, 5.0), (1 / 120, 500.0), (0.5, 37.3), (2.0, 1e-9), (0.1, 15.0)]
)
def test_substeps_are_the_fewest_that_keep_rk4_within_its_stability_fraction(dt, rate):
    k = substeps(dt, rate)
    assert rate * dt / k <= RK4_STABILITY_FRACTION
    assert k == 1 or rate * dt / (k - 1) > RK4_STABILITY_FRACTION
    assert dt / k <= stable_step_s(rate) * (1 + 1e-12)
