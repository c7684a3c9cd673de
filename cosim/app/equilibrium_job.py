"""The ``cosim equilibrium`` job: every relative equilibrium of the towplane's nominal orbit."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from cosim.app.output import JobResult, write_json
from cosim.app.path_commands import CircleCommand
from cosim.app.plots import plot_equilibrium
from cosim.app.progress import log
from cosim.app.scenario import Scenario
from cosim.errors import InputError
from cosim.physics import equilibrium as eq


def equilibrium_job(
    scenario: Scenario,
    *,
    model: str = "lumped",
    drogue_radius_m: float | None = None,
    output: Path | None = None,
    plot: bool = False,
) -> JobResult:
    """Relative equilibria for the scenario's towplane orbit (or for a given drogue radius).

    Parameters
    ----------
    scenario : Scenario
    model : {"lumped", "continuum"}
        The lumped model of :mod:`cosim.physics.cable`, or the continuum arclength ODE.
    drogue_radius_m : float, optional
        If given, the towplane orbit for this drogue radius at the ``[path] period_s``
        (instead of every drogue radius matching the ``[towplane]`` orbit).
    output : Path, optional
        Directory for ``equilibrium.json`` (and ``equilibrium.png`` with `plot`).
    plot : bool
        Draw the cable shape, side and top views.
    """
    if not scenario.environment.wind.is_calm:
        raise InputError(
            f"{scenario.source}: relative equilibria need calm air; set environment.wind.model = 'none'"
        )
    altitude = scenario.environment.altitude_m
    tp = scenario.towplane
    cable_model = scenario.cable_model()
    if drogue_radius_m is not None:
        if not (math.isfinite(drogue_radius_m) and drogue_radius_m >= 0):
            raise InputError(
                f"--drogue-radius must be a non-negative number of metres, not {drogue_radius_m}"
            )
        omega = tp.direction * 2 * math.pi / _period_s(scenario)
        if model == "lumped":
            solutions = [eq.lumped_from_drogue(cable_model, drogue_radius_m, omega, altitude, stability=True)]
        else:
            solutions = [
                eq.continuum_from_drogue(
                    scenario.cable,
                    scenario.drogue,
                    scenario.environment.atmosphere,
                    drogue_radius_m,
                    omega,
                    altitude,
                )
            ]
        request = {"drogue_radius_m": drogue_radius_m, "period_s": 2 * math.pi / abs(omega)}
    else:
        solutions = eq.solve_orbit(cable_model, tp.airspeed_m_s, tp.orbit_radius_m, altitude, kind=model)
        request = {
            "airspeed_m_s": tp.airspeed_m_s,
            "orbit_radius_m": tp.orbit_radius_m,
            "period_s": 2 * math.pi * tp.orbit_radius_m / tp.airspeed_m_s,
        }
    rows = [_solution_row(s) for s in solutions]
    payload = {
        "scenario": scenario.name,
        "model": model,
        "towplane_altitude_m": altitude,
        "request": request,
        "solutions": rows,
    }
    if output is not None:
        write_json(Path(output) / "equilibrium.json", payload)
    if plot:
        target = Path(output or ".") / "equilibrium.png"
        plot_equilibrium(solutions, target, title=f"{scenario.name}: relative equilibria ({model})")
        log(f"wrote {target}")
    return JobResult(payload, _equilibrium_table(rows, model))


def _solution_row(solution) -> dict[str, Any]:
    return {
        "drogue_radius_m": float(solution.drogue_radius_m),
        "towplane_radius_m": float(solution.towplane_radius_m),
        "towplane_airspeed_m_s": float(solution.towplane_airspeed_m_s),
        "period_s": float(2 * math.pi / abs(solution.omega_rad_s)),
        "height_m": float(solution.height_m),
        "drogue_altitude_m": float(solution.drogue_altitude_m),
        "top_tension_N": float(solution.top_tension_N),
        "top_tension_elevation_deg": float(solution.top_tension_elevation_deg),
        "stable": None if solution.stable is None else bool(solution.stable),
    }


def _equilibrium_table(rows: list[dict[str, Any]], model: str) -> str:
    if not rows:
        return f"no relative equilibrium ({model} model) matches this towplane orbit"
    header = (
        f"{'R_drogue [m]':>13} {'R_tow [m]':>10} {'V_tow [m/s]':>11} {'period [s]':>10} "
        f"{'height [m]':>10} {'z_drogue [m]':>12} {'T_top [N]':>9} {'elev [deg]':>10} {'stable':>7}"
    )
    lines = [f"relative equilibria ({model} model):", header]
    for r in rows:
        stable = "-" if r["stable"] is None else ("yes" if r["stable"] else "NO")
        lines.append(
            f"{r['drogue_radius_m']:13.3f} {r['towplane_radius_m']:10.2f} {r['towplane_airspeed_m_s']:11.2f} "
            f"{r['period_s']:10.2f} {r['height_m']:10.1f} {r['drogue_altitude_m']:12.1f} "
            f"{r['top_tension_N']:9.1f} {r['top_tension_elevation_deg']:10.2f} {stable:>7}"
        )
    return "\n".join(lines)




def _period_s(scenario: Scenario) -> float:
    """The period of ``--drogue-radius``: the drogue circle's, else the nominal towplane orbit's [s]."""
    if isinstance(scenario.path, CircleCommand):
        return scenario.path.period_s
    tp = scenario.towplane
    return 2 * math.pi * tp.orbit_radius_m / tp.airspeed_m_s
