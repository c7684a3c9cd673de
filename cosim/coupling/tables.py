"""CSV tables read back from disk and checked before they are trusted (plan folders, run folders).

:func:`read_checked_table` reads a numeric CSV with a header row (:func:`cosim.coupling.runlog.
write_table`'s format) and refuses, in one line naming the file, whatever cannot be flown or drawn:
an empty or header-only file, a row of the wrong length, a value that is not a number, NaN or
infinity, a missing column, a time column that does not increase, and a file with more rows than
asked. The size is bounded *before* the file is read: a row of k numbers takes at most
k * :data:`MAX_BYTES_PER_VALUE` bytes, so a file larger than that many rows is refused from its size.
"""

from __future__ import annotations

import csv
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from cosim.errors import InputError

__all__ = ["MAX_BYTES_PER_VALUE", "read_checked_table"]

#: The most bytes one number and its separator take in a table (repr of a float: at most 24).
MAX_BYTES_PER_VALUE = 32


def read_checked_table(
    path: Path,
    *,
    required: Iterable[str] = (),
    max_rows: int | None = None,
    increasing: str | None = None,
    finite: Iterable[str] | None = None,
    label: str = "",
) -> dict[str, np.ndarray]:
    """The columns of a numeric CSV, each a float array, after every check of the module docstring.

    Parameters
    ----------
    path : Path
    required : iterable of str
        Columns that must be there.
    max_rows : int, optional
        Most data rows allowed (checked from the file's size before it is read, then counted).
    increasing : str, optional
        A column whose values must increase strictly (a time column).
    finite : iterable of str, optional
        The columns that must hold finite numbers only (default: every column).
    label : str
        Put before the file's name in the message (``"--plan DIR"``, ``"animate"``).

    Raises
    ------
    InputError
        One line: the label, the file and what is wrong with it.
    """
    path = Path(path)
    where = f"{label}: {path}" if label else str(path)
    try:
        with open(path, newline="") as handle:
            header = handle.readline()
            names = next(csv.reader([header]), [])
            if not names:
                raise InputError(f"{where}: the file is empty (no header row)")
            if max_rows is not None:
                body = path.stat().st_size - len(header.encode())
                if body / (len(names) * MAX_BYTES_PER_VALUE) > max_rows:
                    raise InputError(
                        f"{where}: {path.stat().st_size / 1e6:.3g} MB holds more than {max_rows:.0e} rows; "
                        "refused before reading it"
                    )
            rows = _rows(csv.reader(handle), len(names), max_rows, where)
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{where}: cannot be read: {getattr(exc, 'strerror', None) or exc}") from None
    if not rows:
        raise InputError(f"{where}: no data rows (only a header)")
    missing = [name for name in required if name not in names]
    if missing:
        raise InputError(f"{where}: no column {', '.join(missing)}")
    data = np.array(rows, float)
    checked = names if finite is None else list(finite)
    bad = ~np.isfinite(data) & np.isin(names, checked)[None, :]
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise InputError(f"{where}: column {names[col]} is {data[row, col]} in data row {row + 1}")
    table = {name: data[:, i] for i, name in enumerate(names)}
    if increasing is not None and increasing in table:
        steps = np.diff(table[increasing])
        if (steps <= 0).any():
            row = int(np.argmax(steps <= 0)) + 2
            raise InputError(f"{where}: column {increasing} does not increase (data row {row})")
    return table


def _rows(reader: Iterable[list[str]], width: int, max_rows: int | None, where: str) -> list[list[float]]:
    rows: list[list[float]] = []
    for number, row in enumerate(reader, start=1):
        if not row:
            continue
        if len(row) != width:
            raise InputError(f"{where}: data row {number} has {len(row)} values, the header {width}")
        try:
            values = [float(v) for v in row]
        except ValueError:
            raise InputError(f"{where}: data row {number} holds a value that is not a number") from None
        rows.append(values)
        if max_rows is not None and len(rows) > max_rows:
            raise InputError(f"{where}: more than {max_rows:.0e} rows")
    return rows
