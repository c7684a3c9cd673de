"""JSBSim towplane wrapper: load, trim in a steady turn with the tow force, step, read the hitch.

This module is the JSBSim boundary. Everything outside it is SI in the project's flat-earth ENU
frame (x east, y north, z up, origin on the ground below the orbit centre); everything inside
JSBSim is ft, lbf, slug and a round, rotating WGS84 earth. All conversions happen here and in
:mod:`cosim.flight.frames`.

Frames
------
- **ENU.** The local tangent plane at a fixed geodetic origin (``origin_lat_deg``,
  ``origin_lon_deg``, height 0 on the WGS84 ellipsoid). ECEF positions and velocities from JSBSim
  are rotated into it with one constant matrix. Over the few kilometres of a towed-cable orbit
  the flat-earth approximation costs little: the tangent plane drops below the ellipsoid by
  d^2 / (2 R_earth), 2.5 mm at 178 m from the origin and 0.8 m at 3.2 km. The ENU altitude is
  therefore the height above the tangent plane, not the height above sea level; JSBSim's
  atmosphere uses its own geodetic altitude, which differs from ENU z by that same amount.
- **NED.** JSBSim's LOCAL frame, used for the tow force. At the aircraft it differs from the
  fixed ENU axes by the angle subtended at the earth's centre (about 3e-5 rad at 178 m); the
  force is converted with the simple axis swap (N, E, D) = (y, x, -z).
- **Body.** x forward, y right, z down, origin at the CG. The structural frame of the XML
  (x aft, y right, z up, inches in JSBSim's properties) maps to it by (-dx, dy, -dz).

Earth rotation stays on in JSBSim (Coriolis acceleration 2 Omega_e V ~ 5e-3 m/s^2 at 35 m/s);
the trim absorbs it.

One-frame lag of the tow force
------------------------------
JSBSim computes the derivatives at the end of ``run()`` and integrates with them in the *next*
``run()``. A tow force written before ``run()`` number k therefore shows up in
``accelerations/*`` right after run k (exactly F/m, see the tests), but moves the state first
during run k + 1: a lag of one frame (1/120 s) between the cable's force and its effect on the
towplane (``TOW_FORCE_LAG_FRAMES``, measured in ``tests/test_towplane.py``). The coupling loop
must accept it or extrapolate the force by one frame.

Trim
----
:meth:`Towplane.initialize_orbit` solves for alpha, bank, throttle, elevator, aileron and
rudder with ``scipy.optimize.least_squares`` (finite-difference step 1e-3), with the six body
accelerations and the turn-rate error as residuals. Each evaluation writes a complete IC
(attitude, body velocities, the body rates of the steady turn), runs ``run_ic()``, settles the
engine with the airframe frozen (JSBSim's own ``get_steady_state`` does not converge right after
``run_ic()``), re-applies the IC, and evaluates the derivatives at zero time step three times
(alpha-dot uses the previous pass's accelerations).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numba
import numpy as np
from scipy.optimize import least_squares

from cosim.flight.frames import (
    DEFAULT_ORIGIN_LAT_DEG,
    DEFAULT_ORIGIN_LON_DEG,
    KG_PER_SLUG,
    M_PER_FT,
    M_PER_IN,
    N_PER_LBF,
    ecef_to_enu_matrix,
    ecef_to_geodetic,
    enu_to_ned,
    geodetic_to_ecef,
    level_flight_attitude,
    local_to_body,
)
from cosim.physics.atmosphere import WindField, isa_density

os.environ.setdefault("JSBSIM_DEBUG", "0")
import jsbsim  # noqa: E402  (JSBSIM_DEBUG must be set before the import)

#: Frames by which a tow force written before run() k lags: it acts from step k + 1.
TOW_FORCE_LAG_FRAMES = 1


def default_aircraft_dir() -> Path:
    """The repository's ``aircraft/`` directory, located relative to the package."""
    return Path(__file__).resolve().parents[2] / "aircraft"


# ---------------------------------------------------------------------------------------------
# Results
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Controls:
    """Normalised control commands.

    Parameters
    ----------
    throttle : float
        0 (idle) .. 1 (full).
    elevator : float
        -1 .. 1, positive = trailing edge down (nose down); full scale 25 deg.
    aileron : float
        -1 .. 1, positive rolls right (right wing down); full scale 20 deg.
    rudder : float
        -1 .. 1, positive = trailing edge left (nose left); full scale 25 deg.
    """

    throttle: float = 0.6
    elevator: float = 0.0
    aileron: float = 0.0
    rudder: float = 0.0


@dataclass(frozen=True)
class TrimResult:
    """Outcome of :meth:`Towplane.initialize_orbit`.

    Attributes
    ----------
    controls : Controls
        The trimmed controls (already applied to the model).
    alpha_rad, beta_rad, bank_rad, pitch_rad, heading_rad : float
        Trimmed aerodynamic and Euler angles (bank positive right wing down; a counter-clockwise
        orbit has a negative bank).
    throttle : float
        Same as ``controls.throttle``.
    turn_rate_rad_s : float
        Commanded rate of turn about ENU +z (positive counter-clockwise).
    residual_norm : float
        Norm of the scaled residual vector (body accelerations in m/s^2, angular accelerations
        in rad/s^2 times 10 m, turn-rate error in rad/s times the airspeed).
    residuals : numpy.ndarray
        The residuals (udot, vdot, wdot [m/s^2], pdot, qdot, rdot [rad/s^2], psidot error [rad/s]).
    success : bool
        True when the residual norm is below ``tolerance`` and no control is saturated.
    evaluations : int
        Number of model evaluations used.
    message : str
        Solver message.
    """

    controls: Controls
    alpha_rad: float
    beta_rad: float
    bank_rad: float
    pitch_rad: float
    heading_rad: float
    throttle: float
    turn_rate_rad_s: float
    residual_norm: float
    residuals: np.ndarray
    success: bool
    evaluations: int
    message: str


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


@dataclass(frozen=True)
class LinearModel:
    """Linear model dx/dt = A x + B u, y = C x + D u about a trim point, in SI.

    States and outputs follow JSBSim's FGLinearization order; speeds are in m/s, altitude in m,
    angles in rad, rates in rad/s, engine speed in rpm. Inputs are the normalised commands
    (throttle, aileron, elevator, rudder) with the sign conventions of :class:`Controls`.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    x_names: tuple[str, ...]
    u_names: tuple[str, ...]
    y_names: tuple[str, ...]
    x0: np.ndarray
    u0: np.ndarray

    def index(self, name: str) -> int:
        """Index of a state name in ``x_names``."""
        return self.x_names.index(name)


#: JSBSim linearisation names -> (SI name, factor from JSBSim unit to SI).
_LIN_UNITS = {
    "Vt": ("airspeed_m_s", M_PER_FT),
    "Alpha": ("alpha_rad", 1.0),
    "Theta": ("pitch_rad", 1.0),
    "Q": ("q_rad_s", 1.0),
    "Rpm0": ("engine_rpm", 1.0),
    "Beta": ("beta_rad", 1.0),
    "Phi": ("roll_rad", 1.0),
    "P": ("p_rad_s", 1.0),
    "Psi": ("heading_rad", 1.0),
    "R": ("r_rad_s", 1.0),
    "Latitude": ("latitude_rad", 1.0),
    "Longitude": ("longitude_rad", 1.0),
    "Alt": ("altitude_m", M_PER_FT),
}
#: Engine settling with the airframe frozen: step, frames per convergence check, tolerance.
_SETTLE_DT_S = 1.0 / 120.0
#: Below this engine speed the trim restarts the engine (a trial at idle may have stopped it).
_RESTART_RPM = 500.0
_SETTLE_CHUNK = 30
_SETTLE_MAX_CHUNKS = 200
_SETTLE_RPM_TOL = 1e-4

_INTEGRATORS = (
    "simulation/integrator/rate/rotational",
    "simulation/integrator/rate/translational",
    "simulation/integrator/position/rotational",
    "simulation/integrator/position/translational",
)
_LIN_INPUTS = {"ThtlCmd": "throttle", "DaCmd": "aileron", "DeCmd": "elevator", "DrCmd": "rudder"}


@dataclass
class _OrbitSpec:
    radius_m: float
    airspeed_m_s: float
    altitude_m: float
    azimuth_rad: float
    center_enu_m: np.ndarray
    direction: int
    tow_force_enu_N: np.ndarray = field(default_factory=lambda: np.zeros(3))


# ---------------------------------------------------------------------------------------------
# The wrapper
# ---------------------------------------------------------------------------------------------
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
        self._origin_lat = math.radians(origin_lat_deg)
        self._origin_lon = math.radians(origin_lon_deg)
        self._origin_ecef = geodetic_to_ecef(self._origin_lat, self._origin_lon, 0.0)
        self._hitch_reads = np.zeros(len(_HITCH_PROPERTIES))
        self._ecef_to_enu = ecef_to_enu_matrix(self._origin_lat, self._origin_lon)
        # Property nodes for the per-frame reads and writes: a node's get/set is about 5x cheaper
        # than a lookup by name (0.06 against 0.3 us), which matters at 120 Hz.
        self._property_manager = fdm.get_property_manager()
        self._nodes: dict[str, Any] = {}
        self._hitch_getters = [self._node(name).get_double_value for name in _HITCH_PROPERTIES]
        self._state_getters = [self._node(name).get_double_value for name in _STATE_PROPERTIES]
        self._control_setters = [self._node(name).set_double_value for name in _CONTROL_PROPERTIES]
        self._tow_setters = [self._node(name).set_double_value for name in _TOW_PROPERTIES]
        self._vt_get = self._node("velocities/vt-fps").get_double_value
        self._alpha_get = self._node("aero/alpha-rad").get_double_value
        self._beta_get = self._node("aero/beta-rad").get_double_value
        self._propagate = fdm.get_propagate()
        self._controls = Controls()
        self._tow_enu = np.zeros(3)
        self._wind_field: WindField | None = None
        self._orbit: _OrbitSpec | None = None
        #: Frames run so far to settle the engine (a cost counter).
        self.settle_frames = 0
        self.set_tow_force(np.zeros(3))

    # ----- conversions that need the origin --------------------------------------------------
    def enu_to_geodetic(self, position_enu_m: np.ndarray) -> tuple[float, float, float]:
        """ENU position [m] to geodetic (lat [rad], lon [rad], ellipsoidal height [m])."""
        r = self._origin_ecef + self._ecef_to_enu.T @ np.asarray(position_enu_m, dtype=float)
        return ecef_to_geodetic(r)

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

    def _kinematics(self) -> np.ndarray:
        """CG and hitch position and velocity in ENU, rows (p_cg, v_cg, p_hitch, v_hitch) [m, m/s].

        One compiled call (:func:`_hitch_kinematics`) on the raw property values: this runs at
        every frame of the coupled loop.
        """
        reads = self._hitch_reads
        reads[:] = [get() for get in self._hitch_getters]
        out = np.empty((4, 3))
        _hitch_kinematics(reads, self._origin_ecef, self._ecef_to_enu, out)
        return out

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

        Returns
        -------
        tuple of float
            (x, y, z, vx, vy, vz) of the CG, Euler angles (roll, pitch, heading), body rates
            (p, q, r), true airspeed, angle of attack and side-slip.
        """
        out = self._kinematics()
        r = self._hitch_reads
        vt, alpha, beta = self._vt_get(), self._alpha_get(), self._beta_get()
        return (*out[0].tolist(), *out[1].tolist(), *r[8:14].tolist(), vt * M_PER_FT, alpha, beta)

    def state(self) -> TowplaneState:
        """Current state in SI and ENU."""
        p, v, hp, hv = self._kinematics()
        reads = self._hitch_reads
        time_s, vt_fps, alpha, beta, throttle, nz, rpm, thrust_lbf = [get() for get in self._state_getters]
        return TowplaneState(
            time_s=time_s,
            position_enu_m=p,
            velocity_enu_m_s=v,
            roll_rad=reads[8],
            pitch_rad=reads[9],
            heading_rad=reads[10],
            body_rates_rad_s=reads[11:14].copy(),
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
        (JSBSim does not renormalise the direction). It acts from the next frame but one; see the
        module docstring.
        """
        force = np.asarray(force_enu_N, dtype=float)
        east, north, up = force.tolist()
        self._tow_enu = force.copy()
        magnitude, x, y, z = self._tow_setters
        magnitude(1.0)  # the direction carries the lbf components
        x(north / N_PER_LBF)  # NED from ENU
        y(east / N_PER_LBF)
        z(-up / N_PER_LBF)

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
        """Set the normalised commands (a :class:`Controls` or individual keywords); returns them.

        Values are clipped to their ranges (throttle 0..1, surfaces -1..1).
        """
        c = controls or self._controls
        new = Controls(
            throttle=_clip(c.throttle if throttle is None else throttle, 0.0, 1.0),
            elevator=_clip(c.elevator if elevator is None else elevator, -1.0, 1.0),
            aileron=_clip(c.aileron if aileron is None else aileron, -1.0, 1.0),
            rudder=_clip(c.rudder if rudder is None else rudder, -1.0, 1.0),
        )
        throttle_, elevator_, aileron_, rudder_, mixture_, advance_ = self._control_setters
        throttle_(new.throttle)
        elevator_(new.elevator)
        aileron_(new.aileron)
        rudder_(new.rudder)
        mixture_(self.mixture)
        advance_(self.prop_advance)
        self._controls = new
        return new

    @property
    def controls(self) -> Controls:
        """The commands last set."""
        return self._controls

    def set_wind(self, wind: WindField | None, altitude_m: float | None = None) -> np.ndarray:
        """Set JSBSim's wind to the field's value at the towplane's altitude; returns it (ENU m/s).

        Call it every step: the field varies with altitude. ``None`` means calm air.
        """
        self._wind_field = wind
        if altitude_m is None:
            altitude_m = float(self.cg_state()[0][2])
        w = np.zeros(3) if wind is None else np.asarray(wind.velocity(altitude_m), dtype=float)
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
        for _ in range(steps):
            if not self.fdm.run():
                raise RuntimeError("JSBSim run() returned False")

    # ----- initial conditions and trim -------------------------------------------------------
    def _set_ic(
        self, spec: _OrbitSpec, alpha: float, beta: float, bank: float, controls: Controls
    ) -> tuple[float, float]:
        """Write the IC for the orbit point and angles, run_ic, settle the engine, return (psi, psidot)."""
        f = self.fdm
        theta_pos = spec.azimuth_rad
        radial = np.array([math.cos(theta_pos), math.sin(theta_pos), 0.0])
        pos = np.array([spec.center_enu_m[0], spec.center_enu_m[1], spec.altitude_m])
        if math.isfinite(spec.radius_m):
            pos = pos + spec.radius_m * radial
        tangent = spec.direction * np.array([-math.sin(theta_pos), math.cos(theta_pos), 0.0])
        lat, lon, h = self.enu_to_geodetic(pos)
        # Course over ground along the tangent, in the NED frame at the aircraft.
        tangent_ecef = self._ecef_to_enu.T @ tangent
        t_local = ecef_to_enu_matrix(lat, lon) @ tangent_ecef
        wind = np.zeros(3) if self._wind_field is None else np.asarray(self._wind_field.velocity(pos[2]))
        # Air-relative velocity direction: ground velocity V_g t minus wind with |v_air| = V.
        v_air_dir = self._air_direction(t_local, wind, spec.airspeed_m_s)
        chi_air = math.atan2(v_air_dir[0], v_air_dir[1])
        psidot = -spec.direction * spec.airspeed_m_s / spec.radius_m
        theta, psi = level_flight_attitude(alpha, beta, bank, chi_air)
        # Ground velocity in body axes: air velocity plus wind (the propagated state is
        # earth-relative; JSBSim's airspeed is that minus the atmosphere's wind).
        v_body_air = spec.airspeed_m_s * np.array(
            [math.cos(alpha) * math.cos(beta), math.sin(beta), math.sin(alpha) * math.cos(beta)]
        )
        v_body = v_body_air + local_to_body(bank, theta, psi) @ enu_to_ned(wind)
        f["ic/lat-geod-rad"] = lat
        f["ic/long-gc-rad"] = lon
        f["ic/h-sl-ft"] = h / M_PER_FT
        self.set_wind(self._wind_field, pos[2])
        # Attitude first, then all three body velocities, so that nothing depends on the previous IC.
        f["ic/phi-rad"] = bank
        f["ic/theta-rad"] = theta
        f["ic/psi-true-rad"] = psi
        f["ic/u-fps"] = v_body[0] / M_PER_FT
        f["ic/v-fps"] = v_body[1] / M_PER_FT
        f["ic/w-fps"] = v_body[2] / M_PER_FT
        f["ic/p-rad_sec"] = -psidot * math.sin(theta)
        f["ic/q-rad_sec"] = psidot * math.cos(theta) * math.sin(bank)
        f["ic/r-rad_sec"] = psidot * math.cos(theta) * math.cos(bank)
        self.set_controls(controls)
        if not f.run_ic():
            raise RuntimeError("JSBSim run_ic() failed")
        self.set_wind(self._wind_field, pos[2])  # run_ic() resets the wind to the IC's (zero)
        if not f["propulsion/engine/set-running"] or f["propulsion/engine/engine-rpm"] < _RESTART_RPM:
            # Starting the engine resets the throttle and mixture commands: apply them again.
            f["propulsion/set-running"] = -1
            self.set_controls(controls)
        self._settle_engine()
        # The settling ran with the airframe frozen in inertial space while the earth turned
        # beneath it: apply the IC again (the engine state is kept) and restart the clock.
        if not f.run_ic():
            raise RuntimeError("JSBSim run_ic() failed")
        self.set_wind(self._wind_field, pos[2])  # run_ic() resets the wind to the IC's (zero)
        f.set_sim_time(0.0)
        return psi, psidot

    def _settle_engine(self) -> None:
        """Bring the engine and propeller to their steady state at the current flight condition.

        The airframe integrators are frozen and JSBSim is run (with a longer step) until the
        engine speed stops changing. ``FGPropulsion.get_steady_state`` is not used: right after
        ``run_ic()`` the engine sees a zero time step and it does not converge.
        """
        f = self.fdm
        saved = [f[name] for name in _INTEGRATORS]
        for name in _INTEGRATORS:
            f[name] = 0
        f["propulsion/fuel_freeze"] = 1
        f.set_dt(_SETTLE_DT_S)
        rpm = f["propulsion/engine/engine-rpm"]
        frames = 0
        for _ in range(_SETTLE_MAX_CHUNKS):
            for _ in range(_SETTLE_CHUNK):
                f.run()
            frames += _SETTLE_CHUNK
            new = f["propulsion/engine/engine-rpm"]
            if abs(new - rpm) < _SETTLE_RPM_TOL:
                break
            rpm = new
        f.set_dt(self.dt_s)
        f["propulsion/fuel_freeze"] = 0
        for name, value in zip(_INTEGRATORS, saved, strict=True):
            f[name] = value
        self.settle_frames += frames

    @staticmethod
    def _air_direction(ground_dir: np.ndarray, wind: np.ndarray, airspeed: float) -> np.ndarray:
        """Unit air-relative velocity direction for a ground track along `ground_dir` (ENU)."""
        w_along = float(wind @ ground_dir)
        w_perp = wind - w_along * ground_dir
        disc = airspeed**2 - float(w_perp @ w_perp)
        if disc <= 0.0:
            raise ValueError("wind too strong for the requested airspeed")
        vg = w_along + math.sqrt(disc)
        v_air = vg * ground_dir - wind
        return v_air / np.linalg.norm(v_air)

    def _derivatives(self) -> np.ndarray:
        """Body accelerations and turn rate at the current state, without advancing time."""
        f = self.fdm
        # JSBSim's alpha-dot and beta-dot use the previous pass's body accelerations: iterate the
        # zero-time-step evaluation to its fixed point so that the result depends on the state only.
        f.suspend_integration()
        for _ in range(3):
            f.run()
        f.resume_integration()
        return np.array(
            [
                f["accelerations/udot-ft_sec2"] * M_PER_FT,
                f["accelerations/vdot-ft_sec2"] * M_PER_FT,
                f["accelerations/wdot-ft_sec2"] * M_PER_FT,
                f["accelerations/pdot-rad_sec2"],
                f["accelerations/qdot-rad_sec2"],
                f["accelerations/rdot-rad_sec2"],
                f["velocities/psidot-rad_sec"],
            ]
        )

    def initialize_orbit(
        self,
        radius_m: float,
        airspeed_m_s: float,
        altitude_m: float,
        azimuth_rad: float = 0.0,
        tow_force_enu_N: np.ndarray | None = None,
        center_enu_m: tuple[float, float] = (0.0, 0.0),
        direction: int = 1,
        wind: WindField | None = None,
        *,
        beta_rad: float = 0.0,
        tolerance: float = 1e-3,
        initial_controls: Controls | None = None,
    ) -> TrimResult:
        """Place the towplane on a level circular orbit and trim it there with the tow force applied.

        Parameters
        ----------
        radius_m, airspeed_m_s, altitude_m : float
            Orbit radius, true airspeed and ENU altitude. ``radius_m = math.inf`` trims straight
            and level flight at the centre, along the direction the orbit tangent would have.
        azimuth_rad : float
            Position angle on the orbit, from east towards north, about the centre.
        tow_force_enu_N : array_like (3,), optional
            Tow force acting at the IC [N, ENU]; it stays applied after the trim.
        center_enu_m : (float, float)
            Orbit centre (east, north) [m].
        direction : {+1, -1}
            +1 counter-clockwise seen from above (the project's convention), -1 clockwise.
        wind : WindField, optional
            Wind; the IC heading is chosen so that the ground track follows the orbit tangent at
            the given airspeed. The trim is then for the local (instantaneous) condition, with the
            turn rate airspeed / radius.
        beta_rad : float
            Side-slip held fixed in the trim (0: coordinated).
        tolerance : float
            Residual norm below which the trim counts as a success.
        initial_controls : Controls, optional
            Starting guess.

        Returns
        -------
        TrimResult

        Notes
        -----
        Unknowns: alpha, bank, throttle, elevator, aileron, rudder. Residuals: the six body
        accelerations and the turn-rate error (least squares, finite-difference step 1e-3; the
        aerodynamics are table look-ups). The body rates of the IC are those of the steady turn.
        """
        if direction not in (1, -1):
            raise ValueError("direction must be +1 (counter-clockwise) or -1 (clockwise)")
        if not radius_m > 0 or not airspeed_m_s > 0:
            raise ValueError("radius_m and airspeed_m_s must be positive")
        self._wind_field = wind
        force = np.zeros(3) if tow_force_enu_N is None else np.asarray(tow_force_enu_N, dtype=float)
        spec = _OrbitSpec(
            radius_m=float(radius_m),
            airspeed_m_s=float(airspeed_m_s),
            altitude_m=float(altitude_m),
            azimuth_rad=float(azimuth_rad),
            center_enu_m=np.asarray(center_enu_m, dtype=float),
            direction=int(direction),
            tow_force_enu_N=force,
        )
        self._orbit = spec
        self.set_tow_force(force)
        g = 9.80665
        bank0 = -direction * math.atan(airspeed_m_s**2 / (g * radius_m))
        # Starting guess from the tug's lift and pitching-moment curves (docs/towplane.md).
        rho = float(isa_density(altitude_m))
        weight = self.fdm["inertia/weight-lbs"] * N_PER_LBF - force[2]
        area = self.fdm["metrics/Sw-sqft"] * M_PER_FT**2
        cl = weight / math.cos(bank0) / (0.5 * rho * airspeed_m_s**2 * area)
        alpha0 = float(np.clip((cl - 0.25) / 4.8, -0.1, 0.25))
        elevator0 = float(np.clip((0.04 - 0.89 * alpha0) / 1.28 / 0.4363, -0.9, 0.9))
        lower = np.array([-0.2, -1.3, 0.0, -1.0, -1.0, -1.0])
        upper = np.array([0.35, 1.3, 1.0, 1.0, 1.0, 1.0])
        scale = np.array([1.0, 1.0, 1.0, 10.0, 10.0, 10.0, airspeed_m_s])
        psidot_target = -direction * airspeed_m_s / radius_m
        count = [0]

        def residual(x: np.ndarray) -> np.ndarray:
            count[0] += 1
            ctl = Controls(throttle=x[2], elevator=x[3], aileron=x[4], rudder=x[5])
            self._set_ic(spec, x[0], beta_rad, x[1], ctl)
            d = self._derivatives()
            d[6] -= psidot_target
            return d * scale

        if initial_controls is not None:
            c = initial_controls
            guesses = [np.array([alpha0, bank0, c.throttle, c.elevator, c.aileron, c.rudder])]
        else:
            guesses = []
        # The piston engine's thrust is very non-linear in throttle (fine-pitch stop below
        # about 0.9): try a few throttle settings until one converges.
        guesses += [np.array([alpha0, bank0, t, elevator0, 0.0, 0.0]) for t in (0.75, 0.9, 0.6, 0.97)]
        best = None
        for x0 in guesses:
            x0 = np.clip(x0, lower + 1e-6, upper - 1e-6)
            sol = least_squares(
                residual,
                x0,
                bounds=(lower, upper),
                diff_step=1e-3,
                xtol=1e-12,
                ftol=1e-12,
                gtol=1e-12,
                max_nfev=400,
            )
            if best is None or sol.cost < best.cost:
                best = sol
            if np.sqrt(2.0 * sol.cost) < tolerance:
                break
        sol = best
        x = sol.x
        ctl = Controls(throttle=x[2], elevator=x[3], aileron=x[4], rudder=x[5])
        psi, psidot = self._set_ic(spec, x[0], beta_rad, x[1], ctl)
        res = self._derivatives()
        res[6] -= psidot_target
        norm = float(np.linalg.norm(res * scale))
        saturated = bool(
            np.any(np.isclose(x[2:], lower[2:], atol=1e-4)) or np.any(np.isclose(x[2:], upper[2:], atol=1e-4))
        )
        return TrimResult(
            controls=ctl,
            alpha_rad=float(x[0]),
            beta_rad=float(beta_rad),
            bank_rad=float(x[1]),
            pitch_rad=self.fdm["attitude/theta-rad"],
            heading_rad=psi,
            throttle=float(x[2]),
            turn_rate_rad_s=-psidot,
            residual_norm=norm,
            residuals=res,
            success=bool(norm < tolerance and not saturated),
            evaluations=count[0] + 1,
            message=str(sol.message),
        )

    # ----- linearisation -----------------------------------------------------------------------
    def linearize(self) -> LinearModel:
        """Linear model about the current (trimmed) state, from ``jsbsim.FGLinearization``, in SI.

        JSBSim's states (ft, ft/s) are scaled to SI: x_SI = S x_JSBSim, so A_SI = S A S^-1,
        B_SI = S B, C_SI = S C S^-1, D_SI = S D. The model state is restored afterwards.
        """
        lin = jsbsim.FGLinearization(self.fdm)
        A, B, C, D = (np.asarray(m, dtype=float) for m in lin.state_space)
        xn, un, yn = tuple(lin.x_names), tuple(lin.u_names), tuple(lin.y_names)
        sx = np.array([_LIN_UNITS[n][1] for n in xn])
        sy = np.array([_LIN_UNITS[n][1] for n in yn])
        A = (sx[:, None] * A) / sx[None, :]
        B = sx[:, None] * B
        C = (sy[:, None] * C) / sx[None, :]
        D = sy[:, None] * D
        return LinearModel(
            A=A,
            B=B,
            C=C,
            D=D,
            x_names=tuple(_LIN_UNITS[n][0] for n in xn),
            u_names=tuple(_LIN_INPUTS.get(n, n) for n in un),
            y_names=tuple(_LIN_UNITS[n][0] for n in yn),
            x0=np.asarray(lin.x0, dtype=float) * sx,
            u0=np.asarray(lin.u0, dtype=float),
        )


#: Further JSBSim properties read by :meth:`Towplane.state`, in its order.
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

#: JSBSim properties read by :meth:`Towplane.hitch_state`, in the order :func:`_hitch_kinematics` expects.
_HITCH_PROPERTIES = (
    "position/ecef-x-ft",
    "position/ecef-y-ft",
    "position/ecef-z-ft",
    "velocities/ecef-x-fps",
    "velocities/ecef-y-fps",
    "velocities/ecef-z-fps",
    "position/lat-geod-rad",
    "position/long-gc-rad",
    "attitude/phi-rad",
    "attitude/theta-rad",
    "attitude/psi-rad",
    "velocities/p-rad_sec",
    "velocities/q-rad_sec",
    "velocities/r-rad_sec",
    "external_reactions/tow/location-x-in",
    "external_reactions/tow/location-y-in",
    "external_reactions/tow/location-z-in",
    "inertia/cg-x-in",
    "inertia/cg-y-in",
    "inertia/cg-z-in",
)


@numba.njit(cache=True)
def _hitch_kinematics(reads, origin_ecef, ecef_to_enu, out):
    """CG and hitch position and velocity in ENU [m, m/s] from raw JSBSim values (ft, rad, in).

    The same frames as :func:`local_to_body` and :func:`ecef_to_enu_matrix`; the structural frame
    is x aft, y right, z up: body-to-ECEF = (L2B @ ECEF2NED)^T, hitch offset from the CG
    r_b = (-dx, dy, -dz) * m/in, and
    v = v_cg + B (omega x r_b). Writes rows ``out[0:4]``: CG position, CG velocity, hitch
    position, hitch velocity.
    """
    sl, cl = math.sin(reads[6]), math.cos(reads[6])
    so, co = math.sin(reads[7]), math.cos(reads[7])
    ned = np.array([[-sl * co, -sl * so, cl], [-so, co, 0.0], [-cl * co, -cl * so, -sl]])
    l2b = local_to_body(reads[8], reads[9], reads[10])
    r = np.array(
        [
            -(reads[14] - reads[17]) * M_PER_IN,
            (reads[15] - reads[18]) * M_PER_IN,
            -(reads[16] - reads[19]) * M_PER_IN,
        ]
    )
    w = np.array([reads[11], reads[12], reads[13]])
    wxr = np.array([w[1] * r[2] - w[2] * r[1], w[2] * r[0] - w[0] * r[2], w[0] * r[1] - w[1] * r[0]])
    b2e = (l2b @ ned).T
    cg_p = np.empty(3)
    cg_v = np.empty(3)
    p_ecef = np.empty(3)
    v_ecef = np.empty(3)
    for i in range(3):
        cg_p[i] = reads[i] * M_PER_FT - origin_ecef[i]
        cg_v[i] = reads[3 + i] * M_PER_FT
        p_ecef[i] = cg_p[i]
        v_ecef[i] = cg_v[i]
        for k in range(3):
            p_ecef[i] += b2e[i, k] * r[k]
            v_ecef[i] += b2e[i, k] * wxr[k]
    for i in range(3):
        for row in range(4):
            out[row, i] = 0.0
        for k in range(3):
            out[0, i] += ecef_to_enu[i, k] * cg_p[k]
            out[1, i] += ecef_to_enu[i, k] * cg_v[k]
            out[2, i] += ecef_to_enu[i, k] * p_ecef[k]
            out[3, i] += ecef_to_enu[i, k] * v_ecef[k]


def _clip(value: float, lower: float, upper: float) -> float:
    """A float clipped to [lower, upper] (cheaper than numpy on scalars, called at 120 Hz)."""
    return lower if value < lower else upper if value > upper else float(value)
