"""The per-user cache folder of cosim: one rule for every disk cache (designs, wind orbits).

``$COSIM_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/cosim``, else ``~/.cache/cosim``. Each cache
keeps its files in its own sub-folder.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["CACHE_DIRECTORY_ENV", "cache_directory"]

#: Environment variable naming the cache directory.
CACHE_DIRECTORY_ENV = "COSIM_CACHE_DIR"


def cache_directory() -> Path:
    """The per-user cache directory of cosim (not created here)."""
    explicit = os.environ.get(CACHE_DIRECTORY_ENV)
    if explicit:
        return Path(explicit).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "cosim"
