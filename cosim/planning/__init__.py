"""The planning layer: drogue paths and blends, the flatness inverse, replay, towplane limits, the planner."""

#: The sub-modules (imported on use: ``from cosim.planning import *`` loads them all).
__all__ = [
    "circle_fit",
    "commands",
    "engine_limits",
    "flatness",
    "fourier_wind_plan",
    "ground_speed",
    "limits",
    "orbit_limits",
    "paths",
    "periodic_fit",
    "periodic_plan",
    "periodic_state",
    "plan",
    "planned_path",
    "planner",
    "replay",
    "wind_orbit",
    "wind_orbit_plan",
]
