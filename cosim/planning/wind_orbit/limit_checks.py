"""The towplane limits of a wind orbit: the scaled margins, and the independent check on a fine grid."""

from __future__ import annotations

import numpy as np

from cosim.physics.cable import CableModel
from cosim.planning.limits import Limits, LimitsReport, TowplaneModel, check_limits
from cosim.planning.periodic_state import (
    FourierOrbit,
    PeriodicForwardModel,
    PeriodicState,
)
from cosim.planning.planner import MARGIN_SCALES


def limit_margins(report: LimitsReport, names: tuple[str, ...]) -> np.ndarray:
    """The scaled margins (:data:`cosim.planning.planner.MARGIN_SCALES`) of the named checks, concatenated."""
    rows = [report.checks[name].margin / MARGIN_SCALES.get(name, 1.0) for name in names]
    out = np.concatenate(rows)
    return np.where(np.isfinite(out), out, -1e6)


def _check_names(limits: Limits) -> list[str]:
    """The :func:`check_limits` checks that `limits` switches on, in the report's order."""
    names = []
    pairs = (
        ("bank_deg", limits.max_bank_rad),
        ("airspeed_min_m_s", limits.min_airspeed_m_s),
        ("airspeed_max_m_s", limits.max_airspeed_m_s),
        ("load_factor", limits.max_load_factor),
        ("lift_coefficient", limits.max_lift_coefficient),
        ("longitudinal_acceleration_m_s2", limits.max_longitudinal_acceleration_m_s2),
        ("climb_rate_m_s", limits.max_climb_rate_m_s),
        ("thrust_N", 0.0),
        ("thrust_min_N", limits.min_thrust),
    )
    for name, value in pairs:
        if value is not None:
            names.append(name)
    return names


def fine_check(
    model: CableModel,
    orbit: FourierOrbit,
    state: PeriodicState,
    limits: Limits,
    steps_per_period: int,
    *,
    aircraft: TowplaneModel | None = None,
) -> tuple[LimitsReport, np.ndarray]:
    """Every limit along one period of `orbit` on a fine grid, with the tow force of a forward run.

    The run starts from the periodic state and records the tow force and the drogue at
    T / `steps_per_period` (which is also its RK4 step before the stability rule), so the check
    shares neither the optimiser's grid nor its step. Returns the report and the drogue.
    """
    dt = orbit.period_s / steps_per_period
    forward = PeriodicForwardModel(model, dt, steps_per_period, orbit.omega_rad_s)
    run = forward.run(state.positions_m, state.velocities_m_s, orbit.coefficients_m)
    t = orbit.t0_s + dt * np.arange(steps_per_period)
    p, v, a = orbit(t)
    report = check_limits(
        t, p, v, a, run.tow_force_N, limits=limits, wind=model.wind, atmosphere=model.atmosphere,
        aircraft=aircraft, gravity=model.gravity, periodic=True,
    )  # fmt: skip
    return report, run.drogue_m
