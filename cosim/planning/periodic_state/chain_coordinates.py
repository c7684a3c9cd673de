"""Exact chain coordinates of the cable state: link directions, the lengths held by construction."""

from __future__ import annotations

import numpy as np


class ChainCoordinates:
    """Minimal coordinates of the inextensible chain near a reference shape.

    Link j's unit tangent (up the cable) is ``u_j = normalise(r_j + (alpha_j e1_j + beta_j e2_j)/l)``
    with r_j the reference tangent and e1_j, e2_j a fixed orthonormal pair perpendicular to it;
    the relative velocity of its ends is ``v_{j-1} - v_j = P_j (a_j e1_j + b_j e2_j)`` with P_j
    the projector perpendicular to u_j. The length constraints hold exactly, so the fit never
    moves along the stiff (Baumgarte-damped) constraint directions, and the chain hangs from the
    tow point wherever the orbit puts it. Coordinates are in metres (alpha, beta) and m/s (a, b).

    Parameters
    ----------
    top_m : numpy.ndarray, shape (3,)
        Reference tow point.
    positions_m : numpy.ndarray, shape (n, 3)
        Reference nodes 1..n.
    link_length_m : float
    """

    def __init__(self, top_m: np.ndarray, positions_m: np.ndarray, link_length_m: float):
        chain = np.vstack([np.asarray(top_m, float)[None, :], np.asarray(positions_m, float)])
        d = chain[:-1] - chain[1:]
        self.reference = d / np.linalg.norm(d, axis=1)[:, None]
        helper = np.where(np.abs(self.reference[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
        e1 = np.cross(helper, self.reference)
        self.e1 = e1 / np.linalg.norm(e1, axis=1)[:, None]
        self.e2 = np.cross(self.reference, self.e1)
        self.l = float(link_length_m)

    def to_state(self, top_p, top_v, yq, yv):
        """Node positions and velocities (B, n, 3) from tow states (B, 3) and coordinates (B, n, 2)."""
        u = self.reference + (yq[..., :1] * self.e1 + yq[..., 1:] * self.e2) / self.l
        u /= np.linalg.norm(u, axis=-1, keepdims=True)
        w = yv[..., :1] * self.e1 + yv[..., 1:] * self.e2
        w -= np.sum(w * u, axis=-1, keepdims=True) * u
        q = top_p[:, None, :] - self.l * np.cumsum(u, axis=1)
        v = top_v[:, None, :] - np.cumsum(w, axis=1)
        return q, v

    def from_state(self, top_p, top_v, q, v):
        """Coordinates (n, 2), (n, 2) of a cable state (its links' directions and relative velocities)."""
        chain = np.vstack([top_p[None, :], q])
        vel = np.vstack([top_v[None, :], v])
        d = chain[:-1] - chain[1:]
        u = d / np.linalg.norm(d, axis=1)[:, None]
        scale = self.l / np.sum(u * self.reference, axis=1)
        yq = np.stack([scale * np.sum(u * self.e1, axis=1), scale * np.sum(u * self.e2, axis=1)], axis=1)
        w = vel[:-1] - vel[1:]
        w -= np.sum(w * u, axis=1)[:, None] * u
        p1 = self.e1 - np.sum(self.e1 * u, axis=1)[:, None] * u
        p2 = self.e2 - np.sum(self.e2 * u, axis=1)[:, None] * u
        g11, g12, g22 = np.sum(p1 * p1, 1), np.sum(p1 * p2, 1), np.sum(p2 * p2, 1)
        r1, r2 = np.sum(p1 * w, 1), np.sum(p2 * w, 1)
        det = g11 * g22 - g12 * g12
        yv = np.stack([(g22 * r1 - g12 * r2) / det, (g11 * r2 - g12 * r1) / det], axis=1)
        return yq, yv
