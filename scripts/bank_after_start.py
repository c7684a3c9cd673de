"""The flown bank of each case of a sweep folder: at the start, and its largest after the start.

A run's ``max_bank_deg`` includes t = 0, the trimmed start. This prints, per case of a sweep
folder (``DIR/cases/*/``, from ``summary.json`` and ``timeseries.csv``), the bank limit, the bank
at t = 0 and the largest bank from ``--after`` seconds on, and marks the cases over the limit then.

    python scripts/bank_after_start.py sweep-bank-airspeed-optimised [--after 2]
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    """Print one line per flown case (see the module docstring); exit code 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path)
    parser.add_argument("--after", type=float, default=2.0, help="seconds after the start [s]")
    args = parser.parse_args(argv)
    print("| case | bank limit [deg] | bank at t = 0 [deg] | largest bank after the start [deg] | at t [s] |")
    print("|---|---|---|---|---|")
    for summary_file in sorted(args.folder.glob("cases/*/summary.json")):
        summary = json.loads(summary_file.read_text())
        limits = summary.get("flown_limits")
        series = summary_file.parent / "timeseries.csv"
        if not isinstance(limits, dict) or not series.is_file():
            continue
        limit = float(limits["max_bank_limit_deg"])
        start, largest, when = None, 0.0, float("nan")
        with open(series, newline="") as handle:
            for row in csv.DictReader(handle):
                t, bank = float(row["t_s"]), abs(float(row["bank_deg"]))
                start = bank if start is None else start
                if t >= args.after and bank > largest:
                    largest, when = bank, t
        mark = " (over)" if largest > limit else ""
        case = summary_file.parent.name
        print(f"| {case} | {limit:.1f} | {start:.1f} | {largest:.1f}{mark} | {when:.0f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
