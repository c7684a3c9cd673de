"""What the wind-orbit optimiser returns (:class:`WindOrbit`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cosim.planning.limits import Limits, LimitsReport
from cosim.planning.periodic_state import (
    FourierOrbit,
    PeriodicState,
)
from cosim.planning.wind_orbit.readings import circle_deviation, polar_reading


@dataclass
class WindOrbit:
    """Result of :func:`optimise_wind_orbit`.

    Attributes
    ----------
    orbit : FourierOrbit
        The optimised tow-point path.
    state : PeriodicState
        The cable's periodic response to it (the optimiser's grid).
    start_state : PeriodicState
        The response to the starting (plain) orbit.
    objective : str
    limits : Limits
    report : LimitsReport
        Every limit on the fine grid (one period at T / ``fine_steps``, tow force of a forward
        run at that step from the periodic state).
    fine_drogue_m : numpy.ndarray
        The drogue on the fine grid.
    active_limits : list of str
        Checks whose worst margin is within the active tolerance of the bound.
    success : bool
        SLSQP converged and the fine-grid check holds.
    message : str
    iterations, jacobians, forward_runs : int
        SLSQP iterations, full Jacobians (one batch of nc + 4n + 1 one-period runs each) and
        one-period forward runs in all.
    wall_time_s : float
    history : list of dict
        Per SLSQP iteration: excursion, circle deviation, worst scaled margin.
    """

    orbit: FourierOrbit
    state: PeriodicState
    start_state: PeriodicState
    objective: str
    limits: Limits
    report: LimitsReport
    fine_drogue_m: np.ndarray
    active_limits: list[str]
    success: bool
    message: str
    iterations: int
    jacobians: int
    forward_runs: int
    wall_time_s: float
    history: list[dict[str, float]] = field(default_factory=list)

    @property
    def excursion_m(self) -> float:
        """The drogue's peak-to-peak altitude on the fine grid [m]."""
        return float(np.ptp(self.fine_drogue_m[:, 2]))

    @property
    def start_excursion_m(self) -> float:
        """The same for the starting orbit (the optimiser's grid) [m]."""
        return self.start_state.drogue_excursion_m

    @property
    def reduction(self) -> float:
        """1 - excursion / starting excursion."""
        return 1.0 - self.excursion_m / self.start_excursion_m

    @property
    def feasible(self) -> bool:
        """Every limit holds on the fine grid and the cable stays taut."""
        return bool(self.report.feasible and self.state.min_tension_N > 0)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready facts (the orbit's coefficients included)."""
        checks = {}
        for name, c in self.report.checks.items():
            checks[name] = {
                "limit": float(c.limit) if np.ndim(c.limit) == 0 else None,
                "worst_value": c.worst_value,
                "worst_time_s": c.worst_time_s,
                "worst_margin": c.worst_margin,
                "ok": c.ok,
                "active": name in self.active_limits,
            }
        return {
            "objective": self.objective,
            "success": self.success,
            "feasible": self.feasible,
            "message": self.message,
            "excursion_m": self.excursion_m,
            "start_excursion_m": self.start_excursion_m,
            "reduction": self.reduction,
            **circle_deviation(self.fine_drogue_m),
            "start_circle_deviation_rms_m": circle_deviation(self.start_state.drogue_m)[
                "circle_deviation_rms_m"
            ],
            "active_limits": self.active_limits,
            "limits": checks,
            "min_tension_N": self.state.min_tension_N,
            "polar": polar_reading(self.orbit),
            "orbit": self.orbit.to_dict(),
            "periodic_state": self.state.to_dict(),
            "iterations": self.iterations,
            "jacobians": self.jacobians,
            "forward_runs": self.forward_runs,
            "wall_time_s": self.wall_time_s,
        }
