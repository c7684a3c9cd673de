"""Resource checks before any work: the memory and the step counts that a job asks for.

A scenario that is valid key by key can still ask for more than a machine has: a plan on a fine
grid holds several arrays of (samples, n + 1, 3) numbers, a long run logs a row per output step
and a cable shape per shape step. :func:`check_resources` estimates both before anything is
computed and refuses (:class:`cosim.errors.InputError`, exit code 2) a job that would need more
than :func:`memory_budget_bytes` or more than :data:`MAX_HOST_STEPS` host steps, naming the keys
that set the size.

The plan's estimate counts :data:`PLAN_ARRAYS` arrays of (padded samples, n + 1, 3) float64; the
measured peak of ``cosim plan`` is 7.5 to 9 such arrays (paper orbit at plan_dt_s = 0.01 and
0.005 s, the band-limited transition at 0.05 and 0.01 s: resident memory against samples).
"""

from __future__ import annotations

import math
import os

import numpy as np

from cosim.app.scenario import Scenario
from cosim.coupling.plan_kinds import flies_flatness_plan, plan_method
from cosim.errors import InputError
from cosim.physics.cable.stepping import link_cutoff_rad_s, substeps
from cosim.planning.flatness import PADDING_S
from cosim.planning.plan import MAX_PLAN_SAMPLES, MAX_REPLAY_LINK_STEPS

#: Arrays of (padded samples, n + 1, 3) float64 that a plan holds at its peak (module docstring).
PLAN_ARRAYS = 12
#: Bytes per time-series row (29 float64 columns) and the overhead of one stored cable shape.
ROW_BYTES = 29 * 8
SHAPE_OVERHEAD_BYTES = 200
#: Most host steps a run may take (at about 50 us a step, some 14 hours).
MAX_HOST_STEPS = 1_000_000_000
#: Fraction of the machine's physical memory that one job may ask for.
MEMORY_FRACTION = 0.5
#: Most RK4 steps times links of a run's cable: about 0.6 us each (12 us per step at 20 links,
#: README), so some fifty minutes.
MAX_RUN_LINK_STEPS = 5.0e9
#: Most RK4 steps times links of a wind-orbit optimisation's Jacobians (:func:`optimiser_link_steps`).
#: Measured with the limit checks around them, about 6 us each (the shipped wind orbit: 12 SLSQP
#: iterations in 23 s), so some fifty minutes; the shipped scenario's estimate is 3.5e7.
MAX_OPTIMISER_LINK_STEPS = 5.0e8

_GIB = 1024.0**3


def memory_budget_bytes() -> float:
    """The memory one job may use: :data:`MEMORY_FRACTION` of the machine's physical memory [bytes]."""
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # not a POSIX system: assume 8 GiB
        total = 8 * _GIB
    return MEMORY_FRACTION * float(total)


def plan_samples(scenario: Scenario) -> float:
    """Samples of the plan's grid: whole periods of a circle; a transition's window and its padding."""
    sim = scenario.simulation
    period = getattr(scenario.path, "drogue_period_s", None)
    if period:  # a drogue circle's plan is rounded up to whole periods, not padded
        window = max(1, math.ceil(sim.duration_s / period - 1e-9)) * period
    else:
        window = sim.duration_s + 2.0 * PADDING_S
    return window / sim.plan_dt_s


def plan_memory_bytes(scenario: Scenario) -> float:
    """Estimated peak memory of the flatness plan of `scenario` [bytes] (module docstring)."""
    return PLAN_ARRAYS * plan_samples(scenario) * (scenario.cable.links + 1) * 3 * 8.0


def run_memory_bytes(scenario: Scenario) -> float:
    """Estimated memory of a run's log: its time-series rows and cable shapes [bytes]."""
    sim = scenario.simulation
    rows = sim.duration_s / sim.output_dt_s + 2
    shapes = sim.duration_s / sim.shape_dt_s + 2
    shape_bytes = (scenario.cable.links + 1) * 3 * 8.0 + SHAPE_OVERHEAD_BYTES
    return rows * ROW_BYTES + shapes * shape_bytes


def hanging_rate_rad_s(scenario: Scenario) -> float:
    """The cable's fastest rate hanging at rest: the largest cut-off 2 sqrt(tau/(m l)) [rad/s].

    Each link carries at least the weight below it in any steady orbit, so this rate is a lower
    bound of the rate that sets the RK4 sub-steps of a plan's replay and of a run.
    """
    model = scenario.cable_model()
    masses = np.asarray(model.masses_kg, float)
    tension = model.gravity * np.cumsum(masses[::-1])[::-1]  # link j carries nodes j..n
    return float(np.max(link_cutoff_rad_s(tension, masses, model.link_length_m)))


def optimiser_link_steps(scenario: Scenario) -> float:
    """RK4 steps times links that a wind-orbit optimisation may take (0 for a path that optimises nothing).

    Each SLSQP iteration costs at least one Jacobian: a batch of one-period forward runs, one per
    Fourier coefficient (3 (2K + 1)) and per state coordinate (4n + 1 with the drogue's), each of
    ``samples_per_period`` steps and their stable sub-steps, over n links.
    """
    command = scenario.path
    if not all(hasattr(command, k) for k in ("harmonics", "samples_per_period", "iterations")):
        return 0.0
    tp = scenario.towplane
    period = getattr(command, "period_s", None) or 2.0 * math.pi * tp.orbit_radius_m / tp.airspeed_m_s
    links = scenario.cable.links
    dt = period / command.samples_per_period
    runs = 3 * (2 * command.harmonics + 1) + 4 * links + 1
    steps = command.samples_per_period * substeps(dt, hanging_rate_rad_s(scenario))
    return float(command.iterations) * runs * steps * links


def _stiffness_line(scenario: Scenario, steps: float, what: str, limit: float) -> str:
    where = scenario.origin("cable.length_m", "cable.links", "drogue.mass_kg", "cable.linear_density_kg_m")
    return (
        f"{where}: the cable (cable.length_m = {scenario.cable.length_m:g} m in cable.links = "
        f"{scenario.cable.links}) is so stiff ({hanging_rate_rad_s(scenario):.3g} rad/s hanging at rest) "
        f"that {what} would take {steps:.3g} RK4 steps of {scenario.cable.links} links, "
        f"more than {limit:.0e} link-steps"
    )


def check_resources(scenario: Scenario, command: str) -> None:
    """Refuse a job whose memory or step count is beyond this machine (module docstring).

    When ``cable.links = "auto"`` chose n, the refusal names ``cable.tolerance``, which asked for it.

    Parameters
    ----------
    scenario : Scenario
    command : {"equilibrium", "plan", "run"}

    Raises
    ------
    InputError
        One line with the estimate, the limit and the keys that set the size.
    """
    try:
        _check_resources(scenario, command)
    except InputError as exc:
        chosen = scenario.discretisation
        if chosen is None or chosen.setting != "auto":
            raise
        raise InputError(
            f"{scenario.origin('cable.tolerance', 'cable.links')}: cable.tolerance = {chosen.tolerance:g} "
            f'asks for {chosen.links} links (cable.links = "auto"), beyond this job\'s bounds: {exc}'
        ) from None


def _check_resources(scenario: Scenario, command: str) -> None:
    sim = scenario.simulation
    budget = memory_budget_bytes()
    links = scenario.cable.links
    kind = scenario.path.kind
    if command == "plan":
        flatness = plan_method(kind, scenario.path, scenario.setup) == "flatness"
    else:
        flatness = command == "run" and flies_flatness_plan(kind)
    if flatness:
        samples = plan_samples(scenario)
        if samples > MAX_PLAN_SAMPLES:
            where = scenario.origin("simulation.plan_dt_s", "simulation.duration_s", "path.period_s")
            raise InputError(
                f"{where}: the plan would have {samples:.3g} samples (simulation.duration_s = "
                f"{sim.duration_s:g} s, whole drogue periods for a circle, at simulation.plan_dt_s = "
                f"{sim.plan_dt_s:g} s), more than {MAX_PLAN_SAMPLES:.0e}"
            )
        need = plan_memory_bytes(scenario)
        if need > budget:
            where = scenario.origin("simulation.plan_dt_s", "simulation.duration_s", "cable.links")
            raise InputError(
                f"{where}: the plan of simulation.duration_s = {sim.duration_s:g} s at "
                f"simulation.plan_dt_s = {sim.plan_dt_s:g} s with cable.links = {links} needs about "
                f"{_size(need)} of memory, more than the {_size(budget)} allowed (half of this machine's)"
            )
        replay = samples * substeps(sim.plan_dt_s, hanging_rate_rad_s(scenario))
        if replay * links > MAX_REPLAY_LINK_STEPS:
            raise InputError(_stiffness_line(scenario, replay, "replaying the plan", MAX_REPLAY_LINK_STEPS))
    if command in ("plan", "run"):
        cost = optimiser_link_steps(scenario)
        if cost > MAX_OPTIMISER_LINK_STEPS:
            keys = ("path.harmonics", "path.samples_per_period", "path.iterations", "cable.links")
            p = scenario.path
            raise InputError(
                f"{scenario.origin(*keys)}: the wind-orbit optimisation of path.harmonics = {p.harmonics}, "
                f"path.samples_per_period = {p.samples_per_period} and path.iterations = {p.iterations} "
                f"(cable.links = {scenario.cable.links}) may take {cost:.3g} RK4 link-steps, more than "
                f"{MAX_OPTIMISER_LINK_STEPS:.0e} (hours of work)"
            )
    if command == "run":
        steps = sim.duration_s / sim.dt_s
        if steps > MAX_HOST_STEPS:
            raise InputError(
                f"{scenario.origin('simulation.duration_s', 'simulation.dt_s')}: "
                f"simulation.duration_s = {sim.duration_s:g} s at simulation.dt_s = "
                f"{sim.dt_s:g} s is {steps:.3g} host steps, more than {MAX_HOST_STEPS:.0e}"
            )
        need = run_memory_bytes(scenario)
        if need > budget:
            where = scenario.origin(
                "simulation.duration_s", "simulation.output_dt_s", "simulation.shape_dt_s", "cable.links"
            )
            raise InputError(
                f"{where}: the run log of simulation.duration_s = {sim.duration_s:g} s "
                f"(simulation.output_dt_s = {sim.output_dt_s:g} s, "
                f"simulation.shape_dt_s = {sim.shape_dt_s:g} s, "
                f"cable.links = {links}) needs about {_size(need)} of memory, "
                f"more than the {_size(budget)} allowed"
            )
        cable_steps = steps * substeps(sim.dt_s, hanging_rate_rad_s(scenario))
        if cable_steps * links > MAX_RUN_LINK_STEPS:
            raise InputError(_stiffness_line(scenario, cable_steps, "the run", MAX_RUN_LINK_STEPS))


def _size(nbytes: float) -> str:
    if nbytes >= _GIB:
        return f"{nbytes / _GIB:.3g} GiB"
    return f"{nbytes / 1024.0**2:.3g} MiB" if math.isfinite(nbytes) else "unbounded"
