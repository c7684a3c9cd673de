"""What every job writes and returns: the JSON payload, its files and the exit code.

Each job (one module per command: :mod:`.equilibrium_job`, :mod:`.plan_job`, :mod:`.run_job`,
:mod:`.sweep_job`) takes a validated :class:`cosim.app.scenario.Scenario`, checks its output
directory before any work (:func:`prepare_output`), writes its files there, and returns a
:class:`JobResult`.

JSON is strict (RFC 8259): a number that is missing, NaN or infinite is written as ``null``
(:func:`json_ready`), so every file and every ``--json`` output parses with any JSON reader.
Names that become parts of file paths (scenario and sweep names, metric names) go through
:func:`safe_name`, so that nothing is written outside the output directory.
"""

from __future__ import annotations

import re
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cosim.errors import InputError
from cosim.physics.storage import json_ready, to_json, write_json

__all__ = ["JobResult", "json_ready", "prepare_output", "safe_name", "to_json", "write_json"]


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


def prepare_output(directory: Path | str, option: str = "-o") -> Path:
    """Check that `directory` can hold the job's files, before any work is done.

    Creates the directory (and its parents) if needed and writes and removes a probe file.

    Parameters
    ----------
    directory : path
        The output directory.
    option : str
        How the user named it (for the message).

    Returns
    -------
    Path

    Raises
    ------
    InputError
        One line naming the directory and the cause: an existing file, a folder that cannot be
        created, or one that cannot be written.
    """
    path = Path(directory)
    if path.exists() and not path.is_dir():
        raise InputError(f"{option} {path}: exists and is not a directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path, prefix=".cosim-probe-"):
            pass
    except OSError as exc:
        raise InputError(f"{option} {path}: cannot write there: {exc.strerror or exc}") from None
    return path
