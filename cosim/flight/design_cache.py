"""A disk cache of the autopilot's gains: :func:`cosim.flight.autopilot_design.design` once per design point.

The design (trim, JSBSim linearization, python-control loop shaping) takes seconds and gives the
same gains every time for the same inputs, so :func:`design_gains` keeps them on disk, keyed by
everything they depend on:

- the arguments of :func:`~cosim.flight.autopilot_design.design` as it is called, defaults
  filled in (the aircraft, the trim condition, the tow force, the time step);
- the content of the aircraft's directory (its JSBSim XML);
- the source of the code that computes them (every module of :mod:`cosim.flight` and the
  atmosphere of :mod:`cosim.physics`), and the versions of JSBSim, python-control, numpy and
  scipy.

A cached entry is a small JSON file in :func:`cache_directory` (``$COSIM_CACHE_DIR``, else
``$XDG_CACHE_HOME/cosim``, else ``~/.cache/cosim``) under ``autopilot-design/``. The gains are
stored as exact decimal representations of their floats, so a cached design flies bit for bit
like a fresh one. ``COSIM_FRESH_DESIGN=1`` (or ``fresh=True``, ``cosim run --fresh-design``)
designs afresh and replaces the entry. The margin analysis is not part of it: it is a report
(``python -m cosim.flight.autopilot_design``), not needed to fly.
"""

from __future__ import annotations

import dataclasses
import hashlib
import inspect
import json
import os
import sys
import tempfile
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from cosim.flight import autopilot_design
from cosim.flight.design_verdict import DesignRejectedError, DesignVerdict
from cosim.flight.gains import AircraftModel, AutopilotTuning, LoopGains
from cosim.flight.towplane import default_aircraft_dir
from cosim.physics.storage import (  # noqa: F401  (the one folder rule)
    CACHE_DIRECTORY_ENV,
    cache_directory,
    is_finite_number,
    package_versions,
    source_digest,
)

#: Environment variable that, set to 1 (or yes, true), makes every design fresh.
FRESH_DESIGN_ENV = "COSIM_FRESH_DESIGN"
#: Bump when the layout of an entry changes (5: the loop gains and the aircraft model apart,
#: and the design's stability verdict kept with them; 6: the key the entry claims).
FORMAT_VERSION = 6
#: Packages whose versions enter the key.
_PACKAGES = ("jsbsim", "control", "numpy", "scipy")
#: Source files whose content enters the key: the flight layer and the atmosphere.
_SOURCE_GLOBS = ("flight/*.py", "physics/atmosphere.py")


def fresh_requested() -> bool:
    """True when :data:`FRESH_DESIGN_ENV` asks for fresh designs."""
    return os.environ.get(FRESH_DESIGN_ENV, "").strip().lower() in ("1", "yes", "true", "on")


def design_arguments(*args: Any, **kwargs: Any) -> dict[str, Any]:
    """The arguments of a call of :func:`~cosim.flight.autopilot_design.design` by name, with defaults."""
    bound = inspect.signature(autopilot_design.design).bind(*args, **kwargs)
    bound.apply_defaults()
    arguments = dict(bound.arguments)
    arguments.pop("margins", None)  # a report, not an input of the gains
    return arguments


def design_key(arguments: dict[str, Any]) -> str:
    """The cache key (hex SHA-256) of a design with these :func:`design_arguments`."""
    model = str(arguments.get("model", "towplane"))
    aircraft = Path(arguments.get("aircraft_dir") or default_aircraft_dir()) / model
    identity = {
        "format": FORMAT_VERSION,
        "arguments": {name: _plain(value) for name, value in sorted(arguments.items())},
        "aircraft": _tree_digest(aircraft),
        "code": _code_digest(),
        "versions": _versions(),
    }
    text = json.dumps(identity, sort_keys=True, allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()


def design_gains(*args: Any, fresh: bool | None = None, **kwargs: Any) -> AutopilotTuning:
    """The gains of ``design(*args, **kwargs)``, from the disk cache when it holds them.

    Parameters
    ----------
    *args, **kwargs
        As for :func:`cosim.flight.autopilot_design.design`.
    fresh : bool, optional
        Design afresh and replace the cached entry; default :func:`fresh_requested`.

    Returns
    -------
    AutopilotTuning
        Exactly the gains the design gives. A design that is not cached is announced on stderr
        with its duration; a cache that cannot be written is reported there and the gains are
        returned all the same. A cached entry is used only when it is whole (every gain a finite
        number), claims the key it is stored under and its stored verdict accepts it; any other
        entry is reported, removed and designed afresh.

    Raises
    ------
    cosim.flight.design_verdict.DesignRejectedError
        When the design is refused (:mod:`cosim.flight.design_verdict`); it is not cached.
    """
    arguments = design_arguments(*args, **kwargs)
    path = entry_path(arguments)
    if fresh is None:
        fresh = fresh_requested()
    if not fresh:
        cached = _read(path)
        if cached is not None:
            return cached
    _note(f"autopilot design: {'fresh' if fresh else 'not cached'}, designing (python-control)...")
    start = time.perf_counter()
    # Raises DesignRejectedError for a design that must not fly: nothing is then written.
    gains, verdict = autopilot_design.design(**arguments, margins=False)
    stored = _write(path, gains, verdict, arguments)
    where = f"cached in {path.parent}" if stored else "not cached"
    _note(f"autopilot design: done in {time.perf_counter() - start:.1f} s ({where})")
    return gains


def design_gains_at(
    point: autopilot_design.OperatingPoint,
    model: str = "towplane",
    dt_s: float = 1.0 / 120.0,
    *,
    fresh: bool | None = None,
) -> AutopilotTuning:
    """:func:`design_gains` at an operating point (the arguments of `autopilot_design.design_at`)."""
    return design_gains(
        model, point.radius_m, point.airspeed_m_s, point.altitude_m, point.tow_tension_N,
        point.tow_depression_rad, point.tow_inward_rad, dt_s, fresh=fresh,
    )  # fmt: skip


def entry_path(arguments: dict[str, Any]) -> Path:
    """Where the entry of a design with these :func:`design_arguments` is (or would be) stored."""
    return cache_directory() / "autopilot-design" / f"{design_key(arguments)}.json"


def is_cached(*args: Any, **kwargs: Any) -> bool:
    """True when the design of these arguments is in the cache (and fresh designs are not asked for)."""
    return not fresh_requested() and _read(entry_path(design_arguments(*args, **kwargs))) is not None


# ------------------------------------------------------------------------------------ internals
def _read(path: Path) -> AutopilotTuning | None:
    """The tuning of a valid entry; None when absent; a corrupt or refused entry is removed."""
    try:
        text = path.read_text()
    except OSError:
        return None  # absent or unreadable: design afresh
    try:
        data = json.loads(text)
        if data.get("format") != FORMAT_VERSION:
            raise ValueError(f"format {data.get('format')!r}, not {FORMAT_VERSION}")
        if data.get("key") != path.stem:
            raise ValueError("it claims another key than the one it is stored under")
        DesignVerdict.from_dict(data["verdict"]).require()
        gains = LoopGains(**_values(data["gains"], LoopGains))
        aircraft = AircraftModel(**_values(data["aircraft"], AircraftModel))
        return AutopilotTuning(gains, aircraft)
    except (ValueError, KeyError, TypeError, AttributeError, DesignRejectedError) as exc:
        _note(f"autopilot design: cached entry {path.name} is not valid ({_one_line(exc)}); removed")
        try:
            path.unlink()
        except OSError:
            pass
        return None


def _values(stored: dict[str, Any], record: type) -> dict[str, Any]:
    """A record's fields read back from JSON, every one present and a finite number."""
    names = {f.name for f in dataclasses.fields(record)}
    if set(stored) != names:
        raise ValueError(f"the {record.__name__} fields differ from this version's")
    return {name: _gain(name, value) for name, value in stored.items()}


def _gain(name: str, value: Any) -> Any:
    """A value read back from JSON: a finite float, or the engine map's (throttle, thrust) pairs."""
    if name == "thrust_map":
        return tuple((_finite(name, a), _finite(name, b)) for a, b in value)
    return _finite(name, value)


def _finite(name: str, value: Any) -> float:
    """A finite float from JSON (a boolean, string or null is not a number)."""
    if not is_finite_number(value):
        raise ValueError(f"gain {name} is {value!r}, not a finite number")
    return float(value)


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _write(path: Path, tuning: AutopilotTuning, verdict: DesignVerdict, arguments: dict[str, Any]) -> bool:
    entry = {
        "format": FORMAT_VERSION,
        "key": path.stem,
        "gains": asdict(tuning.gains),
        "aircraft": asdict(tuning.aircraft),
        "verdict": verdict.to_dict(),
        "arguments": {name: _plain(value) for name, value in arguments.items()},
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        # write and rename: readers (other runs, sweep workers) never see a partial entry
        with tempfile.NamedTemporaryFile("w", dir=path.parent, suffix=".tmp", delete=False) as handle:
            json.dump(entry, handle, indent=1)
        os.replace(handle.name, path)
        return True
    except OSError as exc:
        _note(f"autopilot design: cannot write the cache {path.parent} ({exc.strerror or exc})")
        return False


def _plain(value: Any) -> Any:
    """A JSON form of an argument that tells different values apart (floats exactly, by repr)."""
    if value is None or isinstance(value, bool | int | str):
        return value
    if isinstance(value, float | np.floating):
        return float(value)
    if isinstance(value, np.ndarray | list | tuple):
        try:
            return np.asarray(value, dtype=float).tolist()
        except (TypeError, ValueError):
            return [_plain(v) for v in value]
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    return repr(value)  # dataclasses (a wind field, say): their repr shows every field


def _tree_digest(directory: Path) -> str:
    digest = hashlib.sha256()
    for path in sorted(p for p in directory.rglob("*") if p.is_file()):
        digest.update(str(path.relative_to(directory)).encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


def _code_digest() -> str:
    """Digest of the source files the gains depend on (:func:`cosim.physics.storage.source_digest`)."""
    return source_digest(_SOURCE_GLOBS)


def _versions() -> dict[str, str]:
    """The versions of the packages the gains depend on (:func:`cosim.physics.storage.package_versions`)."""
    return package_versions(_PACKAGES)


def _note(message: str) -> None:
    sys.stderr.write(message + "\n")
    sys.stderr.flush()
