"""Relative equilibria of the towed cable: a cable turning rigidly with its circling tow point.

- :mod:`.solution`: :class:`RelativeEquilibrium` and the drogue-altitude solve shared by both models;
- :mod:`.lumped`: the lumped model (the cable's own force kernel), from the drogue up;
- :mod:`.continuum`: the continuum arclength ODE (Skop and Choo);
- :mod:`.orbit`: every equilibrium of a towplane orbit, and the orbit for a drogue circle;
- :mod:`.stability`: eigenvalues in the rotating frame.
"""

from cosim.physics.equilibrium.continuum import continuum_from_drogue
from cosim.physics.equilibrium.lumped import lumped_from_drogue
from cosim.physics.equilibrium.orbit import nearest_orbit_solution, orbit_for_drogue, solve_orbit
from cosim.physics.equilibrium.solution import RelativeEquilibrium
from cosim.physics.equilibrium.stability import (
    constraint_jacobian,
    is_stable,
    lumped_stability,
    rotating_frame_accelerations,
)

__all__ = [
    "RelativeEquilibrium",
    "constraint_jacobian",
    "continuum_from_drogue",
    "is_stable",
    "lumped_from_drogue",
    "lumped_stability",
    "nearest_orbit_solution",
    "orbit_for_drogue",
    "rotating_frame_accelerations",
    "solve_orbit",
]
