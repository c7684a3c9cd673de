"""One compiled call per coupled frame: the towplane's read-out, the cable, the tow force, the autopilot.

:class:`cosim.coupling.loop.CoSimulation` steps a :class:`~cosim.coupling.hosts.JSBSimHost` whose
autopilot flies the compiled law through :class:`CompiledFrames`. A frame is then::

    fdm.run()                                   # JSBSim (through FrameIO.run)
    frame(read(), towplane, cable, autopilot, loop)   # one numba call, below
    four control and three tow-force property writes

and :func:`coupled_frame` does in compiled code what the Python objects do between two ``run()``
(the reference path, :meth:`CoSimulation.run` on any host, which the tests compare with this one
frame by frame): the frame's read-out and hitch kinematics (:func:`cosim.flight.hitch.read_frame`),
the cable's host step (:func:`cosim.physics.cable.kernels.host_step`), the tow force's one-frame
extrapolation and its lbf components, the cable's force into the autopilot's feed-forward, and
the autopilot's law for the next frame (:func:`cosim.flight.autopilot_law.update`, after
:func:`cosim.flight.hitch.guidance_values`). The law runs ahead, at the end of a frame, only
when nothing can look at the autopilot before the next frame: not in a frame that stops the
run (slack, non-finite force), not at an output sample (the loop's checks read the autopilot's
saturation), not in the run's last frame. Then the next frame computes it first, as the reference
path does (:meth:`CompiledFrames.frame`).

The Python objects (host and cable times, hitch state, the towplane's read-out, the loop's force)
are brought up to date at every output sample and at the end (:meth:`CompiledFrames.sync`).

Everything the kernel works on lives in four float arrays owned by their objects (the towplane's
frame buffer, the cable's and the autopilot's buffers) and the loop's (``L_*`` below); the only
array it makes is the law's rotation matrix for the tow force's side pull. It is called through
its compiled entry point (:func:`_entry_point`: no dispatcher typing of its 24 arguments). In path
mode the reference for the law's run ahead is written from Python before the call
(:meth:`cosim.flight.autopilot.Autopilot.write_path_reference`). A host, towplane or cable whose
per-frame methods are replaced on the object (a test's recorder) is stepped through its methods
instead (:meth:`CompiledFrames.available`).

**numba's disk cache.** numba keys a cached function on its own file only, but this kernel
compiles in the cable kernels, the hitch kinematics and the autopilot's law from other modules.
So the cache of this module is dropped whenever any source of :mod:`cosim.flight`,
:mod:`cosim.physics` or this file has changed since it was written (:func:`_drop_stale_cache`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numba
import numpy as np
from numba.extending import register_jitable

from cosim.flight import autopilot_law
from cosim.flight.controls import clip
from cosim.flight.hitch import (
    FRAME_HITCH_ALTITUDE,
    FRAME_HITCH_POSITION,
    N_READS,
    frame_views,
    guidance_values,
    read_frame,
    tow_force_components_lbf,
)
from cosim.physics.cable import added_mass, kernels
from cosim.physics.kernel_cache import drop_stale_cache, sources_digest

# The loop's buffer: times, settings, counters, the force (cable's now, previous frame's, written),
# the tow point's acceleration for the cable's host step (NaN, not known: set once), the tow
# point's acceleration the previous frame's force was computed with and its smoothed change per
# frame, the smoothing's gain, and the added mass (3 x 3): compensated_force.
(
    L_HOST_TIME, L_CABLE_TIME, L_DT, L_COMPENSATE, L_OBSERVE, L_MODE, L_FRAME, L_STEPS, L_OUTPUT_EVERY,
    L_MIN_TENSION, L_FORCE, _, _, L_PREVIOUS, _, _, L_COMMAND, _, _, L_TOW_ACCELERATION, _, _,
    L_PREVIOUS_ACCELERATION, _, _, L_ACCELERATION_INCREMENT, _, _, L_SMOOTHING_GAIN, L_ADDED_MASS, *_,
    LOOP_BUFFER_SIZE,
) = range(39)  # fmt: skip

#: Bits of :func:`coupled_frame`'s code.
SLACK = 1
NON_FINITE = 2
LAW_PENDING = 4


#: The time constant of the smoothed change of the tow point's acceleration [s], through which the
#: added-mass part of the tow force is extrapolated (:func:`compensated_force`): long against a frame
#: (8.3 ms), where the added-mass coupling is unstable, and short against the flight's motions (the
#: autopilot's fastest loop, about 8 rad/s, and slower).
ADDED_MASS_SMOOTHING_S = 0.1


@register_jitable
def compensated_force(
    force, previous_force, acceleration, previous_acceleration, increment, added_mass_kg, gain, first
):
    """The tow force to write across JSBSim's one-frame lag (updates `increment`).

    The force is ``F = S - M_a a``: a part ``S`` that does not answer the tow point's acceleration,
    and the added mass ``M_a`` (:mod:`cosim.physics.cable.added_mass`) times it. ``S`` is
    extrapolated by one frame, ``2 S_k - S_(k-1)``, and the acceleration by its smoothed change per
    frame ``s`` (a first-order lag of the change ``a_k - a_(k-1)``, time constant
    :data:`ADDED_MASS_SMOOTHING_S`, `gain` = dt / (that + dt); started at the run's first change,
    `first`)::

        2 S_k - S_(k-1) - M_a (a_k + s_k) = 2 F_k - F_(k-1) + M_a (a_k - a_(k-1) - s_k)

    With the raw change for ``s`` this is ``2 F_k - F_(k-1)``, which extrapolates the added-mass part
    at the frame rate: the staggered coupling's added-mass instability (docs/architecture.md
    section 4). Through the smoothed change the estimate stays second order for the flight's
    motions and is damped at the frame rate. The forces and accelerations are (3,) arrays of this
    frame and the previous one, `increment` (3,) ``s`` and `added_mass_kg` the (9,) rows of
    ``M_a``. Compiled into :func:`coupled_frame`, plain Python in the reference path
    (:mod:`cosim.coupling.loop`).
    """
    m = added_mass_kg
    for k in range(3):
        change = acceleration[k] - previous_acceleration[k]
        increment[k] = change if first else increment[k] + gain * (change - increment[k])
    d0 = acceleration[0] - previous_acceleration[0] - increment[0]
    d1 = acceleration[1] - previous_acceleration[1] - increment[1]
    d2 = acceleration[2] - previous_acceleration[2] - increment[2]
    return (
        force[0] + force[0] - previous_force[0] + (m[0] * d0 + m[1] * d1 + m[2] * d2),
        force[1] + force[1] - previous_force[1] + (m[3] * d0 + m[4] * d1 + m[5] * d2),
        force[2] + force[2] - previous_force[2] + (m[6] * d0 + m[7] * d1 + m[8] * d2),
    )


def smoothing_gain(dt_s: float) -> float:
    """The gain of :func:`compensated_force`'s smoothed change of acceleration at the frame `dt_s` [s]."""
    return dt_s / (ADDED_MASS_SMOOTHING_S + dt_s)


@numba.njit(cache=True, error_model="numpy")
def coupled_frame(values, towplane, cable, autopilot, loop):
    """Everything of a coupled frame after JSBSim's ``run()`` (module docstring), in one call.

    Parameters
    ----------
    values : tuple of float
        The frame's JSBSim properties (:data:`cosim.flight.hitch.FRAME_PROPERTIES`).
    towplane, cable, autopilot, loop : numpy.ndarray
        The towplane's frame buffer, the cable model's and the autopilot's buffers, the loop's
        buffer (``L_*``).

    Returns
    -------
    code : int
        Bits :data:`SLACK`, :data:`NON_FINITE`, :data:`LAW_PENDING` (the law did not run ahead).
    throttle, elevator, aileron, rudder : float
        The next frame's controls, clipped (when the law ran ahead).
    north, east, down : float
        The tow force to write [lbf].
    """
    read_frame(values, towplane)
    reads, kin, _ = frame_views(towplane)
    dt = loop[L_DT]
    loop[L_HOST_TIME] += dt
    unknown_acceleration = loop[L_TOW_ACCELERATION : L_TOW_ACCELERATION + 3]  # NaN
    min_tension = kernels.host_step(cable, kin[2], kin[3], unknown_acceleration, dt)
    loop[L_CABLE_TIME] += dt
    loop[L_MIN_TENSION] = min_tension
    views = kernels.buffer_views(cable)
    force, tow_acceleration = views[7], views[2][2]
    fx, fy, fz = force[0], force[1], force[2]
    if loop[L_COMPENSATE] > 0.0:
        if loop[L_FRAME] % loop[L_OUTPUT_EVERY] == 0.0:
            added_mass.added_mass(cable, loop[L_ADDED_MASS : L_ADDED_MASS + 9])
        previous_acceleration = loop[L_PREVIOUS_ACCELERATION : L_PREVIOUS_ACCELERATION + 3]
        increment = loop[L_ACCELERATION_INCREMENT : L_ACCELERATION_INCREMENT + 3]
        cx, cy, cz = compensated_force(
            force, loop[L_PREVIOUS : L_PREVIOUS + 3], tow_acceleration, previous_acceleration, increment,
            loop[L_ADDED_MASS : L_ADDED_MASS + 9], loop[L_SMOOTHING_GAIN], loop[L_FRAME] == 0.0,
        )  # fmt: skip
    else:
        cx, cy, cz = fx, fy, fz
    loop[L_FORCE], loop[L_FORCE + 1], loop[L_FORCE + 2] = fx, fy, fz
    loop[L_PREVIOUS], loop[L_PREVIOUS + 1], loop[L_PREVIOUS + 2] = fx, fy, fz
    for k in range(3):
        loop[L_PREVIOUS_ACCELERATION + k] = tow_acceleration[k]
    loop[L_COMMAND], loop[L_COMMAND + 1], loop[L_COMMAND + 2] = cx, cy, cz
    north, east, down = tow_force_components_lbf(cx, cy, cz)
    g, par, st, inputs, ref, wind, tow, out = autopilot_law.buffer_views(autopilot)
    if loop[L_OBSERVE] > 0.0:  # the cable's force now, for the feed-forward
        tow[0], tow[1], tow[2] = fx, fy, fz
    code = 0
    if min_tension < 0.0:
        code = SLACK
    elif not (math.isfinite(fx) and math.isfinite(fy) and math.isfinite(fz)):
        code = NON_FINITE
    frame = loop[L_FRAME] + 1.0
    loop[L_FRAME] = frame
    if code != 0 or frame % loop[L_OUTPUT_EVERY] == 0.0 or frame >= loop[L_STEPS]:
        return code | LAW_PENDING, 0.0, 0.0, 0.0, 0.0, north, east, down
    guidance_values(kin, reads, inputs)
    autopilot_law.update(autopilot, loop[L_HOST_TIME], int(loop[L_MODE]))
    return (
        code,
        clip(out[0], 0.0, 1.0),
        clip(out[1], -1.0, 1.0),
        clip(out[2], -1.0, 1.0),
        clip(out[3], -1.0, 1.0),
        north,
        east,
        down,
    )


#: The per-frame methods that :func:`coupled_frame` does the work of.
_HOST_FRAME_METHODS = {"advance", "hitch_state", "set_tow_force", "observe_tow_force"}
_TOWPLANE_FRAME_METHODS = {"run", "set_tow_force", "set_control_values", "set_wind", "guidance_inputs_into"}


class CompiledFrames:
    """A JSBSim host and a cable stepped by :func:`coupled_frame`, one call per frame.

    Parameters
    ----------
    host : cosim.coupling.hosts.JSBSimHost
        Its autopilot flies the compiled law (:meth:`cosim.flight.autopilot.Autopilot.compiled_law`).
    cable : cosim.physics.cable.CableModel
        Initialised, at the host's time.
    force : numpy.ndarray (3,)
        The loop's force array (the cable's force now), kept up to date by :meth:`sync`.
    compensate : bool
        Write the compensated force (:func:`compensated_force`), else ``F_k``.
    air : cosim.coupling.gusts.GustSampler, optional
        Turbulence, sampled before each frame at the hitch (for JSBSim's wind and the cable's
        top) and along the cable, as the reference path does.
    """

    def __init__(self, host, cable, force: np.ndarray, *, compensate: bool, air=None) -> None:
        self.host, self.cable, self.force = host, cable, force
        self.air = air
        self.compensate = bool(compensate)
        self.cable_buffer = cable.host_step_buffer
        self.towplane = host.towplane
        self.loop = np.zeros(LOOP_BUFFER_SIZE)
        loop = self.loop
        loop[L_DT] = host.dt_s
        loop[L_TOW_ACCELERATION : L_TOW_ACCELERATION + 3] = np.nan
        loop[L_COMPENSATE] = 1.0 if compensate else 0.0
        loop[L_SMOOTHING_GAIN] = smoothing_gain(host.dt_s)
        loop[L_OBSERVE] = 1.0 if getattr(host.autopilot, "set_tow_force", None) is not None else 0.0
        self.controls: tuple[float, ...] = ()
        #: ``frame() -> int``: one coupled frame (set by :meth:`start`).
        self.frame: Callable[[], int] | None = None

    @staticmethod
    def available(host, cable) -> bool:
        """True if `host` and `cable` can be stepped by :class:`CompiledFrames`.

        The host must be JSBSim's with an autopilot flying the compiled law; and no per-frame
        method of the host, its towplane or the cable may be replaced on the object (a test's
        recorder, say): such objects are stepped through their methods.
        """
        compiled_law = getattr(getattr(host, "autopilot", None), "compiled_law", None)
        if not (hasattr(host, "towplane") and compiled_law is not None and compiled_law() is not None):
            return False
        replaced = (
            set(vars(host)) & _HOST_FRAME_METHODS
            or set(vars(host.towplane)) & _TOWPLANE_FRAME_METHODS
            or "advance" in vars(cable)
        )
        return not replaced

    def start(self, steps: int, output_every: int, previous_force: np.ndarray) -> None:
        """Before a run of `steps` frames from the current state of host and cable: sets :attr:`frame`."""
        loop, cable, host, towplane = self.loop, self.cable, self.host, self.towplane
        if cable.status == "uninitialized":
            raise RuntimeError("CableModel.step() called before init()")
        autopilot_buffer, mode = host.autopilot.compiled_law()
        loop[L_MODE] = mode
        c = towplane.controls
        self.controls = (c.throttle, c.elevator, c.aileron, c.rudder)
        loop[L_HOST_TIME] = host.time_s
        loop[L_CABLE_TIME] = cable.time_s
        loop[L_FRAME] = 0.0
        loop[L_STEPS] = steps
        loop[L_OUTPUT_EVERY] = output_every
        loop[L_MIN_TENSION] = 0.0
        loop[L_PREVIOUS : L_PREVIOUS + 3] = previous_force
        loop[L_PREVIOUS_ACCELERATION : L_PREVIOUS_ACCELERATION + 3] = cable.tow_acceleration_m_s2
        # what a frame calls, bound once (a frame's Python is a few attribute-free calls)
        io = towplane.frame_io()
        run, read, kernel = io.run, io.read, _entry_point()
        set_north, set_east, set_down = io.tow_setters
        set_throttle, set_elevator, set_aileron, set_rudder = io.control_setters
        frame_buffer, cable_buffer = towplane.frame_buffer, self.cable_buffer
        for buffer in (frame_buffer, cable_buffer, autopilot_buffer, loop):  # the kernel's signature
            if not (buffer.dtype == np.float64 and buffer.ndim == 1 and buffer.flags.c_contiguous):
                raise TypeError("the compiled frame's buffers must be contiguous float64 vectors")
        update, set_controls = host._update, towplane.set_control_values
        wind, set_wind = host.wind, towplane.set_wind
        air = self.air
        gust = None if air is None else air.tow_gust_m_s
        hitch = frame_buffer[FRAME_HITCH_POSITION]
        write_reference = host.autopilot.write_path_reference if mode == autopilot_law.MODE_PATH else None
        sync = self.sync
        pending = True
        frames = 0

        def frame() -> int:
            """One coupled frame: 0, or the code's SLACK or NON_FINITE bit."""
            nonlocal pending, frames
            frames += 1
            if pending:  # the law for this frame first, as the reference path computes it
                self.controls = update(host.time_s)
                set_controls(*self.controls)
            if air is not None:  # the gusts at the frame's start (the reference path's order)
                air.update(hitch, loop[L_HOST_TIME])
                set_wind(wind, float(frame_buffer[FRAME_HITCH_ALTITUDE]), gust)
            elif wind is not None:
                set_wind(wind, float(frame_buffer[FRAME_HITCH_ALTITUDE]))
            if write_reference is not None and frames % output_every and frames < steps:
                write_reference(loop[L_HOST_TIME] + loop[L_DT])  # for the law's run ahead: the next frame's
            if not run():
                raise RuntimeError("JSBSim run() returned False")
            code, throttle, elevator, aileron, rudder, north, east, down = kernel(
                read(), frame_buffer, cable_buffer, autopilot_buffer, loop
            )
            set_north(north)
            set_east(east)
            set_down(down)
            if code:
                pending = True
                if code == LAW_PENDING:
                    return 0
                sync()
                return code & (SLACK | NON_FINITE)
            pending = False
            set_throttle(throttle)
            set_elevator(elevator)
            set_aileron(aileron)
            set_rudder(rudder)
            self.controls = (throttle, elevator, aileron, rudder)
            return 0

        self.frame = frame

    def sync(self) -> None:
        """The Python objects brought up to date with the buffers (times, hitch, read-out, force)."""
        loop = self.loop
        self.cable.host_steps_taken(loop[L_CABLE_TIME], loop[L_MIN_TENSION])
        loop[L_MIN_TENSION] = 0.0  # a slack step is recorded once
        self.force[:] = loop[L_FORCE : L_FORCE + 3]
        self.towplane.frames_stepped(self.controls, loop[L_COMMAND : L_COMMAND + 3])
        self.host.frames_stepped(loop[L_HOST_TIME])


#: The argument types of :func:`coupled_frame`: the frame's reads and four float buffers.
_SIGNATURE = (numba.types.UniTuple(numba.types.float64, N_READS),) + (numba.types.float64[::1],) * 4


def _entry_point() -> Callable:
    """:func:`coupled_frame` compiled for :data:`_SIGNATURE` (or loaded from the cache), called directly.

    A call of the compiled entry point skips the dispatcher's typing of the 24 arguments (about
    0.4 us a frame); the callers pass exactly these types (checked in :meth:`CompiledFrames.start`).
    """
    entry = coupled_frame.compile(_SIGNATURE)
    return entry if callable(entry) else coupled_frame


def _sources_digest() -> str:
    """SHA-256 of the sources this module's kernel compiles in (all of cosim.flight, cosim.physics)."""
    package = Path(__file__).resolve().parents[1]
    files = [Path(__file__).resolve()]
    for part in ("flight", "physics"):
        files += sorted((package / part).rglob("*.py"))
    return sources_digest(files, package)


def _drop_stale_cache() -> None:
    """Drop :func:`coupled_frame`'s numba cache if a source it compiles in changed since it was cached."""
    drop_stale_cache(coupled_frame, "frame_kernel.sources.sha256", _sources_digest())


_drop_stale_cache()
