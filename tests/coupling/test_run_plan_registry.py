"""The run-plan registry: a path kind registered from outside the package, flown with no app module.

A straight tow at constant heading (a toy kind the package does not ship) is one class that
implements :class:`cosim.coupling.run_plan.RunPlan` and one ``register`` line; the coupling builds
and flies it from typed objects (:class:`cosim.coupling.settings.FlightSetup`) with the prescribed
host. The flight runs in a fresh interpreter so that the test can see that no ``cosim.app``
module was imported.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import pytest

TOY_KIND = textwrap.dedent(
    '''
    import json, sys
    from dataclasses import dataclass
    from types import SimpleNamespace

    import numpy as np

    from cosim.coupling import plan_kinds
    from cosim.coupling.build import fly
    from cosim.coupling.hosts import TrajectoryHost
    from cosim.coupling.metrics import path_tracking
    from cosim.coupling.run_plan import StartState
    from cosim.coupling.settings import EnvironmentConfig, FlightSetup, SimulationConfig
    from cosim.physics.cable import CableParameters, DrogueParameters, straight_hanging_state
    from cosim.planning.planned_path import PlannedPath


    @dataclass
    class StraightTow:
        """The tow point on a straight line at constant speed and height."""

        heading_rad: float
        speed_m_s: float
        altitude_m: float
        source: str = "a straight tow"
        direction: int = 1
        force_lag: str | None = None
        figures: tuple = ()
        what: str = "the straight tow"

        def motion(self, t):
            t = np.atleast_1d(np.asarray(t, float))
            v = self.speed_m_s * np.array([np.cos(self.heading_rad), np.sin(self.heading_rad), 0.0])
            p = np.array([0.0, 0.0, self.altitude_m]) + t[:, None] * v
            return p, np.tile(v, (t.size, 1)), np.zeros((t.size, 3))

        def start_state(self, setup):
            p, v, a = (x[0] for x in self.motion(0.0))
            q, _ = straight_hanging_state(p, setup.cable)
            return StartState(p, v, a, q, np.tile(v, (len(q), 1)), np.zeros(3), (0.0, 1e9), 0.0)

        def reference_path(self, setup):
            t = np.arange(0.0, setup.simulation.duration_s + 1.0, 0.5)
            p, v, a = self.motion(t)
            start = self.start_state(setup)
            return PlannedPath(
                time_s=t, tow_position_m=p, tow_velocity_m_s=v, tow_acceleration_m_s2=a,
                force_on_towplane_N=np.zeros_like(p), top_tension_N=np.zeros(t.size), drogue_m=p,
                initial_positions_m=np.vstack([p[:1], start.positions_m]),
                initial_velocities_m_s=np.vstack([v[:1], start.velocities_m_s]), period_s=None,
            )

        def prescribed_host(self, setup, start):
            return TrajectoryHost(self.motion, setup.simulation.dt_s, wind=setup.environment.wind)

        def command_autopilot(self, autopilot, setup, start, trim):
            raise NotImplementedError("flown with the prescribed host in this test")

        def limits_report(self, setup):
            return None

        def tracking(self, log, setup):
            return path_tracking(log, self.reference_path(setup))

        def report(self, log, metrics, setup):
            return {"straight_tow": {"heading_rad": self.heading_rad}}

        def summary_text(self, payload):
            return "  towplane path       a straight tow"


    def plan(command, setup, *, strict=False, log=None):
        return StraightTow(command.heading_rad, command.speed_m_s, setup.environment.altitude_m)


    plan_kinds.register("straight_tow", SimpleNamespace(plan=plan))  # the one registry line
    setup = FlightSetup(
        EnvironmentConfig(altitude_m=1000.0),
        CableParameters(length_m=100.0, links=5),
        DrogueParameters(),
        simulation=SimulationConfig(duration_s=20.0, dt_s=0.01, output_dt_s=0.5, shape_dt_s=5.0),
    )
    command = SimpleNamespace(kind="straight_tow", heading_rad=0.5, speed_m_s=30.0)
    run_plan = plan_kinds.make_run_plan(command.kind, command, setup)
    result = fly(run_plan, setup, host="prescribed")
    log = result.log
    tracking = run_plan.tracking(log, setup).summary()
    drogue = np.column_stack([log.column(f"drogue_{a}_m") for a in "xy"])[-1]
    hitch = np.column_stack([log.column(f"hitch_{a}_m") for a in "xy"])[-1]
    along = float(np.dot(drogue - hitch, [np.cos(0.5), np.sin(0.5)]))
    print(json.dumps({
        "completed": bool(result.completed),
        "status": str(result.status),
        "tow_point_max_m": tracking["tow_point"]["max_m"],
        "drogue_behind_m": -along,
        "app_modules": sorted(m for m in sys.modules if m.startswith("cosim.app")),
    }))
    '''
)


@pytest.fixture(scope="module")
def toy_flight() -> dict:
    done = subprocess.run([sys.executable, "-c", TOY_KIND], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_a_registered_toy_kind_flies_with_the_prescribed_host(toy_flight):
    assert toy_flight["completed"], toy_flight["status"]
    assert toy_flight["tow_point_max_m"] < 1e-6  # the host moves the tow point exactly along the line
    assert toy_flight["drogue_behind_m"] > 10.0  # the cable trails behind the towplane


def test_the_toy_kind_touches_no_app_module(toy_flight):
    assert toy_flight["app_modules"] == []


def test_an_unknown_kind_names_the_known_ones():
    from cosim.coupling.plan_kinds import kind_module
    from cosim.errors import InputError

    with pytest.raises(InputError, match="known: .*circle.*orbit"):
        kind_module("no_such_kind")
