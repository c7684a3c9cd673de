"""Drogue reference paths: blends, circles, transitions, sequences and sampled paths.

Derivatives are checked against independent numerical differentiation (Richardson-extrapolated
central differences of the next lower order) and primitives against adaptive quadrature.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from cosim.physics.cable import CableModel, CableParameters, DrogueParameters
from cosim.planning.paths import (
    Circle,
    CircleTransition,
    CosineBlend,
    ErfBlend,
    ExpBlend,
    PathSequence,
    SampledPath,
    SmoothstepBlend,
    blend_demand,
    equilibrium_at_airspeed,
    equilibrium_transition,
    make_blend,
)

BLENDS = [ErfBlend(), SmoothstepBlend(1), SmoothstepBlend(3), ExpBlend(), CosineBlend()]


def _richardson(f, x, h):
    """Fourth-order central difference of f at x."""
    return (8 * (f(x + h) - f(x - h)) - (f(x + 2 * h) - f(x - 2 * h))) / (12 * h)


@pytest.mark.parametrize("blend", BLENDS, ids=lambda b: f"{b.name}{getattr(b, 'order', '')}")
def test_blend_is_a_monotone_step(blend):
    s = np.linspace(-0.5, 1.5, 2001)
    b = blend.value(s)
    assert np.all(np.diff(b) >= -1e-15)
    tol = 1e-8 if blend.name == "erf" else 0.0  # erf(4)/2 tails: 8e-9 from the end values
    assert np.all(np.abs(b[s <= 0]) <= tol)
    assert np.all(np.abs(b[s >= 1] - 1) <= tol)
    # symmetric steps: b(s) + b(1 - s) = 1
    np.testing.assert_allclose(blend.value(s) + blend.value(1 - s), 1.0, atol=1e-12)


@pytest.mark.parametrize("blend", BLENDS, ids=lambda b: f"{b.name}{getattr(b, 'order', '')}")
def test_blend_derivatives_match_numerical_differentiation(blend):
    # stay away from the ends, where the C^k blends have their kinks
    s = np.linspace(0.1, 0.9, 33)
    h = 1e-4
    top = 6 if blend.smoothness > 6 else int(blend.smoothness)
    for k in range(top):
        num = _richardson(lambda x, k=k: blend.value(x, k), s, h)
        ana = blend.value(s, k + 1)
        scale = max(1.0, np.max(np.abs(ana)))
        assert np.max(np.abs(num - ana)) <= 1e-6 * scale, k


@pytest.mark.parametrize("blend", BLENDS, ids=lambda b: f"{b.name}{getattr(b, 'order', '')}")
def test_blend_primitive_matches_quadrature(blend):
    for s in (-0.3, 0.2, 0.5, 0.77, 1.0, 1.6):
        ref = quad(lambda x: float(blend.value(np.array([x]))[0]), -3.0, s, limit=200, points=[0.0, 1.0])[0]
        assert float(blend.integral(np.array([s]))[0]) == pytest.approx(ref, abs=1e-9)


def test_smoothstep_is_exactly_ck():
    # derivative k is continuous at the ends, derivative k + 1 jumps (C^k, not C^(k+1))
    for k in (1, 2, 3, 5):
        b = SmoothstepBlend(k)
        eps = 1e-9
        inside = b.value(np.array([eps, 1 - eps]), k)
        jump = b.value(np.array([eps, 1 - eps]), k + 1)
        assert np.min(np.abs(jump)) > 1.0
        # b^(k)(eps) ~ eps b^(k+1)(0): vanishes at the ends, while b^(k+1) does not
        assert np.max(np.abs(inside) / np.abs(jump)) < 1e-6


def test_cosine_blend_second_derivative_jumps():
    # the paper's blend: b'' = pi^2/2 just inside s = 0, and 0 outside: only C^1
    b = CosineBlend()
    assert b.value(np.array([1e-12]), 2)[0] == pytest.approx(math.pi**2 / 2)
    assert b.value(np.array([-1e-12]), 2)[0] == 0.0
    assert CosineBlend.smoothness == 1


def test_make_blend_rejects_unknown():
    assert isinstance(make_blend("smoothstep", order=2), SmoothstepBlend)
    with pytest.raises(ValueError, match="unknown blend"):
        make_blend("sigmoid")


def test_circle_kinematics():
    c = Circle(radius_m=10.0, period_s=32.0, altitude_m=300.0, center_m=(5.0, -3.0), phase_rad=0.4)
    t = np.linspace(0, 64, 101)
    p, v, a = c.position(t), c.velocity(t), c.acceleration(t)
    w = 2 * math.pi / 32
    rel = p[:, :2] - (5.0, -3.0)
    np.testing.assert_allclose(np.linalg.norm(rel, axis=1), 10.0)
    np.testing.assert_allclose(p[:, 2], 300.0)
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), w * 10.0)
    np.testing.assert_allclose(a[:, :2], -(w**2) * rel, atol=1e-12)
    # counter-clockwise: angular momentum about +z is positive
    assert np.all(rel[:, 0] * v[:, 1] - rel[:, 1] * v[:, 0] > 0)
    cw = Circle(10.0, 32.0, 300.0, direction=-1)
    pc, vc = cw.position(t), cw.velocity(t)
    assert np.all(pc[:, 0] * vc[:, 1] - pc[:, 1] * vc[:, 0] < 0)
    # high derivatives: d^k/dt^k of the circle has magnitude w^k R
    for k in range(2, 12):
        np.testing.assert_allclose(np.linalg.norm(c.derivative(t, k), axis=1), 10.0 * w**k)


def _transition(blend=None):
    return CircleTransition(
        Circle(20.0, 46.7, 351.0, phase_rad=0.3),
        Circle(10.0, 32.0, 306.5),
        t_begin_s=100.0,
        duration_s=150.0,
        blend=blend or ErfBlend(),
    )


@pytest.mark.parametrize("blend", [ErfBlend(), ExpBlend(), SmoothstepBlend(8)], ids=lambda b: b.name)
def test_transition_derivatives_match_numerical_differentiation(blend):
    tr = _transition(blend)
    t = np.linspace(60.0, 290.0, 47)
    for k in range(8):
        num = _richardson(lambda x, k=k: tr.derivative(x, k), t, 1e-2)
        ana = tr.derivative(t, k + 1)
        scale = np.max(np.abs(ana))
        assert np.max(np.abs(num - ana)) <= 1e-6 * scale, k


def test_transition_end_states_and_phase():
    tr = _transition()
    before = np.linspace(0.0, 99.0, 50)
    np.testing.assert_allclose(tr.position(before), tr.start.position(before), atol=1e-6)
    after = np.linspace(260.0, 500.0, 50)
    p, v = tr.position(after), tr.velocity(after)
    np.testing.assert_allclose(np.linalg.norm(p[:, :2], axis=1), 10.0, atol=1e-6)
    np.testing.assert_allclose(p[:, 2], 306.5, atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), 10.0 * 2 * math.pi / 32.0, atol=1e-8)
    # the polar angle advances at the blended rate everywhere (phase = integral of the rate)
    t = np.linspace(0.0, 400.0, 4001)
    p = tr.position(t)
    ang = np.unwrap(np.arctan2(p[:, 1], p[:, 0]))
    rate = np.gradient(ang, t)
    w = tr.omega(t)
    assert np.max(np.abs(rate - w)[5:-5]) < 1e-6
    # and the angle itself is the integral of the rate from the start circle's phase
    np.testing.assert_allclose(ang[0], 0.3, atol=1e-12)
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(t))])
    np.testing.assert_allclose(ang - ang[0], integral, atol=1e-6)


def test_transition_rejects_opposite_directions():
    with pytest.raises(ValueError, match="same way"):
        CircleTransition(Circle(direction=1), Circle(direction=-1), 0.0, 10.0, ErfBlend())


def test_sequence_of_circle_transition_circle_is_seamless():
    tr = _transition(ExpBlend())
    end_phase = float(tr.frame_phase(np.array([250.0]))[0])
    tail = Circle(10.0, 32.0, 306.5, phase_rad=end_phase - 2 * math.pi / 32.0 * 250.0)
    seq = PathSequence([tr.start, tr, tail], [100.0, 250.0])
    t = np.linspace(0, 400, 801)
    for k in range(4):
        np.testing.assert_allclose(seq.derivative(t, k), tr.derivative(t, k), atol=1e-9)
    assert np.max(seq.jumps(6)) < 1e-9
    # a deliberately mismatched join is reported
    bad = PathSequence([tr.start, Circle(12.0, 32.0, 306.5)], [100.0])
    assert bad.jumps(0)[0, 0] > 1.0


def test_sampled_path_reproduces_a_circle():
    c = Circle(10.0, 32.0, 306.5)
    t = np.arange(0.0, 96.0, 0.1)
    sp = SampledPath(t, c.position(t))
    tt = np.linspace(5.0, 90.0, 333)
    np.testing.assert_allclose(sp.position(tt), c.position(tt), atol=1e-9)
    np.testing.assert_allclose(sp.velocity(tt), c.velocity(tt), atol=1e-8)
    np.testing.assert_allclose(sp.acceleration(tt), c.acceleration(tt), atol=1e-7)
    # frame phase = polar angle
    np.testing.assert_allclose(sp.frame_phase(tt, 1), 2 * math.pi / 32.0, atol=1e-7)
    # beyond the samples: a steady orbit continuing the end
    beyond = np.array([100.0, 130.0])
    np.testing.assert_allclose(sp.position(beyond), c.position(beyond), atol=1e-6)


def test_periodic_sampled_path_is_exact_for_band_limited_data():
    c = Circle(10.0, 32.0, 306.5)
    t = np.arange(640) * (32.0 / 640)
    bob = np.zeros((t.size, 3))
    bob[:, 2] = 2.0 * np.sin(3 * 2 * math.pi * t / 32.0)
    sp = SampledPath(t, c.position(t) + bob, periodic=True)
    assert sp.period_s == pytest.approx(32.0)
    tt = np.linspace(-50.0, 100.0, 77)
    ref = c.acceleration(tt)
    ref[:, 2] = -2.0 * (6 * math.pi / 32) ** 2 * np.sin(6 * math.pi * tt / 32.0)
    np.testing.assert_allclose(sp.acceleration(tt), ref, atol=1e-10)
    lowpassed = SampledPath(t, c.position(t) + bob, periodic=True, cutoff_rad_s=0.3)
    np.testing.assert_allclose(lowpassed.position(tt)[:, 2], 306.5, atol=1e-10)


def test_equilibrium_transition_end_states_match_design():
    model = CableModel(CableParameters(lumping="paper"), DrogueParameters())
    path = equilibrium_transition(model, 35.0, 20.0, 10.0, 100.0, 200.0)
    e0, e1 = path.start_equilibrium, path.end_equilibrium
    # the defining property: both tow points fly at 35 m/s
    assert e0.towplane_airspeed_m_s == pytest.approx(35.0, rel=1e-9)
    assert e1.towplane_airspeed_m_s == pytest.approx(35.0, rel=1e-9)
    # docs/architecture.md section 7 figures (quoted to 3-4 digits there)
    assert e0.period_s == pytest.approx(46.7, abs=0.06)
    assert e0.drogue_altitude_m == pytest.approx(351.0, abs=1.0)
    assert e0.towplane_radius_m == pytest.approx(260.0, abs=1.0)
    assert e1.period_s == pytest.approx(32.0, abs=0.06)
    assert e1.drogue_altitude_m == pytest.approx(306.5, abs=0.5)
    assert e1.towplane_radius_m == pytest.approx(178.5, abs=0.5)
    assert path.start.radius_m == 20.0 and path.end.period_s == pytest.approx(e1.period_s)


def test_equilibrium_at_airspeed_reports_impossible_requests():
    model = CableModel(CableParameters(lumping="paper"), DrogueParameters())
    with pytest.raises(ValueError):
        equilibrium_at_airspeed(model, 10.0, 1000.0, 2500.0, omega_bracket_rad_s=(0.05, 0.3))


def test_blend_demand_separates_smooth_from_c1():
    erf = blend_demand(ErfBlend(), 200.0, 10.0, max_order=6, cutoff_rad_s=1.0)
    cos = blend_demand(CosineBlend(), 200.0, 10.0, max_order=6, cutoff_rad_s=1.0)
    assert all(math.isfinite(x) for x in erf["peak_derivative"])
    assert math.isinf(cos["peak_derivative"][2])  # the third derivative holds delta functions
    # the peak rate of a 10 m erf step over 200 s: 10 a/(sqrt(pi) 200) with a = 8
    assert erf["peak_derivative"][0] == pytest.approx(10 * 8 / (math.sqrt(math.pi) * 200), rel=1e-3)
    assert erf["spectrum_above_cutoff"] < 1e-12 < cos["spectrum_above_cutoff"]
