"""The metrics a sweep can tabulate: a declared table of names, units and where each one is found.

Every ``metrics = [...]`` name of a sweep file must be a row of :data:`METRICS` (or an explicit
dotted payload path such as ``"tracking.tow_point.rms_m"``); an unknown name is refused when the
sweep file is read (exit code 2), naming it and listing the known ones. Each row says, per job
mode, the payload paths where the value is found, tried in order: the flatness plan's
``plan.json`` and the wind plans' differ, and so do an orbit run's ``summary.json`` and a path
run's. A name that a case's payload does not carry is an empty cell.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from cosim.errors import InputError

__all__ = ["METRICS", "Metric", "check_metric_names", "metric_value"]

Scalar = str | int | float | bool | None


@dataclass(frozen=True)
class Metric:
    """One column a sweep can tabulate.

    Attributes
    ----------
    name : str
    unit : str
        SI unit ("" for a flag or a count).
    description : str
    paths : mapping
        Job mode (``"equilibrium"``, ``"plan"``, ``"run"``) -> the dotted payload paths tried in order.
    """

    name: str
    unit: str
    description: str
    paths: Mapping[str, tuple[str, ...]] = field(default_factory=dict)


def _metric(name: str, unit: str, description: str, **paths: tuple[str, ...] | str) -> Metric:
    return Metric(name, unit, description, {k: (v,) if isinstance(v, str) else v for k, v in paths.items()})


_TOP = "{name}"  # the payload's own key of the same name

#: The sweep's metrics, by name.
METRICS: dict[str, Metric] = {
    m.name: m
    for m in (
        _metric("feasible", "", "the plan or the orbit is inside every limit",
                plan=("feasible", "limits_feasible"), run="limits.feasible"),
        _metric("drogue_radius_m", "m", "drogue circle radius",
                equilibrium=_TOP, run=_TOP),
        _metric("drogue_altitude_excursion_m", "m", "drogue altitude range over the window", run=_TOP),
        _metric("drogue_mean_altitude_m", "m", "drogue mean altitude over the window", run=_TOP),
        _metric("drogue_altitude_m", "m", "drogue altitude of the equilibrium", equilibrium=_TOP),
        _metric("towplane_radius_m", "m", "towplane (tow point) orbit radius", equilibrium=_TOP, run=_TOP),
        _metric("towplane_airspeed_m_s", "m/s", "towplane airspeed of the equilibrium", equilibrium=_TOP),
        _metric("bank_deg", "deg", "coordinated-turn bank atan(V^2/(g R))",
                equilibrium=_TOP),
        _metric("period_s", "s", "period of the orbit or the drogue circle", equilibrium=_TOP,
                plan="path.period_s", run=("path.period_s",)),
        _metric("top_tension_N", "N", "top tension of the equilibrium", equilibrium=_TOP),
        _metric("stable", "", "the equilibrium is stable", equilibrium=_TOP),
        _metric("solutions", "", "number of equilibria found", equilibrium=_TOP),
        _metric("height_m", "m", "tow point above the drogue in the equilibrium", equilibrium=_TOP),
        _metric("drogue_phase_deg", "deg", "the drogue's angle ahead of the tow point", equilibrium=_TOP),
        _metric("max_bank_deg", "deg", "largest bank", plan=("max_bank_deg", "limits_used.max_bank_deg"),
                run=_TOP),
        _metric("min_airspeed_m_s", "m/s", "least airspeed",
                plan=("min_airspeed_m_s", "limits_used.min_airspeed_m_s"), run=_TOP),
        _metric("max_airspeed_m_s", "m/s", "largest airspeed",
                plan=("max_airspeed_m_s", "limits_used.max_airspeed_m_s"), run=_TOP),
        _metric("max_climb_rate_m_s", "m/s", "largest climb or sink rate", plan=_TOP,
                run="flown_limits.max_climb_rate_m_s"),
        _metric("max_load_factor", "", "largest load factor", run="limits.max_load_factor"),
        _metric("max_tension_N", "N", "largest top tension", plan=_TOP, run=_TOP),
        _metric("min_tension_N", "N", "least tension", plan=_TOP),
        _metric("initial_tension_N", "N", "top tension at the start", run=_TOP),
        _metric("replay_error_max_m", "m", "replayed drogue's largest distance from the plan",
                plan=_TOP),
        _metric("replay_error_rms_m", "m", "replayed drogue's rms distance from the plan",
                plan=_TOP),
        _metric("request_deviation_max_m", "m", "largest deviation of the plan from the request", plan=_TOP),
        _metric("excursion_m", "m", "optimised drogue excursion (wind orbit)", plan=_TOP),
        _metric("reduction", "", "fraction of the plain orbit's excursion removed (wind orbit)", plan=_TOP),
        _metric("start_excursion_m", "m",
                "drogue excursion of the orbit the optimiser starts from (wind orbit)", plan=_TOP),
        _metric("start_circle_deviation_rms_m", "m",
                "drogue's rms deviation from a circle on the orbit the optimiser starts from", plan=_TOP),
        _metric("optimiser_iterations", "", "SLSQP iterations of the wind orbit's optimiser",
                plan="iterations"),
        _metric("active_limits", "",
                "the limits at their bounds at the optimum, space-separated (wind orbit)", plan=_TOP),
        _metric("circle_deviation_rms_m", "m", "drogue's rms deviation from a circle",
                plan=_TOP),
        _metric("first_drift_m", "m", "drift of the drogue's mean position in the first revolution",
                run="settled.first_drift_m"),
        _metric("max_drift_m", "m", "largest drift of the drogue's mean position per revolution",
                run="settled.max_drift_m"),
        _metric("revolutions", "", "whole revolutions in the metrics window", run=_TOP),
        _metric("realtime_factor", "", "simulated time over wall time", run=_TOP),
        _metric("tow_point_rms_m", "m", "tow point's rms distance from its plan",
                run="tracking.tow_point.rms_m"),
        _metric("drogue_rms_m", "m", "drogue's rms distance from its plan", run="tracking.drogue.rms_m"),
        _metric("orbit_radius_m", "m", "orbit radius flown (the tightest within the limits, or the nominal)",
                run=("orbit_choice.radius_m", "orbit.radius_m")),
        _metric("active_limit", "", "the limit that forbids a tighter orbit",
                run="orbit_choice.active_limit"),
        _metric("plain_excursion_m", "m",
                "drogue altitude range of the plain orbit a tightest wind orbit's optimiser starts from",
                run="orbit_choice.plain_excursion_m"),
        _metric("start_worst_margin", "",
                "worst scaled limit margin of that start on the optimiser's grid (>= 0: inside the limits)",
                run="orbit_choice.start_worst_margin"),
        _metric("planned_max_bank_deg", "deg", "largest bank of the limit check before flying",
                run="limits.max_bank_deg"),
        _metric("planned_max_load_factor", "", "largest load factor of the limit check before flying",
                run="limits.max_load_factor"),
        _metric("flown_within_limits", "", "the flown bank, airspeed and climb rate stayed within the limits",
                run="flown_limits.within"),
        _metric("drogue_downwind_m", "m", "drogue mean offset downwind of the orbit centre (last revolution)",
                run="drogue_mean_position.downwind_m"),
        _metric("drogue_crosswind_m", "m",
                "drogue's mean position across the wind from the orbit's centre, left of downwind positive",
                run="drogue_mean_position.crosswind_m"),
        _metric("predicted_excursion_m", "m", "drogue altitude range of the periodic state",
                run="flown_vs_prediction.drogue_excursion_predicted_m"),
        _metric("excursion_vs_prediction", "", "flown excursion over predicted, less 1",
                run="flown_vs_prediction.relative_difference"),
        _metric("target_predicted_to_target_m", "m",
                "drogue's predicted revolution mean from its [drogue] target_m (horizontal)",
                run="drogue_target.predicted_to_target_m"),
        _metric("target_flown_to_target_m", "m",
                "drogue's flown mean over the last revolution from its target (horizontal)",
                run="drogue_target.flown_to_target_m"),
        _metric("target_flown_to_target_max_m", "m",
                "drogue's flown revolution means from its target, largest after the first revolution",
                run="drogue_target.flown_to_target_max_m"),
        _metric("target_flown_to_target_rms_m", "m",
                "RMS of the drogue's flown revolution means' distances from its target, after the first",
                run="drogue_target.flown_to_target_rms_m"),
    )
}  # fmt: skip


def check_metric_names(names: list[str] | tuple[str, ...], mode: str, file: object) -> None:
    """Refuse a metric name that is not in :data:`METRICS` (dotted payload paths pass).

    Raises
    ------
    InputError
        One line naming the unknown metric(s) and listing the known ones for `mode`.
    """
    unknown = [n for n in names if n not in METRICS and "." not in n]
    if unknown:
        known = ", ".join(sorted(n for n, m in METRICS.items() if mode in m.paths))
        raise InputError(f"{file}: unknown metric(s) {', '.join(unknown)} for mode '{mode}' (known: {known})")


def _at(payload: Mapping[str, object], path: str) -> object:
    node: object = payload
    for part in path.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return None
        node = node[part]
    return node


def metric_value(payload: Mapping[str, object], name: str, mode: str) -> Scalar:
    """The value of metric `name` in a job payload of `mode` (None when absent).

    A list of names is one cell, its names separated by spaces; other tables are not cells.
    """
    metric = METRICS.get(name)
    paths = (name,) if metric is None else tuple(p.format(name=name) for p in metric.paths.get(mode, ()))
    for path in paths:
        value = _at(payload, path)
        if isinstance(value, list) and all(isinstance(item, str) for item in value):
            return " ".join(value)
        if value is not None:
            return value if isinstance(value, str | int | float | bool) else None
    return None
