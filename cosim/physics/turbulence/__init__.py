"""Atmospheric turbulence: MIL-F-8785C / MIL-HDBK-1797 scales, von Karman and Dryden models, a frozen field.

- :mod:`.scales`: intensities and length scales by severity and altitude;
- :mod:`.spectra`: the models' spectra and correlation functions (the analytic reference);
- :mod:`.field`: :class:`TurbulenceSpec` (what a scenario asks for) and :class:`TurbulenceField`
  (one seeded frozen field carried by the mean wind, sampled at any points and times).
"""

from cosim.physics.turbulence.field import MIN_WAVELENGTH_M, TurbulenceField, TurbulenceSpec, sample_points
from cosim.physics.turbulence.scales import SEVERITIES, TURBULENCE_MODELS, TurbulenceScales, mil_scales

__all__ = [
    "MIN_WAVELENGTH_M",
    "SEVERITIES",
    "TURBULENCE_MODELS",
    "TurbulenceField",
    "TurbulenceScales",
    "TurbulenceSpec",
    "mil_scales",
    "sample_points",
]
