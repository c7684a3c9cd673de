"""The forward-model (periodic shooting) inverse against physics.

* Its forward model is checked against :meth:`CableModel.simulate` (an independent driver loop
  of the same kernels) and its chain coordinates against the length constraints.
* Calm air: the record of a lumped relative equilibrium (``equilibrium.py``, an independent
  solver) is fitted back to the equilibrium's own towplane circle.
* Wind, forward truth (issue 3): the plain towplane orbit is flown in ``cable.py`` in the light
  wind, settles, and one whole period of the drogue is recorded; the fit must recover the flown
  orbit to <= 1 m median at 0.1x and 0.25x (the acceptance goal). 1x is reported.

Short forms by default; COSIM_LONG=1 adds Delta t = T/640, 1x and longer settling.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.app.scenario import load_scenario
from cosim.physics.cable import CableModel, CableParameters, DrogueParameters
from cosim.planning.flatness import HermiteTrajectory
from cosim.planning.paths import Circle, equilibrium_at_airspeed
from cosim.planning.periodic_fit import (
    ChainCoordinates,
    FourierOrbit,
    PeriodicForwardModel,
    fit_periodic_towplane,
)

# the paper's light wind (1.52 / 5.01 / 8.0 m/s at 0 / 304.8 / 2500 m; scenarios/wind_plain_orbit.toml)
LIGHT_WIND = load_scenario("wind_plain_orbit").environment.wind


def _model(wind=None):
    return CableModel(CableParameters(lumping="paper"), DrogueParameters(), wind=wind)


@pytest.fixture(scope="module")
def e10():
    return equilibrium_at_airspeed(_model(), 10.0, 35.0, 2500.0)


def _tow_circle(eq) -> Circle:
    phase = math.atan2(eq.top_position_m[1], eq.top_position_m[0])
    return Circle(eq.towplane_radius_m, eq.period_s, eq.top_position_m[2], phase_rad=phase)


# ---------------------------------------------------------------------------------------- building blocks


def test_fourier_orbit_derivatives_are_consistent():
    rng = np.random.default_rng(1)
    orbit = FourierOrbit(3.0, 32.0, rng.normal(0, 5, (2 * 4 + 1, 3)))
    t = np.linspace(0, 64, 2001)
    p, v, a = orbit(t)
    h = 1e-4
    assert np.allclose(v, (orbit(t + h)[0] - orbit(t - h)[0]) / (2 * h), atol=1e-6)
    assert np.allclose(a, (orbit(t + h)[1] - orbit(t - h)[1]) / (2 * h), atol=1e-6)
    assert np.allclose(orbit(t + 32.0)[0], p, atol=1e-9)  # periodic
    back = FourierOrbit.from_samples(t[:-1], p[:-1], 32.0, 4)  # 2000 samples of 2 whole periods
    assert np.allclose(back(t)[0], p, atol=1e-9)


def test_chain_coordinates_keep_link_lengths_and_round_trip(e10):
    model = _model()
    tp, tv, _, q, v = e10.inertial_state(0.0)
    chain = ChainCoordinates(tp, q, model.link_length_m)
    rng = np.random.default_rng(2)
    yq, yv = rng.normal(0, 5, (model.links, 2)), rng.normal(0, 2, (model.links, 2))
    Q, V = chain.to_state(tp[None], tv[None], yq[None], yv[None])
    assert np.allclose(model.constraint_error_m(tp, Q[0]), 0.0, atol=1e-9)
    nodes = np.vstack([tp, Q[0]])
    vel = np.vstack([tv, V[0]])
    rate = np.sum((nodes[:-1] - nodes[1:]) * (vel[:-1] - vel[1:]), axis=1)
    assert np.allclose(rate, 0.0, atol=1e-8)  # d/dt |q_{j-1} - q_j|^2 = 0
    yq2, yv2 = chain.from_state(tp, tv, Q[0], V[0])
    assert np.allclose(yq2, yq, atol=1e-9) and np.allclose(yv2, yv, atol=1e-9)


def test_forward_model_equals_cable_simulate():
    """The compiled period map and CableModel.simulate (its own driver loop) give one trajectory."""
    model = _model(LIGHT_WIND)
    eq = equilibrium_at_airspeed(_model(), 10.0, 35.0, 2500.0)
    tow = _tow_circle(eq)
    t = np.linspace(0.0, eq.period_s, 161)[:-1]
    orbit = FourierOrbit.from_samples(t, tow.position(t), eq.period_s, 3)
    orbit.coefficients_m[5] += (3.0, -2.0, 4.0)  # a second harmonic, so that it is not a circle
    tp, tv, ta, q, v = eq.inertial_state(0.0)
    steps, dt = 200, eq.period_s / 320
    fm = PeriodicForwardModel(model, dt, steps, orbit.omega_rad_s)
    drogue, force, qT, vT, _ = fm.run(q, v, orbit.coefficients_m)
    p0, v0, a0 = orbit(np.zeros(1))
    model.init(p0[0], v0[0], q, v, tow_acceleration=a0[0])
    hist = model.simulate(orbit, steps * dt, dt, stop_on_slack=False)
    assert np.max(np.abs(drogue - hist.drogue_m[:steps])) < 1e-8
    # the tow force -tau_1 u_1 of the simulated states (u_1 from node 1 up to the tow point)
    up = hist.top_position_m[:steps] - hist.positions_m[:steps, 0]
    expected = -hist.tensions_N[:steps, :1] * up / np.linalg.norm(up, axis=1)[:, None]
    assert np.max(np.abs(force - expected)) < 1e-6 * np.max(np.abs(expected))
    assert np.max(np.abs(qT - hist.positions_m[-1])) < 1e-8
    assert np.max(np.abs(vT - hist.velocities_m_s[-1])) < 1e-8
    assert fm.runs == 1 and fm.rk4_steps == model.rk4_steps_taken


# ---------------------------------------------------------------------------------------- calm air


def test_calm_equilibrium_record_returns_the_equilibrium_orbit(e10):
    """The drogue circle of a lumped relative equilibrium fits back to its towplane circle.

    The record comes from equilibrium.py (a rigidly turning shape), not from the forward model:
    the remaining error is the RK4 discretisation of the forward model at dt = T/640 and the
    equilibrium solver's tolerance, times the ~85x leverage (T/160 gives 4 cm). Measured 2 mm
    median, 7 mm max; asserted 1 cm median, 3 cm max.
    """
    model = _model()
    per_orbit = 640
    t = e10.period_s / per_orbit * np.arange(per_orbit)
    record = np.array([e10.inertial_state(tk)[3][-1] for tk in t])
    fit = fit_periodic_towplane(t, record, model, period_s=e10.period_s, harmonics=3)
    err = np.linalg.norm(fit.tow_position_m - _tow_circle(e10).position(t), axis=1)
    assert fit.converged, fit.message
    assert np.median(err) < 0.01 and err.max() < 0.03
    assert fit.drogue_residual_rms_m < 1e-3
    # cost assertion: whole-period forward runs (Jacobian columns included): a few Jacobians of
    # 3 (2K + 1) + 4 n + 1 = 102 columns, plus the initial-guess spin-ups and chord-Newton runs
    assert fit.forward_simulations < 1000


# ---------------------------------------------------------------------------------------- wind, forward truth


def _wind_record(eq, scale: float, per_orbit: int, settle_s: float):
    """Fly the plain towplane circle in cable.py in the scaled light wind; one settled period."""
    model = _model(LIGHT_WIND.scaled(scale))
    period = eq.period_s
    dt = period / per_orbit
    tow = _tow_circle(eq)
    T = (int(round(settle_s / period)) + 1) * period
    tg = 0.5 * dt * np.arange(int(round(2 * T / dt)) + 3)
    motion = HermiteTrajectory(tg, tow.position(tg), tow.velocity(tg), tow.acceleration(tg))
    tp, tv, ta, q, v = eq.inertial_state(0.0)
    model.init(tp, tv, q, v, time_s=0.0, tow_acceleration=ta)
    hist = model.simulate(motion, T, dt, stop_on_slack=False)
    t, d = hist.time_s[-per_orbit - 1 : -1], hist.drogue_m[-per_orbit - 1 : -1]
    return model, tow, t, d


#: The short form's case (the stronger wind of the goal), then those of the long form only
#: (COSIM_LONG=1, marker ``long``).
CASES = [(0.25, 320)] + [
    pytest.param(*case, marks=pytest.mark.long)
    for case in ((0.1, 320), (0.1, 640), (0.25, 640), (1.0, 320), (1.0, 640))
]


@pytest.mark.slow
@pytest.mark.parametrize(("scale", "per_orbit"), CASES)
def test_wind_forward_truth_fit(e10, scale, per_orbit, capsys, long_run):
    """Recover the flown towplane orbit from one settled period of the drogue in light wind.

    Goal (issue 3): <= 1 m median at 0.1x and 0.25x. Measured (900 s settling): T/320 6.5 cm and
    9.6 cm median, 0.22 m and 0.55 m max; T/640 ~1 cm median, < 7 cm max. The floor is the
    record's own departure from periodicity after the settling time (micrometres to tens of
    micrometres at the drogue, the drogue residual, times the ~85x leverage). Asserted: 0.3 m
    median (goal 1 m), 2 m max. 1x is a report only: the fit does not converge there.
    The long form fits 4 harmonics, the short form 2 (the flown orbit is one circle, so both hold
    it and more; 2 cost half: 0.25x at T/320, 4.0 cm median, 8.3 cm max, 7 Jacobians).
    """
    settle = 1800.0 if long_run else 900.0
    model, tow, t, d = _wind_record(e10, scale, per_orbit, settle)
    fit = fit_periodic_towplane(t, d, model, period_s=e10.period_s, harmonics=4 if long_run else 2)
    err = np.linalg.norm(fit.tow_position_m - tow.position(t), axis=1)
    with capsys.disabled():
        print(
            f"\nwind {scale}x dt=T/{per_orbit}: towplane median {np.median(err):.4f} m,"
            f" max {err.max():.4f} m;"
            f" drogue residual rms {fit.drogue_residual_rms_m:.2e} m; {fit.forward_simulations} forward runs,"
            f" {fit.iterations} Jacobians, {fit.wall_time_s:.1f} s; start: {fit.initial_guess}"
        )
    assert np.all(np.isfinite(fit.tow_position_m))
    if scale <= 0.25:
        assert fit.converged, fit.message
        assert np.median(err) < 0.3 and err.max() < 2.0
        assert fit.drogue_residual_rms_m < 1e-3
        # cost assertion: at most 30 Jacobians of 107 columns plus spin-ups and periodic solves
        assert fit.forward_simulations < 4000
