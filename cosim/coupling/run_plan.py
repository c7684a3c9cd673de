"""One interface for every kind of run: :class:`RunPlan`, and the start state it gives.

A run plan is what ``cosim run`` flies, whatever the path kind: a towplane orbit and its
equilibrium (:mod:`cosim.coupling.orbit_run`), a tow-point path from the flatness planner or a
plan folder (:mod:`cosim.coupling.path_run`), a periodic path in wind started settled
(:mod:`cosim.coupling.periodic_run`), or anything a user registers
(:mod:`cosim.coupling.plan_kinds`). It says where the run starts (:class:`StartState`), which
path its host flies, how its prescribed host is made and how the autopilot is commanded, its
limits report, what the summary reports and which of the run's figures it adds.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from cosim.coupling.metrics import OrbitTracking, PathTracking
from cosim.coupling.runlog import RunLog
from cosim.flight.design_point import OperatingPoint
from cosim.planning.limits import LimitsReport
from cosim.planning.orbit_limits import tow_force
from cosim.planning.planned_path import PlannedPath

if TYPE_CHECKING:
    from cosim.coupling.hosts import Host
    from cosim.coupling.settings import FlightSetup
    from cosim.flight.autopilot import Autopilot
    from cosim.flight.trim import TowPointTrim

__all__ = ["DesignFallback", "RunPlan", "StartState", "tow_force", "turn_from_curvature"]


@dataclass(frozen=True)
class DesignFallback:
    """Another operating point of a run's path, where its autopilot is designed if the start's is refused.

    Attributes
    ----------
    what : str
        The point in a few words, for the warning (for example "the path's mean orbit").
    point : OperatingPoint
    """

    what: str
    point: OperatingPoint


@dataclass(frozen=True)
class StartState:
    """The tow point and the cable at the start of a run (ENU).

    Attributes
    ----------
    tow_position_m, tow_velocity_m_s, tow_acceleration_m_s2 : numpy.ndarray (3,)
    positions_m, velocities_m_s : numpy.ndarray (n, 3)
        Nodes 1..n.
    tow_force_N : numpy.ndarray (3,)
        The cable's pull on the towplane in this state, -tau_1 t_1.
    center_m : tuple of float
        The centre of the tow point's turn (its orbit's centre, or its centre of curvature).
    turn_rate_rad_s : float
        The tow point's rate of turn about +z.
    wind_m_s : numpy.ndarray (3,)
        The wind at the tow point (zero in calm air).
    design_fallbacks : tuple of DesignFallback
        Where the autopilot is designed, in turn, if its design at the start (:meth:`operating_point`)
        is refused as unstable: other operating points of the same path (a periodic path's mean
        orbit, :meth:`cosim.coupling.periodic_run.PeriodicRun.mean_operating_point`; an optimised
        orbit's plain start orbit). Empty: no other; a refused design stops the run.
    """

    tow_position_m: np.ndarray
    tow_velocity_m_s: np.ndarray
    tow_acceleration_m_s2: np.ndarray
    positions_m: np.ndarray
    velocities_m_s: np.ndarray
    tow_force_N: np.ndarray
    center_m: tuple[float, float]
    turn_rate_rad_s: float
    wind_m_s: np.ndarray = field(default_factory=lambda: np.zeros(3))
    design_fallbacks: tuple[DesignFallback, ...] = ()

    @property
    def azimuth_rad(self) -> float:
        """The tow point's angle about the centre, from east towards north."""
        return math.atan2(
            self.tow_position_m[1] - self.center_m[1], self.tow_position_m[0] - self.center_m[0]
        )

    @property
    def turn_radius_m(self) -> float:
        """Horizontal distance of the tow point from the centre."""
        return math.hypot(
            self.tow_position_m[0] - self.center_m[0], self.tow_position_m[1] - self.center_m[1]
        )

    def operating_point(self) -> OperatingPoint:
        """The autopilot's design point of this state (:class:`cosim.flight.design_point.OperatingPoint`).

        Its airspeed is the tow point's speed through the air (the velocity less `wind_m_s`).
        """
        return OperatingPoint.of_tow_point(
            self.tow_position_m, self.tow_velocity_m_s - self.wind_m_s, self.tow_force_N, self.center_m
        )


def turn_from_curvature(
    position_m: np.ndarray, velocity_m_s: np.ndarray, acceleration_m_s2: np.ndarray, direction: int
) -> tuple[float, tuple[float, float], float]:
    """The rate, centre and radius of a horizontal turn from a velocity and its acceleration.

    The rate is ``(v x a)_z / |v_h|^2`` [rad/s]; nearly straight (below 1e-6 rad/s) it is a wide
    turn of 1e-6 rad/s the way of `direction`. The centre lies ``|v_h| / rate`` to the left of
    the track (right for a negative rate), and the radius is ``|v_h| / |rate|``.

    Returns
    -------
    rate_rad_s : float
    center_m : (float, float)
    radius_m : float
    """
    p, v, a = position_m, velocity_m_s, acceleration_m_s2
    speed2 = float(v[0] ** 2 + v[1] ** 2)
    rate = float(v[0] * a[1] - v[1] * a[0]) / speed2
    if abs(rate) < 1e-6:
        rate = math.copysign(1e-6, rate if rate else direction)  # nearly straight: a wide turn
    center = (float(p[0] - v[1] / rate), float(p[1] + v[0] / rate))
    return rate, center, math.sqrt(speed2) / abs(rate)


@runtime_checkable
class RunPlan(Protocol):
    """What a run flies: every path kind's plan implements this (module docstring).

    Attributes
    ----------
    source : str
        How the plan was made (one line for the log and the summary).
    direction : int
        +1 counter-clockwise, -1 clockwise.
    force_lag : str or None
        The coupling's force-lag scheme this plan needs (None: the caller's choice).
    figures : tuple of str
        Names of the figures the run adds for this plan (drawn by the app layer).
    what : str
        The path in a few words, for a message (``"the towplane orbit (178.3 m at 35.0 m/s)"``).
    """

    source: str
    direction: int
    force_lag: str | None
    figures: tuple[str, ...]
    what: str

    def start_state(self, setup: FlightSetup) -> StartState:
        """The tow point and the cable at t = 0."""

    def reference_path(self, setup: FlightSetup) -> PlannedPath:
        """The tow point's path the run is measured against (and the autopilot follows in path mode)."""

    def prescribed_host(self, setup: FlightSetup, start: StartState) -> Host:
        """The host that moves the tow point exactly along the plan (the cable-only check)."""

    def command_autopilot(self, autopilot: Autopilot, setup: FlightSetup, start: StartState,
                          trim: TowPointTrim) -> None:  # fmt: skip
        """Give the JSBSim autopilot its command: the orbit, or the path to follow."""

    def limits_report(self, setup: FlightSetup) -> LimitsReport | None:
        """The towplane path against the towplane's limits, or None when the plan reports its own."""

    def tracking(self, log: RunLog, setup: FlightSetup) -> PathTracking | OrbitTracking:
        """The flown tow point and drogue against the plan."""

    def report(self, log: RunLog, metrics: Mapping[str, object], setup: FlightSetup) -> dict[str, object]:
        """The plan's entries of the run's summary (``summary.json``)."""

    def summary_text(self, payload: Mapping[str, object]) -> str:
        """The plan's lines of the run's text summary (the tow point against the plan)."""
