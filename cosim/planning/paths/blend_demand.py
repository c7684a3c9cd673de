"""What a transition's blend asks of the cable: its rates and its spectrum against a cut-off."""

from __future__ import annotations

import math

import numpy as np

from cosim.planning.paths.blends import Blend


def blend_demand(
    blend: Blend,
    duration_s: float,
    amplitude: float = 1.0,
    *,
    max_order: int = 12,
    cutoff_rad_s: float | None = None,
    samples: int = 8192,
) -> dict:
    """What a blend asks for: peak time derivatives and spectral content above a cut-off.

    Parameters
    ----------
    blend : Blend
    duration_s : float
        Blend duration [s].
    amplitude : float
        Size of the step (e.g. the radius change) [m].
    max_order : int
        Highest derivative order reported.
    cutoff_rad_s : float, optional
        Report the fraction of the step's rate spectrum |F[b'](omega)| above this frequency
        (e.g. the cable's cut-off frequency near the drogue).
    samples : int
        Samples of the numerical spectrum (over 8 durations).

    Returns
    -------
    dict
        ``peak_derivative`` list of max |d^k/dt^k (amplitude b)| for k = 1..max_order (inf where
        the derivative does not exist: beyond the blend's smoothness it contains delta functions);
        ``spectrum_above_cutoff``: max over omega > cutoff of |F[b'](omega)| relative to its
        value at 0; ``smoothness``.
    """
    s = np.linspace(-0.5, 1.5, 4001)
    peaks = []
    for k in range(1, max_order + 1):
        if k > blend.smoothness + 1:
            peaks.append(math.inf)
        else:
            peaks.append(float(amplitude * np.max(np.abs(blend.value(s, k))) / duration_s**k))
    out = {"blend": blend.to_dict(), "smoothness": blend.smoothness, "peak_derivative": peaks}
    if cutoff_rad_s is not None:
        span = 8.0 * duration_s
        t = np.linspace(-3.5 * duration_s, 4.5 * duration_s, samples, endpoint=False)
        rate = blend.value((t) / duration_s, 1) / duration_s
        spec = np.abs(np.fft.rfft(rate)) * (span / samples)
        w = 2.0 * math.pi * np.fft.rfftfreq(samples, span / samples)
        above = spec[w > cutoff_rad_s]
        out["spectrum_above_cutoff"] = float(above.max() / spec[0]) if above.size else 0.0
        out["cutoff_rad_s"] = cutoff_rad_s
    return out
