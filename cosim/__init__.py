"""cosim: towed-cable co-simulation.

A lumped-mass cable integrator, relative-equilibrium solvers, a flatness-based
planner and a JSBSim towplane coupled to the cable at every step.

All quantities are SI, in one flat-earth ENU frame (x east, y north, z up) whose
origin lies on the ground below the orbit centre.
"""

__version__ = "0.1.0"
