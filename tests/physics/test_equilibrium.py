"""Relative equilibria: published numbers, the dynamics of cable.py, convergence, multiple roots.

References used (never the solver's own output):
- docs/architecture.md section 7 (reconstructed from the paper): baseline 35 m/s, R_t = 178.25 m, 2500 m,
  ISA, 20 links gives R_d ~ 10.0 m, drogue ~ 2190 m below the towplane, top tension ~ 233 N.
- docs/architecture.md section 7: at 35 m/s the 20 m drogue orbit has a period ~ 46.7 s, R_t ~ 260 m,
  drogue ~ 351 m above sea level; the 10 m orbit 32.0 s, R_t ~ 178.5 m, drogue ~ 306.5 m.
- The forward dynamics of cable.py (CableModel.accelerations, its own tridiagonal tension solve,
  and CableModel.simulate): an equilibrium must be a fixed point in the rotating frame.
- The continuum solver (an independent discretisation) for the n -> infinity limit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq, minimize_scalar

from cosim.physics.atmosphere import WindField
from cosim.physics.cable import CableModel, CableParameters, DrogueParameters
from cosim.physics.equilibrium import (
    lumped_from_drogue,
    orbit_for_drogue,
    rotating_frame_accelerations,
    solve_orbit,
)

SPEED = 35.0
RADIUS = 178.25
ALTITUDE = 2500.0


@pytest.fixture(scope="module")
def baseline_model() -> CableModel:
    return CableModel(CableParameters(lumping="paper"), DrogueParameters())


@pytest.fixture(scope="module")
def baseline(baseline_model):
    solutions = solve_orbit(baseline_model, SPEED, RADIUS, ALTITUDE)
    assert len(solutions) == 1
    return solutions[0]


def test_baseline_reproduces_published_orbit(baseline):
    # docs/architecture.md section 7; tolerances are the rounding of the quoted figures
    assert baseline.drogue_radius_m == pytest.approx(10.0, abs=0.1)
    assert baseline.height_m == pytest.approx(2190.0, abs=10.0)
    assert baseline.drogue_altitude_m == pytest.approx(306.0, abs=2.0)
    assert baseline.top_tension_N == pytest.approx(233.0, abs=2.0)
    assert baseline.towplane_radius_m == pytest.approx(RADIUS, abs=1e-6)
    assert baseline.towplane_airspeed_m_s == pytest.approx(SPEED, abs=1e-8)
    assert baseline.stable is True
    assert baseline.eigenvalues.shape == (4 * 20,)
    assert np.all(baseline.eigenvalues.real < 0)  # drag damps every mode


@pytest.mark.parametrize(
    "drogue_radius, period, towplane_radius, drogue_altitude",
    [(20.0, 46.7, 260.0, 351.0), (10.0, 32.0, 178.5, 306.5)],
)
def test_design_transition_end_orbits(
    baseline_model, drogue_radius, period, towplane_radius, drogue_altitude
):
    # docs/architecture.md section 7: the rate at which the towplane flies 35 m/s with the drogue on the
    # given circle; tolerances are the rounding of the quoted figures.
    def airspeed_error(omega):
        return (
            lumped_from_drogue(baseline_model, drogue_radius, omega, ALTITUDE).towplane_airspeed_m_s - SPEED
        )

    omega = brentq(airspeed_error, 0.1, 0.3, xtol=1e-12)
    eq = orbit_for_drogue(baseline_model, drogue_radius, ALTITUDE, omega_rad_s=omega)
    assert 2 * math.pi / omega == pytest.approx(period, abs=0.06)
    assert eq.towplane_radius_m == pytest.approx(towplane_radius, abs=0.5)
    assert eq.drogue_altitude_m == pytest.approx(drogue_altitude, abs=0.5)
    assert eq.stable is True
    same = orbit_for_drogue(baseline_model, drogue_radius, ALTITUDE, period_s=2 * math.pi / omega)
    assert same.towplane_radius_m == pytest.approx(eq.towplane_radius_m, rel=1e-12)


def _rotating_residual(model, eq):
    """Accelerations in the rotating frame from cable.py's own dynamics, relative to g."""
    acc = rotating_frame_accelerations(model, eq, eq.positions_m, np.zeros_like(eq.positions_m))
    return float(np.max(np.abs(acc))) / 9.81


def test_equilibrium_is_a_fixed_point_of_the_cable_dynamics(baseline_model, baseline):
    # cable.py's tridiagonal tension solve and accelerations, not the recursion
    assert _rotating_residual(baseline_model, baseline) < 1e-10
    top = baseline.top_position_m
    w = baseline.omega_rad_s
    p, v, a, q, qv = baseline.inertial_state(0.0)
    _, tau = baseline_model.accelerations(p, v, a, q, qv)
    np.testing.assert_allclose(tau, baseline.tensions_N, rtol=1e-9)
    np.testing.assert_allclose(
        np.abs(baseline_model.constraint_error_m(top, baseline.positions_m)), 0, atol=1e-9
    )
    # the drogue is on +x at t = 0 and the tow point is on the commanded circle
    assert baseline.positions_m[-1, 1] == 0.0 and baseline.positions_m[-1, 0] > 0
    assert math.hypot(*top[:2]) * w == pytest.approx(SPEED, rel=1e-10)
    elevation = math.degrees(math.asin((top[2] - baseline.positions_m[0, 2]) / baseline_model.link_length_m))
    assert baseline.top_tension_elevation_deg == pytest.approx(elevation, abs=1e-9)


@pytest.mark.slow
def test_equilibrium_holds_under_simulation(baseline_model, baseline):
    """Advanced by CableModel.simulate under the prescribed circle, the cable keeps its shape."""
    model = CableModel(baseline_model.cable, baseline_model.drogue)
    p, v, a, q, qv = baseline.inertial_state(0.0, phase_rad=0.3)
    model.init(p, v, q, qv, tow_acceleration=a)
    history = model.simulate(
        baseline.top_motion(phase_rad=0.3), 10 * baseline.period_s, 1 / 120, output_every=60
    )
    assert history.status == "ok"
    # Measured over 10 revolutions: radius 4e-11 m, altitude 4e-10 m, nodes 1.8e-9 m.
    drogue = history.drogue_m
    np.testing.assert_allclose(
        np.hypot(drogue[:, 0], drogue[:, 1]), baseline.drogue_radius_m, rtol=0, atol=1e-8
    )
    np.testing.assert_allclose(drogue[:, 2], baseline.drogue_altitude_m, rtol=0, atol=1e-8)
    # and it turns rigidly: every node where the rotating solution puts it
    for k in (len(history.time_s) // 2, -1):
        expected = baseline.inertial_state(history.time_s[k], phase_rad=0.3)[3]
        np.testing.assert_allclose(history.positions_m[k], expected, rtol=0, atol=1e-7)


def test_wind_is_rejected():
    model = CableModel(CableParameters(), DrogueParameters(), wind=WindField("uniform", east_m_s=1.0))
    with pytest.raises(ValueError, match="wind"):
        lumped_from_drogue(model, 10.0, 0.2, ALTITUDE)
    with pytest.raises(ValueError, match="wind"):
        solve_orbit(model, SPEED, RADIUS, ALTITUDE)


def test_lumped_converges_monotonically_to_continuum():
    """Fixed towplane orbit (35 m/s, 178.25 m): the drogue radius as n grows.

    The continuum's equilibrium is searched for drogue radii up to 60 m on a 2 m grid (the lumped
    ones lie at 10-11.4 m): the scan of the whole range, R_t + L, costs five times as much and finds
    the same single root (11.33815648579 m, to 3e-11 m).
    """
    cable, drogue = CableParameters(lumping="paper"), DrogueParameters()
    (continuum,) = solve_orbit((cable, drogue), SPEED, RADIUS, ALTITUDE, kind="continuum",
                               max_drogue_radius_m=60.0, scan_points=30)  # fmt: skip
    assert continuum.stable is None
    eq = {}
    for n in (5, 10, 20, 50, 100):
        model = CableModel(CableParameters(links=n, lumping="paper"), drogue)
        (eq[n],) = solve_orbit(model, SPEED, RADIUS, ALTITUDE, stability=False)
    radii = np.array([e.drogue_radius_m for e in eq.values()])
    # R_d rises towards the continuum value (docs/architecture.md section 7), monotonically
    assert np.all(np.diff(radii) > 0), radii
    assert np.all(radii < continuum.drogue_radius_m)
    error = continuum.drogue_radius_m - radii
    # first order in 1/n: n = 50 -> 100 halves the error, and Richardson extrapolation of the
    # lumped values lands on the continuum
    assert error[3] / error[4] == pytest.approx(2.0, abs=0.2)
    assert 2 * radii[4] - radii[3] == pytest.approx(continuum.drogue_radius_m, rel=2e-3)
    # the other outputs converge too (the top tension only from n ~ 20 on: Richardson 50/100)
    assert eq[100].height_m == pytest.approx(continuum.height_m, rel=2e-3)
    tension = 2 * eq[100].top_tension_N - eq[50].top_tension_N
    assert tension == pytest.approx(continuum.top_tension_N, rel=1e-2)
    elevation = 2 * eq[100].top_tension_elevation_deg - eq[50].top_tension_elevation_deg
    assert elevation == pytest.approx(continuum.top_tension_elevation_deg, abs=1.0)


# Multiple equilibria (the fold of Russell and Anderson): without normal cable drag (drogue drag
# and skin friction kept) R_t(r_d) rises to a maximum near r_d = 140 m and falls to a minimum
# near 180 m at omega = 0.25 rad/s, so a towplane circle of 170 m (42.5 m/s) holds three drogues.
FOLD_CABLE = CableParameters(drag_normal=0.0, lumping="paper")
FOLD_RADIUS = 170.0
FOLD_OMEGA = 0.25


@pytest.fixture(scope="module")
def fold():
    model = CableModel(FOLD_CABLE, DrogueParameters())
    return model, solve_orbit(model, FOLD_OMEGA * FOLD_RADIUS, FOLD_RADIUS, ALTITUDE)


def test_multiple_equilibria_are_found_and_are_true_equilibria(fold):
    model, solutions = fold
    assert len(solutions) == 3
    radii = [s.drogue_radius_m for s in solutions]
    assert radii == sorted(radii) and np.all(np.diff(radii) > 1.0)
    for eq in solutions:
        assert eq.towplane_radius_m == pytest.approx(FOLD_RADIUS, abs=1e-6)
        assert _rotating_residual(model, eq) < 1e-10
    # distinct branches: R_t - 170 alternates in sign between and beyond the roots
    probes = [0.5 * radii[0], 0.5 * (radii[0] + radii[1]), 0.5 * (radii[1] + radii[2]), radii[2] + 20.0]
    signs = [
        np.sign(lumped_from_drogue(model, r, FOLD_OMEGA, ALTITUDE).towplane_radius_m - FOLD_RADIUS)
        for r in probes
    ]
    assert signs == [-1, 1, -1, 1]
    # the middle branch of a fold is a saddle: a real positive eigenvalue
    middle = solutions[1].eigenvalues
    assert solutions[1].stable is False
    assert np.any((np.abs(middle.imag) < 1e-9) & (middle.real > 1e-3))


def test_multiple_equilibria_hold_briefly_under_simulation(fold):
    model, solutions = fold
    for eq in solutions:
        sim = CableModel(model.cable, model.drogue)
        p, v, a, q, qv = eq.inertial_state(0.0)
        sim.init(p, v, q, qv, tow_acceleration=a)
        history = sim.simulate(eq.top_motion(), 20.0, 1 / 120, output_every=120)
        assert history.status == "ok"
        drogue = history.drogue_m
        np.testing.assert_allclose(np.hypot(drogue[:, 0], drogue[:, 1]), eq.drogue_radius_m, atol=1e-4)


def test_saddle_grows_at_its_eigenvalue(fold):
    """A small disturbance of the middle (saddle) equilibrium grows at the largest real part."""
    model, solutions = fold
    eq = solutions[1]
    growth = float(np.max(eq.eigenvalues.real))
    sim = CableModel(model.cable, model.drogue)
    p, v, a, q, qv = eq.inertial_state(0.0)
    qv = qv.copy()
    qv[-1] += (0.0, 1e-5, 0.0)  # kick the drogue by 10 um/s
    sim.init(p, v, q, qv, tow_acceleration=a)
    history = sim.simulate(eq.top_motion(), 300.0, 1 / 120, output_every=120)
    assert history.status == "ok"
    deviation = np.array(
        [
            np.max(np.abs(history.positions_m[k] - eq.inertial_state(t)[3]))
            for k, t in enumerate(history.time_s)
        ]
    )
    late = history.time_s >= 150.0
    slope = np.polyfit(history.time_s[late], np.log(deviation[late]), 1)[0]
    assert deviation[-1] < 1.0  # still linear
    assert slope == pytest.approx(growth, rel=0.1)


def test_close_roots_inside_one_grid_cell_are_found(fold):
    """Just below the fold's maximum two roots lie ~5 m apart: a 17 m grid still finds both."""
    model, _ = fold
    peak = minimize_scalar(
        lambda r: -lumped_from_drogue(model, r, FOLD_OMEGA, ALTITUDE).towplane_radius_m,
        bounds=(120.0, 160.0),
        method="bounded",
        options={"xatol": 1e-6},
    )
    target = -peak.fun - 0.2
    coarse = solve_orbit(
        model,
        FOLD_OMEGA * target,
        target,
        ALTITUDE,
        scan_points=20,
        max_drogue_radius_m=2 * target,
        stability=False,
    )
    assert len(coarse) == 3
    low, high, far = (s.drogue_radius_m for s in coarse)
    assert low < peak.x < high and high - low < 10.0 and far > high + 20.0
    for eq in coarse:
        assert eq.towplane_radius_m == pytest.approx(target, abs=1e-6)


def test_continuum_also_has_three_equilibria():
    solutions = solve_orbit(
        (FOLD_CABLE, DrogueParameters()), FOLD_OMEGA * FOLD_RADIUS, FOLD_RADIUS, ALTITUDE, kind="continuum"
    )
    assert len(solutions) == 3
    for eq in solutions:
        assert eq.towplane_radius_m == pytest.approx(FOLD_RADIUS, abs=1e-6)
        assert eq.model == "continuum" and eq.stable is None
