"""The flatness inverse against physics: relative equilibria, the drag-free closed form, forward
simulations of cable.py (replay and forward truth), the paper's causal failure, infeasibility.

Every form runs by default (Delta t down to 0.01 s, n up to 50, all wind strengths): each costs
less than a minute. The convergence study on transitions is in test_flatness_convergence.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.physics.atmosphere import Atmosphere, WindField
from cosim.physics.cable import CableModel, CableParameters, DrogueParameters
from cosim.physics.equilibrium import lumped_from_drogue
from cosim.planning.flatness import (
    HermiteTrajectory,
    below_link_drag,
    closed_form_coefficients,
    closed_form_inverse,
    invert,
    node_external_forces,
)
from cosim.planning.paths import (
    Circle,
    CircleTransition,
    CosineBlend,
    ErfBlend,
    SampledPath,
    equilibrium_at_airspeed,
    equilibrium_transition,
)
from cosim.planning.replay import replay

OMEGA = 2 * math.pi / 32.0
LIGHT_WIND = WindField(
    model="power_law", east_m_s=8.0, reference_altitude_m=2500.0, exponent=0.303, floor_altitude_m=10.0
)  # ~1.5 m/s at the ground (10 m floor), 8 m/s at the towplane: the paper's "light" wind


def _model(links=20, lumping="paper", **kw):
    return CableModel(CableParameters(links=links, lumping=lumping), DrogueParameters(), **kw)


@pytest.fixture(scope="module")
def baseline():
    model = _model()
    eq = lumped_from_drogue(model, 10.0, OMEGA, 2500.0)
    return model, eq


# ---------------------------------------------------------------------------------------- forces


@pytest.mark.parametrize("lumping", ["paper", "split"])
def test_vectorised_forces_equal_the_cable_model(lumping):
    wind = LIGHT_WIND
    model = _model(links=6, lumping=lumping, wind=wind)
    rng = np.random.default_rng(3)
    top = np.array([170.0, 30.0, 2500.0])
    q = top + np.cumsum(
        np.column_stack([rng.normal(0, 20, 6), rng.normal(0, 20, 6), -np.full(6, 300.0)]), axis=0
    )
    # put the nodes at exactly link length
    chain = [top]
    for k in range(6):
        d = q[k] - chain[-1]
        chain.append(chain[-1] + d / np.linalg.norm(d) * model.link_length_m)
    q = np.array(chain[1:])
    v = rng.normal(0, 15, (6, 3))
    f_ref, u_ref = model.external_forces(top, q, v)
    for j in range(1, 7):
        f = node_external_forces(model, j, q[j - 1 : j], v[j - 1 : j], u_ref[j - 1 : j])
        if j < 6:  # the node's part of the link below (split lumping)
            z = q[j - 1 : j, 2]
            rho, vrel = model.atmosphere.density(z), v[j - 1 : j] - wind.velocity(z)
            f += below_link_drag(model, rho, vrel, u_ref[j : j + 1])
        np.testing.assert_allclose(f[0], f_ref[j - 1], rtol=1e-12, atol=1e-12)


# ---------------------------------------------------------------------------------------- equilibria


@pytest.fixture(scope="module", params=["paper", "split"])
def circle_case(request):
    model = _model(lumping=request.param)
    return model, lumped_from_drogue(model, 10.0, OMEGA, 2500.0)


@pytest.mark.parametrize("grid", ["periodic", "padded"])
def test_circle_inverse_is_the_lumped_equilibrium(circle_case, grid):
    """Either lumping: the inverse of a circle is the same lumping's equilibrium, node by node."""
    model, eq = circle_case
    path = Circle(10.0, 32.0, eq.drogue_altitude_m)
    dt = 0.1
    t = (0.0, 64.0 - dt, dt) if grid == "periodic" else (3.0, 40.0, dt)
    tr = invert(path, model, t)
    assert tr.periodic == (grid == "periodic")
    L = model.cable.length_m
    for k in (0, tr.time_s.size // 2, -1):
        tp, tv, _, q, v = eq.inertial_state(float(tr.time_s[k]))
        assert np.max(np.abs(tr.positions_m[k, 1:] - q)) <= 1e-6 * L
        assert np.linalg.norm(tr.positions_m[k, 0] - tp) <= 1e-6 * eq.towplane_radius_m
        assert np.max(np.abs(tr.velocities_m_s[k, 1:] - v)) <= 1e-6 * 35.0
        np.testing.assert_allclose(tr.tensions_N[k], eq.tensions_N, rtol=1e-6)
    radius = np.linalg.norm(tr.tow_position_m[:, :2], axis=1)
    np.testing.assert_allclose(radius, eq.towplane_radius_m, rtol=1e-6)
    np.testing.assert_allclose(tr.tow_position_m[:, 2], 2500.0, rtol=1e-6)
    assert tr.feasibility.feasible
    # the force on the towplane (-T_1, and with the split lumping the half of link 1 at the tow
    # point): the equilibrium's, turning with the cable
    scale = eq.top_tension_N
    assert np.max(np.abs(tr.force_on_towplane_N - eq.tow_force_at(tr.time_s))) <= 1e-6 * scale


# ---------------------------------------------------------------------------------------- closed form


def test_closed_form_coefficients_by_hand():
    a, b = closed_form_coefficients(3)
    # r1 = r0 + l z + eps r0''; r2 = r0 + 2 l z + 2 eps r0'' + eps^2/2 r0''''
    np.testing.assert_allclose(a[0], [1.0])
    np.testing.assert_allclose(a[1], [2.0, 0.5])
    # T3/m = 3 g z + 3 r0'' + 3 eps r0'''' + eps^2/2 r0^(6);  r3 = r2 + l z + (eps/3) T3/(m g) ...
    np.testing.assert_allclose(b[2], [3.0, 0.5, 0.0])
    np.testing.assert_allclose(a[2], [3.0, 1.5, 1.0 / 6.0])
    a20, _ = closed_form_coefficients(20)
    np.testing.assert_allclose([x[0] for x in a20], np.arange(1, 21))  # a^n_1 = n


def _dragless(links, drogue_mass=5.0):
    return CableModel(
        CableParameters(links=links, drag_normal=0.0, drag_tangential=0.0, lumping="paper"),
        DrogueParameters(mass_kg=drogue_mass, drag_coefficient=0.0),
        Atmosphere("constant", 1.0),
    )


def test_closed_form_with_equal_masses_uses_the_paper_coefficients():
    model = _dragless(8, drogue_mass=0.0)
    path = Circle(3.0, 300.0, 500.0)
    t = np.linspace(0, 100, 7)
    cf = closed_form_inverse(path, model, t)
    a, _ = closed_form_coefficients(8)
    eps = model.link_length_m / model.gravity
    r0 = path.position(t)
    expected = r0 + sum(a[-1][i - 1] * eps**i * path.derivative(t, 2 * i) for i in range(1, 9))
    expected[:, 2] += 8 * model.link_length_m
    np.testing.assert_allclose(cf["positions_m"][:, 0], expected, atol=1e-9)


@pytest.mark.parametrize("drogue_mass", [0.0, 5.0])
def test_closed_form_is_the_small_amplitude_limit_of_the_inverse(drogue_mass):
    # Without drag and with tension ~ weight, the closed form is the linearisation of the exact
    # recursion in the deflection A: its horizontal error is O(A^3) (relative O(A^2)) and its
    # vertical error O(A^2) (each link taken as exactly vertical), so both fall by 4 when A halves.
    model = _dragless(10, drogue_mass)
    t = np.arange(0.0, 400.0, 1.0)
    horizontal, vertical = [], []
    for radius in (2.0, 1.0, 0.5):
        path = Circle(radius, 400.0, 400.0)
        exact = invert(path, model, (0.0, 399.0, 1.0))
        cf = closed_form_inverse(path, model, t)
        err = np.abs(exact.positions_m - cf["positions_m"])
        deflection = np.max(np.abs(exact.tow_position_m[:, :2]))
        horizontal.append(np.max(err[..., :2]) / deflection)
        vertical.append(np.max(err[..., 2]))
        tension = np.linalg.norm(cf["top_tension_force_N"], axis=1)
        np.testing.assert_allclose(exact.top_tension_N, tension, rtol=1e-9)
    assert horizontal[0] < 1e-9 and vertical[0] < 1e-5
    for series in (horizontal, vertical):
        assert series[1] / series[0] == pytest.approx(0.25, rel=0.05)
        assert series[2] / series[1] == pytest.approx(0.25, rel=0.05)


# ---------------------------------------------------------------------------------------- convergence


def test_replay_error_does_not_grow_as_dt_is_halved(baseline):
    model, eq = baseline
    path = Circle(10.0, 32.0, eq.drogue_altitude_m)
    steps = [1.0, 0.5, 0.25, 0.125, 0.0625, 0.03125, 0.01]
    errors = []
    for dt in steps:
        n = int(round(32.0 / dt)) * 2
        tr = invert(path, model, dt * np.arange(n))
        rep = replay(tr, model)
        assert rep.status == "ok"
        errors.append(rep.error_max_m)
    # Measured 5.5e-5, 3.05e-5 (0.5, 0.25 and 0.125 s: the replay's RK4 sub-step is 0.125 s for
    # all three, and the error still falls by 1e-5 and 3e-7 relative), 1.6e-6, 9.0e-8, 8.6e-10 m.
    # (10 periods instead of 2 give the same errors to three digits.)
    assert all(fine <= coarse for coarse, fine in zip(errors, errors[1:], strict=False)), errors
    assert errors[0] <= 1.1e-4 and errors[-1] <= 1.7e-9  # README (n = 20): 5.5e-5 and 8.6e-10 m


def test_replay_error_does_not_grow_with_links():
    counts = [10, 20, 30, 50]
    errors = []
    for n in counts:
        model = _model(links=n)
        eq = lumped_from_drogue(model, 10.0, OMEGA, 2500.0)
        path = Circle(10.0, 32.0, eq.drogue_altitude_m)
        tr = invert(path, model, 0.125 * np.arange(1024))
        # towplane radius converges with n (same lumping as the equilibrium solver)
        assert np.linalg.norm(tr.tow_position_m[0, :2]) == pytest.approx(eq.towplane_radius_m, rel=1e-6)
        errors.append(replay(tr, model).error_max_m)
    # Measured 5.2e-5, 3.0e-5, 2.6e-5, 2.3e-5 m (the README's 0.25 s column: same RK4 sub-step).
    assert all(fine <= coarse for coarse, fine in zip(errors, errors[1:], strict=False)), errors
    assert errors[0] <= 1.04e-4  # README: 5.2e-5 m at n = 10


def test_causal_differences_diverge_as_dt_shrinks(baseline):
    # The paper's scheme (backward differences of each node's history) gets worse as the step
    # shrinks, because its noise reaches past the cable's cut-off and grows level by level.
    model, eq = baseline
    path = Circle(10.0, 32.0, eq.drogue_altitude_m)
    peak_acc, tow_err = [], []
    for dt in (1.0, 0.5, 0.25, 0.1):
        tr = invert(path, model, (0.0, 64.0, dt), method="causal", padding_s=64.0)
        assert np.all(np.isfinite(tr.positions_m)) and np.all(np.isfinite(tr.accelerations_m_s2))
        peak_acc.append(np.max(np.linalg.norm(tr.tow_acceleration_m_s2, axis=1)))
        tp = np.array([eq.inertial_state(float(s))[0] for s in tr.time_s])
        tow_err.append(np.median(np.linalg.norm(tr.tow_position_m - tp, axis=1)))
        assert not tr.feasibility.feasible  # it implies negative tensions somewhere
        spectral = invert(path, model, (0.0, 64.0, dt))
        assert np.max(np.abs(spectral.tow_position_m - tp)) < 1e-6 * eq.towplane_radius_m
    assert all(b > a for a, b in zip(peak_acc, peak_acc[1:], strict=False))
    assert peak_acc[-1] > 100 * 9.81
    assert min(tow_err) > 100.0  # hundreds of metres off the equilibrium orbit at every step


# ---------------------------------------------------------------------------------------- transitions


def _equilibria(lumping: str):
    model = _model(lumping=lumping)
    e20 = equilibrium_at_airspeed(model, 20.0, 35.0, 2500.0)
    e10 = equilibrium_at_airspeed(model, 10.0, 35.0, 2500.0)
    return model, e20, e10


@pytest.fixture(scope="module", params=["paper", "split"])
def equilibria(request):
    return _equilibria(request.param)


@pytest.fixture(scope="module")
def paper_equilibria():
    """The paper lumping's (the wind reports below were measured with it)."""
    return _equilibria("paper")


def test_transition_plan_replays_within_1_cm(equilibria):
    model, _, _ = equilibria
    duration = 200.0
    path = equilibrium_transition(model, 35.0, 20.0, 10.0, 100.0, duration, ErfBlend())
    tr = invert(path, model, (0.0, 400.0, 0.1))
    assert tr.feasibility.feasible, tr.feasibility.summary()
    assert tr.feasibility.request_deviation_max_m <= 1e-3
    # the ends are the two equilibria's towplane orbits
    e0, e1 = path.start_equilibrium, path.end_equilibrium
    assert np.linalg.norm(tr.tow_position_m[0, :2]) == pytest.approx(e0.towplane_radius_m, rel=1e-5)
    assert np.linalg.norm(tr.tow_position_m[-1, :2]) == pytest.approx(e1.towplane_radius_m, rel=1e-5)
    rep = replay(tr, model)
    assert rep.status == "ok"
    assert rep.error_max_m <= 0.01  # measured 1.4e-5 m (paper) and 1.5e-5 m (split)


def test_forward_truth_transition_is_recovered(equilibria):
    # Fly a smooth towplane transition between the 20 m and 10 m equilibria in cable.py,
    # record the drogue, invert the record, compare with the towplane path that was flown.
    model, e20, e10 = equilibria
    dt, T = 0.05, 600.0
    phase = math.atan2(e20.top_position_m[1], e20.top_position_m[0])
    tow = CircleTransition(
        Circle(e20.towplane_radius_m, e20.period_s, 2500.0, phase_rad=phase),
        Circle(e10.towplane_radius_m, e10.period_s, 2500.0),
        150.0,
        200.0,
        ErfBlend(6.0),
    )
    tg = 0.5 * dt * np.arange(int(round(2 * T / dt)) + 3)
    motion = HermiteTrajectory(tg, tow.position(tg), tow.velocity(tg), tow.acceleration(tg))
    tp, tv, ta, q, v = e20.inertial_state(0.0)
    model.init(tp, tv, q, v, time_s=0.0, tow_acceleration=ta)
    hist = model.simulate(motion, T, dt)
    assert hist.status == "ok"
    record = SampledPath(hist.time_s, hist.drogue_m)
    tr = invert(record, model, hist.time_s)
    err = np.linalg.norm(tr.tow_position_m - tow.position(tr.time_s), axis=1)
    inner = (tr.time_s >= 50.0) & (tr.time_s <= T - 50.0)
    assert np.median(err[inner]) <= 0.1
    assert np.max(err[inner]) <= 0.5


# ---------------------------------------------------------------------------------------- infeasibility


def test_drogue_falling_faster_than_gravity_is_reported_as_slack():
    model = _model()
    amp, w = 300.0, 0.2  # peak downward acceleration 12 m/s^2 > g, slow enough for the cable
    period = 2 * math.pi / w
    t = np.arange(400) * (period / 400)
    z = 1000.0 + amp * np.sin(w * t)
    path = SampledPath(t, np.column_stack([np.zeros_like(t), np.zeros_like(t), z]), periodic=True)
    tr = invert(path, model, t)
    for arr in (
        tr.positions_m,
        tr.velocities_m_s,
        tr.accelerations_m_s2,
        tr.tensions_N,
        tr.force_on_towplane_N,
    ):
        assert np.all(np.isfinite(arr))
    assert not tr.feasibility.feasible
    slack = [v for v in tr.feasibility.violations if v.kind == "slack" and v.link == model.links]
    assert slack
    # independent prediction: vertical motion, so tau_n = m_n (z'' + g) + (drogue + tangential) drag
    zd, zdd = amp * w * np.cos(w * t), -amp * w * w * np.sin(w * t)
    rho = model.atmosphere.density(z)
    c = model.cable
    k_drag = (
        0.5 * rho * (model.drogue.drag_area_m2 + math.pi * c.diameter_m * c.drag_tangential * c.link_length_m)
    )
    tau = model.masses_kg[-1] * (zdd + model.gravity) + k_drag * np.abs(zd) * zd
    predicted = t[tau < 0]
    assert np.isin(slack[0].times_s, predicted).mean() > 0.97
    assert np.isin(predicted, slack[0].times_s).mean() > 0.97
    assert slack[0].worst == pytest.approx(tau.min(), rel=1e-3)


def test_radius_change_too_fast_is_reported_with_times():
    model = _model()
    path = CircleTransition(Circle(20.0, 46.7, 351.0), Circle(10.0, 32.0, 306.5), 100.0, 5.0, CosineBlend())
    tr = invert(path, model, (0.0, 200.0, 0.1))
    for arr in (tr.positions_m, tr.velocities_m_s, tr.accelerations_m_s2, tr.tensions_N):
        assert np.all(np.isfinite(arr))
    assert not tr.feasibility.feasible
    band = [v for v in tr.feasibility.violations if v.kind == "band_limit"]
    assert band and band[0].worst > 0.1
    # the band-limited path departs from the request around the 5 s blend and much less far away
    dev = tr.request_deviation_m
    assert 95.0 <= tr.time_s[np.argmax(dev)] <= 110.0
    assert np.max(dev[tr.time_s < 50.0]) < 0.02 * dev.max()
    assert any(a <= 100.0 <= b for a, b in band[0].spans_s)
    assert tr.feasibility.request_deviation_max_m == pytest.approx(band[0].worst)


# ---------------------------------------------------------------------------------------- wind (report)


@pytest.mark.slow
@pytest.mark.parametrize(
    "scale", [0.1, pytest.param(0.25, marks=pytest.mark.long), pytest.param(1.0, marks=pytest.mark.long)]
)
def test_wind_forward_truth_report(paper_equilibria, scale, capsys):
    """Report: recover the plain towplane orbit from the periodic drogue record in light wind.

    Goal (not a gate): <= 1 m median at 0.1x and 0.25x. Asserted only: no NaN, and a bound
    well above what we measure, so that regressions are seen. CI runs 0.1x (the one with a bound);
    0.25x and 1x, reports only, are in the long form (the gate is tests/planning/test_periodic_fit.py).
    """
    _, _, e10 = paper_equilibria
    model = _model(wind=LIGHT_WIND.scaled(scale))
    period, per_orbit = e10.period_s, 640
    dt = period / per_orbit
    phase = math.atan2(e10.top_position_m[1], e10.top_position_m[0])
    tow = Circle(e10.towplane_radius_m, period, 2500.0, phase_rad=phase)
    settle = int(round(1800.0 / period))
    T = (settle + 2) * period
    tg = 0.5 * dt * np.arange(int(round(2 * T / dt)) + 3)
    motion = HermiteTrajectory(tg, tow.position(tg), tow.velocity(tg), tow.acceleration(tg))
    tp, tv, ta, q, v = e10.inertial_state(0.0)
    model.init(tp, tv, q, v, time_s=0.0, tow_acceleration=ta)
    hist = model.simulate(motion, T, dt, stop_on_slack=False)
    t, d = hist.time_s[-2 * per_orbit - 1 : -1], hist.drogue_m[-2 * per_orbit - 1 : -1]
    record = SampledPath(t, d, periodic=True)
    rows = []
    for label, kw in (
        ("per-link 0.7 w_c", {}),
        ("fixed 1.25 rad/s", {"cutoff_rad_s": 1.25, "passband": 0.9}),
    ):
        tr = invert(record, model, t, **kw)
        assert np.all(np.isfinite(tr.tow_position_m))
        err = np.linalg.norm(tr.tow_position_m - tow.position(t), axis=1)
        rows.append((label, float(np.median(err)), float(err.max())))
    with capsys.disabled():
        for label, med, mx in rows:
            print(
                f"\nwind {scale}x [{label}]: towplane orbit recovered to median {med:.2f} m, max {mx:.2f} m"
            )
    if scale <= 0.1:
        assert min(r[1] for r in rows) < 10.0
