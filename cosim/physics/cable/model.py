"""Lumped-mass towed cable: the model, its host-coupled stepping and the prescribed-motion driver.

The cable is the paper's chain of n inextensible links (docs/architecture.md section 4). Node 0 is the tow
point, whose motion the host prescribes; nodes 1..n hang below it, node n carries the drogue.
This module never imports JSBSim: it is usable and testable on its own, and is coupled to a
host (the towplane) through :meth:`CableModel.init` and :meth:`CableModel.step` in the manner of
MoorDyn.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from cosim.physics.atmosphere import GRAVITY_M_S2, Atmosphere, WindField
from cosim.physics.cable import kernel_indices as KI
from cosim.physics.cable import kernels as K
from cosim.physics.cable.lumping import CONVERGENCE_ORDER, node_masses_kg
from cosim.physics.cable.parameters import CableParameters, DrogueParameters
from cosim.physics.cable.stepping import stable_step_s, substeps

#: The host step's "acceleration not known" (NaN; :func:`cosim.physics.cable.kernels.host_step`).
#: Writable like the callers' arrays: a read-only array is another numba type, another compile.
_UNKNOWN_ACCELERATION = np.full(3, np.nan)


@dataclass(frozen=True)
class SlackEvent:
    """A link whose tension went negative (the cable would have to push)."""

    time_s: float
    link: int
    tension_N: float


@dataclass
class CableStep:
    """What :meth:`CableModel.step` returns to the host.

    Attributes
    ----------
    force_on_towplane_N : numpy.ndarray
        F_tow = -tau_1 t_1 in ENU [N], at the end of the step, with the part of link 1 that the
        tow point carries (split lumping: :meth:`CableModel.force_on_towplane`).
    tensions_N : numpy.ndarray
        Link tensions tau_1..tau_n [N] at the end of the step.
    slack : bool
        True if any link tension went negative during the step.
    """

    force_on_towplane_N: np.ndarray
    tensions_N: np.ndarray
    slack: bool


@dataclass
class CableHistory:
    """Sampled time history of a cable simulation under prescribed top motion."""

    time_s: np.ndarray
    top_position_m: np.ndarray
    positions_m: np.ndarray
    velocities_m_s: np.ndarray
    tensions_N: np.ndarray
    slack_events: list[SlackEvent] = field(default_factory=list)
    status: str = "ok"

    @property
    def drogue_m(self) -> np.ndarray:
        """Drogue position history (N, 3) [m]."""
        return self.positions_m[:, -1, :]


class CableModel:
    """The lumped-mass inextensible cable, lumped as its `cable.lumping` says.

    Parameters
    ----------
    cable : CableParameters
        The line.
    drogue : DrogueParameters
        The end body.
    atmosphere : Atmosphere, optional
        Density model (ISA by default).
    wind : WindField, optional
        Steady wind w(z) (calm by default).
    gravity : float, optional
        Gravitational acceleration [m/s^2].
    baumgarte_omega : float, optional
        Natural frequency [rad/s] of the critically damped Baumgarte stabilisation of the
        length constraints. 0 disables it.
    slack : {"stop", "allow"}, optional
        ``"stop"``: a negative tension is recorded as a :class:`SlackEvent` and the model's
        `status` becomes ``"slack"`` (the host decides to stop). ``"allow"``: slack links are
        re-solved with zero tension (a rope that cannot push) and events are still recorded.
    kernel : {"compiled", "reference"}, optional
        numba-compiled kernels, or the same source run as plain Python.

    Notes
    -----
    With the share s of `cable.lumping` (:mod:`cosim.physics.cable.lumping`; 1 paper, 1/2 split),
    node j (1..n) carries s of link j's mass and drag and 1 - s of link j + 1's, node n also the
    drogue, and the towplane 1 - s of link 1 (in the force on it). Each share's drag is evaluated
    with its node's air-relative velocity and its link's tangent.
    """

    def __init__(
        self,
        cable: CableParameters,
        drogue: DrogueParameters,
        atmosphere: Atmosphere | None = None,
        wind: WindField | None = None,
        *,
        gravity: float = GRAVITY_M_S2,
        baumgarte_omega: float = 5.0,
        slack: str = "stop",
        kernel: str = "compiled",
    ) -> None:
        if slack not in ("stop", "allow"):
            raise ValueError(f"slack must be 'stop' or 'allow', not {slack!r}")
        if kernel not in ("compiled", "reference"):
            raise ValueError(f"kernel must be 'compiled' or 'reference', not {kernel!r}")
        self.cable = cable
        self.drogue = drogue
        self.atmosphere = atmosphere or Atmosphere()
        self.wind = wind or WindField()
        self.gravity = float(gravity)
        self.slack_mode = slack
        self._k = K.COMPILED if kernel == "compiled" else K.REFERENCE
        n = cable.links
        code, east, north, zref, expo, floor, tz, te, tn = self.wind.kernel_args()
        # One buffer holds everything the host-rate kernel works on (kernels.buffer_views); the
        # attributes below are views of it.
        self._buffer = K.new_buffer(n, len(tz))
        (
            self.positions_m,
            self.velocities_m_s,
            self._top_start,
            self._top_end,
            self._masses,
            par,
            self.tensions_N,
            self.tow_force_N,
            self._counters,
            *table,
            self._work_v,
            self._work_s,
            _,
        ) = K.REFERENCE.buffer_views(self._buffer)
        self._masses[:] = node_masses_kg(cable.link_mass_kg, n, drogue.mass_kg, cable.lumping)
        # Public and read-only; the kernels get the buffer's own (writable) view, so that every call
        # has one array type and numba compiles each kernel once (a read-only array is another type).
        self.masses_kg = self._masses.view()
        self.masses_kg.flags.writeable = False
        par[KI.P_LINK_LENGTH] = cable.link_length_m
        par[KI.P_DIAMETER] = cable.diameter_m
        par[KI.P_DRAG_NORMAL] = cable.drag_normal
        par[KI.P_DRAG_TANGENTIAL] = cable.drag_tangential
        par[KI.P_DROGUE_CDA] = drogue.drag_area_m2
        par[KI.P_GRAVITY] = self.gravity
        par[KI.P_CONSTANT_DENSITY] = self.atmosphere.constant_density
        par[KI.P_BAUMGARTE_OMEGA] = baumgarte_omega
        par[KI.P_ALLOW_SLACK] = 1.0 if slack == "allow" else 0.0
        par[KI.P_LOWER_SHARE] = cable.lower_share
        par[KI.P_LINK_MASS] = cable.link_mass_kg
        par[KI.P_WIND_CODE : KI.P_WIND_FLOOR + 1] = (code, east, north, zref, expo, floor)
        self._par = par
        for view, values in zip(table, (tz, te, tn), strict=True):
            view[:] = values
        self._table = tuple(table)
        self._host_step = self._k.host_step
        self.time_s = 0.0
        self.slack_events: list[SlackEvent] = []
        self.status = "uninitialized"

    # ------------------------------------------------------------------ properties
    @property
    def links(self) -> int:
        """Number of links n."""
        return self.cable.links

    @property
    def link_length_m(self) -> float:
        """Link length l = L/n [m]."""
        return self.cable.link_length_m

    @property
    def lumping(self) -> str:
        """The cable's lumping, ``"split"`` or ``"paper"``."""
        return self.cable.lumping

    @property
    def convergence_order(self) -> int:
        """The order in 1/n at which this lumping converges to the continuum (2 split, 1 paper)."""
        return CONVERGENCE_ORDER[self.cable.lumping]

    def force_on_towplane(
        self,
        tow_position: np.ndarray,
        tow_velocity: np.ndarray,
        tow_acceleration: np.ndarray,
        first_node: np.ndarray,
        top_tension_N: np.ndarray | float,
    ) -> np.ndarray:
        """The force on the towplane: -tau_1 t_1 and the part of link 1 that the tow point carries.

        The formula of the kernels (:func:`cosim.physics.cable.kernels.tow_point_force`).

        Parameters
        ----------
        tow_position, tow_velocity, tow_acceleration, first_node : array_like, shape (3,) or (k, 3)
            The tow point's motion and node 1's position [m, m/s, m/s^2].
        top_tension_N : float or array_like, shape (k,)
            tau_1 [N].

        Returns
        -------
        numpy.ndarray
            The force [N], shape (3,) or (k, 3) like the positions.
        """
        p = np.asarray(tow_position, float)
        rows = [np.ascontiguousarray(np.broadcast_to(x, np.atleast_2d(p).shape), dtype=float)
                for x in (tow_position, tow_velocity, tow_acceleration, first_node)]  # fmt: skip
        tension = np.ascontiguousarray(np.broadcast_to(np.asarray(top_tension_N, float), rows[0].shape[:1]))
        out = np.empty_like(rows[0])
        self._k.tow_point_forces(*rows, tension, self._par, *self._table, out)
        return out if p.ndim > 1 else out[0]

    @property
    def kernel_parameters(self) -> np.ndarray:
        """The packed scalar parameters of :mod:`cosim.physics.cable.kernels` (indices ``P_*``), read-only.

        For modules that call the kernels directly with exactly this model's forces
        (equilibria, the periodic fit).
        """
        view = self._par.view()
        view.flags.writeable = False
        return view

    @property
    def wind_table(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The wind-table arrays (altitude, east, north) that the kernels take after the parameters."""
        return self._table

    @property
    def steps_taken(self) -> int:
        """Host steps taken (:meth:`step`, :meth:`advance`)."""
        return int(self._counters[K.C_STEPS])

    @property
    def rk4_steps_taken(self) -> int:
        """RK4 steps taken (host steps and their sub-steps, prescribed steps)."""
        return int(self._counters[K.C_RK4_STEPS])

    @property
    def drogue_position_m(self) -> np.ndarray:
        """Current drogue position (ENU) [m]."""
        return self.positions_m[-1].copy()

    @property
    def tow_acceleration_m_s2(self) -> np.ndarray:
        """The tow point's acceleration (ENU) [m/s^2] the last step ended with (its tow force's), a view."""
        return self._top_start[2]

    # ------------------------------------------------------------------ physics
    def accelerations(
        self,
        top_position: np.ndarray,
        top_velocity: np.ndarray,
        top_acceleration: np.ndarray,
        positions: np.ndarray,
        velocities: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Node accelerations and link tensions for a given state.

        Parameters
        ----------
        top_position, top_velocity, top_acceleration : array_like, shape (3,)
            Tow-point motion [m, m/s, m/s^2].
        positions, velocities : array_like, shape (n, 3)
            Nodes 1..n.

        Returns
        -------
        acc : numpy.ndarray, shape (n, 3)
            Node accelerations [m/s^2].
        tensions : numpy.ndarray, shape (n,)
            Link tensions [N] (raw: negative means slack, unless ``slack="allow"``).
        """
        n = self.links
        acc = np.empty((n, 3))
        tau = np.empty(n)
        work_v, work_s = _work_arrays(n)
        work_v[KI.W_GUST] = self._work_v[KI.W_GUST]
        self._k.accelerations(
            _vec(positions, (n, 3)),
            _vec(velocities, (n, 3)),
            _vec(top_position, (3,)),
            _vec(top_velocity, (3,)),
            _vec(top_acceleration, (3,)),
            self._masses,
            self._par,
            *self._table,
            acc,
            tau,
            work_v,
            work_s,
        )
        return acc, tau

    def external_forces(
        self, top_position: np.ndarray, positions: np.ndarray, velocities: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """External force on each node (weight and drag) and the unit link tangents.

        Returns
        -------
        forces : numpy.ndarray, shape (n, 3)
        tangents : numpy.ndarray, shape (n, 3)
            u_j, pointing up the cable from node j to node j-1.
        """
        n = self.links
        f = np.empty((n, 3))
        u = np.empty((n, 3))
        self._k.node_forces(
            _vec(positions, (n, 3)),
            _vec(velocities, (n, 3)),
            _vec(top_position, (3,)),
            self._masses,
            self._par,
            *self._table,
            f,
            u,
            np.empty(n),
            self._work_v[KI.W_GUST],
        )
        return f, u

    def set_gust(self, tow_point_m_s: np.ndarray | None, nodes_m_s: np.ndarray | None = None) -> None:
        """The gust (turbulence) the air carries at the tow point (3,) and at nodes 1..n (n, 3) [m/s].

        Added to the wind at each point's altitude in every force evaluation until the next call
        (a host holds it over its step); ``None`` for both returns to the steady wind alone, with
        exactly the arithmetic of a model that never had a gust.
        """
        if tow_point_m_s is None and nodes_m_s is None:
            self._par[KI.P_GUST] = 0.0
            return
        top = np.zeros(3) if tow_point_m_s is None else _vec(tow_point_m_s, (3,))
        self.set_tow_point_gust(float(top[0]), float(top[1]), float(top[2]))
        self.set_node_gusts(np.zeros((self.links, 3)) if nodes_m_s is None else nodes_m_s)

    def set_tow_point_gust(self, x: float, y: float, z: float) -> None:
        """The gust at the tow point [m/s] (ENU), for the part of link 1 the tow point carries.

        No allocation (a host sets it every frame); it switches the gusts on (:meth:`set_gust`).
        """
        par = self._par
        par[KI.P_GUST] = 1.0
        par[KI.P_TOW_GUST_X] = x
        par[KI.P_TOW_GUST_Y] = y
        par[KI.P_TOW_GUST_Z] = z

    def set_node_gusts(self, nodes_m_s: np.ndarray) -> None:
        """The gust at nodes 1..n (n, 3) [m/s]; switches the gusts on (:meth:`set_gust`).

        The next host step evaluates its start afresh (the evaluation kept from the previous
        step's end had the old gusts).
        """
        self._par[KI.P_GUST] = 1.0
        self._work_v[KI.W_GUST] = _vec(nodes_m_s, (self.links, 3))
        self._counters[K.C_END_KEPT] = 0.0

    @property
    def node_gusts_m_s(self) -> np.ndarray:
        """The gust at nodes 1..n (n, 3) [m/s] the force law adds when gusts are on (read-only view)."""
        view = self._work_v[KI.W_GUST].view()
        view.flags.writeable = False
        return view

    def energy_J(self, positions: np.ndarray | None = None, velocities: np.ndarray | None = None) -> float:
        """Kinetic plus gravitational potential energy of the lumped masses [J]."""
        q = self.positions_m if positions is None else positions
        v = self.velocities_m_s if velocities is None else velocities
        return float(
            0.5 * np.sum(self.masses_kg * np.sum(v * v, axis=1))
            + self.gravity * np.sum(self.masses_kg * q[:, 2])
        )

    def constraint_error_m(
        self, top_position: np.ndarray | None = None, positions: np.ndarray | None = None
    ) -> np.ndarray:
        """Link length errors |q_{j-1} - q_j| - l [m]."""
        q = self.positions_m if positions is None else positions
        top = self._top_start[0] if top_position is None else top_position
        chain = np.vstack([np.asarray(top, float)[None, :], q])
        return np.linalg.norm(chain[:-1] - chain[1:], axis=1) - self.link_length_m

    # ------------------------------------------------------------------ host coupling
    def init(
        self,
        tow_position: np.ndarray,
        tow_velocity: np.ndarray,
        positions: np.ndarray,
        velocities: np.ndarray,
        *,
        time_s: float = 0.0,
        tow_acceleration: np.ndarray | None = None,
    ) -> CableStep:
        """Set the cable state and the tow-point state at `time_s`.

        Parameters
        ----------
        tow_position, tow_velocity : array_like, shape (3,)
            Tow point (node 0) in ENU [m, m/s].
        positions, velocities : array_like, shape (n, 3)
            Nodes 1..n.
        time_s : float
            Time of this state [s].
        tow_acceleration : array_like, optional
            Tow-point acceleration [m/s^2]; zero if not given.

        Returns
        -------
        CableStep
            Force on the towplane and tensions in the initial state.
        """
        n = self.links
        self.positions_m[:] = _vec(positions, (n, 3))
        self.velocities_m_s[:] = _vec(velocities, (n, 3))
        top = self._top_start
        top[0] = _vec(tow_position, (3,))
        top[1] = _vec(tow_velocity, (3,))
        top[2] = 0.0 if tow_acceleration is None else _vec(tow_acceleration, (3,))
        self._counters[K.C_HAS_ACCELERATION] = float(tow_acceleration is not None)
        self._counters[K.C_END_KEPT] = 0.0
        self.time_s = float(time_s)
        self.status = "ok"
        self.slack_events = []
        _, tau = self.accelerations(*top, self.positions_m, self.velocities_m_s)
        self.tensions_N[:] = tau
        self._update_rate_limit(tau)
        self._record_slack(tau)
        return self._result(slack=bool(np.any(tau < 0)))

    def step(
        self,
        time_s: float,
        dt_s: float,
        tow_position: np.ndarray,
        tow_velocity: np.ndarray,
        tow_acceleration: np.ndarray | None = None,
    ) -> CableStep:
        """Advance the cable from `time_s` to `time_s + dt_s`.

        Parameters
        ----------
        time_s : float
            Start of the step; must equal the model's current time.
        dt_s : float
            Host step [s]. The cable sub-steps internally when its stable RK4 step is shorter.
        tow_position, tow_velocity : array_like, shape (3,)
            Tow-point state at the **end** of the step, ``time_s + dt_s`` (ENU).
        tow_acceleration : array_like, optional
            Tow-point acceleration at the end of the step. If given (and at the start), the
            tow point follows a quintic Hermite interpolant over the step, otherwise a cubic one
            through the positions and velocities at both ends.

        Returns
        -------
        CableStep
            Force on the towplane and tensions at the end of the step (copies).
        """
        a = None if tow_acceleration is None else _vec(tow_acceleration, (3,))
        slack = self.advance(time_s, dt_s, _vec(tow_position, (3,)), _vec(tow_velocity, (3,)), a)
        return CableStep(self.tow_force_N.copy(), self.tensions_N.copy(), slack)

    def advance(
        self,
        time_s: float,
        dt_s: float,
        tow_position: np.ndarray,
        tow_velocity: np.ndarray,
        tow_acceleration: np.ndarray | None = None,
    ) -> bool:
        """:meth:`step` without its conversions and copies, for a host's loop: True if a link went slack.

        `tow_position`, `tow_velocity` and `tow_acceleration` must be float arrays of shape (3,).
        The force on the towplane and the tensions at the end of the step are then in
        :attr:`tow_force_N` and :attr:`tensions_N`, arrays that every step overwrites.
        """
        if self.status == "uninitialized":
            raise RuntimeError("CableModel.step() called before init()")
        if abs(time_s - self.time_s) > 1e-9 * max(1.0, abs(time_s)):
            raise ValueError(f"step starts at t={time_s} but the cable is at t={self.time_s}")
        if not dt_s > 0:
            raise ValueError("dt_s must be positive")
        if tow_acceleration is None:
            tow_acceleration = _UNKNOWN_ACCELERATION
        min_tau = self._host_step(self._buffer, tow_position, tow_velocity, tow_acceleration, dt_s)
        self.time_s += dt_s
        if min_tau < 0.0:
            self._record_slack(self.tensions_N, min_tau)
            return True
        return False

    def state_is_finite(self) -> bool:
        """True if every node position and velocity is finite (one kernel call, no temporary arrays)."""
        return bool(self._k.state_is_finite(self._buffer))

    @property
    def host_step_buffer(self) -> np.ndarray:
        """The model's buffer, for a compiled caller of :func:`cosim.physics.cable.kernels.host_step`.

        Such a caller does what :meth:`advance` does in its own compiled code and then reports the
        steps with :meth:`host_steps_taken`.
        """
        return self._buffer

    def host_steps_taken(self, time_s: float, min_tension_N: float) -> bool:
        """Compiled host steps (:attr:`host_step_buffer`) brought the model to `time_s`: True if slack.

        `min_tension_N` is the last step's minimum tension (negative: a link went slack, recorded
        as :meth:`advance` records it).
        """
        self.time_s = float(time_s)
        if min_tension_N < 0.0:
            self._record_slack(self.tensions_N, min_tension_N)
            return True
        return False

    def advance_prescribed(self, dt_s: float, top_samples: np.ndarray) -> bool:
        """Advance one RK4 step of exactly `dt_s` under exactly known top motion.

        Parameters
        ----------
        dt_s : float
            Step [s]; the caller is responsible for stability (see :meth:`stable_step_s`).
        top_samples : numpy.ndarray, shape (3, 3, 3)
            ``[stage, quantity, xyz]``: position, velocity, acceleration of the tow point at
            t, t + dt/2 and t + dt.

        Returns
        -------
        bool
            True if a link went slack during the step.
        """
        slack = self._rk4(np.ascontiguousarray(top_samples, dtype=float), dt_s)
        self._top_start[:] = top_samples[2]
        return slack

    def stable_step_s(self) -> float:
        """The largest RK4 step currently considered stable [s]."""
        return stable_step_s(self._counters[K.C_RATE])

    def simulate(
        self,
        top_motion: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]],
        duration_s: float,
        dt_s: float,
        *,
        output_every: int = 1,
        stop_on_slack: bool = True,
        progress: Callable[[float], None] | None = None,
    ) -> CableHistory:
        """Integrate under prescribed tow-point motion from the current state.

        Parameters
        ----------
        top_motion : callable
            ``top_motion(t) -> (position, velocity, acceleration)`` for an array of times `t`
            (shape (k,)), each returned array of shape (k, 3).
        duration_s, dt_s : float
            Length of the run and the RK4 step [s] (sub-divided if unstable).
        output_every : int
            Record every this many steps.
        stop_on_slack : bool
            Stop at the first slack link (status ``"slack"``), keeping the history so far.
        progress : callable, optional
            Called with the fraction done.

        Returns
        -------
        CableHistory
        """
        steps = int(round(duration_s / dt_s))
        t0 = self.time_s
        records_t = [t0]
        records_q = [self.positions_m.copy()]
        records_v = [self.velocities_m_s.copy()]
        records_tau = [self.tensions_N.copy()]
        records_top = [self._top_start[0].copy()]
        status = "ok"
        for k in range(steps):
            t_start = t0 + k * dt_s
            sub = substeps(dt_s, self._counters[K.C_RATE])
            h = dt_s / sub
            slack = False
            for i in range(sub):
                ts = t_start + h * np.array([i, i + 0.5, i + 1.0])
                p, v, a = top_motion(ts)
                slack |= self.advance_prescribed(h, np.stack([p, v, a], axis=1))
            self.time_s = t_start + dt_s
            if not np.all(np.isfinite(self.positions_m)):
                status = "nan"
            elif slack and stop_on_slack:
                status = "slack"
            if (k + 1) % output_every == 0 or status != "ok":
                records_t.append(self.time_s)
                records_q.append(self.positions_m.copy())
                records_v.append(self.velocities_m_s.copy())
                records_tau.append(self.tensions_N.copy())
                records_top.append(self._top_start[0].copy())
            if progress is not None and k % 200 == 0:
                progress((k + 1) / steps)
            if status != "ok":
                break
        return CableHistory(
            np.array(records_t),
            np.array(records_top),
            np.array(records_q),
            np.array(records_v),
            np.array(records_tau),
            list(self.slack_events),
            status,
        )

    # ------------------------------------------------------------------ internals
    def _rk4(self, samples: np.ndarray, h: float) -> bool:
        tau = self.tensions_N
        top = np.ascontiguousarray(samples.transpose(1, 0, 2))
        min_tau, drag_rate = self._k.rk4(
            self.positions_m,
            self.velocities_m_s,
            top[0],
            top[1],
            top[2],
            h,
            self._masses,
            self._par,
            *self._table,
            tau,
            self._work_v,
            self._work_s,
        )
        self.time_s += h
        self._counters[K.C_RK4_STEPS] += 1
        self._counters[K.C_END_KEPT] = 0.0
        self._update_rate_limit(tau, drag_rate)
        if min_tau < 0.0:
            self._record_slack(tau, min_tau)
            return True
        return False

    def _update_rate_limit(self, tau: np.ndarray, drag_rate: float = 0.0) -> None:
        self._counters[K.C_RATE] = float(
            self._k.fastest_rate(
                tau, self._masses, self.link_length_m, drag_rate, self._par[KI.P_BAUMGARTE_OMEGA]
            )
        )

    def _record_slack(self, tau: np.ndarray, min_tau: float | None = None) -> None:
        if min_tau is None:
            min_tau = float(np.min(tau))
        if min_tau >= 0.0:
            return
        link = int(np.argmin(tau)) + 1 if np.min(tau) < 0 else 0
        self.slack_events.append(SlackEvent(self.time_s, link, float(min_tau)))
        if self.slack_mode == "stop":
            self.status = "slack"

    def _result(self, slack: bool) -> CableStep:
        top = self._top_start
        first, tension, out = self.positions_m[0], self.tensions_N[0], self.tow_force_N
        self._k.tow_point_force(top[0], top[1], top[2], first, tension, self._par, *self._table, out)
        return CableStep(self.tow_force_N.copy(), self.tensions_N.copy(), slack)


def _work_arrays(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Fresh work arrays of the kernels for n links (for the calls outside the host step)."""
    return np.empty((K.N_WORK_VECTORS, n, 3)), np.empty((K.N_WORK_SCALARS, n))


def _vec(value: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    arr = np.ascontiguousarray(value, dtype=float)
    if arr.shape != shape:
        raise ValueError(f"expected an array of shape {shape}, got {arr.shape}")
    return arr


def straight_hanging_state(top_position: np.ndarray, cable: CableParameters) -> tuple[np.ndarray, np.ndarray]:
    """A cable hanging straight down from `top_position`, at rest: (positions, velocities)."""
    n = cable.links
    depth = cable.link_length_m * np.arange(1, n + 1)
    q = np.tile(np.asarray(top_position, float), (n, 1))
    q[:, 2] -= depth
    return q, np.zeros((n, 3))
