"""The physics layer: atmosphere and wind, the lumped-mass cable, relative equilibria.

Nothing here imports JSBSim, python-control or the scenario objects: the cable model is usable
and testable on its own, as MoorDyn is beside OpenFAST.
"""

#: The sub-modules (imported on use: ``from cosim.physics import *`` loads them all).
__all__ = [
    "atmosphere",
    "cable",
    "dual_source",
    "equilibrium",
    "storage",
]
