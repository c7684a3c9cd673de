"""``cosim plan`` in wind: the optimised wind orbit (paper Figs. 4-6) and the perfect drogue circle (Fig. 7).

The domain work lives below the app layer: the periodic plans and their settled starts in
:mod:`cosim.planning.periodic_plan`, the optimised orbit and its disk cache in
:mod:`cosim.planning.wind_orbit_plan`, the thrust limits in :mod:`cosim.planning.engine_limits`,
the run plans in :mod:`cosim.coupling.plan_kinds`. This module maps a scenario to those typed
objects, and writes and draws the two plan jobs.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from cosim.app.output import JobResult, prepare_output, safe_name, write_json
from cosim.app.progress import log
from cosim.app.scenario import Scenario, limits_from_scenario
from cosim.app.wind_plots import plot_perfect_circle, plot_wind_orbit
from cosim.coupling.periodic_run import PeriodicRun
from cosim.coupling.plan_kinds import wind_orbit as wind_orbit_kind
from cosim.coupling.runlog import write_table
from cosim.errors import refuse_or_warn
from cosim.physics.equilibrium import RelativeEquilibrium
from cosim.physics.storage import check_cache_directory
from cosim.planning import engine_limits as _engine
from cosim.planning.commands import command_table
from cosim.planning.limits import Limits, check_limits
from cosim.planning.paths import Circle
from cosim.planning.periodic_fit import fit_in_rising_wind
from cosim.planning.periodic_plan import steady_start
from cosim.planning.wind_orbit import WindOrbit
from cosim.planning.wind_orbit_plan import optimised_orbit as _optimised_orbit

__all__ = [
    "PeriodicPlan", "engine_limits", "optimised_orbit", "perfect_circle_plan_job", "steady_start",
    "wind_orbit_plan_job",
]  # fmt: skip

#: The periodic wind path flown as a run plan (:class:`cosim.coupling.periodic_run.PeriodicRun`).
PeriodicPlan = PeriodicRun


def engine_limits(scenario: Scenario, thrust_margin: float = 0.0, **changes: float) -> Limits:
    """The ``[towplane]`` limits with the whole engine range (:func:`~.engine_limits.engine_limits`)."""
    return _engine.engine_limits(
        limits_from_scenario(scenario), thrust_margin, scenario.setup.aircraft, **changes
    )


def optimised_orbit(scenario: Scenario, *, use_cache: bool = True) -> tuple[WindOrbit, RelativeEquilibrium]:
    """The optimised wind orbit of a ``wind_orbit`` scenario (cached) and the nominal equilibrium."""
    setup = scenario.setup.for_planning()
    command = scenario.path
    limits = wind_orbit_kind.optimiser_limits(command, setup)
    nominal, _ = wind_orbit_kind.chosen_nominal(command, setup, log=log)
    return _optimised_orbit(nominal, command, limits, use_cache=use_cache, log=log)


# --------------------------------------------------------------------------- cosim plan
def wind_orbit_plan_job(scenario: Scenario, *, output: Path | None = None, strict: bool = False) -> JobResult:
    """``cosim plan`` of a ``wind_orbit`` scenario: optimise (or read the cache), check, write, report.

    Files: ``towplane_path.csv`` (one period on the fine grid: tow point, tow force and the
    point-mass flight state), ``drogue_path.csv`` (the drogue in the periodic state),
    ``plan.json`` and ``wind_orbit.png``.
    """
    check_cache_directory()  # before minutes of optimisation whose result it keeps
    directory = prepare_output(
        Path(output) if output is not None else Path("runs") / safe_name(scenario.name) / "plan"
    )
    result, _ = optimised_orbit(scenario)
    s = result.report.state
    p, v, a = result.orbit(s.time_s)
    towplane = {"t_s": s.time_s}
    for name, values in (("", p), ("v", v), ("a", a)):
        unit = {"": "m", "v": "m_s", "a": "m_s2"}[name]
        towplane.update({f"{name}{axis}_{unit}": values[:, i] for i, axis in enumerate("xyz")})
    towplane.update(
        bank_deg=np.degrees(s.bank_rad), airspeed_m_s=s.airspeed_m_s, climb_rate_m_s=s.climb_rate_m_s,
        longitudinal_acceleration_m_s2=s.longitudinal_acceleration_m_s2,
        thrust_required_N=s.thrust_required_N, thrust_available_N=s.thrust_available_N,
    )  # fmt: skip
    drogue = {"t_s": s.time_s, **{f"{axis}_m": result.fine_drogue_m[:, i] for i, axis in enumerate("xyz")}}
    facts = result.to_dict()
    summary: dict[str, Any] = {
        "scenario": scenario.name,
        "source": scenario.source,
        "status": "feasible" if result.feasible else "infeasible",
        "path": command_table(scenario.path),
        **{k: v for k, v in facts.items() if k != "periodic_state"},
        "periodic_state": facts["periodic_state"],
        "plain_periodic_state": result.start_state.to_dict(),
        "limits_used": {
            "max_bank_deg": math.degrees(result.limits.max_bank_rad),
            "min_airspeed_m_s": result.limits.min_airspeed_m_s,
            "max_airspeed_m_s": result.limits.max_airspeed_m_s,
            "max_climb_rate_m_s": result.limits.max_climb_rate_m_s,
            "max_longitudinal_acceleration_m_s2": result.limits.max_longitudinal_acceleration_m_s2,
        },
    }
    files = {
        "towplane_path": str(write_table(directory / "towplane_path.csv", towplane)),
        "drogue_path": str(write_table(directory / "drogue_path.csv", drogue)),
        "plot": str(plot_wind_orbit(result, directory / "wind_orbit.png", title=scenario.name)),
    }
    summary["files"] = files
    write_json(directory / "plan.json", summary)
    files["summary"] = str(directory / "plan.json")
    log(f"plan: wrote {directory}")
    if not result.feasible:
        line = f"wind orbit infeasible: violated {', '.join(result.report.violated) or 'cable tension'}"
        refuse_or_warn(line, strict, log)
    active = ", ".join(result.active_limits) or "none"
    text = "\n".join(
        [
            f"plan {scenario.name}: {summary['status']} (optimised wind orbit, {result.objective})",
            f"  drogue excursion        {result.start_excursion_m:.1f} m plain (ground-timed) -> "
            f"{result.excursion_m:.1f} m optimised ({100 * result.reduction:.1f} % less)",
            f"  circle deviation        {facts['start_circle_deviation_rms_m']:.1f} -> "
            f"{facts['circle_deviation_rms_m']:.1f} m rms",
            f"  active limits           {active}",
            f"  optimiser               {result.message} ({result.iterations} iterations, "
            f"{result.forward_runs} one-period runs, {result.wall_time_s:.0f} s)",
        ]
    )
    return JobResult(summary, text)


# --------------------------------------------------------------------------- paper Figure 7
#: Samples per period of the perfect circle's record (the forward fit's grid).
CIRCLE_SAMPLES_PER_PERIOD = 160
#: Periods of the independent replay of the fitted towplane path.
REPLAY_PERIODS = 3


def perfect_circle_plan_job(
    scenario: Scenario, circle: Circle, *, output: Path | None = None, strict: bool = False
) -> JobResult:
    """``cosim plan`` of a drogue circle in wind: the towplane path whose forward run draws the circle.

    The path is the forward-model periodic fit of the circle (:func:`cosim.planning.periodic_fit.
    fit_in_rising_wind`: Gauss-Newton through the forward cable model, the wind brought in by
    continuation). It is checked by an independent replay (``CableModel.simulate`` from the
    fitted cable state, :data:`REPLAY_PERIODS` periods at T / 640): the replay error is the
    drogue's largest distance from the circle. Every towplane limit is then checked along it, and
    the report says by how much each is exceeded (paper Fig. 7: "not achievable for current
    aircraft").
    """
    directory = prepare_output(
        Path(output) if output is not None else Path("runs") / safe_name(scenario.name) / "plan"
    )
    model = scenario.cable_model()
    period = circle.period_s
    t = np.arange(CIRCLE_SAMPLES_PER_PERIOD) * (period / CIRCLE_SAMPLES_PER_PERIOD)
    log(
        f"plan: fitting the towplane path of a perfect {circle.radius_m:g} m drogue circle through the "
        "forward model"
    )
    fit, stages = fit_in_rising_wind(
        t, circle.position(t), model, period_s=period, harmonics=scenario.path.harmonics, log=log,
    )  # fmt: skip
    orbit = fit.orbit
    replay_model = scenario.cable_model()
    p0, v0, a0 = orbit(np.array([orbit.t0_s]))
    replay_model.init(p0[0], v0[0], fit.initial_positions_m, fit.initial_velocities_m_s, time_s=orbit.t0_s,
                      tow_acceleration=a0[0])  # fmt: skip
    history = replay_model.simulate(orbit, REPLAY_PERIODS * period, period / 640, stop_on_slack=False)
    error = np.linalg.norm(history.drogue_m - circle.position(history.time_s), axis=1)
    last = history.time_s >= history.time_s[-1] - period - 1e-9
    tr, hp = history.time_s[last], history.top_position_m[last]
    p, v, a = orbit(tr)
    first, tension = history.positions_m[last, 0], history.tensions_N[last, 0]
    force = replay_model.force_on_towplane(hp, v, a, first, tension)
    limits = limits_from_scenario(scenario)
    report = check_limits(
        tr, p, v, a, force, limits=limits, wind=model.wind, atmosphere=model.atmosphere, gravity=model.gravity
    )
    exceeded = {
        name: {
            "limit": float(c.limit) if np.ndim(c.limit) == 0 else None,
            "worst_value": c.worst_value,
            "exceeded_by": max(0.0, -c.worst_margin),
            "fraction_of_period_violated": float(np.mean(c.margin < 0)),
        }
        for name, c in report.checks.items()
    }
    state = report.state
    towplane = {"t_s": tr, **{f"{axis}_m": p[:, i] for i, axis in enumerate("xyz")}}
    towplane.update(bank_deg=np.degrees(state.bank_rad), airspeed_m_s=state.airspeed_m_s,
                    climb_rate_m_s=state.climb_rate_m_s)  # fmt: skip
    drogue = {"t_s": history.time_s, **{f"{axis}_m": history.drogue_m[:, i] for i, axis in enumerate("xyz")},
              "error_m": error}  # fmt: skip
    summary: dict[str, Any] = {
        "scenario": scenario.name,
        "source": scenario.source,
        "status": "feasible" if report.feasible and history.tensions_N.min() >= 0.0 else "infeasible",
        "method": "forward-model periodic fit (cosim.planning.periodic_fit.fit_in_rising_wind)",
        "path": command_table(scenario.path),
        "circle": circle.to_dict(),
        "replay_error_max_m": float(error.max()),
        "replay_error_rms_m": float(np.sqrt(np.mean(error**2))),
        "replay_periods": REPLAY_PERIODS,
        "min_tension_N": float(history.tensions_N.min()),
        "cable_must_push": bool(history.tensions_N.min() < 0.0),
        "fit": fit.to_dict(),
        "continuation": stages,
        "airspeed_range_m_s": [float(state.airspeed_m_s.min()), float(state.airspeed_m_s.max())],
        "bank_range_deg": [float(np.degrees(state.bank_rad).min()), float(np.degrees(state.bank_rad).max())],
        "towplane_altitude_range_m": [float(p[:, 2].min()), float(p[:, 2].max())],
        "max_climb_rate_m_s": float(np.abs(state.climb_rate_m_s).max()),
        "violated_limits": report.violated,
        "limits": exceeded,
        "orbit": orbit.to_dict(),
    }
    files = {
        "towplane_path": str(write_table(directory / "towplane_path.csv", towplane)),
        "drogue_path": str(write_table(directory / "drogue_path.csv", drogue)),
        "plot": str(plot_perfect_circle(summary, p, history.drogue_m, state, report, directory / "fig7.png")),
    }
    summary["files"] = files
    write_json(directory / "plan.json", summary)
    files["summary"] = str(directory / "plan.json")
    log(f"plan: wrote {directory}")
    line = "perfect circle infeasible: " + "; ".join(
        f"{name} worst {e['worst_value']:.4g} (limit {e['limit']:.4g})" if e["limit"] is not None
        else f"{name} short by {e['exceeded_by']:.4g}"
        for name, e in exceeded.items() if e["exceeded_by"] > 0
    )  # fmt: skip
    if summary["cable_must_push"]:
        line += f"; cable tension down to {summary['min_tension_N']:.0f} N (the cable would have to push)"
    if summary["status"] == "infeasible":
        refuse_or_warn(line, strict, log)
    lo, hi = summary["airspeed_range_m_s"]
    blo, bhi = summary["bank_range_deg"]
    text = "\n".join(
        [
            f"plan {scenario.name}: {summary['status']} (perfect drogue circle, forward-model fit)",
            f"  replay error (drogue)   max {summary['replay_error_max_m']:.3g} m, rms "
            f"{summary['replay_error_rms_m']:.3g} m over {REPLAY_PERIODS} periods",
            f"  towplane airspeed       {lo:.1f} .. {hi:.1f} m/s",
            f"  towplane bank           {blo:.1f} .. {bhi:.1f} deg",
            f"  towplane altitude       {p[:, 2].min():.0f} .. {p[:, 2].max():.0f} m, climb rate up to "
            f"{summary['max_climb_rate_m_s']:.1f} m/s",
            f"  violated limits         {', '.join(report.violated) or 'none'}",
            f"  cable tension           down to {summary['min_tension_N']:.0f} N"
            + (" (the cable would have to push)" if summary["cable_must_push"] else ""),
        ]
    )
    return JobResult(summary, text)
