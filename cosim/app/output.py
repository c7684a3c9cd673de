"""What every job writes and returns: the JSON payload, its files and the exit code.

Each job (one module per command: :mod:`.equilibrium_job`, :mod:`.plan_job`, :mod:`.run_job`,
:mod:`.sweep_job`) takes a validated :class:`cosim.app.scenario.Scenario`, checks its output
directory before any work (:func:`prepare_output`), writes its files there, and returns a
:class:`JobResult`.

An output folder is checked before any work (:func:`prepare_output`): it can be created and
written, no entry in it is a symbolic link (a file written there would be written through the
link, elsewhere), and every file the job will write there has a path the file system accepts
(:data:`MAX_FILE_NAME` characters below the deepest folder the job makes). While a job writes
into a folder it holds the folder's lock (:class:`FolderLock`, ``DIR/cosim.lock``): a second
run, plan or sweep into the same folder is refused.

JSON is strict (RFC 8259): a number that is missing, NaN or infinite is written as ``null``
(:func:`json_ready`), so every file and every ``--json`` output parses with any JSON reader.
Names that become parts of file paths (scenario and sweep names, metric names) go through
:func:`safe_name`, so that nothing is written outside the output directory.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cosim.errors import InputError
from cosim.physics.storage import json_ready, make_writable_directory, to_json, write_json

__all__ = [
    "MAX_FILE_NAME", "FolderLock", "JobResult", "json_ready", "prepare_output", "safe_name", "to_json",
    "write_json",
]  # fmt: skip

#: The longest name of a file that a job writes (temporary names included), for the path check.
MAX_FILE_NAME = 80
#: Where the file system does not say: the usual limits of a path and of one name [bytes].
_PATH_MAX, _NAME_MAX = 4096, 255


@dataclass
class JobResult:
    """What a job returns to the CLI: the JSON payload, a human-readable text and the exit code."""

    payload: dict[str, Any]
    text: str = ""
    exit_code: int = 0




_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")


def safe_name(text: str, default: str = "unnamed") -> str:
    r"""`text` as one safe file-name component: letters, digits, ``.``, ``_`` and ``-`` only.

    Other characters (``/``, ``\\``, spaces, ...) and runs of dots become ``_``, and dots, dashes
    and underscores are stripped from both ends, so that the name can neither climb out of a
    folder (``..``) nor hide or look like an option. An empty result gives `default`.
    """
    cleaned = re.sub(r"\.{2,}", "_", _UNSAFE.sub("_", str(text)))
    cleaned = re.sub(r"_{2,}", "_", cleaned).strip("._-")
    return cleaned[:120] or default


def prepare_output(directory: Path | str, option: str = "-o", *, below: str = "") -> Path:
    """Check that `directory` can hold the job's files, before any work is done.

    Creates the directory (and its parents) if needed and writes and removes a probe file.

    Parameters
    ----------
    directory : path
        The output directory.
    option : str
        How the user named it (for the message).
    below : str
        The deepest sub-folder the job will write into (a sweep's ``cases/<id>``): the path of a
        file of :data:`MAX_FILE_NAME` characters there must be one the file system accepts.

    Returns
    -------
    Path

    Raises
    ------
    InputError
        One line naming the directory and the cause: an existing file, a folder that cannot be
        created or written, a path too long for the files the job writes there, or a symbolic
        link inside it.
    """
    path = Path(directory)
    _check_path_length(path, option, below)
    make_writable_directory(path, option)
    link = _first_link(path, depth=len(Path(below).parts) if below else 0)
    if link is not None:
        raise InputError(
            f"{option} {path}: {link} is a symbolic link (to {os.readlink(link)}); a job does not write "
            "through links: remove it or choose another folder"
        )
    return path


def _check_path_length(path: Path, option: str, below: str) -> None:
    """Refuse a folder whose files would have paths longer than the file system takes."""
    absolute = Path(os.path.abspath(path))
    existing = next((p for p in (absolute, *absolute.parents) if _exists(p)), Path("/"))
    try:
        path_max = os.pathconf(existing, "PC_PATH_MAX")
        name_max = os.pathconf(existing, "PC_NAME_MAX")
    except (OSError, ValueError, AttributeError):
        path_max, name_max = _PATH_MAX, _NAME_MAX
    parts = [*absolute.parts[1:], *Path(below).parts] if below else list(absolute.parts[1:])
    shown = str(path) if len(str(path)) <= 80 else f"...{str(path)[-60:]}"
    long_name = next((p for p in parts if len(os.fsencode(p)) > name_max), None)
    if long_name is not None:
        raise InputError(f"{option} {shown}: the name {long_name[:40]}... is longer than {name_max} bytes")
    deepest = absolute / below / ("x" * MAX_FILE_NAME) if below else absolute / ("x" * MAX_FILE_NAME)
    if len(os.fsencode(deepest)) >= path_max:
        where = f" with its {below} folders" if below else ""
        raise InputError(
            f"{option} {shown}: the path is too long for the files written there{where} "
            f"({len(os.fsencode(deepest))} bytes, the file system takes {path_max - 1})"
        )


def _exists(path: Path) -> bool:
    try:
        return path.exists()
    except OSError:  # a name too long, say: checked next
        return False


def _first_link(path: Path, depth: int) -> Path | None:
    """The first symbolic link in `path` or its sub-folders down to `depth` levels, or None.

    Those are the folders a job writes into (a sweep's ``cases/<id>``: 2); links are not followed.
    """
    for root, folders, files in os.walk(path):
        for name in sorted(folders + files):
            entry = Path(root) / name
            if entry.is_symlink():
                return entry
        if len(Path(root).relative_to(path).parts) >= depth:
            folders[:] = []  # deeper folders are not the job's
    return None


class FolderLock:
    """``DIR/cosim.lock``, held (``flock``) while a job writes into ``DIR``; the one lock of every job.

    The lock goes with the process, however it ends; the file stays (the lock is what counts).

    Parameters
    ----------
    directory : Path
    job : str
        What holds it (``"run"``, ``"sweep"``), written into the file and named to a second job.

    Raises
    ------
    InputError
        When another process holds it: one line naming that job and its pid.
    """

    NAME = "cosim.lock"

    def __init__(self, directory: Path, job: str = "job") -> None:
        import fcntl

        self.path = Path(directory) / self.NAME
        self._handle = open(self.path, "a+")
        try:
            fcntl.flock(self._handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._handle.seek(0)
            holder = self._handle.read().strip() or "job (pid unknown)"
            self._handle.close()
            raise InputError(
                f"-o {directory}: another {holder} is writing into this folder; wait for it or "
                "choose another folder"
            ) from None
        self._handle.seek(0)
        self._handle.truncate()
        self._handle.write(f"{job} (pid {os.getpid()})")
        self._handle.flush()

    def release(self) -> None:
        """Unlock (the file stays)."""
        if not self._handle.closed:
            self._handle.close()

    def __enter__(self) -> FolderLock:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()
