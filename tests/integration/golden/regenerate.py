"""Regenerate the golden time series (run by hand, then REVIEW the numbers before committing).

    python tests/integration/golden/regenerate.py

Each golden file is a co-simulation of the paper scenario sampled at 1 s for 64 s. Review what
tests/integration/test_golden_orbits.py says about each one before accepting a change.

A run that did not complete (status other than ``completed``: slack cable, NaN, stall, ground,
saturation) is refused: nothing is written, the reason is printed on stderr and the exit code is 1.
Both runs are made before either file is written, so a refused run leaves both goldens as they were.
"""

from __future__ import annotations

import sys
from pathlib import Path

from cosim.app.run_job import run_scenario
from cosim.app.scenario import load_scenario
from cosim.coupling.runlog import write_table
from cosim.coupling.status import RunStatus

HERE = Path(__file__).parent
OVERRIDES = ["simulation.duration_s=64", "simulation.output_dt_s=1.0"]
HOSTS = ("prescribed", "jsbsim")


def main() -> int:
    """Run both goldens; write them only if both completed. Returns the exit code."""
    tables = {}
    for host in HOSTS:
        scenario = load_scenario("paper_circle", OVERRIDES)
        result, _ = run_scenario(scenario, host=host)
        if result.status != RunStatus.COMPLETED:
            print(
                f"refused: the {host} run did not complete (status {result.status}: {result.message});"
                " no golden file was written",
                file=sys.stderr,
            )
            return 1
        tables[host] = result.log.table()
    for host, table in tables.items():
        path = write_table(HERE / f"paper_orbit_{host}.csv", table)
        print(f"wrote {path}: status completed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
