"""Parameter sweeps (cosim.app.sweep_job): worker-count independence, resume after a kill, failing cases,
and a Dask cluster through ``--scheduler``. All cases run the real equilibrium job."""

from __future__ import annotations

import csv
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import distributed
import pytest

from cosim.app import cli
from cosim.app.sweep_job import load_sweep, sweep_job

METRICS = ("drogue_radius_m", "towplane_radius_m", "top_tension_N", "bank_deg")

SWEEP = """
name = "test"
scenario = "paper_circle.toml"
mode = "equilibrium"
orbit_at_bank_limit = true
[grid]
"towplane.max_bank_deg" = [30.0, 35.0]
"towplane.airspeed_m_s" = [33.0, 35.0]
[[cases]]
"cable.length_m" = 2250.0
[[cases]]
"cable.length_m" = -100.0
"""


def read_rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def attempts(out: Path, case_id: str) -> int:
    log = out / "cases" / case_id / "attempts.log"
    return len(log.read_text().splitlines()) if log.exists() else 0


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("sweep") / "sweep.toml"
    path.write_text(SWEEP)
    return path


@pytest.fixture(scope="module")
def one_worker(sweep_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("one")
    result = sweep_job(sweep_file, output=out, workers=1, progress=False)
    return out, result


def by_case(rows):
    return {r["case_id"]: r for r in rows}


def test_sweep_file_expands_cases_and_ids_are_stable(sweep_file):
    sweep = load_sweep(sweep_file)
    assert len(sweep.cases) == 8  # 2 explicit cases x 2 x 2 grid points
    a = [s.case_id for s in sweep.specs(Path("x"))]
    b = [s.case_id for s in load_sweep(sweep_file).specs(Path("y"))]
    assert a == b and len(set(a)) == 8


def test_failing_case_is_recorded_and_the_others_finish(one_worker):
    out, result = one_worker
    rows = read_rows(out / "results.csv")
    assert len(rows) == 8
    bad = [r for r in rows if float(r["cable.length_m"]) < 0]
    good = [r for r in rows if float(r["cable.length_m"]) > 0]
    assert len(bad) == 4 and all(r["status"] == "invalid" and "cable.length_m" in r["error"] for r in bad)
    assert len(good) == 4 and all(r["status"] == "ok" and r["error"] == "" for r in good)
    assert result.exit_code == 0 and result.payload["status"]["invalid"] == 4
    for r in good:
        # the towplane flies its orbit at the bank limit: tan(bank) = V^2 / (g R)
        v, radius = float(r["towplane.airspeed_m_s"]), float(r["towplane_radius_m"])
        assert math.degrees(math.atan(v**2 / (9.81 * radius))) == pytest.approx(
            float(r["towplane.max_bank_deg"]), abs=1e-6
        )
    # a tighter orbit at the same speed swings the drogue on a smaller circle
    radius = {
        (r["towplane.max_bank_deg"], r["towplane.airspeed_m_s"]): float(r["drogue_radius_m"]) for r in good
    }
    assert radius[("35.0", "33.0")] < radius[("30.0", "33.0")]
    assert radius[("35.0", "35.0")] < radius[("30.0", "35.0")]
    # 35 m/s at 35 deg is the paper's orbit (R_t = 178 m): drogue circle of about 10 m
    # (docs/architecture.md section 7; the 20-link lumped value, within 0.2 m).
    assert radius[("35.0", "35.0")] == pytest.approx(10.0, abs=0.2)
    assert (out / "sweep_drogue_radius_m.png").exists()


def test_same_results_with_two_workers(one_worker, sweep_file, tmp_path):
    out1, _ = one_worker
    result = sweep_job(sweep_file, output=tmp_path, workers=2, progress=False)
    assert result.payload["computed"] == 8
    rows1, rows2 = by_case(read_rows(out1 / "results.csv")), by_case(read_rows(tmp_path / "results.csv"))
    assert rows1.keys() == rows2.keys()
    for cid, r1 in rows1.items():
        r2 = rows2[cid]
        assert r1["status"] == r2["status"]
        for m in METRICS:
            if r1["status"] == "ok":
                assert float(r2[m]) == pytest.approx(float(r1[m]), rel=1e-12, abs=0), (cid, m)
            else:
                assert r1[m] == r2[m] == ""


def test_interrupted_sweep_resumes_without_recomputing(tmp_path):
    sweep = tmp_path / "resume.toml"
    sweep.write_text(
        'name = "resume"\nscenario = "paper_circle.toml"\nmode = "equilibrium"\n'
        '[grid]\n"towplane.orbit_radius_m" = [160.0, 175.0, 190.0, 205.0, 220.0]\n'
    )
    out = tmp_path / "out"
    table = out / "results.csv"
    proc = subprocess.Popen(
        [sys.executable, "-m", "cosim.app.cli", "sweep", str(sweep), "-o", str(out), "--workers", "1"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if table.exists() and len(read_rows(table)) >= 2:
                break
            time.sleep(0.02)
        assert proc.poll() is None, "the sweep finished before it could be interrupted"
        os.killpg(proc.pid, signal.SIGKILL)  # the CLI and its worker process
    finally:
        proc.wait(timeout=30)
    first = by_case(read_rows(table))
    assert 2 <= len(first) < 5
    result = sweep_job(sweep, output=out, workers=1, progress=False)
    assert result.payload["skipped"] == len(first)
    assert result.payload["computed"] == 5 - len(first)
    final = by_case(read_rows(table))
    assert len(final) == 5 and len(read_rows(table)) == 5
    assert all(r["status"] == "ok" for r in final.values())
    for cid, row in first.items():
        assert attempts(out, cid) == 1, cid  # not computed again
        assert final[cid] == row
    # every case was computed exactly once, except perhaps the one killed mid-computation
    counts = sorted(attempts(out, cid) for cid in final)
    assert counts[:-1] == [1] * 4 and counts[-1] in (1, 2)


def test_sweep_on_a_dask_cluster_through_the_cli(one_worker, sweep_file, tmp_path, capsys):
    out1, _ = one_worker
    with distributed.LocalCluster(
        n_workers=1,
        threads_per_worker=2,
        processes=False,
        protocol="tcp://",
        host="127.0.0.1",
        dashboard_address=None,
    ) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://127.0.0.1:")
        code = cli.main(["sweep", str(sweep_file), "-o", str(tmp_path), "--scheduler", address, "--json"])
    assert code == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["computed"] == 8 and payload["status"]["ok"] == 4 and payload["status"]["invalid"] == 4
    rows1, rows2 = by_case(read_rows(out1 / "results.csv")), by_case(read_rows(tmp_path / "results.csv"))
    for cid, r1 in rows1.items():
        assert rows2[cid]["status"] == r1["status"]
        if r1["status"] == "ok":
            r_d = float(r1["drogue_radius_m"])
            assert float(rows2[cid]["drogue_radius_m"]) == pytest.approx(r_d, rel=1e-12)


def test_bad_sweep_files_are_input_errors(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('scenario = "paper_circle.toml"\nmode = "fly"\n')
    assert cli.main(["sweep", str(bad)]) == 2
    assert "mode must be one of" in capsys.readouterr().err
    bad.write_text('scenario = "paper_circle.toml"\n[grid]\n"towplane.airspeed_m_s" = 35.0\n')
    assert cli.main(["sweep", str(bad)]) == 2
    assert "non-empty list" in capsys.readouterr().err
    assert cli.main(["sweep", str(tmp_path / "missing.toml")]) == 2


def test_orbit_bank_fraction_and_plan_feasibility_column(tmp_path):
    from cosim.app.sweep_job import case_metrics
    from cosim.errors import InputError

    base = 'scenario = "paper_circle.toml"\nmode = "run"\n[grid]\n"towplane.max_bank_deg" = [30.0]\n'
    path = tmp_path / "s.toml"
    path.write_text('orbit_bank_fraction = 0.8\n' + base)
    spec = load_sweep(path).specs(tmp_path)[0]
    assert spec.orbit_bank_fraction == 0.8
    path.write_text("orbit_at_bank_limit = true\n" + base)
    other = load_sweep(path).specs(tmp_path)[0]
    assert other.orbit_bank_fraction == 1.0 and other.case_id != spec.case_id
    path.write_text("orbit_bank_fraction = 1.5\n" + base)
    with pytest.raises(InputError, match="orbit_bank_fraction"):
        load_sweep(path)
    # plan.json reports feasibility as its status; nested inverse facts must not shadow it
    payload = {"status": "infeasible", "inverse": {"feasible": True}, "max_bank_deg": 61.0}
    metrics = case_metrics("plan", payload, ["feasible", "max_bank_deg"])
    assert metrics == {"feasible": False, "max_bank_deg": 61.0}


def test_a_refused_orbit_is_infeasible_and_a_stopped_flight_is_a_failure(tmp_path, monkeypatch):
    """An orbit refused before flying (no orbit within the limits) is an answer; a stopped flight is not."""
    from cosim.app import sweep_job as job
    from cosim.app.output import JobResult
    from cosim.app.scenario import resolve_scenario_path
    from cosim.app.sweep_definition import CaseSpec
    from cosim.errors import InfeasibleError

    spec = CaseSpec("c1", str(resolve_scenario_path("wind_plain_orbit")), "run", (), {}, {}, None,
                    ("feasible",), str(tmp_path / "c1"))  # fmt: skip

    def refused(*args, **kwargs):
        raise InfeasibleError("s.toml: no orbit within the limits at 29 m/s: airspeed_min_m_s is exceeded")

    monkeypatch.setattr(job, "_run_job", refused)
    row = job.run_case(spec)
    assert row["status"] == "infeasible" and "airspeed_min_m_s" in row["error"]
    stalled = JobResult({"status": "stalled", "message": "angle of attack 16.7 deg"}, "", 1)
    monkeypatch.setattr(job, "_run_job", lambda *args, **kwargs: stalled)
    row = job.run_case(spec)
    assert row["status"] == "stopped" and "16.7" in row["error"]
    assert "stopped" in job.FAILED  # --retry-failed flies it again; the sweep exits 1


def test_an_infeasible_plan_names_the_limits_it_violates(tmp_path, monkeypatch):
    """A plan answered infeasible (a wind orbit's optimum outside its limits) says which limits in the row."""
    from cosim.app import sweep_job as job
    from cosim.app.output import JobResult
    from cosim.app.scenario import resolve_scenario_path
    from cosim.app.sweep_definition import CaseSpec

    spec = CaseSpec("c1", str(resolve_scenario_path("wind_compensated_orbit")), "plan", (), {}, {}, None,
                    ("feasible", "excursion_m"), str(tmp_path / "c1"))  # fmt: skip
    wind_orbit = {"status": "infeasible", "feasible": False, "excursion_m": 226.9, "limits": {
        "bank_deg": {"ok": False}, "load_factor": {"ok": True}, "climb_rate_m_s": {"ok": False}}}
    monkeypatch.setattr(job, "_run_job", lambda *args, **kwargs: JobResult(wind_orbit, "", 0))
    row = job.run_case(spec)
    assert row["status"] == "infeasible" and row["error"] == "violated: bank_deg, climb_rate_m_s"
    flatness = {"status": "infeasible", "violated_limits": ["airspeed_max_m_s"]}
    monkeypatch.setattr(job, "_run_job", lambda *args, **kwargs: JobResult(flatness, "", 0))
    assert job.run_case(spec)["error"] == "violated: airspeed_max_m_s"
    feasible = {"status": "feasible", "feasible": True, "limits": {"bank_deg": {"ok": True}}}
    monkeypatch.setattr(job, "_run_job", lambda *args, **kwargs: JobResult(feasible, "", 0))
    row = job.run_case(spec)
    assert row["status"] == "ok" and row["error"] == ""
