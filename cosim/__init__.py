"""cosim: towed-cable co-simulation.

A lumped-mass cable integrator, relative-equilibrium solvers, a flatness-based planner and a
JSBSim towplane coupled to the cable at every step.

All quantities are SI, in one flat-earth ENU frame (x east, y north, z up) whose origin lies on
the ground below the orbit centre.

The package is in layers (DESIGN.md section 4): :mod:`cosim.physics` (atmosphere, cable,
equilibria), :mod:`cosim.planning` (paths, flatness inverse, limits, planner), :mod:`cosim.flight`
(JSBSim towplane and autopilot), :mod:`cosim.coupling` (hosts and the coupling loop) and
:mod:`cosim.app` (scenarios, jobs, CLI). The names below are the ones a Python user needs::

    import cosim

    scenario = cosim.load_scenario("paper_orbit", ["cable.links=20"])
    [eq] = cosim.solve_orbit(scenario.cable_model(), 35.0, 178.25, 2500.0)
    plan = cosim.make_plan(cosim.load_scenario("fig8_band_limited_transition"))
    result, flown = cosim.run_scenario(scenario)

They are loaded on first use, so that ``import cosim.physics`` stays free of JSBSim, python-control
and matplotlib.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

#: Public name -> the module that defines it.
_PUBLIC = {
    # scenarios
    "Scenario": "cosim.app.scenario",
    "load_scenario": "cosim.app.scenario",
    # the cable and its environment
    "Atmosphere": "cosim.physics.atmosphere",
    "WindField": "cosim.physics.atmosphere",
    "CableModel": "cosim.physics.cable",
    "CableParameters": "cosim.physics.cable",
    "DrogueParameters": "cosim.physics.cable",
    # relative equilibria
    "RelativeEquilibrium": "cosim.physics.equilibrium",
    "solve_orbit": "cosim.physics.equilibrium",
    "orbit_for_drogue": "cosim.physics.equilibrium",
    "lumped_from_drogue": "cosim.physics.equilibrium",
    "continuum_from_drogue": "cosim.physics.equilibrium",
    # planning
    "invert": "cosim.planning.flatness",
    "replay": "cosim.planning.replay",
    "make_plan": "cosim.app.plan_job",
    # flying
    "run_scenario": "cosim.app.run_job",
    # sweeps
    "load_sweep": "cosim.app.sweep_job",
    "sweep_job": "cosim.app.sweep_job",
    # errors
    "InputError": "cosim.errors",
    "InfeasibleError": "cosim.errors",
}

__all__ = sorted(_PUBLIC)


def __getattr__(name: str) -> Any:
    """Load a public name from its module on first use (PEP 562)."""
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'cosim' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
