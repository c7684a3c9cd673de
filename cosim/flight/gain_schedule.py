"""The baseline design's margins over the transitions' airspeeds, with and without a gain schedule."""

from __future__ import annotations

import math
from dataclasses import replace

from cosim.flight.design_point import BASELINE, OperatingPoint, linearize_design_point
from cosim.flight.gains import AutopilotTuning
from cosim.flight.loop_algebra import LOOPS
from cosim.flight.loop_shaping import DesignTargets
from cosim.flight.margins import DesignReport, analyze
from cosim.physics.atmosphere import GRAVITY_M_S2

#: The gains a dynamic-pressure schedule would scale (the surfaces' effectiveness goes with the
#: dynamic pressure): by (design airspeed / airspeed)^2. The run-time law does not schedule them:
#: :func:`schedule_table` shows the margins both ways over the transitions' airspeeds.
SCHEDULED_GAINS = ("roll_rad", "roll_rate_s", "pitch", "pitch_rate_s", "sideslip", "yaw_rate_s")


#: Operating points along the flown 20 m -> 10 m transitions (about the band-limited plan's
#: airspeeds and banks, ``scenarios/fig8_band_limited_transition.toml``): airspeed [m/s], bank [deg].
TRANSITION_AIRSPEEDS_BANKS = ((33.6, 31.0), (40.0, 33.0), (45.0, 37.0), (48.7, 39.0))


def scheduled(gains: AutopilotTuning, airspeed_m_s: float) -> AutopilotTuning:
    """The gains under a dynamic-pressure schedule at `airspeed_m_s` (:data:`SCHEDULED_GAINS`)."""
    scale = (gains.aircraft.design_airspeed_m_s / airspeed_m_s) ** 2
    loops = gains.gains
    return replace(
        gains, gains=replace(loops, **{name: getattr(loops, name) * scale for name in SCHEDULED_GAINS})
    )


def off_design(
    gains: AutopilotTuning,
    point: OperatingPoint,
    model: str = "towplane",
    dt_s: float = 1.0 / 120.0,
    *,
    schedule: bool = False,
) -> DesignReport:
    """The margins of `gains` at another operating point (the linearization there), as flown or scheduled."""
    lin, design_point = linearize_design_point(model, point, dt_s)
    applied = scheduled(gains, design_point.airspeed_m_s) if schedule else gains
    return analyze(lin, applied, design_point, dt_s=dt_s, delay_frames=DesignTargets().delay_frames)


def transition_points(base: OperatingPoint = BASELINE) -> list[OperatingPoint]:
    """Level turns at :data:`TRANSITION_AIRSPEEDS_BANKS` with the base point's tow force and altitude."""
    points = []
    for speed, bank in TRANSITION_AIRSPEEDS_BANKS:
        radius = speed**2 / (GRAVITY_M_S2 * math.tan(math.radians(bank)))
        points.append(replace(base, radius_m=radius, airspeed_m_s=speed))
    return points


def schedule_table(gains: AutopilotTuning, model: str = "towplane", dt_s: float = 1.0 / 120.0) -> str:
    """Phase and gain margins of every loop over :func:`transition_points`, with and without the schedule."""
    names = list(LOOPS)
    lines = [
        "phase margin [deg] / gain margin [dB] of each loop (all others closed), baseline-designed gains",
        f"{'V [m/s]':>8}{'bank':>6}{'schedule':>10}" + "".join(f"{n:>13}" for n in names),
    ]
    for point, (_, bank) in zip(transition_points(), TRANSITION_AIRSPEEDS_BANKS, strict=True):
        for schedule in (False, True):
            report = off_design(gains, point, model, dt_s, schedule=schedule)
            cells = "".join(
                f"{report.loop(n).phase_margin_deg:7.1f}/{report.loop(n).gain_margin_dB:5.1f}" for n in names
            )
            lines.append(f"{point.airspeed_m_s:8.1f}{bank:6.0f}{'yes' if schedule else 'no':>10}{cells}")
    return "\n".join(lines)
