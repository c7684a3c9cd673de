"""Signals at any moment (issue 24, item 4): a second signal during the first one's clean-up still
leaves ``summary.json``; a long wind-orbit optimisation stops within a CPU-second of Ctrl-C.

Each test starts the ``cosim`` command in a subprocess (signals are the command's, not a Python
caller's) and signals it once it is at work.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from cosim.planning.wind_orbit_cache import entry_path as wind_orbit_entry_path


def _cosim(*args: str, **kwargs) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "cosim.app.cli", *args], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
        text=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL), **kwargs,
    )  # fmt: skip


def _wait_for(condition, process: subprocess.Popen, timeout_s: float = 120.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert process.poll() is None, process.stderr.read()
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.05)


def test_a_second_sigterm_during_the_clean_up_still_leaves_the_summary(tmp_path):
    out = tmp_path / "out"
    run = _cosim("run", "--set", "simulation.host=prescribed", "--set", "simulation.duration_s=3000",
                 "--quiet", "-o", str(out))  # fmt: skip
    series = out / "timeseries.csv"
    _wait_for(lambda: series.exists() and series.stat().st_size > 20_000, run)
    run.send_signal(signal.SIGTERM)
    time.sleep(0.3)  # the first one's clean-up (metrics, figures, summary) takes longer than this
    run.send_signal(signal.SIGTERM)
    _, err = run.communicate(timeout=120)
    assert run.returncode == 130, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    header, *rows = series.read_text().splitlines()
    assert rows and all(row.count(",") == header.count(",") for row in rows)  # every row whole


def _cpu_seconds(pid: int) -> float:
    """The process's CPU time so far (user + system) [s], from /proc (Linux)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def test_a_long_optimisation_stops_within_a_second_of_ctrl_c(tmp_path):
    """The bound is on the CPU time the command spends after Ctrl-C (its clean-up included), so that
    it holds on a loaded machine too; its wall time is checked against a looser bound."""
    plan = _cosim("plan", "wind_compensated_orbit", "-o", str(tmp_path / "out"),
                  env={**os.environ, "COSIM_CACHE_DIR": str(tmp_path / "cache")})  # fmt: skip
    for line in plan.stderr:
        if "optimising" in line:
            break
    time.sleep(2.0)  # well inside the optimiser's Jacobian batches
    assert plan.poll() is None
    start = time.monotonic()
    cpu_before = _cpu_seconds(plan.pid)
    plan.send_signal(signal.SIGINT)
    err = plan.stderr.read()  # to the end: the command has closed its stderr, exiting
    _, status, usage = os.wait4(plan.pid, 0)
    elapsed = time.monotonic() - start
    cpu_after = usage.ru_utime + usage.ru_stime - cpu_before
    assert os.waitstatus_to_exitcode(status) == 130, err
    assert cpu_after < 1.0, f"{cpu_after:.2f} CPU-s after Ctrl-C"
    assert elapsed < 10.0, f"stopped {elapsed:.2f} s after Ctrl-C"
    # no half-made optimum cached (the orbit's equilibria, found before the optimiser started, are)
    optimum_folder = wind_orbit_entry_path("0" * 64).parent.name
    cached = [p.parent.name for p in Path(tmp_path / "cache").rglob("*.json")]
    assert optimum_folder not in cached, cached
