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
    assert "20 links" in err[-1] and "10" in err[-1]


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
