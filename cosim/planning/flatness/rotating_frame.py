"""The path's rotating reference frame, in which circles are constants and transitions smooth steps."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class _Frame:
    """Rotating reference frame: phase about the vertical axis through `center` and its rates."""

    phi: np.ndarray
    dphi: np.ndarray
    ddphi: np.ndarray
    center: np.ndarray

    def to_rotating(self, x: np.ndarray, *, translate: bool) -> np.ndarray:
        c, s = np.cos(self.phi), np.sin(self.phi)
        dx = x[:, 0] - (self.center[0] if translate else 0.0)
        dy = x[:, 1] - (self.center[1] if translate else 0.0)
        return np.stack([c * dx + s * dy, -s * dx + c * dy, x[:, 2]], axis=1)

    def to_inertial(self, xi, dxi, ddxi, *, translate: bool):
        """Inertial value, velocity and acceleration from rotating-frame ones (xi = R^T x)."""
        w, dw = self.dphi[:, None], self.ddphi[:, None]

        def J(v):  # z x v in the plane
            return np.stack([-v[:, 1], v[:, 0]], axis=1)

        h0 = xi[:, :2]
        h1 = dxi[:, :2] + w * J(h0)
        h2 = ddxi[:, :2] + 2.0 * w * J(dxi[:, :2]) + dw * J(h0) - w * w * h0
        c, s = np.cos(self.phi)[:, None], np.sin(self.phi)[:, None]

        def rot(h):
            return np.concatenate([c * h[:, :1] - s * h[:, 1:], s * h[:, :1] + c * h[:, 1:]], axis=1)

        out = []
        for h, zc in ((h0, xi[:, 2:]), (h1, dxi[:, 2:]), (h2, ddxi[:, 2:])):
            out.append(np.concatenate([rot(h), zc], axis=1))
        if translate:
            out[0][:, :2] += self.center
        return out
