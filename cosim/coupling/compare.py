"""Golden comparison of time-series tables, column by column, in the manner of JSBSim's tests.

:func:`compare_tables` compares two tables with per-column tolerances and reports the largest
difference, its column and its time.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np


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
