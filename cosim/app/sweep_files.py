"""What a sweep keeps in its folder: the case statuses, the sweep it belongs to and ``results.csv``.

The folder's lock is every job's (:class:`cosim.app.output.FolderLock`).
"""

from __future__ import annotations

import csv
import json
import os
from collections.abc import Iterable, Mapping
from enum import StrEnum
from pathlib import Path

from cosim.app.output import FolderLock, write_json
from cosim.app.sweep_definition import Sweep
from cosim.errors import InputError

__all__ = ["FINISHED", "OWNER_FILE", "STATUSES", "CaseStatus", "FolderLock", "ResultsTable", "claim_folder"]


class CaseStatus(StrEnum):
    """The status of a sweep case (the ``status`` column of ``results.csv``)."""

    OK = "ok"
    INFEASIBLE = "infeasible"  # the job answered, and the answer is infeasible
    INVALID = "invalid"  # the case's scenario is bad input
    STOPPED = "stopped"  # a run that stopped early (slack, stall, saturation): a failed flight
    ERROR = "error"  # an internal failure


STATUSES = tuple(CaseStatus)
#: Statuses of a case that a rerun does not compute again.
FINISHED = (CaseStatus.OK, CaseStatus.INFEASIBLE, CaseStatus.INVALID, CaseStatus.STOPPED)


# --------------------------------------------------------------------------- the sweep it belongs to
#: The file of a sweep's folder that names the sweep it belongs to (its definition's digest).
OWNER_FILE = "sweep.json"


def claim_folder(out: Path, sweep: Sweep) -> None:
    """Make `out` the folder of `sweep`, or refuse it when it holds another sweep's results.

    The folder keeps the digest of the definition of the sweep that made it (:data:`OWNER_FILE`,
    :meth:`Sweep.digest`); a folder with another digest, or with a ``results.csv`` and no digest,
    belongs to another sweep, and no option (``--retry-failed`` included) writes into it.

    Raises
    ------
    InputError
        One line naming the folder and the sweep it belongs to.
    """
    digest = sweep.digest()
    owner_file = out / OWNER_FILE
    if owner_file.exists():
        try:
            owner = json.loads(owner_file.read_text())
        except (OSError, UnicodeDecodeError, ValueError):
            owner = None
        if not isinstance(owner, dict) or not isinstance(owner.get("definition"), str):
            raise InputError(f"-o {out}: {owner_file.name} is not a sweep's record; choose another folder")
        if owner["definition"] != digest:
            raise InputError(
                f"-o {out}: the folder holds the results of another sweep ({owner.get('sweep')!r} from "
                f"{owner.get('source')}); a folder belongs to one sweep: choose another folder"
            )
        return
    if (out / "results.csv").exists():
        raise InputError(
            f"-o {out}: the folder holds a results.csv of a sweep whose definition is not recorded; "
            "choose another folder"
        )
    write_json(owner_file, {"definition": digest, "sweep": sweep.name, "source": str(sweep.source)})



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
        return repr(float(value))  # a numpy float's own repr is "np.float64(...)"
    return str(value)
