"""The periodic steady state of the cable under a periodic tow-point path (prescribed motion).

A towplane that repeats its path every T seconds (a circle flown at a constant angular rate, an
airspeed-held circle in wind, an optimised wind orbit) drives the cable towards a periodic
response: the state X0 whose forward run over one period returns to itself, X(T) = X0. Wind
transients decay slowly (about 0.6 per revolution, docs/architecture.md section 5), so a run started from
the calm equilibrium is still drifting after twenty revolutions; a run started from X0 is
periodic from its first revolution.

The path
    a truncated Fourier series of the tow point over one period, :class:`FourierOrbit` (exact
    position, velocity and acceleration; any smooth periodic path to the accuracy of its
    harmonics, :meth:`FourierOrbit.from_samples`).

The forward model
    :class:`PeriodicForwardModel`: the RK4 of :meth:`cosim.physics.cable.CableModel.simulate` (same
    compiled kernels, stage times and sub-step rule) driven by the series' exact motion, batched
    in one compiled call, recording the drogue and the force of the cable on the tow point.

The periodic state
    :class:`PeriodMap` maps a cable state, in exact chain coordinates (:class:`ChainCoordinates`:
    the length constraints hold by construction), to the state one period later, with the
    forward-difference Jacobians of that map and of the recorded drogue and tow force with respect
    to the state and to the orbit's coefficients. :func:`periodic_steady_state` spins the cable
    up under the path and solves X(T) = X0 by chord Newton on that Jacobian. The same map
    serves the forward-model fit of a drogue record (:mod:`cosim.planning.periodic_fit`) and the
    wind-orbit optimiser (:mod:`cosim.planning.wind_orbit`), which eliminate the periodic state
    from their Jacobians: ``d response / d c = D_c - D_x (P_x - I)^-1 P_c``.

Modules: :mod:`~cosim.planning.periodic_state.fourier_orbit`,
:mod:`~cosim.planning.periodic_state.forward_model`,
:mod:`~cosim.planning.periodic_state.chain_coordinates`,
:mod:`~cosim.planning.periodic_state.period_map` and
:mod:`~cosim.planning.periodic_state.steady_state`.
"""

from __future__ import annotations

from cosim.planning.periodic_state.chain_coordinates import ChainCoordinates
from cosim.planning.periodic_state.forward_model import ForwardRun, PeriodicForwardModel
from cosim.planning.periodic_state.fourier_orbit import FourierOrbit, fourier_basis
from cosim.planning.periodic_state.period_map import FD_STEP_M, MapJacobian, PeriodMap, PeriodRun
from cosim.planning.periodic_state.steady_state import PeriodicState, periodic_steady_state

__all__ = [
    "FD_STEP_M",
    "ChainCoordinates",
    "ForwardRun",
    "FourierOrbit",
    "MapJacobian",
    "PeriodMap",
    "PeriodRun",
    "PeriodicForwardModel",
    "PeriodicState",
    "fourier_basis",
    "periodic_steady_state",
]
