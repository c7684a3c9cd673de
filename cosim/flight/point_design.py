"""The autopilot's design at an operating point: trim, linearize, design and analyze (:func:`design`).

A pure function of its arguments, the aircraft and the operating point, so that it can be cached
(per process here, on disk by :mod:`cosim.flight.design_cache`).
"""

from __future__ import annotations

import functools

from cosim.flight.design_point import BASELINE, OperatingPoint, linearize_design_point
from cosim.flight.design_verdict import DesignVerdict
from cosim.flight.gains import AutopilotTuning
from cosim.flight.loop_shaping import DesignTargets, design_gains
from cosim.flight.margins import DesignReport, analyze, verdict


@functools.lru_cache(maxsize=16)
def design(
    model: str = "towplane",
    radius_m: float = BASELINE.radius_m,
    airspeed_m_s: float = BASELINE.airspeed_m_s,
    altitude_m: float = BASELINE.altitude_m,
    tow_tension_N: float = BASELINE.tow_tension_N,
    tow_depression_rad: float = BASELINE.tow_depression_rad,
    tow_inward_rad: float = BASELINE.tow_inward_rad,
    dt_s: float = 1.0 / 120.0,
    *,
    margins: bool = True,
) -> tuple[AutopilotTuning, DesignReport | DesignVerdict]:
    """Trim, linearize, design and analyze at an operating point (a pure function; cached per process).

    Parameters
    ----------
    model : str
        The aircraft (``aircraft/<model>/<model>.xml``).
    radius_m, airspeed_m_s, altitude_m : float
        The tow point's level orbit (counter-clockwise; a clockwise one is its mirror image).
    tow_tension_N, tow_depression_rad, tow_inward_rad : float
        The tow force there: magnitude, angle below the horizontal, angle of its horizontal part
        inward of straight aft (:class:`OperatingPoint`).
    dt_s : float
        The JSBSim (controller) step.
    margins : bool
        With False the margin analysis (a report, not needed to fly) is skipped and only the
        stability verdict returned in its place (:func:`cosim.flight.design_cache.design_gains`).

    Returns
    -------
    AutopilotTuning
    DesignReport or DesignVerdict

    Raises
    ------
    cosim.flight.design_verdict.DesignRejectedError
        When the closed loop is unstable on its own linear model or the open loop has a pole
        that no physical mode explains: such gains are never returned (nor cached, nor flown).
    """
    point = OperatingPoint(
        radius_m, airspeed_m_s, altitude_m, tow_tension_N, tow_depression_rad, tow_inward_rad
    )
    lin, design_point = linearize_design_point(model, point, dt_s)
    targets = DesignTargets()
    gains = design_gains(lin, design_point, dt_s=dt_s, targets=targets)
    checked = verdict(lin, gains, design_point, dt_s=dt_s, delay_frames=targets.delay_frames)
    checked.require()
    if not margins:
        return gains, checked
    report = analyze(lin, gains, design_point, dt_s=dt_s, delay_frames=targets.delay_frames)
    return gains, report


def design_at(
    point: OperatingPoint, model: str = "towplane", dt_s: float = 1.0 / 120.0
) -> tuple[AutopilotTuning, DesignReport]:
    """:func:`design` at an :class:`OperatingPoint`."""
    return design(
        model, point.radius_m, point.airspeed_m_s, point.altitude_m, point.tow_tension_N,
        point.tow_depression_rad, point.tow_inward_rad, dt_s,
    )  # fmt: skip


__all__ = ["design", "design_at"]
