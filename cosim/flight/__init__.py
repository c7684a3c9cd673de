"""The flight layer: everything that touches JSBSim, the towplane model's wrapper, its trim and autopilot."""

#: The sub-modules (imported on use: ``from cosim.flight import *`` loads them all).
__all__ = [
    "autopilot",
    "autopilot_design",
    "autopilot_law",
    "controls",
    "design_cache",
    "design_point",
    "frames",
    "hitch",
    "kinematics",
    "linearization",
    "towplane",
    "trim",
]
