"""The registry of path kinds: ``[path] kind`` -> the module that plans it.

As :func:`scipy.integrate.solve_ivp` finds its method in a table of names, a run finds its plan
here: :data:`PLAN_KINDS` maps each kind to a module (or a module's dotted name, imported on first
use) with

``plan(command, setup, *, strict=False, log=None) -> RunPlan``
    The run plan of a command of this kind (:class:`cosim.coupling.run_plan.RunPlan`) for a
    :class:`cosim.coupling.settings.FlightSetup`.

and, optionally,

``drogue_path(command, setup, *, duration_s=None) -> DroguePath``
    The drogue command, for kinds that ``cosim plan`` plans by the flatness inverse;
``plan_method(command, setup) -> str``
    How ``cosim plan`` plans it: ``"flatness"`` (the default when `drogue_path` exists),
    ``"forward_fit"`` or ``"wind_orbit"``;
``FLIES_FLATNESS_PLAN : bool``
    True when ``cosim run`` flies the flatness plan of the command (its resources are the plan's);
``target_problem(command) -> str | None``
    Why the command cannot hold the drogue over ``[drogue] target_m`` (None: it can; its run plan
    then has ``on_target(target_m, setup)``). A kind without it refuses a target.

A new path kind is one module and one line: ``register("figure_eight", my_module)`` (or an entry
in :data:`PLAN_KINDS`).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from types import ModuleType
from typing import Protocol

from cosim.coupling.run_plan import RunPlan
from cosim.coupling.settings import FlightSetup
from cosim.errors import InputError

__all__ = [
    "PLAN_KINDS",
    "PlanKind",
    "flies_flatness_plan",
    "kind_module",
    "make_run_plan",
    "plan_method",
    "register",
    "target_problem",
]


class PlanKind(Protocol):
    """What a path kind's module provides (module docstring)."""

    def plan(
        self, command: object, setup: FlightSetup, *, strict: bool = False,
        log: Callable[[str], None] | None = None,
    ) -> RunPlan:  # fmt: skip
        """The run plan of `command`."""


#: path kind -> the module that plans it (a dotted name is imported on first use).
PLAN_KINDS: dict[str, str | ModuleType | PlanKind] = {
    "circle": "cosim.coupling.plan_kinds.circle",
    "orbit": "cosim.coupling.plan_kinds.orbit",
    "transition": "cosim.coupling.plan_kinds.transition",
    "equilibrium_transition": "cosim.coupling.plan_kinds.equilibrium_transition",
    "wind_orbit": "cosim.coupling.plan_kinds.wind_orbit",
    "plan_folder": "cosim.coupling.plan_kinds.plan_folder",
}


def register(kind: str, module: str | ModuleType | PlanKind) -> None:
    """Add (or replace) the module that plans `kind`."""
    PLAN_KINDS[kind] = module


def kind_module(kind: str) -> PlanKind:
    """The module that plans `kind`.

    Raises
    ------
    InputError
        For a kind that is not registered (naming the known ones).
    """
    entry = PLAN_KINDS.get(kind)
    if entry is None:
        raise InputError(f"path kind {kind!r} is not registered (known: {', '.join(sorted(PLAN_KINDS))})")
    if isinstance(entry, str):
        entry = importlib.import_module(entry)
        PLAN_KINDS[kind] = entry
    return entry


def make_run_plan(
    kind: str,
    command: object,
    setup: FlightSetup,
    *,
    strict: bool = False,
    log: Callable[[str], None] | None = None,
) -> RunPlan:
    """The run plan of a command of `kind` (its module's ``plan``), made for the planner's air.

    Every plan is made with :meth:`FlightSetup.for_planning` (the forecast wind, no turbulence);
    with ``setup.drogue_target_m`` it is then placed over the target (the plan's ``on_target``).

    Raises
    ------
    InputError
        For a target that the kind cannot place (:func:`target_problem`).
    """
    planning = setup.for_planning()
    plan = kind_module(kind).plan(command, planning, strict=strict, log=log)
    target = setup.drogue_target_m
    if target is None:
        return plan
    problem = target_problem(kind, command)
    if problem is None and not hasattr(plan, "on_target"):
        problem = f"the {kind} plan flown here ({type(plan).__name__}) cannot be moved over a target"
    if problem is not None:
        raise InputError(f"{setup.where('drogue.target_m', 'path.kind')}: drogue.target_m: {problem}")
    placed = plan.on_target(target, planning)
    if log is not None:
        log(f"drogue target: {placed.target.how}")
    if setup.feedback is None:
        return placed
    if not hasattr(placed, "with_feedback"):
        raise InputError(
            f"{setup.where('control.drogue_feedback', 'path.kind')}: control.drogue_feedback: the "
            f"{kind} plan flown here ({type(placed).__name__}) has no periodic path to move in flight"
        )
    return placed.with_feedback(setup.feedback, log)


def target_problem(kind: str, command: object) -> str | None:
    """Why a command of `kind` cannot hold the drogue over a target (None: it can; module docstring)."""
    check = getattr(kind_module(kind), "target_problem", None)
    if check is None:
        able = ", ".join(sorted(k for k in PLAN_KINDS if k != kind and _places_targets(k)))
        return f"path.kind = {kind!r} cannot place the drogue over a target (those that can: {able})"
    return check(command)


def _places_targets(kind: str) -> bool:
    return hasattr(kind_module(kind), "target_problem")


def plan_method(kind: str, command: object, setup: FlightSetup) -> str | None:
    """How ``cosim plan`` plans a command of `kind` (None: it cannot, it is not a drogue command)."""
    module = kind_module(kind)
    method = getattr(module, "plan_method", None)
    if method is not None:
        return method(command, setup.for_planning())
    return "flatness" if hasattr(module, "drogue_path") else None


def flies_flatness_plan(kind: str) -> bool:
    """True when ``cosim run`` of this kind flies a flatness plan (module docstring)."""
    return bool(getattr(kind_module(kind), "FLIES_FLATNESS_PLAN", False))
