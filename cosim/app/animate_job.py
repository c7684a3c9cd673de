"""``cosim animate RUN_DIR``: a cable animation of a run, from its ``cable_shapes.csv``.

Each frame shows the cable at one shape sample (side view looking north, and the top view),
with the tow point's and the drogue's tracks up to that time (from ``timeseries.csv`` when it is
there, else from the shapes' end nodes) and, when the run folder holds its plan
(``towplane_path.csv``, ``drogue_path.csv``), the planned tracks dashed. The drogue's close-up
follows it. Written with matplotlib's animation writers: GIF through Pillow (a matplotlib
dependency), MP4 through ffmpeg when it is installed.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cosim.app.output import JobResult, prepare_output
from cosim.app.plots import animation_writer, draw_cable_animation
from cosim.coupling.tables import read_checked_table
from cosim.errors import InputError

#: Output formats and the matplotlib writer each uses.
FORMATS = ("gif", "mp4")


@dataclass(frozen=True)
class RunTracks:
    """What an animation draws, read from a run folder.

    Attributes
    ----------
    shape_times_s : numpy.ndarray (m,)
    shapes_m : numpy.ndarray (m, n + 1, 3)
        Node positions at each shape sample, node 0 the tow point.
    track_times_s : numpy.ndarray (k,)
    tow_track_m, drogue_track_m : numpy.ndarray (k, 3)
    planned_tow_m, planned_drogue_m : numpy.ndarray or None
        The plan's tracks, when the run folder has them.
    """

    shape_times_s: np.ndarray
    shapes_m: np.ndarray
    track_times_s: np.ndarray
    tow_track_m: np.ndarray
    drogue_track_m: np.ndarray
    planned_tow_m: np.ndarray | None = None
    planned_drogue_m: np.ndarray | None = None


def read_run(directory: Path) -> RunTracks:
    """The cable shapes and tracks of a run folder (``cable_shapes.csv``, optionally the rest).

    Raises
    ------
    InputError
        When the folder or its ``cable_shapes.csv`` is missing or has no shape.
    """
    directory = Path(directory)
    path = directory / "cable_shapes.csv"
    if not path.is_file():
        raise InputError(f"animate: no cable_shapes.csv in {directory} (a folder written by `cosim run`)")
    data = read_checked_table(path, required=("t_s", "node", "x_m", "y_m", "z_m"), label="animate")
    nodes = int(np.max(data["node"])) + 1
    count = len(data["t_s"]) // nodes
    if count * nodes != len(data["t_s"]) or not np.array_equal(data["node"][:nodes], np.arange(nodes)):
        raise InputError(f"animate: {path} does not hold whole shapes of {nodes} nodes")
    xyz = np.column_stack([data["x_m"], data["y_m"], data["z_m"]]).reshape(count, nodes, 3)
    times = data["t_s"].reshape(count, nodes)[:, 0]
    series = directory / "timeseries.csv"
    if series.is_file():
        columns = [f"{p}_{a}_m" for p in ("hitch", "drogue") for a in "xyz"]
        used = ("t_s", *columns)
        ts = read_checked_table(series, required=used, increasing="t_s", finite=used, label="animate")
        track_t = ts["t_s"]
        tow = np.column_stack([ts["hitch_x_m"], ts["hitch_y_m"], ts["hitch_z_m"]])
        drogue = np.column_stack([ts["drogue_x_m"], ts["drogue_y_m"], ts["drogue_z_m"]])
    else:
        track_t, tow, drogue = times, xyz[:, 0], xyz[:, -1]

    def planned(name: str) -> np.ndarray | None:
        file = directory / name
        if not file.is_file():
            return None
        table = read_checked_table(file, required=("x_m", "y_m", "z_m"), label="animate")
        return np.column_stack([table["x_m"], table["y_m"], table["z_m"]])

    return RunTracks(
        times, xyz, track_t, tow, drogue, planned("towplane_path.csv"), planned("drogue_path.csv")
    )


def animate_job(
    directory: Path,
    *,
    output: Path | None = None,
    fmt: str | None = None,
    fps: float = 10.0,
    every: int = 1,
    dpi: int = 80,
) -> JobResult:
    """Write the animation of the run in `directory` and return where.

    Parameters
    ----------
    directory : Path
        A run folder (``cosim run -o DIR``).
    output : Path, optional
        The file to write; default ``<directory>/cable.<fmt>``.
    fmt : {"gif", "mp4"}, optional
        Default from the output's suffix, else ``"gif"``.
    fps : float
        Frames per second of the animation.
    every : int
        Use every `every`-th shape sample.
    dpi : int
        Resolution.
    """
    if fmt is None:
        fmt = output.suffix.lstrip(".").lower() if output is not None and output.suffix else "gif"
    if fmt not in FORMATS:
        raise InputError(f"animate: format must be one of {', '.join(FORMATS)}, not {fmt!r}")
    if not fps > 0 or every < 1:
        raise InputError("animate: --fps must be positive and --every at least 1")
    run = read_run(directory)
    target = Path(output) if output is not None else Path(directory) / f"cable.{fmt}"
    if target.is_dir():
        raise InputError(f"animate: -o {target}: is a directory, not a file")
    prepare_output(target.parent)  # a file that cannot be written is found before rendering
    writer = animation_writer(fmt, fps)
    frames = draw_cable_animation(run, target, writer, every=every, dpi=dpi, title=Path(directory).name)
    payload = {"output": str(target), "format": fmt, "frames": frames, "fps": fps}
    return JobResult(payload, f"cosim animate: wrote {target} ({frames} frames at {fps:g} fps)")
