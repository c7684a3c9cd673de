"""Atmosphere: ISA troposphere density and steady, altitude-dependent wind fields.

Everything here is SI and vectorised over altitude arrays. The wind is horizontal
(ENU: east, north, up = 0) and depends on altitude only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba.extending import register_jitable

#: The model's gravity (docs/architecture.md section 4): the one value every weight and turn formula uses.
GRAVITY_M_S2 = 9.81

# ISA troposphere constants (ICAO standard atmosphere).
ISA_SEA_LEVEL_TEMPERATURE_K = 288.15
ISA_SEA_LEVEL_PRESSURE_PA = 101325.0
ISA_LAPSE_RATE_K_M = 0.0065
ISA_GAS_CONSTANT_J_KG_K = 287.05287
#: g0 = 9.80665 m/s^2 of the ISA's definition, only for its barometric exponent g0/(R L), as in
#: JSBSim's atmosphere (so that both give the same density). Not the model's gravity: that is
#: :data:`GRAVITY_M_S2`.
ISA_DEFINITION_G0_M_S2 = 9.80665
ISA_TROPOPAUSE_M = 11000.0


def isa_density(altitude_m: np.ndarray | float) -> np.ndarray:
    """ISA troposphere air density.

    Parameters
    ----------
    altitude_m : array_like
        Geometric altitude above sea level [m]. Valid from below sea level up to
        the tropopause (11 km); values beyond are clipped to the tropopause.

    Returns
    -------
    numpy.ndarray
        Density [kg/m^3], same shape as `altitude_m`. 0.957 kg/m^3 at 2500 m.
    """
    return np.asarray(density_formula(np.asarray(altitude_m, dtype=float), 0.0))


_ISA_EXPONENT = ISA_DEFINITION_G0_M_S2 / (ISA_GAS_CONSTANT_J_KG_K * ISA_LAPSE_RATE_K_M)


@register_jitable
def density_formula(z, constant_density):
    """Density at altitude `z`: ISA when `constant_density` <= 0, else that constant.

    Written with numpy ufuncs only, so that it works on scalars and arrays and compiles
    unchanged under numba (registered with numba: compiled into compiled callers).
    """
    if constant_density > 0.0:
        return constant_density + 0.0 * z
    zc = np.minimum(z, ISA_TROPOPAUSE_M)
    temperature = ISA_SEA_LEVEL_TEMPERATURE_K - ISA_LAPSE_RATE_K_M * zc
    pressure = ISA_SEA_LEVEL_PRESSURE_PA * (temperature / ISA_SEA_LEVEL_TEMPERATURE_K) ** _ISA_EXPONENT
    return pressure / (ISA_GAS_CONSTANT_J_KG_K * temperature)


def _isa_series(center_m: float, degree: int) -> tuple[float, ...]:
    """Taylor coefficients of the ISA density about `center_m`, in powers of (z - center_m).

    rho(z) = rho(c) (T(z) / T(c))^e with e = g0 / (R L) - 1 and T(z) / T(c) = 1 - L (z - c) / T(c),
    so the binomial series gives the coefficients rho(c) binom(e, k) (-L / T(c))^k.
    """
    exponent = _ISA_EXPONENT - 1.0
    ratio = -ISA_LAPSE_RATE_K_M / (ISA_SEA_LEVEL_TEMPERATURE_K - ISA_LAPSE_RATE_K_M * center_m)
    coefficient = float(density_formula(np.float64(center_m), 0.0))
    series = []
    for k in range(degree + 1):
        series.append(coefficient)
        coefficient *= (exponent - k) / (k + 1) * ratio
    return tuple(series)


#: The altitudes [m] where :func:`isa_density_scalar` sums the series (about 5 km, degree 14):
#: within 4e-16 of the closed form evaluated in extended precision there (the closed form in
#: double precision: 1e-15), at a seventh of the cost of its power.
ISA_SERIES_RANGE_M = (-1000.0, ISA_TROPOPAUSE_M)
_ISA_SERIES_CENTER_M = 5000.0
_ISA_SERIES = _isa_series(_ISA_SERIES_CENTER_M, 14)


@register_jitable
def isa_density_scalar(z: float) -> float:
    """ISA density [kg/m^3] at one altitude `z` [m], for compiled loops over many points.

    Inside :data:`ISA_SERIES_RANGE_M` it sums the Taylor series of :func:`density_formula` about
    5 km (Horner), elsewhere it is :func:`density_formula` itself. Registered with numba: compiled
    into compiled callers (the cable kernels call it at every node and RK4 stage), plain Python
    otherwise.
    """
    if ISA_SERIES_RANGE_M[0] <= z <= ISA_SERIES_RANGE_M[1]:
        t = z - _ISA_SERIES_CENTER_M
        value = _ISA_SERIES[len(_ISA_SERIES) - 1]
        for k in range(len(_ISA_SERIES) - 2, -1, -1):
            value = value * t + _ISA_SERIES[k]
        return value
    return float(density_formula(z, 0.0))


#: Integer codes of the wind models, as passed to :func:`wind_formula`.
WIND_CODES = {"none": 0, "uniform": 1, "power_law": 2, "table": 3}


#: The code of the tabulated wind, the one model whose formula needs arrays.
WIND_TABLE_CODE = WIND_CODES["table"]


@register_jitable
def wind_formula(
    z, code, east, north, reference_altitude, exponent, floor_altitude, table_z, table_e, table_n
):
    """Wind (east, north) at altitude `z` for the model with integer `code` (see WIND_CODES).

    Like :func:`density_formula`, this works on scalars and arrays and compiles under numba.
    """
    if code == WIND_TABLE_CODE:
        return np.interp(z, table_z, table_e), np.interp(z, table_z, table_n)
    return analytic_wind_formula(z, code, east, north, reference_altitude, exponent, floor_altitude)


@register_jitable
def analytic_wind_formula(z, code, east, north, reference_altitude, exponent, floor_altitude):
    """:func:`wind_formula` of the models given by a formula (every code but the table's).

    Scalars only in its arguments besides `z`, so that compiled loops call it without the
    reference counting that array arguments cost.
    """
    if code == 0:
        return 0.0 * z, 0.0 * z
    if code == 1:
        return east + 0.0 * z, north + 0.0 * z
    scale = (np.maximum(z, floor_altitude) / reference_altitude) ** exponent
    return east * scale, north * scale


@dataclass(frozen=True)
class Atmosphere:
    """Air density model.

    Parameters
    ----------
    kind : {"isa", "constant"}
        ISA troposphere, or a constant density (for tests and comparisons).
    density_kg_m3 : float
        The density used when ``kind == "constant"``.
    """

    kind: str = "isa"
    density_kg_m3: float = 0.957

    def __post_init__(self) -> None:
        if self.kind not in ("isa", "constant"):
            raise ValueError(f"atmosphere must be 'isa' or 'constant', not {self.kind!r}")
        if not self.density_kg_m3 > 0.0:
            raise ValueError("density_kg_m3 must be positive")

    def density(self, altitude_m: np.ndarray | float) -> np.ndarray:
        """Density [kg/m^3] at the given altitudes [m]."""
        return np.asarray(density_formula(np.asarray(altitude_m, dtype=float), self.constant_density))

    @property
    def constant_density(self) -> float:
        """The density argument of :func:`density_formula`: 0 for ISA."""
        return self.density_kg_m3 if self.kind == "constant" else 0.0


WIND_MODELS = ("none", "uniform", "power_law", "table")


@dataclass(frozen=True)
class WindField:
    """Steady horizontal wind that varies with altitude, w(z) in ENU [m/s].

    Parameters
    ----------
    model : {"none", "uniform", "power_law", "table"}
        - ``none``: no wind.
        - ``uniform``: the same (east_m_s, north_m_s) at every altitude.
        - ``power_law``: speed = reference_speed * (max(z, floor)/reference_altitude)**exponent,
          blowing towards ``direction`` given by (east_m_s, north_m_s) at the reference altitude.
        - ``table``: linear interpolation in a table of (altitude_m, east_m_s, north_m_s),
          held constant beyond its ends.
    east_m_s, north_m_s : float
        Wind components (the direction the air moves towards) for ``uniform``, and at the
        reference altitude for ``power_law``.
    reference_altitude_m : float
        Reference altitude of the power law [m].
    exponent : float
        Power-law exponent.
    floor_altitude_m : float
        Altitude below which the power law is held constant [m] (avoids zero wind at z = 0).
    table_altitude_m, table_east_m_s, table_north_m_s : tuple of float
        The table for ``table``; altitudes strictly increasing.
    """

    model: str = "none"
    east_m_s: float = 0.0
    north_m_s: float = 0.0
    reference_altitude_m: float = 2500.0
    exponent: float = 0.3
    floor_altitude_m: float = 10.0
    table_altitude_m: tuple[float, ...] = field(default_factory=tuple)
    table_east_m_s: tuple[float, ...] = field(default_factory=tuple)
    table_north_m_s: tuple[float, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        if self.model not in WIND_MODELS:
            raise ValueError(f"wind model must be one of {', '.join(WIND_MODELS)}, not {self.model!r}")
        if self.model == "power_law":
            if not self.reference_altitude_m > 0:
                raise ValueError("reference_altitude_m must be positive")
            if not self.floor_altitude_m > 0:
                raise ValueError("floor_altitude_m must be positive")
        if self.model == "table":
            n = len(self.table_altitude_m)
            if n < 1 or len(self.table_east_m_s) != n or len(self.table_north_m_s) != n:
                raise ValueError("wind table needs altitude_m, east_m_s and north_m_s of equal length >= 1")
            if np.any(np.diff(self.table_altitude_m) <= 0):
                raise ValueError("wind table altitude_m must be strictly increasing")

    @property
    def is_calm(self) -> bool:
        """True when the field is zero everywhere."""
        if self.model == "none":
            return True
        if self.model == "table":
            return not (np.any(self.table_east_m_s) or np.any(self.table_north_m_s))
        return self.east_m_s == 0.0 and self.north_m_s == 0.0

    def scaled(self, factor: float) -> WindField:
        """The same field with every velocity multiplied by `factor`."""
        from dataclasses import replace

        return replace(
            self,
            east_m_s=self.east_m_s * factor,
            north_m_s=self.north_m_s * factor,
            table_east_m_s=tuple(factor * v for v in self.table_east_m_s),
            table_north_m_s=tuple(factor * v for v in self.table_north_m_s),
        )

    def velocity(self, altitude_m: np.ndarray | float) -> np.ndarray:
        """Wind velocity in ENU [m/s].

        Parameters
        ----------
        altitude_m : array_like
            Altitudes [m], any shape S.

        Returns
        -------
        numpy.ndarray
            Shape S + (3,); the vertical component is zero.
        """
        z = np.asarray(altitude_m, dtype=float)
        out = np.zeros(z.shape + (3,))
        out[..., 0], out[..., 1] = wind_formula(z, *self.kernel_args())
        return out

    def kernel_args(self) -> tuple:
        """The trailing arguments of :func:`wind_formula` for this field."""
        table = (
            (
                np.asarray(self.table_altitude_m, float),
                np.asarray(self.table_east_m_s, float),
                np.asarray(self.table_north_m_s, float),
            )
            if self.model == "table"
            else (np.zeros(1), np.zeros(1), np.zeros(1))
        )
        return (
            WIND_CODES[self.model],
            float(self.east_m_s),
            float(self.north_m_s),
            float(self.reference_altitude_m),
            float(self.exponent),
            float(self.floor_altitude_m),
            *table,
        )
