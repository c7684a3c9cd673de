"""Scenario files: TOML schema, validation into typed parameter objects, and ``--set`` overrides.

A scenario is a TOML file with the tables of docs/architecture.md section 6, all SI, units in the key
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
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from cosim.app.discretisation import (
    AUTO_START_LINKS,
    Discretisation,
    NominalOrbit,
    converged_links,
    estimate_discretisation,
)
from cosim.app.feedback_input import feedback_settings
from cosim.app.progress import log
from cosim.app.scenario_schema import (  # noqa: F401  (the schema, re-exported here)
    _TABLE_TYPES,
    DEG,
    MAX_ALTITUDE_M,
    MAX_LENGTH_M,
    MAX_LINKS,
    MAX_SPEED_M_S,
    MAX_TIME_S,
    MAX_WIND_M_S,
    MIN_DT_S,
    MIN_DURATION_S,
    MIN_PLAN_DT_S,
    MIN_SAMPLES_PER_PERIOD,
    SCHEMA,
    WIND_KEYS,
    _number,
    boolean,
    finite,
    in_range,
    integer_at_least,
    non_negative,
    number_list,
    one_of,
    plain_name,
    positive,
    string,
    up_to,
    zero_up_to,
)
from cosim.coupling.drogue_feedback import FeedbackConfig
from cosim.coupling.plan_kinds import target_problem
from cosim.coupling.settings import (
    EnvironmentConfig,
    FlightSetup,
    SimulationConfig,
    TowplaneConfig,
    limits_of,
)
from cosim.errors import InputError
from cosim.physics.atmosphere import Atmosphere, WindField
from cosim.physics.cable import CableModel, CableParameters, DrogueParameters
from cosim.physics.turbulence import TurbulenceSpec
from cosim.planning.commands import (
    PathCommand,
    command_table,
    path_command,
    unused_keys_note,
)
from cosim.planning.limits import Limits, TowplaneModel

#: The scenarios shipped with the project.
SCENARIO_DIR = Path(__file__).resolve().parents[2] / "scenarios"
#: The default scenario: the paper's towplane orbit (35 m/s, 32 s) and its converged drogue circle.
DEFAULT_SCENARIO = SCENARIO_DIR / "paper_orbit.toml"
#: The project's JSBSim models: ``towplane.model`` names a folder ``<model>/<model>.xml`` here.
AIRCRAFT_DIR = Path(__file__).resolve().parents[2] / "aircraft"


class ScenarioError(InputError):
    """A scenario that cannot be used: the message is one line naming the file and key."""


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
    discretisation: Discretisation | None = field(default=None, repr=False)
    #: ``[drogue] target_m`` (None: no target).
    drogue_target_m: tuple[float, float] | None = None
    #: ``[control] drogue_feedback`` (None: open loop).
    feedback: FeedbackConfig | None = None

    def origin(self, *keys: str) -> str:
        """Where `keys` were set, for a message: the first ``--set`` override among them, else the file."""
        for key in keys:
            if key in self.overrides:
                return self.overrides[key]
        return self.source

    def cable_model(self, **options: object) -> CableModel:
        """A :class:`cosim.physics.cable.CableModel` for this scenario's cable, drogue and air."""
        return self.setup.cable_model(**options)

    @property
    def setup(self) -> FlightSetup:
        """The scenario as typed objects (:class:`~cosim.coupling.settings.FlightSetup`)."""
        return FlightSetup(
            self.environment, self.cable, self.drogue, self.towplane, self.simulation, source=self.source,
            origin=self.origin, aircraft=point_mass_model(self.towplane.model),
            fingerprint=self.planning_fingerprint(), drogue_target_m=self.drogue_target_m,
            feedback=self.feedback,
        )  # fmt: skip

    def planning_fingerprint(self) -> dict[str, object]:
        """The cable, drogue and the air as the planner believes it (for the planners' disk caches).

        ``environment`` with the forecast as its ``wind`` and without the turbulence: a plan
        depends on neither the true wind nor the gusts.
        """
        data = self.data
        out = {k: data[k] for k in ("environment", "cable", "drogue") if k in data}
        if "target_m" in out.get("drogue", {}):  # a plan is made about its own centre, then moved
            out["drogue"] = {k: v for k, v in out["drogue"].items() if k != "target_m"}
        environment = dict(out.get("environment", {}))
        environment.pop("turbulence", None)
        forecast = data.get("planning", {}).get("wind")
        if forecast:
            environment["wind"] = {**environment.get("wind", {}), **forecast}
        out["environment"] = environment
        return out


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


def limits_from_scenario(scenario: Scenario, **changes: object) -> Limits:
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
    forecast = None
    if full["planning.wind"]:  # the planner's wind: its keys, the others [environment.wind]'s
        forecast = _wind_field({**wind_table, **full["planning.wind"]}, origin, "planning.wind")
        _check_wind_speed(forecast, float(env["altitude_m"]), origin, "planning.wind")
    turbulence = _turbulence(full["environment.turbulence"], origin)
    atmosphere = Atmosphere(env["atmosphere"], env["density_kg_m3"])
    cable_table = dict(full["cable"])
    tolerance = float(cable_table.pop("tolerance"))
    auto = cable_table["links"] == "auto"
    if auto:
        cable_table["links"] = AUTO_START_LINKS
    try:
        cable = CableParameters(**cable_table)
        drogue = DrogueParameters(**{k: v for k, v in full["drogue"].items() if k != "target_m"})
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
        bank_lead_s=float(tp["bank_lead_s"]),
        orbit=tp["orbit"],
    )
    path = path_command(full["path"], origin(*(f"path.{k}" for k in full["path"])))
    _check_orbit_rule(towplane.orbit, path, origin)
    target = _drogue_target(full["drogue"].get("target_m"), path, data, origin)
    calm = (forecast or wind).is_calm  # the planner's wind
    feedback = feedback_settings(full["control"], kind=path.kind, target=target, origin=origin,
                                 dt_s=float(full["simulation"]["dt_s"]), forecast_calm=calm)  # fmt: skip
    if "bank_protection_deg" not in data.get("towplane", {}) and hasattr(path, "bank_protection_rad"):
        towplane = replace(towplane, bank_protection_rad=path.bank_protection_rad)  # the path's own
    if not towplane.bank_protection_rad < towplane.max_bank_rad:  # the autopilot clips inside the limit
        own = "bank_protection_deg" in data.get("towplane", {}) or not hasattr(path, "bank_protection_rad")
        key = "towplane.bank_protection_deg" if own else "path.bank_margin_deg"
        raise ScenarioError(
            f"{origin(key, 'towplane.max_bank_deg')}: {key} = {math.degrees(towplane.bank_protection_rad):g} "
            f"deg leaves no bank inside towplane.max_bank_deg = {math.degrees(towplane.max_bank_rad):g} deg "
            "(the autopilot clips its bank command that far inside the limit)"
        )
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
    discretisation = None
    if auto:  # n for the tolerance, before any work (cosim.app.discretisation)
        orbit = nominal_orbit(towplane, float(env["altitude_m"]), path)
        discretisation = converged_links(cable, drogue, atmosphere, orbit, tolerance, MAX_LINKS, origin)
        cable = replace(cable, links=discretisation.links)
        nested["cable"]["links"] = discretisation.links
    return Scenario(
        str(full[""]["name"]),
        source,
        EnvironmentConfig(float(env["altitude_m"]), atmosphere, wind, turbulence, forecast),
        cable,
        drogue,
        towplane,
        path,
        sim,
        nested,
        dict(origin.overridden),
        discretisation,
        target,
        feedback,
    )


def _drogue_target(value: list | None, path: PathCommand, data: Mapping[str, Any], origin: _Origins
                   ) -> tuple[float, float] | None:  # fmt: skip
    """``[drogue] target_m`` as (x, y), refused for a kind that cannot place it or with ``path.center_m``."""
    if value is None:
        return None
    problem = target_problem(path.kind, path)
    if problem is None and "center_m" in data.get("path", {}):
        problem = "path.center_m is set too: the target places the path, give one of the two"
    if problem is not None:
        where = origin("drogue.target_m", "path.kind", "path.center_m")
        raise ScenarioError(f"{where}: drogue.target_m: {problem}")
    return (float(value[0]), float(value[1]))


def nominal_orbit(towplane: TowplaneConfig, altitude_m: float, path: PathCommand) -> NominalOrbit:
    """The nominal ``[towplane]`` orbit, whose drogue radius measures the cable's discretisation."""
    guess = getattr(path, "radius_m", None)
    return NominalOrbit(towplane.airspeed_m_s, towplane.orbit_radius_m, altitude_m, guess)


def cable_discretisation(scenario: Scenario) -> Discretisation:
    """The scenario's n, lumping and error estimate (chosen at load with ``links = "auto"``)."""
    if scenario.discretisation is not None:
        return scenario.discretisation
    orbit = nominal_orbit(scenario.towplane, scenario.environment.altitude_m, scenario.path)
    tolerance = float(scenario.data["cable"]["tolerance"])
    return estimate_discretisation(scenario.cable, scenario.drogue, scenario.environment.atmosphere, orbit,
                                   tolerance)  # fmt: skip


def reported_discretisation(scenario: Scenario) -> Discretisation:
    """:func:`cable_discretisation`, with its one-line warning on stderr when it exceeds the tolerance."""
    found = cable_discretisation(scenario)
    warn_discretisation(found)
    return found


def warn_discretisation(found: Discretisation) -> None:
    """The one-line warning on stderr of a discretisation whose estimate exceeds its tolerance."""
    warning = found.warning()
    if warning:
        log(f"warning: {warning}")


def _check_orbit_rule(rule: str, path: PathCommand, origin: _Origins) -> None:
    """``towplane.orbit = "tightest"``: a level airspeed-held plain orbit, or a wind orbit.

    A ``wind_orbit`` starts its optimiser from the tightest plain orbit, keeps its period and flies
    from the start (no ``period_s``, ``start_s = 0``).
    """
    if rule != "tightest":
        return
    if path.kind == "wind_orbit":  # the optimiser starts from the tightest plain orbit and keeps its period
        if path.period_s is not None or path.start_s != 0.0:
            raise ScenarioError(
                f"{origin('towplane.orbit', 'path.period_s', 'path.start_s')}: towplane.orbit = 'tightest' "
                "starts the wind orbit's optimiser from the tightest plain orbit, whose period it keeps and "
                "which it flies from the start: it needs no path.period_s and path.start_s = 0"
            )
        return
    where = origin("towplane.orbit", "path.kind", "path.timing", "path.tilt_amplitude_m")
    if path.kind != "orbit":
        raise ScenarioError(
            f"{where}: towplane.orbit = 'tightest' chooses the towplane's plain orbit: it needs "
            f"path.kind = 'orbit' or 'wind_orbit', not {path.kind!r}"
        )
    if path.timing != "airspeed" or path.tilt_amplitude_m != 0.0:
        raise ScenarioError(
            f"{where}: towplane.orbit = 'tightest' chooses a level airspeed-held orbit: it needs "
            "path.timing = 'airspeed' and no path.tilt_amplitude_m"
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
    try:
        found = (AIRCRAFT_DIR / model / f"{model}.xml").is_file()
    except OSError:  # a name the file system refuses (too long, say) names no model
        found = False
    if not found:
        known = sorted(p.name for p in AIRCRAFT_DIR.iterdir() if (p / f"{p.name}.xml").is_file())
        raise ScenarioError(
            f"{where}: towplane.model {model!r} is not a model in {AIRCRAFT_DIR} (known: {', '.join(known)})"
        )


def _check_wind_speed(
    wind: WindField, altitude_m: float, origin: _Origins, name: str = "environment.wind"
) -> None:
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
            f"{origin(*(f'{name}.{k}' for k in WIND_KEYS))}: {name} reaches "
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


def _shown(value: object) -> str:
    """A value for a one-line message (long ones cut)."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _turbulence(table: Mapping[str, Any], origin: _Origins) -> TurbulenceSpec:
    """The ``[environment.turbulence]`` table as a :class:`TurbulenceSpec` (its values are checked)."""
    try:
        return TurbulenceSpec(
            table["model"], table["severity"], table.get("sigma_m_s"), table.get("length_scale_m"),
            int(table["seed"]), table.get("reference_altitude_m"),
        )  # fmt: skip
    except ValueError as exc:
        keys = (f"environment.turbulence.{k}" for k in SCHEMA["environment.turbulence"])
        raise ScenarioError(f"{origin(*keys)}: environment.turbulence: {exc}") from None


def _wind_field(table: Mapping[str, Any], origin: _Origins, name: str = "environment.wind") -> WindField:
    model = table["model"]
    scale = table.get("scale", 1.0)
    try:
        if model == "table":
            missing = [k for k in ("altitude_m", "table_east_m_s", "table_north_m_s") if k not in table]
            if missing:
                raise ScenarioError(
                    f"{origin(f'{name}.model')}: {name} model 'table' needs {', '.join(missing)}"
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
        raise ScenarioError(f"{origin(*(f'{name}.{k}' for k in WIND_KEYS))}: {name}: {exc}") from None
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
