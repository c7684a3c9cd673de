"""The drogue circle and the transition between two circles (radius, rate and altitude blended)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cosim.planning.paths.blends import Blend
from cosim.planning.paths.drogue_path import DroguePath, _rotating_vector_derivatives


@dataclass(frozen=True)
class Circle(DroguePath):
    """A horizontal circle at constant rate.

    Parameters
    ----------
    radius_m : float
        Radius [m] (>= 0).
    period_s : float
        Period of one revolution [s] (> 0).
    altitude_m : float
        Altitude above sea level [m].
    center_m : tuple of float
        Horizontal centre (east, north) [m].
    phase_rad : float
        Angle at t = 0 from the +x (east) axis [rad].
    direction : {+1, -1}
        +1 counter-clockwise seen from above (the project's convention), -1 clockwise.
    """

    radius_m: float = 10.0
    period_s: float = 32.0
    altitude_m: float = 306.5
    center_m: tuple[float, float] = (0.0, 0.0)
    phase_rad: float = 0.0
    direction: int = 1

    def __post_init__(self):
        if not self.radius_m >= 0:
            raise ValueError("radius_m must be >= 0")
        if not self.period_s > 0:
            raise ValueError("period_s must be positive")
        if self.direction not in (1, -1):
            raise ValueError("direction must be +1 (counter-clockwise) or -1 (clockwise)")

    @property
    def omega_rad_s(self) -> float:
        """Signed angular rate about +z [rad/s]."""
        return self.direction * 2.0 * math.pi / self.period_s

    def frame_phase(self, t, order=0):
        """The reference frame's phase or its derivative of `order`."""
        t = np.asarray(t, float)
        if order == 0:
            return self.phase_rad + self.omega_rad_s * t
        if order == 1:
            return np.full_like(t, self.omega_rad_s)
        return np.zeros_like(t)

    def derivative(self, t, order):
        """The drogue position's time derivative of `order`, ENU (k, 3)."""
        t = np.atleast_1d(np.asarray(t, float))
        w = self.omega_rad_s
        z = self.radius_m * (1j * w) ** order * np.exp(1j * (self.phase_rad + w * t))
        out = np.empty(t.shape + (3,))
        out[:, 0] = z.real
        out[:, 1] = z.imag
        out[:, 2] = 0.0
        if order == 0:
            out[:, 0] += self.center_m[0]
            out[:, 1] += self.center_m[1]
            out[:, 2] = self.altitude_m
        return out

    def to_dict(self):
        """The path's parameters as a JSON-ready dict."""
        return {
            "kind": "circle",
            "radius_m": self.radius_m,
            "period_s": self.period_s,
            "altitude_m": self.altitude_m,
            "center_m": list(self.center_m),
            "direction": self.direction,
        }


class CircleTransition(DroguePath):
    """A transition between two circles: radius, angular rate, altitude and centre blended together.

    Before `t_begin_s` the path is the start circle; after ``t_begin_s + duration_s`` it is a
    circle with the end radius, rate and altitude (its phase is the integral of the rate).
    With s = (t - t_begin)/duration and the blend b(s)::
        r(t) = r0 + (r1 - r0) b,   omega(t) = w0 + (w1 - w0) b,   z(t) = z0 + (z1 - z0) b,
        phi(t) = phi(t_begin) + w0 (t - t_begin) + (w1 - w0) duration B(s),

    with B the blend's primitive.

    Parameters
    ----------
    start, end : Circle
        The two circles (the end circle's phase is ignored; its direction must match).
    t_begin_s, duration_s : float
        Start time and length of the blend [s].
    blend : Blend
        The smooth step.
    """

    def __init__(self, start: Circle, end: Circle, t_begin_s: float, duration_s: float, blend: Blend):
        if start.direction != end.direction:
            raise ValueError("start and end circles must turn the same way")
        if not duration_s > 0:
            raise ValueError("duration_s must be positive")
        self.start = start
        self.end = end
        self.t_begin_s = float(t_begin_s)
        self.duration_s = float(duration_s)
        self.blend = blend
        self.period_s = None
        self.center_m = np.asarray(start.center_m, float)
        self._phi0 = float(start.frame_phase(np.array([self.t_begin_s]))[0])

    @property
    def t_finish_s(self) -> float:
        """End of the blend [s]."""
        return self.t_begin_s + self.duration_s

    def _s(self, t):
        return (np.asarray(t, float) - self.t_begin_s) / self.duration_s

    def _profile(self, t, order, a, b):
        """Derivative `order` of a + (b - a) blend(s) in time."""
        if order == 0:
            return a + (b - a) * self.blend.value(self._s(t), 0)
        return (b - a) * self.blend.value(self._s(t), order) / self.duration_s**order

    def radius(self, t, order=0):
        """Radius r(t) [m] or its `order`-th derivative."""
        return self._profile(t, order, self.start.radius_m, self.end.radius_m)

    def omega(self, t, order=0):
        """Signed angular rate omega(t) [rad/s] or its derivatives."""
        return self._profile(t, order, self.start.omega_rad_s, self.end.omega_rad_s)

    def altitude(self, t, order=0):
        """Altitude z(t) [m] or its derivatives."""
        return self._profile(t, order, self.start.altitude_m, self.end.altitude_m)

    def frame_phase(self, t, order=0):
        """The reference frame's phase or its derivative of `order`."""
        t = np.asarray(t, float)
        if order == 0:
            w0, w1 = self.start.omega_rad_s, self.end.omega_rad_s
            return (
                self._phi0
                + w0 * (t - self.t_begin_s)
                + (w1 - w0) * self.duration_s * self.blend.integral(self._s(t))
            )
        return self.omega(t, order - 1)

    def derivative(self, t, order):
        """The drogue position's time derivative of `order`, ENU (k, 3)."""
        t = np.atleast_1d(np.asarray(t, float))
        r = np.stack([self.radius(t, m) for m in range(order + 1)])
        ph = np.stack([self.frame_phase(t, m) for m in range(order + 1)])
        w = _rotating_vector_derivatives(r, ph, order)
        c0, c1 = np.asarray(self.start.center_m, float), np.asarray(self.end.center_m, float)
        out = np.empty(t.shape + (3,))
        out[:, 0] = w.real + self._profile(t, order, c0[0], c1[0])
        out[:, 1] = w.imag + self._profile(t, order, c0[1], c1[1])
        out[:, 2] = self.altitude(t, order)
        return out

    def to_dict(self):
        """The path's parameters as a JSON-ready dict."""
        return {
            "kind": "transition",
            "start": self.start.to_dict(),
            "end": self.end.to_dict(),
            "t_begin_s": self.t_begin_s,
            "duration_s": self.duration_s,
            **self.blend.to_dict(),
        }
