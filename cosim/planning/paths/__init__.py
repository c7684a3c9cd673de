"""Drogue reference paths: the flat output of the towed cable, with analytic time derivatives.

A path gives the drogue position q_n(t) in ENU and its time derivatives of any order
(:meth:`DroguePath.derivative`). Analytic paths (circles, transitions between circles and their
compositions) give exact derivatives; a path from samples gives those of its interpolant.

Every path also defines a *reference rotating frame*: a phase phi(t) about the vertical axis
through a centre, with its derivatives (:meth:`DroguePath.frame_phase`). In that frame a circle
is a constant and a transition between circles is a smooth step with flat ends; the flatness
inverse (:mod:`cosim.planning.flatness`) differentiates its histories there.

Transitions blend radius, angular rate and altitude together with a :class:`Blend` b(s), a
smooth step from 0 (s <= 0) to 1 (s >= 1). The phase is the integral of the blended angular rate,
so it is continuous with all its derivatives wherever the blend is. Blends offered:

- :class:`ErfBlend`: a Gaussian-smoothed step, band-limited (Gaussian spectrum);
- :class:`SmoothstepBlend`: the C^k polynomial ("smoothstep") of degree 2k + 1;
- :class:`ExpBlend`: the C-infinity blend built from exp(-1/s), compactly supported;
- :class:`CosineBlend`: the paper's C^1 blend (1 - cos(pi s))/2, kept to show its failure.

Modules: the :mod:`~cosim.planning.paths.blends`, the path interface
(:mod:`~cosim.planning.paths.drogue_path`), :mod:`~cosim.planning.paths.circles` and transitions,
the :mod:`~cosim.planning.paths.sequence`, the :mod:`~cosim.planning.paths.sampled` path, the
relative :mod:`~cosim.planning.paths.equilibria`' circles and the
:mod:`~cosim.planning.paths.blend_demand` report.
"""

from __future__ import annotations

from cosim.planning.paths.blend_demand import blend_demand
from cosim.planning.paths.blends import (
    BLENDS,
    Blend,
    CosineBlend,
    ErfBlend,
    ExpBlend,
    SmoothstepBlend,
    make_blend,
)
from cosim.planning.paths.circles import Circle, CircleTransition
from cosim.planning.paths.drogue_path import DroguePath
from cosim.planning.paths.equilibria import (
    equilibrium_at_airspeed,
    equilibrium_circle,
    equilibrium_transition,
)
from cosim.planning.paths.sampled import SampledPath
from cosim.planning.paths.sequence import PathSequence

__all__ = [
    "BLENDS",
    "Blend",
    "Circle",
    "CircleTransition",
    "CosineBlend",
    "DroguePath",
    "ErfBlend",
    "ExpBlend",
    "PathSequence",
    "SampledPath",
    "SmoothstepBlend",
    "blend_demand",
    "equilibrium_at_airspeed",
    "equilibrium_circle",
    "equilibrium_transition",
    "make_blend",
]
