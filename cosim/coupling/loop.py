"""The coupling loop: a host (the JSBSim towplane, or prescribed motion) and the cable, every step.

Each host step of ``dt_s`` (1/120 s by default) does::

    host.advance()                       # autopilot -> controls -> fdm.run(), or prescribed motion
    p, v, a = host.hitch_state()         # tow point at the end of the step (ENU)
    step = cable.step(t, dt, p, v, a)    # the cable follows (sub-stepping inside if needed)
    host.set_tow_force(F)                # the tow force goes back to the host
    host.observe_tow_force(F)            # (optional) the cable's force now, e.g. for a feed-forward

**One-frame lag.** JSBSim applies a force written before ``run()`` number k only from step
k + 1 (docs/architecture.md section 8). With ``force_lag="compensate"`` (the default) the loop writes
the one-step linear extrapolation of the part of the force that does not answer the tow point's
acceleration, the added-mass part (``M_a``, :mod:`cosim.physics.cable.added_mass`, refreshed at
every output sample) through the smoothed change of the tow point's acceleration
(:func:`cosim.coupling.frame_kernel.compensated_force`): a second-order estimate of the force
at the start of the frame in which JSBSim uses it, the residual O(dt^2 F''); extrapolating the
added-mass part at the frame rate is unstable for a heavy cable or in wind
(docs/architecture.md section 4). ``force_lag="ignore"`` writes ``F(t_k)`` as it is (a pure
one-frame delay). A host declares its lag in ``force_lag_steps`` (1 for JSBSim, 0 for
prescribed motion, which ignores the force anyway).

**Stopping.** The loop stops at the end of the step in which it meets, and reports as
``status``: ``"slack"`` (a link tension went negative), ``"nan"`` (a non-finite state or
force), ``"ground"`` (the towplane or the drogue below the ground), ``"stall"`` or
``"saturation"`` (reported by the host: see :meth:`Host.check`). Otherwise ``"completed"``.
Everything logged until the stop is kept, and the stopping sample is always logged.

**Turbulence.** With an ``air`` (:class:`cosim.coupling.gusts.GustSampler`), each step first
samples the frozen turbulence field at the tow point (the gust the host adds to JSBSim's wind and
the cable's top meets) and, at its own rate, along the cable.

**Two paths, the same numbers.** On a JSBSim host whose autopilot flies the compiled law, each
frame is JSBSim's ``run()``, one compiled call (:mod:`cosim.coupling.frame_kernel`: the frame's
read-out, the cable step, the force above, the autopilot's law for the next frame) and seven
property writes; the Python objects are brought up to date at every output sample. Every other
host, and ``frames="reference"``, steps the objects above through their methods, the readable
path that ``tests/coupling/test_frame_kernel.py`` compares the compiled one with, frame by frame. The log
is written at the output rate, the cable shape at the shape rate, the host checks at the output
rate.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from cosim.coupling.frame_kernel import NON_FINITE, SLACK, CompiledFrames, compensated_force, smoothing_gain
from cosim.coupling.gusts import GustSampler
from cosim.coupling.hosts import Host
from cosim.coupling.metrics import run_metrics
from cosim.coupling.runlog import COLUMN_INDEX, TOWPLANE_SLICE, RunLog
from cosim.coupling.status import RunStatus
from cosim.physics.cable import CableModel
from cosim.physics.cable.added_mass import COMPILED as ADDED_MASS

_C = COLUMN_INDEX


# --------------------------------------------------------------------------- the loop
@dataclass
class RunResult:
    """What :meth:`CoSimulation.run` returns.

    Attributes
    ----------
    log : RunLog
        Everything recorded up to the end (or the stop).
    status : str
        How the run ended.
    message : str
        Why it stopped (empty when completed).
    wall_time_s : float
        Wall-clock time of the loop [s].
    steps : int
        Host steps taken.
    """

    log: RunLog
    status: RunStatus
    message: str
    wall_time_s: float
    steps: int

    @property
    def completed(self) -> bool:
        """True if the run reached its end time."""
        return self.status == RunStatus.COMPLETED

    def metrics(self, *, settle_s: float = 0.0, max_revolutions: int = 3) -> dict[str, object]:
        """:func:`cosim.coupling.metrics.run_metrics` of this run."""
        out = run_metrics(
            self.log, settle_s=settle_s, max_revolutions=max_revolutions, wall_time_s=self.wall_time_s,
            status=self.status,
        )  # fmt: skip
        out["message"] = self.message
        out["steps"] = self.steps
        return out


class CoSimulation:
    """Couple a host and a :class:`~cosim.physics.cable.CableModel` at the host rate.

    Parameters
    ----------
    host : Host
        The towplane (JSBSim) or a :class:`PrescribedHost`.
    cable : CableModel
        Initialised by the caller (:meth:`CableModel.init`) at the host's time and tow point,
        or by :meth:`initialize` here.
    output_dt_s : float
        Time-series sample interval [s] (rounded to a whole number of host steps).
    shape_dt_s : float
        Cable-shape sample interval [s].
    force_lag : {"compensate", "ignore"}
        How to treat a host's one-frame force lag (module docstring).
    air : GustSampler, optional
        Turbulence (:mod:`cosim.coupling.gusts`), sampled before every host step at the tow point
        (for the host, when it takes it, and the cable) and along the cable.
    frames : {"compiled", "reference"}
        ``"compiled"``: a JSBSim host whose autopilot flies the compiled law is stepped by one
        compiled call per frame (:mod:`cosim.coupling.frame_kernel`); ``"reference"``: every host
        through its Python objects (the readable path, which the tests compare with the compiled one).
    """

    def __init__(
        self,
        host: Host,
        cable: CableModel,
        *,
        output_dt_s: float = 0.1,
        shape_dt_s: float = 2.0,
        force_lag: str = "compensate",
        frames: str = "compiled",
        air: GustSampler | None = None,
    ) -> None:
        if force_lag not in ("compensate", "ignore"):
            raise ValueError(f"force_lag must be 'compensate' or 'ignore', not {force_lag!r}")
        self.host = host
        self.cable = cable
        self.dt_s = float(host.dt_s)
        self.output_every = max(1, int(round(output_dt_s / self.dt_s)))
        self.shape_every = max(1, int(round(shape_dt_s / self.dt_s)))
        if frames not in ("compiled", "reference"):
            raise ValueError(f"frames must be 'compiled' or 'reference', not {frames!r}")
        self.force_lag = force_lag
        self.frames = frames
        self.air = air
        self._compiled: CompiledFrames | None = None
        self._force = np.zeros(3)
        self._force_prev = np.zeros(3)
        self._command = np.zeros(3)

    def initialize(
        self,
        positions_m: np.ndarray,
        velocities_m_s: np.ndarray,
        *,
        tow_acceleration: np.ndarray | None = None,
    ) -> None:
        """Start the cable in the given node state under the host's current tow point.

        `tow_acceleration` is the tow point's acceleration for the initial tensions when the host
        gives none (JSBSim: the start state's, e.g. the equilibrium's centripetal acceleration);
        without either the initial tensions assume an unaccelerated tow point.
        """
        p, v, a = self.host.hitch_state()
        if a is None:
            a = tow_acceleration
        step = self.cable.init(p, v, positions_m, velocities_m_s, time_s=self.host.time_s, tow_acceleration=a)
        self._force[:] = step.force_on_towplane_N
        self._force_prev[:] = self._force
        self.host.set_tow_force(self._force)
        if getattr(self.host, "force_lag_steps", 0):
            self.host.set_tow_force(self._force)  # fill the host's queue: no start-up transient
        observe = getattr(self.host, "observe_tow_force", None)
        if observe is not None:
            observe(self._force)

    def run(
        self,
        duration_s: float,
        *,
        progress: Callable[[float, str], None] | None = None,
        log: RunLog | None = None,
        monitor: Callable[[], None] | None = None,
        monitor_every: int = 1,
    ) -> RunResult:
        """Co-simulate for `duration_s` from the current state.

        Parameters
        ----------
        duration_s : float
        progress : callable, optional
            ``progress(fraction, detail)``, called about every simulated second.
        log : RunLog, optional
            Continue an existing log.
        monitor : callable, optional
            ``monitor()`` at the start and after every `monitor_every` frames, the Python objects
            brought up to date first (a sensor reads the cable there: the drogue feedback).
        monitor_every : int

        Returns
        -------
        RunResult
        """
        host, cable = self.host, self.cable
        dt = self.dt_s
        steps = int(round(duration_s / dt))
        if log is None:
            log = RunLog(cable.links, capacity=steps // self.output_every + 2)
        compensate = self.force_lag == "compensate" and getattr(host, "force_lag_steps", 0) > 0
        out_every, shape_every = self.output_every, self.shape_every
        progress_every = max(1, int(round(1.0 / dt)))
        compiled = self._compiled_frames(compensate)
        if compiled is not None:
            compiled.start(steps, out_every, self._force)
            frame, sync = compiled.frame, compiled.sync
        else:
            frame, sync = self._reference_frames(compensate), None
        status, message = RunStatus.COMPLETED, ""
        self._record(log, shapes=True)
        if monitor is not None:
            monitor()
        start = time.perf_counter()
        k = 0
        for k in range(1, steps + 1):
            code = frame()
            if monitor is not None and k % monitor_every == 0 and not code:
                if sync is not None:
                    sync()
                monitor()
            if code:
                if code == SLACK:
                    ev = cable.slack_events[-1] if cable.slack_events else None
                    status = RunStatus.SLACK
                    message = (
                        f"link {ev.link} went slack (tension {ev.tension_N:.3g} N) at t = {ev.time_s:.3f} s"
                        if ev else "a link went slack"
                    )  # fmt: skip
                else:
                    status, message = RunStatus.NAN, f"non-finite tow force at t = {cable.time_s:.3f} s"
            if k % out_every == 0 or status != RunStatus.COMPLETED:
                if sync is not None:
                    sync()
                if status == RunStatus.COMPLETED:
                    status, message = self._checks()
                self._record(log, shapes=k % shape_every == 0 or status != RunStatus.COMPLETED)
            if status != RunStatus.COMPLETED:
                break
            if progress is not None and k % progress_every == 0:
                if sync is not None:
                    sync()
                progress(k / steps, f"t = {cable.time_s:6.1f} s")
        wall = time.perf_counter() - start
        if sync is not None:
            sync()
        if progress is not None:
            progress(1.0 if status == RunStatus.COMPLETED else k / max(steps, 1), status)
        return RunResult(log, status, message, wall, k)

    # ------------------------------------------------------------------ internals
    def _compiled_frames(self, compensate: bool) -> CompiledFrames | None:
        """The compiled frames of this host and cable (:mod:`cosim.coupling.frame_kernel`), if used."""
        if self.frames != "compiled" or not CompiledFrames.available(self.host, self.cable):
            return None
        if self._compiled is None or self._compiled.compensate != compensate:
            self._compiled = CompiledFrames(
                self.host, self.cable, self._force, compensate=compensate, air=self.air
            )
        return self._compiled

    def _reference_frames(self, compensate: bool) -> Callable[[], int]:
        """One frame on the Python objects (the reference path): ``frame() -> 0, SLACK or NON_FINITE``."""
        host, cable, dt = self.host, self.cable, self.dt_s
        observe = getattr(host, "observe_tow_force", None)  # the cable's force now (not the command)
        force, command = self._force, self._command
        cable_force = cable.tow_force_N  # overwritten by every cable step
        previous = force.copy()  # the force of the previous frame
        acceleration = cable.tow_acceleration_m_s2  # a view: the tow point's, of the last step
        previous_acceleration, increment = acceleration.copy(), np.zeros(3)
        gain = smoothing_gain(dt)
        mass = np.zeros(9)  # the added mass M_a, refreshed at every output sample's frame
        buffer, out_every = cable.host_step_buffer, self.output_every
        frames = 0
        air = self.air

        def frame() -> int:
            nonlocal frames
            if air is not None:  # the gusts at the step's start: tow point (host and cable) and nodes
                air.update(host.hitch_state()[0], host.time_s)
            host.advance()
            p, v, a = host.hitch_state()
            slack = cable.advance(cable.time_s, dt, p, v, a)
            fx, fy, fz = cable_force.tolist()
            force[0], force[1], force[2] = fx, fy, fz
            if compensate:  # the compensated force (frame_kernel.compensated_force)
                if frames % out_every == 0:
                    ADDED_MASS.added_mass(buffer, mass)
                command[:] = compensated_force(
                    force, previous, acceleration, previous_acceleration, increment, mass, gain, frames == 0
                )
                host.set_tow_force(command)
            else:
                host.set_tow_force(force)
            previous[:] = force
            previous_acceleration[:] = acceleration
            frames += 1
            if observe is not None:
                observe(force)
            if slack:
                return SLACK
            if not (math.isfinite(fx) and math.isfinite(fy) and math.isfinite(fz)):
                return NON_FINITE
            return 0

        return frame

    def _checks(self) -> tuple[RunStatus, str]:
        cable, host = self.cable, self.host
        t = cable.time_s
        if not cable.state_is_finite():
            return RunStatus.NAN, f"non-finite cable state at t = {t:.3f} s"
        p, _, _ = host.hitch_state()
        x, y, z = p.tolist()
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
            return RunStatus.NAN, f"non-finite towplane state at t = {t:.3f} s"
        if z <= 0.0:
            return RunStatus.GROUND, f"towplane at the ground (z = {z:.1f} m) at t = {t:.3f} s"
        zd = float(cable.positions_m[-1, 2])
        if zd <= 0.0:
            return RunStatus.GROUND, f"drogue at the ground (z = {zd:.1f} m) at t = {t:.3f} s"
        found = host.check()
        if found is not None:
            return found
        return RunStatus.COMPLETED, ""

    def _record(self, log: RunLog, shapes: bool) -> None:
        row = log.next_row()
        cable = self.cable
        p, v, _ = self.host.hitch_state()
        row[0] = cable.time_s
        self.host.telemetry(row[TOWPLANE_SLICE])
        row[_C["hitch_x_m"] : _C["hitch_z_m"] + 1] = p
        row[_C["hitch_vx_m_s"] : _C["hitch_vz_m_s"] + 1] = v
        row[_C["drogue_x_m"] : _C["drogue_z_m"] + 1] = cable.positions_m[-1]
        row[_C["drogue_vx_m_s"] : _C["drogue_vz_m_s"] + 1] = cable.velocities_m_s[-1]
        row[_C["tension_top_N"]] = cable.tensions_N[0]
        row[_C["tow_fx_N"] : _C["tow_fz_N"] + 1] = self._force
        if shapes:
            log.add_shape(cable.time_s, p, cable.positions_m)
