"""The autopilot's gains by loop shaping, loop by loop, on the design plant (:func:`design_gains`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from cosim.flight.design_plant import INPUT_NAMES, STATE_NAMES, DesignPlant, design_plant, signal_rows
from cosim.flight.design_point import DesignPoint
from cosim.flight.gains import AircraftModel, AutopilotTuning, LoopGains
from cosim.flight.linearization import LinearModel
from cosim.flight.loop_algebra import ClosedLoopModel, open_response, pi_gain, solve_pd, yaw_damper_gain


@dataclass(frozen=True)
class DesignTargets:
    """Targets of the sequential loop-shaping design.

    Crossover frequencies [rad/s], phase margins [rad] and integral corners (fractions of the
    crossover).
    """

    dutch_roll_damping: float = 0.6
    sideslip_crossover_rad_s: float = 0.3
    sideslip_integral_ratio: float = 0.5
    roll_crossover_rad_s: float = 2.5
    roll_phase_margin_rad: float = math.radians(60.0)
    roll_integral_ratio: float = 0.1
    pitch_crossover_rad_s: float = 2.5
    pitch_phase_margin_rad: float = math.radians(60.0)
    pitch_integral_ratio: float = 0.1
    altitude_crossover_rad_s: float = 0.4
    altitude_phase_margin_rad: float = math.radians(60.0)
    altitude_integral_ratio: float = 0.15
    speed_crossover_rad_s: float = 0.5
    speed_integral_ratio: float = 0.3
    guidance_crossover_rad_s: float = 0.55
    guidance_phase_margin_rad: float = math.radians(55.0)
    guidance_integral_ratio: float = 0.25
    along_crossover_rad_s: float = 0.2
    along_integral_ratio: float = 0.3
    #: Passes of the design with all the other loops closed, after the sequential first pass
    #: (stops early once no gain changes by more than `converged_relative`).
    closed_loop_passes: int = 6
    converged_relative: float = 1e-3
    #: Control delay in the analysis [frames]: one JSBSim frame of lag plus half a frame of hold.
    delay_frames: float = 1.5


def design_gains(
    lin: LinearModel,
    point: DesignPoint | None = None,
    *,
    dt_s: float = 1.0 / 120.0,
    targets: DesignTargets | None = None,
) -> AutopilotTuning:
    """Design the gains by loop shaping on the linearized JSBSim towplane.

    Parameters
    ----------
    lin : LinearModel
        From :meth:`Towplane.linearize` at a counter-clockwise orbit trim (see
        :func:`linearize_design_point`).
    point : DesignPoint, optional
        The trim it was taken at (orbit, lever arm, feed-forward sensitivities); without it, the
        CG is guided on a 178.25 m orbit and the feed-forward sensitivities are left at their
        defaults.
    dt_s : float
        Controller (JSBSim) step, for the delay in the analysis.
    targets : DesignTargets, optional

    Returns
    -------
    AutopilotTuning
        The loop gains, with the feed-forward's aircraft model (:func:`aircraft_model`).

    Notes
    -----
    Order: yaw (rudder), roll (aileron), pitch (elevator), altitude (pitch command), speed
    (throttle), guidance (bank command), along-track (airspeed command). The first pass designs
    each loop with the loops before it closed and the ones after it open (their gains zero);
    then up to ``targets.closed_loop_passes`` passes re-solve each loop with all the others
    closed at their current gains (the yaw damper keeps its first-pass gain), until no gain
    changes by more than ``targets.converged_relative``. For the two-gain loops the complex
    equation L(j wc) = -exp(j PM) is linear in the two gains and is solved exactly; the PI loops
    (side-slip, speed, along-track) are scaled to |L(j wc)| = 1.
    """
    t = targets or DesignTargets()
    plant = design_plant(lin, point)
    rows = signal_rows(plant)
    model = ClosedLoopModel(plant, rows, dt_s, t.delay_frames)
    zero = AutopilotTuning(LoopGains(*([0.0] * 17)), aircraft_model(plant, point))

    def sig(name):
        # Signals as the controller blocks see them (sign conventions of controller_blocks).
        return {
            "-r_dev": -rows["r_dev"],
            "-theta": -rows["theta"],
            "-thetadot": -rows["thetadot"],
        }.get(name, rows.get(name))

    def resp(g, loop, w, names, mode="orbit"):
        return open_response(model, g, mode, loop, w, [sig(n) for n in names])

    def pi_loop(g, loop, signal, w, integral_ratio, mode="orbit"):
        # Gain and integral corner of a PI law with |L(j w)| = 1.
        (G1,) = resp(g, loop, w, [signal], mode)
        wi = integral_ratio * w
        return pi_gain(G1, w, wi), wi

    def pd_loop(g, loop, signals, w, phase_margin, integral_ratio, fixed_row=None):
        # Gains of a PD (PID) law with crossover w and that phase margin there; `fixed_row` is the
        # block's feed-forward on a measured signal (in the loop transfer, not scaled by the gains).
        G1, G2 = resp(g, loop, w, signals)
        fixed = 0.0
        if fixed_row is not None:
            (G3,) = open_response(model, g, "orbit", loop, w, [fixed_row])
            fixed = -G3  # L = -(block output / open input), and the feed-forward adds to the output
        return solve_pd(G1, G2, w, phase_margin, integral_ratio, fixed)

    def one_pass(g: AutopilotTuning) -> AutopilotTuning:
        k, wi = pi_loop(g, "yaw", "beta", t.sideslip_crossover_rad_s, t.sideslip_integral_ratio)
        g = _with_gains(g, sideslip=k, sideslip_integral_rad_s=wi)
        w = t.roll_crossover_rad_s
        kp, kd = pd_loop(g, "roll", ["phi", "phidot"], w, t.roll_phase_margin_rad, t.roll_integral_ratio)
        g = _with_gains(g, roll_rad=kp, roll_rate_s=kd, roll_integral_rad_s=t.roll_integral_ratio * w)
        kp, kd = pd_loop(
            g,
            "pitch",
            ["-theta", "-thetadot"],
            t.pitch_crossover_rad_s,
            t.pitch_phase_margin_rad,
            t.pitch_integral_ratio,
        )
        g = _with_gains(
            g,
            pitch=kp,
            pitch_rate_s=kd,
            pitch_integral_rad_s=t.pitch_integral_ratio * t.pitch_crossover_rad_s,
        )
        w = t.altitude_crossover_rad_s
        kp, kd = pd_loop(
            g,
            "altitude",
            ["h", "hdot"],
            w,
            t.altitude_phase_margin_rad,
            t.altitude_integral_ratio,
            plant.pitch_per_speed * rows["V"],
        )
        g = _with_gains(
            g, altitude_rad_m=kp, climb_rad_s_m=kd, altitude_integral_rad_s=t.altitude_integral_ratio * w
        )
        k, wi = pi_loop(g, "speed", "V", t.speed_crossover_rad_s, t.speed_integral_ratio)
        g = _with_gains(g, speed_per_m_s=k, speed_integral_rad_s=wi)
        w = t.guidance_crossover_rad_s
        ke, kd = pd_loop(
            g,
            "guidance",
            ["cross", "cross_rate"],
            w,
            t.guidance_phase_margin_rad,
            t.guidance_integral_ratio,
            plant.bank_per_speed * rows["V"],
        )
        k_bank = -plant.bank_per_left_acceleration
        g = _with_gains(
            g,
            cross_m_s2_m=ke / k_bank,
            cross_rate_s=kd / k_bank,
            cross_integral_rad_s=t.guidance_integral_ratio * w,
        )
        # Along-track PI (path mode), broken at the airspeed command.
        k, wi = pi_loop(g, "along", "along", t.along_crossover_rad_s, t.along_integral_ratio, "path")
        return _with_gains(g, along_s=k, along_integral_rad_s=wi)

    # Yaw damper on the yaw-rate deviation: the gain that damps the Dutch roll to the target
    # damping ratio (closed-loop eigenvalues over a gain scan, the root locus).
    g = _with_gains(zero, yaw_rate_s=yaw_damper_gain(model, zero, t.dutch_roll_damping))
    # First pass: the loops after the one being designed are still open (zero gains).
    g = one_pass(g)
    for _ in range(t.closed_loop_passes):
        new = one_pass(g)
        old_v, new_v = np.array(astuple_gains(g)), np.array(astuple_gains(new))
        change = np.max(np.abs(new_v - old_v) / np.maximum(np.abs(old_v), 1e-12))
        g = new
        if change < t.converged_relative:
            break
    return g


def astuple_gains(g: AutopilotTuning) -> tuple[float, ...]:
    """The scalars of a tuning as floats: the loop gains, then the aircraft model (not its engine map)."""
    return g.scalars()


def _with_gains(tuning: AutopilotTuning, **loop_gains: float) -> AutopilotTuning:
    """`tuning` with some of its loop gains replaced."""
    return replace(tuning, gains=replace(tuning.gains, **loop_gains))


def aircraft_model(plant: DesignPlant, point: DesignPoint | None) -> AircraftModel:
    """The feed-forward's aircraft model: the design point's trims and the design plant's ratios.

    Without `point` the trims' part keeps the defaults of :class:`AircraftModel`.
    """
    model = AircraftModel()
    if point is not None:
        model = replace(
            model,
            design_airspeed_m_s=point.airspeed_m_s,
            thrust_per_throttle_N=point.thrust_per_throttle_N,
            thrust_per_airspeed_N_s_m=point.thrust_per_airspeed_N_s_m,
            lift_slope_m2_rad=point.lift_slope_m2_rad,
            drag_area_m2=point.drag_area_m2,
            induced_drag_per_m2=point.induced_drag_per_m2,
            rudder_per_side_N=point.rudder_per_side_N,
            aileron_per_side_N=point.aileron_per_side_N,
            bank_per_side_N=point.bank_per_side_N,
            thrust_lag_s=float(sum(point.thrust_time_constants_s)),
            thrust_lag_product_s2=float(np.prod(point.thrust_time_constants_s)),
            thrust_map=tuple(point.thrust_map),
        )
    ip, iq = STATE_NAMES.index("p_rad_s"), STATE_NAMES.index("q_rad_s")
    ia, ie = INPUT_NAMES.index("aileron"), INPUT_NAMES.index("elevator")
    ir, iu = STATE_NAMES.index("r_rad_s"), INPUT_NAMES.index("rudder")
    return replace(
        model,
        aileron_per_roll_rate_s=-plant.A[ip, ip] / plant.B[ip, ia],
        elevator_per_pitch_rate_s=-plant.A[iq, iq] / plant.B[iq, ie],
        rudder_per_aileron=-plant.B[ir, ia] / plant.B[ir, iu],
        rudder_per_roll_rate_s=-plant.A[ir, ip] / plant.B[ir, iu],
    )
