"""A refused autopilot design stops `cosim run` with one line and exit code 1 (issue 18)."""

from __future__ import annotations

from cosim.app import cli
from cosim.coupling import build
from cosim.flight.design_verdict import DesignVerdict


def test_a_refused_design_stops_the_run_with_one_line(monkeypatch, tmp_path, capsys):
    def refuse(*args, **kwargs):
        DesignVerdict(closed_loop_max_real_s=0.117, open_loop_max_real_s=2.156).require()

    monkeypatch.setattr(build, "design_gains_at", refuse)
    code = cli.main(["run", "paper_circle",
                     "-o", str(tmp_path / "out"), "--quiet", "--set", "simulation.duration_s=2"])
    err = capsys.readouterr().err
    assert code == 1
    lines = [line for line in err.splitlines() if line.startswith("cosim:")]
    assert lines == [
        "cosim: autopilot design refused: its closed loop is unstable (pole at +0.117 /s) and its open-loop "
        "model has a pole at +2.16 /s, faster than any physical mode (bound +0.2 /s)"
    ]
    assert "Traceback" not in err
