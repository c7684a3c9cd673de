"""An internal failure shows its real cause (issue 24, item 8): one line, the traceback on request.

The flight is replaced by a stand-in that fails the way a bug would, after closing the run's log
itself (as the loop's own clean-up does): the run log is closed once, ``summary.json`` says
``error`` with the cause, and the CLI prints that cause, not "I/O operation on closed file.".
"""

from __future__ import annotations

import json

import pytest

from cosim.app import cli, run_job

CAUSE = "the tow hook sheared at t = 3 s"


@pytest.fixture
def failing_flight(monkeypatch):
    def fly(plan, setup, *, log=None, **kwargs):
        log.close()  # the loop's own clean-up, before the failure reaches run_job's
        raise RuntimeError(CAUSE)

    monkeypatch.setattr(run_job, "fly", fly)


@pytest.mark.parametrize("debug", ["", "0", "1"])
def test_an_internal_failure_prints_its_cause_in_one_line_and_the_traceback_on_request(
    failing_flight, monkeypatch, tmp_path, capsys, debug
):
    monkeypatch.setenv("COSIM_DEBUG", debug)
    code = cli.main(["run", "--set", "simulation.host=prescribed", "--quiet", "-o", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 1
    assert err.strip().splitlines()[-1] == f"cosim: internal error: RuntimeError: {CAUSE}"
    assert "closed file" not in err
    assert ("Traceback" in err) is (debug == "1")
    if debug != "1":
        assert len(err.strip().splitlines()) == 1, err
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "error" and CAUSE in summary["message"]
    assert (tmp_path / "timeseries.csv").read_text().startswith("t_s,")  # the header was kept
