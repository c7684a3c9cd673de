"""The run record: time series at the output rate and cable shapes, with their CSV files.

A co-simulation fills a :class:`RunLog` at the output rate (one preallocated row per sample, no
per-sample allocation) and keeps cable shapes at a lower rate. The log writes
``timeseries.csv`` (units in the column names, angles in degrees) and ``cable_shapes.csv``
(``t_s, node, x_m, y_m, z_m``; node 0 is the tow point).
"""

from __future__ import annotations

import csv
from collections.abc import Mapping
from pathlib import Path

import numpy as np

#: The time-series columns, in file order. Angles in degrees, everything else SI.
TIMESERIES_COLUMNS: tuple[str, ...] = (
    "t_s",
    "x_m", "y_m", "z_m",                      # towplane CG (ENU)
    "vx_m_s", "vy_m_s", "vz_m_s",             # towplane inertial velocity (ENU)
    "roll_deg", "pitch_deg", "heading_deg",   # Euler angles (heading from north, clockwise)
    "airspeed_m_s", "bank_deg", "throttle",   # true airspeed, bank (= roll), throttle command 0..1
    "hitch_x_m", "hitch_y_m", "hitch_z_m",
    "hitch_vx_m_s", "hitch_vy_m_s", "hitch_vz_m_s",
    "drogue_x_m", "drogue_y_m", "drogue_z_m",
    "drogue_vx_m_s", "drogue_vy_m_s", "drogue_vz_m_s",
    "tension_top_N",
    "tow_fx_N", "tow_fy_N", "tow_fz_N",       # force of the cable on the towplane (ENU)
)  # fmt: skip
COLUMN_INDEX: dict[str, int] = {name: i for i, name in enumerate(TIMESERIES_COLUMNS)}

#: Indices of the towplane channels a host fills (see :meth:`cosim.coupling.hosts.Host.telemetry`).
TOWPLANE_SLICE = slice(COLUMN_INDEX["x_m"], COLUMN_INDEX["throttle"] + 1)


# --------------------------------------------------------------------------- the log
class RunLog:
    """Time series at the output rate and cable shapes at a lower rate.

    Parameters
    ----------
    links : int
        Number of cable links n (shapes have n + 1 nodes, node 0 the tow point).
    capacity : int, optional
        Rows to preallocate; the buffer grows by doubling when exceeded.
    """

    def __init__(self, links: int, capacity: int = 1024) -> None:
        self.links = int(links)
        self._rows = np.full((max(int(capacity), 1), len(TIMESERIES_COLUMNS)), np.nan)
        self._count = 0
        self.shape_times_s: list[float] = []
        self.shapes_m: list[np.ndarray] = []

    def __len__(self) -> int:
        return self._count

    def next_row(self) -> np.ndarray:
        """A view of the next row (pre-filled with NaN) for the caller to fill in place."""
        if self._count == self._rows.shape[0]:
            grown = np.full((2 * self._rows.shape[0], self._rows.shape[1]), np.nan)
            grown[: self._count] = self._rows[: self._count]
            self._rows = grown
        row = self._rows[self._count]
        self._count += 1
        return row

    def add_shape(self, time_s: float, tow_point_m: np.ndarray, nodes_m: np.ndarray) -> None:
        """Record the cable shape (tow point plus nodes 1..n) at `time_s`."""
        shape = np.empty((self.links + 1, 3))
        shape[0] = tow_point_m
        shape[1:] = nodes_m
        self.shape_times_s.append(float(time_s))
        self.shapes_m.append(shape)

    @property
    def data(self) -> np.ndarray:
        """The filled rows, shape (N, len(TIMESERIES_COLUMNS)) (a view)."""
        return self._rows[: self._count]

    def column(self, name: str) -> np.ndarray:
        """One column by name (a view)."""
        return self.data[:, COLUMN_INDEX[name]]

    def table(self) -> dict[str, np.ndarray]:
        """All columns as a dict of arrays (copies)."""
        return {name: self.data[:, i].copy() for i, name in enumerate(TIMESERIES_COLUMNS)}

    def shapes(self) -> tuple[np.ndarray, np.ndarray]:
        """Cable shapes: times (M,) and node positions (M, n + 1, 3)."""
        if not self.shapes_m:
            return np.zeros(0), np.zeros((0, self.links + 1, 3))
        return np.array(self.shape_times_s), np.stack(self.shapes_m)

    # ------------------------------------------------------------------ files
    def write_timeseries(self, path: Path) -> Path:
        """Write ``timeseries.csv`` (header row of column names with units)."""
        return write_table(path, self.table())

    def write_shapes(self, path: Path) -> Path:
        """Write ``cable_shapes.csv``: one row per node and sample, ``t_s,node,x_m,y_m,z_m``."""
        times, shapes = self.shapes()
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        m, nodes = shapes.shape[:2]
        out = np.empty((m * nodes, 5))
        out[:, 0] = np.repeat(times, nodes)
        out[:, 1] = np.tile(np.arange(nodes), m)
        out[:, 2:] = shapes.reshape(-1, 3)
        header = "t_s,node,x_m,y_m,z_m"
        np.savetxt(path, out, delimiter=",", header=header, comments="", fmt=["%.6f", "%d"] + ["%.6f"] * 3)
        return path


def write_table(path: Path, table: Mapping[str, np.ndarray]) -> Path:
    """Write a dict of equal-length columns as CSV (``repr``-exact floats, so reads round-trip)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    names = list(table)
    data = np.column_stack([np.asarray(table[k], float) for k in names]) if names else np.zeros((0, 0))
    with open(path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(names)
        for row in data:
            writer.writerow([repr(float(v)) for v in row])
    return path


def read_table(path: Path) -> dict[str, np.ndarray]:
    """Read a CSV written by :func:`write_table` (or any numeric CSV with a header row)."""
    with open(path, newline="") as handle:
        reader = csv.reader(handle)
        names = next(reader)
        rows = [[float(v) for v in row] for row in reader if row]
    data = np.array(rows, float).reshape(len(rows), len(names))
    return {name: data[:, i] for i, name in enumerate(names)}


