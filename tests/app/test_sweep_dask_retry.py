"""A Dask sweep whose worker is lost: the case is started once more, then recorded as an error.

The local backend's retry is tested by killing worker processes (tests/app/test_sweep.py,
tests/app/test_faults.py); here the same rule is checked through the Dask backend, where a lost
worker reaches the sweep as an exception from the case's future (KilledWorker). The cluster runs in
this process, so the case function can be replaced by one that fails the way a lost worker does.
"""

from __future__ import annotations

import csv
import json
import math
from collections import Counter

import distributed
import pytest

from cosim.app import cli, sweep_job

SWEEP = """
name = "dask-retry"
scenario = "paper_circle.toml"
mode = "equilibrium"
[grid]
"towplane.airspeed_m_s" = [33.0, 35.0, 37.0]
"""

#: Calls of the case function, by the airspeed of the case.
CALLS: Counter = Counter()
REAL_RUN_CASE = sweep_job.run_case


def _losing_workers(spec):
    """Lose the worker once for the 33 m/s case and every time for the 37 m/s case."""
    airspeed = float(spec.params["towplane.airspeed_m_s"])
    CALLS[airspeed] += 1
    if airspeed == 37.0 or (airspeed == 33.0 and CALLS[airspeed] == 1):
        raise distributed.scheduler.KilledWorker(f"cosim-case-{spec.case_id}", "tcp://127.0.0.1:0")
    return REAL_RUN_CASE(spec)


@pytest.fixture()
def dask_sweep(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sweep_job, "run_case", _losing_workers)
    CALLS.clear()
    path = tmp_path / "sweep.toml"
    path.write_text(SWEEP)
    out = tmp_path / "out"
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, protocol="tcp://", host="127.0.0.1",
        dashboard_address=None,
    ) as cluster:  # fmt: skip
        code = cli.main(["sweep", str(path), "-o", str(out), "--scheduler", cluster.scheduler_address,
                         "--json", "--quiet"])  # fmt: skip
    payload = json.loads(capsys.readouterr().out)
    with open(out / "results.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    return code, payload, rows


def test_a_lost_dask_worker_is_retried_once_and_the_sweep_reports_the_case_it_lost_twice(dask_sweep):
    code, payload, rows = dask_sweep
    # one row per case, none lost and none duplicated
    assert len(rows) == 3
    by_speed = {float(r["towplane.airspeed_m_s"]): r for r in rows}
    assert sorted(by_speed) == [33.0, 35.0, 37.0]
    # lost once: computed on the second start; never lost: computed once; lost twice: an error
    assert CALLS == {33.0: 2, 35.0: 1, 37.0: 2}
    assert by_speed[33.0]["status"] == "ok" and by_speed[35.0]["status"] == "ok"
    assert by_speed[37.0]["status"] == "error" and "KilledWorker" in by_speed[37.0]["error"]
    assert "(twice)" in by_speed[37.0]["error"]
    # the retried case is a real answer: the scenario's 178.25 m orbit flown at 33 m/s turns in
    # 2 pi R / V, and on the same circle the faster orbit pulls the drogue closer to the axis
    retried = by_speed[33.0]
    assert float(retried["period_s"]) == pytest.approx(2 * math.pi * 178.25 / 33.0, rel=1e-6)
    assert float(retried["drogue_radius_m"]) > float(by_speed[35.0]["drogue_radius_m"])
    # a sweep with an error exits 1 and counts it
    assert code == 1
    assert payload["status"]["ok"] == 2 and payload["status"]["error"] == 1
