"""The physics layer: atmosphere and wind, the lumped-mass cable, relative equilibria.

Nothing here imports JSBSim, python-control or the scenario objects: the cable model is usable
and testable on its own, as MoorDyn is beside OpenFAST.
"""
