"""A tow-point path to fly: a flatness plan of a drogue command, or a plan folder read back.

The autopilot follows the path in its path mode; the prescribed host moves the tow point exactly
along it (Hermite interpolation of the planned position, velocity and acceleration). The run
starts in the plan's own first cable state, the tow point turning about its centre of curvature.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from cosim.coupling.hosts import TrajectoryHost
from cosim.coupling.metrics import PathTracking, path_tracking
from cosim.coupling.plan_record import check_setup_record
from cosim.coupling.run_plan import StartState, turn_from_curvature
from cosim.coupling.runlog import RunLog
from cosim.coupling.tables import read_checked_table
from cosim.errors import InputError, refuse_or_warn
from cosim.physics.storage import is_finite_number
from cosim.planning.flatness import HermiteTrajectory
from cosim.planning.plan import MAX_PLAN_SAMPLES, Plan
from cosim.planning.planned_path import PlannedPath

if TYPE_CHECKING:
    from cosim.coupling.settings import FlightSetup
    from cosim.flight.autopilot import Autopilot
    from cosim.flight.trim import TowPointTrim

__all__ = ["PLAN_FILES", "PathPlan", "read_plan_folder"]

#: The files of a plan folder that ``cosim run --plan`` reads.
PLAN_FILES = ("towplane_path.csv", "drogue_path.csv", "initial_cable.csv", "plan.json")
#: The plan's own report that a run's summary repeats.
_PLAN_KEYS = (
    "status", "replay_error_max_m", "request_deviation_max_m", "airspeed_range_m_s", "bank_range_deg",
    "violated_limits",
)  # fmt: skip


@dataclass
class PathPlan:
    """A tow-point path to fly (a :class:`RunPlan`).

    Attributes
    ----------
    path : PlannedPath
        The tow point's motion, the planned drogue path and the initial cable state.
    direction : int
        +1 counter-clockwise, -1 clockwise.
    source : str
        How the path was made.
    plan : Plan or None
        The inverse, its replay and the limit check, when planned in this run.
    summary : dict or None
        The plan's own report (``plan.json``).
    """

    path: PlannedPath
    direction: int
    source: str
    plan: Plan | None = None
    summary: dict[str, object] | None = None
    force_lag: str | None = None
    figures: tuple[str, ...] = ()

    def initial_state(self) -> StartState:
        """The plan's first state; the centre and rate of the tow point's turn from its curvature."""
        path = self.path
        p, v, a = path.tow_position_m[0], path.tow_velocity_m_s[0], path.tow_acceleration_m_s2[0]
        rate, center, _ = turn_from_curvature(p, v, a, self.direction)
        return StartState(
            tow_position_m=p.copy(),
            tow_velocity_m_s=v.copy(),
            tow_acceleration_m_s2=a.copy(),
            positions_m=path.initial_positions_m[1:].copy(),
            velocities_m_s=path.initial_velocities_m_s[1:].copy(),
            tow_force_N=path.force_on_towplane_N[0].copy(),
            center_m=center,
            turn_rate_rad_s=rate,
        )

    def start_state(self, setup: FlightSetup) -> StartState:
        """:meth:`initial_state`."""
        return self.initial_state()

    def reference_path(self, setup: FlightSetup) -> PlannedPath:
        """The path itself."""
        return self.path

    def prescribed_host(self, setup: FlightSetup, start: StartState) -> TrajectoryHost:
        """The tow point moved exactly along the path (Hermite interpolation)."""
        path = self.path
        motion = HermiteTrajectory(
            path.time_s, path.tow_position_m, path.tow_velocity_m_s, path.tow_acceleration_m_s2, path.period_s
        )
        return TrajectoryHost(
            motion, setup.simulation.dt_s, time_s=float(path.time_s[0]), wind=setup.environment.wind
        )

    def command_autopilot(
        self, autopilot: Autopilot, setup: FlightSetup, start: StartState, trim: TowPointTrim
    ) -> None:
        """The path mode: follow the planned tow point."""
        path = self.path
        autopilot.command_path(
            path.time_s, path.tow_position_m, path.tow_velocity_m_s, path.tow_acceleration_m_s2,
            period_s=path.period_s,
        )  # fmt: skip

    @property
    def what(self) -> str:
        """The path in a few words."""
        return "the towplane path"

    def limits_report(self, setup: FlightSetup) -> None:
        """None: the plan reports its own limits."""
        return None

    def tracking(self, log: RunLog, setup: FlightSetup) -> PathTracking:
        """The tow point and the drogue against the path."""
        return path_tracking(log, self.path)

    def report(self, log: RunLog, metrics: Mapping[str, object], setup: FlightSetup) -> dict[str, object]:
        """``plan``: where the path came from and the plan's own report."""
        out: dict[str, object] = {"source": self.source, "periodic": self.path.period_s is not None}
        if self.summary is not None:
            out.update({k: self.summary[k] for k in _PLAN_KEYS if k in self.summary})
        return {"plan": out}

    def summary_text(self, payload: Mapping[str, object]) -> str:
        """The tow point and the drogue against the plan."""
        tow, drogue = payload["tracking"]["tow_point"], payload["tracking"]["drogue"]
        return (
            f"  towplane path       {payload['plan']['source']}; host {payload['host']}\n"
            f"  tow point vs plan   rms {tow['rms_m']:.2f} m, max {tow['max_m']:.2f} m (along rms "
            f"{tow['along_track_rms_m']:.2f}, cross {tow['cross_track_rms_m']:.2f}, vertical "
            f"{tow['vertical_rms_m']:.2f} m)\n"
            f"  drogue vs plan      rms {drogue['rms_m']:.2f} m, max {drogue['max_m']:.2f} m"
        )


def read_plan_folder(setup: FlightSetup, directory: Path, *, strict: bool = False) -> PathPlan:
    """The plan a ``cosim plan`` wrote into `directory`, checked against the set-up before it is trusted.

    Checked, in this order, each before anything larger is read: the files are there; ``plan.json``
    is a JSON object of bounded size that records the set-up the plan was made for, and that
    set-up is this one (:func:`cosim.coupling.plan_record.check_setup_record`: cable, lumping,
    drogue, towplane, air, wind, the plan's step); each table holds at most
    :data:`cosim.planning.plan.MAX_PLAN_SAMPLES` rows (from its size, before it is read), only
    finite numbers, and increasing times (:func:`cosim.coupling.tables.read_checked_table`).

    Raises
    ------
    InputError
        One line naming the file or the key: a missing or unreadable file, a column missing, a
        plan made for another set-up, a table too large, not finite or not increasing, or (under
        `strict`) a plan reported infeasible.
    """
    directory = Path(directory)
    where = f"--plan {directory}"
    for name in PLAN_FILES:
        if not (directory / name).is_file():
            raise InputError(f"{where}: no {name} (a folder written by `cosim plan`)")
    summary = _read_summary(directory / "plan.json", where)
    check_setup_record(summary.get("setup"), setup, where)
    period = None
    inverse = summary.get("inverse", {})
    if isinstance(inverse, dict) and inverse.get("periodic"):
        ends = [inverse.get(k) for k in ("t_start_s", "t_end_s", "dt_s")]
        if not all(is_finite_number(v) for v in ends):
            raise InputError(f"{where}: plan.json: inverse t_start_s, t_end_s, dt_s must be finite numbers")
        period = float(ends[1]) - float(ends[0]) + float(ends[2])
    tables = {
        name: read_checked_table(directory / f"{name}.csv", max_rows=MAX_PLAN_SAMPLES, label=where,
                                 increasing="node" if name == "initial_cable" else "t_s")
        for name in ("towplane_path", "drogue_path", "initial_cable")
    }  # fmt: skip
    try:
        path = PlannedPath.from_tables(
            tables["towplane_path"], tables["drogue_path"], tables["initial_cable"], period
        )
    except KeyError as exc:
        raise InputError(f"{where}: missing column or key {exc}") from None
    except ValueError as exc:
        raise InputError(f"{where}: {exc}") from None
    if path.links != setup.cable.links:
        raise InputError(
            f"{where}: the plan's cable has {path.links} links, the set-up's {setup.cable.links}"
        )
    if summary.get("status") == "infeasible":
        violated = ", ".join(str(v) for v in summary.get("violated_limits", []))
        line = f"plan {directory} is reported infeasible (violated: {violated})"
        refuse_or_warn(line, strict, going_on="; flying it anyway")
    return PathPlan(path, setup.towplane.direction, f"plan folder {directory}", summary=summary)


#: The largest ``plan.json`` read back [bytes] (a plan's own is some kilobytes).
MAX_SUMMARY_BYTES = 16 * 1024 * 1024


def _read_summary(file: Path, where: str) -> dict[str, object]:
    """``plan.json``: a JSON object of at most :data:`MAX_SUMMARY_BYTES`."""
    try:
        if file.stat().st_size > MAX_SUMMARY_BYTES:
            raise InputError(f"{where}: plan.json is larger than {MAX_SUMMARY_BYTES // 2**20} MiB")
        summary = json.loads(file.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise InputError(f"{where}: plan.json cannot be read: {' '.join(str(exc).split())}") from None
    if not isinstance(summary, dict):
        raise InputError(f"{where}: plan.json is not a JSON object but {type(summary).__name__}")
    return summary
