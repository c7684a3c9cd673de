"""What every job writes and returns: the JSON payload, its files and the exit code.

Each job (one module per command: :mod:`.equilibrium_job`, :mod:`.plan_job`, :mod:`.run_job`,
:mod:`.sweep_job`) takes a validated :class:`cosim.app.scenario.Scenario`, writes its files into
an output directory when one is given, and returns a :class:`JobResult`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np


@dataclass
class JobResult:
    """What a job returns to the CLI: the JSON payload, a human-readable text and the exit code."""

    payload: dict[str, Any]
    text: str = ""
    exit_code: int = 0


def json_default(value: Any) -> Any:
    """JSON encoding of numpy scalars and arrays and of paths (the ``default`` of :func:`json.dumps`)."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def write_json(path: Path, payload: dict[str, Any]) -> None:
    """Write `payload` as indented JSON (numpy values converted)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(payload, indent=2, default=json_default) + "\n")
