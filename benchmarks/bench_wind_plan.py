"""Cold-cache ``cosim plan`` of the optimised wind orbit: wall and CPU time, one-period runs, the optimum.

The scenario is ``scenarios/wind_compensated_orbit.toml`` unless ``--scenario`` names another.

Each repeat runs the command in a fresh interpreter with an empty ``COSIM_CACHE_DIR`` (the wind
orbit is optimised afresh; numba's compiled kernels stay cached next to their sources, so run it
once first after editing a kernel). Prints, per repeat, the wall time, the CPU time of the
command (all its threads), the machine's load average before it, the optimiser's SLSQP
iterations, Jacobians and one-period forward runs, the predicted drogue excursion and the active
limits, then the median wall time. The machine is shared: read the counts alongside the seconds.

Usage: ``python benchmarks/bench_wind_plan.py [--repeats 3] [--scenario PATH] [--set KEY=VALUE ...]``
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def one_plan(scenario: str, overrides: list[str]) -> dict:
    """One cold-cache ``cosim plan`` in a fresh interpreter: its JSON answer and its cost."""
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as out:
        env = {**os.environ, "COSIM_CACHE_DIR": cache, "PYTHONPATH": str(ROOT)}
        entry = "import sys; from cosim.app.cli import main; sys.exit(main(sys.argv[1:]))"
        command = [sys.executable, "-c", entry, "plan", scenario, "-o", str(Path(out) / "plan"), "--json"]
        for item in overrides:
            command += ["--set", item]
        load = os.getloadavg()[0]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        done = subprocess.run(command, env=env, cwd=ROOT, capture_output=True, text=True, check=False)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if done.returncode != 0:
            raise SystemExit(f"cosim plan failed ({done.returncode}):\n{done.stderr[-2000:]}")
        answer = json.loads(done.stdout)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall_s": wall, "cpu_s": cpu, "load": load, "answer": answer}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--scenario", default="scenarios/wind_compensated_orbit.toml")
    parser.add_argument("--set", dest="overrides", action="append", default=[])
    parser.add_argument("--json-out", help="write the last repeat's JSON answer here")
    args = parser.parse_args()
    print("| repeat | wall [s] | CPU [s] | load before | SLSQP iterations | Jacobians | one-period runs "
          "| excursion [m] | active limits |")  # fmt: skip
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---|")
    walls = []
    for k in range(args.repeats):
        r = one_plan(args.scenario, args.overrides)
        a = r["answer"]
        walls.append(r["wall_s"])
        print(
            f"| {k + 1} | {r['wall_s']:.1f} | {r['cpu_s']:.1f} | {r['load']:.2f} | {a['iterations']} "
            f"| {a['jacobians']} | {a['forward_runs']} | {a['excursion_m']:.2f} "
            f"| {', '.join(a['active_limits'])} |"
        )
    if args.json_out:
        Path(args.json_out).write_text(json.dumps(r["answer"], indent=1))
    print(f"\nmedian wall time {statistics.median(walls):.1f} s over {len(walls)} cold-cache plans")


if __name__ == "__main__":
    main()
