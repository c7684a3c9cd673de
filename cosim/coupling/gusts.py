"""The turbulence a coupled flight meets: one frozen field sampled at the tow point and along the cable.

:class:`GustSampler` samples a :class:`cosim.physics.turbulence.TurbulenceField` before every host
step: at the tow point (the hitch) every step, and at the cable's nodes every
:data:`NODE_INTERVAL_S`. The tow point's gust goes to the host (JSBSim's wind properties, on top
of the steady wind at its altitude) and to the cable (the part of link 1 that the tow point
carries), so the towplane and the top of the cable meet the same air; the nodes' gusts go to the
cable kernels' gust inputs (:meth:`cosim.physics.cable.CableModel.set_node_gusts`) and are held
until the next node sample.

**Costs.** The tow point sums every mode of the field (a few hundred cosines, tens of µs a
frame). A node stands for a whole link, so the nodes sum only the modes longer than two links
(the others average out over a link), and are sampled at 5 Hz: over 0.2 s a node moves through
the air at most about 8 m (the top of the cable at the towplane's airspeed), against a shortest
wavelength of two links (225 m at 20 links): a phase change of at most 0.2 rad of the shortest
mode, and far less where the energy is (kilometre wavelengths). Between node
samples the kernels' own cost is unchanged (a held array read in the force law).
"""

from __future__ import annotations

import numpy as np

from cosim.physics.cable import CableModel
from cosim.physics.turbulence import TurbulenceField

__all__ = ["NODE_INTERVAL_S", "GustSampler"]

#: How often the nodes' gusts are sampled [s].
NODE_INTERVAL_S = 0.2


class GustSampler:
    """One turbulence field sampled for a host and a cable (module docstring).

    Parameters
    ----------
    field : TurbulenceField
    cable : CableModel
    dt_s : float
        The host step [s].
    node_interval_s : float
        How often the nodes are sampled [s] (rounded to whole host steps).
    node_min_wavelength_m : float, optional
        The shortest wavelength the nodes are given [m]; default two links (0: every mode, as
        the tow point).

    Attributes
    ----------
    tow_gust_m_s : numpy.ndarray (3,)
        The gust at the tow point sampled last (ENU) [m/s]: what the host and the cable's top meet.
    node_mode_count : int
        How many of the field's modes the nodes sum (those longer than two links).
    """

    def __init__(
        self,
        field: TurbulenceField,
        cable: CableModel,
        dt_s: float,
        node_interval_s: float = NODE_INTERVAL_S,
        node_min_wavelength_m: float | None = None,
    ) -> None:
        self.field = field
        self.cable = cable
        self.node_every = max(1, int(round(node_interval_s / dt_s)))
        shortest = 2.0 * cable.link_length_m if node_min_wavelength_m is None else node_min_wavelength_m
        self.node_mode_count = field.mode_count if shortest <= 0.0 else field.modes_longer_than(shortest)
        self.tow_gust_m_s = np.zeros(3)
        self._point = np.zeros((1, 3))
        self._out = np.zeros((1, 3))
        self._nodes = np.zeros((cable.links, 3))
        self._frames = 0

    def update(self, tow_position_m: np.ndarray, time_s: float) -> np.ndarray:
        """Sample before the step that starts at `time_s` with the tow point at `tow_position_m`.

        Writes the tow point's gust into the cable and, every :attr:`node_every` calls, the
        nodes' gusts at their current positions; returns :attr:`tow_gust_m_s`.
        """
        point, out, field = self._point, self._out, self.field
        point[0, 0], point[0, 1], point[0, 2] = tow_position_m[0], tow_position_m[1], tow_position_m[2]
        field.sample_into(point, time_s, out)
        g = self.tow_gust_m_s
        g[0], g[1], g[2] = out[0, 0], out[0, 1], out[0, 2]
        self.cable.set_tow_point_gust(g[0], g[1], g[2])
        if self._frames % self.node_every == 0:
            field.sample_into(self.cable.positions_m, time_s, self._nodes, self.node_mode_count)
            self.cable.set_node_gusts(self._nodes)
        self._frames += 1
        return g
