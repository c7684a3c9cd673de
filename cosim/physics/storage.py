"""On-disk storage shared by every layer: the cache folder rule and strict JSON.

- The per-user cache folder of cosim, one rule for every disk cache (autopilot designs, wind
  orbits): ``$COSIM_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/cosim``, else ``~/.cache/cosim``
  (:func:`cache_directory`); each cache keeps its files in its own sub-folder.
- Strict JSON (RFC 8259): a number that is missing, NaN or infinite is written as ``null``
  (:func:`json_ready`), so every file parses with any JSON reader; written atomically
  (:func:`write_text_atomically`: a unique temporary file renamed into place).
- What a cache entry depends on besides its inputs: the digest of the source files that compute
  it (:func:`source_digest`) and the versions of the packages it runs on (:func:`package_versions`),
  one rule for every cache.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import importlib.metadata
import json
import math
import os
import sys
import tempfile
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import IO, Any

import numpy as np

from cosim.errors import InputError

__all__ = [
    "CACHE_DIRECTORY_ENV", "atomic_open", "cache_directory", "check_cache_directory", "discard_entry",
    "identity_key", "is_finite_number", "json_ready", "open_for_streaming", "package_versions",
    "read_cache_entry", "source_digest", "store_entry", "to_json", "write_cache_entry", "write_json",
    "write_text_atomically",
]  # fmt: skip

#: The package's root folder (source paths in :func:`source_digest` are relative to it).
PACKAGE_ROOT = Path(__file__).resolve().parents[1]

#: Environment variable naming the cache directory.
CACHE_DIRECTORY_ENV = "COSIM_CACHE_DIR"


def cache_directory() -> Path:
    """The per-user cache directory of cosim (not created here)."""
    explicit = os.environ.get(CACHE_DIRECTORY_ENV)
    if explicit:
        return Path(explicit).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "cosim"


def check_cache_directory() -> Path:
    """The cache directory, checked to be a usable folder before any work (created if absent).

    Returns
    -------
    Path

    Raises
    ------
    cosim.errors.InputError
        One line naming :data:`CACHE_DIRECTORY_ENV` and the folder: a file, a folder that cannot be
        created or one that cannot be written.
    """
    folder = cache_directory()
    make_writable_directory(folder, CACHE_DIRECTORY_ENV, "the cache folder")
    return folder


def make_writable_directory(folder: Path, name: str, what: str = "the folder") -> None:
    """Create `folder` if needed and prove that a file can be written in it.

    Parameters
    ----------
    folder : pathlib.Path
    name : str
        What the user gave the folder as (an option or an environment variable), for the message.
    what : str
        What the folder is, for the message.

    Raises
    ------
    cosim.errors.InputError
        One line naming `name` and the folder: it exists and is not a directory, or it cannot be
        created or written.
    """
    if folder.exists() and not folder.is_dir():
        raise InputError(f"{name} {folder}: {what} exists and is not a directory")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".cosim-probe-"):
            pass
    except OSError as exc:
        raise InputError(f"{name} {folder}: cannot write {what}: {exc.strerror or exc}") from None


@functools.cache
def source_digest(patterns: tuple[str, ...]) -> str:
    """SHA-256 of the package's source files matching `patterns` (globs relative to the package root).

    Computed once per process and pattern set (the code does not change while it runs); a cache
    keyed on it is invalidated by any edit of the code that computes its entries.
    """
    digest = hashlib.sha256()
    for pattern in patterns:
        for path in sorted(PACKAGE_ROOT.glob(pattern)):
            relative = path.relative_to(PACKAGE_ROOT).as_posix()
            digest.update(relative.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


def identity_key(identity: Any) -> str:
    """The hex SHA-256 of `identity` (plain data, :func:`json_ready`) as sorted-key JSON: a cache's key.

    The same data gives the same key in every process and on every machine.
    """
    text = json.dumps(json_ready(identity), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def package_versions(names: Iterable[str]) -> dict[str, str]:
    """The installed version of each package (``"absent"`` when not installed)."""
    versions = {}
    for name in names:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = "absent"
    return versions


def is_finite_number(value: object) -> bool:
    """True for a finite int or float that is not a boolean: a number read from a file that can be trusted."""
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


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
    write_text_atomically(Path(path), to_json(payload) + "\n")


def read_cache_entry(path: Path, key: str, version: int) -> dict[str, Any] | None:
    """A disk-cache entry at `path` of layout `version` that claims `key`; None when there is none.

    The envelope every cache of cosim writes (:func:`write_cache_entry`): a JSON object with its
    ``format`` and its ``key``; the cache checks the rest.

    Raises
    ------
    ValueError
        Why the entry cannot be used, in one line: it cannot be read, is not a JSON object, has
        another layout or claims another key.
    """
    try:
        text = Path(path).read_text()
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"cannot be read ({exc})") from None
    data = json.loads(text)
    if not isinstance(data, dict):
        raise ValueError(f"not a JSON object but {type(data).__name__}")
    if data.get("format") != version:
        raise ValueError(f"format {data.get('format')!r}, not {version}")
    if data.get("key") != key:
        raise ValueError("it claims another key than the one it is stored under")
    return data


def write_cache_entry(path: Path, key: str, version: int, entry: dict[str, Any]) -> None:
    """Store `entry` with its envelope (``format``, ``key``) at `path`, atomically (strict JSON).

    Raises
    ------
    OSError
        When the cache cannot be written (the cache reports it and carries on).
    """
    write_text_atomically(Path(path), to_json({"format": version, "key": key, **entry}) + "\n")


def store_entry(
    path: Path,
    key: str,
    version: int,
    entry: dict[str, Any],
    what: str,
    report: Callable[[str], None] | None = None,
) -> bool:
    """:func:`write_cache_entry`, and a cache that cannot be written said in one line (one rule).

    Parameters
    ----------
    path, key, version, entry
        As :func:`write_cache_entry`.
    what : str
        The cache's name (``"wind orbit"``).
    report : callable, optional
        Where the line goes (default: stderr).

    Returns
    -------
    bool
        Whether the entry was written.
    """
    try:
        write_cache_entry(path, key, version, entry)
        return True
    except OSError as exc:
        why = exc.strerror or exc
        _say(f"{what}: cannot write the cache {Path(path).parent} ({why}); not cached", report)
        return False


def discard_entry(
    path: Path, what: str, why: str, retry: str, report: Callable[[str], None] | None = None
) -> None:
    """Say in one line why a cache entry is not used, and remove it (one rule for every cache).

    Parameters
    ----------
    path : Path
        The entry.
    what, why, retry : str
        The cache's name (``"wind orbit"``), the reason, and what is done instead
        (``"optimising again"``).
    report : callable, optional
        Where the line goes (default: stderr).
    """
    _say(f"{what}: cached entry {path.name} is not valid ({why}); removed, {retry}", report)
    with contextlib.suppress(OSError):
        path.unlink()


def _say(line: str, report: Callable[[str], None] | None) -> None:
    """`line` to `report`, or to stderr when there is none."""
    if report is None:
        print(line, file=sys.stderr)
    else:
        report(line)


def write_text_atomically(path: Path, text: str) -> None:
    """Write `text` to a temporary file next to `path` and rename it into place (:func:`atomic_open`)."""
    with atomic_open(path) as handle:
        handle.write(text)


@contextlib.contextmanager
def atomic_open(path: Path, newline: str | None = None) -> Iterator[IO[str]]:
    """A text file to write that appears at `path` only when whole (temporary file and rename).

    Two writers never share the temporary file, and a writer that is killed leaves at most a
    hidden ``.*.tmp`` file, never half of `path`. A symbolic link at `path` is replaced by the
    file, not followed.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle = tempfile.NamedTemporaryFile("w", dir=path.parent, prefix=f".{path.name}.", suffix=".tmp",
                                         delete=False, newline=newline)  # fmt: skip
    try:
        with handle:
            yield handle
        os.replace(handle.name, path)
    except BaseException:
        Path(handle.name).unlink(missing_ok=True)
        raise


def open_for_streaming(path: Path, newline: str | None = None) -> IO[str]:
    """`path` opened to be written as a job goes (emptied); a symbolic link there is replaced."""
    path = Path(path)
    if path.is_symlink():
        path.unlink()
    return open(path, "w", newline=newline)
