"""The disk cache of optimised wind orbits: its key, its entries checked before use, atomic writes.

An entry is ``wind_orbits/<key>.json`` in :func:`cosim.physics.storage.cache_directory`, keyed
(:func:`cache_key`) by everything the optimum depends on:

- the inputs: the cable, drogue and air (the nominal orbit's fingerprint), the limits, the
  command's optimiser keys and the starting orbit;
- the source of the code that computes it (every module of :mod:`cosim.planning` and
  :mod:`cosim.physics`, :func:`cosim.physics.storage.source_digest`) and the versions of numpy,
  scipy and numba, so that an edit of the optimiser or of the limits never reuses an old optimum;
- :data:`CACHE_VERSION`, the layout of an entry.

An entry is read back only when it is whole (:func:`read_entry`): an object of this layout,
claiming the key it is stored under, every number finite and of its type, the cable state of
the cable's shape. Anything else is reported in one line, removed and computed again. Entries
are written to a temporary file and renamed into place (:func:`write_entry`), so that an
interrupted job leaves no half entry.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from cosim.physics.storage import (
    cache_directory,
    discard_entry,
    identity_key,
    is_finite_number,
    json_ready,
    package_versions,
    read_cache_entry,
    source_digest,
    store_entry,
)

__all__ = ["CACHE_VERSION", "SOURCE_GLOBS", "cache_key", "entry_path", "read_entry", "write_entry"]

#: The layout of an entry (4: the key stored in the entry, the code digest in the key).
CACHE_VERSION = 4
#: Source files whose content enters the key (globs relative to the package root).
SOURCE_GLOBS = ("physics/**/*.py", "planning/**/*.py")
#: Packages whose versions enter the key.
PACKAGES = ("numpy", "scipy", "numba")
#: The optimiser's counters kept with an entry, and the test each must pass.
_FACTS: dict[str, Callable[[Any], bool]] = {
    "success": lambda v: isinstance(v, bool),
    "message": lambda v: isinstance(v, str),
    "iterations": lambda v: _is_count(v),
    "jacobians": lambda v: _is_count(v),
    "forward_runs": lambda v: _is_count(v),
    "wall_time_s": lambda v: is_finite_number(v) and v >= 0.0,
    "history": lambda v: isinstance(v, list) and all(isinstance(row, dict) for row in v),
}


def cache_key(inputs: Mapping[str, Any]) -> str:
    """The key (hex SHA-256) of an optimum of these `inputs` (plain data), with the code and versions."""
    identity = {
        "format": CACHE_VERSION,
        "inputs": json_ready(dict(inputs)),
        "code": source_digest(SOURCE_GLOBS),
        "versions": package_versions(PACKAGES),
    }
    return identity_key(identity)


def entry_path(key: str) -> Path:
    """Where the entry of `key` is (or would be) stored."""
    return cache_directory() / "wind_orbits" / f"{key[:20]}.json"


def read_entry(
    path: Path, key: str, *, links: int, harmonics: int, report: Callable[[str], None]
) -> dict[str, Any] | None:
    """The entry stored at `path` when it is whole and claims `key`; None when absent or not valid.

    Parameters
    ----------
    path : Path
    key : str
        The key the entry must claim (:func:`cache_key`).
    links : int
        The cable's links: the stored cable state is (links, 3) positions and velocities.
    harmonics : int
        The orbit's harmonics: its coefficients are (2 harmonics + 1, 3).
    report : callable
        Told, in one line, why an entry is not used; the entry is then removed.

    Returns
    -------
    dict or None
        ``orbit`` (a :meth:`FourierOrbit.to_dict` form), ``positions_m`` and ``velocities_m_s``
        (arrays) and the optimiser's counters.
    """
    try:
        data = read_cache_entry(path, key, CACHE_VERSION)
        return None if data is None else _checked(data, links, harmonics)
    except (ValueError, TypeError, KeyError, AttributeError) as exc:
        return _discard(path, " ".join(str(exc).split()) or type(exc).__name__, report)


def write_entry(path: Path, key: str, entry: Mapping[str, Any], report: Callable[[str], None]) -> bool:
    """Store `entry` under `key` at `path` atomically; a cache that cannot be written is reported."""
    return store_entry(path, key, CACHE_VERSION, dict(entry), "wind orbit", report)


# ------------------------------------------------------------------------------------ internals
def _checked(data: dict[str, Any], links: int, harmonics: int) -> dict[str, Any]:
    """The entry's orbit, cable state and counters, each checked (the envelope already is)."""
    orbit = data["orbit"]
    if not isinstance(orbit, dict):
        raise ValueError("orbit is not an object")
    for name in ("t0_s", "period_s"):
        if not is_finite_number(orbit.get(name)):
            raise ValueError(f"orbit.{name} is {orbit.get(name)!r}, not a finite number")
    if not orbit["period_s"] > 0.0:
        raise ValueError(f"orbit.period_s is {orbit['period_s']!r}, not positive")
    if orbit.get("harmonics") != harmonics or not _is_count(orbit.get("harmonics")):
        raise ValueError(f"orbit.harmonics is {orbit.get('harmonics')!r}, not {harmonics}")
    entry = {"orbit": {**orbit, "coefficients_m": _array(orbit, "coefficients_m", (2 * harmonics + 1, 3))}}
    for name in ("positions_m", "velocities_m_s"):
        entry[name] = _array(data, name, (links, 3))
    for name, test in _FACTS.items():
        if not test(data[name]):
            raise ValueError(f"{name} is {data[name]!r}, not of its type")
        entry[name] = data[name]
    return entry


def _array(data: Mapping[str, Any], name: str, shape: tuple[int, int]) -> np.ndarray:
    """`data[name]` as a float array of `shape`, every element a finite JSON number."""
    rows = data[name]
    if not (isinstance(rows, list) and len(rows) == shape[0]
            and all(isinstance(r, list) and len(r) == shape[1] for r in rows)):  # fmt: skip
        raise ValueError(f"{name} is not a {shape[0]} x {shape[1]} table")
    if not all(is_finite_number(v) for r in rows for v in r):
        raise ValueError(f"{name} holds a value that is not a finite number")
    return np.asarray(rows, dtype=float)


def _is_count(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def _discard(path: Path, why: str, report: Callable[[str], None]) -> None:
    discard_entry(path, "wind orbit", why, "optimising again", report)
