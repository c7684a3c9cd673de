"""The reduced sensitivities of the periodic response (one run per coefficient) against finite differences.

The independent check: the drogue and tow-force records of the periodic steady state solved
afresh to 1e-10 m (chord Newton on a fresh state Jacobian of the point) at c + h e_k and c - h e_k,
central differences over 2h: no sensitivity, no combined direction. :class:`PeriodicSensitivity`
must agree at the point where its state Jacobian was formed and, at a second point, with the
state Jacobian kept from the first (its correction, not a fresh Jacobian, makes the columns right
there). The cable is 10 links in the paper's light wind, the orbit two harmonics at 80 samples
per period.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.app.scenario import load_scenario
from cosim.planning.paths import equilibrium_at_airspeed
from cosim.planning.periodic_state import (
    ChainCoordinates,
    PeriodicSensitivity,
    PeriodMap,
    periodic_steady_state,
)
from cosim.planning.wind_orbit import CircleGeometry, ground_timed_circle

STEPS = 80
#: Coefficients checked (rows c_0, a_1, b_1, a_2, b_2 times east, north, up): the north a_1, the up
#: b_1, the east a_2.
CHECKED = np.array([1 * 3 + 1, 2 * 3 + 2, 3 * 3 + 0])


@pytest.fixture(scope="module")
def setting():
    model = load_scenario("wind_compensated_orbit", ["cable.links=10"]).cable_model()
    calm = load_scenario("paper_circle", ["cable.links=10"]).cable_model()
    eq = equilibrium_at_airspeed(calm, 10.0, 35.0, 2500.0)
    top_p, _, _, q, v = eq.inertial_state(0.0)
    start = ground_timed_circle(CircleGeometry(eq.towplane_radius_m, float(top_p[2])), eq.period_s,
                                phase_rad=math.atan2(top_p[1], top_p[0])).resized(2)  # fmt: skip
    state = periodic_steady_state(model, start, steps_per_period=STEPS, initial=(q, v))
    chain = ChainCoordinates(top_p, state.positions_m, model.link_length_m)
    pmap = PeriodMap(model, start.period_s, 2, start.period_s / STEPS, STEPS, chain)
    return model, start, state, pmap


def _periodic_records(pmap, c, y, inverse):
    """Drogue and tow force of the periodic state under c, solved by chord Newton from y."""
    gap, _, run, _ = pmap.periodic(c, y, inverse, tolerance_m=1e-10, max_iterations=30)
    assert gap < 1e-9
    return run.drogue_m[0].ravel(), run.tow_force_N[0].ravel()


def _central_differences(pmap, c, y, h=1e-2):
    """Columns (3N, len(CHECKED)) of the drogue and the tow force, the periodic state solved at c +- h e_k.

    The solve's Jacobian is a fresh forward-difference state Jacobian at (c, y), formed here.
    """
    inverse = np.linalg.inv(pmap.jacobian(c, y, coefficients=False).state_y)
    drogue, force = [], []
    for k in CHECKED:
        plus, minus = c.copy(), c.copy()
        plus[k] += h
        minus[k] -= h
        (dp, fp), (dm, fm) = (
            _periodic_records(pmap, plus, y, inverse),
            _periodic_records(pmap, minus, y, inverse),
        )
        drogue.append((dp - dm) / (2 * h))
        force.append((fp - fm) / (2 * h))
    return np.stack(drogue, axis=1), np.stack(force, axis=1)


def _close(got, want, rel):
    scale = np.max(np.abs(want), axis=0)
    return np.max(np.abs(got - want), axis=0) / scale < rel


def test_reduced_jacobian_matches_finite_differences_of_the_periodic_state(setting):
    model, start, state, pmap = setting
    c0 = start.coefficients_m.ravel()
    y0 = pmap.coordinates(c0, state.positions_m, state.velocities_m_s)
    sens = PeriodicSensitivity(pmap, CHECKED)
    first = sens.at(c0, y0)
    assert sens.state_jacobians == 1 and pmap.forward.runs == (4 * model.links + 1) + CHECKED.size + 1
    drogue_fd, force_fd = _central_differences(pmap, c0, y0)
    assert np.all(_close(first.drogue, drogue_fd, 2e-3)), np.abs(first.drogue - drogue_fd).max(axis=0)
    assert np.all(_close(first.force, force_fd, 2e-3))
    # the path moves (metres in the first harmonics): the kept state Jacobian and sensitivity,
    # corrected by one run per coefficient, give the new point's columns
    c1 = c0.copy()
    c1[[3 * 1 + 1, 3 * 2 + 2, 3 * 4 + 1]] += [6.0, 4.0, -3.0]
    _, y1, _, _ = pmap.periodic(c1, y0 + first.sensitivity @ (c1 - c0)[CHECKED], sens.inverse,
                                tolerance_m=1e-10, max_iterations=30)  # fmt: skip
    runs = pmap.forward.runs
    second = sens.at(c1, y1)
    assert sens.state_jacobians == 1 and pmap.forward.runs - runs == CHECKED.size + 1  # cost: m + 1 runs
    assert second.residual > 0.0
    drogue_fd, force_fd = _central_differences(pmap, c1, y1)
    assert np.all(_close(second.drogue, drogue_fd, 5e-3)), np.abs(second.drogue - drogue_fd).max(axis=0)
    assert np.all(_close(second.force, force_fd, 5e-3))
    # the columns moved with the path by more than that tolerance (the check can fail)
    assert not np.all(_close(first.drogue, drogue_fd, 5e-3))
