"""Every relative equilibrium of a towplane orbit (scan and bracket), and the orbit for a drogue circle."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from cosim.physics.cable import CableModel
from cosim.physics.equilibrium.continuum import ContinuumProblem
from cosim.physics.equilibrium.lumped import LumpedProblem, lumped_solution
from cosim.physics.equilibrium.solution import RelativeEquilibrium
from cosim.physics.equilibrium.stability import is_stable, lumped_stability

#: Default upper end of the drogue-radius scan, as a multiple of the towplane radius.
SCAN_RANGE_FACTOR = 2.0
#: Default number of drogue-radius samples in the :func:`solve_orbit` scan (lumped model).
SCAN_POINTS_LUMPED = 600
#: Default number of samples for the continuum scan (each sample is an ODE solve).
SCAN_POINTS_CONTINUUM = 150

# ---------------------------------------------------------------------- orbits
def _problem_for(model_or_params, kind: str):
    if kind not in ("lumped", "continuum"):
        raise ValueError(f"kind must be 'lumped' or 'continuum', not {kind!r}")
    if isinstance(model_or_params, CableModel):
        model = model_or_params
        params = (model.cable, model.drogue, model.atmosphere, model.gravity)
        if not model.wind.is_calm:
            raise ValueError("a relative equilibrium exists only without wind (the wind field is not calm)")
    else:
        cable, drogue, *rest = model_or_params
        atmosphere = rest[0] if rest else None
        model = CableModel(cable, drogue, atmosphere)
        params = (cable, drogue, model.atmosphere, model.gravity)
    if kind == "lumped":
        return model, LumpedProblem(model)
    return model, ContinuumProblem(*params)


def _solve_at(problem, kind: str, r_d: float, omega: float, z_t: float, guess: float, rtol=None):
    if kind == "lumped":
        return lumped_solution(problem, r_d, omega, z_t, guess)
    return problem.solution(r_d, omega, z_t, guess, rtol)


def solve_orbit(
    model_or_params,
    airspeed_m_s: float,
    orbit_radius_m: float,
    towplane_altitude_m: float,
    kind: str = "lumped",
    *,
    scan_points: int | None = None,
    max_drogue_radius_m: float | None = None,
    stability: bool = True,
) -> list[RelativeEquilibrium]:
    """Every relative equilibrium whose tow point flies a given circle.

    The towplane's rate is omega = V / R_t. The drogue radius r_d is scanned on a uniform grid
    over [0, r_max], the top radius R_t(r_d) is computed at each point, and every sign change
    of R_t(r_d) - R_t is refined with Brent's method. The default r_max = 2 R_t: with the
    baseline's drag the drogue circles far inside the towplane (R_d/R_t ~ 0.06), but with
    little cable drag the curve R_t(r_d) folds and equilibria with the drogue near or outside
    the towplane's circle exist (a grid of 600 points, 0.6 m apart for the baseline; 150 for
    the continuum, whose every sample is an ODE solve). Between samples where the residual has a
    local extremum, the extremum is located (bounded minimisation) so that a pair of close
    roots that the grid straddles is not missed. R_t(0) = 0 (a cable hanging on the axis),
    so the scan starts below the target.

    Parameters
    ----------
    model_or_params : CableModel or tuple
        A :class:`CableModel` (calm wind), or ``(cable, drogue[, atmosphere])``.
    airspeed_m_s : float
        Towplane speed V (equal to its airspeed: no wind) [m/s].
    orbit_radius_m : float
        Towplane orbit radius R_t [m].
    towplane_altitude_m : float
        Tow point altitude [m].
    kind : {"lumped", "continuum"}
        Which cable model.
    scan_points : int, optional
        Grid size (400 lumped, 120 continuum by default).
    max_drogue_radius_m : float, optional
        Upper end of the scan (default R_t).
    stability : bool
        For lumped solutions, compute eigenvalues and the stability flag.

    Returns
    -------
    list of RelativeEquilibrium
        Sorted by drogue radius; empty if no equilibrium exists.
    """
    if not (airspeed_m_s > 0 and orbit_radius_m > 0):
        raise ValueError("airspeed_m_s and orbit_radius_m must be positive")
    model, problem = _problem_for(model_or_params, kind)
    omega = airspeed_m_s / orbit_radius_m
    z_t = towplane_altitude_m
    r_max = SCAN_RANGE_FACTOR * orbit_radius_m if max_drogue_radius_m is None else max_drogue_radius_m
    points = scan_points or (SCAN_POINTS_LUMPED if kind == "lumped" else SCAN_POINTS_CONTINUUM)
    # Scanning with a looser ODE tolerance is enough to bracket; roots are refined tightly.
    scan_rtol = 1e-8 if kind == "continuum" else None
    guess = [model.cable.length_m]

    def residual(r_d: float, rtol=None) -> float:
        eq = _solve_at(problem, kind, r_d, omega, z_t, guess[0], rtol)
        if eq is None:
            return math.nan
        guess[0] = eq.height_m
        return eq.towplane_radius_m - orbit_radius_m

    radii = np.linspace(0.0, r_max, points + 1)
    values = np.array([residual(r, scan_rtol) for r in radii])
    brackets: list[tuple[float, float]] = []
    for k in range(points):
        a, b = values[k], values[k + 1]
        if not (math.isfinite(a) and math.isfinite(b)):
            continue
        if a == 0.0:
            brackets.append((radii[k], radii[k]))
        elif a * b < 0:
            brackets.append((radii[k], radii[k + 1]))
    # close pairs of roots inside one grid interval: look at interior extrema of the residual
    for k in range(1, points):
        a, b, c = values[k - 1], values[k], values[k + 1]
        if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(c)):
            continue
        if (b - a) * (c - b) < 0 and abs(b) < 2.0 * max(abs(b - a), abs(c - b)):
            sign = 1.0 if b > 0 else -1.0  # look for the minimum of |residual| towards zero
            opt = minimize_scalar(
                lambda r, sign=sign: sign * residual(r, scan_rtol),
                bounds=(radii[k - 1], radii[k + 1]),
                method="bounded",
                options={"xatol": 1e-9 * r_max},
            )
            r_ext, v_ext = opt.x, sign * opt.fun
            if math.isfinite(v_ext) and v_ext * b < 0:
                brackets.append((radii[k - 1], r_ext))
                brackets.append((r_ext, radii[k + 1]))
    roots: list[float] = []
    for lo, hi in sorted(set(brackets)):
        if lo == hi:
            r = lo
        else:
            try:
                r = brentq(residual, lo, hi, xtol=1e-12 * max(r_max, 1.0), rtol=1e-14)
            except ValueError:  # the tight-tolerance residual did not change sign after all
                continue
        if r > 0 and not any(abs(r - x) <= 1e-9 * max(r_max, 1.0) for x in roots):
            roots.append(r)
    solutions = []
    for r in sorted(roots):
        eq = _solve_at(problem, kind, r, omega, z_t, guess[0])
        if eq is None:
            continue
        if kind == "lumped" and stability:
            eq.eigenvalues = lumped_stability(model, eq)
            eq.stable = is_stable(eq.eigenvalues)
        solutions.append(eq)
    return solutions


def orbit_for_drogue(
    model_or_params,
    drogue_radius_m: float,
    towplane_altitude_m: float,
    *,
    omega_rad_s: float | None = None,
    period_s: float | None = None,
    kind: str = "lumped",
    stability: bool = True,
) -> RelativeEquilibrium:
    """The towplane orbit that holds the drogue on a given circle (the inverse direction).

    Parameters
    ----------
    model_or_params : CableModel or tuple
        As for :func:`solve_orbit`.
    drogue_radius_m : float
        Drogue circle radius [m].
    towplane_altitude_m : float
        Tow point altitude [m].
    omega_rad_s, period_s : float
        The rotation rate, or the period 2 pi / omega (exactly one).
    kind : {"lumped", "continuum"}
    stability : bool
        For the lumped model, compute eigenvalues and the stability flag.
    """
    if (omega_rad_s is None) == (period_s is None):
        raise ValueError("give exactly one of omega_rad_s and period_s")
    omega = omega_rad_s if omega_rad_s is not None else 2.0 * math.pi / period_s
    model, problem = _problem_for(model_or_params, kind)
    eq = _solve_at(problem, kind, drogue_radius_m, omega, towplane_altitude_m, model.cable.length_m)
    if eq is None:
        raise ValueError(f"no {kind} relative equilibrium for drogue radius {drogue_radius_m} m")
    if kind == "lumped" and stability:
        eq.eigenvalues = lumped_stability(model, eq)
        eq.stable = is_stable(eq.eigenvalues)
    return eq


