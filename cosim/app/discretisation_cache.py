"""A disk cache of the cable's discretisation: its n and error estimate, once per cable and orbit.

:mod:`cosim.app.discretisation` solves the nominal orbit's drogue circle at n and 2n links (and,
with ``cable.links = "auto"``, at every n of the ladder 10, 20, 40, ... before it): at the
default scenario's 80 links, five lumped equilibria up to 160 links, a tenth of a warm
``cosim run``. Its answer is a handful of numbers. An entry keeps them as found, exactly (JSON
keeps every bit of a float), so that a warm run reports the same n and estimate bit for bit.

An entry is ``discretisation/<key>.json`` in :func:`cosim.physics.storage.cache_directory`,
keyed (:func:`discretisation_key`) by everything the answer depends on: the cable, the drogue,
the atmosphere, the nominal orbit, the tolerance, the request (``auto`` up to the most links,
or a fixed n), the source of :mod:`cosim.physics` and of the ladder, and the versions of numpy,
scipy and numba. Only answers with an estimate are stored (an orbit without an equilibrium is
refused or reported, and solved again each time). An entry is used only when it is whole
(:func:`read_discretisation`); anything else is reported on stderr in one line, removed and
solved again.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import asdict
from pathlib import Path
from typing import Any

from cosim.physics.atmosphere import Atmosphere
from cosim.physics.cable import CableParameters, DrogueParameters
from cosim.physics.storage import (
    cache_directory,
    discard_entry,
    identity_key,
    is_finite_number,
    package_versions,
    read_cache_entry,
    source_digest,
    store_entry,
)

__all__ = ["CACHE_VERSION", "discretisation_key", "entry_path", "read_discretisation", "write_discretisation"]

#: The layout of an entry.
CACHE_VERSION = 1
#: Source files whose content enters the key (globs relative to the package root).
SOURCE_GLOBS = ("physics/**/*.py", "app/discretisation.py")
#: Packages whose versions enter the key.
PACKAGES = ("numpy", "scipy", "numba")
#: The fields of an entry that are radii or the estimate (finite, not negative).
NUMBERS = (
    "drogue_radius_m", "refined_drogue_radius_m", "extrapolated_drogue_radius_m", "relative_error_estimate",
)


def discretisation_key(
    cable: CableParameters,
    drogue: DrogueParameters,
    atmosphere: Atmosphere,
    orbit: Any,
    tolerance: float,
    request: tuple[str, int],
) -> str:
    """The key (hex SHA-256) of one discretisation answer.

    Parameters
    ----------
    cable, drogue, atmosphere
        The cable (its n is part of a fixed request, not of an ``auto`` one), drogue and air.
    orbit : NominalOrbit
        The orbit whose drogue radius measures the discretisation (a dataclass).
    tolerance : float
        ``cable.tolerance``.
    request : (str, int)
        ``("auto", most links)`` or ``("fixed", n)``.

    Returns
    -------
    str
    """
    setting, links = request
    identity = {
        "format": CACHE_VERSION,
        "cable": repr(cable) if setting == "fixed" else repr({**asdict(cable), "links": None}),
        "drogue": repr(drogue),
        "atmosphere": repr(atmosphere),
        "orbit": repr(orbit),
        "tolerance": float(tolerance),
        "request": [str(setting), int(links)],
        "code": source_digest(SOURCE_GLOBS),
        "versions": package_versions(PACKAGES),
    }
    return identity_key(identity)


def entry_path(key: str) -> Path:
    """Where the entry of `key` is (or would be) stored."""
    return cache_directory() / "discretisation" / f"{key[:24]}.json"


def read_discretisation(
    key: str, lumping: str, setting: str, tolerance: float, allowed_links: Collection[int]
) -> dict[str, Any] | None:
    """The stored answer under `key` as the fields of a ``Discretisation``, or None.

    Parameters
    ----------
    key : str
        :func:`discretisation_key`.
    lumping, setting, tolerance
        What the answer must say of itself (``cable.lumping``, ``"auto"`` or ``"fixed"``,
        ``cable.tolerance``).
    allowed_links : collection of int
        The n it may give (the fixed n, or the ladder's).

    Returns
    -------
    dict or None
        ``links``, ``lumping``, ``setting``, ``tolerance`` and the radii and estimate (finite,
        not negative); None if there is no entry or it is not valid (reported and removed).
    """
    try:
        data = read_cache_entry(entry_path(key), key, CACHE_VERSION)
        if data is None:
            return None
        links = data["links"]
        if not (isinstance(links, int) and not isinstance(links, bool) and links in allowed_links):
            raise ValueError(f"links is {links!r}, not one of the n this request can give")
        claims = {"lumping": lumping, "setting": setting, "tolerance": float(tolerance)}
        for name, value in claims.items():
            if data[name] != value:
                raise ValueError(f"{name} is {data[name]!r}, not {value!r}")
        for name in NUMBERS:
            if not (is_finite_number(data[name]) and data[name] >= 0.0):
                raise ValueError(f"{name} is {data[name]!r}, not a finite number at or above zero")
        if setting == "auto" and data["relative_error_estimate"] > tolerance:
            raise ValueError("its estimate exceeds the tolerance it claims to meet")
        return {"links": links, **claims, **{name: float(data[name]) for name in NUMBERS}}
    except (ValueError, TypeError, KeyError) as exc:
        return _discard(key, " ".join(str(exc).split()) or type(exc).__name__)


def write_discretisation(key: str, fields: dict[str, Any]) -> None:
    """Store an answer (the fields of a ``Discretisation`` with an estimate) under `key`, atomically.

    A cache that cannot be written is reported on stderr.
    """
    store_entry(entry_path(key), key, CACHE_VERSION, fields, "discretisation")


def _discard(key: str, why: str) -> None:
    """Report in one line why the entry of `key` is not used, and remove it."""
    discard_entry(entry_path(key), "discretisation", why, "solving again")
