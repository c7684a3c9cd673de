"""``cosim run --plan DIR``: fly the plan folder of an earlier ``cosim plan`` instead of planning again.

The "command" is the folder (:func:`cosim.coupling.path_run.read_plan_folder`).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from cosim.coupling.path_run import PathPlan, read_plan_folder
from cosim.coupling.settings import FlightSetup

__all__ = ["plan"]


def plan(
    command: Path, setup: FlightSetup, *, strict: bool = False, log: Callable[[str], None] | None = None
) -> PathPlan:
    """The plan folder `command`, checked against the set-up's cable."""
    return read_plan_folder(setup, Path(command), strict=strict)
