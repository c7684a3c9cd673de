"""The coupling loop with prescribed-motion hosts: equilibrium agreement, force lag, stops, output."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cosim.app.run_job import run_job
from cosim.app.scenario import load_scenario
from cosim.coupling.hosts import OrbitGeometry, PrescribedHost
from cosim.coupling.loop import CoSimulation
from cosim.coupling.runlog import read_table
from cosim.physics import equilibrium as eq
from cosim.physics.cable import CableModel, CableParameters, DrogueParameters, straight_hanging_state


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("paper_circle")


@pytest.fixture(scope="module")
def orbit_equilibrium(scenario):
    """The lumped equilibrium of the nominal towplane orbit (35 m/s, 178.25 m), from equilibrium.py."""
    tp = scenario.towplane
    (sol,) = [s for s in eq.solve_orbit(scenario.cable_model(), tp.airspeed_m_s, tp.orbit_radius_m, 2500.0)
              if s.stable]  # fmt: skip
    return sol


def _prescribed(sol, dt=1 / 120, shift=0.0, **kw):
    top_p, _, _, q, v = sol.inertial_state(0.0)
    geometry = OrbitGeometry(sol.towplane_radius_m, float(top_p[2]))
    host = PrescribedHost(geometry, sol.towplane_airspeed_m_s, dt,
                          phase_rad=math.atan2(top_p[1], top_p[0]), **kw)  # fmt: skip
    return host, q + shift, v


@pytest.mark.parametrize("lumping", ["paper", "split"])
def test_exact_circle_holds_the_equilibrium_of_equilibrium_py(lumping):
    # The forward cable integrator under an exactly circular tow point must keep the drogue on
    # the circle that the (independent) equilibrium recursion predicts, and the force the loop
    # gives the towplane is the equilibrium's (split: with the half of link 1 at the tow point).
    scenario = load_scenario("paper_circle", [f"cable.lumping={lumping}"])
    tp = scenario.towplane
    (orbit_equilibrium,) = eq.solve_orbit(scenario.cable_model(), tp.airspeed_m_s, tp.orbit_radius_m, 2500.0,
                                          stability=False)  # fmt: skip
    host, q, v = _prescribed(orbit_equilibrium)
    co = CoSimulation(host, scenario.cable_model())
    co.initialize(q, v)
    result = co.run(96.0)
    m = result.metrics()
    assert result.status == "completed" and m["revolutions"] >= 2
    assert m["drogue_radius_m"] == pytest.approx(orbit_equilibrium.drogue_radius_m, abs=1e-5)
    assert m["drogue_center_m"] == pytest.approx([0.0, 0.0], abs=1e-5)
    assert m["drogue_altitude_excursion_m"] < 1e-5
    assert m["max_tension_N"] == pytest.approx(orbit_equilibrium.top_tension_N, rel=1e-6)
    force = orbit_equilibrium.tow_force_at(co.cable.time_s)
    assert co.cable.tow_force_N == pytest.approx(force, abs=1e-6 * np.linalg.norm(force))
    # Bank of a 750 kg point mass on that circle with the tow force: near tan(phi) = v^2/(gR).
    assert m["max_bank_deg"] == pytest.approx(math.degrees(math.atan(35.0**2 / (9.81 * 178.25))), abs=2.0)


@pytest.mark.slow
def test_perturbed_cable_settles_to_the_equilibrium_radius(scenario, orbit_equilibrium):
    # Start from another equilibrium's shape (the 10 m drogue circle, hung 2.4 m off) under the
    # nominal orbit: the drogue must converge to the radius equilibrium.py gives for that orbit.
    # The transient decays by about 0.6 per revolution; after 40 revolutions what is left is below
    # 1e-7 m.
    start = eq.lumped_from_drogue(scenario.cable_model(), 10.0, 2 * math.pi / 32.0, 2500.0)
    host, _, _ = _prescribed(orbit_equilibrium, dt=1 / 30)
    top_p, _, _, q, v = start.inertial_state(0.0)
    co = CoSimulation(host, scenario.cable_model(), output_dt_s=0.5)
    co.initialize(q + (host.position_m - top_p), v)
    revolutions = 40
    result = co.run(revolutions * orbit_equilibrium.period_s)
    m = result.metrics()
    assert abs(m["drogue_radius_m"] - orbit_equilibrium.drogue_radius_m) < 1e-6
    first = np.hypot(result.log.column("drogue_x_m")[:64], result.log.column("drogue_y_m")[:64])
    assert np.ptp(first) > 1.0  # it really started away from the equilibrium


def test_one_frame_force_lag_and_its_compensation(scenario, orbit_equilibrium):
    # In the steady orbit the horizontal part of the tow force, |F| cos(elevation), turns with the
    # orbit at omega and the vertical part is constant, so a force one frame old is off by
    # 2 |F_h| sin(omega dt / 2) ~ |F_h| omega dt; the linear extrapolation leaves an error of
    # order |F_h| (omega dt)^2.
    dt = 1 / 120
    errors = {}
    for mode in ("ignore", "compensate"):
        host, q, v = _prescribed(orbit_equilibrium, dt=dt, force_lag_steps=1, record_forces=True)
        co = CoSimulation(host, scenario.cable_model(), output_dt_s=dt, force_lag=mode)
        co.initialize(q, v)
        result = co.run(10.0)
        table = result.log.table()
        true = np.column_stack([table["tow_fx_N"], table["tow_fy_N"], table["tow_fz_N"]])
        applied = np.array([f for _, f in host.applied_forces_N])
        # applied[k] acts over [t_k, t_k+1]; the ideal explicit coupling uses the force at t_k.
        errors[mode] = np.max(np.linalg.norm(applied[2:] - true[2:-1], axis=1))
    force = orbit_equilibrium.top_tension_N * math.cos(
        math.radians(orbit_equilibrium.top_tension_elevation_deg)
    )
    omega = abs(orbit_equilibrium.omega_rad_s)
    assert errors["ignore"] == pytest.approx(2 * force * math.sin(omega * dt / 2), rel=0.02)
    assert errors["compensate"] < 3 * force * (omega * dt) ** 2


class _FallingHost:
    """A tow point that accelerates downwards at 2 g: the cable must go slack."""

    force_lag_steps = 0

    def __init__(self, dt):
        self.dt_s, self.time_s = dt, 0.0
        self.p, self.v, self.a = np.array([0.0, 0.0, 1000.0]), np.zeros(3), np.array([0.0, 0.0, -19.62])

    def advance(self):
        self.time_s += self.dt_s
        self.p = self.p + self.v * self.dt_s + 0.5 * self.a * self.dt_s**2
        self.v = self.v + self.a * self.dt_s

    def hitch_state(self):
        return self.p, self.v, self.a

    def set_tow_force(self, force):
        pass

    def telemetry(self, out):
        out[0:3], out[3:6] = self.p, self.v

    def check(self):
        return None


def test_slack_cable_stops_with_status_and_keeps_data():
    # A drogue-less light cable hanging at rest; the tow point then falls at 2 g, faster than
    # anything hanging under gravity can follow: the top link must go slack at once.
    cable = CableParameters(length_m=100.0, links=5)
    model = CableModel(cable, DrogueParameters(mass_kg=0.0, diameter_m=0.0))
    host = _FallingHost(1 / 120)
    q, v = straight_hanging_state(host.p, cable)
    co = CoSimulation(host, model, output_dt_s=0.1)
    co.initialize(q, v)
    result = co.run(30.0)
    assert result.status == "slack"
    assert "slack" in result.message and "link" in result.message
    assert result.steps < 30 * 120
    t = result.log.column("t_s")
    assert len(t) >= 1 and t[-1] == pytest.approx(result.steps / 120)  # the stopping sample is logged
    assert np.all(np.isfinite(result.log.column("drogue_z_m")))


def test_nan_host_stops_with_status_nan(scenario, orbit_equilibrium):
    host, q, v = _prescribed(orbit_equilibrium)
    co = CoSimulation(host, scenario.cable_model())
    co.initialize(q, v)
    co.run(1.0)
    host.geometry = OrbitGeometry(float("nan"), 2500.0)  # the host's state becomes NaN
    result = co.run(5.0)
    assert result.status == "nan" and result.steps == 1


def test_determinism_same_scenario_identical_output(scenario):
    from cosim.app.run_job import run_scenario

    over = ["simulation.duration_s=40"]
    s = load_scenario("paper_circle", over)
    r1, _ = run_scenario(s, host="prescribed")
    r2, _ = run_scenario(s, host="prescribed")
    np.testing.assert_array_equal(r1.log.data, r2.log.data)
    np.testing.assert_array_equal(r1.log.shapes()[1], r2.log.shapes()[1])


def test_run_job_writes_everything(tmp_path):
    s = load_scenario("paper_circle", ["simulation.duration_s=70"])
    result = run_job(s, output=tmp_path, progress=False, host="prescribed")
    assert result.exit_code == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    for key in ("status", "drogue_radius_m", "drogue_center_m", "drogue_altitude_excursion_m", "max_bank_deg",
                "min_airspeed_m_s", "max_airspeed_m_s", "max_tension_N", "realtime_factor"):  # fmt: skip
        assert key in summary and key in result.payload
    assert summary["status"] == "completed"
    assert summary["drogue_radius_m"] == pytest.approx(10.0, abs=1e-4)  # the commanded drogue circle
    ts = read_table(tmp_path / "timeseries.csv")
    assert ts["t_s"][-1] == pytest.approx(70.0)
    shapes = np.loadtxt(tmp_path / "cable_shapes.csv", delimiter=",", skiprows=1)
    assert set(np.unique(shapes[:, 1]).astype(int)) == set(range(21))
    for name in ("top_view", "side_view", "drogue_altitude", "tension", "bank_airspeed", "cable_3d"):
        assert (tmp_path / f"{name}.png").stat().st_size > 1000


def test_run_whose_equilibrium_is_below_the_ground_is_refused_before_flying(tmp_path):
    # The paper cable (2190 m deep in equilibrium) under a towplane at 1500 m: drogue below ground
    # (issue 11: refused as bad input, exit code 2, before anything is written).
    from cosim.errors import InputError

    s = load_scenario("paper_circle", ["environment.altitude_m=1500", "simulation.duration_s=20"])
    with pytest.raises(InputError, match="below the ground"):
        run_job(s, output=tmp_path, progress=False, host="prescribed", plots=False)
    assert not (tmp_path / "timeseries.csv").exists() and not (tmp_path / "summary.json").exists()
