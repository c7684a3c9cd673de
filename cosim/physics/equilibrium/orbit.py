"""Every relative equilibrium of a towplane orbit (scan and bracket), and the orbit for a drogue circle."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from cosim.physics.cable import CableModel
from cosim.physics.equilibrium import orbit_cache
from cosim.physics.equilibrium.continuum import ContinuumProblem
from cosim.physics.equilibrium.lumped import LumpedProblem, lumped_solution
from cosim.physics.equilibrium.solution import RelativeEquilibrium
from cosim.physics.equilibrium.stability import is_stable, lumped_stability

#: Default number of drogue-radius intervals in the :func:`solve_orbit` scan (lumped model).
SCAN_POINTS_LUMPED = 800
#: Default number of intervals for the continuum scan (each sample is an ODE solve).
SCAN_POINTS_CONTINUUM = 300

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


class _OrbitResidual:
    """h(r_d) = (|P(r_d)|^2 - R_t^2) / R_t^2, with P the tow point of the equilibrium from drogue radius r_d.

    Each solve starts its drogue-altitude search from the previous one's height.
    """

    def __init__(self, problem, kind: str, omega: float, z_t: float, orbit_radius_m: float, guess: float):
        self.problem, self.kind, self.omega, self.z_t = problem, kind, omega, z_t
        self.target2 = orbit_radius_m**2
        self.guess = guess

    def top_xy(self, r_d: float, rtol=None) -> tuple[float, float]:
        """The tow point (X, Y) in the frame with the drogue on +x (NaN without a solution)."""
        eq = _solve_at(self.problem, self.kind, r_d, self.omega, self.z_t, self.guess, rtol)
        if eq is None:
            return math.nan, math.nan
        self.guess = eq.height_m
        return float(eq.top_position_m[0]), float(eq.top_position_m[1])

    def __call__(self, r_d: float, rtol=None) -> float:
        x, y = self.top_xy(r_d, rtol)
        return (x * x + y * y - self.target2) / self.target2

    def solution(self, r_d: float) -> RelativeEquilibrium | None:
        """The equilibrium at `r_d` (full tolerance)."""
        return _solve_at(self.problem, self.kind, r_d, self.omega, self.z_t, self.guess)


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
    cache: bool = True,
) -> list[RelativeEquilibrium]:
    """Every relative equilibrium whose tow point flies a given circle.

    The towplane's rate is omega = V / R_t. For a drogue radius r_d the equilibrium from the
    drogue up is unique (the drogue's balance fixes the last tension, and every link follows), so
    its tow point P(r_d) = (X, Y) in the frame with the drogue on +x is a function of r_d, and the
    equilibria are the roots of h(r_d) = |P(r_d)|^2 - R_t^2. The scan covers every drogue radius
    the cable allows, [0, R_t + L] (the drogue is at most a cable length from the tow point), on a
    uniform grid; every sign change of h is refined with Brent's method.

    Two roots can lie inside one grid interval where the curve P passes close to the axis
    (a drogue circle much wider than a small towplane circle, the whirling-mode branches of a
    long chain: for each critical speed below omega a drag-free chain has a pair of equilibria
    near the free whirl of that mode, with the tow point just on either side of the axis). For
    each interval whose ends are outside the circle, the point of the chord P_k P_k+1 closest to
    the axis is evaluated, and at interior local minima of h the minimum is located (bounded
    minimisation): a value below zero splits the interval into two brackets.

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
        Grid intervals (:data:`SCAN_POINTS_LUMPED`, :data:`SCAN_POINTS_CONTINUUM` by default).
    max_drogue_radius_m : float, optional
        Upper end of the scan (default R_t + L, the whole range).
    stability : bool
        For lumped solutions, compute eigenvalues and the stability flag.
    cache : bool
        For the lumped model, keep the scan's drogue radii on disk and rebuild the equilibria from
        them when the same orbit of the same cable is solved again (:mod:`.orbit_cache`: the
        same equilibria, bit for bit, without the scan).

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
    r_max = orbit_radius_m + model.cable.length_m if max_drogue_radius_m is None else max_drogue_radius_m
    points = scan_points or (SCAN_POINTS_LUMPED if kind == "lumped" else SCAN_POINTS_CONTINUUM)
    # Scanning with a looser ODE tolerance is enough to bracket; roots are refined tightly.
    scan_rtol = 1e-8 if kind == "continuum" else None
    guess = model.cable.length_m
    key = orbit_cache.orbit_key(model, omega, z_t, r_max, points) if kind == "lumped" and cache else None
    cached = orbit_cache.read_roots(key) if key else None
    if cached is not None:
        roots, height, eigenvalues = cached
        residual = _OrbitResidual(problem, kind, omega, z_t, orbit_radius_m, height)
        solutions = _equilibria(residual, model, roots, kind, stability, eigenvalues)
        if len(solutions) == len(roots) and all(_on_orbit(s, residual.target2) for s in solutions):
            if stability and eigenvalues is None and solutions:  # computed now: kept from now on
                orbit_cache.write_roots(key, roots, height, [s.eigenvalues for s in solutions])
            return solutions
        orbit_cache.discard(key, "an equilibrium rebuilt from it is not on the orbit")
    residual = _OrbitResidual(problem, kind, omega, z_t, orbit_radius_m, guess)
    roots = _scan_roots(residual, points, r_max, scan_rtol)
    solutions = _equilibria(residual, model, roots, kind, stability)
    if key:
        computed = [s.eigenvalues for s in solutions] if stability and kind == "lumped" else None
        orbit_cache.write_roots(key, [s.drogue_radius_m for s in solutions], residual.guess, computed)
    return solutions


def _on_orbit(solution: RelativeEquilibrium, target2: float) -> bool:
    """True when the equilibrium's tow point is on the orbit (radius squared `target2`) to 1e-8."""
    x, y = float(solution.top_position_m[0]), float(solution.top_position_m[1])
    return abs(x * x + y * y - target2) <= 1e-8 * target2


def _scan_roots(residual: _OrbitResidual, points: int, r_max: float, scan_rtol: float | None) -> list[float]:
    """The drogue radii in [0, r_max] at which the tow point is on the orbit (the scan and Brent)."""
    target2 = residual.target2
    radii = np.linspace(0.0, r_max, points + 1)
    tops = np.array([residual.top_xy(r, scan_rtol) for r in radii])
    values = (tops[:, 0] ** 2 + tops[:, 1] ** 2 - target2) / target2
    brackets: list[tuple[float, float]] = []

    def split_at(k: int, r_mid: float) -> None:
        value = residual(r_mid, scan_rtol)
        if math.isfinite(value) and value < 0:
            brackets.append((radii[k], r_mid))
            brackets.append((r_mid, radii[k + 1]))

    for k in range(points):
        a, b = values[k], values[k + 1]
        if not (math.isfinite(a) and math.isfinite(b)):
            continue
        if a == 0.0:
            brackets.append((radii[k], radii[k]))
        elif a * b < 0:
            brackets.append((radii[k], radii[k + 1]))
        elif a > 0:  # both ends outside the circle: does the chord pass inside it?
            p, d = tops[k], tops[k + 1] - tops[k]
            t = float(np.clip(-(p @ d) / max(float(d @ d), 1e-300), 0.0, 1.0))
            if 0.0 < t < 1.0 and float(np.sum((p + t * d) ** 2)) < 2.0 * target2:
                split_at(k, radii[k] + t * (radii[k + 1] - radii[k]))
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
    return sorted(roots)


def _equilibria(
    residual: _OrbitResidual,
    model: CableModel,
    roots: list[float],
    kind: str,
    stability: bool,
    eigenvalues: list[np.ndarray] | None = None,
) -> list[RelativeEquilibrium]:
    """The equilibrium at each drogue radius of `roots` (increasing), with its stability when asked.

    `eigenvalues`: each root's, known (from the cache), instead of computed.
    """
    solutions = []
    for k, r in enumerate(roots):
        eq = residual.solution(r)
        if eq is None:
            continue
        if kind == "lumped" and stability:
            eq.eigenvalues = lumped_stability(model, eq) if eigenvalues is None else eigenvalues[k]
            eq.stable = is_stable(eq.eigenvalues)
        solutions.append(eq)
    return solutions


def nearest_orbit_solution(
    model: CableModel,
    airspeed_m_s: float,
    orbit_radius_m: float,
    towplane_altitude_m: float,
    drogue_radius_m: float,
    *,
    same_side_as: float | None = None,
    max_expansions: int = 60,
) -> RelativeEquilibrium | None:
    """The equilibrium of a towplane orbit whose drogue radius is nearest a given one (lumped model).

    A local search (no stability computed): from `drogue_radius_m`, intervals growing by 1.5
    each time are examined on both sides, nearest first, for a sign change of the residual of
    :func:`solve_orbit`; the first root whose drogue is on the side of the axis of `same_side_as`
    (a phase lead [rad], when given) is returned. Used to follow an equilibrium to a finer
    discretisation (:mod:`.convergence`), where a full scan would cost as much again.

    Returns
    -------
    RelativeEquilibrium or None
        None when no such root lies within the cable's range (0 to R_t + L).
    """
    _, problem = _problem_for(model, "lumped")
    r_max = orbit_radius_m + model.cable.length_m
    residual = _OrbitResidual(problem, "lumped", airspeed_m_s / orbit_radius_m, towplane_altitude_m,
                              orbit_radius_m, model.cable.length_m)  # fmt: skip

    def accept(lo: float, hi: float) -> RelativeEquilibrium | None:
        try:
            r = brentq(residual, lo, hi, xtol=1e-12 * max(r_max, 1.0), rtol=1e-14)
        except ValueError:
            return None
        eq = residual.solution(r)
        if eq is None or (same_side_as is not None and math.cos(eq.phase_lead_rad - same_side_as) <= 0.0):
            return None
        return eq

    r0 = float(drogue_radius_m)
    step = 1e-3 * max(r0, 1.0)
    inner = {+1: r0, -1: r0}
    values = {+1: residual(r0), -1: None}
    values[-1] = values[+1]
    for _ in range(max_expansions):
        for side in (-1, +1):
            lo = inner[side]
            hi = min(max(lo + side * step, 0.0), r_max)
            if hi == lo:
                continue
            v_hi = residual(hi)
            v_lo = values[side]
            if math.isfinite(v_hi) and v_lo is not None and math.isfinite(v_lo) and v_lo * v_hi <= 0:
                found = accept(min(lo, hi), max(lo, hi))
                if found is not None:
                    return found
            inner[side], values[side] = hi, v_hi
        if inner[-1] <= 0.0 and inner[+1] >= r_max:
            break
        step *= 1.5
    return None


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


