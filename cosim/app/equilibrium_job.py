"""The ``cosim equilibrium`` job: relative equilibria, each with its discretisation error and limits.

What is answered, by the scenario's ``[path] kind`` and the options:

- ``--drogue-radius R``: the towplane orbit that holds the drogue on a circle of R at the period of
  the ``[path]`` circle (else of the nominal towplane orbit);
- a transition (``transition``, ``equilibrium_transition``): the two end equilibria the transition
  goes between (each drogue circle's towplane orbit);
- otherwise (``circle``, ``orbit``): every relative equilibrium of the ``[towplane]`` nominal orbit,
  over every drogue radius the cable allows (:func:`cosim.physics.equilibrium.solve_orbit`).

Every answer carries:

- ``eigenvalues`` of the lumped equilibrium in the rotating frame (``[re, im]`` pairs, 1/s, by
  decreasing real part) and ``stable`` (up to :data:`STABILITY_MAX_LINKS` links; null beyond);
- ``drogue_phase_deg``: the drogue's angle about the axis from the tow point, positive ahead in
  the direction of rotation, in (-180, 180]; ``drogue_side`` is ``same`` or ``opposite`` (beyond
  90 degrees the drogue circles on the far side of the axis);
- ``discretisation``: the answer at n against 2n links with the Richardson estimate of its error
  at the lumping's own order (first for ``paper``, second for ``split``:
  :mod:`cosim.physics.equilibrium.convergence`); for the continuum, the change when
  the ODE tolerance is loosened 100 times. Above :data:`ERROR_WARNING` of the answer a warning
  says so: the inverse question (a towplane orbit for a drogue circle) is ill-conditioned, since a
  metre of drogue radius is some 85 m of towplane radius;
- ``towplane_limits``: the orbit against the ``[towplane]`` limits
  (:func:`cosim.planning.orbit_limits.orbit_limits`), with a warning when a limit is exceeded.

Equilibria whose drogue would be below the ground are left out with a warning; when none is left,
the request is refused (exit code 2).
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cosim.app.discretisation import describe
from cosim.app.output import FolderLock, JobResult, prepare_output, safe_name, write_json
from cosim.app.plots import plot_equilibrium
from cosim.app.progress import log
from cosim.app.scenario import (
    MAX_LENGTH_M,
    MAX_SPEED_M_S,
    Scenario,
    check_above_ground,
    limits_from_scenario,
    reported_discretisation,
)
from cosim.coupling.plan_kinds import kind_module
from cosim.errors import InputError
from cosim.physics import equilibrium as eq
from cosim.physics.cable.lumping import CONVERGENCE_ORDER
from cosim.physics.equilibrium.continuum import ContinuumProblem
from cosim.physics.equilibrium.convergence import match_refined, refined_model, richardson
from cosim.planning.orbit_limits import orbit_limits
from cosim.planning.paths import equilibrium_at_airspeed

#: A discretisation error above this fraction of the answer is warned about.
ERROR_WARNING = 0.01
#: The continuum's error estimate loosens its ODE tolerance by this factor.
CONTINUUM_RTOL_FACTOR = 100.0
#: Eigenvalues are computed up to this many links (their cost grows as n^3: some seconds here).
STABILITY_MAX_LINKS = 300
_ORDER_NAMES = {1: "first-order", 2: "second-order"}


@dataclass
class Answer:
    """One relative equilibrium answered, what was asked, and how good it is."""

    solution: eq.RelativeEquilibrium
    label: str
    quantity: str  # the answer's unknown: drogue_radius_m or towplane_radius_m
    refined: dict[str, Any] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    limits: dict[str, Any] | None = None
    #: The same answer with twice the links, when found by a scan of its own (towplane orbits).
    fine_value: float | None = None
    fine_searched: bool = False


def equilibrium_job(
    scenario: Scenario,
    *,
    model: str = "lumped",
    drogue_radius_m: float | None = None,
    output: Path | None = None,
    plot: bool = False,
) -> JobResult:
    """Relative equilibria for the scenario (module docstring), written to ``equilibrium.json``.

    Parameters
    ----------
    scenario : Scenario
    model : {"lumped", "continuum"}
        The lumped model of :mod:`cosim.physics.cable`, or the continuum arclength ODE.
    drogue_radius_m : float, optional
        If given, the towplane orbit for this drogue radius at the ``[path] period_s``
        (instead of every drogue radius matching the ``[towplane]`` orbit).
    output : Path, optional
        Directory for ``equilibrium.json`` (and ``equilibrium.png`` with `plot`). With `plot` and
        no `output`: ``runs/<scenario name>/equilibrium``.
    plot : bool
        Draw the cable shapes, side and top views.
    """
    if not scenario.environment.wind.is_calm:
        raise InputError(
            f"{scenario.origin('environment.wind.model')}: relative equilibria need calm air; "
            "set environment.wind.model = 'none'"
        )
    if model not in ("lumped", "continuum"):
        raise InputError(f"model must be 'lumped' or 'continuum', not {model!r}")
    if drogue_radius_m is not None and not (math.isfinite(drogue_radius_m) and drogue_radius_m >= 0):
        raise InputError(f"--drogue-radius must be a non-negative number of metres, not {drogue_radius_m}")
    directory = None
    if output is not None or plot:
        default = Path("runs") / safe_name(scenario.name) / "equilibrium"
        directory = prepare_output(Path(output) if output is not None else default)
    with FolderLock(directory, "equilibrium") if directory is not None else contextlib.nullcontext():
        request, answers = _answers(scenario, model, drogue_radius_m)
        answers = _above_ground(scenario, answers)
        discretisation = reported_discretisation(scenario).payload() if model == "lumped" else None
        for answer in answers:
            _estimate_discretisation(scenario, model, answer, request)
            _check_towplane(scenario, answer)
        warnings = [w for a in answers for w in a.warnings]
        for line in warnings:
            log(f"warning: {line}")
        rows = [_solution_row(a) for a in answers]
        payload = {
            "scenario": scenario.name,
            "model": model,
            "links": scenario.cable.links if model == "lumped" else None,
            "lumping": scenario.cable.lumping if model == "lumped" else None,
            "cable_discretisation": discretisation,
            "towplane_altitude_m": scenario.environment.altitude_m,
            "request": request,
            "solutions": rows,
            "warnings": warnings,
        }
        if not rows:
            payload["note"] = f"no relative equilibrium ({model} model) matches this request"
        elif model == "lumped" and not _with_stability(scenario):
            payload["note"] = (f"eigenvalues not computed above {STABILITY_MAX_LINKS} links "
                               "(their cost grows as n^3); stable is null")  # fmt: skip
            log(f"note: {payload['note']}")
        if directory is not None:
            write_json(directory / "equilibrium.json", payload)
        if plot:
            target = directory / "equilibrium.png"
            plot_equilibrium([a.solution for a in answers], target,
                             title=f"{scenario.name}: relative equilibria ({model})")  # fmt: skip
            log(f"wrote {target}")
        text = _equilibrium_table(rows, model)
        if discretisation is not None:
            text += f"\ncable: {describe(discretisation)}"
        return JobResult(payload, text)


# --------------------------------------------------------------------------- the questions
def _answers(scenario: Scenario, model: str, drogue_radius_m: float | None) -> tuple[dict, list[Answer]]:
    """The request and its equilibria (module docstring)."""
    altitude = scenario.environment.altitude_m
    tp = scenario.towplane
    command = scenario.path
    if drogue_radius_m is not None:
        period = _period_s(scenario)
        speed = 2 * math.pi * drogue_radius_m / period
        if drogue_radius_m > MAX_LENGTH_M or speed >= MAX_SPEED_M_S:
            raise InputError(
                f"--drogue-radius {drogue_radius_m:g}: at a period of {period:g} s the drogue would fly at "
                f"{speed:.3g} m/s; the model takes drogue circles up to {MAX_LENGTH_M:g} m and "
                f"{MAX_SPEED_M_S:g} m/s"
            )
        omega = tp.direction * 2 * math.pi / period
        request = {"kind": "drogue_radius", "drogue_radius_m": drogue_radius_m, "period_s": period}
        return request, [Answer(_from_drogue(scenario, model, drogue_radius_m, omega), "drogue circle",
                                "towplane_radius_m")]  # fmt: skip
    ends = getattr(kind_module(command.kind), "equilibrium_ends", None)
    if ends is not None:  # a transition: the two end equilibria it goes between
        request, pairs = ends(command, scenario.setup)
        if any(period is None for _, _, period in pairs) and model != "lumped":
            raise InputError(
                f"{scenario.source}: the ends of an {command.kind} are lumped equilibria; use --model lumped"
            )
        answers = []
        for end, radius, period in pairs:
            if period is None:  # the equilibrium of this drogue radius at the towplane's airspeed
                sol = _at_airspeed(scenario, scenario.cable_model(), radius)
            else:
                sol = _from_drogue(scenario, model, radius, tp.direction * 2 * math.pi / period)
            answers.append(Answer(sol, end, "towplane_radius_m"))
        return request, answers
    solutions = eq.solve_orbit(_model_arg(scenario, model), tp.airspeed_m_s, tp.orbit_radius_m, altitude,
                               kind=model, stability=_with_stability(scenario))  # fmt: skip
    if tp.direction < 0:
        solutions = [_mirrored(s) for s in solutions]
    request = {
        "kind": "towplane_orbit",
        "airspeed_m_s": tp.airspeed_m_s,
        "orbit_radius_m": tp.orbit_radius_m,
        "period_s": 2 * math.pi * tp.orbit_radius_m / tp.airspeed_m_s,
    }
    answers = [Answer(s, f"equilibrium {k + 1}", "drogue_radius_m") for k, s in enumerate(solutions)]
    if model == "lumped" and solutions:
        _follow_to_finer(scenario, answers)
    return request, answers


def _follow_to_finer(scenario: Scenario, answers: list[Answer]) -> None:
    """Each orbit answer's counterpart with twice the links: a local search from it, else a full scan."""
    tp = scenario.towplane
    altitude = scenario.environment.altitude_m
    fine_model = refined_model(scenario.cable_model())
    lost = []
    for answer in answers:
        sol = answer.solution
        side = tp.direction * sol.phase_lead_rad  # the counter-clockwise solution's phase
        found = eq.nearest_orbit_solution(fine_model, tp.airspeed_m_s, tp.orbit_radius_m, altitude,
                                          sol.drogue_radius_m, same_side_as=side)  # fmt: skip
        answer.fine_searched = True
        answer.fine_value = None if found is None else float(found.drogue_radius_m)
        if found is None:
            lost.append(answer)
    if lost:  # a full scan with twice the links, paired with the coarse solutions
        fine = eq.solve_orbit(fine_model, tp.airspeed_m_s, tp.orbit_radius_m, altitude, stability=False)
        coarse = [a.solution for a in answers]
        for answer, match in zip(answers, match_refined(coarse, fine), strict=True):
            if answer in lost:
                answer.fine_value = None if match is None else float(match.drogue_radius_m)


def _with_stability(scenario: Scenario) -> bool:
    """Eigenvalues are computed up to :data:`STABILITY_MAX_LINKS` links."""
    return scenario.cable.links <= STABILITY_MAX_LINKS


def _model_arg(scenario: Scenario, model: str):
    return (
        scenario.cable_model()
        if model == "lumped"
        else (scenario.cable, scenario.drogue, scenario.environment.atmosphere)
    )


def _from_drogue(scenario: Scenario, model: str, radius: float, omega: float, rtol: float | None = None):
    altitude = scenario.environment.altitude_m
    try:
        if model == "lumped":
            return eq.lumped_from_drogue(scenario.cable_model(), radius, omega, altitude,
                                         stability=_with_stability(scenario))  # fmt: skip
        return eq.continuum_from_drogue(scenario.cable, scenario.drogue, scenario.environment.atmosphere,
                                        radius, omega, altitude, rtol=rtol or 1e-11)  # fmt: skip
    except ValueError as exc:
        raise InputError(f"{scenario.source}: {exc}") from None


def _at_airspeed(scenario: Scenario, cable_model, radius: float, stability: bool = True):
    try:
        sol = equilibrium_at_airspeed(cable_model, radius, scenario.towplane.airspeed_m_s,
                                      scenario.environment.altitude_m)  # fmt: skip
    except ValueError as exc:
        raise InputError(f"{scenario.source}: {exc}") from None
    if scenario.towplane.direction < 0:
        sol = _mirrored(sol, cable_model)
    if stability and _with_stability(scenario):
        sol.eigenvalues = eq.lumped_stability(cable_model, sol)
        sol.stable = eq.is_stable(sol.eigenvalues)
    return sol


def _mirrored(solution, cable_model=None):
    """A clockwise orbit's equilibrium: the counter-clockwise one seen in a mirror (y -> -y)."""
    out = eq.RelativeEquilibrium(**{**solution.__dict__})
    out.omega_rad_s = -solution.omega_rad_s
    flip = np.array([1.0, -1.0, 1.0])
    out.positions_m = solution.positions_m * flip
    out.top_position_m = solution.top_position_m * flip
    out.phase_lead_rad = -solution.phase_lead_rad
    return out


def _above_ground(scenario: Scenario, answers: list[Answer]) -> list[Answer]:
    kept = [a for a in answers if a.solution.drogue_altitude_m > 0.0]
    if answers and not kept:
        check_above_ground(scenario, min(a.solution.drogue_altitude_m for a in answers))
    if len(kept) < len(answers):
        dropped = len(answers) - len(kept)
        log(f"warning: {dropped} equilibrium(s) left out: the drogue would be below the ground")
    return kept


# --------------------------------------------------------------------------- how good an answer is
def _estimate_discretisation(scenario: Scenario, model: str, answer: Answer, request: dict) -> None:
    """Fill ``answer.refined``: the answer's error estimate (module docstring)."""
    sol = answer.solution
    quantity = answer.quantity
    value = float(getattr(sol, quantity))
    if model == "continuum":
        other = _continuum_loose(scenario, answer, request)
        if other is None:
            answer.refined = {
                "method": "ODE tolerance",
                "quantity": quantity,
                "relative_error_estimate": None,
            }
            return
        error = abs(other - value)
        method = f"ODE tolerance loosened {CONTINUUM_RTOL_FACTOR:g}x"
        answer.refined = {"method": method, "quantity": quantity,
                          "loose_value": other, "error_estimate": error,
                          "relative_error_estimate": error / abs(value) if value else None}  # fmt: skip
    else:
        fine = _refined_answer(scenario, answer, request)
        n = scenario.cable.links
        if fine is None:
            answer.refined = {"method": "n against 2n links", "quantity": quantity, "links": n,
                              "refined_links": 2 * n, "refined_value": None,
                              "relative_error_estimate": None}  # fmt: skip
            answer.warnings.append(
                f"{answer.label}: no counterpart with {2 * n} links; this equilibrium may be an artefact of "
                f"the {n}-link discretisation"
            )
            return
        order = CONVERGENCE_ORDER[scenario.cable.lumping]
        extrapolated, error = richardson(value, fine, order=order)
        method = f"n against 2n links, {_ORDER_NAMES[order]} Richardson"
        answer.refined = {"method": method, "quantity": quantity, "lumping": scenario.cable.lumping,
                          "links": n, "refined_links": 2 * n, "refined_value": fine,
                          "extrapolated_value": extrapolated, "error_estimate": error,
                          "relative_error_estimate": error / abs(value) if value else None}  # fmt: skip
    relative = answer.refined.get("relative_error_estimate")
    if relative is not None and relative > ERROR_WARNING:
        answer.warnings.append(
            f"{answer.label}: {quantity} {value:.4g} has an estimated discretisation error of "
            f"{100 * relative:.3g} % ({answer.refined['method']}; extrapolated "
            f"{answer.refined.get('extrapolated_value', answer.refined.get('loose_value')):.4g})"
        )


def _refined_answer(scenario: Scenario, answer: Answer, request: dict) -> float | None:
    """The same answer with twice the links (None when that model has no counterpart)."""
    if answer.fine_searched:
        return answer.fine_value
    fine_model = refined_model(scenario.cable_model())
    sol = answer.solution
    altitude = scenario.environment.altitude_m
    try:
        if request["kind"] == "equilibrium_transition_ends":
            return float(
                _at_airspeed(scenario, fine_model, sol.drogue_radius_m, stability=False).towplane_radius_m
            )
        fine = eq.lumped_from_drogue(fine_model, sol.drogue_radius_m, sol.omega_rad_s, altitude)
        return float(fine.towplane_radius_m)
    except (ValueError, InputError):
        return None


def _continuum_loose(scenario: Scenario, answer: Answer, request: dict) -> float | None:
    """The continuum answer with the ODE tolerance loosened (towplane radius, or drogue radius)."""
    sol = answer.solution
    rtol = sol.residual * CONTINUUM_RTOL_FACTOR
    problem = ContinuumProblem(scenario.cable, scenario.drogue, scenario.environment.atmosphere,
                               scenario.cable_model().gravity, rtol)  # fmt: skip
    altitude = scenario.environment.altitude_m
    loose = problem.solution(sol.drogue_radius_m, sol.omega_rad_s, altitude, sol.height_m)
    if loose is None:
        return None
    if answer.quantity == "towplane_radius_m":
        return float(loose.towplane_radius_m)
    # the drogue radius of the loose model for this orbit: one Newton step from the tight root
    step = 1e-4 * max(sol.drogue_radius_m, 1.0)
    tight = ContinuumProblem(scenario.cable, scenario.drogue, scenario.environment.atmosphere,
                             scenario.cable_model().gravity, sol.residual)  # fmt: skip
    up = tight.solution(sol.drogue_radius_m + step, sol.omega_rad_s, altitude, sol.height_m)
    down = tight.solution(max(sol.drogue_radius_m - step, 0.0), sol.omega_rad_s, altitude, sol.height_m)
    if up is None or down is None:
        return None
    slope = (up.towplane_radius_m - down.towplane_radius_m) / (sol.drogue_radius_m + step - max(
        sol.drogue_radius_m - step, 0.0))  # fmt: skip
    if slope == 0:
        return None
    return float(sol.drogue_radius_m - (loose.towplane_radius_m - sol.towplane_radius_m) / slope)


def _check_towplane(scenario: Scenario, answer: Answer) -> None:
    """``towplane_limits`` of the answer's orbit, and a warning when a limit is exceeded."""
    sol = answer.solution
    if not (sol.towplane_radius_m > 0 and sol.towplane_airspeed_m_s > 0):
        return
    report = orbit_limits(
        sol, radius_m=sol.towplane_radius_m, airspeed_m_s=sol.towplane_airspeed_m_s,
        altitude_m=sol.towplane_altitude_m, direction=1 if sol.omega_rad_s >= 0 else -1,
        limits=limits_from_scenario(scenario), atmosphere=scenario.environment.atmosphere,
    )  # fmt: skip
    d = report.to_dict()
    answer.limits = {"feasible": d["feasible"], "violated": d["violated"], "max_bank_deg": d["max_bank_deg"],
                     "airspeed_m_s": sol.towplane_airspeed_m_s,
                     "max_load_factor": d["max_load_factor"]}  # fmt: skip
    if not report.feasible:
        worst = "; ".join(
            f"{name} {c.worst_value:.4g}"
            + (f" (limit {float(c.limit):.4g})" if np.ndim(c.limit) == 0 else "")
            for name, c in report.checks.items() if not c.ok
        )  # fmt: skip
        answer.warnings.append(
            f"{answer.label}: the towplane orbit ({sol.towplane_radius_m:.4g} m at "
            f"{sol.towplane_airspeed_m_s:.4g} m/s) exceeds its limits: {worst}"
        )


# --------------------------------------------------------------------------- output
def drogue_phase_deg(solution: eq.RelativeEquilibrium) -> float:
    """The drogue's angle about the axis from the tow point, positive ahead, in (-180, 180] [deg]."""
    ahead = -math.copysign(1.0, solution.omega_rad_s or 1.0) * solution.phase_lead_rad
    wrapped = (ahead + math.pi) % (2 * math.pi) - math.pi
    if wrapped == -math.pi:
        wrapped = math.pi
    return math.degrees(wrapped)


def _solution_row(answer: Answer) -> dict[str, Any]:
    solution = answer.solution
    lam = solution.eigenvalues
    phase = drogue_phase_deg(solution)
    return {
        "label": answer.label,
        "drogue_radius_m": float(solution.drogue_radius_m),
        "towplane_radius_m": float(solution.towplane_radius_m),
        "towplane_airspeed_m_s": float(solution.towplane_airspeed_m_s),
        "period_s": float(2 * math.pi / abs(solution.omega_rad_s)),
        "height_m": float(solution.height_m),
        "drogue_altitude_m": float(solution.drogue_altitude_m),
        "top_tension_N": float(solution.top_tension_N),
        "top_tension_elevation_deg": float(solution.top_tension_elevation_deg),
        "drogue_phase_deg": phase,
        "drogue_side": "same" if abs(phase) < 90.0 else "opposite",
        "stable": None if solution.stable is None else bool(solution.stable),
        "max_growth_rate_1_s": None if lam is None else float(np.max(np.real(lam))),
        "eigenvalues": None if lam is None else [[float(z.real), float(z.imag)] for z in lam],
        "discretisation": answer.refined,
        "towplane_limits": answer.limits,
    }


def _equilibrium_table(rows: list[dict[str, Any]], model: str) -> str:
    if not rows:
        return f"no relative equilibrium ({model} model) matches this request"
    header = (
        f"{'R_drogue [m]':>13} {'R_tow [m]':>10} {'V_tow [m/s]':>11} {'period [s]':>10} "
        f"{'height [m]':>10} {'z_drogue [m]':>12} {'T_top [N]':>9} {'phase [deg]':>11} {'stable':>7} "
        f"{'disc. err':>9} {'limits':>7}"
    )
    lines = [f"relative equilibria ({model} model):", header]
    for r in rows:
        stable = "-" if r["stable"] is None else ("yes" if r["stable"] else "NO")
        err = r["discretisation"].get("relative_error_estimate")
        err_text = "-" if err is None else f"{100 * err:.2g} %"
        lim = r["towplane_limits"]
        lim_text = "-" if lim is None else ("ok" if lim["feasible"] else "OVER")
        lines.append(
            f"{r['drogue_radius_m']:13.3f} {r['towplane_radius_m']:10.2f} {r['towplane_airspeed_m_s']:11.2f} "
            f"{r['period_s']:10.2f} {r['height_m']:10.1f} {r['drogue_altitude_m']:12.1f} "
            f"{r['top_tension_N']:9.1f} {r['drogue_phase_deg']:11.1f} {stable:>7} {err_text:>9} {lim_text:>7}"
        )
    return "\n".join(lines)


def _period_s(scenario: Scenario) -> float:
    """The period of ``--drogue-radius``: the drogue circle's, else the nominal towplane orbit's [s]."""
    period = getattr(scenario.path, "drogue_period_s", None)
    if period:
        return period
    tp = scenario.towplane
    return 2 * math.pi * tp.orbit_radius_m / tp.airspeed_m_s
