"""`cosim run --plan DIR` flies a plan folder of `cosim plan`; `cosim animate RUN_DIR` draws a run."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from cosim.app.cli import main
from cosim.coupling.runlog import read_table

PRESCRIBED = ["--set", "simulation.host=prescribed"]


@pytest.fixture(scope="module")
def plan_dir(tmp_path_factory) -> Path:
    """The default scenario's plan (the 10 m / 32 s drogue circle, two periods: periodic)."""
    directory = tmp_path_factory.mktemp("plan")
    assert main(["plan", "paper_circle",
                 "--set", "simulation.duration_s=64", "-o", str(directory), "--json"]) == 0
    return directory


def test_run_flies_a_plan_folder_and_writes_the_plan_it_flew(plan_dir: Path, tmp_path: Path, capsys):
    """The tow point moved along the plan folder's path (prescribed host) for three periods of
    the periodic plan: the tow point is on its plan, the drogue within 1 cm of the planned drogue
    (the plan replays to micrometres; 1 cm allows for the coupling's 1/120 s Hermite tow motion)."""
    capsys.readouterr()
    code = main(["run", "paper_circle",
                 "--plan", str(plan_dir), *PRESCRIBED, "--set", "simulation.duration_s=96",
                 "-o", str(tmp_path), "--json", "--quiet"])  # fmt: skip
    payload = json.loads(capsys.readouterr().out)
    assert code == 0, payload.get("message")
    assert payload["plan"]["source"].startswith("plan folder")
    assert payload["plan"]["periodic"] is True
    assert payload["tracking"]["tow_point"]["max_m"] < 1e-6
    assert payload["tracking"]["drogue"]["max_m"] < 0.01
    assert payload["drogue_radius_m"] == pytest.approx(10.0, abs=0.01)
    flown = read_table(tmp_path / "towplane_path.csv")
    planned = read_table(plan_dir / "towplane_path.csv")
    assert all(np.array_equal(flown[k], planned[k]) for k in planned)


def test_run_plan_rejects_a_folder_without_a_plan(tmp_path: Path, capsys):
    code = main(["run", "paper_circle", "--plan", str(tmp_path), *PRESCRIBED, "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and "towplane_path.csv" in err[0] and "Traceback" not in err[0]


def test_run_plan_rejects_a_plan_for_another_cable(plan_dir: Path, tmp_path: Path, capsys):
    code = main(["run", "paper_circle",
                 "--plan", str(plan_dir), *PRESCRIBED, "--set", "cable.links=10", "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert "cable.links = 20" in err[-1] and "10" in err[-1]


def test_run_plan_names_a_missing_column(plan_dir: Path, tmp_path: Path, capsys):
    broken = tmp_path / "broken"
    shutil.copytree(plan_dir, broken)
    table = read_table(broken / "drogue_path.csv")
    del table["z_m"]
    from cosim.coupling.runlog import write_table

    write_table(broken / "drogue_path.csv", table)
    code = main(["run", "paper_circle", "--plan", str(broken), *PRESCRIBED, "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert "z_m" in err[-1]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    directory = tmp_path_factory.mktemp("run")
    code = main(["run", "paper_circle",
                 *PRESCRIBED, "--set", "simulation.duration_s=20", "-o", str(directory), "--quiet"])
    assert code == 0
    return directory


def test_animate_writes_a_gif_of_the_cable_shapes(run_dir: Path, capsys):
    """One frame per shape sample used (every 2 s over 20 s: 11 shapes; every 2nd: 6 frames)."""
    from PIL import Image

    capsys.readouterr()
    code = main(["animate", str(run_dir), "--every", "2", "--fps", "5", "--json"])
    payload = json.loads(capsys.readouterr().out)
    assert code == 0
    path = Path(payload["output"])
    assert path == run_dir / "cable.gif"
    with Image.open(path) as gif:
        assert gif.n_frames == payload["frames"] == 6


def test_animate_bad_input_is_one_line(tmp_path: Path, capsys):
    assert main(["animate", str(tmp_path / "nowhere")]) == 2
    assert "cable_shapes.csv" in capsys.readouterr().err


def test_animate_mp4_needs_ffmpeg(run_dir: Path, tmp_path: Path, capsys):
    from matplotlib import animation

    code = main(["animate", str(run_dir), "-o", str(tmp_path / "cable.mp4"), "--every", "5"])
    if animation.writers.is_available("ffmpeg"):
        assert code == 0 and (tmp_path / "cable.mp4").stat().st_size > 0
    else:
        assert code == 2
        assert "ffmpeg" in capsys.readouterr().err


# --------------------------------------------------------------------------- plan folders checked first
def _rows(path: Path) -> list[str]:
    return path.read_text().splitlines(keepends=True)


def _set_value(path: Path, row: int, column: str, value: str) -> None:
    lines = _rows(path)
    names = lines[0].strip().split(",")
    cells = lines[row].rstrip("\n").split(",")
    cells[names.index(column)] = value
    lines[row] = ",".join(cells) + "\n"
    path.write_text("".join(lines))


def _swap_rows(path: Path) -> None:
    lines = _rows(path)
    lines[2], lines[3] = lines[3], lines[2]
    path.write_text("".join(lines))


def _huge(path: Path) -> None:
    """A sparse file whose size alone says it holds more than 1e6 rows (nothing of it is read)."""
    header = _rows(path)[0]
    with open(path, "w") as handle:
        handle.write(header)
        handle.truncate(len(header) + 2_000_000 * len(header.split(",")) * 32)


def _json(path: Path, edit) -> None:
    data = json.loads(path.read_text())
    path.write_text(json.dumps(edit(data)))


# (id, what is done to a copy of the plan folder, extra --set of the run, what the line must name)
HOSTILE_PLANS = [
    ("another-drogue", None, ["drogue.mass_kg=7"], "drogue.mass_kg"),
    ("another-cable-length", None, ["cable.length_m=2000"], "cable.length_m"),
    ("another-cable-drag", None, ["cable.drag_normal=1.1"], "cable.drag_normal"),
    ("another-wind", None, ["environment.wind.model=uniform", "environment.wind.east_m_s=2"],
     "environment.wind"),
    ("another-air", None, ["environment.atmosphere=constant"], "environment.atmosphere"),
    ("another-towplane-limit", None, ["towplane.max_bank_deg=40"], "towplane.max_bank_deg"),
    ("another-plan-step", None, ["simulation.plan_dt_s=0.1"], "simulation.plan_dt_s"),
    ("nan-position", lambda d: _set_value(d / "towplane_path.csv", 5, "x_m", "nan"), [], "x_m"),
    ("inf-initial-cable", lambda d: _set_value(d / "initial_cable.csv", 3, "vz_m_s", "inf"), [],
     "vz_m_s"),
    ("not-a-number", lambda d: _set_value(d / "drogue_path.csv", 2, "y_m", "north"), [],
     "drogue_path.csv"),
    ("times-not-increasing", lambda d: _swap_rows(d / "towplane_path.csv"), [], "t_s"),
    ("header-only", lambda d: (d / "towplane_path.csv").write_text(_rows(d / "towplane_path.csv")[0]), [],
     "towplane_path.csv"),
    ("empty-table", lambda d: (d / "drogue_path.csv").write_text(""), [], "drogue_path.csv"),
    ("torn-row", lambda d: (d / "towplane_path.csv").write_text(
        "".join(_rows(d / "towplane_path.csv"))[:-40]), [], "towplane_path.csv"),
    ("two-million-samples", lambda d: _huge(d / "towplane_path.csv"), [], "towplane_path.csv"),
    ("plan-json-a-list", lambda d: (d / "plan.json").write_text("[1, 2]"), [], "plan.json"),
    ("plan-json-truncated", lambda d: (d / "plan.json").write_text('{"status": "feas'), [], "plan.json"),
    ("plan-json-without-setup", lambda d: _json(d / "plan.json", lambda j: {k: v for k, v in j.items()
                                                                            if k != "setup"}), [], "setup"),
    ("plan-json-bad-period", lambda d: _json(d / "plan.json", lambda j: {**j, "inverse": {
        **j["inverse"], "dt_s": None}}), [], "dt_s"),
]  # fmt: skip


@pytest.mark.parametrize(
    ("spoil", "sets", "named"), [pytest.param(s, e, n, id=i) for i, s, e, n in HOSTILE_PLANS]
)
def test_a_plan_folder_that_does_not_fit_the_run_is_refused_before_any_work(
    plan_dir: Path, tmp_path: Path, capsys, spoil, sets, named
):
    import time

    folder = tmp_path / "plan"
    shutil.copytree(plan_dir, folder)
    if spoil is not None:
        spoil(folder)
    before = sorted(tmp_path.rglob("*"))
    args = ["run", "paper_circle", "--plan", str(folder), *PRESCRIBED, "-o", str(tmp_path / "out"), "--quiet"]
    for item in sets:
        args += ["--set", item]
    start = time.monotonic()
    code = main(args)
    elapsed = time.monotonic() - start
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1 and named in lines[0] and "Traceback" not in err, err
    assert elapsed < 30.0
    assert sorted(tmp_path.rglob("*")) == before  # nothing written, not even the output folder


def test_animate_refuses_broken_run_files_and_an_unwritable_output_before_rendering(
    run_dir: Path, tmp_path: Path, capsys
):
    broken = tmp_path / "broken"
    shutil.copytree(run_dir, broken)
    for name, text in (("cable_shapes.csv", ""), ("cable_shapes.csv", "t_s,node,x_m,y_m,z_m\n"),
                       ("timeseries.csv", "t_s,hitch_x_m\n0,1\n")):  # fmt: skip
        saved = (run_dir / name).read_text()
        (broken / name).write_text(text)
        assert main(["animate", str(broken)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and name in err[0]
        (broken / name).write_text(saved)
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["animate", str(run_dir), "-o", str(blocker / "cable.gif")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(blocker) in err[0]
