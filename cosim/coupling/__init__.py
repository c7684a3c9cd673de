"""The coupling layer: hosts (JSBSim, prescribed motion, a planned trajectory), the loop, the run log.

At every host step the loop passes the tow point's state to :meth:`CableModel.step` and the cable's
force back to the host (docs/architecture.md section 3).
"""

#: The sub-modules (imported on use: ``from cosim.coupling import *`` loads them all).
__all__ = [
    "build",
    "compare",
    "frame_kernel",
    "hosts",
    "loop",
    "metrics",
    "orbit_run",
    "path_run",
    "periodic_run",
    "plan_kinds",
    "run_plan",
    "runlog",
    "settings",
    "status",
]
