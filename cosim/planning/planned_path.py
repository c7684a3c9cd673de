"""A plan to fly: the tow point's planned motion, the drogue it should give, the cable to start from.

:class:`PlannedPath` is what ``cosim run`` flies and measures a flight against, whatever made it:
the flatness inverse (:meth:`PlannedPath.from_trajectory`), or a plan folder written by
``cosim plan`` (:meth:`PlannedPath.from_tables`, the inverse of :meth:`PlannedPath.tables`). Any
time-parameterised tow-point path with position, velocity and acceleration will do, periodic or
not (``period_s``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np


class InverseRecord(Protocol):
    """What :meth:`PlannedPath.from_trajectory` reads of an inverse (a ``FlatnessTrajectory``)."""

    time_s: np.ndarray
    dt_s: float
    periodic: bool
    tow_position_m: np.ndarray
    tow_velocity_m_s: np.ndarray
    tow_acceleration_m_s2: np.ndarray
    force_on_towplane_N: np.ndarray
    top_tension_N: np.ndarray
    drogue_m: np.ndarray
    positions_m: np.ndarray
    velocities_m_s: np.ndarray

_AXES = "xyz"


@dataclass(frozen=True)
class PlannedPath:
    """A tow-point path with its force, the planned drogue path and the initial cable state.

    Attributes
    ----------
    time_s : numpy.ndarray (N,)
        Sample times, increasing.
    tow_position_m, tow_velocity_m_s, tow_acceleration_m_s2 : numpy.ndarray (N, 3)
        The tow point's planned motion (ENU).
    force_on_towplane_N : numpy.ndarray (N, 3)
        The cable's planned pull on the towplane.
    top_tension_N : numpy.ndarray (N,)
    drogue_m : numpy.ndarray (N, 3)
        The drogue's planned path.
    initial_positions_m, initial_velocities_m_s : numpy.ndarray (n + 1, 3)
        Every node at the first time, node 0 the tow point.
    period_s : float or None
        The path repeats with this period (``None``: it does not).
    """

    time_s: np.ndarray
    tow_position_m: np.ndarray
    tow_velocity_m_s: np.ndarray
    tow_acceleration_m_s2: np.ndarray
    force_on_towplane_N: np.ndarray
    top_tension_N: np.ndarray
    drogue_m: np.ndarray
    initial_positions_m: np.ndarray
    initial_velocities_m_s: np.ndarray
    period_s: float | None = None

    def __post_init__(self) -> None:
        t = np.asarray(self.time_s, float)
        if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
            raise ValueError("a planned path needs at least two increasing sample times")
        for name in ("tow_position_m", "tow_velocity_m_s", "tow_acceleration_m_s2", "force_on_towplane_N",
                     "drogue_m"):  # fmt: skip
            if np.shape(getattr(self, name)) != (t.size, 3):
                raise ValueError(f"{name} must have shape ({t.size}, 3)")
        if np.shape(self.initial_positions_m) != np.shape(self.initial_velocities_m_s):
            raise ValueError("the initial cable positions and velocities differ in shape")

    @property
    def links(self) -> int:
        """Number of cable links n."""
        return len(self.initial_positions_m) - 1

    @classmethod
    def from_trajectory(cls, trajectory: InverseRecord) -> PlannedPath:
        """The plan of a :class:`cosim.planning.flatness.FlatnessTrajectory`.

        A periodic inverse covers whole periods on a uniform grid that omits the end point, so its
        period is the span plus one step.
        """
        t = np.asarray(trajectory.time_s, float)
        period = float(t[-1] - t[0] + trajectory.dt_s) if trajectory.periodic else None
        return cls(
            time_s=t,
            tow_position_m=trajectory.tow_position_m,
            tow_velocity_m_s=trajectory.tow_velocity_m_s,
            tow_acceleration_m_s2=trajectory.tow_acceleration_m_s2,
            force_on_towplane_N=trajectory.force_on_towplane_N,
            top_tension_N=trajectory.top_tension_N,
            drogue_m=trajectory.drogue_m,
            initial_positions_m=trajectory.positions_m[0],
            initial_velocities_m_s=trajectory.velocities_m_s[0],
            period_s=period,
        )

    # ---------------------------------------------------------------- the tables of a plan folder
    def towplane_table(self) -> dict[str, np.ndarray]:
        """Columns of ``towplane_path.csv``: time, tow point p, v, a, the tow force and top tension."""
        cols = {"t_s": self.time_s}
        for prefix, arr, unit in (
            ("", self.tow_position_m, "m"),
            ("v", self.tow_velocity_m_s, "m_s"),
            ("a", self.tow_acceleration_m_s2, "m_s2"),
            ("f", self.force_on_towplane_N, "N"),
        ):
            for i, axis in enumerate(_AXES):
                cols[f"{prefix}{axis}_{unit}"] = arr[:, i]
        cols["top_tension_N"] = self.top_tension_N
        return cols

    def drogue_table(self) -> dict[str, np.ndarray]:
        """Columns of ``drogue_path.csv``: the planned drogue path."""
        d = self.drogue_m
        return {"t_s": self.time_s, "x_m": d[:, 0], "y_m": d[:, 1], "z_m": d[:, 2]}

    def initial_cable_table(self) -> dict[str, np.ndarray]:
        """Columns of ``initial_cable.csv``: node index 0..n, position and velocity at the first time."""
        q, v = self.initial_positions_m, self.initial_velocities_m_s
        return {
            "node": np.arange(len(q)),
            "x_m": q[:, 0], "y_m": q[:, 1], "z_m": q[:, 2],
            "vx_m_s": v[:, 0], "vy_m_s": v[:, 1], "vz_m_s": v[:, 2],
        }  # fmt: skip

    def tables(self) -> dict[str, dict[str, np.ndarray]]:
        """The three tables of a plan folder by file stem: towplane_path, drogue_path, initial_cable."""
        return {
            "towplane_path": self.towplane_table(),
            "drogue_path": self.drogue_table(),
            "initial_cable": self.initial_cable_table(),
        }

    @classmethod
    def from_tables(
        cls,
        towplane: dict[str, np.ndarray],
        drogue: dict[str, np.ndarray],
        initial_cable: dict[str, np.ndarray],
        period_s: float | None = None,
    ) -> PlannedPath:
        """Rebuild a plan from its three tables (the inverse of :meth:`tables`).

        Raises
        ------
        KeyError
            Naming the first missing column.
        ValueError
            When the drogue path is not sampled at the towplane path's times.
        """

        def stack(table: dict[str, np.ndarray], prefix: str, unit: str) -> np.ndarray:
            return np.column_stack([np.asarray(table[f"{prefix}{axis}_{unit}"], float) for axis in _AXES])

        t = np.asarray(towplane["t_s"], float)
        if len(drogue["t_s"]) != len(t) or np.max(np.abs(np.asarray(drogue["t_s"]) - t)) > 1e-9:
            raise ValueError("drogue_path.csv is not sampled at the times of towplane_path.csv")
        order = np.argsort(np.asarray(initial_cable["node"]))
        return cls(
            time_s=t,
            tow_position_m=stack(towplane, "", "m"),
            tow_velocity_m_s=stack(towplane, "v", "m_s"),
            tow_acceleration_m_s2=stack(towplane, "a", "m_s2"),
            force_on_towplane_N=stack(towplane, "f", "N"),
            top_tension_N=np.asarray(towplane["top_tension_N"], float),
            drogue_m=stack(drogue, "", "m"),
            initial_positions_m=stack(initial_cable, "", "m")[order],
            initial_velocities_m_s=stack(initial_cable, "v", "m_s")[order],
            period_s=period_s,
        )
