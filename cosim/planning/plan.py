"""One plan pipeline: the flatness inverse of a drogue path, its replay and the limit check.

:func:`make_plan` turns a drogue path (the flat output) into a towplane path through the flatness
inverse (:func:`cosim.planning.flatness.invert`), flies that path through the forward cable model
(:func:`cosim.planning.replay.replay`: the drogue's distance from the plan is the replay error)
and checks it against the towplane's limits (:func:`cosim.planning.limits.check_limits`). It
works on typed objects only; ``cosim plan`` and the planner (:mod:`cosim.planning.planner`, which
skips the replay) both call it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from cosim.errors import InputError
from cosim.physics.cable import CableModel
from cosim.physics.cable.stepping import substeps
from cosim.planning.flatness import FlatnessTrajectory, cutoff_frequencies, invert
from cosim.planning.limits import Limits, LimitsReport, TowplaneModel, check_limits
from cosim.planning.paths import DroguePath
from cosim.planning.replay import ReplayReport, replay

__all__ = [
    "MAX_PLAN_SAMPLES", "MAX_REPLAY_LINK_STEPS", "Plan", "check_replay_cost", "make_plan", "plan_window",
    "replay_rk4_steps",
]  # fmt: skip

#: Most RK4 steps times links of a plan's replay: about 11 us each (the paper orbit's replay at
#: plan_dt_s = 0.01 s: 3.8e5 link-steps in 4.2 s), so some four minutes.
MAX_REPLAY_LINK_STEPS = 2.0e7
#: Most samples of a plan (padding included): the inverse then takes some 20 s and its replay
#: minutes. A plan folder of more samples is refused before it is read.
MAX_PLAN_SAMPLES = 1_000_000

#: A plan window: (t0, t1, dt) [s], or the sample times themselves.
Window = tuple[float, float, float] | Sequence[float] | np.ndarray


@dataclass
class Plan:
    """A computed plan: the inverse, its replay and the towplane limit check.

    Attributes
    ----------
    path : DroguePath
        The drogue command.
    trajectory : FlatnessTrajectory
        The inverse: every node's motion, the tensions and the tow-point path.
    replay : ReplayReport or None
        The forward model flying the tow-point path (None when not replayed).
    limits : LimitsReport
        The towplane path against the limits.
    equilibrium_comparison : dict or None
        Paper Figure 2's check, when made (:func:`cosim.app.plan_job.equilibrium_comparison`).
    planner : dict or None
        The planner's choice of duration, when it chose.
    """

    path: DroguePath
    trajectory: FlatnessTrajectory
    replay: ReplayReport | None
    limits: LimitsReport
    equilibrium_comparison: dict[str, object] | None = None
    planner: dict[str, object] | None = field(default=None)

    @property
    def feasible(self) -> bool:
        """The cable can follow the command and the towplane path is inside its limits."""
        return bool(self.trajectory.feasibility.feasible and self.limits.feasible)

    def facts(self) -> dict[str, object]:
        """The plan's verdict in numbers: status, replay error, deviation, airspeed and bank ranges."""
        state = self.limits.state
        bank_deg = np.degrees(state.bank_rad)
        out: dict[str, object] = {"status": "feasible" if self.feasible else "infeasible"}
        if self.replay is not None:
            out["replay_error_max_m"] = self.replay.error_max_m
            out["replay_error_rms_m"] = self.replay.error_rms_m
        out.update(
            request_deviation_max_m=self.trajectory.feasibility.request_deviation_max_m,
            airspeed_range_m_s=[float(np.min(state.airspeed_m_s)), float(np.max(state.airspeed_m_s))],
            bank_range_deg=[float(np.min(bank_deg)), float(np.max(bank_deg))],
            violated_limits=self.limits.violated,
        )
        return out

    def infeasibility_line(self) -> str:
        """One line saying why the plan is infeasible, with times and margins."""
        parts = [str(v) for v in self.trajectory.feasibility.violations[:3]]
        for name in self.limits.violated[:4]:
            c = self.limits.checks[name]
            parts.append(
                f"{name} worst {c.worst_value:.4g} (margin {c.worst_margin:.3g}) at t={c.worst_time_s:.2f} s"
            )
        return "plan infeasible: " + "; ".join(parts)


def make_plan(
    drogue_path: DroguePath,
    cable_model: CableModel,
    limits: Limits,
    window: Window,
    *,
    towplane_altitude_m: float | None = None,
    aircraft: TowplaneModel | None = None,
    replay_model: CableModel | None = None,
    replay_dt_s: float | None = None,
    before_replay: Callable[[FlatnessTrajectory], None] | None = None,
    with_replay: bool = True,
    log: Callable[[str], None] | None = None,
) -> Plan:
    """Invert, replay and limit-check a drogue path (no files written).

    Parameters
    ----------
    drogue_path : DroguePath
        The drogue command (:mod:`cosim.planning.paths`).
    cable_model : CableModel
        The cable, its air and wind (the limit check's wind, density and gravity too).
    limits : Limits
        The towplane's limits.
    window : (t0, t1, dt) or array
        The plan's times [s] (whole periods of a periodic path for the periodic inverse).
    towplane_altitude_m : float, optional
        The towplane's altitude, for the inverse's padding orbits.
    aircraft : TowplaneModel, optional
        The point-mass towplane of the limit check.
    replay_model : CableModel, optional
        A fresh model for the replay (default `cable_model`).
    replay_dt_s : float, optional
        The replay's step (default the plan's).
    before_replay : callable, optional
        ``before_replay(trajectory)`` before the replay (a cost check that may raise).
    with_replay : bool
        Replay the plan (the planner's search skips it: ``replay`` is then None).
    log : callable, optional
        Progress lines.

    Returns
    -------
    Plan
    """
    say = log or (lambda message: None)
    if isinstance(window, tuple) and len(window) == 3:
        t0, t1, dt = window
        say(f"plan: inverting {drogue_path.__class__.__name__} on {t0:g}..{t1:g} s at dt {dt:.4g} s")
        times: Window = window
    else:
        times = np.asarray(window, float)
    trajectory = invert(drogue_path, cable_model, times, towplane_altitude_m=towplane_altitude_m)
    report = None
    if before_replay is not None:
        before_replay(trajectory)
    if with_replay:
        say("plan: replaying the towplane path through the forward cable model")
        report = replay(trajectory, replay_model or cable_model, dt_s=replay_dt_s)
    check = check_limits(
        trajectory.time_s, trajectory.tow_position_m, trajectory.tow_velocity_m_s,
        trajectory.tow_acceleration_m_s2, trajectory.force_on_towplane_N, limits=limits,
        wind=cable_model.wind, atmosphere=cable_model.atmosphere, aircraft=aircraft,
        gravity=cable_model.gravity,
    )  # fmt: skip
    return Plan(drogue_path, trajectory, report, check)


def plan_window(path: DroguePath, duration_s: float, dt_s: float) -> tuple[float, float, float]:
    """(t0, t1, dt) of a plan of `duration_s` at `dt_s`, rounded up to whole periods for a periodic path."""
    period = getattr(path, "period_s", None)
    if period:
        revolutions = max(1, math.ceil(duration_s / period - 1e-9))
        steps = int(round(revolutions * period / dt_s))
        dt = revolutions * period / steps  # whole periods on the grid: the periodic inverse applies
        return 0.0, revolutions * period - dt, dt
    return 0.0, duration_s, dt_s


def replay_rk4_steps(
    trajectory: FlatnessTrajectory, model: CableModel, dt_s: float | None = None
) -> tuple[float, float, float]:
    """What the replay of a plan will cost: (RK4 steps, the cable's fastest rate [rad/s], tension [N]).

    The forward model sub-steps each replay step so that its RK4 stays stable at the fastest link
    cut-off 2 sqrt(tau/(m l)) (:mod:`cosim.physics.cable.stepping`); the largest planned tension
    of each link gives that rate.
    """
    dt = trajectory.dt_s if dt_s is None else float(dt_s)
    tau = np.nanmax(np.abs(np.asarray(trajectory.tensions_N, float)), axis=0)
    rates = cutoff_frequencies(model, np.where(np.isfinite(tau), tau, 0.0))
    worst = int(np.argmax(rates))
    steps = (trajectory.time_s[-1] - trajectory.time_s[0]) / dt
    return steps * substeps(dt, float(rates[worst])), float(rates[worst]), float(tau[worst])


def check_replay_cost(
    trajectory: FlatnessTrajectory, model: CableModel, dt_s: float | None = None, *, source: str = "<setup>"
) -> None:
    """Refuse a replay of more than :data:`MAX_REPLAY_LINK_STEPS` (RK4 steps times links).

    Raises
    ------
    InputError
        With the estimate and the tension that makes the cable this stiff (`source` named).
    """
    steps, rate, tension = replay_rk4_steps(trajectory, model, dt_s)
    if steps * model.links > MAX_REPLAY_LINK_STEPS:
        raise InputError(
            f"{source}: the plan's tensions (up to {tension:.3g} N) make the cable stiff "
            f"({rate:.3g} rad/s): replaying it would take {steps:.3g} RK4 steps of {model.links} links, "
            f"more than {MAX_REPLAY_LINK_STEPS:.0e} link-steps; the request is beyond what this cable can do"
        )
