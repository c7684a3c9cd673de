"""The wind-orbit trade-off: what each towplane limit costs in drogue excursion (issue 10).

For the paper's light wind (scenarios/wind_compensated_orbit.toml) scaled by 0.25, 0.5 and 1,
the optimised wind orbit (cosim.planning.wind_orbit.optimise_wind_orbit, prescribed motion,
periodic state) is computed against the bank limit (35-60 deg, climb rate 5 m/s) and against the
climb-rate limit (2-10 m/s, bank 45 deg); airspeed 28-60 m/s, dV/dt 3 m/s^2 and the thrust up to
full throttle; no flying margins. (The engine's idle floor and its lags, which the wind orbits'
flying limits add (cosim.app.wind_plan.engine_limits), are not in this trade-off: its excursions
are what the bank and climb limits alone allow, a lower bound.) Each sweep starts at 45 deg / 5 m/s
from the plain ground-timed orbit and continues outwards, each case warm-started from its
neighbour. Every optimum is checked on a fine grid (1600 samples per period).

    python scripts/wind_tradeoff.py -o docs/wind      # about 1-2 h of CPU on this machine

The same trade-off with the engine's limits and the shipped orbit's flying margins is the sweep
``scenarios/sweep_wind_tradeoff.toml`` (``cosim sweep``: resumable, local workers or Dask);
``--from-sweep DIR`` draws this script's table and figure from that sweep's ``results.csv``:

    cosim sweep scenarios/sweep_wind_tradeoff.toml -o sweep-wind-tradeoff
    python scripts/wind_tradeoff.py --from-sweep sweep-wind-tradeoff -o docs/wind

Writes ``tradeoff.csv`` (one row per case) and ``tradeoff.png``; each finished case is kept in
``<output>/cases/`` (JSON with the optimised path), so an interrupted run resumes.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
from dataclasses import replace
from pathlib import Path

from cosim.app.scenario import limits_from_scenario, load_scenario
from cosim.app.wind_plots import plot_tradeoff
from cosim.coupling.plan_kinds.wind_orbit import nominal_orbit
from cosim.planning.periodic_state import FourierOrbit, periodic_steady_state
from cosim.planning.wind_orbit import circle_deviation, optimise_wind_orbit
from cosim.planning.wind_orbit_plan import nominal_start

COLUMNS = (
    "sweep", "wind_scale", "bank_limit_deg", "climb_limit_m_s", "plain_excursion_m", "excursion_m",
    "reduction", "plain_circle_deviation_rms_m", "circle_deviation_rms_m", "feasible", "active_limits",
    "max_bank_deg", "min_airspeed_m_s", "max_climb_rate_m_s", "iterations", "wall_time_s",
)  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    """Run the trade-off (see the module docstring); exit code 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", type=Path, default=Path("docs/wind"))
    parser.add_argument("--scales", type=float, nargs="+", default=[0.25, 0.5, 1.0])
    parser.add_argument("--banks", type=float, nargs="+", default=[35.0, 40.0, 45.0, 50.0, 55.0, 60.0])
    parser.add_argument("--climbs", type=float, nargs="+", default=[2.0, 3.0, 5.0, 7.5, 10.0])
    parser.add_argument("--harmonics", type=int, default=4)
    parser.add_argument("--iterations", type=int, default=100)
    parser.add_argument("--state-jacobian-every", type=int, default=3)
    parser.add_argument("--from-sweep", type=Path, default=None,
                        help="draw the table and figure from this sweep folder's results.csv")
    args = parser.parse_args(argv)
    if args.from_sweep is not None:
        rows = rows_from_sweep(args.from_sweep)
        write_tradeoff(rows, args.output)
        return 0
    cases_dir = args.output / "cases"
    cases_dir.mkdir(parents=True, exist_ok=True)
    rows = []
    for scale in args.scales:
        scenario = load_scenario("wind_compensated_orbit", [f"environment.wind.scale={scale}"])
        model = scenario.cable_model()
        command = replace(scenario.path, harmonics=args.harmonics, samples_per_period=160)
        _, start_state, _ = nominal_start(nominal_orbit(scenario.setup), command)
        plain = {
            "plain_excursion_m": start_state.drogue_excursion_m,
            "plain_circle_deviation_rms_m": circle_deviation(start_state.drogue_m)["circle_deviation_rms_m"],
        }
        for sweep, values, base in (("bank", args.banks, 45.0), ("climb", args.climbs, 5.0)):
            up = sorted(v for v in values if v >= base)
            down = sorted((v for v in values if v < base), reverse=True)
            for branch in (up, down):
                warm = start_state
                for value in branch:
                    bank, climb = (value, 5.0) if sweep == "bank" else (45.0, value)
                    row, warm = case(
                        scenario, model, start_state, warm, sweep, scale, bank, climb, args, cases_dir
                    )
                    rows.append({**row, **plain})
                    print(f"{sweep} {scale:g}x bank {bank:g} climb {climb:g}: excursion "
                          f"{row['excursion_m']:.1f} m (plain {plain['plain_excursion_m']:.1f} m)",
                          file=sys.stderr, flush=True)  # fmt: skip
    write_tradeoff(rows, args.output)
    return 0


def write_tradeoff(rows: list[dict], output: Path) -> None:
    """``tradeoff.csv`` (sorted rows of :data:`COLUMNS`) and ``tradeoff.png`` in `output`."""
    output.mkdir(parents=True, exist_ok=True)
    order = ("sweep", "wind_scale", "bank_limit_deg", "climb_limit_m_s")
    rows = sorted(rows, key=lambda r: tuple(r[k] for k in order))
    with open(output / "tradeoff.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=COLUMNS)
        writer.writeheader()
        for r in rows:
            writer.writerow({k: r.get(k, "") for k in COLUMNS})
    plot_tradeoff(rows, output / "tradeoff.png")
    print(f"wrote {output / 'tradeoff.csv'} and {output / 'tradeoff.png'}", file=sys.stderr)


def rows_from_sweep(folder: Path) -> list[dict]:
    """The trade-off's rows from the ``results.csv`` of ``scenarios/sweep_wind_tradeoff.toml``.

    A case at 5 m/s of climb is a point of the bank sweep, one at 45 deg a point of the climb
    sweep (45 deg / 5 m/s is both); cases that did not end ``ok`` are left out and named.
    """
    rows = []
    with open(Path(folder) / "results.csv", newline="") as handle:
        for r in csv.DictReader(handle):
            bank, climb = float(r["towplane.max_bank_deg"]), float(r["towplane.max_climb_rate_m_s"])
            if r["status"] != "ok":
                print(f"left out: bank {bank:g}, climb {climb:g}, {r['environment.wind.scale']} x wind: "
                      f"{r['status']} {r['error']}", file=sys.stderr)  # fmt: skip
                continue
            row = {
                "wind_scale": float(r["environment.wind.scale"]),
                "bank_limit_deg": bank,
                "climb_limit_m_s": climb,
                "plain_excursion_m": float(r["start_excursion_m"]),
                "plain_circle_deviation_rms_m": float(r["start_circle_deviation_rms_m"]),
                "excursion_m": float(r["excursion_m"]),
                "reduction": float(r["reduction"]),
                "circle_deviation_rms_m": float(r["circle_deviation_rms_m"]),
                "feasible": r["feasible"] == "True",
                "active_limits": r["active_limits"],
                "max_bank_deg": float(r["limits.bank_deg.worst_value"]),
                "min_airspeed_m_s": float(r["limits.airspeed_min_m_s.worst_value"]),
                "max_climb_rate_m_s": float(r["limits.climb_rate_m_s.worst_value"]),
                "iterations": int(float(r["optimiser_iterations"])),
                "wall_time_s": float(r["elapsed_s"]),
            }
            if climb == 5.0:
                rows.append({**row, "sweep": "bank"})
            if bank == 45.0:
                rows.append({**row, "sweep": "climb"})
    return rows


def case(scenario, model, start_state, warm, sweep, scale, bank, climb, args, cases_dir):
    """One optimisation (or its saved result): the CSV row and the optimum's periodic state (next start)."""
    name = f"{sweep}_{scale:g}x_bank{bank:g}_climb{climb:g}_K{args.harmonics}.json"
    file = cases_dir / name
    limits = limits_from_scenario(scenario, max_bank_rad=math.radians(bank), max_climb_rate_m_s=climb)
    if file.exists():  # a finished case: its row, and its path as the next warm start
        saved = json.loads(file.read_text())
        orbit = FourierOrbit.from_dict(saved["orbit"])
        return saved["row"], periodic_steady_state(model, orbit, steps_per_period=160, initial=start_state)
    begin = time.perf_counter()
    result = optimise_wind_orbit(
        model, warm.orbit, limits, harmonics=args.harmonics, maxiter=args.iterations, start_state=warm,
        state_jacobian_every=args.state_jacobian_every,
    )  # fmt: skip
    facts = result.to_dict()
    state = result.report.state
    row = {
        "sweep": sweep,
        "wind_scale": scale,
        "bank_limit_deg": bank,
        "climb_limit_m_s": climb,
        "excursion_m": result.excursion_m,
        "reduction": 1.0 - result.excursion_m / start_state.drogue_excursion_m,
        "circle_deviation_rms_m": facts["circle_deviation_rms_m"],
        "feasible": result.feasible,
        "active_limits": " ".join(result.active_limits),
        "max_bank_deg": float(max(abs(math.degrees(b)) for b in state.bank_rad)),
        "min_airspeed_m_s": float(state.airspeed_m_s.min()),
        "max_climb_rate_m_s": float(abs(state.climb_rate_m_s).max()),
        "iterations": result.iterations,
        "wall_time_s": time.perf_counter() - begin,
    }
    file.write_text(json.dumps({"row": row, "orbit": result.orbit.to_dict()}))
    return row, result.state


if __name__ == "__main__":
    raise SystemExit(main())
