"""Plain orbits in wind: a ground circle timed over the ground or flown at a constant airspeed."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cosim.physics.atmosphere import WindField
from cosim.planning.ground_speed import ground_speed
from cosim.planning.periodic_state import (
    FourierOrbit,
)


@dataclass(frozen=True)
class CircleGeometry:
    """A ground circle, optionally tilted: the shape of a plain orbit, without its timing.

    Position at orbit phase theta (from east about the centre)::

        (cx + R cos theta, cy + R sin theta, z0 + A cos(theta - theta_A))

    Parameters
    ----------
    radius_m, altitude_m : float
        R and the mean altitude z0 [m].
    center_m : tuple of float
        (cx, cy) [m].
    tilt_amplitude_m, tilt_phase_rad : float
        A [m] and theta_A, the phase where the orbit is highest [rad].
    """

    radius_m: float
    altitude_m: float
    center_m: tuple[float, float] = (0.0, 0.0)
    tilt_amplitude_m: float = 0.0
    tilt_phase_rad: float = 0.0

    def positions(self, theta: np.ndarray) -> np.ndarray:
        """Points (k, 3) at phases `theta` (k,)."""
        theta = np.asarray(theta, float)
        return np.stack(
            [
                self.center_m[0] + self.radius_m * np.cos(theta),
                self.center_m[1] + self.radius_m * np.sin(theta),
                self.altitude_m + self.tilt_amplitude_m * np.cos(theta - self.tilt_phase_rad),
            ],
            axis=1,
        )

    def tangents(self, theta: np.ndarray) -> np.ndarray:
        """The derivative of the position with respect to the phase, (k, 3)."""
        theta = np.asarray(theta, float)
        return np.stack(
            [
                -self.radius_m * np.sin(theta),
                self.radius_m * np.cos(theta),
                -self.tilt_amplitude_m * np.sin(theta - self.tilt_phase_rad),
            ],
            axis=1,
        )


def ground_timed_circle(
    geometry: CircleGeometry,
    period_s: float,
    *,
    direction: int = 1,
    phase_rad: float = 0.0,
    t0_s: float = 0.0,
) -> FourierOrbit:
    """The orbit flown at a constant angular rate (phase `phase_rad` at `t0_s`): one harmonic, exactly.

    Parameters
    ----------
    geometry : CircleGeometry
    period_s : float
        One revolution [s].
    direction : {+1, -1}
        +1 counter-clockwise seen from above.
    phase_rad : float
        Phase of the tow point at `t0_s`.
    t0_s : float
        Time origin of the series.
    """
    s = np.arange(8) * (period_s / 8)
    theta = phase_rad + direction * 2 * math.pi * s / period_s
    orbit = FourierOrbit.from_samples(s, geometry.positions(theta), period_s, 1)
    return FourierOrbit(float(t0_s), float(period_s), orbit.coefficients_m)


def airspeed_phase_rate(
    geometry: CircleGeometry, theta: np.ndarray, airspeed_m_s: float, wind_m_s: np.ndarray, direction: int = 1
) -> np.ndarray:
    """The phase rate d theta / dt [rad/s] of an orbit flown at constant airspeed in a uniform wind.

    With the unit tangent t of the path in the direction of flight, the ground speed s along it
    (:func:`cosim.planning.ground_speed.ground_speed`) gives
    d theta / dt = direction s / |d position / d theta|.

    Raises
    ------
    ValueError
        If the wind is as fast as the airspeed (the orbit cannot be flown).
    """
    tangent = geometry.tangents(theta)
    length = np.linalg.norm(tangent, axis=1)
    wind = np.asarray(wind_m_s, float)[:3]
    along = direction * (tangent @ wind) / length
    speed = ground_speed(airspeed_m_s, along, float(wind @ wind))
    if not np.all(speed - along > 0.0):  # the root is zero or not real (NaN)
        raise ValueError("the wind is faster than the airspeed: the orbit cannot be flown")
    return direction * speed / length


def airspeed_held_circle(
    geometry: CircleGeometry,
    airspeed_m_s: float,
    wind: WindField,
    *,
    direction: int = 1,
    phase_rad: float = 0.0,
    t0_s: float = 0.0,
    harmonics: int = 16,
) -> FourierOrbit:
    """The orbit flown at a constant airspeed in the wind at its mean altitude.

    The time per radian, 1 / |d theta / dt| from :func:`airspeed_phase_rate`, is a smooth periodic
    function of the phase; its Fourier series integrates exactly to the time law t(theta) and the
    period. The phase at uniform times follows by Newton's method on that law, and the path is the
    least-squares Fourier series of `harmonics` harmonics through those samples (16 harmonics
    hold the airspeed to 1e-10 m/s in the paper's light wind).
    """
    wind_top = wind.velocity(geometry.altitude_m)

    def time_per_radian(u: np.ndarray) -> np.ndarray:
        theta = phase_rad + direction * u
        return 1.0 / np.abs(airspeed_phase_rate(geometry, theta, airspeed_m_s, wind_top, direction))

    m = 512
    spectrum = np.fft.rfft(time_per_radian(2 * math.pi * np.arange(m) / m)) / m
    mean = float(spectrum[0].real)
    k = np.arange(1, spectrum.size)
    weights = np.where(k < m / 2, 2.0, 1.0) * spectrum[1:]

    def elapsed(u: np.ndarray) -> np.ndarray:  # t(u): the time per radian integrated from 0 to u
        waves = (np.exp(1j * np.outer(u, k)) - 1.0) / (1j * k)
        return mean * u + (waves @ weights).real

    period = 2 * math.pi * mean
    samples = 8 * harmonics + 8
    t = np.arange(samples) * period / samples
    u = t / mean
    for _ in range(20):
        step = (t - elapsed(u)) / time_per_radian(u)
        u = u + step
        if np.max(np.abs(step)) < 1e-14:
            break
    orbit = FourierOrbit.from_samples(t, geometry.positions(phase_rad + direction * u), period, harmonics)
    return FourierOrbit(float(t0_s), period, orbit.coefficients_m)
