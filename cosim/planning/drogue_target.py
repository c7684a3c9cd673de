"""The drogue over a ground target: a periodic towplane path moved so that the drogue's mean is on it.

``[drogue] target_m = [x, y]`` asks for the drogue's mean horizontal position over a revolution
to lie over the ground point (x, y) (ENU, metres east and north).

In a wind that depends on altitude only, the cable's equations do not change under a horizontal
translation: move the tow-point path by d and its periodic state moves by d (the node positions;
the velocities, the tensions and the tow force are unchanged). So the path that holds the
drogue's revolution mean over the target is the path whose periodic state is known, moved by the
target less that state's mean (:func:`place_on_target`). The moved path's state is then flown
through one period of the forward cable model from the moved cable state, so that the predicted
mean reported is that of a forward run of the moved path (and its periodicity error says the moved
state is periodic under it), not the shift echoed back. In calm air the drogue's circle is
concentric with the towplane's, so the orbit's centre is the target itself.

A target is two finite numbers, each within :data:`MAX_TARGET_M` of the origin: the frame is a
flat-earth tangent plane (docs/architecture.md section 4), and 10 km from its origin the
ellipsoid is already 7.9 m below it (d^2 / 2 R_earth). The shift itself is always within the
towplane's reach: it moves the whole path and changes none of its speeds or turns.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from cosim.physics.cable import CableModel
from cosim.planning.periodic_plan import PeriodicPlan
from cosim.planning.periodic_state import PeriodicState
from cosim.planning.periodic_state.forward_model import PeriodicForwardModel

__all__ = ["MAX_TARGET_M", "TargetPlacement", "moved_state", "place_on_target"]

#: Largest distance of a target from the frame's origin, per axis [m] (module docstring).
MAX_TARGET_M = 1.0e4


@dataclass(frozen=True)
class TargetPlacement:
    """Where a plan puts the drogue against its target.

    Attributes
    ----------
    target_m : tuple of float
        The ground target (x, y) [m].
    predicted_mean_m : numpy.ndarray, shape (3,)
        The drogue's revolution mean predicted for the path flown (prescribed motion) [m].
    unshifted_mean_m : numpy.ndarray, shape (3,)
        The same before the path was moved (equal to the prediction in calm air) [m].
    shift_m : tuple of float
        How far the path was moved (x, y) [m] (zero when the path was built about the target).
    period_s : float
        The path's period: one revolution, over which the flown means are taken.
    how : str
        One line: how the path was placed.
    """

    target_m: tuple[float, float]
    predicted_mean_m: np.ndarray
    unshifted_mean_m: np.ndarray
    shift_m: tuple[float, float]
    period_s: float
    how: str

    @property
    def predicted_to_target_m(self) -> float:
        """Horizontal distance of the predicted revolution mean from the target [m]."""
        return float(math.hypot(*(self.predicted_mean_m[:2] - np.asarray(self.target_m))))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready facts."""
        return {
            "target_m": [float(x) for x in self.target_m],
            "predicted_mean_m": [float(x) for x in self.predicted_mean_m],
            "predicted_to_target_m": self.predicted_to_target_m,
            "unshifted_mean_m": [float(x) for x in self.unshifted_mean_m],
            "shift_m": [float(x) for x in self.shift_m],
            "period_s": float(self.period_s),
            "how": self.how,
        }


def moved_state(state: PeriodicState, offset_m: np.ndarray, model: CableModel) -> PeriodicState:
    """The periodic state of `state`'s path moved horizontally by `offset_m`, by one forward period.

    The moved path (:meth:`FourierOrbit.shifted`) is flown for one period from the moved cable
    state; the drogue, the tow force, the least tension and the periodicity error are that run's.

    Parameters
    ----------
    state : PeriodicState
    offset_m : array_like, shape (2,) or (3,)
        The move [m]; a vertical part must be zero (the wind varies with altitude).
    model : CableModel
        The cable in the wind of `state`.
    """
    d = np.zeros(3)
    d[: len(offset_m)] = np.asarray(offset_m, float)
    if d[2] != 0.0:
        raise ValueError("a periodic state moves only horizontally (the wind varies with altitude)")
    orbit = state.orbit.shifted(d)
    steps = state.time_s.size
    forward = PeriodicForwardModel(model, orbit.period_s / steps, steps, orbit.omega_rad_s)
    q0 = state.positions_m + d
    out = forward.run(q0, state.velocities_m_s, np.ascontiguousarray(orbit.coefficients_m, float))
    return replace(
        state,
        orbit=orbit,
        positions_m=q0,
        drogue_m=out.drogue_m,
        tow_force_N=out.tow_force_N,
        min_tension_N=float(out.min_tension_N),
        periodicity_error_m=float(np.max(np.linalg.norm(out.final_positions_m - q0, axis=1))),
        drogue_drift_m=float(np.linalg.norm(out.final_positions_m[-1] - q0[-1])),
        forward_runs=state.forward_runs + 1,
        rk4_steps=state.rk4_steps + forward.rk4_steps,
    )


def place_on_target(
    plan: PeriodicPlan,
    target_m: tuple[float, float],
    make_model: Callable[[], CableModel],
) -> tuple[PeriodicPlan, TargetPlacement]:
    """The periodic plan moved so that the drogue's predicted revolution mean is over `target_m`.

    The path, its cable state, its circle and (for an optimised orbit) the optimum are moved by
    the target less the drogue's revolution mean of `plan` (module docstring).

    Parameters
    ----------
    plan : PeriodicPlan
        Not switched part-way (``switch_s`` None): a switched plan has two periodic states.
    target_m : (float, float)
    make_model : callable
        ``make_model()`` -> a fresh :class:`CableModel` of the cable in the planner's wind.

    Returns
    -------
    PeriodicPlan, TargetPlacement
    """
    if plan.switch_s is not None:
        raise ValueError("a switched plan has two periodic states: it cannot be placed on one target")
    before = plan.state.drogue_mean_m
    shift = np.asarray(target_m, float) - before[:2]
    state = moved_state(plan.state, shift, make_model())
    center = tuple(float(c) for c in np.asarray(plan.geometry.center_m) + shift)
    orbit = plan.wind_orbit
    if orbit is not None:  # the optimum moves with it (its plain start does not: it is not flown)
        moved = np.array([shift[0], shift[1], 0.0])
        orbit = replace(orbit, orbit=orbit.orbit.shifted(moved), state=state,
                        fine_drogue_m=orbit.fine_drogue_m + moved)  # fmt: skip
    how = (
        f"the path moved by ({shift[0]:.1f}, {shift[1]:.1f}) m, from the drogue's predicted mean "
        f"({before[0]:.1f}, {before[1]:.1f}) m to the target ({target_m[0]:g}, {target_m[1]:g}) m"
    )
    placed = replace(
        plan, motion=state.orbit, state=state, geometry=replace(plan.geometry, center_m=center),
        source=f"{plan.source}; {how}", wind_orbit=orbit,
    )  # fmt: skip
    facts = TargetPlacement(
        (float(target_m[0]), float(target_m[1])), state.drogue_mean_m, before,
        (float(shift[0]), float(shift[1])), plan.period_s, how,
    )  # fmt: skip
    return placed, facts
