"""Scenario files: TOML schema, validation into typed parameter objects, and ``--set`` overrides.

A scenario is a TOML file with the tables of DESIGN.md section 5, all SI, units in the key
names. Every key is checked: unknown keys, wrong types and impossible values raise
:class:`ScenarioError` with one line naming the file and the key. The CLI turns that into
exit code 2.
"""

from __future__ import annotations

import copy
import difflib
import math
import tomllib
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cosim.app.path_commands import PATH_COMMANDS, PathCommand, command_table, path_command
from cosim.errors import InputError
from cosim.physics.atmosphere import WIND_MODELS, Atmosphere, WindField
from cosim.physics.cable import CableModel, CableParameters, DrogueParameters

#: The scenarios shipped with the project.
SCENARIO_DIR = Path(__file__).resolve().parents[2] / "scenarios"
#: The default scenario: the paper's drogue circle (10 m, 32 s) under the baseline towplane.
DEFAULT_SCENARIO = SCENARIO_DIR / "paper_orbit.toml"


class ScenarioError(InputError):
    """A scenario that cannot be used: the message is one line naming the file and key."""


# --------------------------------------------------------------------------- schema
Check = Callable[[Any], str | None]


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def positive(value: Any) -> str | None:
    """Check: a finite number > 0."""
    return None if _number(value) and value > 0 else "must be a positive number"


def non_negative(value: Any) -> str | None:
    """Check: a finite number >= 0."""
    return None if _number(value) and value >= 0 else "must be a non-negative number"


def finite(value: Any) -> str | None:
    """Check: a finite number."""
    return None if _number(value) else "must be a number"


def integer_at_least(lower: int) -> Check:
    """Check: an integer >= `lower`."""

    def check(value: Any) -> str | None:
        ok = isinstance(value, int) and not isinstance(value, bool) and value >= lower
        return None if ok else f"must be an integer >= {lower}"

    check.integer = True  # the loader keeps integers for this check (it makes other numbers floats)
    return check


def in_range(lower: float, upper: float, unit_hint: str = "") -> Check:
    """Check: a number in the open interval (lower, upper); `unit_hint` explains a likely slip."""

    def check(value: Any) -> str | None:
        if _number(value) and lower < value < upper:
            return None
        return f"must be between {lower:g} and {upper:g}{unit_hint}"

    return check


def one_of(*choices: str) -> Check:
    """Check: one of the given strings."""

    def check(value: Any) -> str | None:
        return None if value in choices else f"must be one of {', '.join(repr(c) for c in choices)}"

    return check


def number_list(min_length: int = 1) -> Check:
    """Check: a list of at least `min_length` finite numbers."""

    def check(value: Any) -> str | None:
        if isinstance(value, list) and len(value) >= min_length and all(_number(v) for v in value):
            return None
        return f"must be a list of at least {min_length} numbers"

    return check


def string(value: Any) -> str | None:
    """Check: a string."""
    return None if isinstance(value, str) else "must be a string"


def boolean(value: Any) -> str | None:
    """Check: true or false."""
    return None if isinstance(value, bool) else "must be true or false"


DEG = " (degrees; a value below 2 looks like radians)"

#: table -> key -> (check, default). A default of None means "optional, no default".
SCHEMA: dict[str, dict[str, tuple[Check, Any]]] = {
    "": {"name": (string, "unnamed"), "description": (string, "")},
    "environment": {
        "altitude_m": (in_range(0.0, 11000.0, " (metres above sea level)"), 2500.0),
        "atmosphere": (one_of("isa", "constant"), "isa"),
        "density_kg_m3": (in_range(0.0, 2.0), 0.957),
    },
    "environment.wind": {
        "model": (one_of(*WIND_MODELS), "none"),
        "east_m_s": (finite, 0.0),
        "north_m_s": (finite, 0.0),
        "reference_altitude_m": (positive, 2500.0),
        "exponent": (in_range(-2.0, 2.0), 0.3),
        "floor_altitude_m": (positive, 10.0),
        "altitude_m": (number_list(1), None),
        "table_east_m_s": (number_list(1), None),
        "table_north_m_s": (number_list(1), None),
        "scale": (non_negative, 1.0),
    },
    "cable": {
        "length_m": (positive, 2250.0),
        "links": (integer_at_least(1), 20),
        "linear_density_kg_m": (positive, 0.0095),
        "diameter_m": (in_range(0.0, 0.5, " (metres: is this in millimetres?)"), 0.0023),
        "drag_normal": (non_negative, 1.2),
        "drag_tangential": (non_negative, 0.01),
    },
    "drogue": {
        "mass_kg": (non_negative, 5.0),
        "diameter_m": (in_range(0.0, 10.0, " (metres)"), 0.35),
        "drag_coefficient": (non_negative, 1.0),
    },
    "towplane": {
        "model": (string, "towplane"),
        "airspeed_m_s": (in_range(0.0, 150.0, " (m/s: is this in knots or km/h?)"), 35.0),
        "orbit_radius_m": (positive, 178.25),
        "max_bank_deg": (in_range(2.0, 90.0, DEG), 45.0),
        "min_airspeed_m_s": (positive, 28.0),
        "max_airspeed_m_s": (positive, 60.0),
        "max_acceleration_m_s2": (positive, 3.0),
        "max_climb_rate_m_s": (positive, 5.0),
        "direction": (one_of("ccw", "cw"), "ccw"),
    },
    # [path]: the checks of every kind's keys; each kind's keys and defaults are its command
    # dataclass in cosim.app.path_commands, and a key of another kind is refused.
    "path": {
        "kind": (one_of(*PATH_COMMANDS), "circle"),
        "radius_m": (non_negative, None),
        "period_s": (positive, None),
        "altitude_m": (finite, None),
        "center_m": (number_list(2), None),
        "from_radius_m": (non_negative, None),
        "to_radius_m": (non_negative, None),
        "from_period_s": (positive, None),
        "to_period_s": (positive, None),
        "from_altitude_m": (finite, None),
        "to_altitude_m": (finite, None),
        "start_s": (non_negative, None),
        "duration_s": (positive, None),
        "blend": (one_of("erf", "polynomial", "exp", "cosine"), None),
        "blend_order": (integer_at_least(1), None),
        "fastest": (boolean, None),
        "fastest_margin": (in_range(1.0, 10.0), None),
        "tilt_amplitude_m": (non_negative, None),
        "tilt_phase_deg": (finite, None),
        "timing": (one_of("airspeed", "ground"), None),
        "objective": (one_of("excursion", "circle"), None),
        "method": (one_of("auto", "flatness", "forward_fit"), None),
        "harmonics": (integer_at_least(1), None),
        "vertical_weight": (non_negative, None),
        "bank_margin_deg": (non_negative, None),
        "airspeed_margin_m_s": (non_negative, None),
        "climb_margin_m_s": (non_negative, None),
        "lift_margin": (in_range(-1e-9, 1.0), None),
        "thrust_margin": (in_range(-1e-9, 1.0), None),
        "samples_per_period": (integer_at_least(16), None),
        "iterations": (integer_at_least(1), None),
    },
    "simulation": {
        "duration_s": (positive, 180.0),
        "dt_s": (in_range(0.0, 1.0, " (seconds)"), 1.0 / 120.0),
        "output_dt_s": (positive, 0.1),
        "shape_dt_s": (positive, 2.0),
        "plan_dt_s": (positive, 0.05),
        "settle_s": (non_negative, 0.0),
        "host": (one_of("auto", "jsbsim", "prescribed"), "auto"),
    },
}

_TABLE_TYPES = set(SCHEMA) - {""}


# --------------------------------------------------------------------------- typed objects
@dataclass(frozen=True)
class EnvironmentConfig:
    """Environment: the towplane altitude, the atmosphere and the wind."""

    altitude_m: float
    atmosphere: Atmosphere
    wind: WindField


@dataclass(frozen=True)
class TowplaneConfig:
    """The towplane, its nominal orbit and its limits (SI; angles in radians)."""

    model: str
    airspeed_m_s: float
    orbit_radius_m: float
    max_bank_rad: float
    min_airspeed_m_s: float
    max_airspeed_m_s: float
    max_acceleration_m_s2: float
    max_climb_rate_m_s: float
    direction: int  # +1 counter-clockwise seen from above, -1 clockwise

    @property
    def orbit_rate_rad_s(self) -> float:
        """Signed angular rate of the nominal orbit [rad/s]."""
        return self.direction * self.airspeed_m_s / self.orbit_radius_m


@dataclass(frozen=True)
class SimulationConfig:
    """Time settings of plan and run [s]."""

    duration_s: float
    dt_s: float
    output_dt_s: float
    shape_dt_s: float
    plan_dt_s: float
    settle_s: float
    host: str = "auto"


@dataclass(frozen=True)
class Scenario:
    """A validated scenario.

    Attributes
    ----------
    name : str
    source : str
        The file it came from (or ``"<dict>"``).
    data : dict
        The complete scenario, defaults filled in and overrides applied (for reports).
    """

    name: str
    source: str
    environment: EnvironmentConfig
    cable: CableParameters
    drogue: DrogueParameters
    towplane: TowplaneConfig
    path: PathCommand
    simulation: SimulationConfig
    data: dict = field(repr=False)

    def cable_model(self, **options: Any) -> CableModel:
        """A :class:`cosim.physics.cable.CableModel` for this scenario's cable, drogue and air."""
        return CableModel(
            self.cable, self.drogue, self.environment.atmosphere, self.environment.wind, **options
        )


def calm_cable_model(scenario: Scenario) -> CableModel:
    """The scenario's cable, drogue and atmosphere in calm air (for relative equilibria)."""
    return CableModel(scenario.cable, scenario.drogue, scenario.environment.atmosphere)


# --------------------------------------------------------------------------- loading
def load_scenario(path: str | Path | None = None, overrides: Iterable[str] = ()) -> Scenario:
    """Read, override and validate a scenario file.

    Parameters
    ----------
    path : str or Path, optional
        The TOML file; the default scenario when omitted. A bare name is also looked up in
        the project's ``scenarios/`` folder.
    overrides : iterable of str
        ``"table.key=value"`` strings; the value is parsed as TOML (strings may be bare).

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        With one line naming the file and the offending key or cause.
    """
    file = resolve_scenario_path(path)
    data = read_toml(file)
    data = apply_overrides(data, overrides, str(file))
    return scenario_from_dict(data, str(file))


def resolve_scenario_path(path: str | Path | None) -> Path:
    """The scenario file for a CLI argument (default, relative path or bare name)."""
    if path is None:
        return DEFAULT_SCENARIO
    file = Path(path)
    if not file.exists():
        for candidate in (SCENARIO_DIR / file, SCENARIO_DIR / f"{file}.toml"):
            if candidate.exists():
                return candidate
        raise ScenarioError(f"{file}: no such scenario file")
    return file


def read_toml(file: Path) -> dict:
    """Parse a TOML file into a dict, with a one-line error on failure."""
    try:
        with open(file, "rb") as handle:
            return tomllib.load(handle)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{file}: not valid TOML: {exc}") from None
    except OSError as exc:
        raise ScenarioError(f"{file}: cannot read: {exc.strerror}") from None


def parse_override(text: str, source: str = "--set") -> tuple[list[str], Any]:
    """Split ``"table.key=value"`` into its key path and TOML-parsed value."""
    if "=" not in text:
        raise ScenarioError(f"{source}: override {text!r} must look like table.key=value")
    key, raw = text.split("=", 1)
    parts = [p.strip() for p in key.strip().split(".")]
    if not all(parts):
        raise ScenarioError(f"{source}: override {text!r} has an empty key")
    raw = raw.strip()
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw  # a bare string such as model=uniform
    return parts, value


def apply_overrides(data: dict, overrides: Iterable[str], source: str = "--set") -> dict:
    """A copy of `data` with each ``table.key=value`` override applied."""
    result = copy.deepcopy(data)
    for text in overrides:
        parts, value = parse_override(text, "--set")
        node = result
        for part in parts[:-1]:
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                raise ScenarioError(f"--set {text}: {part!r} is a value, not a table")
            node = child
        node[parts[-1]] = value
    return result


def scenario_from_dict(data: Mapping[str, Any], source: str = "<dict>") -> Scenario:
    """Validate a scenario dict into a :class:`Scenario`.

    Raises
    ------
    ScenarioError
        Unknown table or key, wrong type or impossible value (one line, names the key).
    """
    full = _validated(data, source)
    env = full["environment"]
    wind_table = full["environment.wind"]
    wind = _wind_field(wind_table, source)
    atmosphere = Atmosphere(env["atmosphere"], env["density_kg_m3"])
    try:
        cable = CableParameters(**full["cable"])
        drogue = DrogueParameters(**full["drogue"])
    except ValueError as exc:
        raise ScenarioError(f"{source}: {exc}") from None
    tp = full["towplane"]
    if tp["min_airspeed_m_s"] >= tp["max_airspeed_m_s"]:
        raise ScenarioError(f"{source}: towplane.min_airspeed_m_s must be below towplane.max_airspeed_m_s")
    towplane = TowplaneConfig(
        model=tp["model"],
        airspeed_m_s=float(tp["airspeed_m_s"]),
        orbit_radius_m=float(tp["orbit_radius_m"]),
        max_bank_rad=math.radians(tp["max_bank_deg"]),
        min_airspeed_m_s=float(tp["min_airspeed_m_s"]),
        max_airspeed_m_s=float(tp["max_airspeed_m_s"]),
        max_acceleration_m_s2=float(tp["max_acceleration_m_s2"]),
        max_climb_rate_m_s=float(tp["max_climb_rate_m_s"]),
        direction=1 if tp["direction"] == "ccw" else -1,
    )
    path = path_command(full["path"], source)
    sim = SimulationConfig(
        **{k: v if isinstance(v, str) else float(v) for k, v in full["simulation"].items()}
    )
    if sim.output_dt_s < sim.dt_s:
        raise ScenarioError(f"{source}: simulation.output_dt_s must be at least simulation.dt_s")
    nested = _nest(full)
    nested["path"] = command_table(path)
    return Scenario(
        str(full[""]["name"]),
        source,
        EnvironmentConfig(float(env["altitude_m"]), atmosphere, wind),
        cable,
        drogue,
        towplane,
        path,
        sim,
        nested,
    )


def _validated(data: Mapping[str, Any], source: str) -> dict[str, dict[str, Any]]:
    """Flatten tables, reject unknown keys and bad values, fill defaults."""
    flat: dict[str, dict[str, Any]] = {name: {} for name in SCHEMA}

    def walk(node: Mapping[str, Any], prefix: str) -> None:
        for key, value in node.items():
            table = f"{prefix}.{key}" if prefix else key
            if isinstance(value, dict):
                if table not in _TABLE_TYPES:
                    raise ScenarioError(f"{source}: unknown table [{table}]{_suggest(table, _TABLE_TYPES)}")
                walk(value, table)
            else:
                allowed = SCHEMA[prefix]
                if key not in allowed:
                    where = f"{prefix}.{key}" if prefix else key
                    raise ScenarioError(f"{source}: unknown key '{where}'{_suggest(key, allowed)}")
                flat[prefix][key] = value

    walk(data, "")
    for table, keys in SCHEMA.items():
        for key, (check, default) in keys.items():
            if key in flat[table]:
                value = flat[table][key]
                integer = getattr(check, "integer", False)
                if isinstance(value, int) and not isinstance(value, bool) and check not in (string, boolean):
                    if not integer and (not isinstance(default, int) or isinstance(default, bool)):
                        value = float(value) if _number(value) else value
                problem = check(value)
                if problem:
                    where = f"{table}.{key}" if table else key
                    raise ScenarioError(f"{source}: {where} {problem} (got {value!r})")
                flat[table][key] = value
            elif default is not None:
                flat[table][key] = default
    return flat


def _wind_field(table: Mapping[str, Any], source: str) -> WindField:
    model = table["model"]
    scale = table.get("scale", 1.0)
    try:
        if model == "table":
            missing = [k for k in ("altitude_m", "table_east_m_s", "table_north_m_s") if k not in table]
            if missing:
                raise ScenarioError(f"{source}: environment.wind model 'table' needs {', '.join(missing)}")
            wind = WindField(
                "table",
                table_altitude_m=tuple(table["altitude_m"]),
                table_east_m_s=tuple(table["table_east_m_s"]),
                table_north_m_s=tuple(table["table_north_m_s"]),
            )
        else:
            wind = WindField(
                model,
                east_m_s=table["east_m_s"],
                north_m_s=table["north_m_s"],
                reference_altitude_m=table["reference_altitude_m"],
                exponent=table["exponent"],
                floor_altitude_m=table["floor_altitude_m"],
            )
    except ValueError as exc:
        raise ScenarioError(f"{source}: environment.wind: {exc}") from None
    return wind.scaled(scale) if scale != 1.0 else wind


def _nest(flat: Mapping[str, Mapping[str, Any]]) -> dict:
    out: dict = dict(flat[""])
    for table, values in flat.items():
        if not table:
            continue
        node = out
        for part in table.split("."):
            node = node.setdefault(part, {})
        node.update(values)
    return out


def _suggest(word: str, options: Iterable[str]) -> str:
    match = difflib.get_close_matches(word, list(options), n=1, cutoff=0.6)
    return f" (did you mean '{match[0]}'?)" if match else ""
