"""The scenario schema: every table and key a scenario file may hold, its check and its default.

:data:`SCHEMA` maps ``"table"`` (``""`` for the top level) to ``key -> (check, default)``; a check
returns None for a good value or the reason it is not. The bounds (:data:`MAX_LENGTH_M` ...) keep
every request computable. :mod:`cosim.app.scenario` validates a file against it.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from typing import Any

from cosim.physics.atmosphere import WIND_MODELS
from cosim.physics.cable.lumping import LUMPINGS
from cosim.physics.storage import is_finite_number
from cosim.physics.turbulence import SEVERITIES, TURBULENCE_MODELS
from cosim.planning.commands import PATH_COMMANDS
from cosim.planning.drogue_target import MAX_TARGET_M

__all__ = [
    "DEG",
    "MAX_ALTITUDE_M",
    "MAX_LENGTH_M",
    "MAX_LINKS",
    "MAX_SPEED_M_S",
    "MAX_TIME_S",
    "MAX_WIND_M_S",
    "MIN_DT_S",
    "MIN_DURATION_S",
    "MIN_PLAN_DT_S",
    "MIN_SAMPLES_PER_PERIOD",
    "SCHEMA",
    "WIND_KEYS",
    "boolean",
    "finite",
    "in_range",
    "integer_at_least",
    "non_negative",
    "number_list",
    "one_of",
    "plain_name",
    "positive",
    "string",
    "up_to",
    "zero_up_to",
]

Check = Callable[[Any], str | None]


_number = is_finite_number


def positive(value: object) -> str | None:
    """Check: a finite number > 0."""
    return None if _number(value) and value > 0 else "must be a positive number"


def non_negative(value: object) -> str | None:
    """Check: a finite number >= 0."""
    return None if _number(value) and value >= 0 else "must be a non-negative number"


def finite(value: object) -> str | None:
    """Check: a finite number."""
    return None if _number(value) else "must be a number"


def integer_at_least(lower: int, upper: int | None = None) -> Check:
    """Check: an integer >= `lower` (and <= `upper` when given)."""

    def check(value: object) -> str | None:
        ok = isinstance(value, int) and not isinstance(value, bool) and value >= lower
        if upper is None:
            return None if ok else f"must be an integer >= {lower}"
        return None if ok and value <= upper else f"must be an integer from {lower} to {upper}"

    check.integer = True  # the loader keeps integers for this check (it makes other numbers floats)
    return check


def links_or_auto(upper: int) -> Check:
    """Check: an integer from 1 to `upper`, or ``"auto"`` (n chosen for ``cable.tolerance``)."""
    integer = integer_at_least(1, upper)

    def check(value: object) -> str | None:
        if value == "auto":
            return None
        problem = integer(value)
        return None if problem is None else f'{problem}, or "auto"'

    check.integer = True
    return check


def in_range(lower: float, upper: float, unit_hint: str = "", *, closed: bool = False) -> Check:
    """Check: a number in the open interval (lower, upper), or the closed one [lower, upper].

    `unit_hint` explains a likely slip.
    """

    def check(value: object) -> str | None:
        if _number(value) and (lower <= value <= upper if closed else lower < value < upper):
            return None
        return f"must be between {lower:g} and {upper:g}{unit_hint}"

    return check


def up_to(upper: float, unit_hint: str = "") -> Check:
    """Check: a number in (0, upper]."""

    def check(value: object) -> str | None:
        if _number(value) and 0 < value <= upper:
            return None
        return f"must be a positive number up to {upper:g}{unit_hint}"

    return check


def zero_up_to(upper: float, unit_hint: str = "") -> Check:
    """Check: a number in [0, upper]."""
    return in_range(0.0, upper, unit_hint, closed=True)


def plain_name(value: object) -> str | None:
    """Check: a plain name (letters, digits, ``_`` and ``-``; no path) of at most 64 characters."""
    if isinstance(value, str) and re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_-]{0,63}", value):
        return None
    return "must be a plain name (letters, digits, '_' and '-') of at most 64 characters, not a path"


def one_of(*choices: str) -> Check:
    """Check: one of the given strings."""

    def check(value: object) -> str | None:
        return None if value in choices else f"must be one of {', '.join(repr(c) for c in choices)}"

    return check


def number_list(min_length: int = 1, bound: float = math.inf, max_length: int = 10_000) -> Check:
    """Check: a list of `min_length` to `max_length` finite numbers, each of magnitude <= `bound`."""

    def check(value: object) -> str | None:
        if (
            isinstance(value, list)
            and min_length <= len(value) <= max_length
            and all(_number(v) and abs(v) <= bound for v in value)
        ):
            return None
        within = f" within +-{bound:g}" if math.isfinite(bound) else ""
        count = f"{min_length}" if min_length == max_length else f"{min_length} to {max_length}"
        return f"must be a list of {count} numbers{within}"

    return check


def string(value: object) -> str | None:
    """Check: a string."""
    return None if isinstance(value, str) else "must be a string"


def boolean(value: object) -> str | None:
    """Check: true or false."""
    return None if isinstance(value, bool) else "must be true or false"


DEG = " (degrees; a value below 2 looks like radians)"

#: Bounds that keep every request computable (beyond them a number is a slip, or the model
#: does not hold): lengths and radii [m], times [s], speeds [m/s], links.
MAX_LENGTH_M = 1.0e5  # 100 km
MAX_ALTITUDE_M = 11000.0  # the ISA troposphere of cosim.physics.atmosphere
#: The force laws are those of incompressible flow: no speed, of the drogue or of the wind, may
#: approach the speed of sound.
MAX_SPEED_M_S = 340.0
MAX_WIND_M_S = 100.0
MAX_LINKS = 1000
MAX_TIME_S = 1.0e7  # about 116 days
MIN_DT_S = 1.0e-4
MIN_PLAN_DT_S = 1.0e-3
#: A drogue period is sampled by at least this many plan steps.
MIN_SAMPLES_PER_PERIOD = 20
#: A run or plan is at least this long [s].
MIN_DURATION_S = 1.0

_M = " (metres)"
_S = " (seconds)"
_WIND = " (m/s)"

#: table -> key -> (check, default). A default of None means "optional, no default".
SCHEMA: dict[str, dict[str, tuple[Check, Any]]] = {
    "": {"name": (string, "unnamed"), "description": (string, "")},
    "environment": {
        "altitude_m": (in_range(0.0, MAX_ALTITUDE_M, " (metres above sea level)"), 2500.0),
        "atmosphere": (one_of("isa", "constant"), "isa"),
        "density_kg_m3": (in_range(0.0, 2.0), 0.957),
    },
    "environment.wind": {
        "model": (one_of(*WIND_MODELS), "none"),
        "east_m_s": (in_range(-MAX_WIND_M_S, MAX_WIND_M_S, _WIND, closed=True), 0.0),
        "north_m_s": (in_range(-MAX_WIND_M_S, MAX_WIND_M_S, _WIND, closed=True), 0.0),
        "reference_altitude_m": (up_to(MAX_ALTITUDE_M, _M), 2500.0),
        "exponent": (in_range(-2.0, 2.0), 0.3),
        "floor_altitude_m": (up_to(MAX_ALTITUDE_M, _M), 10.0),
        "altitude_m": (number_list(1, MAX_LENGTH_M), None),
        "table_east_m_s": (number_list(1, MAX_WIND_M_S), None),
        "table_north_m_s": (number_list(1, MAX_WIND_M_S), None),
        "scale": (zero_up_to(100.0), 1.0),
    },
    # [environment.turbulence]: one frozen field (cosim.physics.turbulence) met by the towplane and
    # the cable; MIL-F-8785C / MIL-HDBK-1797 intensity and scales unless sigma_m_s / length_scale_m.
    "environment.turbulence": {
        "model": (one_of(*TURBULENCE_MODELS), "none"),
        "severity": (one_of(*SEVERITIES), "moderate"),
        "sigma_m_s": (non_negative, None),
        "length_scale_m": (up_to(MAX_LENGTH_M, _M), None),
        "seed": (integer_at_least(0, 2**63 - 1), 0),
        "reference_altitude_m": (in_range(0.0, MAX_ALTITUDE_M, " (metres above the ground)"), None),
    },
    "cable": {
        "length_m": (up_to(MAX_LENGTH_M, _M), 2250.0),
        "links": (links_or_auto(MAX_LINKS), 20),
        "linear_density_kg_m": (up_to(1000.0, " (kg/m)"), 0.0095),
        "diameter_m": (in_range(0.0, 0.5, " (metres: is this in millimetres?)"), 0.0023),
        "drag_normal": (zero_up_to(10.0), 1.2),
        "drag_tangential": (zero_up_to(10.0), 0.01),
        "lumping": (one_of(*LUMPINGS), "split"),
        "tolerance": (in_range(0.0, 1.0, " (relative: 0.01 is 1 %)"), 0.01),
    },
    "drogue": {
        "mass_kg": (zero_up_to(1.0e5, " (kg)"), 5.0),
        "diameter_m": (in_range(0.0, 10.0, " (metres)"), 0.35),
        "drag_coefficient": (zero_up_to(10.0), 1.0),
        # the ground point under the drogue's revolution mean (cosim.planning.drogue_target)
        "target_m": (number_list(2, MAX_TARGET_M, 2), None),
    },
    "towplane": {
        "model": (plain_name, "towplane"),
        "airspeed_m_s": (in_range(0.0, 150.0, " (m/s: is this in knots or km/h?)"), 35.0),
        "orbit_radius_m": (up_to(MAX_LENGTH_M, _M), 178.25),
        "max_bank_deg": (in_range(2.0, 90.0, DEG), 45.0),
        "bank_protection_deg": (zero_up_to(10.0, " (degrees)"), 0.0),
        "bank_lead_s": (zero_up_to(5.0, " (seconds)"), 0.5),
        "min_airspeed_m_s": (in_range(0.0, MAX_SPEED_M_S, _WIND), 28.0),
        "max_airspeed_m_s": (in_range(0.0, MAX_SPEED_M_S, _WIND), 60.0),
        "max_acceleration_m_s2": (up_to(100.0, " (m/s^2)"), 3.0),
        "max_climb_rate_m_s": (up_to(100.0, _WIND), 5.0),
        "direction": (one_of("ccw", "cw"), "ccw"),
        "orbit": (one_of("nominal", "tightest"), "nominal"),
    },
    # [path]: the checks of every kind's keys; each kind's keys and defaults are its command
    # dataclass in cosim.planning.commands, and a key of another kind is refused.
    "path": {
        "kind": (one_of(*PATH_COMMANDS), "circle"),
        "radius_m": (zero_up_to(MAX_LENGTH_M, _M), None),
        "period_s": (up_to(MAX_TIME_S, _S), None),
        "altitude_m": (in_range(0.0, MAX_ALTITUDE_M, " (metres above sea level)"), None),
        "center_m": (number_list(2, MAX_LENGTH_M, 2), None),
        "from_radius_m": (zero_up_to(MAX_LENGTH_M, _M), None),
        "to_radius_m": (zero_up_to(MAX_LENGTH_M, _M), None),
        "from_period_s": (up_to(MAX_TIME_S, _S), None),
        "to_period_s": (up_to(MAX_TIME_S, _S), None),
        "from_altitude_m": (in_range(0.0, MAX_ALTITUDE_M, " (metres above sea level)"), None),
        "to_altitude_m": (in_range(0.0, MAX_ALTITUDE_M, " (metres above sea level)"), None),
        "start_s": (zero_up_to(MAX_TIME_S, _S), None),
        "duration_s": (up_to(MAX_TIME_S, _S), None),
        "blend": (one_of("erf", "polynomial", "exp", "cosine"), None),
        "blend_order": (integer_at_least(1, 20), None),
        "fastest": (boolean, None),
        "fastest_margin": (in_range(1.0, 10.0), None),
        "tilt_amplitude_m": (zero_up_to(1000.0, _M), None),
        "tilt_phase_deg": (in_range(-360.0, 360.0, closed=True), None),
        "timing": (one_of("airspeed", "ground"), None),
        "objective": (one_of("excursion", "circle"), None),
        "method": (one_of("auto", "flatness", "forward_fit"), None),
        "harmonics": (integer_at_least(1, 32), None),
        "vertical_weight": (zero_up_to(1e3), None),
        "bank_margin_deg": (zero_up_to(30.0, " (degrees)"), None),
        "airspeed_margin_m_s": (zero_up_to(20.0), None),
        "climb_margin_m_s": (zero_up_to(20.0), None),
        "lift_margin": (in_range(0.0, 1.0, closed=True), None),
        "thrust_margin": (in_range(0.0, 1.0, closed=True), None),
        "samples_per_period": (integer_at_least(16, 4096), None),
        "iterations": (integer_at_least(1, 10000), None),
    },
    # [control]: the drogue feedback (cosim.coupling.drogue_feedback, docs/drogue_target.md section 5)
    "control": {
        "drogue_feedback": (boolean, False),
        "drogue_noise_m": (non_negative, 2.0),
        "drogue_rate_hz": (positive, 1.0),
        "drogue_seed": (integer_at_least(0, 2**63 - 1), 0),
        "feedback_gain": (up_to(1.0), 1.0),
        "feedback_max_speed_m_s": (up_to(10.0, _WIND), 2.0),
        "feedback_model_lag_s": (zero_up_to(1.0e4, _S), 170.0),
        "feedback_model_delay_s": (zero_up_to(1.0e4, _S), 45.0),
        "feedback_response_s": (up_to(1.0e4, _S), 85.0),
    },
    "simulation": {
        "duration_s": (in_range(MIN_DURATION_S, MAX_TIME_S, _S, closed=True), 180.0),
        "dt_s": (in_range(MIN_DT_S, 0.1, _S, closed=True), 1.0 / 120.0),
        "output_dt_s": (up_to(MAX_TIME_S, _S), 0.1),
        "shape_dt_s": (up_to(1e12, _S), 2.0),
        "plan_dt_s": (in_range(MIN_PLAN_DT_S, 10.0, _S, closed=True), 0.05),
        "settle_s": (zero_up_to(MAX_TIME_S, _S), 0.0),
        "host": (one_of("auto", "jsbsim", "prescribed"), "auto"),
    },
}

WIND_KEYS = tuple(SCHEMA["environment.wind"])
# [planning.wind]: the wind the planner believes, with the keys of [environment.wind]; a key not
# given is [environment.wind]'s (no table at all: the planner believes the wind itself).
SCHEMA["planning"] = {}
SCHEMA["planning.wind"] = {key: (check, None) for key, (check, _) in SCHEMA["environment.wind"].items()}
_TABLE_TYPES = set(SCHEMA) - {""}


