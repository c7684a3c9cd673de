"""How far a lumped equilibrium is from the continuum: n against 2n links, and Richardson's estimate.

The lumped equilibrium converges to the continuum at order p in 1/n: first with the paper's
lumping (each link's mass and drag at its lower node), second with the split one (half at each
end; :mod:`cosim.physics.cable.lumping`). With the answer q_n at n links and q_2n at 2n, the
Richardson extrapolation is q_inf = (2^p q_2n - q_n) / (2^p - 1) and the error of q_n is
estimated as |q_n - q_inf| (:func:`richardson`): 2 |q_2n - q_n| at first order, 4/3 of it at second.
"""

from __future__ import annotations

import math
from dataclasses import replace

from cosim.physics.cable import CableModel
from cosim.physics.equilibrium.solution import RelativeEquilibrium


def refined_model(model: CableModel, factor: int = 2) -> CableModel:
    """The same cable, drogue, air and gravity with `factor` times as many links."""
    cable = replace(model.cable, links=factor * model.cable.links)
    return CableModel(cable, model.drogue, model.atmosphere, model.wind, gravity=model.gravity)


def richardson(coarse: float, fine: float, order: float = 1.0, ratio: float = 2.0) -> tuple[float, float]:
    """Richardson extrapolation from a coarse and a fine answer.

    Parameters
    ----------
    coarse, fine : float
        The answer at n and at `ratio` n links.
    order : float
        Order of convergence in 1/n.
    ratio : float
        Refinement ratio.

    Returns
    -------
    extrapolated : float
        (ratio^p fine - coarse) / (ratio^p - 1).
    error : float
        Estimated error of `coarse`, |coarse - extrapolated|.
    """
    k = ratio**order
    extrapolated = (k * fine - coarse) / (k - 1.0)
    return extrapolated, abs(coarse - extrapolated)


def same_side(a: RelativeEquilibrium, b: RelativeEquilibrium) -> bool:
    """True when the two drogues are on the same side of the axis relative to their tow points."""
    return math.cos(a.phase_lead_rad - b.phase_lead_rad) > 0.0


def match_refined(
    coarse: list[RelativeEquilibrium], fine: list[RelativeEquilibrium]
) -> list[RelativeEquilibrium | None]:
    """For each coarse solution, its counterpart among the fine ones (None when there is none).

    Solutions are paired in order of drogue radius among those on the same side of the axis, when
    both sides have as many; otherwise each coarse solution takes the nearest fine one on its side
    that no other took.
    """
    out: list[RelativeEquilibrium | None] = [None] * len(coarse)
    for side in (True, False):
        cs = [i for i, c in enumerate(coarse) if (math.cos(c.phase_lead_rad) > 0) == side]
        fs = [f for f in fine if (math.cos(f.phase_lead_rad) > 0) == side]
        cs.sort(key=lambda i: coarse[i].drogue_radius_m)
        fs.sort(key=lambda f: f.drogue_radius_m)
        if len(cs) == len(fs):
            for i, f in zip(cs, fs, strict=True):
                out[i] = f
            continue
        free = list(fs)
        for i in cs:
            if not free:
                break
            best = min(free, key=lambda f, i=i: abs(f.drogue_radius_m - coarse[i].drogue_radius_m))
            out[i] = best
            free.remove(best)
    return out
