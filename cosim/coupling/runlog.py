"""The run record: time series at the output rate and cable shapes, with their CSV files.

A co-simulation fills a :class:`RunLog` at the output rate (one preallocated row per sample, no
per-sample allocation) and keeps cable shapes at a lower rate. The log writes
``timeseries.csv`` (units in the column names, angles in degrees) and ``cable_shapes.csv``
(``t_s, node, x_m, y_m, z_m``; node 0 is the tow point).

**Written as the run goes.** :meth:`RunLog.stream_to` attaches a :class:`RunRecord`: from then on
every finished row and every shape is appended to the files as it is logged (at the output and
shape rates, never per host step), and the files are flushed to the operating system at least
every :data:`FLUSH_INTERVAL_S` of wall time. A run that is killed (even by SIGKILL) leaves its
rows up to the last flush; :meth:`RunLog.close` writes the rest. The streamed files are byte for
byte those that :meth:`RunLog.write_timeseries` and :meth:`RunLog.write_shapes` write at the end.
"""

from __future__ import annotations

import csv
import time
from collections.abc import Mapping
from pathlib import Path
from typing import TextIO

import numpy as np

from cosim.coupling.tables import read_checked_table
from cosim.physics.storage import atomic_open, open_for_streaming

#: The streamed files are flushed at least this often [s of wall time].
FLUSH_INTERVAL_S = 0.5
#: Format of one ``cable_shapes.csv`` row.
SHAPE_ROW_FORMAT = "%.6f,%d,%.6f,%.6f,%.6f"
SHAPE_HEADER = "t_s,node,x_m,y_m,z_m"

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
        self.record: RunRecord | None = None

    def __len__(self) -> int:
        return self._count

    def stream_to(self, timeseries_path: Path, shapes_path: Path) -> RunRecord:
        """Append every row and shape to these files as they are logged (module docstring).

        What is logged already is written at once. Returns the :class:`RunRecord`.
        """
        self.record = RunRecord(timeseries_path, shapes_path)
        for t, shape in zip(self.shape_times_s, self.shapes_m, strict=True):
            self.record.write_shape(t, shape)
        self.record.write_rows(self.data)
        return self.record

    def flush(self) -> None:
        """Write every logged row to the streamed files and flush them (no-op when not streaming)."""
        if self.record is not None:
            self.record.write_rows(self._rows[self.record.rows_written : self._count])
            self.record.flush()

    def close(self) -> None:
        """Write the rest and close the streamed files (once: a failed run's clean-up may ask twice)."""
        if self.record is not None and not self.record.closed:
            self.flush()
            self.record.close()

    def next_row(self) -> np.ndarray:
        """A view of the next row (pre-filled with NaN) for the caller to fill in place.

        When streaming, the rows finished so far are appended to the file first.
        """
        record = self.record
        if record is not None and record.rows_written < self._count:
            record.write_rows(self._rows[record.rows_written : self._count])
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
        if self.record is not None:
            self.record.write_shape(time_s, shape)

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
        with open(path, "w", newline="") as handle:
            handle.write(SHAPE_HEADER + "\n")
            for t, shape in zip(times, shapes, strict=True):
                _write_shape_rows(handle, float(t), shape)
        return path


def _write_shape_rows(handle: TextIO, time_s: float, shape: np.ndarray) -> None:
    """The ``cable_shapes.csv`` rows of one shape (nodes 0..n)."""
    handle.write(
        "".join(SHAPE_ROW_FORMAT % (time_s, j, p[0], p[1], p[2]) + "\n" for j, p in enumerate(shape))
    )


def _csv_cells(row: np.ndarray) -> list[str]:
    """One CSV row of floats, ``repr``-exact (so that reading it back gives the same numbers)."""
    return [repr(float(v)) for v in row]


class RunRecord:
    """The run's CSV files, appended to as the run goes (:meth:`RunLog.stream_to`).

    Parameters
    ----------
    timeseries_path, shapes_path : Path
        ``timeseries.csv`` and ``cable_shapes.csv``; created (or emptied) with their header rows.
    """

    def __init__(self, timeseries_path: Path, shapes_path: Path) -> None:
        self.paths = (Path(timeseries_path), Path(shapes_path))
        for path in self.paths:
            path.parent.mkdir(parents=True, exist_ok=True)
        self._series = open_for_streaming(self.paths[0], newline="")
        self._shapes = open_for_streaming(self.paths[1], newline="")
        self._writer = csv.writer(self._series)
        self._writer.writerow(TIMESERIES_COLUMNS)
        self._shapes.write(SHAPE_HEADER + "\n")
        self.rows_written = 0
        self._last_flush = time.monotonic()
        self.flush()

    def write_rows(self, rows: np.ndarray) -> None:
        """Append finished rows (buffered; flushed at least every :data:`FLUSH_INTERVAL_S`)."""
        # One write of the formatted rows, counted before it: a Ctrl-C is raised between bytecodes,
        # so it cannot leave rows written but not counted (which the closing flush would write again).
        end = self._writer.dialect.lineterminator
        text = "".join(",".join(_csv_cells(row)) + end for row in rows)
        self.rows_written += len(rows)
        self._series.write(text)
        if time.monotonic() - self._last_flush >= FLUSH_INTERVAL_S:
            self.flush()

    def write_shape(self, time_s: float, shape: np.ndarray) -> None:
        """Append one cable shape (buffered)."""
        _write_shape_rows(self._shapes, float(time_s), shape)

    def flush(self) -> None:
        """Hand everything written so far to the operating system (it survives a killed process)."""
        if not self._series.closed:
            self._series.flush()
            self._shapes.flush()
        self._last_flush = time.monotonic()

    @property
    def closed(self) -> bool:
        """True once :meth:`close` has run."""
        return self._series.closed

    def close(self) -> None:
        """Flush and close both files."""
        self.flush()
        self._series.close()
        self._shapes.close()


def write_table(path: Path, table: Mapping[str, np.ndarray]) -> Path:
    """Write a dict of equal-length columns as CSV (``repr``-exact floats, so reads round-trip)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    names = list(table)
    data = np.column_stack([np.asarray(table[k], float) for k in names]) if names else np.zeros((0, 0))
    with atomic_open(path, newline="") as handle:  # whole or not at all; a link is replaced
        writer = csv.writer(handle)
        writer.writerow(names)
        for row in data:
            writer.writerow(_csv_cells(row))
    return path


def read_table(path: Path) -> dict[str, np.ndarray]:
    """Read a CSV written by :func:`write_table` (checked, NaN kept: :mod:`cosim.coupling.tables`)."""
    return read_checked_table(path, finite=())


