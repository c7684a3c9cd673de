"""Faults (issue 11): what was computed is kept when a run or a sweep is interrupted or killed.

Ctrl-C and SIGKILL during a run, a killed sweep worker, a killed sweep, two sweeps into one
folder, failing sweep cases and their retry, and the streamed run record that a killed run
leaves. Subprocesses run small scenarios (prescribed host, short plans) to stay short.
"""

from __future__ import annotations

import csv
import glob
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from sweep_texts import PLAN_SWEEP

from cosim.app import cli
from cosim.app.sweep_job import load_sweep
from cosim.coupling.runlog import RunLog


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def test_streamed_run_record_is_the_file_written_at_the_end(tmp_path):
    log = RunLog(links=2, capacity=4)
    log.stream_to(tmp_path / "a.csv", tmp_path / "a_shapes.csv")
    rng = np.random.default_rng(1)
    for k in range(9):
        row = log.next_row()
        row[:] = rng.normal(size=row.size)
        row[0] = 0.1 * k
        if k % 3 == 0:
            log.add_shape(row[0], rng.normal(size=3), rng.normal(size=(2, 3)))
    log.close()
    log.write_timeseries(tmp_path / "b.csv")
    log.write_shapes(tmp_path / "b_shapes.csv")
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()
    assert (tmp_path / "a_shapes.csv").read_bytes() == (tmp_path / "b_shapes.csv").read_bytes()


# --------------------------------------------------------------------------- sweeps
def _rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def test_sweep_rows_sorted_paths_absolute_failures_exit_1_and_retry(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    body = ('name = "eq"\nscenario = "paper_circle.toml"\nmode = "equilibrium"\n'
            '[options]\ndrogue_radius_m = 10.0\n'
            '[grid]\n"path.period_s" = [34.0, 30.0, 32.0]\n"cable.length_m" = [2250.0, -1.0]\n')  # fmt: skip
    sweep = _write(tmp_path / "eq.toml", body)
    specs = load_sweep(sweep).specs(Path("relative"))
    assert all(Path(s.scenario).is_absolute() and Path(s.output).is_absolute() for s in specs)
    assert cli.main(["sweep", "eq.toml", "-o", "out", "--workers", "2", "--quiet"]) == 0  # 3 ok, 3 invalid
    rows = _rows(tmp_path / "out" / "results.csv")
    assert [r["case_id"] for r in rows] == [s.case_id for s in specs]  # in case order
    invalid = [r["case_id"] for r in rows if r["status"] == "invalid"]
    assert len(invalid) == 3
    # a rerun skips the invalid cases (no worker is started); --retry-failed computes them again,
    # without a second row
    assert cli.main(["sweep", "eq.toml", "-o", "out", "--quiet"]) == 0
    assert cli.main(["sweep", "eq.toml", "-o", "out", "--quiet", "--retry-failed", "--workers", "1"]) == 0
    rows = _rows(tmp_path / "out" / "results.csv")
    assert [r["case_id"] for r in rows] == [s.case_id for s in specs]
    for cid in invalid:
        assert len((tmp_path / "out" / "cases" / cid / "attempts.log").read_text().splitlines()) == 2
    # --set applies to every case and the base scenario is checked first
    assert cli.main(["sweep", "eq.toml", "-o", "bad", "--quiet", "--set", "drogue.mass_kg=-1"]) == 2
    # a sweep whose every case fails exits 1
    all_bad = _write(tmp_path / "bad.toml", body.replace("2250.0, -1.0", "-2.0, -1.0"))
    assert cli.main(["sweep", str(all_bad), "-o", "bad", "--quiet", "--workers", "1"]) == 1
    capsys.readouterr()


def _cli(*args: str, **kwargs) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "cosim.app.cli", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL), **kwargs,
    )  # fmt: skip


def _wait_for(condition, timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.05)


def _data_rows(path: Path) -> int:
    return sum(1 for _ in open(path)) - 1 if path.exists() else 0


RUN = ["run", "--set", "simulation.host=prescribed", "--set", "simulation.duration_s=3000", "--quiet"]


def test_ctrl_c_stops_a_run_with_status_interrupted_and_keeps_its_rows(tmp_path):
    proc = _cli(*RUN, "-o", str(tmp_path), "--json")
    series = tmp_path / "timeseries.csv"
    _wait_for(lambda: _data_rows(series) > 20)
    seen = _data_rows(series)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    def refuse(name):
        raise ValueError(f"not strict JSON: {name}")

    summary = json.loads((tmp_path / "summary.json").read_text(), parse_constant=refuse)
    assert summary["status"] == "interrupted"
    assert json.loads(out, parse_constant=refuse)["status"] == "interrupted"
    rows = _data_rows(series)
    assert rows >= seen
    t = np.loadtxt(series, delimiter=",", skiprows=1, usecols=0)
    assert t.size == rows and 0 < t[-1] < 3000.0 and np.all(np.diff(t) > 0)


def test_a_killed_run_leaves_its_rows_so_far(tmp_path):
    proc = _cli(*RUN, "-o", str(tmp_path))
    series = tmp_path / "timeseries.csv"
    _wait_for(lambda: _data_rows(series) > 20)
    proc.kill()
    proc.communicate(timeout=30)
    t = np.loadtxt(series, delimiter=",", skiprows=1, usecols=0, ndmin=1)
    assert t.size >= 20 and np.all(np.diff(t) > 0)


def _first_worker_pid(out: Path) -> int:
    _wait_for(lambda: glob.glob(str(out / "cases" / "*" / "attempts.log")))
    log = glob.glob(str(out / "cases" / "*" / "attempts.log"))[0]
    _wait_for(lambda: "pid=" in Path(log).read_text())
    return int(Path(log).read_text().split("pid=")[1].split()[0])


def test_a_killed_worker_loses_only_its_case_and_a_second_sweep_is_refused(tmp_path, capsys):
    sweep = _write(tmp_path / "s.toml", PLAN_SWEEP)
    out = tmp_path / "out"
    proc = _cli("sweep", str(sweep), "-o", str(out), "--workers", "2")
    worker = _first_worker_pid(out)
    # the folder is the first sweep's while it runs
    assert cli.main(["sweep", str(sweep), "-o", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "another sweep" in err and f"pid {proc.pid}" in err and len(err.strip().splitlines()) == 1
    os.kill(worker, signal.SIGKILL)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert "died" in err and "starting it again" in err
    rows = _rows(out / "results.csv")
    assert len(rows) == 3 and len({r["case_id"] for r in rows}) == 3
    assert all(r["status"] in ("ok", "infeasible") for r in rows)
    logs = glob.glob(str(out / "cases/*/attempts.log"))
    attempts = sorted(len(Path(p).read_text().splitlines()) for p in logs)
    assert attempts == [1, 1, 2]


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state != "Z"


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads the process tree from /proc")
def test_workers_die_with_a_killed_sweep(tmp_path):
    sweep = _write(tmp_path / "s.toml", PLAN_SWEEP)
    out = tmp_path / "out"
    proc = _cli("sweep", str(sweep), "-o", str(out), "--workers", "2")
    worker = _first_worker_pid(out)
    children = [int(c) for c in Path(f"/proc/{proc.pid}/task/{proc.pid}/children").read_text().split()]
    assert worker in children
    proc.kill()
    proc.communicate(timeout=30)
    _wait_for(lambda: not any(_alive(c) for c in children), timeout_s=10.0)
