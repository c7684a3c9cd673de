"""Each level's low-pass frequency, tied to its link's cut-off frequency 2 sqrt(tau / (m l))."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cosim.physics.cable import CableModel
from cosim.physics.cable.stepping import link_cutoff_rad_s
from cosim.planning.flatness.spectral import SpectralDifferentiator


@dataclass
class _LowPass:
    """How each level's low-pass frequency is chosen (see :func:`_cutoff`)."""

    fraction: float
    fixed_rad_s: float | None
    link_mass_kg: float
    link_length_m: float
    spectral: SpectralDifferentiator

    def frequency(self, tension_N: np.ndarray) -> float:
        """Low-pass frequency [rad/s] of a level with this tension history over the output window."""
        return _cutoff(
            tension_N, self.link_mass_kg, self.link_length_m, self.fraction, self.spectral, self.fixed_rad_s
        )


def _cutoff(
    tau: np.ndarray,
    mass: float,
    l: float,
    fraction: float,
    spectral: SpectralDifferentiator,
    fixed: float | None = None,
) -> float:
    """Low-pass frequency of a level: `fraction` of 2 sqrt(tau_low/(m l)), below 0.8 Nyquist.

    `tau` is the level's tension over the output window (the padding is not used).
    """
    if fixed is not None:
        return min(fixed, 0.8 * spectral.nyquist_rad_s)
    # a robust low tension: the 10th percentile, but not below a quarter of the median (where a
    # link goes slack the plan is infeasible anyway and is reported as such)
    tau_ref = max(float(np.percentile(tau, 10.0)), 0.25 * float(np.median(np.abs(tau))), 1e-9)
    return min(fraction * float(link_cutoff_rad_s(tau_ref, mass, l)), 0.8 * spectral.nyquist_rad_s)


def cutoff_frequencies(model: CableModel, tensions_N: np.ndarray) -> np.ndarray:
    """The links' cut-off frequencies 2 sqrt(tau_j/(m_j l)) [rad/s] for tensions (n,)."""
    return link_cutoff_rad_s(np.maximum(tensions_N, 0.0), model.masses_kg, model.link_length_m)
