"""JSBSim towplane wrapper: load the model, step it, read and write the per-frame properties in SI and ENU.

This module is the JSBSim boundary. Everything outside it is SI in the project's flat-earth ENU
frame (x east, y north, z up, origin on the ground below the orbit centre); everything inside
JSBSim is ft, lbf, slug and a round, rotating WGS84 earth. All conversions happen in
:mod:`cosim.flight.frames`; the hitch read-out is :mod:`cosim.flight.hitch`, the steady-turn trim
:mod:`cosim.flight.trim` and the linear model :mod:`cosim.flight.linearization` (both also reached
as :meth:`Towplane.initialize_orbit` and :meth:`Towplane.linearize`).

Frames
------
- **ENU.** The local tangent plane at a fixed geodetic origin (``origin_lat_deg``,
  ``origin_lon_deg``, height 0 on the WGS84 ellipsoid; :class:`cosim.flight.frames.EnuFrame`).
  ECEF positions and velocities from JSBSim are rotated into it with one constant matrix. Over
  the few kilometres of a towed-cable orbit the flat-earth approximation costs little: the tangent
  plane drops below the ellipsoid by d^2 / (2 R_earth), 2.5 mm at 178 m from the origin and 0.8 m
  at 3.2 km. The ENU altitude is therefore the height above the tangent plane, not the height above
  sea level; JSBSim's atmosphere uses its own geodetic altitude, which differs from ENU z by that
  same amount.
- **NED.** JSBSim's LOCAL frame, used for the tow force and the wind. At the aircraft it differs
  from the fixed ENU axes by the angle subtended at the earth's centre (about 3e-5 rad at 178 m);
  vectors are converted with the simple axis swap (N, E, D) = (y, x, -z).
- **Body.** x forward, y right, z down, origin at the CG. The structural frame of the XML
  (x aft, y right, z up, inches in JSBSim's properties) maps to it by (-dx, dy, -dz).

One-frame lag of the tow force
------------------------------
JSBSim computes the derivatives at the end of ``run()`` and integrates with them in the *next*
``run()``. A tow force written before ``run()`` number k therefore shows up in
``accelerations/*`` right after run k (exactly F/m, see the tests), but moves the state first
during run k + 1: a lag of one frame (1/120 s) between the cable's force and its effect on the
towplane (``TOW_FORCE_LAG_FRAMES``, measured in ``tests/flight/test_towplane.py``). The coupling loop
must accept it or extrapolate the force by one frame.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cosim.flight import linearization, trim
from cosim.flight._jsbsim import jsbsim
from cosim.flight.controls import Controls, clip
from cosim.flight.frames import (
    DEFAULT_ORIGIN_LAT_DEG,
    DEFAULT_ORIGIN_LON_DEG,
    KG_PER_SLUG,
    M_PER_FT,
    N_PER_LBF,
    EnuFrame,
    enu_to_ned,
    local_to_body,
)
from cosim.flight.hitch import (
    AIR_DATA,
    BODY_RATES,
    EULER_ANGLES,
    FRAME_BUFFER_SIZE,
    FRAME_GEOMETRY,
    FRAME_KINEMATICS,
    FRAME_PROPERTIES,
    FRAME_READS,
    HITCH_LOCATION_PROPERTIES,
    N_GUIDANCE_INPUTS,
    frame_reader,
    guidance_values,
    hitch_kinematics,
    tow_force_components_lbf,
)
from cosim.flight.linearization import LinearModel
from cosim.physics.atmosphere import WindField

#: Frames by which a tow force written before run() k lags: it acts from step k + 1.
TOW_FORCE_LAG_FRAMES = 1

#: JSBSim properties read by :meth:`Towplane.state` besides those of the hitch, in its order.
_STATE_PROPERTIES = (
    "simulation/sim-time-sec",
    "velocities/vt-fps",
    "aero/alpha-rad",
    "aero/beta-rad",
    "fcs/throttle-pos-norm",
    "accelerations/Nz",
    "propulsion/engine/engine-rpm",
    "propulsion/engine/thrust-lbs",
)
#: The commands written by :meth:`Towplane.set_controls`, in its order.
_CONTROL_PROPERTIES = (
    "fcs/throttle-cmd-norm",
    "fcs/elevator-cmd-norm",
    "fcs/aileron-cmd-norm",
    "fcs/rudder-cmd-norm",
    "fcs/mixture-cmd-norm",
    "fcs/advance-cmd-norm",
)
#: The tow force's properties written by :meth:`Towplane.set_tow_force`, in its order.
_TOW_PROPERTIES = (
    "external_reactions/tow/magnitude",
    "external_reactions/tow/x",
    "external_reactions/tow/y",
    "external_reactions/tow/z",
)


def _changes_state(function: Callable[..., Any]) -> Callable[..., Any]:
    """`function` (towplane, ...) as a method that marks the frame's read-out stale before and after."""

    @functools.wraps(function)
    def method(self: Towplane, *args: Any, **kwargs: Any) -> Any:
        self._stale()
        try:
            return function(self, *args, **kwargs)
        finally:
            self._stale()

    return method


def default_aircraft_dir() -> Path:
    """The repository's ``aircraft/`` directory, located relative to the package."""
    return Path(__file__).resolve().parents[2] / "aircraft"


@dataclass(frozen=True)
class FrameIO:
    """The towplane's per-frame JSBSim calls for a compiled coupling loop (:meth:`Towplane.frame_io`).

    Attributes
    ----------
    run : callable
        ``run() -> bool``: one JSBSim frame (False on failure).
    read : callable
        ``read() -> tuple``: the frame's :data:`~cosim.flight.hitch.FRAME_PROPERTIES` values.
    control_setters : tuple of callable
        Throttle, elevator, aileron, rudder commands (normalized).
    tow_setters : tuple of callable
        The tow force's NED components [lbf] (its magnitude is 1).
    """

    run: Callable[[], bool]
    read: Callable[[], tuple]
    control_setters: tuple
    tow_setters: tuple


@dataclass(frozen=True)
class TowplaneState:
    """Snapshot of the towplane in SI and ENU (see :meth:`Towplane.state`)."""

    time_s: float
    position_enu_m: np.ndarray
    velocity_enu_m_s: np.ndarray
    roll_rad: float
    pitch_rad: float
    heading_rad: float
    body_rates_rad_s: np.ndarray
    airspeed_m_s: float
    alpha_rad: float
    beta_rad: float
    throttle: float
    altitude_m: float
    load_factor: float
    engine_rpm: float
    thrust_N: float
    mass_kg: float
    hitch_position_enu_m: np.ndarray
    hitch_velocity_enu_m_s: np.ndarray


class Towplane:
    """The project's JSBSim towplane, in SI and ENU.

    Parameters
    ----------
    model : str
        Aircraft name (directory and XML file under ``aircraft_dir``).
    aircraft_dir : path, optional
        Directory that holds ``<model>/<model>.xml``; default: the repository's ``aircraft/``.
    dt_s : float
        JSBSim time step (default 1/120 s).
    origin_lat_deg, origin_lon_deg : float
        Geodetic origin of the ENU frame (on the WGS84 ellipsoid, height 0).
    mixture : float
        Mixture command (0.85 is best power at 2500 m for the IO-360 model).
    prop_advance : float
        Propeller governor command (1 = maximum rpm, 2700).

    Raises
    ------
    FileNotFoundError, RuntimeError
        When the aircraft file is missing or JSBSim refuses to load it.
    """

    def __init__(
        self,
        model: str = "towplane",
        aircraft_dir: str | os.PathLike | None = None,
        *,
        dt_s: float = 1.0 / 120.0,
        origin_lat_deg: float = DEFAULT_ORIGIN_LAT_DEG,
        origin_lon_deg: float = DEFAULT_ORIGIN_LON_DEG,
        mixture: float = 0.85,
        prop_advance: float = 1.0,
    ) -> None:
        directory = Path(aircraft_dir) if aircraft_dir is not None else default_aircraft_dir()
        xml = directory / model / f"{model}.xml"
        if not xml.is_file():
            raise FileNotFoundError(f"aircraft file not found: {xml}")
        root = jsbsim.get_default_root_dir()
        fdm = jsbsim.FGFDMExec(root)
        fdm.set_debug_level(0)
        fdm.set_aircraft_path(str(directory))
        fdm.set_engine_path(os.path.join(root, "engine"))
        fdm.set_systems_path(os.path.join(root, "systems"))
        if not fdm.load_model(model):
            raise RuntimeError(f"JSBSim could not load aircraft {model!r} from {directory}")
        fdm.set_dt(dt_s)
        self.fdm = fdm
        self.model = model
        self.dt_s = float(dt_s)
        self.mixture = float(mixture)
        self.prop_advance = float(prop_advance)
        #: The ENU frame of every position and velocity in and out of the wrapper.
        self.frame = EnuFrame(math.radians(origin_lat_deg), math.radians(origin_lon_deg))
        # Property nodes for the per-frame reads and writes: a node's get/set is about 5x cheaper
        # than a lookup by name (0.06 against 0.3 us), which matters at 120 Hz.
        self._property_manager = fdm.get_property_manager()
        self._nodes: dict[str, Any] = {}
        self._frame_getters = tuple(self._node(name).get_double_value for name in FRAME_PROPERTIES)
        self._state_getters = [self._node(name).get_double_value for name in _STATE_PROPERTIES]
        self._throttle_position = self._node("fcs/throttle-pos-norm").get_double_value
        self._control_setters = [self._node(name).set_double_value for name in _CONTROL_PROPERTIES]
        self._tow_setters = [self._node(name).set_double_value for name in _TOW_PROPERTIES]
        # The per-frame read-out: read and computed once after every run() (Towplane.run), used by
        # every reader of that frame; any other change of JSBSim's state (trim, linearization)
        # marks it stale and the next reader reads afresh. The reads, their kinematics and what
        # the hitch kinematics needs besides (hitch.hitch_kinematics) are views of one array.
        self.frame_buffer = np.zeros(FRAME_BUFFER_SIZE)
        self._reads = self.frame_buffer[FRAME_READS]
        self._kin = self.frame_buffer[FRAME_KINEMATICS].reshape(4, 3)
        self._frame_geometry = self.frame_buffer[FRAME_GEOMETRY].reshape(5, 3)
        self._frame_geometry[0:3] = self.frame.ecef_to_enu
        self._frame_geometry[3] = self.frame.origin_ecef_m
        self._frame_geometry[4] = [self._node(name).get_double_value() for name in HITCH_LOCATION_PROPERTIES]
        self._guidance = np.zeros(N_GUIDANCE_INPUTS)
        self._fresh = False
        self._control_values = dataclasses.astuple(Controls())
        self._tow_enu = np.zeros(3)
        #: Frames run so far to settle the engine (a cost counter).
        self.settle_frames = 0
        self.set_tow_force(np.zeros(3))

    # ----- conversions that need the origin --------------------------------------------------
    def enu_to_geodetic(self, position_enu_m: np.ndarray) -> tuple[float, float, float]:
        """ENU position [m] to geodetic (lat [rad], lon [rad], ellipsoidal height [m])."""
        return self.frame.to_geodetic(position_enu_m)

    def local_to_body_matrix(self) -> np.ndarray:
        """Current NED-to-body rotation matrix."""
        f = self.fdm
        return local_to_body(f["attitude/phi-rad"], f["attitude/theta-rad"], f["attitude/psi-rad"])

    # ----- read-out ---------------------------------------------------------------------------
    def _node(self, name: str):
        """The (cached) JSBSim property node of `name`."""
        node = self._nodes.get(name)
        if node is None:
            node = self._property_manager.get_node(name, True)
            self._nodes[name] = node
        return node

    def _set(self, name: str, value: float) -> None:
        self._node(name).set_double_value(value)

    def _read_frame(self) -> None:
        """Read :data:`~cosim.flight.hitch.FRAME_PROPERTIES` and compute the kinematics.

        Only :meth:`run` marks the result as the frame's (fresh): a reader between other changes
        of the state (a trim's iterations) reads afresh every time.
        """
        reads = self._reads
        reads[:] = [get() for get in self._frame_getters]
        hitch_kinematics(reads, self._frame_geometry, self._kin)

    def _kinematics(self) -> np.ndarray:
        """CG and hitch position and velocity in ENU, rows (p_cg, v_cg, p_hitch, v_hitch) [m, m/s].

        The read-out of the last :meth:`run` (one compiled call of
        :func:`cosim.flight.hitch.hitch_kinematics` on the raw property values), or a fresh one
        when JSBSim's state was changed otherwise since. A copy: callers may keep it.
        """
        if not self._fresh:
            self._read_frame()
        return self._kin.copy()

    def _stale(self) -> None:
        """JSBSim's state was changed other than by :meth:`run`: read it afresh when next asked."""
        self._fresh = False

    def attitude_and_air_data(self) -> tuple[float, ...]:
        """Roll, pitch, heading [rad], true airspeed [m/s], angle of attack and side-slip [rad] (floats).

        From the frame's read-out (:meth:`state` reads more and builds a snapshot).
        """
        if not self._fresh:
            self._read_frame()
        r = self._reads.tolist()
        roll, pitch, heading = r[EULER_ANGLES]
        vt, alpha, beta = r[AIR_DATA]
        return roll, pitch, heading, vt * M_PER_FT, alpha, beta

    def cg_state(self) -> tuple[np.ndarray, np.ndarray]:
        """CG position [m] and velocity [m/s] in ENU."""
        out = self._kinematics()
        return out[0], out[1]

    def hitch_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Tow-hitch position [m] and velocity [m/s] in ENU.

        Position: CG (ECEF) plus the body-to-ECEF rotation of the hitch offset. Velocity: the CG's
        earth-relative velocity plus omega x r_hitch, with omega the body rate relative to the
        earth (``velocities/p|q|r-rad_sec``).
        """
        out = self._kinematics()
        return out[2], out[3]

    def guidance_inputs(self) -> tuple[float, ...]:
        """The autopilot's per-frame inputs as plain floats (SI, ENU; cheaper than :meth:`state`).

        The autopilot guides the tow hitch (the point the plan is made for), so the position and
        velocity come first for the hitch; the CG's velocity is there for the wind estimate (air
        data are measured at the CG) and the hitch's offset from the CG for the CG's share of the
        feed-forward.

        Returns
        -------
        tuple of float
            Hitch position (x, y, z) and velocity (vx, vy, vz), hitch minus CG (dx, dy, dz), CG
            velocity (vx, vy, vz), Euler angles (roll, pitch, heading), body rates (p, q, r), true
            airspeed, angle of attack and side-slip.
        """
        out = self._guidance
        self.guidance_inputs_into(out)
        return tuple(out.tolist())

    def guidance_inputs_into(self, out: np.ndarray) -> None:
        """:meth:`guidance_inputs` into a float array `out` (21,), with no Python floats made (per frame)."""
        if not self._fresh:
            self._read_frame()
        guidance_values(self._kin, self._reads, out)

    def state(self) -> TowplaneState:
        """Current state in SI and ENU."""
        p, v, hp, hv = self._kinematics()
        reads = self._reads
        roll, pitch, heading = reads[EULER_ANGLES]
        time_s, vt_fps, alpha, beta, throttle, nz, rpm, thrust_lbf = [get() for get in self._state_getters]
        return TowplaneState(
            time_s=time_s,
            position_enu_m=p,
            velocity_enu_m_s=v,
            roll_rad=roll,
            pitch_rad=pitch,
            heading_rad=heading,
            body_rates_rad_s=reads[BODY_RATES].copy(),
            airspeed_m_s=vt_fps * M_PER_FT,
            alpha_rad=alpha,
            beta_rad=beta,
            throttle=throttle,
            altitude_m=float(p[2]),
            load_factor=nz,
            engine_rpm=rpm,
            thrust_N=thrust_lbf * N_PER_LBF,
            mass_kg=self.mass_kg,
            hitch_position_enu_m=hp,
            hitch_velocity_enu_m_s=hv,
        )

    @property
    def throttle_position(self) -> float:
        """The throttle's position (0..1)."""
        return self._throttle_position()

    @property
    def mass_kg(self) -> float:
        """Current mass [kg] (changes slowly as fuel burns)."""
        return self.fdm["inertia/mass-slugs"] * KG_PER_SLUG

    @property
    def time_s(self) -> float:
        """Simulation time [s]."""
        return self.fdm["simulation/sim-time-sec"]

    def air_density_kg_m3(self) -> float:
        """JSBSim's air density at the aircraft [kg/m^3]."""
        return self.fdm["atmosphere/rho-slugs_ft3"] * KG_PER_SLUG / M_PER_FT**3

    def gravity_m_s2(self) -> float:
        """JSBSim's gravitational acceleration [m/s^2] (WGS84 with J2; without the centrifugal part)."""
        return self.fdm["accelerations/gravity-ft_sec2"] * M_PER_FT

    # ----- inputs -----------------------------------------------------------------------------
    def set_tow_force(self, force_enu_N: np.ndarray) -> None:
        """Set the force the cable puts on the towplane, in ENU [N].

        It is converted once to NED lbf and written as direction components with magnitude 1
        (JSBSim does not renormalize the direction). It acts from the next frame but one; see the
        module docstring.
        """
        if isinstance(force_enu_N, np.ndarray):
            values = force_enu_N.tolist()
        else:
            values = [float(f) for f in force_enu_N]
        north, east, down = tow_force_components_lbf(*values)
        tow = self._tow_enu
        tow[0], tow[1], tow[2] = values
        magnitude, x, y, z = self._tow_setters
        magnitude(1.0)  # the direction carries the lbf components
        x(north)
        y(east)
        z(down)

    @property
    def tow_force_enu_N(self) -> np.ndarray:
        """The tow force last set [N, ENU]."""
        return self._tow_enu.copy()

    def set_controls(
        self,
        controls: Controls | None = None,
        *,
        throttle: float | None = None,
        elevator: float | None = None,
        aileron: float | None = None,
        rudder: float | None = None,
    ) -> Controls:
        """Set the normalized commands (a :class:`Controls` or individual keywords); returns them.

        Values are clipped to their ranges (throttle 0..1, surfaces -1..1).
        """
        c = controls or self.controls
        self.set_control_values(
            c.throttle if throttle is None else throttle,
            c.elevator if elevator is None else elevator,
            c.aileron if aileron is None else aileron,
            c.rudder if rudder is None else rudder,
        )
        return self.controls

    def set_control_values(self, throttle: float, elevator: float, aileron: float, rudder: float) -> None:
        """:meth:`set_controls` on four plain floats, without a :class:`Controls` (the per-frame path).

        Clipped the same way (throttle 0..1, surfaces -1..1); :attr:`controls` gives them back.
        """
        throttle_, elevator_, aileron_, rudder_, mixture_, advance_ = self._control_setters
        values = (
            clip(throttle, 0.0, 1.0), clip(elevator, -1.0, 1.0),
            clip(aileron, -1.0, 1.0), clip(rudder, -1.0, 1.0),
        )  # fmt: skip
        throttle_(values[0])
        elevator_(values[1])
        aileron_(values[2])
        rudder_(values[3])
        mixture_(self.mixture)
        advance_(self.prop_advance)
        self._control_values = values

    @property
    def controls(self) -> Controls:
        """The commands last set."""
        throttle, elevator, aileron, rudder = self._control_values
        return Controls(throttle=throttle, elevator=elevator, aileron=aileron, rudder=rudder)

    def set_wind(
        self, wind: WindField | None, altitude_m: float | None = None, gust_m_s: np.ndarray | None = None
    ) -> np.ndarray:
        """Set JSBSim's wind to the field's value at the towplane's altitude; returns it (ENU m/s).

        Call it every step: the field varies with altitude. ``None`` means calm air. `gust_m_s`
        (ENU, (3,)) is turbulence added on top (JSBSim's own turbulence model stays off).
        """
        if altitude_m is None:
            altitude_m = float(self.cg_state()[0][2])
        w = np.zeros(3) if wind is None else np.asarray(wind.velocity(altitude_m), dtype=float)
        if gust_m_s is not None:
            w = w + gust_m_s
        ned = enu_to_ned(w) / M_PER_FT
        self._set("atmosphere/wind-north-fps", float(ned[0]))
        self._set("atmosphere/wind-east-fps", float(ned[1]))
        self._set("atmosphere/wind-down-fps", float(ned[2]))
        return w

    # ----- stepping ---------------------------------------------------------------------------
    def run(self, steps: int = 1) -> None:
        """Advance JSBSim by `steps` frames of ``dt_s``.

        Raises
        ------
        RuntimeError
            If JSBSim reports a failure.
        """
        self._fresh = False
        for _ in range(steps):
            if not self.fdm.run():
                raise RuntimeError("JSBSim run() returned False")
        self._read_frame()
        self._fresh = True

    def frame_io(self) -> FrameIO:
        """The per-frame reads and writes for a compiled coupling loop (:class:`FrameIO`).

        The caller steps JSBSim with ``FrameIO.run`` and passes ``FrameIO.read()`` to
        :func:`cosim.flight.hitch.read_frame` with :attr:`frame_buffer`; it writes the controls (clipped,
        as :meth:`set_control_values` does) and the tow force's lbf components
        (:func:`cosim.flight.hitch.tow_force_components_lbf`) with the setters, then calls
        :meth:`frames_stepped`. The constant commands (mixture, propeller, the tow force's magnitude 1)
        are written here, once.
        """
        _, _, _, _, mixture, advance = self._control_setters
        mixture(self.mixture)
        advance(self.prop_advance)
        self._tow_setters[0](1.0)
        return FrameIO(
            run=self.fdm.run,
            read=frame_reader(self._frame_getters),
            control_setters=tuple(self._control_setters[:4]),
            tow_setters=tuple(self._tow_setters[1:]),
        )

    def frames_stepped(self, control_values: tuple[float, ...], tow_force_enu_N: np.ndarray) -> None:
        """Frames were stepped through :meth:`frame_io`: keep what they wrote.

        `control_values` and `tow_force_enu_N` are the controls and the tow force last written; the
        frame buffer holds the last frame's read-out.
        """
        self._control_values = tuple(control_values)
        self._tow_enu[:] = tow_force_enu_N
        self._fresh = True

    # ----- trim and linearization ------------------------------------------------------------
    #: Place the towplane on a level circular orbit and trim it there with the tow force applied:
    #: :func:`cosim.flight.trim.initialize_orbit`, bound as a method (``towplane.initialize_orbit(
    #: radius_m, airspeed_m_s, altitude_m, ...)``), so that its signature and defaults live in one place.
    initialize_orbit = _changes_state(trim.initialize_orbit)
    #: Trim the towplane so that its *tow hitch* is on a level orbit (:func:`cosim.flight.trim.
    #: initialize_tow_point_orbit`, bound as a method like :attr:`initialize_orbit`).
    initialize_tow_point_orbit = _changes_state(trim.initialize_tow_point_orbit)

    def linearize(self) -> LinearModel:
        """Linear model about the current (trimmed) state, in SI.

        :func:`cosim.flight.linearization.linearize` of this towplane's JSBSim model; it leaves the
        state disturbed, so linearize a towplane that does not fly on.
        """
        self._stale()
        try:
            return linearization.linearize(self)
        finally:
            self._stale()
