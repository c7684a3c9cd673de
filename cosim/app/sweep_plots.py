"""A sweep's figures: heat maps of its metrics over two of its parameters."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from cosim.app.output import safe_name
from cosim.app.plots import plt, save_figure
from cosim.app.progress import log
from cosim.app.sweep_files import CaseStatus

__all__ = ["DEFAULT_PLOT_METRICS", "plot_sweep"]

#: The metrics drawn when the sweep file's ``[plot]`` names none.
DEFAULT_PLOT_METRICS = ("drogue_radius_m", "drogue_altitude_excursion_m")


def plot_sweep(
    rows: list[Mapping[str, str]],
    output: Path,
    *,
    name: str,
    parameters: Sequence[str],
    grid_keys: Sequence[str],
    plot: Mapping[str, object],
    metrics: Sequence[str],
) -> list[Path]:
    """Heat maps of the plot metrics over the two plot axes; returns the files written.

    Parameters
    ----------
    rows : list of dict
        The rows of ``results.csv``.
    output : Path
        Where the PNG files go.
    name : str
        The sweep's name (the figures' titles).
    parameters, grid_keys : sequence of str
        Every parameter of the sweep, and those of its grid (preferred as the axes).
    plot : mapping
        The sweep file's ``[plot]`` table (``x``, ``y``, ``metrics``).
    metrics : sequence of str
        The sweep's metric columns.
    """
    axes = [plot.get("x"), plot.get("y")]
    varying = [k for k in parameters if len({r.get(k) for r in rows}) > 1]
    if axes[0] is None or axes[1] is None:
        candidates = [k for k in grid_keys if k in varying] + [k for k in varying if k not in grid_keys]
        if len(candidates) < 2:
            return []
        axes = candidates[:2]
    others = [k for k in varying if k not in axes]
    if others:
        log(f"sweep plots: {', '.join(others)} also vary; plotting their first value only")
        first = {k: rows[0].get(k) for k in others}
        rows = [r for r in rows if all(r.get(k) == v for k, v in first.items())]
    names = [m for m in plot.get("metrics", DEFAULT_PLOT_METRICS) if m in metrics]
    written = []
    for metric in names:
        target = output / f"sweep_{safe_name(metric)}.png"
        if _heat_map(rows, axes[0], axes[1], metric, target, name):
            written.append(target)
    return written


def _heat_map(
    rows: list[Mapping[str, str]], x_key: str, y_key: str, metric: str, target: Path, title: str
) -> bool:

    def number(text: str | None) -> float:
        try:
            return float(text) if text not in (None, "") else math.nan
        except ValueError:
            return math.nan

    xs = sorted({v for v in (number(r.get(x_key)) for r in rows) if math.isfinite(v)})
    ys = sorted({v for v in (number(r.get(y_key)) for r in rows) if math.isfinite(v)})
    if not xs or not ys:
        return False
    values = np.full((len(ys), len(xs)), np.nan)
    status = np.full((len(ys), len(xs)), "", dtype=object)
    for r in rows:
        x, y = number(r.get(x_key)), number(r.get(y_key))
        if x in xs and y in ys:
            i, j = ys.index(y), xs.index(x)
            values[i, j] = number(r.get(metric))
            status[i, j] = r.get("status", "")
    if not np.any(np.isfinite(values)) and not np.any(status != CaseStatus.OK):
        return False
    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    mesh = ax.pcolormesh(xs, ys, np.ma.masked_invalid(values), shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=metric)
    for i, y in enumerate(ys):
        for j, x in enumerate(xs):
            if np.isfinite(values[i, j]):
                ax.text(x, y, f"{values[i, j]:.3g}", ha="center", va="center", fontsize=7, color="w")
            if status[i, j] == CaseStatus.INFEASIBLE:
                ax.plot(x, y, "s", ms=22, mfc="none", mec="orange", mew=1.5)
            elif status[i, j] in (CaseStatus.INVALID, CaseStatus.STOPPED, CaseStatus.ERROR):
                ax.plot(x, y, "x", ms=14, color="red", mew=2)
    ax.plot([], [], "s", mfc="none", mec="orange", label="infeasible")
    ax.plot([], [], "x", color="red", label="failed")
    ax.legend(loc="upper left", fontsize=8, framealpha=0.8)
    ax.set_xlabel(x_key)
    ax.set_ylabel(y_key)
    ax.set_title(f"{title}: {metric}")
    save_figure(fig, target)
    return True
