"""Drogue paths one after another in time (:class:`PathSequence`)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from cosim.planning.paths.drogue_path import DroguePath


class PathSequence(DroguePath):
    """Segments joined in time: `paths[i]` is used on [switch_times[i-1], switch_times[i]).

    The caller is responsible for continuity at the switches (see :meth:`jumps`); transitions
    built from matching circles are continuous to all orders.
    """

    def __init__(self, paths: Sequence[DroguePath], switch_times_s: Sequence[float]):
        if len(switch_times_s) != len(paths) - 1:
            raise ValueError("need one switch time fewer than paths")
        if np.any(np.diff(switch_times_s) <= 0):
            raise ValueError("switch times must increase")
        self.paths = list(paths)
        self.switch_times_s = np.asarray(switch_times_s, float)
        self.is_analytic = all(p.is_analytic for p in self.paths)
        self.period_s = None
        self.center_m = np.asarray(self.paths[0].center_m, float)
        self.t_start_s = self.paths[0].t_start_s
        self.t_end_s = self.paths[-1].t_end_s

    def _pieces(self, t):
        idx = np.searchsorted(self.switch_times_s, t, side="right")
        return [(i, idx == i) for i in range(len(self.paths)) if np.any(idx == i)]

    def derivative(self, t, order):
        """The drogue position's time derivative of `order`, ENU (k, 3)."""
        t = np.atleast_1d(np.asarray(t, float))
        out = np.empty(t.shape + (3,))
        for i, sel in self._pieces(t):
            out[sel] = self.paths[i].derivative(t[sel], order)
        return out

    def frame_phase(self, t, order=0):
        """The reference frame's phase or its derivative of `order`."""
        t = np.atleast_1d(np.asarray(t, float))
        out = np.empty(t.shape)
        for i, sel in self._pieces(t):
            out[sel] = self.paths[i].frame_phase(t[sel], order)
        return out

    def jumps(self, max_order: int = 4) -> np.ndarray:
        """Largest jump |left - right| of derivatives 0..max_order at each switch, (switches, orders)."""
        out = np.zeros((len(self.switch_times_s), max_order + 1))
        for k, ts in enumerate(self.switch_times_s):
            t = np.array([ts])
            for m in range(max_order + 1):
                left = self.paths[k].derivative(t, m)
                right = self.paths[k + 1].derivative(t, m)
                out[k, m] = float(np.max(np.abs(left - right)))
        return out

    def to_dict(self):
        """The path's parameters as a JSON-ready dict."""
        return {
            "kind": "sequence",
            "switch_times_s": self.switch_times_s.tolist(),
            "segments": [p.to_dict() for p in self.paths],
        }
