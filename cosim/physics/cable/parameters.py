"""Physical parameters of the cable line and of the drogue, validated on construction."""

from __future__ import annotations

import math
from dataclasses import dataclass

from cosim.physics.cable.lumping import LOWER_SHARE, check_lumping


@dataclass(frozen=True)
class CableParameters:
    """Physical description of the cable line.

    Parameters
    ----------
    length_m : float
        Unstretched length L [m].
    links : int
        Number of lumped links n (node count below the tow point).
    linear_density_kg_m : float
        Mass per unit length mu [kg/m].
    diameter_m : float
        Line diameter d [m].
    drag_normal : float
        Normal drag coefficient C_n.
    drag_tangential : float
        Tangential (skin-friction) drag coefficient C_t.
    lumping : {"split", "paper"}
        How each link's mass and drag are lumped onto the nodes (:mod:`cosim.physics.cable.lumping`):
        half at each end (second order in 1/n), or all at the lower node as in the paper (first order).
    """

    length_m: float = 2250.0
    links: int = 20
    linear_density_kg_m: float = 0.0095
    diameter_m: float = 0.0023
    drag_normal: float = 1.2
    drag_tangential: float = 0.01
    lumping: str = "split"

    def __post_init__(self) -> None:
        _require_positive("cable.length_m", self.length_m)
        if int(self.links) != self.links or self.links < 1:
            raise ValueError(f"cable.links must be an integer >= 1, not {self.links!r}")
        _require_positive("cable.linear_density_kg_m", self.linear_density_kg_m)
        _require_non_negative("cable.diameter_m", self.diameter_m)
        _require_non_negative("cable.drag_normal", self.drag_normal)
        _require_non_negative("cable.drag_tangential", self.drag_tangential)
        check_lumping(self.lumping)

    @property
    def link_length_m(self) -> float:
        """Length of one link, L/n [m]."""
        return self.length_m / self.links

    @property
    def link_mass_kg(self) -> float:
        """Mass of one link, mu L/n [kg]."""
        return self.linear_density_kg_m * self.link_length_m

    @property
    def lower_share(self) -> float:
        """The share of each link's mass and drag carried by its lower node (1 paper, 1/2 split)."""
        return LOWER_SHARE[self.lumping]


@dataclass(frozen=True)
class DrogueParameters:
    """The body on the end of the cable, modelled as a sphere.

    Parameters
    ----------
    mass_kg : float
        Drogue mass [kg].
    diameter_m : float
        Sphere diameter D [m]; the drag reference area is pi D^2 / 4.
    drag_coefficient : float
        Drag coefficient C_D.
    """

    mass_kg: float = 5.0
    diameter_m: float = 0.35
    drag_coefficient: float = 1.0

    def __post_init__(self) -> None:
        _require_non_negative("drogue.mass_kg", self.mass_kg)
        _require_non_negative("drogue.diameter_m", self.diameter_m)
        _require_non_negative("drogue.drag_coefficient", self.drag_coefficient)

    @property
    def drag_area_m2(self) -> float:
        """C_D times the frontal area pi D^2/4 [m^2]."""
        return self.drag_coefficient * math.pi * self.diameter_m**2 / 4.0


def _require_positive(key: str, value: float) -> None:
    if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
        raise ValueError(f"{key} must be a positive number, not {value!r}")


def _require_non_negative(key: str, value: float) -> None:
    if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
        raise ValueError(f"{key} must be a non-negative number, not {value!r}")
