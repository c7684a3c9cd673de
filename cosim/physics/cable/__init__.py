"""The lumped-mass inextensible cable (docs/architecture.md section 4).

- :mod:`.parameters`: the line and the drogue;
- :mod:`.forces`: the one force law (link drag, drogue drag, weight) and its tangent derivative;
- :mod:`.stepping`: the cable's fastest rates and the one stable sub-step rule;
- :mod:`.kernels`: the O(n) tension solve, RK4 and the host sub-step, compiled with numba or run
  as plain Python;
- :mod:`.model`: :class:`CableModel`, with the MoorDyn-style ``init``/``step`` host coupling and
  the prescribed-motion driver.
"""

from cosim.physics.cable.model import (
    CableHistory,
    CableModel,
    CableStep,
    SlackEvent,
    straight_hanging_state,
)
from cosim.physics.cable.parameters import CableParameters, DrogueParameters
from cosim.physics.cable.stepping import RK4_STABILITY_FRACTION, substeps

__all__ = [
    "RK4_STABILITY_FRACTION",
    "CableHistory",
    "CableModel",
    "CableParameters",
    "CableStep",
    "DrogueParameters",
    "SlackEvent",
    "straight_hanging_state",
    "substeps",
]
