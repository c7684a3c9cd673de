"""Matplotlib figures: cable shapes, paths, time histories.

Figures are written to files with the non-interactive Agg backend.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def save_figure(fig, path: Path, dpi: int = 110) -> Path:
    """Lay out `fig`, write it as PNG to `path` (creating its folder), close it; returns the path."""
    fig.tight_layout()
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


def plot_run(log, directory: Path, title: str = "") -> dict[str, Path]:
    """The figures of a co-simulation run.

    Parameters
    ----------
    log : cosim.coupling.runlog.RunLog
    directory : Path
        Where to write the PNG files.
    title : str

    Returns
    -------
    dict
        Figure name -> file: ``top_view``, ``side_view``, ``drogue_altitude``, ``tension``,
        ``bank_airspeed``, ``cable_3d``.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    c = log.column
    t = c("t_s")
    times, shapes = log.shapes()
    out: dict[str, Path] = {}

    def save(fig, name: str) -> None:
        if title:
            fig.suptitle(title)
        out[name] = save_figure(fig, directory / f"{name}.png")

    fig, ax = plt.subplots(figsize=(6.5, 6))
    ax.plot(c("hitch_x_m"), c("hitch_y_m"), lw=0.8, label="tow point")
    ax.plot(c("drogue_x_m"), c("drogue_y_m"), lw=0.8, label="drogue")
    ax.plot(c("drogue_x_m")[-1:], c("drogue_y_m")[-1:], "ro")
    ax.set_xlabel("x east [m]")
    ax.set_ylabel("y north [m]")
    ax.set_title("top view")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend()
    save(fig, "top_view")

    fig, ax = plt.subplots(figsize=(7, 6))
    for k in range(len(times)):
        ax.plot(shapes[k, :, 0], shapes[k, :, 2], color="0.7", lw=0.5)
    if len(times):
        ax.plot(shapes[-1, :, 0], shapes[-1, :, 2], "k.-", lw=1.0, label=f"cable at t = {times[-1]:.0f} s")
    ax.plot(c("hitch_x_m"), c("hitch_z_m"), lw=0.8, label="tow point")
    ax.plot(c("drogue_x_m"), c("drogue_z_m"), lw=0.8, label="drogue")
    ax.set_xlabel("x east [m]")
    ax.set_ylabel("altitude [m]")
    ax.set_title("side view (looking north)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, "side_view")

    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(t, c("drogue_z_m"))
    ax.set_xlabel("time [s]")
    ax.set_ylabel("drogue altitude [m]")
    ax.grid(True, alpha=0.3)
    save(fig, "drogue_altitude")

    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(t, c("tension_top_N"))
    ax.set_xlabel("time [s]")
    ax.set_ylabel("top-link tension [N]")
    ax.grid(True, alpha=0.3)
    save(fig, "tension")

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    a1.plot(t, c("bank_deg"))
    a1.set_ylabel("bank [deg]")
    a1.grid(True, alpha=0.3)
    a2.plot(t, c("airspeed_m_s"))
    a2.set_ylabel("true airspeed [m/s]")
    a2.set_xlabel("time [s]")
    a2.grid(True, alpha=0.3)
    save(fig, "bank_airspeed")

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
