"""The periodic steady state of the cable under a periodic towplane path, and the plain wind orbits.

* A prescribed-motion run started in the periodic state stays periodic: the drogue's mean
  position moves by less than 0.1 m per revolution over 5 revolutions, flown by
  ``CableModel.simulate`` (its own driver loop, not the period map that found the state). The same
  run started from the calm equilibrium drifts by metres per revolution (the test can fail).
* The airspeed-held circle holds its airspeed and its circle, and its period is the integral of
  the time per radian (independent quadrature).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from cosim.app.scenario import load_scenario
from cosim.planning.paths import equilibrium_at_airspeed
from cosim.planning.periodic_state import PeriodicForwardModel, periodic_steady_state
from cosim.planning.wind_orbit import (
    CircleGeometry,
    airspeed_held_circle,
    airspeed_phase_rate,
    ground_timed_circle,
)


@pytest.fixture(scope="module", params=["paper", "split"])
def wind_scenario(request):
    return load_scenario("wind_plain_orbit", [f"cable.lumping={request.param}"])


@pytest.fixture(scope="module")
def plain(wind_scenario):
    """The ground-timed plain orbit and the calm equilibrium of its drogue circle (the same lumping)."""
    calm = load_scenario("paper_circle", [f"cable.lumping={wind_scenario.cable.lumping}"]).cable_model()
    eq = equilibrium_at_airspeed(calm, 10.0, 35.0, 2500.0)
    top_p, _, _, q, v = eq.inertial_state(0.0)
    geometry = CircleGeometry(eq.towplane_radius_m, float(top_p[2]))
    orbit = ground_timed_circle(geometry, eq.period_s, phase_rad=math.atan2(top_p[1], top_p[0]))
    return orbit, (q, v)


def _drift_per_revolution(model, orbit, q, v, revolutions, per_period=320):
    p, vt, a = orbit(np.array([orbit.t0_s]))
    model.init(p[0], vt[0], q, v, time_s=orbit.t0_s, tow_acceleration=a[0])
    hist = model.simulate(
        orbit, revolutions * orbit.period_s, orbit.period_s / per_period, stop_on_slack=False
    )
    drogue = hist.drogue_m[:-1].reshape(revolutions, per_period, 3)
    means = drogue.mean(axis=1)
    return np.linalg.norm(np.diff(means, axis=0), axis=1), drogue


def test_prescribed_run_from_the_periodic_state_stays_periodic(wind_scenario, plain):
    orbit, calm_state = plain
    model = wind_scenario.cable_model()
    state = periodic_steady_state(model, orbit, steps_per_period=160, initial=calm_state)
    assert state.converged
    assert state.min_tension_N > 0
    drift, drogue = _drift_per_revolution(wind_scenario.cable_model(), orbit, state.positions_m,
                                          state.velocities_m_s, 5)  # fmt: skip
    assert np.all(drift < 0.1), drift
    # the light wind carries the drogue far downwind and makes it bob (docs/architecture.md section 7)
    assert drogue[..., 0].mean() > 500.0
    assert 150.0 < np.ptp(drogue[..., 2]) < 300.0
    # the same prescribed run started from the calm equilibrium is far from settled
    calm_drift, _ = _drift_per_revolution(wind_scenario.cable_model(), orbit, *calm_state, 3)
    assert calm_drift[0] > 10.0
    # cost assertion: one state Jacobian (4n + 1 runs), a few chord runs and the spin-up
    assert state.jacobians == 1 and state.forward_runs < 120
    # the same periodic motion seen a quarter period later: the path is the delayed one and a run
    # from the advanced state repeats the rotated drogue record
    later = state.advanced(model, 40)
    delay = 40 * orbit.period_s / 160
    t = np.linspace(0.0, orbit.period_s, 17)
    assert np.allclose(later.orbit(t)[0], orbit(t + delay)[0], atol=1e-9)
    forward = PeriodicForwardModel(model, orbit.period_s / 160, 160, orbit.omega_rad_s)
    again = forward.run(later.positions_m, later.velocities_m_s, later.orbit.coefficients_m)
    assert np.max(np.abs(again.drogue_m - later.drogue_m)) < 1e-3


def test_airspeed_held_circle_holds_airspeed_circle_and_period(wind_scenario):
    wind = wind_scenario.environment.wind
    radius, altitude, speed = 178.25, 2500.0, 35.0
    geometry = CircleGeometry(radius, altitude)
    orbit = airspeed_held_circle(geometry, speed, wind, phase_rad=0.4, harmonics=16)
    t = orbit.t0_s + np.linspace(0.0, orbit.period_s, 997)
    p, v, a = orbit(t)
    air = np.linalg.norm(v - wind.velocity(p[:, 2]), axis=1)
    assert np.max(np.abs(air - speed)) < 1e-6
    assert np.max(np.abs(np.hypot(p[:, 0], p[:, 1]) - radius)) < 1e-6
    wind_top = wind.velocity(altitude)

    def time_per_radian(theta):
        return 1.0 / abs(float(airspeed_phase_rate(geometry, np.array([theta]), speed, wind_top)[0]))

    period, _ = quad(time_per_radian, 0.0, 2 * math.pi, limit=200, epsabs=1e-12)
    assert orbit.period_s == pytest.approx(period, abs=1e-8)
    # slower upwind than downwind: longer than the calm period 2 pi R / V
    assert orbit.period_s > 2 * math.pi * radius / speed + 1.0
