"""Replay verification of a flatness plan: fly its tow-point path through the forward cable model.

The plan's tow-point trajectory (position, velocity, acceleration samples) is interpolated by a
quintic Hermite spline and prescribed as top motion to :meth:`cosim.physics.cable.CableModel.simulate`,
starting from the plan's own initial cable state. The replay error is the distance between the
simulated drogue and the plan's drogue path; it is the figure of merit of a plan
(docs/architecture.md section 5).

No correction of the plan is applied: the inverse alone replays to micrometres on circles and
band-limited transitions (README), so iterating inverse and replay on the command was not needed.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from cosim.physics.cable import CableHistory, CableModel
from cosim.planning.flatness import FlatnessTrajectory, HermiteTrajectory


@dataclass
class ReplayReport:
    """Outcome of :func:`replay`.

    Attributes
    ----------
    error_max_m, error_rms_m : float
        Largest and RMS distance between the simulated and the planned drogue [m] over the
        evaluated times.
    time_s : numpy.ndarray
        Times at which the error was evaluated.
    error_m : numpy.ndarray
        Drogue distance at those times [m].
    history : CableHistory
        The forward simulation.
    status : str
        The simulation's status (``"ok"``, ``"slack"``, ``"nan"``).
    dt_s : float
        Replay step [s].
    rk4_steps : int
        RK4 steps taken (sub-steps included), a cost counter.
    wall_time_s : float
        Cost of the replay [s].
    """

    error_max_m: float
    error_rms_m: float
    time_s: np.ndarray
    error_m: np.ndarray
    history: CableHistory
    status: str
    dt_s: float
    rk4_steps: int
    wall_time_s: float

    def to_dict(self) -> dict:
        """The report as a JSON-ready dict."""
        return {
            "replay_error_max_m": self.error_max_m,
            "replay_error_rms_m": self.error_rms_m,
            "replay_status": self.status,
            "replay_dt_s": self.dt_s,
            "replay_rk4_steps": self.rk4_steps,
        }


def replay(
    traj: FlatnessTrajectory,
    model: CableModel,
    *,
    dt_s: float | None = None,
    t_end_s: float | None = None,
    output_every: int | None = None,
    stop_on_slack: bool = False,
) -> ReplayReport:
    """Fly the plan's tow-point path through the cable model and measure the drogue's error.

    Parameters
    ----------
    traj : FlatnessTrajectory
        The plan (from :func:`cosim.planning.flatness.invert`).
    model : CableModel
        The forward model (normally the one the plan was computed with). Its state is reset.
    dt_s : float, optional
        Replay step (default: the plan's step; the cable sub-steps it for stability, the tow
        point following the quintic Hermite interpolant inside).
    t_end_s : float, optional
        Stop early (default: the plan's last time).
    output_every : int, optional
        Record (and compare) every this many steps (default: about every 0.5 s of the plan).
    stop_on_slack : bool
        Stop at the first slack link.

    Returns
    -------
    ReplayReport
    """
    dt = traj.dt_s if dt_s is None else float(dt_s)
    t0 = float(traj.time_s[0])
    t1 = float(traj.time_s[-1]) if t_end_s is None else float(t_end_s)
    every = output_every or max(1, int(round(0.5 / dt)))
    motion = traj.tow_motion()
    q0, v0 = traj.initial_cable_state()
    model.init(
        traj.tow_position_m[0],
        traj.tow_velocity_m_s[0],
        q0,
        v0,
        time_s=t0,
        tow_acceleration=traj.tow_acceleration_m_s2[0],
    )
    steps_before = model.rk4_steps_taken
    start = time.perf_counter()
    hist = model.simulate(motion, t1 - t0, dt, output_every=every, stop_on_slack=stop_on_slack)
    wall = time.perf_counter() - start
    planned = _plan_drogue_at(traj, hist.time_s)
    err = np.linalg.norm(hist.drogue_m - planned, axis=1)
    finite = np.isfinite(err)
    err = np.where(finite, err, math.inf)
    return ReplayReport(
        error_max_m=float(np.max(err)),
        error_rms_m=float(np.sqrt(np.mean(err**2))),
        time_s=hist.time_s,
        error_m=err,
        history=hist,
        status=hist.status,
        dt_s=dt,
        rk4_steps=model.rk4_steps_taken - steps_before,
        wall_time_s=wall,
    )


def _plan_drogue_at(traj: FlatnessTrajectory, t: np.ndarray) -> np.ndarray:
    """The plan's drogue path at times `t` (quintic Hermite through its samples)."""
    d = HermiteTrajectory(
        traj.time_s, traj.drogue_m, traj.velocities_m_s[:, -1], traj.accelerations_m_s2[:, -1]
    )
    return d(t)[0]


__all__ = ["ReplayReport", "replay"]
