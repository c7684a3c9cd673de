"""The flatness inverse's default settings."""

from __future__ import annotations

#: Default fraction of a link's cut-off frequency kept by the low-pass.
CUTOFF_FRACTION = 0.7
#: Default padding of non-periodic windows [s].
PADDING_S = 120.0
#: Relative tolerance of the tension fixed point.
NEWTON_TOLERANCE = 1e-13
#: A drogue request that moves more than this when band-limited is reported [m].
BAND_TOLERANCE_M = 1e-3
#: Values beyond this are taken as a diverged inverse (the causal scheme at small steps) [m].
DIVERGENCE_LIMIT_M = 1e7
