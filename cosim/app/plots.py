"""Matplotlib figures: cable shapes, paths, time histories.

Figures are written to files with the non-interactive Agg backend. matplotlib is imported when
the first figure is drawn (:data:`plt`), not when a job module is imported: its 0.3-0.5 s belong
to the report, and the set-up of ``cosim run`` before the flight does not wait for them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cosim.errors import InputError


class _Pyplot:
    """``matplotlib.pyplot`` with the Agg backend, imported at the first attribute asked for."""

    _module = None

    def __getattr__(self, name: str) -> Any:
        if _Pyplot._module is None:
            import matplotlib

            matplotlib.use("Agg")
            import matplotlib.pyplot

            _Pyplot._module = matplotlib.pyplot
        return getattr(_Pyplot._module, name)


#: ``matplotlib.pyplot`` (Agg), imported when first used.
plt = _Pyplot()


def lay_out(fig) -> None:
    """Tight layout, once: the figure's artists placed, and no layout engine left on `fig`.

    ``tight_layout`` leaves a placeholder layout engine, for which every ``savefig`` (every frame
    of an animation) draws the whole figure once more, text layout included, before it renders.
    """
    fig.tight_layout()
    fig.set_layout_engine(None)


def save_figure(fig, path: Path, dpi: int = 110) -> Path:
    """Lay out `fig`, write it as PNG to `path` (creating its folder), close it; returns the path."""
    lay_out(fig)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def plot_equilibrium(solutions: Sequence, path: Path, title: str = "") -> Path:
    """Side view (radius against altitude) and top view of relative-equilibrium cable shapes.

    Parameters
    ----------
    solutions : sequence of RelativeEquilibrium
        Each has ``positions_m`` (n, 3), ``top_position_m`` (3,) in the co-rotating frame.
    path : Path
        PNG file to write.
    title : str
        Figure title.
    """
    fig, (side, top) = plt.subplots(1, 2, figsize=(11, 5.5))
    for sol in solutions:
        chain = np.vstack([sol.top_position_m[None, :], sol.positions_m])
        radius = np.hypot(chain[:, 0], chain[:, 1])
        label = f"R_d = {sol.drogue_radius_m:.2f} m, R_t = {sol.towplane_radius_m:.1f} m"
        side.plot(radius, chain[:, 2], ".-", label=label)
        top.plot(chain[:, 0], chain[:, 1], ".-", label=label)
        top.plot(chain[0, 0], chain[0, 1], "k^")
        top.plot(chain[-1, 0], chain[-1, 1], "ro")
    side.set_xlabel("distance from orbit axis [m]")
    side.set_ylabel("altitude [m]")
    side.set_title("side view (co-rotating)")
    side.grid(True, alpha=0.3)
    top.set_xlabel("x [m] (co-rotating, drogue on +x)")
    top.set_ylabel("y [m]")
    top.set_title("top view: tow point ^, drogue o")
    top.set_aspect("equal", adjustable="datalim")
    top.grid(True, alpha=0.3)
    side.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    return save_figure(fig, path)


@dataclass(frozen=True)
class RunFigureContext:
    """What the run figures draw beside the log: the plan, the tracking errors, limits, a stop.

    Attributes
    ----------
    planned : cosim.planning.planned_path.PlannedPath, optional
        The plan flown (drawn dashed over the flown tracks).
    tracking : PathTracking or OrbitTracking, optional
        From :mod:`cosim.coupling.metrics` (the deviation figure).
    max_bank_deg : float, optional
        Bank limit (dotted lines at +-).
    airspeed_limits_m_s : (float, float), optional
    stop : (float, str), optional
        Time and status of a run that stopped early (marked on every figure).
    """

    planned: Any = None
    tracking: Any = None
    max_bank_deg: float | None = None
    airspeed_limits_m_s: tuple[float, float] | None = None
    stop: tuple[float, str] | None = None


def _planned_at(planned, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The plan's tow point and drogue at times `t` (linear; wrapped if periodic, NaN outside if not)."""
    times = planned.time_s
    tow, drogue = planned.tow_position_m, planned.drogue_m
    if planned.period_s is not None:
        tq = times[0] + np.mod(t - times[0], planned.period_s)
        times = np.append(times, times[0] + planned.period_s)
        tow, drogue = np.vstack([tow, tow[:1]]), np.vstack([drogue, drogue[:1]])
        outside = np.zeros(t.shape, bool)
    else:
        tq = t
        outside = (t < times[0]) | (t > times[-1])
    out = []
    for arr in (tow, drogue):
        series = np.column_stack([np.interp(tq, times, arr[:, i]) for i in range(3)])
        series[outside] = np.nan
        out.append(series)
    return out[0], out[1]


def _finish_time_axes(axes, context: RunFigureContext, *, legend: bool = True) -> None:
    """Grid, legend and the stop mark on each time-series axis of a run figure."""
    for ax in axes:
        ax.grid(True, alpha=0.3)
        if legend:
            ax.legend(fontsize=8)
        _mark_stop(ax, context)


def _mark_stop(ax, context: RunFigureContext) -> None:
    """A red line and label at the stop time of a run that stopped early."""
    if context.stop is not None:
        t, status = context.stop
        ax.axvline(t, color="r", lw=1.0, ls="--")
        ax.text(t, 0.98, f" stopped: {status}", color="r", fontsize=8, va="top", ha="right",
                transform=ax.get_xaxis_transform(), rotation=90)  # fmt: skip


def plot_run(
    log, directory: Path, title: str = "", context: RunFigureContext | None = None
) -> dict[str, Path]:
    """The figures of a co-simulation run.

    Parameters
    ----------
    log : cosim.coupling.runlog.RunLog
    directory : Path
        Where to write the PNG files.
    title : str
    context : RunFigureContext, optional
        The plan, the tracking errors, the limits and a stop to draw.

    Returns
    -------
    dict
        Figure name -> file: ``top_view`` (flown against planned, with the drogue close up),
        ``side_view``, ``drogue_altitude`` (tow point and drogue altitude, flown and planned),
        ``tension``, ``bank_airspeed`` (with the limits), ``deviation`` (when tracked),
        ``cable_3d``.
    """
    context = context or RunFigureContext()
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    c = log.column
    t = c("t_s")
    times, shapes = log.shapes()
    planned = context.planned
    out: dict[str, Path] = {}
    stopped = f" (stopped: {context.stop[1]} at t = {context.stop[0]:.1f} s)" if context.stop else ""

    def save(fig, name: str) -> None:
        if title or stopped:
            fig.suptitle(title + stopped, color="r" if stopped else "k")
        out[name] = save_figure(fig, directory / f"{name}.png")

    def tracks(ax, i: int, j: int) -> None:
        """The tow point and the drogue on axes (i, j) of ENU: the plan dashed, the flight solid."""
        if planned is not None:
            ax.plot(planned.tow_position_m[:, i], planned.tow_position_m[:, j], "k--", lw=0.8,
                    label="tow point (plan)")  # fmt: skip
            ax.plot(planned.drogue_m[:, i], planned.drogue_m[:, j], "k:", lw=0.8, label="drogue (plan)")
        axis = "xyz"
        ax.plot(c(f"hitch_{axis[i]}_m"), c(f"hitch_{axis[j]}_m"), lw=0.8, label="tow point (flown)")
        ax.plot(c(f"drogue_{axis[i]}_m"), c(f"drogue_{axis[j]}_m"), lw=0.8, label="drogue (flown)")

    fig, (whole, zoom) = plt.subplots(1, 2, figsize=(12, 6))
    tracks(whole, 0, 1)
    if planned is not None:
        zoom.plot(planned.drogue_m[:, 0], planned.drogue_m[:, 1], "k--", lw=1.0, label="drogue (plan)")
    zoom.plot(c("drogue_x_m"), c("drogue_y_m"), "C1", lw=0.8, label="drogue (flown)")
    for ax in (whole, zoom):
        ax.plot(c("drogue_x_m")[-1:], c("drogue_y_m")[-1:], "rx" if stopped else "ro")
        ax.set_xlabel("x east [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    whole.set_ylabel("y north [m]")
    whole.set_title("top view")
    zoom.set_title("top view: the drogue")
    save(fig, "top_view")

    fig, ax = plt.subplots(figsize=(7, 6))
    for k in range(len(times)):
        ax.plot(shapes[k, :, 0], shapes[k, :, 2], color="0.7", lw=0.5)
    if len(times):
        ax.plot(shapes[-1, :, 0], shapes[-1, :, 2], "k.-", lw=1.0, label=f"cable at t = {times[-1]:.0f} s")
    tracks(ax, 0, 2)
    ax.set_xlabel("x east [m]")
    ax.set_ylabel("altitude [m]")
    ax.set_title("side view (looking north)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, "side_view")

    fig, (upper, lower) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    if planned is not None:
        tow_plan, drogue_plan = _planned_at(planned, t)
        upper.plot(t, tow_plan[:, 2], "k--", lw=0.8, label="plan")
        lower.plot(t, drogue_plan[:, 2], "k--", lw=0.8, label="plan")
    upper.plot(t, c("hitch_z_m"), label="flown")
    lower.plot(t, c("drogue_z_m"), label="flown")
    upper.set_ylabel("tow point altitude [m]")
    lower.set_ylabel("drogue altitude [m]")
    lower.set_xlabel("time [s]")
    _finish_time_axes((upper, lower), context)
    save(fig, "drogue_altitude")

    fig, ax = plt.subplots(figsize=(8, 4))
    if planned is not None and planned.period_s is None:
        ax.plot(planned.time_s, planned.top_tension_N, "k--", lw=0.8, label="plan")
    elif planned is not None:
        ax.axhline(float(np.mean(planned.top_tension_N)), color="k", ls="--", lw=0.8, label="plan")
    ax.plot(t, c("tension_top_N"), label="flown")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("top-link tension [N]")
    _finish_time_axes((ax,), context)
    save(fig, "tension")

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    a1.plot(t, c("bank_deg"))
    if context.max_bank_deg is not None:
        for sign in (-1, 1):
            a1.axhline(sign * context.max_bank_deg, color="r", ls=":", lw=1)
    a1.set_ylabel("bank [deg]")
    a2.plot(t, c("airspeed_m_s"))
    if context.airspeed_limits_m_s is not None:
        for limit in context.airspeed_limits_m_s:
            a2.axhline(limit, color="r", ls=":", lw=1)
    a2.set_ylabel("true airspeed [m/s]")
    a2.set_xlabel("time [s]")
    _finish_time_axes((a1, a2), context, legend=False)
    save(fig, "bank_airspeed")

    if context.tracking is not None and context.tracking.time_s.size:
        _plot_deviation(context, save)

    if len(times):
        fig = plt.figure(figsize=(7, 7))
        ax = fig.add_subplot(projection="3d")
        shape = shapes[-1]
        ax.plot(shape[:, 0], shape[:, 1], shape[:, 2], "k.-", lw=1.0, label=f"cable at t = {times[-1]:.0f} s")
        ax.plot(c("hitch_x_m"), c("hitch_y_m"), c("hitch_z_m"), lw=0.6, label="tow point")
        ax.plot(c("drogue_x_m"), c("drogue_y_m"), c("drogue_z_m"), lw=0.6, label="drogue")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_zlabel("z [m]")
        ax.legend(fontsize=8)
        save(fig, "cable_3d")
    return out


def _plot_deviation(context: RunFigureContext, save) -> None:
    """Deviation against time: the tow point's error components and the drogue's distance from plan."""
    tr = context.tracking
    fig, (upper, lower) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    if hasattr(tr, "along_track_m"):
        upper.plot(tr.time_s, tr.along_track_m, lw=0.8, label="along track (ahead +)")
        upper.plot(tr.time_s, tr.cross_track_m, lw=0.8, label="cross track (left +)")
        upper.plot(tr.time_s, tr.vertical_m, lw=0.8, label="vertical (up +)")
        upper.set_ylabel("tow point - plan [m]")
        lower.plot(tr.time_s, tr.drogue_m, "C3", lw=0.8, label="|drogue - plan|")
        lower.set_ylabel("drogue deviation [m]")
    else:
        upper.plot(tr.time_s, tr.radial_m, lw=0.8, label="radial (out +)")
        upper.plot(tr.time_s, tr.vertical_m, lw=0.8, label="vertical (up +)")
        upper.set_ylabel("tow point - orbit [m]")
        lower.plot(tr.time_s, tr.drogue_radial_m, lw=0.8, label="radius - equilibrium's")
        lower.plot(tr.time_s, tr.drogue_vertical_m, lw=0.8, label="altitude - equilibrium's")
        lower.set_ylabel("drogue - equilibrium [m]")
    lower.set_xlabel("time [s]")
    _finish_time_axes((upper, lower), context)
    save(fig, "deviation")


def plot_plan(plan, path: Path, title: str = "") -> Path:
    """One figure of a flatness plan: top and side views, tension, bank and airspeed against time.

    Parameters
    ----------
    plan : cosim.app.plan_job.Plan
        The inverse (``trajectory``), its ``replay`` and the towplane ``limits`` report.
    path : Path
        PNG file to write.
    title : str
        Figure title.
    """
    traj = plan.trajectory
    state = plan.limits.state
    t = traj.time_s
    tow = traj.tow_position_m
    drogue = traj.drogue_m
    request = traj.drogue_request_m
    replayed = plan.replay.history.drogue_m
    fig = plt.figure(figsize=(13, 8.5))
    grid = fig.add_gridspec(3, 3)
    top = fig.add_subplot(grid[:2, 0])
    top.plot(tow[:, 0], tow[:, 1], lw=1.0, label="towplane (plan)")
    top.plot(drogue[:, 0], drogue[:, 1], lw=1.2, label="drogue (plan)")
    top.plot(replayed[:, 0], replayed[:, 1], "--", lw=0.8, label="drogue (replay)")
    top.set_aspect("equal", adjustable="datalim")
    top.set_xlabel("east [m]")
    top.set_ylabel("north [m]")
    top.set_title("top view")
    top.legend(fontsize=8)
    zoom = fig.add_subplot(grid[:2, 1])
    zoom.plot(request[:, 0], request[:, 1], color="0.6", lw=2.5, label="drogue request")
    zoom.plot(drogue[:, 0], drogue[:, 1], lw=1.0, label="drogue (plan)")
    zoom.plot(replayed[:, 0], replayed[:, 1], "--", lw=0.8, label="drogue (replay)")
    zoom.set_aspect("equal", adjustable="datalim")
    zoom.set_xlabel("east [m]")
    zoom.set_title(f"drogue: replay error max {plan.replay.error_max_m:.2g} m")
    zoom.legend(fontsize=8)
    side = fig.add_subplot(grid[:2, 2])
    side.plot(t, tow[:, 2], label="towplane")
    side.plot(t, drogue[:, 2], label="drogue")
    side.set_xlabel("time [s]")
    side.set_ylabel("altitude [m]")
    side.set_title("side view: altitude")
    side.legend(fontsize=8)
    tension = fig.add_subplot(grid[2, 0])
    tension.plot(t, traj.top_tension_N, label="top link")
    tension.plot(t, traj.tensions_N[:, -1], label="drogue link")
    tension.set_xlabel("time [s]")
    tension.set_ylabel("tension [N]")
    tension.legend(fontsize=8)
    bank = fig.add_subplot(grid[2, 1])
    bank.plot(state.time_s, np.degrees(state.bank_rad))
    max_bank = plan.limits.checks.get("bank_deg")
    if max_bank is not None:
        for sign in (-1, 1):
            bank.axhline(sign * float(max_bank.limit), color="r", ls=":", lw=1)
    bank.set_xlabel("time [s]")
    bank.set_ylabel("bank [deg]")
    speed = fig.add_subplot(grid[2, 2])
    speed.plot(state.time_s, state.airspeed_m_s)
    for name in ("airspeed_min_m_s", "airspeed_max_m_s"):
        check = plan.limits.checks.get(name)
        if check is not None and np.ndim(check.limit) == 0:
            speed.axhline(float(check.limit), color="r", ls=":", lw=1)
    speed.set_xlabel("time [s]")
    speed.set_ylabel("airspeed [m/s]")
    for ax in fig.axes:
        ax.grid(True, alpha=0.3)
    status = "feasible" if plan.feasible else "INFEASIBLE"
    fig.suptitle(f"{title}: flatness plan ({status})" if title else f"flatness plan ({status})")
    return save_figure(fig, path)


def plot_shape_comparison(
    inverse_m: np.ndarray, equilibrium_m: np.ndarray, path: Path, title: str = ""
) -> Path:
    """Paper Figure 2: the cable shape from the flatness inverse against the equilibrium solver's.

    Parameters
    ----------
    inverse_m, equilibrium_m : numpy.ndarray, shape (n + 1, 3)
        Node positions (tow point first) at the same instant, ENU [m].
    path : Path
        PNG file to write.
    title : str
        Figure title.
    """
    fig, (top, side) = plt.subplots(1, 2, figsize=(11, 5.5))
    error = np.linalg.norm(inverse_m - equilibrium_m, axis=1).max()
    for shape, style, label in (
        (equilibrium_m, "o-", "relative equilibrium"),
        (inverse_m, "x--", "flatness inverse"),
    ):
        top.plot(shape[:, 0], shape[:, 1], style, ms=4, label=label)
        side.plot(np.hypot(shape[:, 0], shape[:, 1]), shape[:, 2], style, ms=4, label=label)
    top.set_aspect("equal", adjustable="datalim")
    top.set_xlabel("east [m]")
    top.set_ylabel("north [m]")
    top.set_title("top view")
    side.set_xlabel("distance from the orbit axis [m]")
    side.set_ylabel("altitude [m]")
    side.set_title(f"side view: largest node difference {error:.2g} m")
    for ax in (top, side):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    return save_figure(fig, path)


def animation_writer(fmt: str, fps: float):
    """The matplotlib animation writer for `fmt`: Pillow for GIF, ffmpeg for MP4.

    Raises
    ------
    InputError
        For MP4 when ffmpeg is not installed.
    """
    from matplotlib import animation

    if fmt == "gif":
        return animation.PillowWriter(fps=fps)
    if not animation.writers.is_available("ffmpeg"):
        raise InputError("animate: MP4 needs ffmpeg, which is not installed; write a GIF instead")
    return animation.FFMpegWriter(fps=fps)


def draw_cable_animation(run, path: Path, writer, *, every: int = 1, dpi: int = 80, title: str = "") -> int:
    """Animate a run's cable shapes with the tow point's and drogue's tracks; returns the frame count.

    Parameters
    ----------
    run : cosim.app.animate_job.RunTracks
    path : Path
        The file to write.
    writer : matplotlib.animation.AbstractMovieWriter
    every : int
        Use every `every`-th shape.
    dpi : int
    title : str
    """
    from matplotlib import animation

    frames = list(range(0, len(run.shape_times_s), every))
    fig, (side, top, zoom) = plt.subplots(1, 3, figsize=(13, 4.8))
    everything = np.vstack([run.shapes_m.reshape(-1, 3), run.tow_track_m, run.drogue_track_m])
    lo, hi = np.nanmin(everything, axis=0), np.nanmax(everything, axis=0)
    pad = 0.05 * (hi - lo) + 1.0
    side.set_xlim(lo[0] - pad[0], hi[0] + pad[0])
    side.set_ylim(lo[2] - pad[2], hi[2] + pad[2])
    top.set_xlim(lo[0] - pad[0], hi[0] + pad[0])
    top.set_ylim(lo[1] - pad[1], hi[1] + pad[1])
    top.set_aspect("equal", adjustable="box")
    for ax, (xl, yl, name) in zip(
        (side, top, zoom),
        (("x east [m]", "altitude [m]", "side view (looking north)"),
         ("x east [m]", "y north [m]", "top view"),
         ("x east [m]", "y north [m]", "the drogue")),
        strict=True,
    ):  # fmt: skip
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.set_title(name)
        ax.grid(True, alpha=0.3)
    for ax, (i, j) in ((side, (0, 2)), (top, (0, 1)), (zoom, (0, 1))):
        if run.planned_tow_m is not None and ax is not zoom:
            ax.plot(run.planned_tow_m[:, i], run.planned_tow_m[:, j], "k--", lw=0.6)
        if run.planned_drogue_m is not None:
            ax.plot(run.planned_drogue_m[:, i], run.planned_drogue_m[:, j], "k:", lw=0.6)
    (cable_side,) = side.plot([], [], "k.-", lw=1.0, ms=3)
    (cable_top,) = top.plot([], [], "k.-", lw=1.0, ms=3)
    (tow_side,) = side.plot([], [], "C0", lw=0.8, label="tow point")
    (drogue_side,) = side.plot([], [], "C1", lw=0.8, label="drogue")
    (tow_top,) = top.plot([], [], "C0", lw=0.8)
    (drogue_top,) = top.plot([], [], "C1", lw=0.8)
    (drogue_zoom,) = zoom.plot([], [], "C1", lw=0.8)
    (drogue_dot,) = zoom.plot([], [], "ro")
    zoom.set_aspect("equal", adjustable="box")
    side.legend(fontsize=8, loc="upper right")
    stamp = fig.suptitle(title)

    def draw(k: int):
        t = run.shape_times_s[k]
        shape = run.shapes_m[k]
        upto = run.track_times_s <= t + 1e-9
        tow, drogue = run.tow_track_m[upto], run.drogue_track_m[upto]
        cable_side.set_data(shape[:, 0], shape[:, 2])
        cable_top.set_data(shape[:, 0], shape[:, 1])
        tow_side.set_data(tow[:, 0], tow[:, 2])
        drogue_side.set_data(drogue[:, 0], drogue[:, 2])
        tow_top.set_data(tow[:, 0], tow[:, 1])
        drogue_top.set_data(drogue[:, 0], drogue[:, 1])
        drogue_zoom.set_data(drogue[:, 0], drogue[:, 1])
        drogue_dot.set_data([shape[-1, 0]], [shape[-1, 1]])
        reach = 1.5 * max(
            10.0, float(np.nanmax(np.abs(drogue[-200:, :2] - shape[-1, :2]))) if len(drogue) else 10.0
        )
        zoom.set_xlim(shape[-1, 0] - reach, shape[-1, 0] + reach)
        zoom.set_ylim(shape[-1, 1] - reach, shape[-1, 1] + reach)
        stamp.set_text(f"{title}  t = {t:.1f} s" if title else f"t = {t:.1f} s")
        return cable_side, cable_top, tow_side, drogue_side, tow_top, drogue_top, drogue_zoom, drogue_dot

    lay_out(fig)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    movie = animation.FuncAnimation(fig, draw, frames=frames, blit=False)
    movie.save(str(path), writer=writer, dpi=dpi)
    plt.close(fig)
    return len(frames)
