"""What ``cosim run`` reports: the summary payload (``summary.json``) and its text.

The common part (status, drogue circle, bank, airspeed, tension, timing) is built here; the run
plan adds its own entries and lines (:meth:`cosim.coupling.run_plan.RunPlan.report` and
:meth:`~cosim.coupling.run_plan.RunPlan.summary_text`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from cosim.app.discretisation import describe
from cosim.coupling.runlog import RunLog
from cosim.coupling.settings import TowplaneConfig
from cosim.planning.limits import LimitsReport

__all__ = [
    "SUMMARY_KEYS", "flown_limits", "interrupted_message", "limits_line", "limits_payload", "summary_text",
    "target_line",
]  # fmt: skip

#: Metrics copied into the payload and summary.json, in this order.
SUMMARY_KEYS = (
    "status",
    "message",
    "drogue_radius_m",
    "drogue_center_m",
    "drogue_circle",
    "drogue_altitude_excursion_m",
    "drogue_mean_altitude_m",
    "drogue_fit_rms_m",
    "towplane_radius_m",
    "towplane_center_m",
    "window_s",
    "revolutions",
    "max_bank_deg",
    "min_airspeed_m_s",
    "max_airspeed_m_s",
    "initial_tension_N",
    "max_tension_N",
    "realtime_factor",
    "wall_time_s",
    "duration_s",
    "steps",
)


def interrupted_message(record: RunLog) -> str:
    """The message of a run stopped by the user."""
    t = float(record.column("t_s")[-1]) if len(record) else 0.0
    return f"stopped by the user at t = {t:.3f} s; the data up to then is kept"


def limits_line(report: LimitsReport, what: str) -> str:
    """One line naming the limits that `what` exceeds, with the worst values."""
    parts = [
        f"{name} {c.worst_value:.4g} (limit {float(np.max(c.limit)):.4g})" if np.ndim(c.limit) == 0
        else f"{name} {c.worst_value:.4g} (margin {c.worst_margin:.3g})"
        for name, c in report.checks.items() if not c.ok
    ]  # fmt: skip
    return f"{what} exceeds the towplane limits: " + "; ".join(parts)


def limits_payload(report: LimitsReport) -> dict[str, object]:
    """The limit check for ``summary.json``: feasible, which limits are exceeded, worst values."""
    d = report.to_dict()
    return {
        "feasible": d["feasible"],
        "violated": d["violated"],
        "max_bank_deg": d["max_bank_deg"],
        "min_airspeed_m_s": d["min_airspeed_m_s"],
        "max_airspeed_m_s": d["max_airspeed_m_s"],
        "max_load_factor": d["max_load_factor"],
        "checks": {name: {k: c[k] for k in ("limit", "worst_value", "worst_time_s", "worst_margin", "ok")}
                   for name, c in d["checks"].items()},
    }  # fmt: skip


def flown_limits(metrics: Mapping[str, object], towplane: TowplaneConfig) -> dict[str, object]:
    """The flight's bank, airspeed and climb-rate extremes against the towplane's limits (``flown_limits``).

    ``within`` is true only if each extreme is known and inside its limit (a NaN fails).
    """
    bank = float(metrics.get("max_bank_deg", math.nan))
    low = float(metrics.get("min_airspeed_m_s", math.nan))
    high = float(metrics.get("max_airspeed_m_s", math.nan))
    climb = float(metrics.get("max_climb_rate_m_s", math.nan))
    bank_limit = math.degrees(towplane.max_bank_rad)
    return {
        "max_bank_deg": bank,
        "max_bank_limit_deg": bank_limit,
        "airspeed_range_m_s": [low, high],
        "airspeed_band_m_s": [towplane.min_airspeed_m_s, towplane.max_airspeed_m_s],
        "max_climb_rate_m_s": climb,
        "max_climb_rate_limit_m_s": towplane.max_climb_rate_m_s,
        "within": bool(
            bank <= bank_limit and towplane.min_airspeed_m_s <= low and high <= towplane.max_airspeed_m_s
            and climb <= towplane.max_climb_rate_m_s
        ),
    }


def target_line(t: Mapping[str, Any]) -> str:
    """The drogue against ``[drogue] target_m``: the target, the predicted and the flown mean."""
    (x, y), (px, py), (fx, fy) = t["target_m"], t["predicted_mean_m"][:2], t["flown_mean_m"][:2]
    return (
        f"  drogue target       ({x:g}, {y:g}) m: predicted mean ({px:.2f}, {py:.2f}) m, "
        f"{t['predicted_to_target_m']:.3f} m off; flown (last revolution) ({fx:.2f}, {fy:.2f}) m, "
        f"{t['flown_to_target_m']:.2f} m off (at most {t['flown_to_target_max_m']:.2f} m after the first)"
    )


def summary_text(p: Mapping[str, object], towplane: str, directory: Path) -> str:
    """The run's text summary: the status, the plan's lines `towplane`, the drogue and the towplane."""
    circle = p.get("drogue_circle", {})
    status = circle.get("status", "settled")
    where = f"over {p['revolutions']} revolution(s)"
    if status == "poor_fit":
        radius_line = (
            f"  drogue circle       poor fit, no radius: residual {circle.get('fit_rms_m', math.nan):.3g} m "
            f"{where}"
        )
    else:
        radius_line = (
            f"  drogue radius       {p['drogue_radius_m']:.3f} m about ({p['drogue_center_m'][0]:.2f}, "
            f"{p['drogue_center_m'][1]:.2f}) m {where}"
        )
        if status != "settled":
            radius_line += f"\n  drogue circle       NOT SETTLED: {circle.get('reason', status)}"
    lines = [
        f"cosim run {p['scenario']}: {p['status']}" + (f" ({p['message']})" if p.get("message") else ""),
        towplane,
        radius_line,
        f"  drogue altitude     {p['drogue_mean_altitude_m']:.1f} m, "
        f"excursion {p['drogue_altitude_excursion_m']:.3f} m",
        f"  max bank            {p['max_bank_deg']:.1f} deg; airspeed {p['min_airspeed_m_s']:.1f} .. "
        f"{p['max_airspeed_m_s']:.1f} m/s",
        f"  top tension         {p['initial_tension_N']:.1f} N at the start, "
        f"{p['max_tension_N']:.1f} N at most",
        f"  realtime factor     {p['realtime_factor']:.0f} x",
    ]
    if "drogue_target" in p:
        lines.append(target_line(p["drogue_target"]))
    if "cable_discretisation" in p:
        lines.append(f"  cable               {describe(p['cable_discretisation'])}")
    lines.append(f"  output              {directory}")
    return "\n".join(lines)
