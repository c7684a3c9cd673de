"""Figures of the wind runs and plans: Figures 4, 6, 7, the wind orbit, the trade-off, the drogue target."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from cosim.app.plots import plt, save_figure

#: Limit lines drawn on the flight-state panels: check name -> panel.
_LIMIT_PANELS = {
    "bank_deg": "bank",
    "airspeed_min_m_s": "airspeed",
    "airspeed_max_m_s": "airspeed",
    "climb_rate_m_s": "climb",
    "longitudinal_acceleration_m_s2": "acceleration",
}


def plot_wind_orbit(result: Any, path: Path, title: str = "") -> Path:
    """The optimised wind orbit against the plain one: paths, the drogue's height, the flight state.

    Parameters
    ----------
    result : cosim.planning.wind_orbit.WindOrbit
    path : Path
        PNG file to write.
    title : str
    """
    plain, best = result.start_state, result.state
    fig = plt.figure(figsize=(13, 8.5))
    grid = fig.add_gridspec(3, 3)
    top = fig.add_subplot(grid[:2, 0])
    for state, label in ((plain, "plain"), (best, "optimised")):
        tow = state.orbit(state.time_s)[0]
        top.plot(*np.vstack([tow, tow[:1]])[:, :2].T, lw=1.0, label=f"towplane ({label})")
    top.set_aspect("equal", adjustable="datalim")
    top.set_xlabel("east [m]")
    top.set_ylabel("north [m]")
    top.set_title("towplane paths (wind towards +x)")
    top.legend(fontsize=8)
    drogue = fig.add_subplot(grid[:2, 1])
    for state, label in ((plain, "plain"), (best, "optimised")):
        d = np.vstack([state.drogue_m, state.drogue_m[:1]])
        drogue.plot(d[:, 0], d[:, 1], lw=1.0, label=f"drogue ({label})")
    drogue.set_aspect("equal", adjustable="datalim")
    drogue.set_xlabel("east [m]")
    drogue.set_title("drogue tracks, periodic state")
    drogue.legend(fontsize=8)
    height = fig.add_subplot(grid[:2, 2])
    for state, label in ((plain, "plain"), (best, "optimised")):
        z = state.drogue_m[:, 2]
        height.plot(state.time_s - state.time_s[0], z, label=f"{label}: {np.ptp(z):.1f} m peak to peak")
    height.set_xlabel("time in the period [s]")
    height.set_ylabel("drogue altitude [m]")
    height.set_title("the drogue's vertical excursion")
    height.legend(fontsize=8)
    s = result.report.state
    t = s.time_s - s.time_s[0]
    panels = {
        "bank": (fig.add_subplot(grid[2, 0]), np.degrees(np.abs(s.bank_rad)), "|bank| [deg]"),
        "airspeed": (fig.add_subplot(grid[2, 1]), s.airspeed_m_s, "airspeed [m/s]"),
        "climb": (fig.add_subplot(grid[2, 2]), np.abs(s.climb_rate_m_s), "|climb rate| [m/s]"),
    }
    for ax, values, label in panels.values():
        ax.plot(t, values)
        ax.set_xlabel("time in the period [s]")
        ax.set_ylabel(label)
    for name, check in result.report.checks.items():
        panel = _LIMIT_PANELS.get(name)
        if panel in panels and np.ndim(check.limit) == 0:
            color = "r" if name in result.active_limits else "0.5"
            panels[panel][0].axhline(float(check.limit), color=color, ls=":", lw=1)
    for ax in fig.axes:
        ax.grid(True, alpha=0.3)
    active = ", ".join(result.active_limits) or "none"
    summary = (
        f"excursion {result.start_excursion_m:.1f} -> {result.excursion_m:.1f} m "
        f"({100 * result.reduction:.0f} % less); active limits: {active}"
    )
    fig.suptitle(f"{title}: {summary}" if title else summary)
    return save_figure(fig, path)


def plot_drogue_height(log: Any, path: Path, window_s: Sequence[float], title: str = "") -> Path:
    """Paper Figure 4: the drogue's height against its position, and the heights against time.

    Parameters
    ----------
    log : cosim.coupling.runlog.RunLog
    path : Path
        PNG file to write.
    window_s : (float, float)
        The settled revolutions drawn in the height-against-position panels.
    title : str
    """
    c = log.column
    t = c("t_s")
    inside = (t >= window_s[0]) & (t <= window_s[1])
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5))
    (east, north), (tow, drogue) = axes
    east.plot(c("drogue_x_m")[inside], c("drogue_z_m")[inside], lw=1.0)
    east.set_xlabel("drogue east [m]")
    east.set_ylabel("drogue altitude [m]")
    excursion = np.ptp(c("drogue_z_m")[inside]) if np.any(inside) else np.nan
    east.set_title(f"drogue height vs position: excursion {excursion:.1f} m")
    north.plot(c("drogue_y_m")[inside], c("drogue_z_m")[inside], lw=1.0)
    north.set_xlabel("drogue north [m]")
    north.set_title(f"over t = {window_s[0]:.0f} .. {window_s[1]:.0f} s")
    tow.plot(t, c("hitch_z_m"))
    tow.set_ylabel("tow-point altitude [m]")
    tow.set_xlabel("time [s]")
    tow.set_title("towplane height")
    drogue.plot(t, c("drogue_z_m"))
    drogue.axvspan(window_s[0], window_s[1], color="0.9", zorder=0)
    drogue.set_ylabel("drogue altitude [m]")
    drogue.set_xlabel("time [s]")
    drogue.set_title("drogue height vs time (metrics window shaded)")
    for ax in axes.ravel():
        ax.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title)
    return save_figure(fig, path)


def plot_wind_switch(log: Any, path: Path, switch: dict[str, float], title: str = "") -> Path:
    """Paper Figure 6: the drogue's height with the optimised orbit switched on part-way.

    Parameters
    ----------
    log : cosim.coupling.runlog.RunLog
    path : Path
        PNG file to write.
    switch : dict
        ``switch_s`` and the predicted (prescribed-motion) and flown excursions before and after
        (:meth:`cosim.coupling.periodic_run.PeriodicRun.report`).
    title : str
    """
    c = log.column
    t = c("t_s")
    fig, (drogue, tow) = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    drogue.plot(t, c("drogue_z_m"), lw=1.0, label="drogue (this run)")
    drogue.axvline(switch["switch_s"], color="k", ls="--", lw=1, label="optimised orbit switched on")
    drogue.set_ylabel("drogue altitude [m]")
    drogue.set_title(
        f"excursion: plain {switch['plain_excursion_flown_m']:.0f} m in this run "
        f"({switch['plain_excursion_predicted_m']:.0f} m periodic state), optimised "
        f"{switch['optimised_excursion_flown_m']:.0f} m in this run "
        f"({switch['optimised_excursion_predicted_m']:.0f} m periodic state)",
        fontsize=10,
    )
    drogue.legend(fontsize=8)
    tow.plot(t, c("hitch_z_m"), lw=1.0)
    tow.axvline(switch["switch_s"], color="k", ls="--", lw=1)
    tow.set_ylabel("tow-point altitude [m]")
    tow.set_xlabel("time [s]")
    for ax in (drogue, tow):
        ax.grid(True, alpha=0.3)
    fig.suptitle(title or "paper Figure 6: the drogue's height, optimised orbit switched on part-way")
    return save_figure(fig, path)


def plot_drogue_target(log: Any, path: Path, target: dict[str, Any], title: str = "") -> Path:
    """Top view of a run with ``[drogue] target_m``: the tracks, the revolution means and the target.

    Parameters
    ----------
    log : cosim.coupling.runlog.RunLog
    path : Path
        PNG file to write.
    target : dict
        :func:`cosim.coupling.metrics.target_report` (``summary.json`` -> ``drogue_target``).
    title : str
    """
    c = log.column
    goal = np.asarray(target["target_m"], float)
    predicted = np.asarray(target["predicted_mean_m"][:2], float)
    means = np.asarray(target["flown_means_m"], float).reshape(-1, 3)[:, :2]
    fig, (whole, track, near, miss) = plt.subplots(1, 4, figsize=(21, 5.5))
    for ax in (whole, track, near):
        if ax is whole:
            ax.plot(c("hitch_x_m"), c("hitch_y_m"), lw=0.8, color="0.55", label="towplane (tow point)")
        ax.plot(c("drogue_x_m"), c("drogue_y_m"), lw=0.8, color="C0", label="drogue")
        ax.plot(*means.T, "o", ms=4, color="C1", label="drogue mean, each revolution")
        ax.plot(*predicted, "x", ms=10, mew=2, color="C3", label="predicted mean (prescribed motion)")
        ax.plot(*goal, "+", ms=16, mew=2, color="k", label="target")
        ax.set_aspect("equal", adjustable="box" if ax is near else "datalim")
        ax.set_xlabel("east [m]")
        ax.grid(True, alpha=0.3)
    whole.set_ylabel("north [m]")
    whole.set_title("top view")
    whole.legend(fontsize=8)
    track.set_title("the drogue's track")
    span = max(3.0, 1.5 * float(np.max(np.hypot(*(means - goal).T), initial=0.0)))
    near.set_xlim(goal[0] - span, goal[0] + span)
    near.set_ylim(goal[1] - span, goal[1] + span)
    near.set_title("the revolution means near the target")
    distances = target["flown_to_target_per_revolution_m"]
    miss.plot(np.arange(1, len(distances) + 1), distances, "o-", color="C1")
    miss.xaxis.set_major_locator(plt.MaxNLocator(integer=True))
    miss.set_xlabel("revolution")
    miss.set_ylabel("drogue mean's distance from the target [m]")
    miss.set_title(
        f"predicted {target['predicted_to_target_m']:.3f} m; flown, last {target['flown_to_target_m']:.2f} m"
    )
    miss.grid(True, alpha=0.3)
    fig.suptitle(title or "the drogue over its target")
    return save_figure(fig, path)


def plot_tradeoff(rows: Sequence[dict[str, Any]], path: Path, title: str = "") -> Path:
    """Excursion and circle deviation of the optimised orbit against the bank and climb-rate limits.

    Parameters
    ----------
    rows : sequence of dict
        One per optimisation: ``sweep`` ("bank" or "climb"), ``wind_scale``, ``bank_limit_deg``,
        ``climb_limit_m_s``, ``excursion_m``, ``circle_deviation_rms_m``, ``plain_excursion_m``,
        ``feasible``.
    path : Path
        PNG file to write.
    title : str
    """
    fig, axes = plt.subplots(2, 2, figsize=(11, 8), sharex="col")
    scales = sorted({r["wind_scale"] for r in rows})
    for col, (sweep, key, label) in enumerate(
        (
            ("bank", "bank_limit_deg", "bank limit [deg]"),
            ("climb", "climb_limit_m_s", "climb-rate limit [m/s]"),
        )
    ):
        for scale in scales:
            these = sorted(
                (r for r in rows if r["sweep"] == sweep and r["wind_scale"] == scale), key=lambda r: r[key]
            )
            if not these:
                continue
            x = [r[key] for r in these]
            line = axes[0, col].plot(x, [r["excursion_m"] for r in these], "o-", label=f"{scale:g} x wind")[0]
            axes[0, col].axhline(these[0]["plain_excursion_m"], color=line.get_color(), ls=":", lw=1)
            axes[1, col].plot(x, [r["circle_deviation_rms_m"] for r in these], "o-", color=line.get_color())
            bad = [r for r in these if not r["feasible"]]
            if bad:
                axes[0, col].plot([r[key] for r in bad], [r["excursion_m"] for r in bad], "rx", ms=9)
        axes[1, col].set_xlabel(label)
    axes[0, 0].set_ylabel("drogue excursion [m] (dotted: plain orbit)")
    axes[1, 0].set_ylabel("deviation from a horizontal circle [m rms]")
    axes[0, 0].set_title("against the bank limit (climb 5 m/s)")
    axes[0, 1].set_title("against the climb-rate limit (bank 45 deg)")
    axes[0, 0].legend(fontsize=8)
    for ax in axes.ravel():
        ax.grid(True, alpha=0.3)
        ax.set_ylim(bottom=0)
    fig.suptitle(title or "optimised wind orbit: what each limit costs (prescribed motion, periodic state)")
    return save_figure(fig, path)


def plot_perfect_circle(summary: dict[str, Any], tow: np.ndarray, drogue: np.ndarray, state: Any, report: Any,
                        path: Path) -> Path:  # fmt: skip
    """Paper Figure 7: the towplane path that a perfect drogue circle needs in the wind.

    Parameters
    ----------
    summary : dict
        The plan's summary (replay error, violated limits).
    tow : numpy.ndarray, shape (k, 3)
        One period of the towplane path.
    drogue : numpy.ndarray, shape (m, 3)
        The drogue in the independent replay.
    state : cosim.planning.limits.FlightState
        The point-mass flight state along `tow`.
    report : cosim.planning.limits.LimitsReport
    path : Path
        PNG file to write.
    """
    fig = plt.figure(figsize=(13, 8))
    grid = fig.add_gridspec(2, 3)
    view = fig.add_subplot(grid[:, 0], projection="3d")
    loop = np.vstack([tow, tow[:1]])
    view.plot(loop[:, 0], loop[:, 1], loop[:, 2], lw=1.2, label="towplane path")
    view.plot(drogue[:, 0], drogue[:, 1], drogue[:, 2], lw=1.2, label="drogue (replay)")
    view.set_xlabel("x east [m]")
    view.set_ylabel("y north [m]")
    view.set_zlabel("z [m]")
    view.legend(fontsize=8)
    top = fig.add_subplot(grid[0, 1])
    top.plot(loop[:, 0], loop[:, 1], lw=1.0, label="towplane")
    top.plot(drogue[:, 0], drogue[:, 1], lw=1.0, label="drogue")
    top.set_aspect("equal", adjustable="datalim")
    top.set_xlabel("east [m]")
    top.set_ylabel("north [m]")
    top.set_title("top view (wind towards +x)")
    top.legend(fontsize=8)
    side = fig.add_subplot(grid[0, 2])
    side.plot(loop[:, 0], loop[:, 2], lw=1.0)
    side.set_xlabel("east [m]")
    side.set_ylabel("towplane altitude [m]")
    side.set_title("towplane height vs position")
    t = state.time_s - state.time_s[0]
    speed = fig.add_subplot(grid[1, 1])
    speed.plot(t, state.airspeed_m_s)
    bank = fig.add_subplot(grid[1, 2])
    bank.plot(t, np.degrees(np.abs(state.bank_rad)))
    for ax, names in ((speed, ("airspeed_min_m_s", "airspeed_max_m_s")), (bank, ("bank_deg",))):
        for name in names:
            check = report.checks.get(name)
            if check is not None and np.ndim(check.limit) == 0:
                ax.axhline(float(check.limit), color="r", ls=":", lw=1)
        ax.set_xlabel("time in the period [s]")
    speed.set_ylabel("airspeed [m/s] (limits dotted)")
    bank.set_ylabel("|bank| [deg] (limit dotted)")
    for ax in (top, side, speed, bank):
        ax.grid(True, alpha=0.3)
    violated = ", ".join(summary["violated_limits"]) or "none"
    fig.suptitle(
        f"paper Figure 7: towplane path for a perfect {summary['circle']['radius_m']:g} m drogue circle; "
        f"replay error {summary['replay_error_max_m']:.2g} m; violated: {violated}",
        fontsize=10,
    )
    return save_figure(fig, path)
