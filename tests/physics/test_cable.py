"""Lumped-mass cable: tension solve, conservation, constraint drift, slack detection, kernels."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from cosim.physics.atmosphere import Atmosphere, WindField
from cosim.physics.cable import CableModel, CableParameters, DrogueParameters, straight_hanging_state

BASE_CABLE = CableParameters(lumping="paper")
BASE_DROGUE = DrogueParameters()
G = 9.81


def drag_free(links: int = 20, lumping: str = "paper") -> CableModel:
    no_drag = dict(drag_normal=0.0, drag_tangential=0.0)
    cable = dataclasses.replace(BASE_CABLE, links=links, lumping=lumping, **no_drag)
    drogue = dataclasses.replace(BASE_DROGUE, drag_coefficient=0.0)
    return CableModel(cable, drogue, Atmosphere("constant", 1.0))


def tilted_chain(top: np.ndarray, cable: CableParameters, angle_rad: float) -> np.ndarray:
    """A straight chain hanging at `angle_rad` from the vertical (satisfies every constraint)."""
    s = cable.link_length_m * np.arange(1, cable.links + 1)
    direction = np.array([math.sin(angle_rad), 0.0, -math.cos(angle_rad)])
    return top + s[:, None] * direction


@pytest.mark.parametrize("lumping, lower_share", [("paper", 1.0), ("split", 0.5)])
def test_hanging_tension_is_weight_below(lumping, lower_share):
    """At rest, link j carries the weight of everything below it; the towplane the whole cable's.

    With the split lumping node j holds half of link j and half of link j + 1, so link j carries
    n - j links and a half below it; the other half of link 1 hangs on the tow point.
    """
    cable = dataclasses.replace(BASE_CABLE, lumping=lumping)
    model = CableModel(cable, BASE_DROGUE)
    top = np.array([0.0, 0.0, 2500.0])
    q, v = straight_hanging_state(top, cable)
    _, tau = model.accelerations(top, np.zeros(3), np.zeros(3), q, v)
    mu_l = cable.linear_density_kg_m * cable.link_length_m
    links_below = np.arange(cable.links, 0, -1) - (1.0 - lower_share)  # link j carries nodes j..n
    expected = G * (mu_l * links_below + BASE_DROGUE.mass_kg)
    np.testing.assert_allclose(tau, expected, rtol=1e-12)
    step = model.init(top, np.zeros(3), q, v)
    whole = G * (cable.linear_density_kg_m * cable.length_m + BASE_DROGUE.mass_kg)
    np.testing.assert_allclose(step.force_on_towplane_N, [0.0, 0.0, -whole], rtol=1e-12, atol=1e-9)


def _dense_kkt(model: CableModel, top_p, top_v, top_a, q, v, omega_b):
    """Independent solve of M a = f + G^T tau with the constraint rows, as one dense KKT system."""
    n = model.links
    f, u = model.external_forces(top_p, q, v)
    chain_q = np.vstack([top_p, q])
    chain_v = np.vstack([top_v, v])
    big_g = np.zeros((n, 3 * n))
    c = np.zeros(n)
    l = model.link_length_m
    for j in range(n):
        d = chain_q[j] - chain_q[j + 1]
        dd = chain_v[j] - chain_v[j + 1]
        dl = np.linalg.norm(d)
        big_g[j, 3 * j : 3 * j + 3] = u[j]
        if j > 0:
            big_g[j, 3 * (j - 1) : 3 * j] = -u[j]
        e = 0.5 * (dl * dl - l * l)
        edot = d @ dd
        c[j] = (dd @ dd + 2 * omega_b * edot + omega_b**2 * e + (d @ top_a if j == 0 else 0.0)) / dl
    mass = np.repeat(model.masses_kg, 3)
    kkt = np.block([[np.diag(mass), -big_g.T], [big_g, np.zeros((n, n))]])
    sol = np.linalg.solve(kkt, np.concatenate([f.ravel(), c]))
    return sol[: 3 * n].reshape(n, 3), sol[3 * n :]


@pytest.mark.parametrize("lumping", ["paper", "split"])
@pytest.mark.parametrize("kernel", ["compiled", "reference"])
def test_tridiagonal_solve_matches_dense_lagrange_system(kernel, lumping):
    """The O(n) tension solve equals a dense KKT solve of the same constrained dynamics."""
    rng = np.random.default_rng(1)
    cable = dataclasses.replace(BASE_CABLE, lumping=lumping)
    model = CableModel(cable, BASE_DROGUE, kernel=kernel, baumgarte_omega=3.0)
    top = np.array([10.0, -5.0, 2500.0])
    q = tilted_chain(top, BASE_CABLE, 0.3) + rng.normal(0, 0.5, (BASE_CABLE.links, 3))
    v = rng.normal(0, 5.0, (BASE_CABLE.links, 3))
    top_v = np.array([35.0, 3.0, -1.0])
    top_a = np.array([-2.0, 6.0, 0.5])
    acc, tau = model.accelerations(top, top_v, top_a, q, v)
    acc_ref, tau_ref = _dense_kkt(model, top, top_v, top_a, q, v, 3.0)
    np.testing.assert_allclose(tau, tau_ref, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(acc, acc_ref, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("lumping", ["paper", "split"])
def test_compiled_kernel_matches_reference_over_a_run(lumping):
    """numba kernel and the plain-Python reference give the same trajectory and tow force."""
    runs = []
    for kernel in ("compiled", "reference"):
        cable = dataclasses.replace(BASE_CABLE, links=6, lumping=lumping)
        model = CableModel(cable, BASE_DROGUE, wind=WindField("uniform", east_m_s=5.0), kernel=kernel)
        top = np.array([0.0, 0.0, 2500.0])
        q = tilted_chain(top, model.cable, 0.2)
        model.init(top, np.zeros(3), q, np.zeros((6, 3)))
        for k in range(40):
            t = (k + 1) / 120
            model.step(k / 120, 1 / 120, top + [35 * t, 0, 0], np.array([35.0, 0, 0]))
        runs.append((model.positions_m.copy(), model.tensions_N.copy(), model.tow_force_N.copy()))
    np.testing.assert_allclose(runs[0][0], runs[1][0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(runs[0][1], runs[1][1], rtol=1e-9)
    np.testing.assert_allclose(runs[0][2], runs[1][2], rtol=1e-9)


@pytest.mark.parametrize("lumping", ["paper", "split"])
def test_energy_conserved_and_drift_bounded_over_1000_s(lumping):
    """Drag off, top fixed: a swinging chain keeps its energy; constraints stay satisfied.

    Tolerances: RK4 at the JSBSim step (1/120 s) on pendulum modes of 0.07-2 rad/s has a
    truncation error far below 1e-6 relative per 1000 s; Baumgarte (5 rad/s) only acts on drift.
    The swing has about 5.4 kJ of energy relative to hanging straight; we ask for 1e-6 of that
    (measured: about 1e-7 J).
    """
    model = drag_free(lumping=lumping)
    top = np.array([0.0, 0.0, 2500.0])
    q = tilted_chain(top, model.cable, math.radians(10.0))
    model.init(top, np.zeros(3), q, np.zeros_like(q))
    q_hang, _ = straight_hanging_state(top, model.cable)
    e_hang = model.energy_J(q_hang, np.zeros_like(q))
    e0 = model.energy_J()
    swing = e0 - e_hang
    dt = 1 / 120
    worst_drift = 0.0
    worst_energy = 0.0
    drogue_x = []
    for k in range(120_000):
        model.step(k * dt, dt, top, np.zeros(3))
        if k % 500 == 0:
            worst_drift = max(worst_drift, float(np.max(np.abs(model.constraint_error_m()))))
            worst_energy = max(worst_energy, abs(model.energy_J() - e0))
            drogue_x.append(model.positions_m[-1, 0])
    assert swing > 1000.0
    assert worst_energy < 1e-6 * swing
    assert worst_drift < 1e-8
    # the chain really swung: the drogue went to both sides of the vertical
    assert min(drogue_x) < -300.0 and max(drogue_x) > 300.0


def test_slack_is_detected_with_time_and_link():
    """A tow point dropping faster than free fall makes the cable push: reported, not clipped."""
    model = CableModel(BASE_CABLE, BASE_DROGUE)
    top = np.array([0.0, 0.0, 2500.0])
    q, v = straight_hanging_state(top, BASE_CABLE)
    model.init(top, np.zeros(3), q, v)

    def falling(t):
        t = np.asarray(t)
        a = np.zeros((t.size, 3))
        a[:, 2] = np.where(t > 0.5, -2 * G, 0.0)
        tt = np.maximum(t - 0.5, 0.0)
        p = np.tile(top, (t.size, 1))
        p[:, 2] -= G * tt**2
        vel = np.zeros((t.size, 3))
        vel[:, 2] = -2 * G * tt
        return p, vel, a

    history = model.simulate(falling, 5.0, 1 / 120)
    assert history.status == "slack"
    event = history.slack_events[0]
    assert 0.5 <= event.time_s <= 0.5 + 2 / 120
    assert 1 <= event.link <= BASE_CABLE.links
    assert event.tension_N < 0
    # everything up to the stop is kept
    assert history.time_s[-1] == pytest.approx(event.time_s, abs=1 / 120)
    assert np.all(np.isfinite(history.positions_m))


def test_allow_slack_never_pushes():
    """With slack allowed, tensions are clipped by the active-set solve, never negative."""
    model = CableModel(BASE_CABLE, BASE_DROGUE, slack="allow")
    top = np.array([0.0, 0.0, 2500.0])
    q, v = straight_hanging_state(top, BASE_CABLE)
    _, tau = model.accelerations(top, np.zeros(3), np.array([0.0, 0.0, -3 * G]), q, v)
    assert np.all(tau >= 0.0)
    assert tau[0] == 0.0


def test_one_rk4_step_per_host_step_for_the_baseline():
    """Cost assertion: the baseline cable needs no sub-steps at the JSBSim rate (5 evaluations)."""
    model = CableModel(BASE_CABLE, BASE_DROGUE)
    top = np.array([0.0, 0.0, 2500.0])
    q, v = straight_hanging_state(top, BASE_CABLE)
    model.init(top, np.zeros(3), q, v)
    for k in range(120):
        model.step(k / 120, 1 / 120, top + [35 * (k + 1) / 120, 0, 0], np.array([35.0, 0.0, 0.0]))
    assert model.rk4_steps_taken == model.steps_taken == 120


def test_substeps_when_host_step_is_long():
    """A host step longer than the cable's stable step is sub-divided, and the result converges."""
    finals = []
    for dt in (0.5, 1 / 120):
        model = CableModel(dataclasses.replace(BASE_CABLE, links=40), BASE_DROGUE)
        top = np.array([0.0, 0.0, 2500.0])
        q = tilted_chain(top, model.cable, 0.05)
        model.init(top, np.zeros(3), q, np.zeros_like(q))
        steps = int(round(10.0 / dt))
        for k in range(steps):
            model.step(k * dt, dt, top, np.zeros(3))
        finals.append(model.drogue_position_m)
        if dt == 0.5:
            assert model.rk4_steps_taken > model.steps_taken
    np.testing.assert_allclose(finals[0], finals[1], atol=1e-3)


def test_bad_arguments_raise():
    with pytest.raises(ValueError, match="length_m"):
        CableParameters(length_m=-1.0)
    with pytest.raises(ValueError, match="links"):
        CableParameters(links=0)
    with pytest.raises(ValueError, match="mass_kg"):
        DrogueParameters(mass_kg=-1.0)
    model = CableModel(BASE_CABLE, BASE_DROGUE)
    with pytest.raises(RuntimeError):
        model.step(0.0, 0.01, np.zeros(3), np.zeros(3))
