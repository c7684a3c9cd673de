"""``[control]``: the drogue feedback's settings read from a scenario, refused before any work.

The checks that need more than one key (:func:`feedback_settings`): the feedback needs
``[drogue] target_m``; a measurement rate above the frame rate cannot be sampled; the feedback
moves a periodic path in wind (the ``orbit`` and ``circle`` kinds in a forecast wind, and
``wind_orbit`` flown from the start), not an orbit flown in the autopilot's orbit mode in calm
air (the forecast calm) nor a flatness plan.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from cosim.coupling.drogue_feedback import FeedbackConfig
from cosim.errors import InputError

__all__ = ["FEEDBACK_KINDS", "feedback_settings"]

#: The path kinds whose run plan in wind is a periodic path the feedback can move.
FEEDBACK_KINDS = ("orbit", "circle", "wind_orbit")


def feedback_settings(
    table: Mapping[str, Any],
    *,
    kind: str,
    target: tuple[float, float] | None,
    forecast_calm: bool,
    dt_s: float,
    origin: Callable[..., str],
) -> FeedbackConfig | None:
    """The :class:`FeedbackConfig` of a validated ``[control]`` table (None: feedback off).

    Raises
    ------
    InputError
        One line naming the key (module docstring).
    """
    if not table["drogue_feedback"]:
        return None

    def refuse(key: str, text: str, *others: str) -> None:
        raise InputError(f"{origin(key, *others)}: {key}: {text}")

    if target is None:
        refuse("control.drogue_feedback", "needs [drogue] target_m (the point the drogue is held over)",
               "drogue.target_m")  # fmt: skip
    rate = float(table["drogue_rate_hz"])
    if rate * dt_s > 1.0 + 1e-9:
        refuse("control.drogue_rate_hz", f"{rate:g} Hz is above the frame rate ({1.0 / dt_s:g} Hz, "
               "simulation.dt_s)", "simulation.dt_s")  # fmt: skip
    if kind not in FEEDBACK_KINDS:
        refuse("control.drogue_feedback", f"path.kind = {kind!r} has no periodic path to move in flight "
               f"(those that have: {', '.join(FEEDBACK_KINDS)})", "path.kind")  # fmt: skip
    if forecast_calm:
        refuse("control.drogue_feedback", "the forecast wind is calm: the orbit is flown in the "
               "autopilot's orbit mode, not as a periodic path the feedback moves", "planning.wind",
               "environment.wind")  # fmt: skip
    keys = ("gain", "model_lag_s", "model_delay_s", "response_s")
    number = {key: float(table[f"feedback_{key}"]) for key in keys}
    return FeedbackConfig(
        noise_m=float(table["drogue_noise_m"]), rate_hz=rate, seed=int(table["drogue_seed"]),
        max_shift_speed_m_s=float(table["feedback_max_speed_m_s"]), **number,
    )  # fmt: skip
