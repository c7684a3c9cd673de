"""The cable's discretisation: how many links, and how far that answer is from the continuum.

Every equilibrium, plan and run states its cable's n, its lumping and the Richardson estimate of
the drogue radius's relative error at that n (docs/architecture.md section 4): the drogue circle
of the scenario's nominal ``[towplane]`` orbit (calm air, the scenario's atmosphere; the root
nearest the ``[path]`` radius when there are several), solved with n and with 2n links and
extrapolated at the lumping's own order (first for ``paper``, second for ``split``:
:func:`cosim.physics.equilibrium.convergence.richardson`).

With ``cable.links = "auto"`` n is raised from :data:`AUTO_START_LINKS`, doubling, until that
estimate is at most ``cable.tolerance``. A tolerance that would need more than
:data:`cosim.app.scenario_schema.MAX_LINKS` links is refused (exit code 2, naming
``cable.tolerance``) when the scenario is loaded, before any work.

An answer with an estimate is kept on disk (:mod:`cosim.app.discretisation_cache`) and read back
bit for bit by the next load of the same cable, orbit and request.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection, Mapping
from dataclasses import asdict, dataclass, replace
from typing import Any

from cosim.app.discretisation_cache import discretisation_key, read_discretisation, write_discretisation
from cosim.errors import InputError
from cosim.physics.atmosphere import Atmosphere
from cosim.physics.cable import CableModel, CableParameters, DrogueParameters
from cosim.physics.cable.lumping import CONVERGENCE_ORDER
from cosim.physics.equilibrium import nearest_orbit_solution, solve_orbit
from cosim.physics.equilibrium.convergence import richardson
from cosim.physics.storage import cache_directory

#: The first n that ``cable.links = "auto"`` tries.
AUTO_START_LINKS = 10
#: The default drogue radius to start the equilibrium search from, as a fraction of the orbit's radius.
GUESS_FRACTION = 0.05


@dataclass(frozen=True)
class NominalOrbit:
    """The orbit whose drogue radius measures the discretisation: airspeed, radius, altitude, guess."""

    airspeed_m_s: float
    radius_m: float
    altitude_m: float
    guess_drogue_radius_m: float | None = None


@dataclass(frozen=True)
class Discretisation:
    """A cable's n and lumping, and the drogue radius's error estimate (module docstring).

    Attributes
    ----------
    links : int
        n.
    lumping : str
        ``"split"`` or ``"paper"``.
    setting : {"auto", "fixed"}
        Whether n was chosen for the tolerance or given.
    tolerance : float
        ``cable.tolerance`` (relative).
    drogue_radius_m, refined_drogue_radius_m, extrapolated_drogue_radius_m : float or None
        The nominal orbit's drogue radius at n, at 2n and Richardson's extrapolation (the
        continuum estimate) [m]; None when the orbit has no equilibrium.
    relative_error_estimate : float or None
        |r_n - r_extrapolated| / r_n (as the equilibrium job's per-answer estimates).
    """

    links: int
    lumping: str
    setting: str
    tolerance: float
    drogue_radius_m: float | None
    refined_drogue_radius_m: float | None
    extrapolated_drogue_radius_m: float | None
    relative_error_estimate: float | None

    @property
    def exceeds_tolerance(self) -> bool:
        """True when the error estimate is above the tolerance."""
        return self.relative_error_estimate is not None and self.relative_error_estimate > self.tolerance

    def payload(self) -> dict[str, Any]:
        """The JSON object of ``--json`` and the summaries."""
        return {
            "links": self.links,
            "lumping": self.lumping,
            "links_setting": self.setting,
            "tolerance": self.tolerance,
            "order": CONVERGENCE_ORDER[self.lumping],
            "quantity": "drogue radius of the nominal [towplane] orbit, calm air",
            "drogue_radius_m": self.drogue_radius_m,
            "refined_links": 2 * self.links,
            "refined_drogue_radius_m": self.refined_drogue_radius_m,
            "extrapolated_drogue_radius_m": self.extrapolated_drogue_radius_m,
            "relative_error_estimate": self.relative_error_estimate,
            "within_tolerance": None if self.relative_error_estimate is None else not self.exceeds_tolerance,
        }

    def line(self) -> str:
        """One line for a printed report (:func:`describe`)."""
        return describe(self.payload())

    def warning(self) -> str | None:
        """One line when the estimate exceeds the tolerance, else None."""
        if not self.exceeds_tolerance:
            return None
        return (
            f"the cable's discretisation error estimate, {100 * self.relative_error_estimate:.2g} % of the "
            f"drogue radius at {self.links} links ({self.lumping} lumping), exceeds cable.tolerance = "
            f'{self.tolerance:g}; set cable.links = "auto" (or more links) for an answer within it'
        )


def describe(payload: Mapping[str, Any]) -> str:
    """The printed line of a :meth:`Discretisation.payload`."""
    p = payload
    head = f"{p['links']} links ({p['links_setting']}), {p['lumping']} lumping"
    if p["relative_error_estimate"] is None:
        return f"{head}: no equilibrium of the nominal orbit to estimate the discretisation error"
    return (
        f"{head}: nominal drogue radius {p['drogue_radius_m']:.4g} m, estimated error "
        f"{100 * p['relative_error_estimate']:.2g} % (against {p['refined_links']} links), "
        f"continuum-extrapolated {p['extrapolated_drogue_radius_m']:.4g} m"
    )


class _Ladder:
    """The nominal orbit's drogue radius at n links, each n solved once, each from the last one's root."""

    def __init__(
        self, cable: CableParameters, drogue: DrogueParameters, atmosphere: Atmosphere, orbit: NominalOrbit
    ) -> None:
        self.cable, self.drogue, self.atmosphere, self.orbit = cable, drogue, atmosphere, orbit
        guess = orbit.guess_drogue_radius_m
        self.guess = GUESS_FRACTION * orbit.radius_m if guess is None else guess
        self.side: float | None = None
        self.radii: dict[int, float | None] = {}

    def radius(self, links: int) -> float | None:
        if links not in self.radii:
            model = CableModel(replace(self.cable, links=links), self.drogue, self.atmosphere)
            o = self.orbit
            sol = nearest_orbit_solution(model, o.airspeed_m_s, o.radius_m, o.altitude_m, self.guess,
                                         same_side_as=self.side)  # fmt: skip
            if sol is None and self.side is None:  # no root near the guess: every root, the nearest one
                roots = solve_orbit(model, o.airspeed_m_s, o.radius_m, o.altitude_m, stability=False)
                sol = min(roots, key=lambda r: abs(r.drogue_radius_m - self.guess), default=None)
            self.radii[links] = None if sol is None else float(sol.drogue_radius_m)
            if sol is not None:
                self.guess, self.side = float(sol.drogue_radius_m), float(sol.phase_lead_rad)
        return self.radii[links]

    def estimate(self, links: int, setting: str, tolerance: float) -> Discretisation:
        coarse = self.radius(links)
        fine = self.radius(2 * links) if coarse is not None else None
        if coarse is None or fine is None:
            return Discretisation(links, self.cable.lumping, setting, tolerance, coarse, fine, None, None)
        extrapolated, error = richardson(coarse, fine, order=CONVERGENCE_ORDER[self.cable.lumping])
        relative = error / abs(coarse) if coarse else math.inf
        lumping = self.cable.lumping
        return Discretisation(links, lumping, setting, tolerance, coarse, fine, extrapolated, relative)


def _cached(
    solve: Callable[[], Discretisation],
    cable: CableParameters,
    drogue: DrogueParameters,
    atmosphere: Atmosphere,
    orbit: NominalOrbit,
    tolerance: float,
    request: tuple[str, int],
    allowed_links: Collection[int],
) -> Discretisation:
    """`solve()`'s answer, read from the disk cache if it is there (:mod:`cosim.app.discretisation_cache`)."""
    if cache_directory().exists() and not cache_directory().is_dir():
        return solve()  # no cache to use: the job refuses the folder (check_cache_directory), naming it
    key = discretisation_key(cable, drogue, atmosphere, orbit, tolerance, request)
    stored = read_discretisation(key, cable.lumping, request[0], tolerance, allowed_links)
    if stored is not None:
        return Discretisation(**stored)
    found = solve()
    if found.relative_error_estimate is not None:
        write_discretisation(key, asdict(found))
    return found


def estimate_discretisation(
    cable: CableParameters,
    drogue: DrogueParameters,
    atmosphere: Atmosphere,
    orbit: NominalOrbit,
    tolerance: float,
) -> Discretisation:
    """The error estimate of a given n (``cable.links`` fixed; cached on disk)."""

    def solve() -> Discretisation:
        return _Ladder(cable, drogue, atmosphere, orbit).estimate(cable.links, "fixed", tolerance)

    request = ("fixed", cable.links)
    return _cached(solve, cable, drogue, atmosphere, orbit, tolerance, request, (cable.links,))


def converged_links(
    cable: CableParameters,
    drogue: DrogueParameters,
    atmosphere: Atmosphere,
    orbit: NominalOrbit,
    tolerance: float,
    max_links: int,
    origin: Callable[..., str],
) -> Discretisation:
    """The least n of 10, 20, 40, ... whose error estimate is within `tolerance` (``links = "auto"``, cached).

    Raises
    ------
    InputError
        Naming ``cable.tolerance`` when n would exceed `max_links`, or when the nominal orbit has
        no equilibrium to converge.
    """
    ladder = [n for n in (AUTO_START_LINKS << k for k in range(max_links.bit_length())) if n <= max_links]

    def solve() -> Discretisation:
        radii = _Ladder(cable, drogue, atmosphere, orbit)
        links = AUTO_START_LINKS
        while True:
            found = radii.estimate(links, "auto", tolerance)
            if found.relative_error_estimate is None:
                where = origin("cable.links", "cable.tolerance")
                raise InputError(
                    f'{where}: cable.links = "auto" needs an equilibrium of the nominal [towplane] orbit '
                    f"({orbit.radius_m:g} m at {orbit.airspeed_m_s:g} m/s) to converge, and there is none "
                    f"at {links} links; give cable.links as a number"
                )
            if not found.exceeds_tolerance:
                return found
            if 2 * links > max_links:
                raise InputError(
                    f"{origin('cable.tolerance', 'cable.links')}: cable.tolerance = {tolerance:g} would need "
                    f"more than {max_links} links (the model's most): the estimate at {links} links is "
                    f"{100 * found.relative_error_estimate:.2g} % ({cable.lumping} lumping)"
                )
            links *= 2

    return _cached(solve, cable, drogue, atmosphere, orbit, tolerance, ("auto", max_links), ladder)
