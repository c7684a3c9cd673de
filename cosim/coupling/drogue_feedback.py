"""Feedback from the drogue: the towplane path's centre moved in flight by the measured drogue.

``[control] drogue_feedback = true`` (issue 22 item 4; docs/drogue_target.md section 5). Three
parts, and one narrow interface between the simulation and the controller:

- :class:`DrogueSensor`, the only reader of the simulation's true state: it is given a function
  returning the time and the drogue's true position, and hands out :class:`Measurement` objects,
  the position with independent Gaussian noise of ``noise_m`` per axis (seeded).
- :class:`DrogueFeedback`, the controller, which sees nothing but those measurements
  (:meth:`DrogueFeedback.measure`). Its estimate of the drogue's revolution mean is a boxcar over
  exactly one period T of the path (:func:`window_mean`): a periodic response has zero mean over a
  whole period at every harmonic, so the boxcar removes the drogue's periodic motion completely,
  whatever its shape, and averages the noise over T times the rate samples. Once a revolution it
  moves the path's centre: an integral law on (target - estimate) with an internal model of the
  cable's lag (a Smith predictor: the miss less what the model says is still to come of the moves
  made), aiming at a return with the time constant ``response_s``, a step of at most
  ``max_shift_speed_m_s`` T / 1.875.
- :class:`PathOffset`, the path's horizontal move, a sum of C2 quintic blends each lasting one
  revolution (position, velocity and acceleration continuous; a blend of a step s has at most the
  speed 1.875 s / T and the acceleration 5.774 s / T^2, so the bound on a step bounds the added
  velocity). The prescribed host's motion (:class:`ShiftedMotion`) and the JSBSim autopilot's path
  reference (:meth:`cosim.flight.autopilot.Autopilot.set_path_offset`) both add it.

In a wind that depends on altitude only, a horizontal move of the periodic path moves the drogue's
periodic motion with it (:mod:`cosim.planning.drogue_target`); so the plant from the centre to the
drogue's revolution mean has unit gain, with the cable's lag: for the 2250 m cable a first-order
lag of about 170 s behind about 45 s (``scripts/feedback_step_response.py``), the defaults of the
model. The default return of 85 s is a bandwidth of about 0.012 rad/s, five to seven times below
the cable's slow modes (80-100 s periods, 0.063-0.079 rad/s); docs/drogue_target.md section 5.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

__all__ = [
    "BLEND_PEAK_ACCELERATION",
    "BLEND_PEAK_SPEED",
    "DrogueFeedback",
    "DrogueSensor",
    "FeedbackConfig",
    "Measurement",
    "PathOffset",
    "ShiftedMotion",
    "window_mean",
]

#: The quintic blend 10 s^3 - 15 s^4 + 6 s^5: peak of its slope (at s = 1/2) and of its curvature.
BLEND_PEAK_SPEED = 1.875
BLEND_PEAK_ACCELERATION = 10.0 / math.sqrt(3.0)


@dataclass(frozen=True)
class FeedbackConfig:
    """The ``[control]`` settings of the drogue feedback (defaults: docs/drogue_target.md section 5).

    Attributes
    ----------
    noise_m : float
        Standard deviation of the measured position's error, per axis [m].
    rate_hz : float
        Measurements per second (at most the frame rate).
    seed : int
        Seed of the measurement noise.
    gain : float
        The integral law's gain per revolution (the share of the predicted miss moved per step).
    max_shift_speed_m_s : float
        Bound on the speed the path's move adds to the towplane [m/s].
    model_lag_s, model_delay_s : float
        The cable's lag in the controller's internal model of the plant (a unit gain, a dead time
        `model_delay_s`, a first-order lag `model_lag_s`); 0 and 0: a plain integral law.
    response_s : float
        The time constant asked of the drogue's response to a miss [s]: the centre is commanded to
        where the model's drogue reaches the wanted place with this time constant (equal to
        `model_lag_s`: the wanted place itself; shorter: a lead, beyond it at first).
    """

    noise_m: float = 2.0
    rate_hz: float = 1.0
    seed: int = 0
    gain: float = 1.0
    max_shift_speed_m_s: float = 2.0
    model_lag_s: float = 170.0
    model_delay_s: float = 45.0
    response_s: float = 85.0

    def to_dict(self) -> dict[str, float]:
        """Plain data."""
        return asdict(self)


@dataclass(frozen=True)
class Measurement:
    """A measured drogue position: the time [s] and the position (ENU) [m]."""

    time_s: float
    position_m: np.ndarray


class DrogueSensor:
    """The drogue measured with Gaussian noise: the only reader of the true state.

    Parameters
    ----------
    read_truth : callable
        ``read_truth() -> (time_s, position_m)``: the simulation's time and true drogue position.
    noise_m : float
        Standard deviation per axis [m].
    seed : int
    """

    def __init__(self, read_truth: Callable[[], tuple[float, np.ndarray]], noise_m: float, seed: int) -> None:
        self._read = read_truth
        self.noise_m = float(noise_m)
        self._rng = np.random.default_rng(seed)

    def __call__(self) -> Measurement:
        """One measurement now."""
        t, p = self._read()
        return Measurement(float(t), np.asarray(p, float) + self.noise_m * self._rng.standard_normal(3))


def window_mean(time_s: np.ndarray, values: np.ndarray, window_s: float) -> np.ndarray | None:
    """The time mean of `values` over exactly the last `window_s` (trapezoids of the samples).

    The window's start is interpolated linearly between the samples around it. None when the
    samples span less than the window.
    """
    t = np.asarray(time_s, float)
    start = t[-1] - window_s
    if t[0] > start + 1e-9 * max(1.0, window_s):
        return None
    x = np.asarray(values, float)
    k = max(0, int(np.searchsorted(t, start, side="right")) - 1)
    t, x = t[k:].copy(), x[k:].copy()
    if t[0] < start and len(t) > 1:
        w = (start - t[0]) / (t[1] - t[0])
        x[0] = x[0] + w * (x[1] - x[0])
        t[0] = start
    area = np.sum(0.5 * (x[1:] + x[:-1]) * np.diff(t)[:, None], axis=0)
    return area / (t[-1] - t[0])


class PathOffset:
    """The path's horizontal move: a sum of quintic blends, each of one duration (module docstring).

    Parameters
    ----------
    blend_s : float
        How long each step takes to blend in [s].
    """

    def __init__(self, blend_s: float) -> None:
        self.blend_s = float(blend_s)
        self.starts: list[float] = []
        self.steps: list[tuple[float, float]] = []
        self._sums: list[tuple[float, float]] = []  # the steps up to each one, summed

    def add(self, start_s: float, step_m: tuple[float, float]) -> None:
        """Blend in a move by `step_m` from `start_s` (after the last step's start)."""
        if self.starts and start_s < self.starts[-1]:
            raise ValueError("steps are added in time order")
        self.starts.append(float(start_s))
        self.steps.append((float(step_m[0]), float(step_m[1])))
        x, y = self._sums[-1] if self._sums else (0.0, 0.0)
        self._sums.append((x + self.steps[-1][0], y + self.steps[-1][1]))

    @property
    def total_m(self) -> tuple[float, float]:
        """The move once every step has blended in."""
        return self._sums[-1] if self._sums else (0.0, 0.0)

    def at(self, t: float) -> tuple[list[float], list[float], list[float]]:
        """The move, its velocity and its acceleration at `t` (three lists of 3 floats; z zero)."""
        T = self.blend_s
        px = py = vx = vy = ax = ay = 0.0
        for k in range(len(self.starts) - 1, -1, -1):  # the latest first: only a few still blend
            s = (t - self.starts[k]) / T
            if s <= 0.0:
                continue
            if s >= 1.0:  # this step and (all of one length, in order) every earlier one are in
                px, py = px + self._sums[k][0], py + self._sums[k][1]
                break
            sx, sy = self.steps[k]
            b = s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
            db = 30.0 * s * s * (1.0 - s) * (1.0 - s) / T
            ddb = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (T * T)
            px, py, vx, vy = px + b * sx, py + b * sy, vx + db * sx, vy + db * sy
            ax, ay = ax + ddb * sx, ay + ddb * sy
        return [px, py, 0.0], [vx, vy, 0.0], [ax, ay, 0.0]

    def arrays(self, time_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`at` at many times: three arrays (k, 3)."""
        rows = [self.at(float(t)) for t in np.asarray(time_s, float).reshape(-1)]
        return tuple(np.array([r[i] for r in rows]).reshape(-1, 3) for i in range(3))  # type: ignore[return-value]


class ShiftedMotion:
    """A tow-point motion ``motion(t) -> (p, v, a)`` moved by a :class:`PathOffset`."""

    def __init__(self, motion: Callable, offset: PathOffset) -> None:
        self.motion, self.offset = motion, offset

    def __call__(self, time_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The moved position, velocity and acceleration at `time_s`."""
        p, v, a = self.motion(time_s)
        d, dv, da = self.offset.arrays(time_s)
        return p + d, v + dv, a + da


class DrogueFeedback:
    """The controller: measured drogue -> revolution mean -> the path's centre (module docstring).

    Parameters
    ----------
    target_m : (float, float)
    period_s : float
        The path's period T: the boxcar's length, the interval between updates and each blend's.
    config : FeedbackConfig
    note : callable, optional
        ``note(line)`` for each correction (the run's log).
    """

    def __init__(self, target_m: tuple[float, float], period_s: float, config: FeedbackConfig,
                 note: Callable[[str], None] | None = None) -> None:  # fmt: skip
        self.target_m = np.asarray(target_m, float)
        self.period_s = float(period_s)
        self.config = config
        self.offset = PathOffset(self.period_s)
        self.note = note
        self.max_step_m = config.max_shift_speed_m_s * self.period_s / BLEND_PEAK_SPEED
        self._t: list[float] = []
        self._x: list[np.ndarray] = []
        self._y: list[np.ndarray] = []  # the internal model's drogue displacement at the same times
        self._model = np.zeros(2)
        self._last_update: float | None = None
        self.corrections: list[dict[str, object]] = []
        self.measurements = 0

    def measure(self, m: Measurement) -> None:
        """Take one measurement; once a revolution after the first, correct the path."""
        self.measurements += 1
        self._advance_model(m.time_s)
        self._t.append(m.time_s)
        self._x.append(np.asarray(m.position_m, float))
        self._y.append(self._model.copy())
        keep = int(self.config.rate_hz * self.period_s) + 3  # one period of samples and its edges
        if len(self._t) > 2 * keep:
            del self._t[:-keep], self._x[:-keep], self._y[:-keep]
        due = self._last_update is None or m.time_s >= self._last_update + self.period_s - 1e-9
        if not due:
            return
        t = np.array(self._t)
        mean = window_mean(t, np.array(self._x), self.period_s)
        if mean is None:
            return
        self._correct(m.time_s, mean, window_mean(t, np.array(self._y), self.period_s))

    def _advance_model(self, t: float) -> None:
        """The internal model to `t`: the path's move, delayed, through the first-order lag."""
        u = np.array(self.offset.at(t - self.config.model_delay_s)[0][:2])
        if self._t and self.config.model_lag_s > 0.0:
            self._model = u + (self._model - u) * math.exp(-(t - self._t[-1]) / self.config.model_lag_s)
        else:
            self._model = u

    def _correct(self, t: float, mean: np.ndarray, modelled: np.ndarray) -> None:
        # the miss predicted once the moves made so far have reached the drogue (a Smith predictor):
        # the estimated miss less what the model says is still to come of the moves made
        c = self.config
        total = np.array(self.offset.total_m)
        miss = self.target_m - mean[:2]
        predicted = miss - (total - modelled)
        # the centre the model's drogue moves to; with a lead, where it gets there in response_s
        wanted = total + predicted
        if c.model_lag_s > 0.0 and c.response_s < c.model_lag_s:
            wanted = self._model + (c.model_lag_s / c.response_s) * (wanted - self._model)
        step = c.gain * (wanted - total)
        size = float(np.hypot(*step))
        limited = size > self.max_step_m
        if limited:
            step = step * (self.max_step_m / size)
        self._last_update = t
        self.offset.add(t, (float(step[0]), float(step[1])))
        total = self.offset.total_m
        entry = {
            "time_s": t,
            "estimated_mean_m": [float(v) for v in mean],
            "estimated_miss_m": float(np.hypot(*miss)),
            "predicted_miss_m": float(np.hypot(*predicted)),
            "centre_step_m": [float(step[0]), float(step[1])],
            "centre_offset_m": [total[0], total[1]],
            "blend_s": [t, t + self.period_s],
            "why": ("integral law: gain x (target - estimated mean - the model's move still to come)"
                    + (f", limited to {self.max_step_m:.1f} m (the speed bound)" if limited else "")),
        }  # fmt: skip
        self.corrections.append(entry)
        if self.note is not None:
            self.note(
                f"drogue feedback t = {t:7.1f} s: estimated mean ({mean[0]:.1f}, {mean[1]:.1f}) m, "
                f"{entry['estimated_miss_m']:.1f} m from the target ({entry['predicted_miss_m']:.1f} m "
                f"predicted); centre moved by ({step[0]:.1f}, "
                f"{step[1]:.1f}) m to ({total[0]:.1f}, {total[1]:.1f}) m over {self.period_s:.1f} s"
                + (" (speed bound)" if limited else "")
            )

    def report(self) -> dict[str, object]:
        """JSON-ready: the settings, the bounds, the corrections."""
        T = self.period_s
        steps = [math.hypot(*s) for s in self.offset.steps] or [0.0]
        return {
            **self.config.to_dict(),
            "estimator": "boxcar over exactly one path period (trapezoids, the window's start interpolated)",
            "period_s": T,
            "measurements": self.measurements,
            "max_step_m": self.max_step_m,
            "max_added_speed_m_s": BLEND_PEAK_SPEED * max(steps) / T,
            "max_added_acceleration_m_s2": BLEND_PEAK_ACCELERATION * max(steps) / T**2,
            "centre_offset_m": list(self.offset.total_m),
            "corrections": self.corrections,
        }
