"""How a link's mass and drag are lumped onto nodes (docs/architecture.md section 4).

- ``"paper"`` (Murray 1996): node j carries all of link j's mass and drag, the drag evaluated
  with node j's air-relative velocity and link j's tangent. First order in 1/n.
- ``"split"`` (as MoorDyn lumps a segment): half of link j at node j-1 and half at node j, each
  half's drag with that node's air-relative velocity and link j's tangent. The half of link 1 at
  the tow point is carried by the towplane, as part of the tow force. Second order in 1/n.

Both are one rule, the share s of each link carried by its lower node (1 or 1/2): node j carries
s of link j and 1 - s of link j + 1, the tow point 1 - s of link 1.
"""

from __future__ import annotations

import numpy as np

#: The lumpings, and the share of each link's mass and drag on its lower node.
LOWER_SHARE = {"split": 0.5, "paper": 1.0}
#: Order of convergence to the continuum in 1/n.
CONVERGENCE_ORDER = {"split": 2, "paper": 1}
#: The lumpings by name.
LUMPINGS = tuple(LOWER_SHARE)


def check_lumping(lumping: str, key: str = "cable.lumping") -> str:
    """`lumping` if it is one of :data:`LUMPINGS`, else a ValueError naming `key`."""
    if lumping not in LOWER_SHARE:
        raise ValueError(f"{key} must be one of {', '.join(repr(x) for x in LUMPINGS)}, not {lumping!r}")
    return lumping


def node_masses_kg(link_mass_kg: float, links: int, drogue_mass_kg: float, lumping: str) -> np.ndarray:
    """The masses of nodes 1..n [kg]: mu l each (s + (1 - s) of two links), s mu l + the drogue at node n."""
    masses = np.full(links, float(link_mass_kg))
    masses[-1] = LOWER_SHARE[lumping] * link_mass_kg + drogue_mass_kg
    return masses


def tow_point_mass_kg(link_mass_kg: float, lumping: str) -> float:
    """The part of link 1's mass carried by the tow point, (1 - s) mu l [kg]."""
    return (1.0 - LOWER_SHARE[lumping]) * link_mass_kg
