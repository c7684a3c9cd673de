"""What is measured from a run: circle fits over whole revolutions and the summary metrics.

Metrics (:func:`run_metrics`) are measured over the last full revolutions of the run:
the drogue radius and centre by a least-squares circle fit (:func:`fit_circle`) and the
drogue's peak-to-peak altitude over the same window. :func:`revolution_drift` says how settled a
periodic run is (the drogue's mean position per revolution and its change).
"""

from __future__ import annotations

import math

import numpy as np

from cosim.coupling.runlog import RunLog
from cosim.planning.circle_fit import CircleFit, fit_circle

__all__ = ["CircleFit", "fit_circle", "revolution_drift", "revolution_window", "run_metrics"]


def revolution_window(
    time_s: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    *,
    settle_s: float = 0.0,
    max_revolutions: int = 3,
) -> tuple[np.ndarray, int]:
    """The samples covering the last whole revolutions of a circling point.

    The phase is measured about a circle fitted to the samples after `settle_s`, unwrapped, and
    the window is the last ``k`` whole turns (``1 <= k <= max_revolutions``) ending at the last
    sample. If less than one turn is available after `settle_s`, all those samples are used and
    ``k = 0`` is returned.

    Returns
    -------
    mask : numpy.ndarray of bool
        Samples in the window.
    revolutions : int
        Whole revolutions in the window (0 if less than one was available).
    """
    t = np.asarray(time_s, float)
    after = t >= t[0] + settle_s if t.size else np.zeros(0, bool)
    if np.count_nonzero(after) < 3:
        return np.ones_like(t, bool), 0
    fit = fit_circle(np.asarray(x)[after], np.asarray(y)[after])
    phase = np.unwrap(np.arctan2(np.asarray(y) - fit.center_m[1], np.asarray(x) - fit.center_m[0]))
    turned = np.abs(phase - phase[-1])
    available = int(np.max(turned[after]) // (2 * math.pi))
    k = min(available, int(max_revolutions))
    if k < 1:
        return after, 0
    return after & (turned <= 2 * math.pi * k + 1e-12), k


# --------------------------------------------------------------------------- metrics
def run_metrics(
    log: RunLog,
    *,
    settle_s: float = 0.0,
    max_revolutions: int = 3,
    wall_time_s: float | None = None,
    status: str = "completed",
) -> dict[str, object]:
    """The summary numbers of a run.

    The window is the last whole revolutions of the towplane (the drogue circles at the same
    rate in a relative equilibrium, and the towplane's large circle gives a clean phase).

    Returns
    -------
    dict
        ``status``, ``duration_s``, ``drogue_radius_m``, ``drogue_center_m`` [x, y],
        ``drogue_altitude_excursion_m``, ``drogue_mean_altitude_m``, ``window_s`` [start, end],
        ``revolutions``, ``towplane_radius_m``, ``towplane_center_m``, ``max_bank_deg``,
        ``min_airspeed_m_s``, ``max_airspeed_m_s``, ``max_tension_N``, ``realtime_factor``.
    """
    t = log.column("t_s")
    out: dict[str, object] = {"status": status, "duration_s": float(t[-1] - t[0]) if len(t) else 0.0}
    nan = float("nan")
    if len(t) >= 3 and np.all(np.isfinite(log.column("drogue_x_m"))):
        mask, revs = revolution_window(
            t, log.column("hitch_x_m"), log.column("hitch_y_m"), settle_s=settle_s,
            max_revolutions=max_revolutions,
        )  # fmt: skip
        drogue = fit_circle(log.column("drogue_x_m")[mask], log.column("drogue_y_m")[mask])
        tow = fit_circle(log.column("hitch_x_m")[mask], log.column("hitch_y_m")[mask])
        z = log.column("drogue_z_m")[mask]
        out.update(
            drogue_radius_m=drogue.radius_m,
            drogue_center_m=list(drogue.center_m),
            drogue_fit_rms_m=drogue.rms_m,
            drogue_altitude_excursion_m=float(np.max(z) - np.min(z)),
            drogue_mean_altitude_m=float(np.mean(z)),
            towplane_radius_m=tow.radius_m,
            towplane_center_m=list(tow.center_m),
            window_s=[float(t[mask][0]), float(t[mask][-1])],
            revolutions=revs,
        )
    else:
        out.update(
            drogue_radius_m=nan, drogue_center_m=[nan, nan], drogue_fit_rms_m=nan,
            drogue_altitude_excursion_m=nan, drogue_mean_altitude_m=nan, towplane_radius_m=nan,
            towplane_center_m=[nan, nan], window_s=[nan, nan], revolutions=0,
        )  # fmt: skip

    def finite_extreme(name: str, fn) -> float:
        col = log.column(name) if len(t) else np.zeros(0)
        col = col[np.isfinite(col)]
        return float(fn(col)) if col.size else nan

    out["max_bank_deg"] = finite_extreme("bank_deg", lambda c: np.max(np.abs(c)))
    out["min_airspeed_m_s"] = finite_extreme("airspeed_m_s", np.min)
    out["max_airspeed_m_s"] = finite_extreme("airspeed_m_s", np.max)
    out["max_tension_N"] = finite_extreme("tension_top_N", np.max)
    duration = float(out["duration_s"])
    out["wall_time_s"] = nan if wall_time_s is None else float(wall_time_s)
    out["realtime_factor"] = duration / wall_time_s if wall_time_s else nan
    return out




# --------------------------------------------------------------------------- settling
def revolution_drift(
    log: RunLog, period_s: float, *, start_s: float = 0.0, end_s: float | None = None
) -> dict[str, object]:
    """How settled a periodic run is: the drogue's mean position over each revolution and its drift.

    Revolution k covers ``[start_s + k T, start_s + (k + 1) T)`` with T = `period_s` (the period
    of the towplane's path), up to `end_s` (default: the end of the log). In a periodic state the
    mean position repeats; the drift of revolution k is the distance between the means of
    revolutions k - 1 and k.

    Returns
    -------
    dict
        ``period_s``, ``revolution_start_s`` (list), ``drogue_mean_m`` (list of [x, y, z]),
        ``drogue_excursion_m`` (peak-to-peak altitude per revolution), ``drift_m`` (one per
        revolution after the first), ``first_drift_m`` and ``max_drift_m`` (NaN with fewer than two
        revolutions).
    """
    t = log.column("t_s")
    end = float(t[-1]) if end_s is None else min(float(end_s), float(t[-1]))
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    count = int((end - start_s + 0.5 * dt) // period_s) if period_s > 0 else 0
    drogue = np.stack([log.column(f"drogue_{axis}_m") for axis in "xyz"], axis=1)
    starts, means, excursions = [], [], []
    for k in range(max(count, 0)):
        t0 = start_s + k * period_s
        inside = (t >= t0 - 1e-9) & (t < t0 + period_s - 1e-9)
        samples = int(np.count_nonzero(inside))
        if samples < 2:
            break
        # the mean over exactly one period: the record interpolated at the midpoints of equal parts
        grid = t0 + (np.arange(samples) + 0.5) * (period_s / samples)
        resampled = np.stack([np.interp(grid, t, drogue[:, i]) for i in range(3)], axis=1)
        starts.append(t0)
        means.append(resampled.mean(axis=0))
        excursions.append(float(np.ptp(drogue[inside, 2])))
    drift = [float(np.linalg.norm(b - a)) for a, b in zip(means[:-1], means[1:], strict=True)]
    nan = float("nan")
    return {
        "period_s": float(period_s),
        "revolution_start_s": starts,
        "drogue_mean_m": [[float(x) for x in m] for m in means],
        "drogue_excursion_m": excursions,
        "drift_m": drift,
        "first_drift_m": drift[0] if drift else nan,
        "max_drift_m": max(drift) if drift else nan,
    }
