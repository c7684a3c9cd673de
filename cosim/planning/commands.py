"""The ``[path]`` table as typed commands: one frozen dataclass per ``path.kind``.

A command's fields are its keys, SI, with their defaults; angles are radians here and degrees in
the file (``tilt_phase_rad`` is read from ``tilt_phase_deg``). :func:`path_command` builds the
command of a validated ``[path]`` table and refuses a key that does not belong to its kind.

Kinds
-----
``circle``
    The drogue on a horizontal circle (the flat output of paper Figures 1-2).
``transition``
    From circle ``from_*`` to circle ``to_*``, blended over ``[start_s, start_s + duration_s]``.
``equilibrium_transition``
    Between the two relative equilibria with drogue radii ``from_radius_m`` and ``to_radius_m``
    at the towplane's airspeed (period and drogue altitude follow from the equilibria).
``orbit``
    Not a drogue command: the towplane flies its nominal ``[towplane]`` orbit, optionally tilted,
    timed by holding its airspeed or at a constant angular rate over the ground.
``wind_orbit``
    Not a drogue command either: the towplane path optimised for the scenario's wind (the
    drogue's vertical excursion or its deviation from a horizontal circle, under every
    ``[towplane]`` limit), optionally switched on part-way through a plain orbit (paper Fig. 6).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

from cosim.errors import InputError

__all__ = [
    "BLEND_NAMES",
    "PATH_COMMANDS",
    "CircleCommand",
    "EquilibriumTransitionCommand",
    "OrbitCommand",
    "PathCommand",
    "TransitionCommand",
    "WindOrbitCommand",
    "command_keys",
    "command_table",
    "file_key",
    "path_command",
    "unused_keys_note",
]


@dataclass(frozen=True)
class CircleCommand:
    """``kind = "circle"``: the drogue on a circle of `radius_m` flown in `period_s`.

    Attributes
    ----------
    radius_m, period_s : float
        Drogue circle radius [m] and period [s].
    altitude_m : float or None
        Drogue altitude [m]; None: that of the calm-air relative equilibrium of this circle under
        the towplane altitude.
    center_m : tuple of float
        Circle centre (east, north) [m].
    method : {"auto", "flatness", "forward_fit"}
        How ``cosim plan`` finds the towplane path: the flatness inverse, or the forward-model
        periodic fit (:func:`cosim.planning.periodic_fit.fit_in_rising_wind`, whose replay
        reproduces the circle in wind, paper Fig. 7); ``"auto"``: the inverse in calm air, the fit
        in wind.
    harmonics : int
        Harmonics of the towplane path of the forward-model fit.
    """

    kind: ClassVar[str] = "circle"
    radius_m: float = 10.0
    period_s: float = 32.0
    altitude_m: float | None = None
    center_m: tuple[float, float] = (0.0, 0.0)
    method: str = "auto"
    harmonics: int = 8

    @property
    def drogue_period_s(self) -> float:
        """The period of the drogue command (a plan of it covers whole periods)."""
        return self.period_s

    def drogue_circles(self) -> list[tuple[str, str, float, float]]:
        """The drogue circles commanded: (radius key, period key, radius [m], period [s])."""
        return [("radius_m", "period_s", self.radius_m, self.period_s)]


@dataclass(frozen=True)
class TransitionCommand:
    """``kind = "transition"``: from one drogue circle to another, blended in radius, rate and altitude.

    Attributes
    ----------
    from_radius_m, to_radius_m, from_period_s, to_period_s : float
        The two circles [m, s].
    from_altitude_m, to_altitude_m : float or None
        Their altitudes [m] (None: the calm-air relative equilibrium's, as for a circle).
    start_s, duration_s : float
        The blend's start and length [s].
    blend : {"erf", "polynomial", "exp", "cosine"}
        Band-limited erf, C^k polynomial of `blend_order`, C-infinity exp, the paper's C^1 cosine.
    blend_order : int
        k of the polynomial blend.
    center_m : tuple of float
        Centre of both circles (east, north) [m].
    """

    kind: ClassVar[str] = "transition"
    from_radius_m: float
    to_radius_m: float
    from_period_s: float
    to_period_s: float
    from_altitude_m: float | None = None
    to_altitude_m: float | None = None
    start_s: float = 0.0
    duration_s: float = 100.0
    blend: str = "erf"
    blend_order: int = 3
    center_m: tuple[float, float] = (0.0, 0.0)

    def drogue_circles(self) -> list[tuple[str, str, float, float]]:
        """The drogue circles commanded: (radius key, period key, radius [m], period [s])."""
        return [
            ("from_radius_m", "from_period_s", self.from_radius_m, self.from_period_s),
            ("to_radius_m", "to_period_s", self.to_radius_m, self.to_period_s),
        ]

    def blend_window(self) -> tuple[float, float | None]:
        """The blend's start and end [s] (the end None when the planner chooses the duration)."""
        return self.start_s, self.start_s + self.duration_s


@dataclass(frozen=True)
class EquilibriumTransitionCommand:
    """``kind = "equilibrium_transition"``: between two relative equilibria at the towplane's airspeed.

    Attributes
    ----------
    from_radius_m, to_radius_m : float
        Drogue radii of the two equilibria [m].
    start_s, duration_s : float
        The blend's start and length [s].
    blend, blend_order
        As for :class:`TransitionCommand`.
    fastest : bool
        Let the planner choose the duration: the fastest feasible one under the ``[towplane]``
        limits, times `fastest_margin` (`duration_s` is then ignored).
    fastest_margin : float
        Factor (>= 1) on the fastest feasible duration.
    center_m : tuple of float
        Centre of both circles (east, north) [m].
    """

    kind: ClassVar[str] = "equilibrium_transition"
    from_radius_m: float
    to_radius_m: float
    start_s: float = 0.0
    duration_s: float = 100.0
    blend: str = "erf"
    blend_order: int = 3
    fastest: bool = False
    fastest_margin: float = 1.1
    center_m: tuple[float, float] = (0.0, 0.0)

    def blend_window(self) -> tuple[float, float | None]:
        """The blend's start and end [s] (the end None when the planner chooses the duration)."""
        return self.start_s, None if self.fastest else self.start_s + self.duration_s


@dataclass(frozen=True)
class OrbitCommand:
    """``kind = "orbit"``: the towplane's nominal orbit, optionally tilted (paper Figure 5).

    Attributes
    ----------
    tilt_amplitude_m : float
        A: the orbit's altitude varies as A cos(phase - phase_A) [m].
    tilt_phase_rad : float
        phase_A, where the towplane is highest [rad] (``tilt_phase_deg`` in the file).
    timing : {"airspeed", "ground"}
        How the circle is flown in wind: at the nominal airspeed (what a pilot flies; the angular
        rate varies), or at a constant angular rate, the nominal speed over the ground (the
        paper's prescribed kinematics; the airspeed varies). The same in calm air.
    center_m : tuple of float
        Orbit centre (east, north) [m].
    """

    kind: ClassVar[str] = "orbit"
    tilt_amplitude_m: float = 0.0
    tilt_phase_rad: float = 0.0
    timing: str = "airspeed"
    center_m: tuple[float, float] = (0.0, 0.0)


@dataclass(frozen=True)
class WindOrbitCommand:
    """``kind = "wind_orbit"``: the towplane path optimised for the wind (:mod:`cosim.planning.wind_orbit`).

    Attributes
    ----------
    objective : {"excursion", "circle"}
        Minimise the drogue's peak-to-peak altitude, or its mean square deviation from a
        horizontal circle (centre, radius and altitude free).
    harmonics : int
        Harmonics of the tow point's Fourier series (east, north, up).
    period_s : float or None
        Period of the path [s]; None: the nominal orbit's, 2 pi R / V.
    vertical_weight : float
        Weight of the vertical deviation in the circle objective.
    bank_margin_rad, airspeed_margin_m_s, climb_margin_m_s, lift_margin : float
        The plan keeps this far inside the ``[towplane]`` bank limit, airspeed band and climb-rate
        limit (``bank_margin_deg`` in the file) and below the towplane's C_L,max, so that the
        autopilot has room to correct. The defaults are the set that flies (2 deg, 2 m/s,
        0.5 m/s, 0.25 of C_L, 20 % of thrust: ``scenarios/wind_compensated_orbit.toml``).
    thrust_margin : float
        ... and needs at most this fraction less than the full-throttle thrust.
    start_s : float
        When the optimised path is switched on [s]; before it the towplane flies the plain
        ground-timed circle of the same period (0: the optimised path from the start).
    duration_s : float or None
        Length of the blend from the plain to the optimised path [s]; None: one period.
    blend : {"erf", "polynomial", "exp", "cosine"}
        Shape of that blend.
    samples_per_period : int
        The optimiser's grid (objective and constraint samples, forward-model step T / N).
    iterations : int
        SLSQP iterations at most.
    center_m : tuple of float
        Centre of the plain orbit (east, north) [m].
    """

    kind: ClassVar[str] = "wind_orbit"
    objective: str = "excursion"
    harmonics: int = 4
    period_s: float | None = None
    vertical_weight: float = 1.0
    bank_margin_rad: float = math.radians(2.0)
    airspeed_margin_m_s: float = 2.0
    climb_margin_m_s: float = 0.5
    lift_margin: float = 0.25
    thrust_margin: float = 0.2
    start_s: float = 0.0
    duration_s: float | None = None
    blend: str = "erf"
    samples_per_period: int = 160
    iterations: int = 100
    center_m: tuple[float, float] = (0.0, 0.0)

    @property
    def bank_protection_rad(self) -> float:
        """The autopilot's bank protection this path flies with unless the towplane sets one: its bank margin.

        With the margins above (the shipped ``wind_compensated_orbit`` set) the optimised orbit
        flies; with less (1 m/s, 0.2 of C_L, 15 % of thrust, no bank protection) it stalls.
        """
        return self.bank_margin_rad


PathCommand = (
    CircleCommand | TransitionCommand | EquilibriumTransitionCommand | OrbitCommand | WindOrbitCommand
)

#: path.kind -> its command class.
PATH_COMMANDS: dict[str, type] = {
    cls.kind: cls
    for cls in (
        CircleCommand, TransitionCommand, EquilibriumTransitionCommand, OrbitCommand, WindOrbitCommand
    )
}  # fmt: skip
#: The scenario's blend names and the :func:`cosim.planning.paths.make_blend` names they select.
BLEND_NAMES = {"erf": "erf", "polynomial": "smoothstep", "exp": "exp", "cosine": "cosine"}


def file_key(field_name: str) -> str:
    """The scenario-file key of a command field (radians in code, degrees in the file)."""
    return field_name[: -len("_rad")] + "_deg" if field_name.endswith("_rad") else field_name


def command_keys(kind: str) -> tuple[str, ...]:
    """The file keys that ``[path]`` of this kind accepts (besides ``kind``)."""
    return tuple(file_key(f.name) for f in dataclasses.fields(PATH_COMMANDS[kind]))


def path_command(table: Mapping[str, Any], source: str) -> PathCommand:
    """The typed command of a ``[path]`` table whose values have been type-checked.

    Parameters
    ----------
    table : mapping
        ``kind`` and the keys the file sets (no defaults filled in).
    source : str
        The scenario file, for the error message.

    Raises
    ------
    InputError
        A required key that is missing.

    Notes
    -----
    Keys of other kinds (left over when ``--set path.kind=...`` switches the kind) are not used;
    :func:`unused_keys_note` names them.
    """
    kind = table["kind"]
    cls = PATH_COMMANDS[kind]
    values: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        key = file_key(f.name)
        if key in table:
            value = table[key]
            if key.endswith("_deg"):
                value = math.radians(value)
            elif key == "center_m":
                value = (float(value[0]), float(value[1]))
            elif isinstance(value, int) and not isinstance(value, bool) and f.type != "int":
                value = float(value)
            values[f.name] = value
        elif f.default is dataclasses.MISSING:
            raise InputError(f"{source}: path.kind '{kind}' needs path.{key}")
    return cls(**values)


def unused_keys_note(table: Mapping[str, Any], source: str, only: Iterable[str] | None = None) -> str:
    """A note naming the ``[path]`` keys that its kind does not use ("" when there are none).

    `only`, when given, limits the note to these keys (e.g. those set on the command line when the
    command line also switched the kind: the file's keys of its own kind are then expected).
    """
    kind = table["kind"]
    unused = sorted(set(table) - {"kind"} - set(command_keys(kind)))
    if only is not None:
        unused = [key for key in unused if key in set(only)]
    if not unused:
        return ""
    keys = ", ".join(f"path.{key}" for key in unused)
    accepted = ", ".join(command_keys(kind))
    return f"note: {source}: {keys} not used by path.kind '{kind}' (its keys: {accepted})"


def command_table(command: PathCommand) -> dict[str, Any]:
    """The command as a file table (``kind`` and every key, defaults included, degrees)."""
    out: dict[str, Any] = {"kind": command.kind}
    for f in dataclasses.fields(command):
        value = getattr(command, f.name)
        if f.name.endswith("_rad"):
            value = math.degrees(value)
        elif isinstance(value, tuple):
            value = list(value)
        if value is not None:
            out[file_key(f.name)] = value
    return out
