"""Where a warm default ``cosim run`` spends its time: imports, each set-up stage, the flight, the report.

Each measurement runs in a fresh interpreter (as a user's command does) on warm caches (the
design cache, numba's, matplotlib's: one ``cosim run`` first). Printed in seconds:

- ``imports``: ``import cosim.app.cli`` (what the command imports before it starts), and the
  largest imports within it (``python -X importtime``);
- the set-up stages of ``cosim.app.run_job``: the plan (the lumped equilibrium; numba's first
  call starts its compiler, about 0.3 s, here), the orbit's limits, then the stages of
  ``build_simulation`` (cable kernels, towplane load and trim, the autopilot design from its
  cache, the cable state);
- ``flight``: the 180 s default flight;
- ``report``: ``matplotlib.pyplot``'s import and the rest of the report (metrics, the flown
  orbit's equilibrium, the figures), from ``run_job``'s own ``timing_s``;
- ``teardown``: the interpreter's exit after such a run when it is let run (``cosim run``
  skips it: ``cosim.app.cli._exit_now``).

Usage: ``python benchmarks/bench_setup.py``.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

_STAGES = r"""
import json, sys, time
t0 = time.perf_counter()
import cosim.app.cli  # noqa: F401
t1 = time.perf_counter()
from cosim.app import run_job
from cosim.app.scenario import load_scenario
scenario = load_scenario(None)
t2 = time.perf_counter()
plan = run_job.choose_plan(scenario)
t3 = time.perf_counter()
run_job.orbit_limits_report(scenario, plan)
t4 = time.perf_counter()
marks = []
stage = lambda name: marks.append((name, time.perf_counter()))  # noqa: E731
co, _ = run_job.build_simulation(scenario, plan, host="jsbsim", stage=stage)
t5 = time.perf_counter()
out = {"imports": t1 - t0, "scenario": t2 - t1, "plan": t3 - t2, "limits": t4 - t3}
ends = [t for _, t in marks[1:]] + [t5]
for (name, start), end in zip(marks, ends):
    out["build: " + name] = end - start
t6 = time.perf_counter()
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot  # noqa: F401
out["matplotlib.pyplot import"] = time.perf_counter() - t6
print(json.dumps(out))
"""

_TEARDOWN = r"""
import sys, time
import cosim.app.cli as cli
cli.main(["run", "--quiet", "-o", sys.argv[1]])
sys.stderr.write("done\n")
sys.stderr.flush()
"""


def _imports() -> list[tuple[float, str]]:
    """The largest cumulative imports of ``import cosim.app.cli`` [s], from ``-X importtime``."""
    err = subprocess.run([sys.executable, "-X", "importtime", "-c", "import cosim.app.cli"],
                         capture_output=True, text=True, check=True).stderr  # fmt: skip
    rows = []
    for line in err.splitlines():
        parts = line.split("|")
        if len(parts) == 3 and parts[1].strip().isdigit():
            rows.append((int(parts[1]) / 1e6, parts[2].rstrip()))
    return sorted(rows, reverse=True)[:12]


def _teardown(directory: Path) -> float:
    """Seconds from the end of a run (its summary written) to the interpreter's exit, when let run."""
    process = subprocess.Popen([sys.executable, "-c", _TEARDOWN, str(directory)], stderr=subprocess.PIPE,
                               stdout=subprocess.DEVNULL, text=True)  # fmt: skip
    for line in process.stderr:
        if line.strip() == "done":
            break
    done = time.perf_counter()
    process.wait()
    return time.perf_counter() - done


def main() -> None:
    """Warm the caches, then measure and print each part."""
    print(f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")
    with tempfile.TemporaryDirectory() as tmp:
        warm = Path(tmp) / "warm"
        subprocess.run([sys.executable, "-m", "cosim.app.cli", "run", "--quiet", "-o", str(warm)],
                       check=True, capture_output=True)  # fmt: skip
        stages = json.loads(subprocess.run([sys.executable, "-c", _STAGES], capture_output=True, text=True,
                                           check=True).stdout.strip().splitlines()[-1])  # fmt: skip
        run = Path(tmp) / "run"
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "cosim.app.cli", "run", "--quiet", "-o", str(run)],
                       check=True, capture_output=True)  # fmt: skip
        wall = time.perf_counter() - start
        timing = json.loads((run / "summary.json").read_text())["timing_s"]
        teardown = _teardown(Path(tmp) / "teardown")
    for name, seconds in stages.items():
        print(f"{name:32s}{seconds:6.2f} s")
    print("largest imports within `import cosim.app.cli` (cumulative):")
    for seconds, name in _imports():
        print(f"  {name:40s}{seconds:6.2f} s")
    rest = wall - timing["flight"] - timing["report"]
    print(f"cosim run: wall {wall:.2f} s, flight {timing['flight']:.2f} s, report {timing['report']:.2f} s "
          f"(matplotlib's import in it), the rest {rest:.2f} s")  # fmt: skip
    print(f"interpreter teardown after a run, when let run: {teardown:.2f} s (cosim run skips it)")


if __name__ == "__main__":
    main()
