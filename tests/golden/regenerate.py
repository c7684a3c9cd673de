"""Regenerate the golden time series (run by hand, then REVIEW the numbers before committing).

    python tests/golden/regenerate.py

Each golden file is a co-simulation of the paper scenario sampled at 1 s for 64 s. Review what
tests/test_regression.py says about each one before accepting a change.
"""

from __future__ import annotations

from pathlib import Path

from cosim.app.run_job import run_scenario
from cosim.app.scenario import load_scenario
from cosim.coupling.runlog import write_table

HERE = Path(__file__).parent
OVERRIDES = ["simulation.duration_s=64", "simulation.output_dt_s=1.0"]


def main() -> None:
    for host in ("prescribed", "jsbsim"):
        scenario = load_scenario(None, OVERRIDES)
        result, _ = run_scenario(scenario, host=host)
        path = write_table(HERE / f"paper_orbit_{host}.csv", result.log.table())
        print(f"wrote {path}: status {result.status}")


if __name__ == "__main__":
    main()
