"""Turbulence intensities and length scales after MIL-F-8785C / MIL-HDBK-1797.

Three altitude bands, as in the specifications (altitude h above the ground):

- **low altitude**, h below 1000 ft (304.8 m): sigma_w = 0.1 W20 with W20 the wind at 20 ft
  (15, 30 and 45 knots for light, moderate and severe), sigma_u = sigma_v =
  sigma_w / (0.177 + 0.000823 h)^0.4, L_w = h and L_u = L_v = h / (0.177 + 0.000823 h)^1.2
  (h in ft); the same scales for the Dryden and the von Karman forms;
- **medium to high altitude**, h above 2000 ft (609.6 m): isotropic, sigma from the
  probability-of-exceedance chart (light 1e-2, moderate 1e-3, severe 1e-5), L = 2500 ft
  (von Karman) or 1750 ft (Dryden);
- between the two, sigma and L interpolated linearly in altitude between their values at 1000 ft
  and at 2000 ft.

Everything returned is SI; the specifications' feet and knots are converted here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["SEVERITIES", "TURBULENCE_MODELS", "TurbulenceScales", "mil_scales"]

#: ``[environment.turbulence] model``.
TURBULENCE_MODELS = ("none", "von_karman", "dryden")
#: ``[environment.turbulence] severity``.
SEVERITIES = ("light", "moderate", "severe")

_FT = 0.3048
_KNOT = 0.514444
_LOW_FT = 1000.0
_HIGH_FT = 2000.0
#: W20, the wind speed at 20 ft of the low-altitude forms [knots].
_W20_KNOTS = {"light": 15.0, "moderate": 30.0, "severe": 45.0}
#: Length scale above 2000 ft [ft].
_HIGH_L_FT = {"von_karman": 2500.0, "dryden": 1750.0}
#: The probability-of-exceedance chart of MIL-F-8785C (Figure 7): altitude [ft] and sigma [ft/s]
#: at exceedance probabilities 1e-2 (light), 1e-3 (moderate) and 1e-5 (severe).
_CHART_ALTITUDE_FT = (2000.0, 3750.0, 7500.0, 15000.0, 25000.0, 35000.0, 45000.0, 55000.0, 65000.0,
                      75000.0, 80000.0)  # fmt: skip
_CHART_SIGMA_FT_S = {
    "light": (6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0),
    "moderate": (9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0.0, 0.0, 0.0),
    "severe": (17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1),
}
#: Below this height the low-altitude forms are held (their length scale L_w = h vanishes at the ground).
_FLOOR_FT = 10.0


@dataclass(frozen=True)
class TurbulenceScales:
    """Intensities [m/s] and length scales [m] of the horizontal (u, v) and vertical (w) components."""

    sigma_horizontal_m_s: float
    sigma_vertical_m_s: float
    length_horizontal_m: float
    length_vertical_m: float

    @property
    def isotropic(self) -> bool:
        """True when the horizontal and vertical components share intensity and length scale."""
        return (self.sigma_horizontal_m_s == self.sigma_vertical_m_s
                and self.length_horizontal_m == self.length_vertical_m)  # fmt: skip


def _low(severity: str, h_ft: float) -> tuple[float, float, float, float]:
    """(sigma_u, sigma_w [ft/s], L_u, L_w [ft]) of the low-altitude forms at `h_ft`."""
    h = max(h_ft, _FLOOR_FT)
    sigma_w = 0.1 * _W20_KNOTS[severity] * _KNOT / _FT
    factor = 0.177 + 0.000823 * h
    return sigma_w / factor**0.4, sigma_w, h / factor**1.2, h


def _high(model: str, severity: str, h_ft: float) -> tuple[float, float]:
    """(sigma [ft/s], L [ft]) of the medium/high-altitude forms at `h_ft`."""
    sigma = float(np.interp(h_ft, _CHART_ALTITUDE_FT, _CHART_SIGMA_FT_S[severity]))
    return sigma, _HIGH_L_FT[model]


def mil_scales(model: str, severity: str, altitude_m: float) -> TurbulenceScales:
    """The MIL-F-8785C / MIL-HDBK-1797 intensities and length scales at `altitude_m` (module docstring).

    Parameters
    ----------
    model : {"von_karman", "dryden"}
    severity : {"light", "moderate", "severe"}
    altitude_m : float
        Height above the ground [m].

    Returns
    -------
    TurbulenceScales
    """
    if model not in TURBULENCE_MODELS[1:]:
        raise ValueError(f"turbulence model must be 'von_karman' or 'dryden', not {model!r}")
    if severity not in SEVERITIES:
        raise ValueError(f"severity must be one of {', '.join(SEVERITIES)}, not {severity!r}")
    h_ft = altitude_m / _FT
    if h_ft <= _LOW_FT:
        su, sw, lu, lw = _low(severity, h_ft)
    elif h_ft >= _HIGH_FT:
        s, length = _high(model, severity, h_ft)
        su = sw = s
        lu = lw = length
    else:
        f = (h_ft - _LOW_FT) / (_HIGH_FT - _LOW_FT)
        lo = _low(severity, _LOW_FT)
        s, length = _high(model, severity, _HIGH_FT)
        su, sw = lo[0] + f * (s - lo[0]), lo[1] + f * (s - lo[1])
        lu, lw = lo[2] + f * (length - lo[2]), lo[3] + f * (length - lo[3])
    return TurbulenceScales(su * _FT, sw * _FT, lu * _FT, lw * _FT)
