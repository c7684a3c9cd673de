"""The drogue feedback in turbulence (issue 22 item 4): the revolution means' RMS distance from the target.

``scenarios/wind_target_feedback.toml`` with the forecast right (the flight's steady wind the
paper's light profile, as planned) and von Karman turbulence of a severity, on JSBSim, for a few
seeds, with the feedback on and off. For each run: how it ended, and the RMS over the revolutions
after the first of the drogue's true revolution mean's distance from the target.

    python scripts/feedback_turbulence.py -o runs/feedback_turbulence            # light, seeds 1-3
    python scripts/feedback_turbulence.py --severity moderate --duration-s 600
    python scripts/feedback_turbulence.py --severity moderate --seeds 1 --duration-s 600 \
        --set towplane.airspeed_m_s=45 --set towplane.orbit_radius_m=450   # a wider, faster orbit

A case whose folder already holds a ``summary.json`` is read, not flown again. About 1.5 min a
case (900 s) on a shared 2-core machine.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
from pathlib import Path

PAPER = ["environment.wind.table_east_m_s=[1.52,5.01,8.0]", "environment.wind.table_north_m_s=[0.0,0.0,0.0]",
         "environment.wind.scale=1.0"]  # fmt: skip


def main() -> None:
    """Fly (or read) the cases and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", type=Path, default=Path("runs/feedback_turbulence"))
    parser.add_argument("--severity", default="light")
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--duration-s", type=float, default=900.0)
    parser.add_argument("--set", dest="extra", action="append", default=[], metavar="KEY=VALUE",
                        help="a further scenario key for every case (as cosim run --set); names the folders")
    args = parser.parse_args()
    keys = [*PAPER, "environment.turbulence.model=von_karman",
            f"environment.turbulence.severity={args.severity}", f"simulation.duration_s={args.duration_s:g}",
            *args.extra]
    label = "".join(f"_{k.rsplit('.', 1)[-1].replace('=', '-')}" for k in args.extra)
    rows = []
    for seed in args.seeds:
        for feedback in (True, False):
            on = str(feedback).lower()
            folder = args.output / f"{args.severity}{label}_{seed}_{on}"
            if not (folder / "summary.json").is_file():
                sets = [*keys, f"environment.turbulence.seed={seed}", f"control.drogue_feedback={on}"]
                scenario = "scenarios/wind_target_feedback.toml"
                command = [sys.executable, "-m", "cosim.app.cli", "run", scenario,
                           *[a for key in sets for a in ("--set", key)], "-o", str(folder), "--quiet"]
                subprocess.run(command, check=False, stdout=subprocess.DEVNULL)
            payload = json.loads((folder / "summary.json").read_text())
            target = payload.get("drogue_target", {})
            distances = target.get("flown_to_target_per_revolution_m", [])[1:]
            rms = target.get("flown_to_target_rms_m")
            rms = math.nan if rms is None else rms
            limits = payload.get("flown_limits", {})
            rows.append((seed, feedback, payload["status"], len(distances), rms, limits.get("max_bank_deg"),
                         payload.get("duration_s"), payload.get("message", "")))
    print(f"{args.severity} turbulence, forecast right, {args.duration_s:g} s")
    print("seed  feedback  status      flown [s]  revolutions  rms distance [m]  max bank [deg]  why stopped")
    for seed, feedback, status, count, rms, bank, flown, message in rows:
        bank = math.nan if bank is None else bank
        why = "" if status == "completed" else message
        print(f"{seed:4d}  {str(feedback):8s}  {status:10s}  {flown:9.1f}  {count:11d}  {rms:16.2f}"
              f"  {bank:14.1f}  {why}")
    for feedback in (True, False):
        values = [r[4] for r in rows if r[1] == feedback and r[2] == "completed"]
        if values:
            total = math.sqrt(sum(v * v for v in values) / len(values))
            print(f"feedback {feedback}: RMS over the completed seeds {total:.2f} m ({len(values)} runs)")


if __name__ == "__main__":
    main()
