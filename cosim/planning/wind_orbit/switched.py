"""An orbit that switches from one periodic path to another (:class:`SwitchedOrbit`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from cosim.planning.periodic_state import (
    FourierOrbit,
)


@dataclass(frozen=True)
class SwitchedOrbit:
    """One periodic path, then another, blended over ``[start_s, start_s + duration_s]`` (paper Fig. 6).

    ``p(t) = (1 - b) p_before(t) + b p_after(t)`` with the blend b((t - start) / duration) and
    its exact derivatives, so velocity and acceleration stay continuous (as smooth as the blend).

    Parameters
    ----------
    before, after : FourierOrbit
        The two paths (same period, so that they stay in phase).
    start_s, duration_s : float
        The blend's start and length [s].
    blend : cosim.planning.paths.Blend
        Its shape (0 before, 1 after).
    """

    before: FourierOrbit
    after: FourierOrbit
    start_s: float
    duration_s: float
    blend: Any

    def __call__(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity, acceleration at times `t` (k,), each (k, 3)."""
        t = np.atleast_1d(np.asarray(t, float))
        p0, v0, a0 = self.before(t)
        p1, v1, a1 = self.after(t)
        s = (t - self.start_s) / self.duration_s
        b = self.blend.value(s, 0)[:, None]
        db = self.blend.value(s, 1)[:, None] / self.duration_s
        ddb = self.blend.value(s, 2)[:, None] / self.duration_s**2
        dp, dv = p1 - p0, v1 - v0
        return (
            p0 + b * dp,
            v0 + b * dv + db * dp,
            a0 + b * (a1 - a0) + 2.0 * db * dv + ddb * dp,
        )
