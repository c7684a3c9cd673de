"""Ground speed along a track at a held airspeed in a steady wind: the one formula.

With the unit tangent t of the track and the wind w, the ground speed s along t whose
air-relative speed is V solves ``|s t - w| = V``: ``s = w.t + sqrt(V^2 - |w|^2 + (w.t)^2)``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["ground_speed"]


def ground_speed(
    airspeed_m_s: float | np.ndarray, along_m_s: float | np.ndarray, wind_speed2: float | np.ndarray
) -> float | np.ndarray:
    """The ground speed along a track at airspeed V in a wind (module docstring).

    Parameters
    ----------
    airspeed_m_s : float or array
        V [m/s].
    along_m_s : float or array
        w.t, the wind's component along the track [m/s].
    wind_speed2 : float or array
        |w|^2 [m^2/s^2].

    Returns
    -------
    float or array
        s [m/s]; NaN where the wind is too fast for the airspeed (V^2 - |w|^2 + (w.t)^2 < 0).
    """
    with np.errstate(invalid="ignore"):
        return along_m_s + np.sqrt(airspeed_m_s**2 - wind_speed2 + along_m_s * along_m_s)
