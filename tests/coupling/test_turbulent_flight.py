"""Turbulence met by towplane and cable (one field: the same air); the forecast apart from the wind."""

from __future__ import annotations

import numpy as np
import pytest

from cosim.app.scenario import load_scenario
from cosim.coupling.build import build_simulation
from cosim.coupling.gusts import GustSampler
from cosim.coupling.plan_kinds import make_run_plan
from cosim.flight.frames import M_PER_FT
from cosim.physics.atmosphere import WindField
from cosim.physics.cable import CableModel, CableParameters, DrogueParameters, straight_hanging_state
from cosim.physics.turbulence import TurbulenceField, TurbulenceScales

TURBULENT = ["environment.turbulence.model=dryden", "environment.turbulence.severity=moderate",
             "environment.turbulence.seed=3"]  # fmt: skip
CALM_PLAN = ["cable.links=20", "environment.wind.model=uniform", "environment.wind.east_m_s=3.0",
             "planning.wind.model=none"]  # fmt: skip


def test_a_node_at_the_tow_point_gets_the_towplanes_gust() -> None:
    cable = CableParameters(length_m=200.0, links=4)
    model = CableModel(cable, DrogueParameters())
    top = np.array([10.0, -40.0, 1500.0])
    q, v = straight_hanging_state(top, cable)
    q[0] = top  # node 1 where the tow point is
    model.init(top, np.zeros(3), q, v)
    field = TurbulenceField("von_karman", TurbulenceScales(2.0, 2.0, 762.0, 762.0), 5, (8.0, 0.0, 0.0))
    air = GustSampler(field, model, 1.0 / 120.0, node_min_wavelength_m=0.0)
    gust = air.update(top, 12.5)
    assert np.linalg.norm(gust) > 0.0
    assert np.array_equal(model.node_gusts_m_s[0], gust)
    assert np.array_equal(gust, field.velocity(top, 12.5))
    par = model.kernel_parameters
    assert tuple(par[18:21]) == tuple(gust)  # the cable's top (split lumping) meets it too


def test_nodes_get_the_long_modes_at_their_rate() -> None:
    cable = CableParameters(length_m=2250.0, links=20)
    model = CableModel(cable, DrogueParameters())
    top = np.array([0.0, 0.0, 2500.0])
    model.init(top, np.zeros(3), *straight_hanging_state(top, cable))
    field = TurbulenceField("dryden", TurbulenceScales(2.0, 2.0, 533.4, 533.4), 1)
    air = GustSampler(field, model, 1.0 / 120.0)
    assert air.node_every == 24 and 0 < air.node_mode_count < field.mode_count
    air.update(top, 0.0)
    first = model.node_gusts_m_s.copy()
    expected = field.velocity(model.positions_m, 0.0, count=air.node_mode_count)
    np.testing.assert_array_equal(first, expected)
    air.update(top, 1.0)  # not a node sample: the nodes keep theirs
    assert np.array_equal(model.node_gusts_m_s, first)


@pytest.mark.jsbsim
def test_jsbsim_and_the_cable_top_meet_the_same_air() -> None:
    scenario = load_scenario("paper_orbit", [*TURBULENT, "simulation.duration_s=2"])  # as test_frame_kernel
    setup = scenario.setup
    plan = make_run_plan("orbit", scenario.path, setup)
    co = build_simulation(plan, setup, host="jsbsim")
    assert co.air is not None and co.host.air is co.air
    co.run(0.5)  # calm steady air: JSBSim's wind is the gust alone
    hitch, t = co.host.hitch_state()[0].copy(), co.host.time_s
    co.run(1.0 / 120.0)  # one frame: sampled at its start, at the hitch
    expected_gust = co.air.field.velocity(hitch, t)
    np.testing.assert_allclose(co.air.tow_gust_m_s, expected_gust, rtol=1e-12, atol=1e-12)
    steady = setup.environment.wind.velocity(hitch[2])
    fdm = co.host.towplane.fdm
    ned = np.array([fdm[f"atmosphere/wind-{c}-fps"] for c in ("north", "east", "down")]) * M_PER_FT
    enu = np.array([ned[1], ned[0], -ned[2]])
    np.testing.assert_allclose(enu, steady + expected_gust, atol=1e-9)
    assert tuple(co.cable.kernel_parameters[18:21]) == tuple(co.air.tow_gust_m_s)


def test_the_plan_believes_the_forecast_and_the_flight_meets_the_wind() -> None:
    """Forecast calm, true wind 3 m/s east: the plan is the calm equilibrium, the drogue drifts downwind."""
    scenario = load_scenario("paper_orbit", [*CALM_PLAN, "simulation.duration_s=30"])
    setup = scenario.setup
    assert setup.environment.wind == WindField("uniform", east_m_s=3.0)
    assert setup.for_planning().environment.wind.is_calm
    plan = make_run_plan("orbit", scenario.path, setup)
    believed = load_scenario("paper_orbit", ["cable.links=20"])  # the plan of a calm scenario
    calm_plan = make_run_plan("orbit", believed.path, believed.setup)
    start = plan.start_state(setup.for_planning())
    calm_start = calm_plan.start_state(believed.setup)
    np.testing.assert_allclose(start.positions_m, calm_start.positions_m, atol=1e-9)
    co = build_simulation(plan, setup, host="prescribed")
    assert co.cable.wind == setup.environment.wind  # the flight's air
    drogue0 = co.cable.positions_m[-1].copy()
    co.run(30.0)
    drift = co.cable.positions_m[-1] - drogue0
    assert drift[0] > 20.0  # carried downwind, away from the planned circle
    calm = build_simulation(calm_plan, believed.setup, host="prescribed")
    calm.run(30.0)
    assert abs(calm.cable.positions_m[-1, 0] - drogue0[0]) < 20.0  # on its circle (radius ~11 m)


def test_a_turbulent_prescribed_flight_is_deterministic_by_seed() -> None:
    base = ["cable.links=10", "cable.lumping=paper", "environment.turbulence.model=von_karman"]
    runs = {}
    for seed in (1, 1, 2):
        scenario = load_scenario("paper_orbit", [*base, f"environment.turbulence.seed={seed}"])
        plan = make_run_plan("orbit", scenario.path, scenario.setup)
        co = build_simulation(plan, scenario.setup, host="prescribed")
        co.run(5.0)
        runs.setdefault(seed, []).append(co.cable.host_step_buffer.copy())
    assert np.array_equal(runs[1][0], runs[1][1])
    assert not np.allclose(runs[1][0], runs[2][0])
