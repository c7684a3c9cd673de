"""The autopilot's design point when the start's design is refused: the periodic path's mean orbit.

* In calm air a plain orbit's periodic state is its relative equilibrium, so its mean orbit
  (:meth:`PeriodicRun.mean_operating_point`) is that orbit's own operating point, measured
  independently from the equilibrium's tow point and tow force (:meth:`OperatingPoint.of_tow_point`).
* A design refused as unstable at the start is designed again at the fallback and says so (the
  design is the real one, python-control on JSBSim's model: the point is the optimised map's
  40 deg / 30 m/s start, whose closed loop has a pole at +0.14 /s).
* The fallbacks are tried in turn; with none, or every one refused too, the last refusal stops
  the run.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from cosim.app.run_job import choose_plan
from cosim.app.scenario import load_scenario
from cosim.coupling.build import design_gains
from cosim.coupling.periodic_run import PeriodicRun
from cosim.coupling.run_plan import DesignFallback
from cosim.flight.design_point import BASELINE, OperatingPoint
from cosim.flight.design_verdict import DesignRejectedError
from cosim.planning.periodic_plan import plain_plan
from cosim.planning.wind_orbit.plain_orbits import CircleGeometry

#: The optimised orbit's start at 40 deg / 30 m/s in the light wind (the map's refused design).
REFUSED_START = OperatingPoint(
    radius_m=116.9, airspeed_m_s=30.76, altitude_m=2488.8, tow_tension_N=112.4,
    tow_depression_rad=math.radians(36.0), tow_inward_rad=math.radians(73.5),
)  # fmt: skip


def test_mean_orbit_of_a_calm_plain_orbit_is_its_relative_equilibrium():
    scenario = load_scenario(None, ["cable.links=10"])  # the default: the paper's calm orbit
    setup, orbit = scenario.setup, choose_plan(scenario)
    eq = orbit.equilibrium
    geometry = CircleGeometry(eq.towplane_radius_m, float(eq.top_position_m[2]))
    plan = PeriodicRun.of(plain_plan(setup.cable_model, geometry, eq.towplane_airspeed_m_s, 1, eq, "test"))
    mean = plan.mean_operating_point(setup)
    p, v, _, _, _ = eq.inertial_state(0.0)
    own = OperatingPoint.of_tow_point(p, v, eq.tow_force_at(np.zeros(1))[0])
    assert mean.radius_m == pytest.approx(own.radius_m, rel=1e-4)
    assert mean.airspeed_m_s == pytest.approx(own.airspeed_m_s, rel=1e-6)
    assert mean.altitude_m == pytest.approx(own.altitude_m, abs=1e-6)
    assert mean.tow_tension_N == pytest.approx(own.tow_tension_N, rel=1e-4)
    assert mean.tow_depression_rad == pytest.approx(own.tow_depression_rad, abs=1e-4)
    assert mean.tow_inward_rad == pytest.approx(own.tow_inward_rad, abs=1e-4)


@pytest.mark.jsbsim
def test_a_refused_start_design_is_designed_again_at_the_fallback():
    said: list[str] = []
    fallback = DesignFallback("the path's mean orbit", BASELINE)
    gains = design_gains(REFUSED_START, "towplane", 1.0 / 120.0, said.append, fallbacks=(fallback,))
    assert gains is not None
    assert len(said) == 1 and "unstable" in said[0] and "mean orbit" in said[0], said


def test_the_fallbacks_are_tried_in_turn_and_the_last_refusal_stops_the_run(monkeypatch):
    """The chain's order and its stop, with a stand-in design that refuses two of three points
    (the real refusal is the test above's)."""
    import cosim.coupling.build as build

    tried: list[float] = []

    def design(point, model, dt_s):
        tried.append(point.radius_m)
        if point.radius_m < 150.0:
            raise DesignRejectedError(f"refused at {point.radius_m:.0f} m")
        return point.radius_m

    monkeypatch.setattr(build, "design_gains_at", design)
    near, near_too = (dataclasses.replace(REFUSED_START, radius_m=r) for r in (120.0, 140.0))
    chain = (DesignFallback("the path's mean orbit", near), DesignFallback("the plain start orbit", BASELINE),
             DesignFallback("never reached", REFUSED_START))  # fmt: skip
    said: list[str] = []
    assert build.design_gains(near_too, "towplane", 0.01, said.append, fallbacks=chain) == BASELINE.radius_m
    assert tried == [140.0, 120.0, BASELINE.radius_m]
    assert "refused at 140 m at the start's operating point" in said[0] and "the path's mean orbit" in said[0]
    assert "refused at 120 m at the path's mean orbit" in said[1] and "plain start orbit" in said[1]
    with pytest.raises(DesignRejectedError, match="refused at 120 m"):
        build.design_gains(near_too, "towplane", 0.01, said.append, fallbacks=chain[:1])
    with pytest.raises(DesignRejectedError, match="refused at 140 m"):
        build.design_gains(near_too, "towplane", 0.01)
