"""Bad input (issue 11): what cannot be computed is refused at once, in one line, writing nothing.

Table-driven: every bad input below must give exit code 2 with one line on stderr that names the
key or the cause, within 30 s, with nothing written outside the output folder. Then the inputs at
the edge that are handled: both ends of a transition's equilibrium, a continuum without a drogue,
an orbit beyond the limits flown with a warning, names and values made safe for files and JSON.
The faults during a run or a sweep (Ctrl-C, SIGKILL, a killed worker) are in test_faults.py.
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np
import pytest
from refusals import refused
from sweep_texts import PLAN_SWEEP

from cosim.app import cli
from cosim.app.output import json_ready, safe_name, to_json
from cosim.app.progress import Progress


def _write(path: Path, text: str | bytes) -> Path:
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return path


def _sweep_file(tmp: Path, body: str, name: str = "s.toml") -> str:
    return str(_write(tmp / name, body))


#: The shipped feedback scenario, one key to be set after it.
_FB = ["run", "wind_target_feedback", "--set"]

# (id, command line (a function of the test folder), what the one line must name)
BAD_INPUTS = [
    ("huge-path-radius", lambda t: ["plan", "--set", "path.radius_m=1e7"], "path.radius_m"),
    ("tiny-period", lambda t: ["plan", "--set", "path.period_s=1e-3"], "path.period_s"),
    ("a-billion-links", lambda t: ["equilibrium", "--set", "cable.links=1000000000"], "cable.links"),
    ("links-beyond-int64", lambda t: ["run", "--set", "cable.links=99999999999999999999"], "cable.links"),
    ("astronomic-cable", lambda t: ["plan", "--set", "cable.length_m=1e300"], "cable.length_m"),
    ("hypersonic-wind", lambda t: ["run", "--set", "environment.wind.model=uniform",
                                   "--set", "environment.wind.east_m_s=1e200"], "environment.wind.east_m_s"),
    ("wind-growing-with-height", lambda t: [
        "run", "--set", "environment.wind.model=power_law", "--set", "environment.wind.east_m_s=10",
        "--set", "environment.wind.reference_altitude_m=1", "--set", "environment.wind.exponent=1.9",
    ], "environment.wind"),
    ("plan-grid-too-fine", lambda t: ["plan", "--set", "simulation.plan_dt_s=1e-5"], "simulation.plan_dt_s"),
    ("plan-of-1e8-samples", lambda t: ["plan", "--set", "simulation.duration_s=1e7"], "samples"),
    ("circle-of-a-million-seconds", lambda t: ["plan", "--set", "path.period_s=1e6"], "samples"),
    ("plan-needs-55-GiB", lambda t: ["plan", "--set", "cable.links=1000",
                                     "--set", "simulation.plan_dt_s=0.001"], "memory"),
    ("replay-of-a-stiff-cable", lambda t: ["plan", "--set", "cable.length_m=0.001"], "RK4 steps"),
    ("run-of-a-stiff-cable", lambda t: ["run", "--set", "cable.length_m=0.001"], "RK4 steps"),
    ("run-log-too-big", lambda t: ["run", "--set", "simulation.duration_s=5e6",
                                   "--set", "simulation.output_dt_s=0.01"], "memory"),
    ("duration-1e12", lambda t: ["run", "--set", "simulation.duration_s=1e12"], "simulation.duration_s"),
    ("non-utf8-file", lambda t: ["plan", str(_write(t / "latin1.toml", b'name = "caf\xe9"\n'))], "UTF-8"),
    ("unknown-aircraft", lambda t: ["run", "--set", "towplane.model=nope"], "towplane.model"),
    ("unknown-orbit-rule", lambda t: ["run", "--set", "towplane.orbit=tighest"], "towplane.orbit"),
    ("tightest-drogue-circle", lambda t: ["run", "--set", "towplane.orbit=tightest"], "towplane.orbit"),
    ("tightest-ground-timed", lambda t: ["run", "wind_plain_orbit", "--set", "towplane.orbit=tightest",
                                         "--set", "path.timing=ground"], "towplane.orbit"),
    ("tightest-wind-orbit-switched", lambda t: ["run", "wind_compensated_orbit", "--set",
                                                "towplane.orbit=tightest", "--set", "path.start_s=100"],
     "path.start_s"),
    ("aircraft-path", lambda t: ["run", "--set", "towplane.model=../../etc/x"], "towplane.model"),
    ("scheduler-not-a-url", lambda t: ["sweep", _sweep_file(t, PLAN_SWEEP), "--scheduler", "not a url"],
     "--scheduler"),
    ("output-is-a-file", lambda t: ["plan", "-o", str(_write(t / "out", "x"))], "not a directory"),
    ("output-under-a-file", lambda t: ["run", "-o", str(_write(t / "out", "x") / "sub")], "cannot write"),
    ("dt-1e-9", lambda t: ["run", "--set", "simulation.dt_s=1e-9"], "simulation.dt_s"),
    ("duration-1e-3", lambda t: ["run", "--set", "simulation.duration_s=1e-3"], "simulation.duration_s"),
    ("output-dt-beyond-run", lambda t: ["run", "--set", "simulation.output_dt_s=1e6"],
     "simulation.output_dt_s"),
    ("settle-beyond-run", lambda t: ["run", "--set", "simulation.settle_s=1000"], "simulation.settle_s"),
    ("blend-after-window", lambda t: ["plan", "fig8_band_limited_transition", "--set", "path.start_s=600"],
     "path.start_s"),
    ("drogue-underground", lambda t: ["equilibrium", "--set", "cable.length_m=4000"], "below the ground"),
    ("drogue-radius-1e9", lambda t: ["equilibrium", "--drogue-radius", "1e9"], "--drogue-radius"),
    ("strict-orbit-beyond-limits", lambda t: ["run", "--strict", "--set", "path.radius_m=60"],
     "exceeds the towplane limits"),
    ("strict-plain-orbit-too-tight", lambda t: ["run", "--strict", "--set", "path.kind=orbit",
                                                "--set", "towplane.orbit_radius_m=60"], "bank_deg"),
    ("sweep-bad-option", lambda t: ["sweep", _sweep_file(t, PLAN_SWEEP.replace('mode = "plan"', (
        'mode = "equilibrium"\n[options]\nmodel = "magic"')))], "option model"),
    ("sweep-scenario-is-a-folder", lambda t: ["sweep", _sweep_file(
        t, PLAN_SWEEP.replace('"paper_circle.toml"', f'"{t}"'))], "not a file"),
    ("sweep-bad-set", lambda t: ["sweep", _sweep_file(t, PLAN_SWEEP), "--set", "cable.links=0"],
     "cable.links"),
    ("unknown-option", lambda t: ["plan", "--frobnicate"], "unrecognized arguments"),
    # issue 22: [environment.turbulence] and [planning.wind]
    ("unknown-turbulence-model", lambda t: ["run", "--set", "environment.turbulence.model=karman"],
     "environment.turbulence.model"),
    ("unknown-turbulence-severity", lambda t: ["run", "--set", "environment.turbulence.model=dryden",
                                               "--set", "environment.turbulence.severity=extreme"],
     "environment.turbulence.severity"),
    ("non-integer-seed", lambda t: ["run", "--set", "environment.turbulence.seed=1.5"],
     "environment.turbulence.seed"),
    ("text-seed", lambda t: ["run", "--set", "environment.turbulence.seed=abc"],
     "environment.turbulence.seed"),
    ("negative-seed", lambda t: ["run", "--set", "environment.turbulence.seed=-3"],
     "environment.turbulence.seed"),
    ("negative-sigma", lambda t: ["run", "--set", "environment.turbulence.sigma_m_s=-1"],
     "environment.turbulence.sigma_m_s"),
    ("negative-length-scale", lambda t: ["run", "--set", "environment.turbulence.length_scale_m=-5"],
     "environment.turbulence.length_scale_m"),
    ("unknown-turbulence-key", lambda t: ["run", "--set", "environment.turbulence.intensity=2"],
     "environment.turbulence.intensity"),
    ("unknown-forecast-model", lambda t: ["plan", "--set", "planning.wind.model=breeze"],
     "planning.wind.model"),
    ("hypersonic-forecast", lambda t: ["run", "--set", "planning.wind.model=uniform",
                                       "--set", "planning.wind.east_m_s=1e200"], "planning.wind.east_m_s"),
    # issue 22 item 3: [drogue] target_m (two finite numbers within 10 km; a kind that can place it)
    ("target-one-number", lambda t: ["run", "--set", "drogue.target_m=[50.0]"], "drogue.target_m"),
    ("target-three-numbers", lambda t: ["run", "--set", "drogue.target_m=[1.0, 2.0, 3.0]"],
     "drogue.target_m"),
    ("target-not-a-list", lambda t: ["run", "--set", "drogue.target_m=50"], "drogue.target_m"),
    ("target-text", lambda t: ["run", "--set", 'drogue.target_m=["a", "b"]'], "drogue.target_m"),
    ("target-nan", lambda t: ["run", "--set", "drogue.target_m=[nan, 0.0]"], "drogue.target_m"),
    ("target-infinite", lambda t: ["run", "--set", "drogue.target_m=[0.0, inf]"], "drogue.target_m"),
    ("target-beyond-10-km", lambda t: ["run", "--set", "drogue.target_m=[2e4, 0.0]"], "drogue.target_m"),
    ("target-of-a-transition", lambda t: ["run", "fig8_cosine_transition",
                                          "--set", "drogue.target_m=[5.0, 0.0]"], "drogue.target_m"),
    ("target-of-a-switched-wind-orbit", lambda t: ["run", "fig6_wind_switch",
                                                   "--set", "drogue.target_m=[5.0, 0.0]"], "drogue.target_m"),
    ("target-and-path-center", lambda t: ["run", "--set", "drogue.target_m=[5.0, 0.0]",
                                          "--set", "path.center_m=[1.0, 1.0]"], "drogue.target_m"),
    # issue 22 item 4: [control] drogue_feedback (a target, a sensor that can be sampled, a periodic path)
    ("feedback-without-target",
     lambda t: ["run", "wind_plain_orbit", "--set", "control.drogue_feedback=true"],
     "control.drogue_feedback"),
    ("feedback-negative-noise", lambda t: [*_FB, "control.drogue_noise_m=-1.0"], "control.drogue_noise_m"),
    ("feedback-rate-zero", lambda t: [*_FB, "control.drogue_rate_hz=0"], "control.drogue_rate_hz"),
    ("feedback-rate-negative", lambda t: [*_FB, "control.drogue_rate_hz=-2"], "control.drogue_rate_hz"),
    ("feedback-rate-above-frames", lambda t: [*_FB, "control.drogue_rate_hz=500"], "control.drogue_rate_hz"),
    ("feedback-seed-not-integer", lambda t: [*_FB, "control.drogue_seed=1.5"], "control.drogue_seed"),
    ("feedback-not-a-boolean", lambda t: [*_FB, "control.drogue_feedback=1"], "control.drogue_feedback"),
    ("feedback-gain-above-one", lambda t: [*_FB, "control.feedback_gain=2"], "control.feedback_gain"),
    ("feedback-unknown-key", lambda t: [*_FB, "control.drogue_gain=0.1"], "control.drogue_gain"),
    ("feedback-in-calm-air", lambda t: ["run", "--set", "drogue.target_m=[5.0, 0.0]",
                                        "--set", "control.drogue_feedback=true"], "control.drogue_feedback"),
    ("feedback-of-a-transition", lambda t: ["run", "fig8_cosine_transition",
                                            "--set", "drogue.target_m=[5.0, 0.0]",
                                            "--set", "control.drogue_feedback=true"], "drogue.target_m"),
]  # fmt: skip


@pytest.fixture(scope="module")
def compiled_kernels(tmp_path_factory) -> None:
    """numba's kernels compiled (or loaded from its cache) before the refusals are timed.

    On a cold cache (a fresh clone) the first equilibrium search of a process compiles its
    kernels, tens of seconds that are not the refusal's; without this, the bound below held only
    when another test in the same process happened to have compiled them first.
    """
    assert cli.main(["equilibrium", "paper_circle", "-o", str(tmp_path_factory.mktemp("warm"))]) == 0


@pytest.mark.usefixtures("compiled_kernels")
@pytest.mark.parametrize(("argv", "named"), [pytest.param(a, n, id=i) for i, a, n in BAD_INPUTS])
def test_bad_input_is_refused_at_once_in_one_line(argv, named, tmp_path, monkeypatch, capsys):
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    args = argv(tmp_path)
    if args[0] in ("plan", "run", "equilibrium") and (len(args) == 1 or args[1].startswith("-")):
        args.insert(1, "paper_circle")  # the paper's 20-link case the bounds were set on, not the default
    if "-o" not in args and args[0] != "equilibrium":
        args += ["-o", str(tmp_path / "out")]
    before = sorted(tmp_path.rglob("*"))
    line = refused(args, capsys)  # exit 2, one line, no traceback, within 30 s
    assert named in line
    assert line.count("cosim:") == 1  # not doubled
    after = sorted(p for p in tmp_path.rglob("*") if not str(p).startswith(str(tmp_path / "out")))
    assert after == [p for p in before if not str(p).startswith(str(tmp_path / "out"))] or after == before
    assert not any(work.iterdir())  # nothing written in the current folder


def test_set_errors_name_the_override_and_file_errors_the_file(tmp_path, capsys):
    assert cli.main(["equilibrium", "paper_circle", "--set", "cable.links=0"]) == 2
    assert capsys.readouterr().err.startswith("cosim: error: --set cable.links=0: cable.links")
    bad = _write(tmp_path / "bad.toml", "[cable]\nlinks = 0\n")
    assert cli.main(["equilibrium", str(bad)]) == 2
    assert capsys.readouterr().err.startswith(f"cosim: error: {bad}: cable.links")


def test_version(capsys):
    with pytest.raises(SystemExit) as stop:
        cli.main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == "cosim 0.1.0"


# --------------------------------------------------------------------------- what is handled
def test_equilibrium_of_a_transition_gives_both_ends_and_plot_stays_in_output(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "eq"
    code = cli.main(["equilibrium", "fig8_band_limited_transition", "--plot", "-o", str(out), "--json"])
    payload = json.loads(capsys.readouterr().out)
    assert code == 0
    ends = {s["label"]: s for s in payload["solutions"]}
    assert set(ends) == {"from", "to"}
    # docs/architecture.md section 7: at 35 m/s the 20 m drogue orbit has a period of about 46.7 s,
    # the 10 m one 32.0 s
    assert ends["from"]["drogue_radius_m"] == pytest.approx(20.0)
    assert ends["from"]["period_s"] == pytest.approx(46.7, abs=0.1)
    assert ends["to"]["drogue_radius_m"] == pytest.approx(10.0)
    assert ends["to"]["period_s"] == pytest.approx(32.0, abs=0.1)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["eq"]
    assert (out / "equilibrium.png").exists() and (out / "equilibrium.json").exists()
    # --plot without -o goes into runs/<name>/equilibrium, not the current folder
    assert cli.main(["equilibrium", "paper_circle", "--plot"]) == 0
    capsys.readouterr()
    assert (tmp_path / "runs" / "paper-circle" / "equilibrium" / "equilibrium.png").exists()


def test_equilibrium_json_has_eigenvalues_phase_error_estimate_and_limits(capsys):
    assert cli.main(["equilibrium", "paper_circle", "--drogue-radius", "60", "--json"]) == 0
    captured = capsys.readouterr()
    payload = json.loads(captured.out)
    [row] = payload["solutions"]
    lam = np.array(row["eigenvalues"])
    assert lam.shape == (80, 2)  # 4n eigenvalues of the 20-link chain, [re, im]
    assert row["max_growth_rate_1_s"] == pytest.approx(lam[:, 0].max())
    assert -180.0 < row["drogue_phase_deg"] <= 180.0 and row["drogue_side"] in ("same", "opposite")
    disc = row["discretisation"]
    assert disc["links"] == 20 and disc["refined_links"] == 40
    # first-order Richardson: q_inf = 2 q_2n - q_n, the error of q_n is |q_n - q_inf|
    assert disc["extrapolated_value"] == pytest.approx(2 * disc["refined_value"] - row["towplane_radius_m"])
    assert disc["relative_error_estimate"] > 0.01 and "discretisation error" in captured.err
    # the 60 m drogue circle at 32 s needs a towplane at about 129 m/s banked about 69 degrees
    limits = row["towplane_limits"]
    assert not limits["feasible"] and {"bank_deg", "airspeed_max_m_s"} <= set(limits["violated"])
    assert "exceeds its limits" in captured.err


def test_continuum_without_a_drogue(capsys):
    code = cli.main(["equilibrium", "paper_circle", "--model", "continuum", "--drogue-radius", "10", "--json",
                     "--set", "drogue.mass_kg=0", "--set", "drogue.drag_coefficient=0"])  # fmt: skip
    payload = json.loads(capsys.readouterr().out)
    assert code == 0 and len(payload["solutions"]) == 1


def test_orbit_beyond_limits_is_flown_with_a_warning_and_named_in_the_summary(tmp_path, capsys):
    code = cli.main(["run", "paper_circle",
                     "--set", "path.radius_m=60", "--set", "simulation.host=prescribed",
                     "--set", "simulation.duration_s=10", "-o", str(tmp_path), "--quiet",
                     "--json"])  # fmt: skip
    captured = capsys.readouterr()
    assert code == 0
    assert "exceeds the towplane limits" in captured.err
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert not summary["limits"]["feasible"] and "bank_deg" in summary["limits"]["violated"]
    assert summary["limits"]["max_bank_deg"] > 60.0


def test_json_ready_and_safe_names():
    assert to_json({"a": float("nan"), "b": [np.inf, np.float64(1.5)], "c": np.array([1, 2])}).replace(
        " ", ""
    ).replace("\n", "") == '{"a":null,"b":[null,1.5],"c":[1,2]}'
    assert json_ready(complex(1, -2)) == [1.0, -2.0]
    for name in ("../../etc/passwd", "..", "/abs/x", "a b\\c", ""):
        safe = safe_name(name)
        assert "/" not in safe and "\\" not in safe and not safe.startswith(".") and safe


def test_scenario_name_with_a_path_stays_in_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code = cli.main(["run", "paper_circle",
                     "--set", 'name="../../escape"', "--set", "simulation.host=prescribed",
                     "--set", "simulation.duration_s=2", "--quiet"])  # fmt: skip
    capsys.readouterr()
    assert code == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["runs"]
    assert (tmp_path / "runs" / "escape" / "summary.json").exists()


def test_progress_without_a_terminal_writes_plain_lines_with_an_eta():
    stream = io.StringIO()
    bar = Progress("job", stream=stream, line_interval_s=1000.0)
    for k in range(1, 11):
        bar(k / 10, f"step {k}")
    bar(1.0, "done")  # the loop reports its end once more: not drawn twice
    bar.close()
    text = stream.getvalue()
    assert "\r" not in text and "nan" not in text
    lines = text.splitlines()
    assert len(lines) == 2 and "10%" in lines[0] and "100%" in lines[1]
    assert "<" in lines[1]  # elapsed<remaining
