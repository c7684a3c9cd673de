"""The bank x airspeed maps' README tables from their sweep folders.

Reads ``results.csv`` of a ``cosim sweep scenarios/sweep_bank_airspeed_run.toml`` folder (the
plain map) and, if given, of a ``cosim sweep scenarios/sweep_bank_airspeed_optimised.toml`` folder
(or the copies kept in ``docs/wind/plain_map/results.csv`` and
``docs/wind/optimised_map/results.csv``), and prints one Markdown row per case, then the counts.

* The plain map (``--plain`` alone): status, orbit radius and the active limit, planned and flown
  bank, flown airspeed, the flown climb rate's largest magnitude, the flown excursion against its
  prediction, the drogue's mean position, the largest drift per revolution, the tow point's RMS
  distance from its path.
* The optimised map against it (``--optimised`` too): status, start orbit and margin, planned and
  flown bank, flown airspeed and climb rate, within limits (bank, airspeed band and climb rate),
  the flown excursion against its prediction, the plain map's flown excursion and the change, the
  largest drift per revolution, the case's CPU time.

    python scripts/map_tables.py --plain docs/wind/plain_map/results.csv
    python scripts/map_tables.py --plain docs/wind/plain_map/results.csv \
        --optimised docs/wind/optimised_map/results.csv
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

BANK, AIRSPEED = "towplane.max_bank_deg", "towplane.airspeed_m_s"


def read_cases(path: Path) -> dict[tuple[float, float], dict[str, str]]:
    """The rows of a sweep's ``results.csv`` (or of the folder holding it), keyed by (bank, airspeed)."""
    file = path / "results.csv" if path.is_dir() else path
    with file.open(newline="") as handle:
        return {(float(r[BANK]), float(r[AIRSPEED])): r for r in csv.DictReader(handle)}


def number(row: dict[str, str], key: str) -> float:
    """A column as a float (NaN when empty or absent)."""
    try:
        return float(row.get(key) or "nan")
    except ValueError:
        return math.nan


def fmt(value: float, digits: int = 1) -> str:
    """`value` with `digits` decimals, or an en dash when it is not a number."""
    return "–" if not math.isfinite(value) else f"{value:.{digits}f}"


def status_text(row: dict[str, str]) -> str:
    """The case's status, with its error's first clause when it did not end ``ok``."""
    status = row.get("status", "")
    error = (row.get("error") or "").strip()
    if status == "ok" or not error:
        return status
    return error[:80] if error.startswith(status) else f"{status}: {error[:80]}"


def counts_line(rows: dict) -> str:
    """The cases per status and how many were flown within every limit."""
    counts: dict[str, int] = {}
    for row in rows.values():
        counts[row["status"]] = counts.get(row["status"], 0) + 1
    within = sum(1 for r in rows.values() if r.get("flown_within_limits") == "True")
    return ", ".join(f"{n} {s}" for s, n in sorted(counts.items())) + f"; {within} within every limit"


def flight_cells(key: tuple[float, float], row: dict[str, str]) -> str:
    """The cells both tables open with: the limits, the status, the orbit radius."""
    return f"| {key[0]:.0f} | {key[1]:.0f} | {status_text(row)} | {fmt(number(row, 'orbit_radius_m'))} "


def flown_cells(row: dict[str, str]) -> str:
    """The cells of the flight's extremes: planned and flown bank, flown airspeed, flown climb rate."""
    return (
        f"| {fmt(number(row, 'planned_max_bank_deg'))} / {fmt(number(row, 'max_bank_deg'))} "
        f"| {fmt(number(row, 'min_airspeed_m_s'))}–{fmt(number(row, 'max_airspeed_m_s'))} "
        f"| {fmt(number(row, 'max_climb_rate_m_s'), 2)} "
    )


def plain_table(plain: dict) -> list[str]:
    """The plain map's Markdown table and a closing line of counts."""
    columns = [
        "bank limit [°]", "airspeed [m/s]", "status", "orbit radius [m]", "active limit",
        "planned / flown max bank [°]", "flown airspeed [m/s]", "flown max climb [m/s]",
        "excursion flown / predicted [m]", "drogue downwind / crosswind / altitude [m]", "max drift [m/rev]",
        "tow point RMS [m]",
    ]  # fmt: skip
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for key in sorted(plain):
        row = plain[key]
        lines.append(
            flight_cells(key, row) + f"| {row.get('active_limit') or '–'} " + flown_cells(row)
            + f"| {fmt(number(row, 'drogue_altitude_excursion_m'))} / "
            f"{fmt(number(row, 'predicted_excursion_m'))} "
            f"| {fmt(number(row, 'drogue_downwind_m'), 0)} / {fmt(number(row, 'drogue_crosswind_m'), 0)} / "
            f"{fmt(number(row, 'drogue_mean_altitude_m'), 0)} "
            f"| {fmt(number(row, 'max_drift_m'), 2)} | {fmt(number(row, 'tow_point_rms_m'), 2)} |"
        )
    return [*lines, "", counts_line(plain)]


def table(optimised: dict, plain: dict) -> list[str]:
    """The optimised map's Markdown table against the plain map, and a closing line of counts."""
    columns = [
        "bank limit [°]", "airspeed [m/s]", "status", "start orbit [m]", "start margin",
        "planned / flown max bank [°]", "flown airspeed [m/s]", "flown max climb [m/s]", "within limits",
        "excursion flown / predicted [m]", "plain map flown [m]", "change", "max drift [m/rev]", "CPU [s]",
    ]  # fmt: skip
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for key in sorted(optimised):
        row = optimised[key]
        flown = number(row, "drogue_altitude_excursion_m")
        plain_flown = number(plain.get(key, {}), "drogue_altitude_excursion_m")
        both = math.isfinite(flown) and math.isfinite(plain_flown)
        change = flown / plain_flown - 1.0 if both else math.nan
        lines.append(
            flight_cells(key, row) + f"| {fmt(number(row, 'start_worst_margin'), 3)} " + flown_cells(row)
            + f"| {row.get('flown_within_limits') or '–'} "
            f"| {fmt(flown)} / {fmt(number(row, 'predicted_excursion_m'))} | {fmt(plain_flown)} "
            f"| {'–' if not math.isfinite(change) else f'{100 * change:+.0f} %'} "
            f"| {fmt(number(row, 'max_drift_m'), 2)} | {fmt(number(row, 'cpu_s'), 0)} |"
        )
    return [*lines, "", counts_line(optimised)]


def main(argv: list[str] | None = None) -> int:
    """Print the table (module docstring); exit code 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plain", type=Path, required=True,
                        help="the plain map's sweep folder or results.csv")  # fmt: skip
    parser.add_argument("--optimised", type=Path, help="the optimised map's sweep folder or results.csv")
    args = parser.parse_args(argv)
    plain = read_cases(args.plain)
    lines = plain_table(plain) if args.optimised is None else table(read_cases(args.optimised), plain)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
