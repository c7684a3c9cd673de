"""The flatness inverse: drogue path -> every node's motion, the link tensions and the towplane path.

The lumped cable of :mod:`cosim.physics.cable` is differentially flat with the drogue position as flat
output (Murray 1996). With T_j = tau_j t_j the tension force of link j (t_j its unit tangent,
pointing up the cable), Newton's law at node j reads::

    T_j = m_j a_j + T_{j+1} - f_j(q_j, v_j, t_j),     T_{n+1} = 0,
    q_{j-1} = q_j + l t_j,

where f_j is the node's weight, the drag of link j (which depends on t_j = T_j/|T_j|: a small
fixed point, solved by Newton's method) and, at the drogue, the drogue's drag.

The algorithm (docs/architecture.md section 5) works on whole, padded time histories, one level at a time:

1. the drogue's position, velocity and acceleration come from the path (analytic derivatives);
2. at level j the tension T_j is solved for all times at once;
3. the tangent history t_j(t) is differentiated twice with a zero-phase spectral method in the
   path's rotating reference frame (where circles are constants and transitions are smooth steps
   with flat ends), with a low-pass tied to the link's cut-off frequency
   omega_c,j = 2 sqrt(tau_j / (m_j l)): content above ``cutoff_fraction * omega_c,j`` is removed
   (a raised-cosine roll-off from half that frequency), because the inverse chain amplifies it
   exponentially;
4. q_{j-1} = q_j + l t_j, v_{j-1} = v_j + l dt_j/dt, a_{j-1} = a_j + l d2t_j/dt2.

Periodic paths sampled over whole periods use the FFT directly; other paths are padded with
their own steady orbits (``padding_s`` before and after) and differentiated by the cosine
transform (even extension), and the padding is discarded. ``method="causal"`` is the paper's
scheme (backward differences of each node's position history), kept to reproduce its failure.

:func:`closed_form_inverse` is the paper's drag-free closed form (its equations 4 and 5).

Modules: :mod:`~cosim.planning.flatness.inverse` (:func:`invert`), its time
:mod:`~cosim.planning.flatness.grid`, the force law over histories
(:mod:`~cosim.planning.flatness.forces`), the :mod:`~cosim.planning.flatness.spectral` tools, the
:mod:`~cosim.planning.flatness.rotating_frame`, each level's :mod:`~cosim.planning.flatness.lowpass`,
the :mod:`~cosim.planning.flatness.results`, the :mod:`~cosim.planning.flatness.hermite` interpolant,
the :mod:`~cosim.planning.flatness.closed_form` and the :mod:`~cosim.planning.flatness.defaults`.
"""

from __future__ import annotations

from cosim.planning.flatness.closed_form import closed_form_coefficients, closed_form_inverse
from cosim.planning.flatness.defaults import (
    BAND_TOLERANCE_M,
    CUTOFF_FRACTION,
    DIVERGENCE_LIMIT_M,
    NEWTON_TOLERANCE,
    PADDING_S,
)
from cosim.planning.flatness.forces import below_link_drag, node_external_forces
from cosim.planning.flatness.hermite import HermiteTrajectory
from cosim.planning.flatness.inverse import invert
from cosim.planning.flatness.lowpass import cutoff_frequencies
from cosim.planning.flatness.results import CableViolation, FeasibilityReport, FlatnessTrajectory
from cosim.planning.flatness.spectral import SpectralDifferentiator

__all__ = [
    "BAND_TOLERANCE_M",
    "CUTOFF_FRACTION",
    "DIVERGENCE_LIMIT_M",
    "NEWTON_TOLERANCE",
    "PADDING_S",
    "FeasibilityReport",
    "FlatnessTrajectory",
    "HermiteTrajectory",
    "SpectralDifferentiator",
    "CableViolation",
    "closed_form_coefficients",
    "closed_form_inverse",
    "cutoff_frequencies",
    "invert",
    "below_link_drag",
    "node_external_forces",
]
