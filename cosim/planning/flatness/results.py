"""What the flatness inverse returns: the cable's motion and the report of where it is infeasible."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from cosim.planning.flatness.hermite import HermiteTrajectory
from cosim.planning.planned_path import PlannedPath


@dataclass
class CableViolation:
    """One kind of infeasibility on one link (or the drogue request), over some times.

    Attributes
    ----------
    kind : str
        ``"slack"`` (negative tension), ``"band_limit"`` (the request has content above the
        cable's cut-off: the plan had to change it by more than the tolerance) or
        ``"diverged"`` (the numerical inverse blew up; the causal scheme does at small steps).
    link : int or None
        Link index 1..n (None for the drogue request).
    times_s : numpy.ndarray
        Every sample time at which the condition holds.
    worst : float
        Most negative tension [N], largest deviation [m], or the level at which it diverged.
    """

    kind: str
    link: int | None
    times_s: np.ndarray
    worst: float
    dt_s: float = 0.0

    @property
    def spans_s(self) -> list[tuple[float, float]]:
        """Contiguous runs of `times_s` (on the sample grid) as (first, last) pairs."""
        t = self.times_s
        if t.size == 0:
            return []
        gaps = np.nonzero(np.diff(t) > 1.5 * self.dt_s)[0]
        starts = np.concatenate([[0], gaps + 1])
        ends = np.concatenate([gaps, [t.size - 1]])
        return [(float(t[a]), float(t[b])) for a, b in zip(starts, ends, strict=True)]

    def to_dict(self) -> dict:
        """The violation as a JSON-ready dict."""
        return {"kind": self.kind, "link": self.link, "worst": self.worst, "spans_s": self.spans_s}

    def __str__(self) -> str:
        where = "drogue request" if self.link is None else f"link {self.link}"
        spans = ", ".join(f"{a:.2f}-{b:.2f} s" for a, b in self.spans_s[:5])
        return f"{self.kind} on {where}: worst {self.worst:.4g} at {spans}"


@dataclass
class FeasibilityReport:
    """Whether the commanded drogue path can be produced by the cable, and where not."""

    violations: list[CableViolation] = field(default_factory=list)
    min_tension_N: float = math.nan
    max_tension_N: float = math.nan
    request_deviation_max_m: float = 0.0
    min_tension_link: int = 0

    @property
    def feasible(self) -> bool:
        """True when no violation was found."""
        return not self.violations

    @property
    def violating_times_s(self) -> np.ndarray:
        """Every time at which some violation holds, sorted."""
        if not self.violations:
            return np.zeros(0)
        return np.unique(np.concatenate([v.times_s for v in self.violations]))

    def to_dict(self) -> dict:
        """The report as a JSON-ready dict."""
        return {
            "feasible": self.feasible,
            "min_tension_N": self.min_tension_N,
            "max_tension_N": self.max_tension_N,
            "min_tension_link": self.min_tension_link,
            "request_deviation_max_m": self.request_deviation_max_m,
            "violations": [v.to_dict() for v in self.violations],
        }

    def summary(self) -> str:
        """One line for logs."""
        if self.feasible:
            return f"feasible: tensions {self.min_tension_N:.1f}..{self.max_tension_N:.1f} N"
        return "infeasible: " + "; ".join(str(v) for v in self.violations)


@dataclass
class FlatnessTrajectory:
    """Result of :func:`invert`: the whole cable's motion implied by a drogue path.

    Node index j runs 0..n: node 0 is the tow point, node n the drogue.

    Attributes
    ----------
    time_s : numpy.ndarray, shape (N,)
    positions_m, velocities_m_s, accelerations_m_s2 : numpy.ndarray, shape (N, n + 1, 3)
        Every node's motion (ENU).
    tensions_N : numpy.ndarray, shape (N, n)
        Tension of links 1..n (negative: the link would have to push).
    tangents : numpy.ndarray, shape (N, n, 3)
        Unit tangent of links 1..n (up the cable).
    force_on_towplane_N : numpy.ndarray, shape (N, 3)
        -tau_1 t_1.
    drogue_request_m : numpy.ndarray, shape (N, 3)
        The path that was asked for (the plan's drogue path is ``positions_m[:, -1]``; they
        differ where the request had to be band-limited).
    cutoff_rad_s : numpy.ndarray, shape (n,)
        Low-pass frequency used at each link (NaN for the causal scheme).
    feasibility : FeasibilityReport
    method : str
    periodic : bool
    padding_s : float
    fft_count, newton_iterations : int
        Cost counters.
    """

    time_s: np.ndarray
    positions_m: np.ndarray
    velocities_m_s: np.ndarray
    accelerations_m_s2: np.ndarray
    tensions_N: np.ndarray
    tangents: np.ndarray
    force_on_towplane_N: np.ndarray
    drogue_request_m: np.ndarray
    cutoff_rad_s: np.ndarray
    feasibility: FeasibilityReport
    method: str
    periodic: bool
    padding_s: float
    links: int
    link_length_m: float
    fft_count: int = 0
    newton_iterations: int = 0
    filter_removed_m: np.ndarray | None = None
    towplane_altitude_m: float | None = None

    # ---------------------------------------------------------------- views
    @property
    def dt_s(self) -> float:
        """Sample interval [s]."""
        return float(self.time_s[1] - self.time_s[0])

    @property
    def tow_position_m(self) -> np.ndarray:
        """Tow point (node 0) position history (N, 3) [m]."""
        return self.positions_m[:, 0]

    @property
    def tow_velocity_m_s(self) -> np.ndarray:
        """Tow point velocity history (N, 3) [m/s]."""
        return self.velocities_m_s[:, 0]

    @property
    def tow_acceleration_m_s2(self) -> np.ndarray:
        """Tow point acceleration history (N, 3) [m/s^2]."""
        return self.accelerations_m_s2[:, 0]

    @property
    def drogue_m(self) -> np.ndarray:
        """The plan's drogue path (N, 3)."""
        return self.positions_m[:, -1]

    @property
    def top_tension_N(self) -> np.ndarray:
        """Tension of the top link, tau_1 (N,) [N]."""
        return self.tensions_N[:, 0]

    @property
    def request_deviation_m(self) -> np.ndarray:
        """|plan drogue - requested drogue| at each time (N,)."""
        return np.linalg.norm(self.drogue_m - self.drogue_request_m, axis=1)

    @property
    def towplane_altitude_error_m(self) -> float | None:
        """Largest |tow altitude - requested towplane altitude| (if one was given)."""
        if self.towplane_altitude_m is None:
            return None
        return float(np.max(np.abs(self.tow_position_m[:, 2] - self.towplane_altitude_m)))

    def initial_cable_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Nodes 1..n at the first time: (positions (n, 3), velocities (n, 3)), for CableModel.init."""
        return self.positions_m[0, 1:].copy(), self.velocities_m_s[0, 1:].copy()

    def tow_motion(self):
        """The tow point as a callable ``t -> (p, v, a)`` (quintic Hermite through the samples)."""
        return HermiteTrajectory(
            self.time_s, self.tow_position_m, self.tow_velocity_m_s, self.tow_acceleration_m_s2
        )

    def planned_path(self):
        """The plan as a :class:`cosim.planning.planned_path.PlannedPath` (what ``cosim run`` flies)."""
        return PlannedPath.from_trajectory(self)

    def towplane_table(self) -> dict[str, np.ndarray]:
        """Columns of ``towplane_path.csv``: time, tow point p, v, a, the tow force and top tension."""
        return self.planned_path().towplane_table()

    def drogue_table(self) -> dict[str, np.ndarray]:
        """Columns of ``drogue_path.csv``: the plan's drogue path."""
        return self.planned_path().drogue_table()

    def initial_cable_table(self) -> dict[str, np.ndarray]:
        """Columns of ``initial_cable.csv``: node index 0..n, position and velocity at the first time."""
        return self.planned_path().initial_cable_table()

    def to_dict(self) -> dict:
        """Scalar facts for ``plan.json`` (replay figures are added by :mod:`cosim.planning.replay`)."""
        speed = np.linalg.norm(self.tow_velocity_m_s, axis=1)
        return {
            "method": self.method,
            "periodic": self.periodic,
            "padding_s": self.padding_s,
            "dt_s": self.dt_s,
            "t_start_s": float(self.time_s[0]),
            "t_end_s": float(self.time_s[-1]),
            "links": self.links,
            "min_tension_N": self.feasibility.min_tension_N,
            "max_tension_N": self.feasibility.max_tension_N,
            "request_deviation_max_m": self.feasibility.request_deviation_max_m,
            "tow_speed_min_m_s": float(speed.min()),
            "tow_speed_max_m_s": float(speed.max()),
            "tow_acceleration_max_m_s2": float(np.max(np.linalg.norm(self.tow_acceleration_m_s2, axis=1))),
            "tow_altitude_min_m": float(self.tow_position_m[:, 2].min()),
            "tow_altitude_max_m": float(self.tow_position_m[:, 2].max()),
            "feasible": self.feasibility.feasible,
            "feasibility": self.feasibility.to_dict(),
        }
