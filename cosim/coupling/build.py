"""Build a co-simulation from typed objects: a run plan and a flight set-up, no scenario.

:func:`build_simulation` makes the host (the JSBSim towplane trimmed on the plan's start state with
its autopilot, or the plan's prescribed host), the cable, and the coupling, initialised at t = 0
in the coupled start state.

**Start-up in the coupled equilibrium.** The JSBSim towplane is trimmed so that its *tow hitch*
(not its CG) is at the tow point of the start state with that state's velocity
(:func:`cosim.flight.trim.initialize_tow_point_orbit`), at the tow force of the cable hanging
there; the cable starts in that state hanging from the trimmed hitch, with its velocities and the
tow point's acceleration. The autopilot is designed at that operating point and guides the hitch.
A steady orbit is steady from t = 0.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from cosim.coupling.drogue_feedback import DrogueSensor
from cosim.coupling.gusts import GustSampler
from cosim.coupling.hosts import Host, JSBSimHost
from cosim.coupling.loop import CoSimulation, RunResult
from cosim.coupling.run_plan import DesignFallback, RunPlan, StartState
from cosim.coupling.runlog import RunLog
from cosim.coupling.settings import FlightSetup
from cosim.errors import InputError, stderr_line
from cosim.flight.autopilot import Autopilot
from cosim.flight.design_cache import design_gains_at
from cosim.flight.design_point import BASELINE, OperatingPoint
from cosim.flight.design_verdict import DesignRejectedError
from cosim.flight.gains import AutopilotTuning
from cosim.flight.towplane import Towplane
from cosim.flight.trim import PRIMING_FRAMES
from cosim.physics.cable import CableModel, CableParameters, straight_hanging_state

__all__ = ["HOSTS", "build_simulation", "design_gains", "fly", "jsbsim_host", "warm_up_kernels"]

#: The hosts a run can fly with (``"auto"`` is JSBSim).
HOSTS = ("auto", "jsbsim", "prescribed")

Stage = Callable[[str], None]
Warn = Callable[[str], None]



def build_simulation(
    plan: RunPlan,
    setup: FlightSetup,
    *,
    host: str = "auto",
    force_lag: str = "compensate",
    stage: Stage | None = None,
    warn: Warn | None = None,
) -> CoSimulation:
    """The host, the cable and the coupling, initialised at t = 0 in the plan's start state.

    Parameters
    ----------
    plan : RunPlan
        What to fly (:mod:`cosim.coupling.plan_kinds` makes one per path kind).
    setup : FlightSetup
        The environment, cable, drogue, towplane and time settings.
    host : {"auto", "jsbsim", "prescribed"}
        The JSBSim towplane and its autopilot, or the plan's prescribed host (the cable-only check).
    force_lag : {"compensate", "ignore"}
        The coupling's force-lag scheme, unless the plan needs its own (:attr:`RunPlan.force_lag`).
    stage : callable, optional
        ``stage(name)`` as each step of the set-up begins.
    warn : callable, optional
        Warnings (default one line on stderr).

    Raises
    ------
    InputError
        An unknown host.
    """
    stage = stage or (lambda name: None)
    if host not in HOSTS:
        raise InputError(f"host must be 'jsbsim' or 'prescribed', not {host!r}")
    if plan.force_lag is not None:
        force_lag = plan.force_lag
    stage("cable kernels")
    warm_up_kernels(setup)
    planned = setup.for_planning()  # what the plan was made for (the forecast, no turbulence)
    start = plan.start_state(planned)
    q, v = start.positions_m, start.velocities_m_s
    cable = setup.cable_model()  # the flight's air: the wind and, below, the turbulence
    field = setup.environment.turbulence_field()
    air = None if field is None else GustSampler(field, cable, setup.simulation.dt_s)
    the_host: Host
    if host == "prescribed":
        the_host = plan.prescribed_host(setup, start)
    else:
        jsbsim = jsbsim_host(plan, setup, start, stage, warn, air=air)
        hitch, _, _ = jsbsim.hitch_state()
        q = q + (hitch - start.tow_position_m)  # the trimmed hitch's residual miss (well below a mm)
        the_host = jsbsim
    stage("cable state")
    sim = setup.simulation
    co = CoSimulation(
        the_host, cable, output_dt_s=sim.output_dt_s, shape_dt_s=sim.shape_dt_s, force_lag=force_lag, air=air
    )
    co.initialize(q, v, tow_acceleration=start.tow_acceleration_m_s2)
    return co


def fly(
    plan: RunPlan,
    setup: FlightSetup,
    *,
    host: str = "auto",
    duration_s: float | None = None,
    force_lag: str = "compensate",
    progress: Callable[[float, str], None] | None = None,
    log: RunLog | None = None,
    stage: Stage | None = None,
    warn: Warn | None = None,
) -> RunResult:
    """Build the co-simulation of `plan` and run it for `duration_s` (default the set-up's).

    With a drogue feedback on the plan (:attr:`PeriodicRun.feedback`), a :class:`DrogueSensor` on
    the cable measures the drogue at the feedback's rate and the controller takes the measurements
    (:meth:`DrogueFeedback.measure`): the only path from the simulation's state to the controller.
    """
    co = build_simulation(plan, setup, host=host, force_lag=force_lag, stage=stage, warn=warn)
    duration = setup.simulation.duration_s if duration_s is None else duration_s
    controller = getattr(plan, "feedback", None)
    if controller is None:
        return co.run(duration, progress=progress, log=log)
    config, cable = controller.config, co.cable
    sensor = DrogueSensor(lambda: (cable.time_s, cable.positions_m[-1]), config.noise_m, config.seed)
    every = max(1, int(round(1.0 / (config.rate_hz * co.dt_s))))
    return co.run(duration, progress=progress, log=log, monitor=lambda: controller.measure(sensor()),
                  monitor_every=every)  # fmt: skip


def warm_up_kernels(setup: FlightSetup) -> None:
    """Compile (or load) the cable kernels before the timed loop, so the realtime factor is the loop's."""
    small = CableParameters(length_m=10.0, links=2)
    env = setup.environment
    model = CableModel(small, setup.drogue, env.atmosphere, env.wind)
    top = np.array([0.0, 0.0, 100.0])
    q, v = straight_hanging_state(top, small)
    model.init(top, np.zeros(3), q, v, tow_acceleration=np.zeros(3))
    model.step(0.0, 0.01, top, np.zeros(3), np.zeros(3))
    model.step(0.01, 0.01, top, np.zeros(3))


def jsbsim_host(
    plan: RunPlan,
    setup: FlightSetup,
    start: StartState,
    stage: Stage | None = None,
    warn: Warn | None = None,
    *,
    air: GustSampler | None = None,
) -> JSBSimHost:
    """The JSBSim towplane with its hitch trimmed on the start state's turn, and its autopilot.

    The trim puts the hitch at the start's tow point, turning at its rate about its centre and
    climbing at its vertical speed, with the start's tow force, in the flight's steady wind
    (``setup.environment.wind``; the gusts of `air` start with the run); the autopilot is
    designed at that operating point and the plan gives it its command
    (:meth:`RunPlan.command_autopilot`, with the planner's set-up).
    """
    stage = stage or (lambda name: None)
    warn = warn or stderr_line
    tp_cfg = setup.towplane
    wind = setup.environment.wind
    stage("towplane trim")
    towplane = Towplane(tp_cfg.model, dt_s=setup.simulation.dt_s)
    trim = towplane.initialize_tow_point_orbit(
        start.turn_radius_m, start.turn_rate_rad_s, float(start.tow_position_m[2]), start.azimuth_rad,
        tow_force_enu_N=start.tow_force_N, center_enu_m=start.center_m, wind=None if wind.is_calm else wind,
        prime_frames=PRIMING_FRAMES, climb_rate_m_s=float(start.tow_velocity_m_s[2]),
    )  # fmt: skip
    if not trim.success:
        warn(
            f"warning: towplane trim residual {trim.trim.residual_norm:.3g} ({trim.trim.message}), "
            f"hitch {trim.hitch_error_m:.3g} m off the tow point"
        )
    stage("autopilot design")
    gains = design_gains(start.operating_point(), tp_cfg.model, setup.simulation.dt_s, warn,
                         fallbacks=start.design_fallbacks)  # fmt: skip
    autopilot = Autopilot(
        towplane,
        max_bank_rad=tp_cfg.max_bank_rad,
        min_airspeed_m_s=tp_cfg.min_airspeed_m_s,
        max_airspeed_m_s=tp_cfg.max_airspeed_m_s,
        max_climb_rate_m_s=tp_cfg.max_climb_rate_m_s,
        bank_protection_rad=tp_cfg.bank_protection_rad,
        bank_lead_s=tp_cfg.bank_lead_s,
        gains=gains,
    )
    plan.command_autopilot(autopilot, setup.for_planning(), start, trim)
    return JSBSimHost(towplane, autopilot, wind=wind, air=air, min_airspeed_m_s=0.8 * tp_cfg.min_airspeed_m_s)


def design_gains(
    point: OperatingPoint,
    model: str,
    dt_s: float,
    warn: Warn | None = None,
    *,
    fallbacks: Sequence[DesignFallback] = (),
) -> AutopilotTuning:
    """The autopilot designed at the start's operating point, or at the baseline's if it cannot trim there.

    From the design cache when it holds them (:mod:`cosim.flight.design_cache`; ``COSIM_FRESH_DESIGN=1``
    or ``cosim run --fresh-design`` designs afresh), without the margin analysis. A design refused
    by its stability verdict (:class:`cosim.flight.design_verdict.DesignRejectedError`) is designed
    again at each of `fallbacks` in turn, other operating points of the same path (a periodic
    path's mean orbit, an optimised orbit's plain start), and says so; it is never replaced by the
    baseline's (which would fly another orbit): with no fallback, or every fallback refused too,
    the last refusal stops the run.
    """
    say = warn or stderr_line
    try:
        return design_gains_at(point, model, dt_s)
    except DesignRejectedError as refused:
        where = f"the start's operating point ({_point_words(point)})"
        for fallback in fallbacks:
            say(f"warning: {refused} at {where}; designing at {fallback.what} "
                f"({_point_words(fallback.point)})")  # fmt: skip
            try:
                return design_gains_at(fallback.point, model, dt_s)
            except DesignRejectedError as again:
                refused, where = again, fallback.what
        raise refused from None
    except RuntimeError as exc:
        say(f"warning: autopilot design at the start's operating point failed ({exc}); "
            "using the baseline design")  # fmt: skip
        return design_gains_at(BASELINE, model, dt_s)


def _point_words(point: OperatingPoint) -> str:
    return f"{point.radius_m:.1f} m at {point.airspeed_m_s:.1f} m/s"
