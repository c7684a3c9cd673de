"""A disk cache of where a towplane orbit's relative equilibria are: the drogue radii of the scan.

:func:`cosim.physics.equilibrium.orbit.solve_orbit` finds every equilibrium of an orbit by
scanning the drogue radius over the whole range the cable allows: about 800 recursions of the
lumped chain, each in a drogue-altitude search (six seconds at 80 links, most of a warm
``cosim run``). Its answer is a handful of drogue radii. An entry keeps them, with the starting
height the recursions had when the scan ended, so that a warm solve rebuilds every equilibrium
from its radius by the same arithmetic as the cold one: the same equilibria, bit for bit. It also
keeps their eigenvalues (:func:`cosim.physics.equilibrium.stability.lumped_stability`, a dense
4n x 4n problem after 8n finite-difference evaluations, about as long again as the rebuilding)
once they have been computed, stored exactly (JSON keeps every bit of a float).

An entry is ``orbit-equilibria/<key>.json`` in :func:`cosim.physics.storage.cache_directory`,
keyed (:func:`orbit_key`) by everything the scan depends on: the cable model (its masses, link
length, force parameters, air and gravity), the orbit (rate, altitude), the scan's range and
grid, the source of :mod:`cosim.physics` and the versions of numpy, scipy and numba. It is used
only when it is whole (:func:`read_roots`: this layout, the key it is stored under, finite
radii in increasing order, a finite height, eigenvalues absent or one finite set per radius); the
caller also checks every rebuilt equilibrium against the orbit. Anything else is reported on
stderr in one line, removed and scanned again.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cosim.physics.cable import CableModel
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

__all__ = ["CACHE_VERSION", "entry_path", "orbit_key", "read_roots", "write_roots"]

#: The layout of an entry (2: the eigenvalues kept).
CACHE_VERSION = 2
#: Source files whose content enters the key (globs relative to the package root).
SOURCE_GLOBS = ("physics/**/*.py",)
#: Packages whose versions enter the key.
PACKAGES = ("numpy", "scipy", "numba")


def orbit_key(
    model: CableModel, omega_rad_s: float, altitude_m: float, max_drogue_radius_m: float, scan_points: int
) -> str:
    """The key (hex SHA-256) of the lumped scan of one orbit with this cable model.

    Parameters
    ----------
    model : CableModel
        The cable (calm air): its lumping, masses, force parameters, atmosphere and gravity.
    omega_rad_s, altitude_m : float
        The orbit's rate and the tow point's altitude.
    max_drogue_radius_m : float
        The upper end of the scan.
    scan_points : int
        The scan's intervals.

    Returns
    -------
    str
    """
    identity = {
        "format": CACHE_VERSION,
        "model": {
            "masses_kg": model.masses_kg,
            "link_length_m": model.link_length_m,
            "kernel_parameters": model.kernel_parameters,
            "wind_table": list(model.wind_table),
            "gravity_m_s2": model.gravity,
            "cable": repr(model.cable),
            "drogue": repr(model.drogue),
            "atmosphere": repr(model.atmosphere),
        },
        "orbit": [float(omega_rad_s), float(altitude_m), float(max_drogue_radius_m), int(scan_points)],
        "code": source_digest(SOURCE_GLOBS),
        "versions": package_versions(PACKAGES),
    }
    return identity_key(identity)


def entry_path(key: str) -> Path:
    """Where the entry of `key` is (or would be) stored."""
    return cache_directory() / "orbit-equilibria" / f"{key[:24]}.json"


def read_roots(key: str) -> tuple[list[float], float, list[np.ndarray] | None] | None:
    """The drogue radii, the recursions' starting height and the eigenvalues stored under `key`.

    Parameters
    ----------
    key : str
        :func:`orbit_key`.

    Returns
    -------
    (list of float, float, list of numpy.ndarray or None) or None
        The radii in increasing order (possibly none: an orbit without an equilibrium), the
        height [m] the scan's recursions started from when it ended, and each radius's
        eigenvalues (complex) if they were stored; None if the entry is absent or not valid.
    """
    try:
        data = read_cache_entry(entry_path(key), key, CACHE_VERSION)
        if data is None:
            return None
        roots, guess = data["drogue_radii_m"], data["start_height_m"]
        if not (isinstance(roots, list) and all(is_finite_number(r) and r > 0.0 for r in roots)):
            raise ValueError("drogue_radii_m is not a list of positive numbers")
        if any(b <= a for a, b in zip(roots, roots[1:], strict=False)):
            raise ValueError("drogue_radii_m is not in increasing order")
        if not is_finite_number(guess):
            raise ValueError(f"start_height_m is {guess!r}, not a finite number")
        return [float(r) for r in roots], float(guess), _eigenvalues(data.get("eigenvalues"), len(roots))
    except (ValueError, TypeError, KeyError) as exc:
        return discard(key, " ".join(str(exc).split()) or type(exc).__name__)


def _eigenvalues(stored: object, count: int) -> list[np.ndarray] | None:
    """The stored eigenvalues (``[[real parts], [imaginary parts]]`` per radius), or None if none were."""
    if stored is None:
        return None
    if not (isinstance(stored, list) and len(stored) == count):
        raise ValueError("eigenvalues is not one set per drogue radius")
    sets = []
    for pair in stored:
        if not (isinstance(pair, list) and len(pair) == 2 and all(isinstance(p, list) for p in pair)
                and len(pair[0]) == len(pair[1]) > 0
                and all(is_finite_number(x) for part in pair for x in part)):  # fmt: skip
            raise ValueError("eigenvalues are not pairs of equal lists of finite numbers")
        sets.append(np.array(pair[0], float) + 1j * np.array(pair[1], float))
    return sets


def write_roots(
    key: str, roots: list[float], start_height_m: float, eigenvalues: list[np.ndarray] | None = None
) -> None:
    """Store the scan's drogue radii (and their eigenvalues) under `key`, atomically.

    A cache that cannot be written is reported on stderr.
    """
    path = entry_path(key)
    entry: dict[str, object] = {
        "drogue_radii_m": [float(r) for r in roots],
        "start_height_m": float(start_height_m),
    }
    if eigenvalues is not None:
        entry["eigenvalues"] = [[np.real(e).tolist(), np.imag(e).tolist()] for e in eigenvalues]
    store_entry(path, key, CACHE_VERSION, entry, "orbit equilibria")


def discard(key: str, why: str) -> None:
    """Report in one line why the entry of `key` is not used, and remove it."""
    discard_entry(entry_path(key), "orbit equilibria", why, "scanning again")

