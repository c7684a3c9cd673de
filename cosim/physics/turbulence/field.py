"""A frozen, three-dimensional turbulence field carried by the mean wind: random Fourier modes.

The field is a sum of N Fourier modes (Kraichnan's method),

    u'(x, t) = sum_n C_n e_n cos(k_n . (x - c t) + phi_n),

frozen in the air and carried at the convection velocity c (the mean wind at the field's
reference altitude). The wavenumbers fill log-spaced shells in |k|, from far below the
energy-containing range (k L = 0.02) to a smallest wavelength (:data:`MIN_WAVELENGTH_M`),
:data:`SHELLS_PER_DECADE` to a decade. In each shell the directions k_n / |k_n| are a Fibonacci
lattice of :data:`DIRECTIONS_PER_SHELL` points on the sphere (more in the energy-containing
shells) under a random rotation, |k_n| is stratified log-uniform within the shell (one mode to
each of equal slices), and each direction carries two modes whose polarisations e_n are
orthogonal unit vectors normal to k_n (at a random angle about it): each mode, and so the field,
is divergence-free, and a direction's two modes together put the same energy into every
component normal to it. The phases phi_n are uniform. Each shell carries the energy of the
model's spectrum E(k) over it (:func:`cosim.physics.turbulence.spectra.energy_spectrum`), shared
by its modes in proportion to k E(k) at each (the spectrum's density in log k): the C_n^2 of a
shell sum to 4 E_shell, so that the field's mean square is twice the integral of E, 3 sigma^2,
and each component's is sigma^2.

Unlike a periodic FFT box, the field needs no grid and no interpolation, does not repeat, and
reaches the kilometre scales of the MIL length scales (L = 762 m: most of the variance sits at
wavelengths of 1 to 10 km) as cheaply as the metre scales. The price is a sum over the modes at
every point sampled; a coarser set, the modes longer than a cut-off wavelength, is a prefix of
the arrays (they are sorted by |k|), for points that cannot resolve short gusts (a cable node
stands for a whole link).

When the horizontal and vertical components differ in intensity or length scale (the
low-altitude forms of :mod:`cosim.physics.turbulence.scales`), the field is two sets of modes:
one isotropic field of the horizontal scales whose vertical component is dropped, and one of the
vertical scales whose horizontal components are dropped. Each component then has exactly the
model's spectra; the sum is no longer divergence-free, as the specifications' own point models
are not.

The same seed gives the same field (numpy's ``default_rng(seed)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from cosim.physics.turbulence.scales import SEVERITIES, TURBULENCE_MODELS, TurbulenceScales, mil_scales
from cosim.physics.turbulence.spectra import energy_spectrum

__all__ = [
    "MIN_WAVELENGTH_M",
    "TurbulenceField",
    "TurbulenceSpec",
    "sample_points",
]

#: The field's shortest wavelength [m]: about 1 % of the von Karman variance at L = 762 m lies
#: beyond it (the field reports its own share, :attr:`TurbulenceField.resolved_fraction`).
MIN_WAVELENGTH_M = 8.0
#: Shells per decade of |k|, and directions per shell (two modes each: two polarisations).
SHELLS_PER_DECADE = 6
DIRECTIONS_PER_SHELL = 12
#: The energy-containing shells (k L below :data:`ENERGETIC_KL`) have more directions: they hold
#: most of the variance and set the correlation over kilometres, where few modes show as scatter.
ENERGETIC_DIRECTIONS_PER_SHELL = 16
ENERGETIC_KL = 5.0
#: The shells start at k L = this (the spectrum's share below it is below 1e-9).
LOWEST_KL = 0.02


@dataclass(frozen=True)
class TurbulenceSpec:
    """What ``[environment.turbulence]`` asks for (SI).

    Parameters
    ----------
    model : {"none", "von_karman", "dryden"}
    severity : {"light", "moderate", "severe"}
        The MIL intensity (exceedance probability 1e-2, 1e-3, 1e-5 above 2000 ft; W20 of 15, 30,
        45 knots below 1000 ft).
    sigma_m_s : float, optional
        Overrides the intensity of all three components.
    length_scale_m : float, optional
        Overrides the length scale of all three components.
    seed : int
        The random field's seed.
    reference_altitude_m : float, optional
        The height whose MIL intensities and scales the (homogeneous) field has; default the
        towplane's.
    """

    model: str = "none"
    severity: str = "moderate"
    sigma_m_s: float | None = None
    length_scale_m: float | None = None
    seed: int = 0
    reference_altitude_m: float | None = None

    def __post_init__(self) -> None:
        if self.model not in TURBULENCE_MODELS:
            known = ", ".join(TURBULENCE_MODELS)
            raise ValueError(f"turbulence model must be one of {known}, not {self.model!r}")
        if self.severity not in SEVERITIES:
            known = ", ".join(SEVERITIES)
            raise ValueError(f"turbulence severity must be one of {known}, not {self.severity!r}")
        if self.sigma_m_s is not None and not self.sigma_m_s >= 0.0:
            raise ValueError("turbulence sigma_m_s must not be negative")
        if self.length_scale_m is not None and not self.length_scale_m > 0.0:
            raise ValueError("turbulence length_scale_m must be positive")

    @property
    def enabled(self) -> bool:
        """True unless the model is ``"none"`` or the intensity is zero."""
        return self.model != "none" and self.sigma_m_s != 0.0

    def scales(self, altitude_m: float) -> TurbulenceScales:
        """The intensities and length scales at the reference altitude (default `altitude_m`)."""
        height = altitude_m if self.reference_altitude_m is None else self.reference_altitude_m
        s = mil_scales(self.model, self.severity, height)
        su, sw = s.sigma_horizontal_m_s, s.sigma_vertical_m_s
        lu, lw = s.length_horizontal_m, s.length_vertical_m
        if self.sigma_m_s is not None:
            su = sw = float(self.sigma_m_s)
        if self.length_scale_m is not None:
            lu = lw = float(self.length_scale_m)
        return TurbulenceScales(su, sw, lu, lw)


def _unit_normals(k_hat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors normal to each row of `k_hat` and to each other."""
    helper = np.where(np.abs(k_hat[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    e1 = np.cross(k_hat, helper)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    return e1, np.cross(k_hat, e1)


def _fibonacci_sphere(count: int) -> np.ndarray:
    """`count` nearly evenly spread unit vectors (equal-area in z, golden-angle in longitude)."""
    i = np.arange(count) + 0.5
    z = 1.0 - 2.0 * i / count
    phi = np.pi * (3.0 - math.sqrt(5.0)) * i
    r = np.sqrt(1.0 - z * z)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    """A rotation matrix drawn uniformly (QR of a Gaussian matrix, signs fixed)."""
    q, r = np.linalg.qr(rng.standard_normal((3, 3)))
    q *= np.sign(np.diag(r))
    if np.linalg.det(q) < 0.0:
        q[:, 0] = -q[:, 0]
    return q


def _mode_set(model: str, sigma: float, length: float, k_max: float, rng: np.random.Generator):
    """Wavevectors (N, 3), amplitude vectors (N, 3) and phases (N,) of one isotropic field; its share."""
    k_min = LOWEST_KL / length
    decades = math.log10(k_max / k_min)
    shells = max(1, math.ceil(decades * SHELLS_PER_DECADE))
    edges = k_min * (k_max / k_min) ** (np.arange(shells + 1) / shells)
    total = 1.5 * sigma * sigma
    from scipy.integrate import quad  # here: its 0.3 s import is not every command's

    energy = np.array([quad(lambda k: float(energy_spectrum(model, k, length, sigma)), a, b, limit=200)[0]
                       for a, b in zip(edges[:-1], edges[1:], strict=True)])  # fmt: skip
    kv, av, ph = [], [], []
    for s in range(shells):
        energetic = edges[s] * length < ENERGETIC_KL
        per_shell = ENERGETIC_DIRECTIONS_PER_SHELL if energetic else DIRECTIONS_PER_SHELL
        axes = np.repeat(_fibonacci_sphere(per_shell), 2, axis=0)  # two polarisations each
        count = axes.shape[0]
        directions = axes @ _random_rotation(rng).T
        lo, hi = math.log(edges[s]), math.log(edges[s + 1])
        # stratified in log |k|: one mode in each of `count` equal slices of the shell, at random
        slices = (rng.permutation(count) + rng.uniform(size=count)) / count
        magnitude = np.exp(lo + (hi - lo) * slices)
        e1, e2 = _unit_normals(directions)
        psi = np.repeat(rng.uniform(0.0, np.pi, per_shell), 2) + np.tile([0.0, 0.5 * np.pi], per_shell)
        polar = np.cos(psi)[:, None] * e1 + np.sin(psi)[:, None] * e2
        # each mode weighted by the spectrum's density in log |k| where it sits, the shell's total kept
        density = magnitude * energy_spectrum(model, magnitude, length, sigma)
        amplitude = np.sqrt(4.0 * energy[s] * density / density.sum())
        kv.append(directions * magnitude[:, None])
        av.append(amplitude[:, None] * polar)
        ph.append(rng.uniform(0.0, 2.0 * np.pi, count))
    resolved = float(energy.sum() / total) if total > 0 else 1.0
    return np.vstack(kv), np.vstack(av), np.concatenate(ph), resolved


@numba.njit(cache=True, fastmath={"contract"}, error_model="numpy")
def sample_points(modes, count, points, time_s, convection, out):
    """The field of the first `count` modes at `points` (m, 3) and `time_s`, into `out` (m, 3).

    `modes` (N, 7) holds the wavevector, the amplitude vector and the phase of each mode;
    `convection` (3,) the velocity that carries the frozen field.
    """
    cx, cy, cz = convection[0] * time_s, convection[1] * time_s, convection[2] * time_s
    for i in range(points.shape[0]):
        x, y, z = points[i, 0] - cx, points[i, 1] - cy, points[i, 2] - cz
        ux = 0.0
        uy = 0.0
        uz = 0.0
        for n in range(count):
            c = math.cos(modes[n, 0] * x + modes[n, 1] * y + modes[n, 2] * z + modes[n, 6])
            ux += modes[n, 3] * c
            uy += modes[n, 4] * c
            uz += modes[n, 5] * c
        out[i, 0] = ux
        out[i, 1] = uy
        out[i, 2] = uz


class TurbulenceField:
    """One frozen turbulence field (module docstring), sampled at any points and times.

    Parameters
    ----------
    model : {"von_karman", "dryden"}
    scales : TurbulenceScales
        Intensities and length scales of the horizontal and vertical components.
    seed : int
    convection_m_s : array_like (3,)
        The velocity that carries the field (the mean wind at its reference altitude).
    min_wavelength_m : float
        The shortest wavelength of the field [m].

    Attributes
    ----------
    modes : numpy.ndarray (N, 7)
        Wavevector [rad/m], amplitude vector [m/s] and phase [rad] of each mode, sorted by |k|.
    resolved_fraction : float
        The share of the model's variance the modes carry (the rest lies at wavelengths below
        `min_wavelength_m`), the smallest over the components.
    """

    def __init__(
        self,
        model: str,
        scales: TurbulenceScales,
        seed: int,
        convection_m_s=(0.0, 0.0, 0.0),
        *,
        min_wavelength_m: float = MIN_WAVELENGTH_M,
    ) -> None:
        if model not in TURBULENCE_MODELS[1:]:
            raise ValueError(f"turbulence model must be 'von_karman' or 'dryden', not {model!r}")
        self.model = model
        self.scales = scales
        self.seed = int(seed)
        self.convection_m_s = np.array(convection_m_s, dtype=float).reshape(3)
        self.min_wavelength_m = float(min_wavelength_m)
        rng = np.random.default_rng(self.seed)
        k_max = 2.0 * np.pi / self.min_wavelength_m
        horizontal = (model, scales.sigma_horizontal_m_s, scales.length_horizontal_m, k_max, rng)
        sets = []
        if scales.isotropic:
            sets.append(_mode_set(*horizontal))
        else:
            k, a, p, r1 = _mode_set(*horizontal)
            a[:, 2] = 0.0
            sets.append((k, a, p, r1))
            k, a, p, r2 = _mode_set(model, scales.sigma_vertical_m_s, scales.length_vertical_m, k_max, rng)
            a[:, :2] = 0.0
            sets.append((k, a, p, r2))
        k = np.vstack([s[0] for s in sets])
        a = np.vstack([s[1] for s in sets])
        p = np.concatenate([s[2] for s in sets])
        order = np.argsort(np.linalg.norm(k, axis=1), kind="stable")
        self.modes = np.ascontiguousarray(np.column_stack([k, a, p])[order])
        self._magnitudes = np.linalg.norm(self.modes[:, :3], axis=1)
        self.resolved_fraction = min(s[3] for s in sets)

    @classmethod
    def from_spec(cls, spec: TurbulenceSpec, altitude_m: float, convection_m_s=(0.0, 0.0, 0.0), **options):
        """The field a :class:`TurbulenceSpec` asks for at the towplane's `altitude_m` (None when off)."""
        if not spec.enabled:
            return None
        return cls(spec.model, spec.scales(altitude_m), spec.seed, convection_m_s, **options)

    @property
    def mode_count(self) -> int:
        """N, the number of modes."""
        return self.modes.shape[0]

    def modes_longer_than(self, wavelength_m: float) -> int:
        """How many modes (a prefix of :attr:`modes`) have a wavelength of at least `wavelength_m`."""
        return int(np.searchsorted(self._magnitudes, 2.0 * np.pi / wavelength_m, side="right"))

    def velocity(self, points_m, time_s: float = 0.0, *, count: int | None = None) -> np.ndarray:
        """The gust [m/s] at `points_m` ((3,) or (m, 3), ENU) and `time_s` [s].

        `count` limits the sum to the longest modes (:meth:`modes_longer_than`).
        """
        p = np.asarray(points_m, dtype=float)
        rows = np.ascontiguousarray(np.atleast_2d(p))
        out = np.empty_like(rows)
        self.sample_into(rows, time_s, out, count)
        return out if p.ndim > 1 else out[0]

    def sample_into(
        self, points_m: np.ndarray, time_s: float, out: np.ndarray, count: int | None = None
    ) -> None:
        """:meth:`velocity` into `out` (m, 3) for contiguous float `points_m` (m, 3): no allocation."""
        n = self.mode_count if count is None else int(count)
        sample_points(self.modes, n, points_m, float(time_s), self.convection_m_s, out)
