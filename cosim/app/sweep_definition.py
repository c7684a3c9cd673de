"""The sweep file: its keys, its checks, and the cases it defines (:func:`load_sweep`).

The file's format is described in :mod:`cosim.app.sweep_job`; each case is a :class:`CaseSpec`,
the picklable description a worker runs.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cosim.app.metrics_table import check_metric_names
from cosim.app.scenario import load_scenario, read_toml, resolve_scenario_path
from cosim.errors import InputError
from cosim.physics.storage import identity_key, is_finite_number

__all__ = [
    "DEFAULT_METRICS", "MAX_CASES", "MODES", "CaseSpec", "Sweep", "case_identifier", "load_sweep",
    "toml_value",
]  # fmt: skip


MODES = ("equilibrium", "plan", "run")
#: Most cases of one sweep (counted before any is built: each is a folder and a row, and even an
#: equilibrium case takes about a second).
MAX_CASES = 100_000


#: Default summary columns per mode (rows of :data:`cosim.app.metrics_table.METRICS`).
DEFAULT_METRICS: dict[str, tuple[str, ...]] = {
    "equilibrium": (
        "drogue_radius_m",
        "towplane_radius_m",
        "towplane_airspeed_m_s",
        "bank_deg",
        "period_s",
        "drogue_altitude_m",
        "top_tension_N",
        "stable",
        "solutions",
    ),
    "plan": (
        "feasible",
        "drogue_radius_m",
        "drogue_altitude_excursion_m",
        "towplane_radius_m",
        "max_bank_deg",
        "min_airspeed_m_s",
        "max_airspeed_m_s",
        "max_load_factor",
        "max_tension_N",
    ),
    "run": (
        "feasible",
        "drogue_radius_m",
        "drogue_altitude_excursion_m",
        "drogue_mean_altitude_m",
        "towplane_radius_m",
        "max_bank_deg",
        "min_airspeed_m_s",
        "max_airspeed_m_s",
        "max_tension_N",
    ),
}
_TOP_KEYS = {
    "name", "description", "scenario", "mode", "orbit_at_bank_limit", "orbit_bank_fraction", "metrics",
}  # fmt: skip
_TABLES = {"fixed", "grid", "cases", "options", "plot"}
_OPTIONS = {"equilibrium": {"model", "drogue_radius_m"}, "plan": {"strict"}, "run": {"strict"}}
#: The check of each job option's value: (test, what it must be).
_OPTION_CHECKS = {
    "model": (lambda v: v in ("lumped", "continuum"), "'lumped' or 'continuum'"),
    "drogue_radius_m": (
        lambda v: is_finite_number(v) and v >= 0,
        "a non-negative number of metres",
    ),
    "strict": (lambda v: isinstance(v, bool), "true or false"),
}


# --------------------------------------------------------------------------- sweep definition
@dataclass(frozen=True)
class CaseSpec:
    """One case: what a worker needs to run it (picklable)."""

    case_id: str
    scenario: str
    mode: str
    overrides: tuple[str, ...]
    params: dict[str, Any]
    options: dict[str, Any]
    orbit_bank_fraction: float | None
    metrics: tuple[str, ...]
    output: str


@dataclass
class Sweep:
    """A parsed sweep file."""

    name: str
    source: Path
    scenario: Path
    mode: str
    parameters: list[str]
    cases: list[dict[str, Any]]
    grid_keys: list[str] = field(default_factory=list)
    fixed: dict[str, Any] = field(default_factory=dict)
    options: dict[str, Any] = field(default_factory=dict)
    orbit_bank_fraction: float | None = None
    metrics: tuple[str, ...] = ()
    plot: dict[str, Any] = field(default_factory=dict)
    overrides: tuple[str, ...] = ()

    def digest(self) -> str:
        """A digest of the definition: the cases, the metrics, and the base scenario's file and content.

        A sweep's folder keeps it; another sweep (another digest) is refused there.
        """
        record = {
            "scenario": str(self.scenario),
            "scenario_text": hashlib.sha256(Path(self.scenario).read_bytes()).hexdigest(),
            "cases": sorted(s.case_id for s in self.specs(Path("."))),
            "metrics": list(self.metrics),
        }
        return identity_key(record)

    def specs(self, output: Path) -> list[CaseSpec]:
        """The case specifications, with stable ids, writing under `output`/cases (absolute paths)."""
        specs = []
        output = Path(output).resolve()
        for params in self.cases:
            values = {**self.fixed, **params}
            overrides = self.overrides + tuple(f"{k}={toml_value(v)}" for k, v in values.items())
            case_id = case_identifier(self.mode, self.options, overrides, self.orbit_bank_fraction)
            specs.append(
                CaseSpec(
                    case_id=case_id,
                    scenario=str(Path(self.scenario).resolve()),
                    mode=self.mode,
                    overrides=overrides,
                    params=dict(params),
                    options=dict(self.options),
                    orbit_bank_fraction=self.orbit_bank_fraction,
                    metrics=self.metrics,
                    output=str(output / "cases" / case_id),
                )
            )
        return specs


def toml_value(value: Any) -> str:
    """A TOML literal for an override value (what ``--set`` parses back)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    raise InputError(f"sweep value {value!r} is not a number, string, boolean or list")


def case_identifier(
    mode: str, options: Mapping[str, Any], overrides: Iterable[str], bank_fraction: float | None
) -> str:
    """A stable id of a case: a short hash of the mode, options, sorted overrides and orbit rule."""
    record = {"mode": mode, "options": dict(sorted(options.items())), "set": sorted(overrides)}
    if bank_fraction is not None:
        record["bank"] = True if bank_fraction == 1.0 else bank_fraction
    key = json.dumps(record, sort_keys=True)
    return "c" + hashlib.sha1(key.encode()).hexdigest()[:12]


def load_sweep(path: str | Path, overrides: Iterable[str] = ()) -> Sweep:
    """Read and check a sweep file (format in the module docstring).

    Parameters
    ----------
    path : path
        The sweep file.
    overrides : iterable of str
        ``table.key=value`` overrides applied to every case (the CLI's ``--set``).

    Raises
    ------
    InputError
        One line naming the file and the problem.
    """
    file = Path(path)
    if not file.exists():
        raise InputError(f"{file}: no such sweep file")
    if not file.is_file():
        raise InputError(f"{file}: not a file")
    data = read_toml(file)
    unknown = set(data) - _TOP_KEYS - _TABLES
    if unknown:
        raise InputError(f"{file}: unknown key(s) {', '.join(sorted(unknown))} in the sweep file")
    mode = data.get("mode", "equilibrium")
    if mode not in MODES:
        raise InputError(f"{file}: mode must be one of {', '.join(MODES)}, not {mode!r}")
    if "scenario" not in data or not isinstance(data["scenario"], str):
        raise InputError(f"{file}: 'scenario' (the base scenario file) is required")
    base = file.parent / data["scenario"]
    scenario = (base if base.exists() else resolve_scenario_path(data["scenario"])).resolve()
    if not scenario.is_file():
        raise InputError(f"{file}: scenario {data['scenario']!r} is not a file")
    overrides = tuple(overrides)
    load_scenario(scenario, overrides)  # the base scenario must be valid on its own

    def table(name: str) -> dict[str, Any]:
        value = data.get(name, {})
        if not isinstance(value, dict):
            raise InputError(f"{file}: [{name}] must be a table")
        return value

    fixed, grid, options, plot = table("fixed"), table("grid"), table("options"), table("plot")
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise InputError(f"{file}: grid key '{key}' must be a non-empty list of values")
    explicit = data.get("cases", [{}])
    if not isinstance(explicit, list) or not all(isinstance(c, dict) for c in explicit):
        raise InputError(f"{file}: [[cases]] must be an array of tables")
    bad_options = set(options) - _OPTIONS[mode]
    if bad_options:
        raise InputError(f"{file}: unknown option(s) {', '.join(sorted(bad_options))} for mode '{mode}'")
    for key, value in options.items():
        test, what = _OPTION_CHECKS[key]
        if not test(value):
            raise InputError(f"{file}: option {key} must be {what}, not {value!r}")
    for key in list(fixed) + list(grid) + [k for c in explicit for k in c]:
        if "." not in key:
            raise InputError(f"{file}: sweep key '{key}' must look like table.key")
    count = max(1, len(explicit)) * math.prod(len(values) for values in grid.values())
    if count > MAX_CASES:
        sizes = " x ".join(f"{key} ({len(values)})" for key, values in grid.items())
        raise InputError(
            f"{file}: the sweep has {count:.3g} cases ({max(1, len(explicit))} [[cases]] x [grid] {sizes}), "
            f"more than {MAX_CASES:.0e}; split it"
        )
    grid_points = [dict(zip(grid, combo, strict=True)) for combo in itertools.product(*grid.values())]
    cases = [{**c, **g} for c in (explicit or [{}]) for g in grid_points]
    parameters: list[str] = []
    for case in cases:
        parameters.extend(k for k in case if k not in parameters)
    fraction = data.get("orbit_bank_fraction", 1.0 if data.get("orbit_at_bank_limit", False) else None)
    if fraction is not None and not (isinstance(fraction, int | float) and 0 < fraction <= 1):
        raise InputError(f"{file}: orbit_bank_fraction must be a number in (0, 1], not {fraction!r}")
    metrics = data.get("metrics", DEFAULT_METRICS[mode])
    if not isinstance(metrics, list | tuple) or not all(isinstance(m, str) for m in metrics):
        raise InputError(f"{file}: metrics must be a list of names")
    check_metric_names(metrics, mode, file)
    clash = set(metrics) & ({"case_id", "status", "error", "elapsed_s", "cpu_s"} | set(parameters))
    if clash:
        raise InputError(f"{file}: metric name(s) {', '.join(sorted(clash))} clash with other columns")
    if not isinstance(data.get("name", file.stem), str):
        raise InputError(f"{file}: name must be a string")
    return Sweep(
        name=str(data.get("name", file.stem)),
        source=file,
        scenario=scenario,
        mode=mode,
        parameters=parameters,
        cases=cases,
        grid_keys=list(grid),
        fixed=fixed,
        options=options,
        orbit_bank_fraction=None if fraction is None else float(fraction),
        metrics=tuple(metrics),
        plot=plot,
        overrides=overrides,
    )
