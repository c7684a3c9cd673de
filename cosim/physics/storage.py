"""On-disk storage shared by every layer: the cache folder rule and strict JSON.

- The per-user cache folder of cosim, one rule for every disk cache (autopilot designs, wind
  orbits): ``$COSIM_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/cosim``, else ``~/.cache/cosim``
  (:func:`cache_directory`); each cache keeps its files in its own sub-folder.
- Strict JSON (RFC 8259): a number that is missing, NaN or infinite is written as ``null``
  (:func:`json_ready`), so every file parses with any JSON reader.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["CACHE_DIRECTORY_ENV", "cache_directory", "json_ready", "to_json", "write_json"]

#: Environment variable naming the cache directory.
CACHE_DIRECTORY_ENV = "COSIM_CACHE_DIR"


def cache_directory() -> Path:
    """The per-user cache directory of cosim (not created here)."""
    explicit = os.environ.get(CACHE_DIRECTORY_ENV)
    if explicit:
        return Path(explicit).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "cosim"


def json_ready(value: Any) -> Any:
    """`value` with numpy scalars and arrays, paths and tuples converted, and NaN or infinity as None.

    Parameters
    ----------
    value : any
        Nested dicts, lists, tuples, numbers, strings, numpy values and paths.

    Returns
    -------
    any
        Built from dict, list, str, int, float, bool and None only; every float is finite.
    """
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_ready(value.tolist())
    if isinstance(value, np.generic):
        return json_ready(value.item())
    if isinstance(value, complex):
        return [json_ready(value.real), json_ready(value.imag)]
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Path):
        return str(value)
    if value is None or isinstance(value, str | int | bool):
        return value
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def to_json(payload: Any) -> str:
    """Strict, indented JSON text of `payload` (:func:`json_ready`; never ``NaN`` or ``Infinity``)."""
    return json.dumps(json_ready(payload), indent=2, allow_nan=False)


def write_json(path: Path, payload: dict[str, Any]) -> None:
    """Write `payload` as strict, indented JSON (numpy values converted, NaN as null).

    The file is written next to its final name and moved into place, so that a reader (or a run
    that is killed meanwhile) never sees half a file.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = to_json(payload) + "\n"
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
