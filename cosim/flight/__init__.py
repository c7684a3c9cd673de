"""The flight layer: everything that touches JSBSim, the towplane model's wrapper, its trim and autopilot."""
