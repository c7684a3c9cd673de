"""Output folders owned by one job (issue 24): a lock, no links followed, paths checked, one sweep each.

Every refusal is exit code 2 with one line naming the folder, the link or the key, before any
work: nothing is written outside the output folder, and what was in it is left as it was.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from refusals import EQ_SWEEP, refused, write_file
from sweep_texts import PLAN_SWEEP

from cosim.app import cli
from cosim.app.output import FolderLock

PRESCRIBED = ["--set", "simulation.host=prescribed", "--quiet"]


def _tree(folder: Path) -> dict[str, bytes]:
    return {str(p): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file() and not p.is_symlink()}


# --------------------------------------------------------------------------- one job per folder
def test_a_run_into_a_folder_another_job_writes_isrefused(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    lock = FolderLock(out, "run")
    try:
        line = refused(["run", "-o", str(out), *PRESCRIBED], capsys)
    finally:
        lock.release()
    assert "another run" in line and f"pid {os.getpid()}" in line
    assert sorted(p.name for p in out.iterdir()) == ["cosim.lock"]  # nothing else written


def test_two_concurrent_runs_into_one_folder_the_second_is_refused_the_first_untouched(tmp_path, capsys):
    out = tmp_path / "out"
    first = subprocess.Popen(
        [sys.executable, "-m", "cosim.app.cli", "run", "-o", str(out), *PRESCRIBED,
         "--set", "simulation.duration_s=3000"],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while not ((out / "timeseries.csv").exists() and len((out / "timeseries.csv").read_text()) > 2000):
            assert first.poll() is None and time.monotonic() < deadline, first.stderr.read()
            time.sleep(0.1)
        line = refused(["run", "-o", str(out), *PRESCRIBED, "--set", "simulation.duration_s=5"], capsys)
        assert f"another run (pid {first.pid})" in line
        assert not (out / "summary.json").exists()  # the second wrote nothing of its own
    finally:
        first.send_signal(signal.SIGTERM)
        first.communicate(timeout=60)
    assert first.returncode == 130
    header, *rows = (out / "timeseries.csv").read_text().splitlines()
    assert all(row.count(",") == header.count(",") for row in rows)  # no torn rows


# --------------------------------------------------------------------------- links
@pytest.mark.parametrize(
    ("command", "where"),
    [("run", "top"), ("plan", "top"), ("equilibrium", "top"), ("sweep", "top"), ("sweep", "nested")],
)
def test_a_link_inside_the_output_folder_is_refused_and_its_target_untouched(
    tmp_path, capsys, command, where
):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    out = tmp_path / "out"
    folder = out / "cases" / "c000000000000" if where == "nested" else out
    folder.mkdir(parents=True)
    link = folder / ("summary.json" if command != "plan" else "plan.json")
    link.symlink_to(victim)
    args = {
        "run": ["run", *PRESCRIBED], "plan": ["plan", "paper_circle"], "equilibrium": ["equilibrium"],
        "sweep": ["sweep", str(write_file(tmp_path / "s.toml", EQ_SWEEP)), "--quiet"],
    }[command]  # fmt: skip
    line = refused([*args, "-o", str(out)], capsys)
    assert str(link) in line and "symbolic link" in line
    assert victim.read_text() == "precious\n" and link.is_symlink()


def test_a_link_below_the_folders_a_run_writes_is_left_alone(tmp_path, capsys):
    """A run writes into its folder only: a link in a sub-folder is not written through, not refused."""
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    (tmp_path / "out" / "old").mkdir(parents=True)
    (tmp_path / "out" / "old" / "summary.json").symlink_to(victim)
    args = ["run", *PRESCRIBED, "--set", "simulation.duration_s=2", "-o", str(tmp_path / "out")]
    assert cli.main(args) == 0
    assert victim.read_text() == "precious\n"


# --------------------------------------------------------------------------- path lengths
def _deep(root: Path, length: int) -> Path:
    """A path under `root` of about `length` bytes, in components of 200 characters."""
    path = root
    while len(str(path)) < length - 201:
        path = path / ("d" * 200)
    return path / ("e" * max(1, length - len(str(path)) - 1))


@pytest.mark.parametrize("command", ["run", "plan", "equilibrium"])
def test_an_output_path_too_long_for_its_files_is_refused_before_any_work(tmp_path, capsys, command):
    out = _deep(tmp_path, 4096 - 40)  # the folder fits; its files (up to 80 characters) do not
    args = {"run": ["run", *PRESCRIBED], "plan": ["plan", "paper_circle"]}.get(command, [command])
    line = refused([*args, "-o", str(out)], capsys)
    assert "too long" in line
    assert not any(tmp_path.iterdir())  # not even the folder was made


def test_a_sweep_whose_case_files_would_not_fit_is_refused_before_any_case(tmp_path, capsys):
    sweep = write_file(tmp_path / "s.toml", EQ_SWEEP)
    out = _deep(tmp_path / "o", 4096 - 90)  # the sweep's own files fit, cases/<id>/<file> does not
    line = refused(["sweep", str(sweep), "-o", str(out), "--quiet"], capsys)
    assert "too long" in line and "cases" in line
    assert not (tmp_path / "o").exists()


def test_a_name_longer_than_the_file_system_takes_isrefused(tmp_path, capsys):
    line = refused(["equilibrium", "-o", str(tmp_path / ("n" * 300))], capsys)
    assert "longer than" in line


# --------------------------------------------------------------------------- the cache folder
@pytest.mark.parametrize("command", ["run", "wind-orbit-plan", "plan-sweep"])
def test_a_cache_folder_that_is_a_file_is_found_before_any_work(tmp_path, monkeypatch, capsys, command):
    blocker = tmp_path / "cache"
    blocker.write_text("")
    monkeypatch.setenv("COSIM_CACHE_DIR", str(blocker))
    args = {
        "run": ["run", *PRESCRIBED], "wind-orbit-plan": ["plan", "wind_compensated_orbit"],
        "plan-sweep": ["sweep", str(write_file(tmp_path / "s.toml", PLAN_SWEEP)), "--quiet"],
    }[command]  # fmt: skip
    line = refused([*args, "-o", str(tmp_path / "out")], capsys)
    assert "COSIM_CACHE_DIR" in line and str(blocker) in line
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").glob("*.csv"))


# --------------------------------------------------------------------------- one sweep per folder
def test_a_folder_belongs_to_the_sweep_that_made_it(tmp_path, capsys):
    mine = write_file(tmp_path / "mine.toml", EQ_SWEEP)
    other = write_file(tmp_path / "other.toml", EQ_SWEEP.replace("[32.0]", "[30.0]"))
    out = tmp_path / "out"
    assert cli.main(["sweep", str(mine), "-o", str(out), "--quiet", "--workers", "1"]) == 0
    capsys.readouterr()
    before = _tree(out)
    for extra in ([], ["--retry-failed"]):
        line = refused(["sweep", str(other), "-o", str(out), "--quiet", *extra], capsys)
        assert "another sweep" in line and "mine.toml" in line
    assert _tree(out) == before
    # its own sweep goes on (nothing to compute), and a folder whose results are not claimed is refused
    assert cli.main(["sweep", str(mine), "-o", str(out), "--quiet"]) == 0
    capsys.readouterr()
    (out / "sweep.json").unlink()
    line = refused(["sweep", str(mine), "-o", str(out), "--quiet"], capsys)
    assert "results.csv" in line


def test_an_equilibrium_into_a_folder_another_job_writes_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    lock = FolderLock(out, "run")
    try:
        line = refused(["equilibrium", "-o", str(out)], capsys)
    finally:
        lock.release()
    assert "another run" in line and f"pid {os.getpid()}" in line
    assert sorted(p.name for p in out.iterdir()) == ["cosim.lock"]  # nothing else written
