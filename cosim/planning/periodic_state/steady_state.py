"""The periodic steady state: spin-up under the path, then chord Newton on X(T) = X0."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from cosim.physics.cable import CableModel, straight_hanging_state
from cosim.planning.periodic_state.chain_coordinates import ChainCoordinates
from cosim.planning.periodic_state.forward_model import PeriodicForwardModel
from cosim.planning.periodic_state.fourier_orbit import FourierOrbit
from cosim.planning.periodic_state.period_map import PeriodMap


@dataclass
class PeriodicState:
    """The periodic response of the cable to a periodic tow-point path.

    Attributes
    ----------
    orbit : FourierOrbit
        The tow-point path.
    time_s : numpy.ndarray, shape (N,)
        Sample times over one period from ``orbit.t0_s``.
    positions_m, velocities_m_s : numpy.ndarray, shape (n, 3)
        The periodic cable state at ``orbit.t0_s`` (nodes 1..n).
    drogue_m : numpy.ndarray, shape (N, 3)
        The drogue over the period.
    tow_force_N : numpy.ndarray, shape (N, 3)
        The force of the cable on the tow point over the period (ENU).
    min_tension_N : float
        Smallest link tension over the period.
    periodicity_error_m : float
        Largest node position change over one period from the state.
    drogue_drift_m : float
        Drogue position change over one period from the state.
    converged : bool
        The chain coordinates close to within the tolerance.
    jacobians, forward_runs, rk4_steps : int
        Cost counters (state Jacobians, one-period runs including spin-up and Jacobian columns,
        RK4 steps).
    wall_time_s : float
    """

    orbit: FourierOrbit
    time_s: np.ndarray
    positions_m: np.ndarray
    velocities_m_s: np.ndarray
    drogue_m: np.ndarray
    tow_force_N: np.ndarray
    min_tension_N: float
    periodicity_error_m: float
    drogue_drift_m: float
    converged: bool
    jacobians: int
    forward_runs: int
    rk4_steps: int
    wall_time_s: float

    @property
    def drogue_excursion_m(self) -> float:
        """Peak-to-peak drogue altitude over the period [m]."""
        return float(np.ptp(self.drogue_m[:, 2]))

    @property
    def drogue_mean_m(self) -> np.ndarray:
        """The drogue's mean position over the period (its revolution mean), shape (3,) [m]."""
        return self.drogue_m.mean(axis=0)

    def advanced(self, model: CableModel, samples: int) -> PeriodicState:
        """The same periodic motion seen from `samples` record steps later, at the same time origin.

        The path becomes ``orbit.advanced(samples dt)`` and the cable state is the forward run of
        `samples` steps from this one (the same RK4 grid, so it stays periodic); the records are
        rotated to match.
        """
        steps = self.time_s.size
        dt = self.orbit.period_s / steps
        k = int(samples) % steps
        if k == 0:
            return self
        forward = PeriodicForwardModel(model, dt, k, self.orbit.omega_rad_s)
        out = forward.run(self.positions_m, self.velocities_m_s, self.orbit.coefficients_m)
        return PeriodicState(
            orbit=self.orbit.advanced(k * dt),
            time_s=self.time_s.copy(),
            positions_m=out.final_positions_m,
            velocities_m_s=out.final_velocities_m_s,
            drogue_m=np.roll(self.drogue_m, -k, axis=0),
            tow_force_N=np.roll(self.tow_force_N, -k, axis=0),
            min_tension_N=self.min_tension_N,
            periodicity_error_m=self.periodicity_error_m,
            drogue_drift_m=self.drogue_drift_m,
            converged=self.converged,
            jacobians=self.jacobians,
            forward_runs=self.forward_runs + 1,
            rk4_steps=self.rk4_steps + forward.rk4_steps,
            wall_time_s=self.wall_time_s,
        )

    def to_dict(self) -> dict:
        """Scalar facts (JSON-ready)."""
        mean = self.drogue_mean_m
        return {
            "period_s": self.orbit.period_s,
            "harmonics": self.orbit.harmonics,
            "samples_per_period": int(self.time_s.size),
            "drogue_excursion_m": self.drogue_excursion_m,
            "drogue_mean_m": [float(x) for x in mean],
            "min_tension_N": self.min_tension_N,
            "periodicity_error_m": self.periodicity_error_m,
            "drogue_drift_m": self.drogue_drift_m,
            "converged": self.converged,
            "jacobians": self.jacobians,
            "forward_runs": self.forward_runs,
            "rk4_steps": self.rk4_steps,
            "wall_time_s": self.wall_time_s,
        }


def periodic_steady_state(
    model: CableModel,
    orbit: FourierOrbit,
    *,
    steps_per_period: int = 320,
    initial: tuple[np.ndarray, np.ndarray] | PeriodicState | None = None,
    spinup_periods: int = 6,
    tolerance_m: float = 1e-8,
    max_jacobians: int = 4,
    max_iterations: int = 15,
) -> PeriodicState:
    """The cable state at ``orbit.t0_s`` that repeats itself after one period of the path.

    Parameters
    ----------
    model : CableModel
        The cable, its atmosphere and wind.
    orbit : FourierOrbit
        The periodic tow-point path.
    steps_per_period : int
        Record samples N per period (dt = T / N, the RK4 step before the stability rule).
    initial : (positions, velocities) or PeriodicState, optional
        A cable state at ``orbit.t0_s`` to start from (e.g. the calm relative equilibrium of the
        orbit's mean circle, or the periodic state of a nearby path). Default: hanging straight
        down from the tow point, moving with it.
    spinup_periods : int
        Periods flown from the initial state before the Newton solve.
    tolerance_m : float
        Largest change of a chain coordinate over one period [m] (velocities scaled by T/2pi).
    max_jacobians : int
        State Jacobians (4n + 1 runs each) at most; a new one is computed when the chord
        iterations on the last stall.
    max_iterations : int
        Chord-Newton runs per Jacobian.

    Returns
    -------
    PeriodicState
    """
    start = time.perf_counter()
    steps = int(steps_per_period)
    dt = orbit.period_s / steps
    coef = np.ascontiguousarray(orbit.coefficients_m, dtype=float)
    p0, v0, _ = orbit(np.array([orbit.t0_s]))
    if isinstance(initial, PeriodicState):
        q, v = initial.positions_m.copy(), initial.velocities_m_s.copy()
    elif initial is None:
        q, v = straight_hanging_state(p0[0], model.cable)
        v = v + v0[0]
    else:
        q, v = (np.array(x, float) for x in initial)
    counters = []
    if spinup_periods > 0:
        spin = PeriodicForwardModel(model, dt, steps * int(spinup_periods), 2.0 * math.pi / orbit.period_s)
        out = spin.run(q, v, coef)
        q, v = out.final_positions_m, out.final_velocities_m_s
        counters.append(spin)
    chain = ChainCoordinates(p0[0], q, model.link_length_m)
    pmap = PeriodMap(model, orbit.period_s, orbit.harmonics, dt, steps, chain)
    c = coef.ravel()
    y = pmap.coordinates(c, q, v)
    jacobians, gap, run = 0, math.inf, None
    for _ in range(max_jacobians):
        jac = pmap.jacobian(c, y, coefficients=False)
        jacobians += 1
        gap, y, run, _ = pmap.periodic(
            c, y, np.linalg.inv(jac.state_y), tolerance_m=tolerance_m, max_iterations=max_iterations
        )
        if gap < tolerance_m:
            break
    counters.append(pmap.forward)
    q0, v0s = run.positions_m[0], run.velocities_m_s[0]
    end = pmap.forward.run(q0, v0s, coef)
    drogue = end.drogue_m
    return PeriodicState(
        orbit=orbit,
        time_s=orbit.t0_s + dt * np.arange(steps),
        positions_m=q0,
        velocities_m_s=v0s,
        drogue_m=drogue,
        tow_force_N=end.tow_force_N,
        min_tension_N=float(end.min_tension_N),
        periodicity_error_m=float(np.max(np.linalg.norm(end.final_positions_m - q0, axis=1))),
        drogue_drift_m=float(np.linalg.norm(end.final_positions_m[-1] - q0[-1])),
        converged=bool(gap < tolerance_m),
        jacobians=jacobians,
        forward_runs=sum(m.runs for m in counters),
        rk4_steps=sum(m.rk4_steps for m in counters),
        wall_time_s=time.perf_counter() - start,
    )
