"""Run records and what is measured from them: time series, cable shapes, metrics, golden comparison.

A co-simulation fills a :class:`RunLog` at the output rate (one preallocated row per sample, no
per-sample allocation) and keeps cable shapes at a lower rate. The log writes
``timeseries.csv`` (units in the column names, angles in degrees) and ``cable_shapes.csv``
(``t_s, node, x_m, y_m, z_m``; node 0 is the tow point).

Metrics (:func:`run_metrics`) are measured over the last full revolutions of the run:
the drogue radius and centre by a least-squares circle fit (:func:`fit_circle`) and the
drogue's peak-to-peak altitude over the same window.

:func:`compare_tables` compares two time-series tables column by column with per-column
tolerances and reports the largest difference, its column and its time, in the manner of
JSBSim's own regression tests.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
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

#: Indices of the towplane channels a host fills (see :meth:`cosim.cosim.Host.telemetry`).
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


# --------------------------------------------------------------------------- circle fit
@dataclass(frozen=True)
class CircleFit:
    """A least-squares circle: centre, radius and RMS radial residual [m]."""

    center_m: tuple[float, float]
    radius_m: float
    rms_m: float


def fit_circle(x: np.ndarray, y: np.ndarray, iterations: int = 20) -> CircleFit:
    """Least-squares (geometric) circle through points (x, y).

    The algebraic (Kasa) fit gives the start; Gauss-Newton iterations then minimise the sum of
    squared radial distances sum (|p_i - c| - R)^2.

    Parameters
    ----------
    x, y : array_like, shape (N,)
        Points [m], N >= 3, not all on a line.
    iterations : int
        Gauss-Newton iterations at most (it stops when the update is below 1e-12 m).

    Returns
    -------
    CircleFit
    """
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    if x.size < 3:
        raise ValueError("a circle fit needs at least 3 points")
    # Algebraic fit: x^2 + y^2 = 2 a x + 2 b y + c, in coordinates centred on the mean (conditioning).
    mx, my = float(np.mean(x)), float(np.mean(y))
    u, v = x - mx, y - my
    design = np.column_stack([2 * u, 2 * v, np.ones_like(u)])
    (a, b, c), *_ = np.linalg.lstsq(design, u * u + v * v, rcond=None)
    radius = math.sqrt(max(c + a * a + b * b, 0.0))
    for _ in range(iterations):
        du, dv = u - a, v - b
        dist = np.hypot(du, dv)
        dist = np.where(dist > 0, dist, 1e-300)
        resid = dist - radius
        jac = np.column_stack([-du / dist, -dv / dist, -np.ones_like(dist)])
        step, *_ = np.linalg.lstsq(jac, -resid, rcond=None)
        a, b, radius = a + step[0], b + step[1], radius + step[2]
        if np.max(np.abs(step)) < 1e-12:
            break
    resid = np.hypot(u - a, v - b) - radius
    return CircleFit((float(a + mx), float(b + my)), float(abs(radius)), float(np.sqrt(np.mean(resid**2))))


def revolution_window(
    time_s: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    *,
    settle_s: float = 0.0,
    max_revolutions: int = 3,
) -> tuple[np.ndarray, int]:
    """The samples covering the last whole revolutions of a circling point.

    The phase is measured about a circle fitted to the samples after `settle_s`, unwrapped, and
    the window is the last ``k`` whole turns (``1 <= k <= max_revolutions``) ending at the last
    sample. If less than one turn is available after `settle_s`, all those samples are used and
    ``k = 0`` is returned.

    Returns
    -------
    mask : numpy.ndarray of bool
        Samples in the window.
    revolutions : int
        Whole revolutions in the window (0 if less than one was available).
    """
    t = np.asarray(time_s, float)
    after = t >= t[0] + settle_s if t.size else np.zeros(0, bool)
    if np.count_nonzero(after) < 3:
        return np.ones_like(t, bool), 0
    fit = fit_circle(np.asarray(x)[after], np.asarray(y)[after])
    phase = np.unwrap(np.arctan2(np.asarray(y) - fit.center_m[1], np.asarray(x) - fit.center_m[0]))
    turned = np.abs(phase - phase[-1])
    available = int(np.max(turned[after]) // (2 * math.pi))
    k = min(available, int(max_revolutions))
    if k < 1:
        return after, 0
    return after & (turned <= 2 * math.pi * k + 1e-12), k


# --------------------------------------------------------------------------- metrics
def run_metrics(
    log: RunLog,
    *,
    settle_s: float = 0.0,
    max_revolutions: int = 3,
    wall_time_s: float | None = None,
    status: str = "completed",
) -> dict[str, object]:
    """The summary numbers of a run.

    The window is the last whole revolutions of the towplane (the drogue circles at the same
    rate in a relative equilibrium, and the towplane's large circle gives a clean phase).

    Returns
    -------
    dict
        ``status``, ``duration_s``, ``drogue_radius_m``, ``drogue_center_m`` [x, y],
        ``drogue_altitude_excursion_m``, ``drogue_mean_altitude_m``, ``window_s`` [start, end],
        ``revolutions``, ``towplane_radius_m``, ``towplane_center_m``, ``max_bank_deg``,
        ``min_airspeed_m_s``, ``max_airspeed_m_s``, ``max_tension_N``, ``realtime_factor``.
    """
    t = log.column("t_s")
    out: dict[str, object] = {"status": status, "duration_s": float(t[-1] - t[0]) if len(t) else 0.0}
    nan = float("nan")
    if len(t) >= 3 and np.all(np.isfinite(log.column("drogue_x_m"))):
        mask, revs = revolution_window(
            t, log.column("hitch_x_m"), log.column("hitch_y_m"), settle_s=settle_s,
            max_revolutions=max_revolutions,
        )  # fmt: skip
        drogue = fit_circle(log.column("drogue_x_m")[mask], log.column("drogue_y_m")[mask])
        tow = fit_circle(log.column("hitch_x_m")[mask], log.column("hitch_y_m")[mask])
        z = log.column("drogue_z_m")[mask]
        out.update(
            drogue_radius_m=drogue.radius_m,
            drogue_center_m=list(drogue.center_m),
            drogue_fit_rms_m=drogue.rms_m,
            drogue_altitude_excursion_m=float(np.max(z) - np.min(z)),
            drogue_mean_altitude_m=float(np.mean(z)),
            towplane_radius_m=tow.radius_m,
            towplane_center_m=list(tow.center_m),
            window_s=[float(t[mask][0]), float(t[mask][-1])],
            revolutions=revs,
        )
    else:
        out.update(
            drogue_radius_m=nan, drogue_center_m=[nan, nan], drogue_fit_rms_m=nan,
            drogue_altitude_excursion_m=nan, drogue_mean_altitude_m=nan, towplane_radius_m=nan,
            towplane_center_m=[nan, nan], window_s=[nan, nan], revolutions=0,
        )  # fmt: skip

    def finite_extreme(name: str, fn) -> float:
        col = log.column(name) if len(t) else np.zeros(0)
        col = col[np.isfinite(col)]
        return float(fn(col)) if col.size else nan

    out["max_bank_deg"] = finite_extreme("bank_deg", lambda c: np.max(np.abs(c)))
    out["min_airspeed_m_s"] = finite_extreme("airspeed_m_s", np.min)
    out["max_airspeed_m_s"] = finite_extreme("airspeed_m_s", np.max)
    out["max_tension_N"] = finite_extreme("tension_top_N", np.max)
    duration = float(out["duration_s"])
    out["wall_time_s"] = nan if wall_time_s is None else float(wall_time_s)
    out["realtime_factor"] = duration / wall_time_s if wall_time_s else nan
    return out


# --------------------------------------------------------------------------- golden comparison
@dataclass(frozen=True)
class Tolerance:
    """Allowed difference |a - b| <= abs_tol + rel_tol * |reference|."""

    abs_tol: float
    rel_tol: float = 0.0

    def allowed(self, reference: np.ndarray) -> np.ndarray:
        """The allowed difference for each reference value."""
        return self.abs_tol + self.rel_tol * np.abs(reference)


@dataclass
class ColumnDifference:
    """The largest difference in one column."""

    column: str
    max_difference: float
    time_s: float
    reference_value: float
    candidate_value: float
    ratio: float  # max over samples of |difference| / allowed; > 1 fails


@dataclass
class Comparison:
    """Result of :func:`compare_tables`.

    Attributes
    ----------
    passed : bool
    worst : ColumnDifference or None
        The column with the largest difference relative to its tolerance.
    columns : dict
        Per-column :class:`ColumnDifference`.
    missing : list of str
        Columns with a tolerance that one of the tables lacks (a failure).
    """

    passed: bool
    worst: ColumnDifference | None
    columns: dict[str, ColumnDifference] = field(default_factory=dict)
    missing: list[str] = field(default_factory=list)

    def report(self) -> str:
        """One line per failing column, then the worst difference."""
        lines = [f"missing column {name}" for name in self.missing]
        for d in self.columns.values():
            if d.ratio > 1.0:
                lines.append(
                    f"{d.column}: |diff| {d.max_difference:.6g} at t = {d.time_s:.3f} s "
                    f"(reference {d.reference_value:.6g}, got {d.candidate_value:.6g}, "
                    f"{d.ratio:.2f} x tolerance)"
                )
        if self.worst is not None:
            w = self.worst
            lines.append(
                f"largest difference: {w.column} {w.max_difference:.6g} at t = {w.time_s:.3f} s "
                f"({w.ratio:.3f} x tolerance)"
            )
        return "\n".join(lines)


def compare_tables(
    reference: Mapping[str, np.ndarray],
    candidate: Mapping[str, np.ndarray],
    tolerances: Mapping[str, Tolerance | float],
    *,
    time_column: str = "t_s",
) -> Comparison:
    """Compare two time-series tables column by column.

    The candidate is linearly interpolated onto the reference times inside the common time span
    (so that tables written at different rates compare). A NaN on one side and not on the other
    is an infinite difference.

    Parameters
    ----------
    reference, candidate : mapping of column name -> array
        Both need `time_column`.
    tolerances : mapping of column name -> Tolerance or float
        The columns to compare; a float is an absolute tolerance.
    time_column : str

    Returns
    -------
    Comparison
    """
    t_ref = np.asarray(reference[time_column], float)
    t_can = np.asarray(candidate[time_column], float)
    inside = (t_ref >= t_can[0] - 1e-9) & (t_ref <= t_can[-1] + 1e-9)
    times = t_ref[inside]
    same_grid = t_can.shape == t_ref.shape and np.array_equal(t_can, t_ref)
    columns: dict[str, ColumnDifference] = {}
    missing: list[str] = []
    for name, tol in tolerances.items():
        if name not in reference or name not in candidate:
            missing.append(name)
            continue
        tol = tol if isinstance(tol, Tolerance) else Tolerance(float(tol))
        ref = np.asarray(reference[name], float)[inside]
        can_full = np.asarray(candidate[name], float)
        can = can_full[inside] if same_grid else np.interp(times, t_can, can_full)
        diff = np.abs(can - ref)
        both_nan = np.isnan(can) & np.isnan(ref)
        diff = np.where(both_nan, 0.0, np.where(np.isnan(diff), np.inf, diff))
        allowed = tol.allowed(np.nan_to_num(ref))
        safe = np.where(allowed > 0, allowed, 1.0)
        ratio = np.where(allowed > 0, diff / safe, np.where(diff > 0, np.inf, 0.0))
        if ratio.size == 0:
            continue
        i = int(np.argmax(ratio))
        columns[name] = ColumnDifference(name, float(diff[i]), float(times[i]), float(ref[i]), float(can[i]),
                                         float(ratio[i]))  # fmt: skip
    worst = max(columns.values(), key=lambda d: d.ratio) if columns else None
    passed = not missing and all(d.ratio <= 1.0 for d in columns.values()) and bool(times.size)
    return Comparison(passed, worst, columns, missing)


def tolerances_from_mapping(spec: Mapping[str, Sequence[float] | float]) -> dict[str, Tolerance]:
    """Tolerances from JSON-style data: ``{"col": abs}`` or ``{"col": [abs, rel]}``."""
    out = {}
    for name, value in spec.items():
        if isinstance(value, int | float):
            out[name] = Tolerance(float(value))
        else:
            out[name] = Tolerance(*map(float, value))
    return out
