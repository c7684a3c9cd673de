"""What is measured from a run: circle fits over whole revolutions, tracking, and the summary metrics.

- :func:`run_metrics`: over the last full revolutions of the run, the drogue radius and centre by
  a least-squares circle fit (:func:`fit_circle`) and the drogue's peak-to-peak altitude. The fit
  is judged (:func:`judge_circle`): its residual against the radius, and, fitted revolution by
  revolution, the drift of the centre and the spread of the radius. A poor fit has no radius; a
  drifting circle is reported as not settled.
- :func:`path_tracking`: the tow point against its plan at the log's times, split along-track,
  cross-track (positive left) and vertical in the plan's horizontal track axes, and the drogue's
  distance from its planned path.
- :func:`orbit_tracking`: the tow point's radial and vertical distance from the orbit it flies,
  and the drogue's from the equilibrium's circle.
- :func:`revolution_drift`: how settled a periodic run is (the drogue's mean position per
  revolution and its change).
- :func:`target_report`: those revolution means against ``[drogue] target_m`` and the prediction.

The circle fit itself is :func:`cosim.planning.circle_fit.fit_circle` (re-exported here).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from cosim.coupling.runlog import RunLog
from cosim.physics.atmosphere import WindField
from cosim.planning.circle_fit import CircleFit, fit_circle
from cosim.planning.drogue_target import TargetPlacement
from cosim.planning.flatness import HermiteTrajectory
from cosim.planning.planned_path import PlannedPath

#: A circle fit whose RMS radial residual exceeds this fraction of its radius is a poor fit.
POOR_FIT_RELATIVE = 0.05
#: A drogue that turns less than this fraction of the towplane's revolutions about the fitted
#: centre is not circling it (a drifting drogue's arc fits a huge circle with a small residual).
MIN_TURNS_FRACTION = 0.9
#: A circle whose per-revolution fits move (centre) or change (radius) by more than this fraction
#: of the radius, or this many metres if that is more, has not settled.
SETTLED_RELATIVE = 0.01
SETTLED_ABSOLUTE_M = 0.01

__all__ = [
    "CircleFit",
    "CircleJudgement",
    "OrbitTracking",
    "PathTracking",
    "fit_circle",
    "judge_circle",
    "mean_offsets",
    "orbit_tracking",
    "path_tracking",
    "revolution_drift",
    "revolution_window",
    "run_metrics",
]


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


@dataclass(frozen=True)
class CircleJudgement:
    """How much a drogue circle fit can be trusted (:func:`judge_circle`).

    Attributes
    ----------
    status : {"settled", "not_settled", "poor_fit", "too_short"}
    reason : str
        One line, empty when settled.
    fit_rms_m : float
        RMS radial residual of the fit over the window.
    center_drift_m : float
        Distance between the centres fitted to the first and the last revolution of the window.
    radius_spread_m : float
        Largest minus smallest per-revolution radius.
    revolution_radii_m : tuple of float
    """

    status: str
    reason: str
    fit_rms_m: float
    center_drift_m: float
    radius_spread_m: float
    revolution_radii_m: tuple[float, ...] = field(default=())

    def to_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        return {
            "status": self.status,
            "reason": self.reason,
            "fit_rms_m": self.fit_rms_m,
            "center_drift_m": self.center_drift_m,
            "radius_spread_m": self.radius_spread_m,
            "revolution_radii_m": list(self.revolution_radii_m),
        }


def judge_circle(x: np.ndarray, y: np.ndarray, revolution: np.ndarray, fit: CircleFit) -> CircleJudgement:
    """Judge a circle fit of points (x, y) labelled by whole revolution (0, 1, ...; -1 outside).

    Poor fit: the drogue turns less than :data:`MIN_TURNS_FRACTION` of the revolutions about the
    fitted centre, or the RMS residual is above :data:`POOR_FIT_RELATIVE` of the radius. Not settled: the
    per-revolution centres drift, or the radii spread, by more than :data:`SETTLED_RELATIVE` of the
    radius (:data:`SETTLED_ABSOLUTE_M` at least). Too short: less than one whole revolution.
    """
    x, y, revolution = np.asarray(x, float), np.asarray(y, float), np.asarray(revolution)
    turns = [k for k in range(int(revolution.max()) + 1) if np.count_nonzero(revolution == k) >= 3]
    fits = [fit_circle(x[revolution == k], y[revolution == k]) for k in turns]
    radii = tuple(f.radius_m for f in fits)
    drift = float(np.hypot(*np.subtract(fits[-1].center_m, fits[0].center_m))) if fits else math.nan
    spread = float(max(radii) - min(radii)) if radii else math.nan
    tolerance = max(SETTLED_ABSOLUTE_M, SETTLED_RELATIVE * fit.radius_m)
    inside = revolution >= 0
    angle = np.unwrap(np.arctan2(y[inside] - fit.center_m[1], x[inside] - fit.center_m[0]))
    turned = float(abs(angle[-1] - angle[0]) / (2 * math.pi)) if angle.size > 1 else 0.0
    if fits and turned < MIN_TURNS_FRACTION * len(fits):
        status = "poor_fit"
        reason = (
            f"the drogue does not circle the fitted centre: it turns {turned:.2f} times about it in "
            f"{len(fits)} revolutions of the towplane (fitted radius {fit.radius_m:.4g} m)"
        )
    elif fit.rms_m > POOR_FIT_RELATIVE * fit.radius_m:
        status = "poor_fit"
        reason = (
            f"the drogue track is no circle: fit residual {fit.rms_m:.3g} m against a fitted radius "
            f"{fit.radius_m:.3g} m"
        )
    elif not fits:
        status, reason = "too_short", "less than one whole revolution to fit"
    elif len(fits) > 1 and (drift > tolerance or spread > tolerance):
        status = "not_settled"
        reason = (
            f"over {len(fits)} revolutions the centre drifts {drift:.3g} m and the radius spreads "
            f"{spread:.3g} m (settled: below {tolerance:.3g} m)"
        )
    else:
        status, reason = "settled", ""
    return CircleJudgement(status, reason, fit.rms_m, drift, spread, radii)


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
        ``status``, ``duration_s``, ``drogue_radius_m`` (NaN for a poor fit), ``drogue_center_m``
        [x, y], ``drogue_circle`` (:meth:`CircleJudgement.to_dict`),
        ``drogue_altitude_excursion_m``, ``drogue_mean_altitude_m``, ``window_s`` [start, end],
        ``revolutions``, ``towplane_radius_m``, ``towplane_center_m``, ``max_bank_deg``,
        ``min_airspeed_m_s``, ``max_airspeed_m_s``, ``max_climb_rate_m_s`` (the towplane's largest
        vertical speed, climb or sink), ``initial_tension_N``, ``max_tension_N``, ``realtime_factor``.
    """
    t = log.column("t_s")
    out: dict[str, object] = {"status": status, "duration_s": float(t[-1] - t[0]) if len(t) else 0.0}
    nan = float("nan")
    if len(t) >= 3 and np.all(np.isfinite(log.column("drogue_x_m"))):
        mask, revs = revolution_window(
            t, log.column("hitch_x_m"), log.column("hitch_y_m"), settle_s=settle_s,
            max_revolutions=max_revolutions,
        )  # fmt: skip
        dx, dy = log.column("drogue_x_m")[mask], log.column("drogue_y_m")[mask]
        drogue = fit_circle(dx, dy)
        tow = fit_circle(log.column("hitch_x_m")[mask], log.column("hitch_y_m")[mask])
        z = log.column("drogue_z_m")[mask]
        hx, hy = log.column("hitch_x_m")[mask], log.column("hitch_y_m")[mask]
        phase = np.unwrap(np.arctan2(hy - tow.center_m[1], hx - tow.center_m[0]))
        turned = np.abs(phase - phase[0])
        revolution = np.where(turned < 2 * math.pi * revs, np.floor(turned / (2 * math.pi)), -1)
        judgement = judge_circle(dx, dy, revolution, drogue)
        out.update(
            drogue_radius_m=drogue.radius_m if judgement.status != "poor_fit" else nan,
            drogue_circle=judgement.to_dict(),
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
            drogue_circle={"status": "too_short", "reason": "no drogue track to fit"},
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
    out["max_climb_rate_m_s"] = finite_extreme("vz_m_s", lambda c: np.max(np.abs(c)))
    out["max_tension_N"] = finite_extreme("tension_top_N", np.max)
    out["initial_tension_N"] = float(log.column("tension_top_N")[0]) if len(t) else nan
    duration = float(out["duration_s"])
    out["wall_time_s"] = nan if wall_time_s is None else float(wall_time_s)
    out["realtime_factor"] = duration / wall_time_s if wall_time_s else nan
    return out


# --------------------------------------------------------------------------- tracking
def _stats(values: np.ndarray) -> tuple[float, float]:
    """RMS and largest magnitude of a series (NaN for an empty one)."""
    v = np.asarray(values, float)
    if v.size == 0:
        return math.nan, math.nan
    return float(np.sqrt(np.mean(v * v))), float(np.max(np.abs(v)))


@dataclass(frozen=True)
class PathTracking:
    """The flown tow point and drogue against their plan, at the log's times inside the plan.

    Attributes
    ----------
    time_s : numpy.ndarray (k,)
    along_track_m, cross_track_m, vertical_m : numpy.ndarray (k,)
        Tow point minus plan in the plan's horizontal track axes: along (positive ahead of the
        plan), cross (positive left of it) and up.
    drogue_m : numpy.ndarray (k,)
        Distance of the drogue from its planned position.
    """

    time_s: np.ndarray
    along_track_m: np.ndarray
    cross_track_m: np.ndarray
    vertical_m: np.ndarray
    drogue_m: np.ndarray

    @property
    def tow_point_m(self) -> np.ndarray:
        """Distance of the tow point from its planned position."""
        return np.sqrt(self.along_track_m**2 + self.cross_track_m**2 + self.vertical_m**2)

    def summary(self) -> dict[str, object]:
        """RMS and maximum of each error (``summary.json``'s ``tracking``)."""
        tow: dict[str, float] = {}
        parts = (
            ("", self.tow_point_m),
            ("along_track_", self.along_track_m),
            ("cross_track_", self.cross_track_m),
            ("vertical_", self.vertical_m),
        )
        for name, series in parts:
            tow[f"{name}rms_m"], tow[f"{name}max_m"] = _stats(series)
        rms, worst = _stats(self.drogue_m)
        window = [float(self.time_s[0]), float(self.time_s[-1])] if self.time_s.size else [math.nan, math.nan]
        final = float(self.drogue_m[-1]) if self.drogue_m.size else math.nan
        return {
            "against": "plan",
            "window_s": window,
            "tow_point": tow,
            "drogue": {"rms_m": rms, "max_m": worst, "final_m": final},
        }


def path_tracking(log: RunLog, path: PlannedPath) -> PathTracking:
    """The tow point and the drogue of a run against a :class:`PlannedPath` (module docstring).

    The plan's tow point is its quintic Hermite interpolant
    (:class:`cosim.planning.flatness.HermiteTrajectory`),
    its drogue linear between samples; a periodic plan wraps the time, a non-periodic one is
    compared only inside its span.
    """
    t = log.column("t_s")
    t0, t1 = float(path.time_s[0]), float(path.time_s[-1])
    motion = HermiteTrajectory(
        path.time_s, path.tow_position_m, path.tow_velocity_m_s, path.tow_acceleration_m_s2, path.period_s
    )
    if path.period_s is not None:
        inside = np.isfinite(t)
        tp = t0 + np.mod(t - t0, path.period_s)
        time_grid = np.append(path.time_s, t0 + path.period_s)
        wrap = np.vstack([path.drogue_m, path.drogue_m[:1]])
    else:
        inside = (t >= t0) & (t <= t1)
        tp = t
        time_grid, wrap = path.time_s, path.drogue_m
    t, tp = t[inside], tp[inside]
    if t.size == 0:
        empty = np.zeros(0)
        return PathTracking(empty, empty, empty, empty, empty)
    p_ref, v_ref, _ = motion(tp)
    flown = np.column_stack([log.column(f"hitch_{axis}_m")[inside] for axis in "xyz"])
    error = flown - p_ref
    speed = np.hypot(v_ref[:, 0], v_ref[:, 1])
    speed = np.where(speed > 0, speed, 1.0)
    tx, ty = v_ref[:, 0] / speed, v_ref[:, 1] / speed
    along = error[:, 0] * tx + error[:, 1] * ty
    cross = -error[:, 0] * ty + error[:, 1] * tx
    drogue_ref = np.column_stack([np.interp(tp, time_grid, wrap[:, i]) for i in range(3)])
    drogue = np.column_stack([log.column(f"drogue_{axis}_m")[inside] for axis in "xyz"])
    return PathTracking(t, along, cross, error[:, 2], np.linalg.norm(drogue - drogue_ref, axis=1))


@dataclass(frozen=True)
class OrbitTracking:
    """The flown tow point against its orbit and the drogue against the equilibrium's circle.

    Attributes
    ----------
    time_s : numpy.ndarray (k,)
    radial_m, vertical_m : numpy.ndarray (k,)
        Tow point: distance from the orbit's axis minus its radius; altitude minus the orbit's
        (with a tilted orbit's schedule) at the tow point's azimuth.
    drogue_radial_m, drogue_vertical_m : numpy.ndarray (k,)
        Drogue: distance from the orbit's axis minus the equilibrium's drogue radius; altitude
        minus the equilibrium's (calm air: in wind the drogue is carried away from it).
    """

    time_s: np.ndarray
    radial_m: np.ndarray
    vertical_m: np.ndarray
    drogue_radial_m: np.ndarray
    drogue_vertical_m: np.ndarray

    def summary(self) -> dict[str, object]:
        """RMS and maximum of each error (``summary.json``'s ``tracking``)."""
        out: dict[str, object] = {"against": "orbit"}
        groups = (
            ("tow_point", (("radial", self.radial_m), ("vertical", self.vertical_m))),
            ("drogue", (("radial", self.drogue_radial_m), ("vertical", self.drogue_vertical_m))),
        )
        for key, pairs in groups:
            part: dict[str, float] = {}
            for name, series in pairs:
                part[f"{name}_rms_m"], part[f"{name}_max_m"] = _stats(series)
            out[key] = part
        return out


def orbit_tracking(log: RunLog, geometry, equilibrium) -> OrbitTracking:
    """The tow point against its orbit (:class:`cosim.coupling.hosts.OrbitGeometry`), the drogue its own."""
    t = log.column("t_s")
    cx, cy = geometry.center_m
    hx, hy, hz = (log.column(f"hitch_{axis}_m") for axis in "xyz")
    theta = np.arctan2(hy - cy, hx - cx)
    altitude = geometry.altitude_m + geometry.tilt_amplitude_m * np.cos(theta - geometry.tilt_phase_rad)
    dx, dy, dz = (log.column(f"drogue_{axis}_m") for axis in "xyz")
    return OrbitTracking(
        time_s=t.copy(),
        radial_m=np.hypot(hx - cx, hy - cy) - geometry.radius_m,
        vertical_m=hz - altitude,
        drogue_radial_m=np.hypot(dx - cx, dy - cy) - equilibrium.drogue_radius_m,
        drogue_vertical_m=dz - equilibrium.drogue_altitude_m,
    )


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


def mean_offsets(mean_m, center_m: tuple[float, float], wind: WindField) -> dict[str, float]:
    """A drogue's mean position as offsets from its orbit's centre along and across the wind.

    ``downwind_m`` is along the wind at the point's altitude (east in calm air), ``crosswind_m``
    across it, positive to the left of the downwind direction (90 deg anticlockwise from it seen
    from above), ``altitude_m`` the mean altitude.
    """
    x, y, z = (float(c) for c in mean_m)
    w = np.asarray(wind.velocity(z), float) if math.isfinite(z) else np.zeros(3)
    speed = float(np.hypot(w[0], w[1]))
    ex, ey = (w[0] / speed, w[1] / speed) if speed > 0 else (1.0, 0.0)
    dx, dy = x - center_m[0], y - center_m[1]
    return {"downwind_m": float(dx * ex + dy * ey), "crosswind_m": float(-dx * ey + dy * ex), "altitude_m": z}


def target_report(log: RunLog, placement: TargetPlacement) -> dict[str, object]:
    """The drogue against its ``[drogue] target_m``: predicted and flown revolution means, distances.

    The flown means are those of :func:`revolution_drift` over the plan's period from t = 0 (the
    run starts in the path's periodic state or equilibrium). ``flown_to_target_m`` is the last
    whole revolution's horizontal distance from the target, ``flown_to_target_max_m`` the
    largest after the first revolution (the settled ones; NaN with fewer than two) and
    ``flown_to_target_rms_m`` their root mean square (the figure of merit in turbulence).
    """
    target = np.asarray(placement.target_m, float)
    means = revolution_drift(log, placement.period_s)["drogue_mean_m"]
    distances = [float(np.hypot(*(np.asarray(m[:2]) - target))) for m in means]
    settled = distances[1:]
    nan = float("nan")
    last = means[-1] if means else [nan, nan, nan]
    return {
        **placement.to_dict(),
        "flown_means_m": means,
        "flown_to_target_per_revolution_m": distances,
        "flown_mean_m": [float(x) for x in last],
        "flown_to_target_m": distances[-1] if distances else nan,
        "flown_to_target_max_m": max(settled) if settled else nan,
        "flown_to_target_rms_m": float(np.sqrt(np.mean(np.square(settled)))) if settled else nan,
    }
