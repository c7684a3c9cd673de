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
import re
import tomllib
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from cosim.app.path_commands import (
    PATH_COMMANDS,
    PathCommand,
    command_table,
    path_command,
    unused_keys_note,
)
from cosim.app.progress import log
from cosim.coupling.settings import (
    EnvironmentConfig,
    FlightSetup,
    SimulationConfig,
    TowplaneConfig,
    limits_of,
)
from cosim.errors import InputError
from cosim.physics.atmosphere import WIND_MODELS, Atmosphere, WindField
from cosim.physics.cable import CableModel, CableParameters, DrogueParameters
from cosim.planning.limits import Limits, TowplaneModel

#: The scenarios shipped with the project.
SCENARIO_DIR = Path(__file__).resolve().parents[2] / "scenarios"
#: The default scenario: the paper's drogue circle (10 m, 32 s) under the baseline towplane.
DEFAULT_SCENARIO = SCENARIO_DIR / "paper_orbit.toml"
#: The project's JSBSim models: ``towplane.model`` names a folder ``<model>/<model>.xml`` here.
AIRCRAFT_DIR = Path(__file__).resolve().parents[2] / "aircraft"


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


def integer_at_least(lower: int, upper: int | None = None) -> Check:
    """Check: an integer >= `lower` (and <= `upper` when given)."""

    def check(value: Any) -> str | None:
        ok = isinstance(value, int) and not isinstance(value, bool) and value >= lower
        if upper is None:
            return None if ok else f"must be an integer >= {lower}"
        return None if ok and value <= upper else f"must be an integer from {lower} to {upper}"

    check.integer = True  # the loader keeps integers for this check (it makes other numbers floats)
    return check


def in_range(lower: float, upper: float, unit_hint: str = "", *, closed: bool = False) -> Check:
    """Check: a number in the open interval (lower, upper), or the closed one [lower, upper].

    `unit_hint` explains a likely slip.
    """

    def check(value: Any) -> str | None:
        if _number(value) and (lower <= value <= upper if closed else lower < value < upper):
            return None
        return f"must be between {lower:g} and {upper:g}{unit_hint}"

    return check


def up_to(upper: float, unit_hint: str = "") -> Check:
    """Check: a number in (0, upper]."""

    def check(value: Any) -> str | None:
        if _number(value) and 0 < value <= upper:
            return None
        return f"must be a positive number up to {upper:g}{unit_hint}"

    return check


def zero_up_to(upper: float, unit_hint: str = "") -> Check:
    """Check: a number in [0, upper]."""
    return in_range(0.0, upper, unit_hint, closed=True)


def plain_name(value: Any) -> str | None:
    """Check: a plain name (letters, digits, ``_`` and ``-``; no path)."""
    if isinstance(value, str) and re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_-]*", value):
        return None
    return "must be a plain name (letters, digits, '_' and '-'), not a path"


def one_of(*choices: str) -> Check:
    """Check: one of the given strings."""

    def check(value: Any) -> str | None:
        return None if value in choices else f"must be one of {', '.join(repr(c) for c in choices)}"

    return check


def number_list(min_length: int = 1, bound: float = math.inf, max_length: int = 10_000) -> Check:
    """Check: a list of `min_length` to `max_length` finite numbers, each of magnitude <= `bound`."""

    def check(value: Any) -> str | None:
        if (
            isinstance(value, list)
            and min_length <= len(value) <= max_length
            and all(_number(v) and abs(v) <= bound for v in value)
        ):
            return None
        within = f" within +-{bound:g}" if math.isfinite(bound) else ""
        return f"must be a list of {min_length} to {max_length} numbers{within}"

    return check


def string(value: Any) -> str | None:
    """Check: a string."""
    return None if isinstance(value, str) else "must be a string"


def boolean(value: Any) -> str | None:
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
    "cable": {
        "length_m": (up_to(MAX_LENGTH_M, _M), 2250.0),
        "links": (integer_at_least(1, MAX_LINKS), 20),
        "linear_density_kg_m": (up_to(1000.0, " (kg/m)"), 0.0095),
        "diameter_m": (in_range(0.0, 0.5, " (metres: is this in millimetres?)"), 0.0023),
        "drag_normal": (zero_up_to(10.0), 1.2),
        "drag_tangential": (zero_up_to(10.0), 0.01),
    },
    "drogue": {
        "mass_kg": (zero_up_to(1.0e5, " (kg)"), 5.0),
        "diameter_m": (in_range(0.0, 10.0, " (metres)"), 0.35),
        "drag_coefficient": (zero_up_to(10.0), 1.0),
    },
    "towplane": {
        "model": (plain_name, "towplane"),
        "airspeed_m_s": (in_range(0.0, 150.0, " (m/s: is this in knots or km/h?)"), 35.0),
        "orbit_radius_m": (up_to(MAX_LENGTH_M, _M), 178.25),
        "max_bank_deg": (in_range(2.0, 90.0, DEG), 45.0),
        "bank_protection_deg": (zero_up_to(10.0, " (degrees)"), 0.0),
        "min_airspeed_m_s": (in_range(0.0, MAX_SPEED_M_S, _WIND), 28.0),
        "max_airspeed_m_s": (in_range(0.0, MAX_SPEED_M_S, _WIND), 60.0),
        "max_acceleration_m_s2": (up_to(100.0, " (m/s^2)"), 3.0),
        "max_climb_rate_m_s": (up_to(100.0, _WIND), 5.0),
        "direction": (one_of("ccw", "cw"), "ccw"),
    },
    # [path]: the checks of every kind's keys; each kind's keys and defaults are its command
    # dataclass in cosim.app.path_commands, and a key of another kind is refused.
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

_TABLE_TYPES = set(SCHEMA) - {""}
WIND_KEYS = tuple(SCHEMA["environment.wind"])


# --------------------------------------------------------------------------- typed objects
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
    overrides : dict
        ``"table.key"`` -> the ``--set`` text that set it.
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
    overrides: dict[str, str] = field(default_factory=dict, repr=False)

    def origin(self, *keys: str) -> str:
        """Where `keys` were set, for a message: the first ``--set`` override among them, else the file."""
        for key in keys:
            if key in self.overrides:
                return self.overrides[key]
        return self.source

    def cable_model(self, **options: Any) -> CableModel:
        """A :class:`cosim.physics.cable.CableModel` for this scenario's cable, drogue and air."""
        return self.setup.cable_model(**options)

    @property
    def setup(self) -> FlightSetup:
        """The scenario as typed objects (:class:`~cosim.coupling.settings.FlightSetup`)."""
        data = self.data
        return FlightSetup(
            self.environment, self.cable, self.drogue, self.towplane, self.simulation, source=self.source,
            origin=self.origin, aircraft=point_mass_model(self.towplane.model),
            fingerprint={k: data[k] for k in ("environment", "cable", "drogue") if k in data},
        )  # fmt: skip


def check_above_ground(scenario: Scenario, drogue_altitude_m: float, what: str = "the drogue") -> None:
    """Refuse a computed drogue altitude at or below the ground (:meth:`FlightSetup.check_above_ground`)."""
    scenario.setup.check_above_ground(drogue_altitude_m, what)


def point_mass_model(model: str) -> TowplaneModel:
    """The point-mass description of the JSBSim model `model` (the limits' thrust, drag and C_L,max).

    The project's one aircraft, ``towplane``, is what :class:`cosim.planning.limits.TowplaneModel`
    describes by default.
    """
    return POINT_MASS_MODELS.get(model, TowplaneModel())


#: ``towplane.model`` -> its point-mass description (docs/towplane.md).
POINT_MASS_MODELS: dict[str, TowplaneModel] = {"towplane": TowplaneModel()}


def limits_from_scenario(scenario: Scenario, **changes: Any) -> Limits:
    """The :class:`cosim.planning.limits.Limits` of the scenario's ``[towplane]`` table.

    Keys the scenario does not carry (load factor, C_L,max, thrust) keep the towplane model's
    defaults; `changes` replace any field.
    """
    return limits_of(scenario.towplane, **changes)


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
        With one line naming the file (or the ``--set`` override) and the offending key or cause.
    """
    file = resolve_scenario_path(path)
    data = read_toml(file)
    overrides = list(overrides)
    data = apply_overrides(data, overrides, str(file))
    return scenario_from_dict(data, str(file), overridden=override_origins(overrides))


def resolve_scenario_path(path: str | Path | None) -> Path:
    """The scenario file for a CLI argument (default, relative path or bare name)."""
    if path is None:
        return DEFAULT_SCENARIO
    file = Path(path)
    if not file.exists():
        for candidate in (SCENARIO_DIR / file, SCENARIO_DIR / f"{file}.toml"):
            if candidate.is_file():
                return candidate
        raise ScenarioError(f"{file}: no such scenario file")
    if not file.is_file():
        raise ScenarioError(f"{file}: not a file")
    return file


def read_toml(file: Path) -> dict:
    """Parse a TOML file into a dict, with a one-line error on failure."""
    try:
        with open(file, "rb") as handle:
            return tomllib.load(handle)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{file}: not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{file}: not UTF-8 text (byte {exc.start}); TOML files are UTF-8") from None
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


def override_origins(overrides: Iterable[str]) -> dict[str, str]:
    """``"table.key"`` -> the ``--set`` text that set it (for error messages naming the override)."""
    origins = {}
    for text in overrides:
        parts, _ = parse_override(text)
        origins[".".join(parts)] = f"--set {text.strip()}"
    return origins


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
        if isinstance(node.get(parts[-1]), dict):
            raise ScenarioError(f"--set {text}: {'.'.join(parts)!r} is a table, not a value")
        node[parts[-1]] = value
    return result


class _Origins:
    """Where each key's value came from: the file, or the ``--set`` override that replaced it."""

    def __init__(self, source: str, overridden: Mapping[str, str]) -> None:
        self.source = source
        self.overridden = dict(overridden)

    def __call__(self, *keys: str) -> str:
        """The source to name in a message about `keys` (the first overridden one, else the file)."""
        for key in keys:
            if key in self.overridden:
                return self.overridden[key]
        return self.source


def scenario_from_dict(
    data: Mapping[str, Any], source: str = "<dict>", *, overridden: Mapping[str, str] | None = None
) -> Scenario:
    """Validate a scenario dict into a :class:`Scenario`.

    Parameters
    ----------
    data : mapping
        The scenario tables.
    source : str
        The file it came from (named in messages).
    overridden : mapping, optional
        ``"table.key"`` -> ``"--set ..."`` for keys set on the command line (named in messages
        about them instead of the file).

    Raises
    ------
    ScenarioError
        Unknown table or key, wrong type or impossible value (one line, names the key).
    """
    origin = _Origins(source, overridden or {})
    full = _validated(data, origin)
    env = full["environment"]
    wind_table = full["environment.wind"]
    wind = _wind_field(wind_table, origin)
    _check_wind_speed(wind, float(env["altitude_m"]), origin)
    atmosphere = Atmosphere(env["atmosphere"], env["density_kg_m3"])
    try:
        cable = CableParameters(**full["cable"])
        drogue = DrogueParameters(**full["drogue"])
    except ValueError as exc:
        raise ScenarioError(f"{source}: {exc}") from None
    tp = full["towplane"]
    if tp["min_airspeed_m_s"] >= tp["max_airspeed_m_s"]:
        where = origin("towplane.min_airspeed_m_s", "towplane.max_airspeed_m_s")
        raise ScenarioError(f"{where}: towplane.min_airspeed_m_s must be below towplane.max_airspeed_m_s")
    _check_aircraft(tp["model"], origin("towplane.model"))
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
        bank_protection_rad=math.radians(tp["bank_protection_deg"]),
    )
    path = path_command(full["path"], origin(*(f"path.{k}" for k in full["path"])))
    if "bank_protection_deg" not in data.get("towplane", {}) and hasattr(path, "bank_protection_rad"):
        towplane = replace(towplane, bank_protection_rad=path.bank_protection_rad)  # the path's own
    sim = SimulationConfig(
        **{k: v if isinstance(v, str) else float(v) for k, v in full["simulation"].items()}
    )
    _check_times(sim, origin)
    check_path(path, sim, origin)
    switched = "path.kind" in origin.overridden
    only = [k.split(".", 1)[1] for k in origin.overridden if k.startswith("path.")] if switched else None
    note = unused_keys_note(full["path"], origin(*(f"path.{k}" for k in full["path"])), only)
    if note:
        log(note)
    nested = _nest(full)
    nested["path"] = command_table(path)
    nested["towplane"]["bank_protection_deg"] = math.degrees(towplane.bank_protection_rad)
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
        dict(origin.overridden),
    )


def _check_times(sim: SimulationConfig, origin: _Origins) -> None:
    """Cross-checks of the ``[simulation]`` times (each alone is checked by the schema)."""

    def refuse(key: str, other: str, text: str) -> None:
        raise ScenarioError(f"{origin(f'simulation.{key}', f'simulation.{other}')}: simulation.{key} {text}")

    if sim.output_dt_s < sim.dt_s:
        refuse("output_dt_s", "dt_s", f"must be at least simulation.dt_s ({sim.dt_s:g} s)")
    if sim.output_dt_s > sim.duration_s:
        refuse("output_dt_s", "duration_s", f"must be at most simulation.duration_s ({sim.duration_s:g} s)")
    if sim.shape_dt_s < sim.dt_s:
        refuse("shape_dt_s", "dt_s", f"must be at least simulation.dt_s ({sim.dt_s:g} s)")
    if sim.settle_s >= sim.duration_s:
        refuse("settle_s", "duration_s", f"must be below simulation.duration_s ({sim.duration_s:g} s)")
    if sim.plan_dt_s > sim.duration_s / 10:
        refuse(
            "plan_dt_s",
            "duration_s",
            f"must be at most a tenth of simulation.duration_s ({sim.duration_s:g} s)",
        )


def check_path(path: PathCommand, sim: SimulationConfig, origin: Callable[..., str]) -> None:
    """Cross-checks of a drogue command against the model's range and the plan's time grid.

    Every drogue circle must be slower than :data:`MAX_SPEED_M_S` (2 pi r / T) and sampled by at
    least :data:`MIN_SAMPLES_PER_PERIOD` plan steps; a transition's blend must start inside the
    window ``[0, simulation.duration_s]``.
    """
    circles = path.drogue_circles() if hasattr(path, "drogue_circles") else []
    for radius_key, period_key, radius, period in circles:
        where = origin(f"path.{radius_key}", f"path.{period_key}")
        speed = 2 * math.pi * radius / period
        if speed >= MAX_SPEED_M_S:
            raise ScenarioError(
                f"{where}: path.{radius_key} = {radius:g} m in path.{period_key} = {period:g} s "
                "moves the drogue "
                f"at {speed:.3g} m/s; the cable's force laws hold below {MAX_SPEED_M_S:g} m/s"
            )
        if period < MIN_SAMPLES_PER_PERIOD * sim.plan_dt_s:
            raise ScenarioError(
                f"{origin(f'path.{period_key}', 'simulation.plan_dt_s')}: path.{period_key} = {period:g} s "
                f"must span at least {MIN_SAMPLES_PER_PERIOD} plan steps "
                f"(simulation.plan_dt_s = {sim.plan_dt_s:g} s)"
            )
    if hasattr(path, "blend_window"):
        start, end = path.blend_window()
        if start >= sim.duration_s:
            raise ScenarioError(
                f"{origin('path.start_s', 'simulation.duration_s')}: "
                f"path.start_s = {start:g} s: the blend "
                f"starts after the window ends (simulation.duration_s = {sim.duration_s:g} s)"
            )
        if end is not None and end > sim.duration_s:
            log(
                f"note: the blend ends at {end:g} s, after the window "
                f"(simulation.duration_s = {sim.duration_s:g} s): the plan covers only its start"
            )


def _check_aircraft(model: str, where: str) -> None:
    """``towplane.model`` must name a model folder ``aircraft/<model>/<model>.xml`` of the project."""
    if not (AIRCRAFT_DIR / model / f"{model}.xml").is_file():
        known = sorted(p.name for p in AIRCRAFT_DIR.iterdir() if (p / f"{p.name}.xml").is_file())
        raise ScenarioError(
            f"{where}: towplane.model {model!r} is not a model in {AIRCRAFT_DIR} (known: {', '.join(known)})"
        )


def _check_wind_speed(wind: WindField, altitude_m: float, origin: _Origins) -> None:
    """The wind, from the ground to the towplane's altitude, must stay below :data:`MAX_WIND_M_S`."""
    if wind.is_calm:
        return
    heights = np.linspace(0.0, altitude_m, 101)
    with np.errstate(all="ignore"):
        speeds = np.linalg.norm(wind.velocity(heights), axis=-1)
    bad = np.flatnonzero(~(speeds <= MAX_WIND_M_S))
    if bad.size:
        speed, z = float(speeds[bad[0]]), float(heights[bad[0]])
        raise ScenarioError(
            f"{origin(*(f'environment.wind.{k}' for k in WIND_KEYS))}: environment.wind reaches "
            f"{speed:.3g} m/s at {z:.0f} m; the model takes winds up to {MAX_WIND_M_S:g} m/s"
        )


def _validated(data: Mapping[str, Any], origin: _Origins) -> dict[str, dict[str, Any]]:
    """Flatten tables, reject unknown keys and bad values, fill defaults."""
    flat: dict[str, dict[str, Any]] = {name: {} for name in SCHEMA}

    def walk(node: Mapping[str, Any], prefix: str) -> None:
        for key, value in node.items():
            table = f"{prefix}.{key}" if prefix else key
            if isinstance(value, dict):
                if table not in _TABLE_TYPES:
                    where = origin(*(k for k in origin.overridden if k.startswith(f"{table}.")))
                    raise ScenarioError(f"{where}: unknown table [{table}]{_suggest(table, _TABLE_TYPES)}")
                walk(value, table)
            else:
                allowed = SCHEMA[prefix]
                if key not in allowed:
                    where = f"{prefix}.{key}" if prefix else key
                    raise ScenarioError(f"{origin(where)}: unknown key '{where}'{_suggest(key, allowed)}")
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
                    raise ScenarioError(f"{origin(where)}: {where} {problem} (got {_shown(value)})")
                flat[table][key] = value
            elif default is not None:
                flat[table][key] = default
    return flat


def _shown(value: Any) -> str:
    """A value for a one-line message (long ones cut)."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _wind_field(table: Mapping[str, Any], origin: _Origins) -> WindField:
    model = table["model"]
    scale = table.get("scale", 1.0)
    try:
        if model == "table":
            missing = [k for k in ("altitude_m", "table_east_m_s", "table_north_m_s") if k not in table]
            if missing:
                raise ScenarioError(
                    f"{origin('environment.wind.model')}: environment.wind model 'table' "
                    f"needs {', '.join(missing)}"
                )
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
        raise ScenarioError(
            f"{origin(*(f'environment.wind.{k}' for k in WIND_KEYS))}: environment.wind: {exc}"
        ) from None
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
