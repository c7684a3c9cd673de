"""cosim: towed-cable co-simulation.

A lumped-mass cable integrator, relative-equilibrium solvers, a flatness-based planner and a
JSBSim towplane coupled to the cable at every step.

All quantities are SI, in one flat-earth ENU frame (x east, y north, z up) whose origin lies on
the ground below the orbit centre.

The package is in layers (docs/architecture.md section 2): :mod:`cosim.physics` (atmosphere, cable,
equilibria), :mod:`cosim.planning` (paths, flatness inverse, limits, planner), :mod:`cosim.flight`
(JSBSim towplane and autopilot), :mod:`cosim.coupling` (hosts, run plans, the coupling loop) and
:mod:`cosim.app` (scenarios, jobs, CLI). The names below are the ones a Python user needs::

    import cosim

    scenario = cosim.load_scenario("paper_orbit", ["cable.links=20"])
    [eq] = cosim.solve_orbit(scenario.cable_model(), 35.0, 178.25, 2500.0)
    plan = cosim.plan_scenario(cosim.load_scenario("fig8_band_limited_transition"))
    result, flown = cosim.run_scenario(scenario)

Without a scenario file, plan a drogue path with :func:`cosim.make_plan` (typed objects: the path,
the cable model, the limits, the window) and fly it with :func:`cosim.fly` on a
:class:`cosim.FlightSetup`; :func:`cosim.register` adds a path kind to the run-plan registry.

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
    # drogue paths (the flat output) and planning from typed objects
    "DroguePath": "cosim.planning.paths",
    "Circle": "cosim.planning.paths",
    "CircleTransition": "cosim.planning.paths",
    "equilibrium_transition": "cosim.planning.paths",
    "make_blend": "cosim.planning.paths",
    "Limits": "cosim.planning.limits",
    "invert": "cosim.planning.flatness",
    "replay": "cosim.planning.replay",
    "Plan": "cosim.planning.plan",
    "make_plan": "cosim.planning.plan",
    "plan_window": "cosim.planning.plan",
    "plan_scenario": "cosim.app.plan_job",
    # flying: the set-up, the run plans and their registry, the coupling
    "EnvironmentConfig": "cosim.coupling.settings",
    "TowplaneConfig": "cosim.coupling.settings",
    "SimulationConfig": "cosim.coupling.settings",
    "FlightSetup": "cosim.coupling.settings",
    "RunPlan": "cosim.coupling.run_plan",
    "StartState": "cosim.coupling.run_plan",
    "OrbitPlan": "cosim.coupling.orbit_run",
    "PathPlan": "cosim.coupling.path_run",
    "PLAN_KINDS": "cosim.coupling.plan_kinds",
    "register": "cosim.coupling.plan_kinds",
    "make_run_plan": "cosim.coupling.plan_kinds",
    "Host": "cosim.coupling.hosts",
    "PrescribedHost": "cosim.coupling.hosts",
    "TrajectoryHost": "cosim.coupling.hosts",
    "CoSimulation": "cosim.coupling.loop",
    "RunResult": "cosim.coupling.loop",
    "build_simulation": "cosim.coupling.build",
    "fly": "cosim.coupling.build",
    "run_scenario": "cosim.app.run_job",
    "run_job": "cosim.app.run_job",
    # sweeps
    "load_sweep": "cosim.app.sweep_job",
    "sweep_job": "cosim.app.sweep_job",
    "METRICS": "cosim.app.metrics_table",
    # errors
    "InputError": "cosim.errors",
    "InfeasibleError": "cosim.errors",
}

#: Names whose module-level name differs from the public one.
_ALIASES = {"plan_scenario": "make_plan"}

__all__ = sorted(_PUBLIC)


def __getattr__(name: str) -> Any:
    """Load a public name from its module on first use (PEP 562)."""
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'cosim' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), _ALIASES.get(name, name))
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
