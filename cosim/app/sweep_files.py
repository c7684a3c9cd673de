"""What a sweep keeps in its folder: the case statuses, the folder's lock and ``results.csv``."""

from __future__ import annotations

import csv
import os
from collections.abc import Iterable, Mapping
from enum import StrEnum
from pathlib import Path

from cosim.errors import InputError

__all__ = ["FINISHED", "STATUSES", "CaseStatus", "FolderLock", "ResultsTable"]


class CaseStatus(StrEnum):
    """The status of a sweep case (the ``status`` column of ``results.csv``)."""

    OK = "ok"
    INFEASIBLE = "infeasible"  # the job answered, and the answer is infeasible or the run stopped
    INVALID = "invalid"  # the case's scenario is bad input
    ERROR = "error"  # an internal failure


STATUSES = tuple(CaseStatus)
#: Statuses of a case that a rerun does not compute again.
FINISHED = (CaseStatus.OK, CaseStatus.INFEASIBLE, CaseStatus.INVALID)


# --------------------------------------------------------------------------- the folder
class FolderLock:
    """``DIR/sweep.lock``, held (``flock``) while a sweep writes into ``DIR``.

    Raises
    ------
    InputError
        When another process holds it: one line with that sweep's pid.
    """

    def __init__(self, directory: Path) -> None:
        import fcntl

        self.path = Path(directory) / "sweep.lock"
        self._handle = open(self.path, "a+")
        try:
            fcntl.flock(self._handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._handle.seek(0)
            holder = self._handle.read().strip() or "unknown"
            self._handle.close()
            raise InputError(
                f"-o {directory}: another sweep ({holder}) is writing into this folder; wait for it or "
                "choose another folder"
            ) from None
        self._handle.seek(0)
        self._handle.truncate()
        self._handle.write(f"pid {os.getpid()}")
        self._handle.flush()

    def release(self) -> None:
        """Unlock (the file stays; the lock is what counts)."""
        if not self._handle.closed:
            self._handle.close()


# --------------------------------------------------------------------------- the results table
class ResultsTable:
    """``results.csv``: read what is there, append rows as cases finish (flushed each time).

    Parameters
    ----------
    path : Path
    columns : list of str
    recompute : iterable of str
        Statuses whose rows are removed on opening, since their cases are computed again (so that
        no case ever has two rows).
    """

    def __init__(
        self, path: Path, columns: list[str], recompute: Iterable[str] = (CaseStatus.ERROR,)
    ) -> None:
        self.path = path
        self.columns = columns
        self.rows: dict[str, dict[str, str]] = {}
        if path.exists():
            with open(path, newline="") as handle:
                reader = csv.DictReader(handle)
                if reader.fieldnames and list(reader.fieldnames) != columns:
                    raise InputError(
                        f"{path}: its columns differ from this sweep's; choose another output directory"
                    )
                for row in reader:
                    if row.get("status") in STATUSES and None not in row.values():
                        self.rows[row["case_id"]] = row  # later rows win
        again = set(recompute)
        self.rows = {cid: row for cid, row in self.rows.items() if row["status"] not in again}
        self.rewrite(list(self.rows))  # drops a torn last line, duplicates and rows to recompute
        self._handle = open(path, "a", newline="")
        self._writer = csv.DictWriter(self._handle, columns, extrasaction="ignore")

    def finished(self) -> set[str]:
        """Ids of cases a rerun skips."""
        return set(self.rows)

    def append(self, row: Mapping[str, object]) -> None:
        """Write one row and flush it to disk."""
        clean = {k: _cell(row.get(k)) for k in self.columns}
        self._writer.writerow(clean)
        self._handle.flush()
        os.fsync(self._handle.fileno())
        self.rows[str(row["case_id"])] = clean

    def rewrite(self, order: list[str]) -> None:
        """Write the file anew (atomically): the rows of `order` first, in that order, then the others."""
        ids = [cid for cid in order if cid in self.rows] + sorted(set(self.rows) - set(order))
        tmp = self.path.with_suffix(".csv.tmp")
        with open(tmp, "w", newline="") as handle:
            writer = csv.DictWriter(handle, self.columns, extrasaction="ignore")
            writer.writeheader()
            writer.writerows(self.rows[cid] for cid in ids)
        tmp.replace(self.path)

    def close(self) -> None:
        """Close the file."""
        if hasattr(self, "_handle"):
            self._handle.close()


def _cell(value: object) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return str(value)
