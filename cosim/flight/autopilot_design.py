"""The autopilot's design: python-control loop shaping on the JSBSim linearization, and its margins.

Gains come from :func:`design_gains`: python-control loop shaping on the SI linear model of the
trimmed JSBSim towplane (:meth:`cosim.flight.towplane.Towplane.linearize`), loop by loop (yaw, roll,
pitch, altitude, speed, guidance, along-track), each closed around the loops before it. Every
PD/PID pair is solved exactly for a crossover frequency and a phase margin at that frequency
(the loop transfer is linear in the two gains). :func:`analyze` then breaks each loop in turn with
all the others closed and reports gain and phase margins, crossover and closed-loop bandwidth
(:class:`DesignReport`; ``python -m cosim.flight.autopilot_design`` prints it). The controls act
one JSBSim frame late and are held over a frame: the analysis includes a 1.5-frame delay
(second-order Pade) on every input. The run-time law is :class:`cosim.flight.autopilot.Autopilot`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from cosim.flight.kinematics import coordinated_yaw_rate, euler_pitch_rate, euler_roll_rate
from cosim.flight.linearization import LinearModel
from cosim.flight.towplane import Towplane
from cosim.physics.atmosphere import GRAVITY_M_S2

#: Design point (DESIGN.md section 6): baseline orbit and the baseline cable's pull.
DESIGN_RADIUS_M = 178.25
DESIGN_AIRSPEED_M_S = 35.0
DESIGN_ALTITUDE_M = 2500.0
DESIGN_TOW_TENSION_N = 233.0
DESIGN_TOW_DEPRESSION_RAD = math.radians(80.0)

_G = GRAVITY_M_S2


@dataclass(frozen=True)
class Gains:
    """Autopilot gains (SI; control surfaces and throttle in normalized units).

    Inner loops (``u = u_trim - (k1 (e + w_i * integral e) + k2 * rate)``):

    roll_rad / roll_rate_s / roll_integral_rad_s : aileron per rad of bank error, per rad/s of
        phi-dot, and the integral corner [rad/s].
    sideslip / yaw_rate_s / sideslip_integral_rad_s : rudder per rad of side-slip, per rad/s of
        yaw-rate deviation from the coordinated turn's, and the integral corner.
    pitch / pitch_rate_s : elevator per rad of pitch error, per rad/s of theta-dot.
    speed_per_m_s / speed_integral_rad_s : throttle per m/s of airspeed error, integral corner.

    Outer loops:

    altitude_rad_m / climb_rad_s_m / altitude_integral_rad_s : pitch command per m of altitude
        error, per m/s of climb-rate error, integral corner.
    cross_m_s2_m / cross_rate_s / cross_integral_rad_s : lateral acceleration command per m of
        cross-track error, per m/s of cross-track rate, integral corner.
    along_s : airspeed command per m of along-track error [1/s].
    """

    roll_rad: float
    roll_rate_s: float
    roll_integral_rad_s: float
    sideslip: float
    yaw_rate_s: float
    sideslip_integral_rad_s: float
    pitch: float
    pitch_rate_s: float
    speed_per_m_s: float
    speed_integral_rad_s: float
    altitude_rad_m: float
    climb_rad_s_m: float
    altitude_integral_rad_s: float
    cross_m_s2_m: float
    cross_rate_s: float
    cross_integral_rad_s: float
    along_s: float


@dataclass(frozen=True)
class DesignTargets:
    """Targets of the sequential loop-shaping design.

    Crossover frequencies [rad/s], phase margins [rad] and integral corners (fractions of the
    crossover).
    """

    dutch_roll_damping: float = 0.6
    sideslip_crossover_rad_s: float = 0.3
    sideslip_integral_ratio: float = 0.2
    roll_crossover_rad_s: float = 1.5
    roll_phase_margin_rad: float = math.radians(60.0)
    roll_integral_ratio: float = 0.1
    pitch_crossover_rad_s: float = 2.5
    pitch_phase_margin_rad: float = math.radians(60.0)
    altitude_crossover_rad_s: float = 0.5
    altitude_phase_margin_rad: float = math.radians(55.0)
    altitude_integral_ratio: float = 0.15
    speed_crossover_rad_s: float = 0.5
    speed_integral_ratio: float = 0.3
    guidance_crossover_rad_s: float = 0.4
    guidance_phase_margin_rad: float = math.radians(55.0)
    guidance_integral_ratio: float = 0.12
    along_crossover_rad_s: float = 0.1
    #: Control delay in the analysis [frames]: one JSBSim frame of lag plus half a frame of hold.
    delay_frames: float = 1.5


@dataclass(frozen=True)
class LoopMargins:
    """Stability margins of one loop, broken at `break_point` with every other loop closed."""

    name: str
    break_point: str
    #: Smallest gain increase to instability [dB] (inf: none) and its phase-crossover frequency.
    gain_margin_dB: float
    phase_crossover_rad_s: float
    #: Largest gain decrease tolerated [dB, negative] (-inf: any); loops with integrators or
    #: open-loop unstable modes inside are conditionally stable.
    lower_gain_margin_dB: float
    #: Phase margin at the highest gain crossover [deg], and that crossover.
    phase_margin_deg: float
    crossover_rad_s: float
    #: Stability margin min |1 + L(j w)| (the distance of the Nyquist curve from -1).
    stability_margin: float
    #: Closed-loop bandwidth of L / (1 + L) (-3 dB) [rad/s].
    bandwidth_rad_s: float
    #: Open-loop unstable poles of L (the loop broken here).
    open_loop_rhp_poles: int


@dataclass(frozen=True)
class DesignReport:
    """Result of :func:`analyze`: the design point, the gains, margins and closed-loop poles."""

    trim: dict
    gains: Gains
    loops: tuple[LoopMargins, ...]
    closed_loop_poles: np.ndarray
    open_loop_poles: np.ndarray
    stable: bool
    extra: dict = field(default_factory=dict)

    def loop(self, name: str) -> LoopMargins:
        """The margins of the loop called `name`."""
        for m in self.loops:
            if m.name == name:
                return m
        raise KeyError(name)

    def format(self) -> str:
        """Human-readable table."""
        t = self.trim
        lines = [
            f"design point: V = {t['airspeed_m_s']:.2f} m/s, R = {t['radius_m']:.2f} m, "
            f"h = {t['altitude_m']:.0f} m, bank = {math.degrees(t['bank_rad']):.2f} deg, "
            f"throttle = {t['throttle']:.3f}, tow {t['tow_tension_N']:.0f} N",
            "",
            f"{'loop':<10}{'break':<9}{'GM [dB]':>8}{'w180':>8}{'lower GM':>10}{'PM [deg]':>10}"
            f"{'wc':>8}{'min|1+L|':>10}{'BW':>8}{'RHP':>5}",
        ]
        for m in self.loops:
            lines.append(
                f"{m.name:<10}{m.break_point:<9}{m.gain_margin_dB:8.1f}{m.phase_crossover_rad_s:8.2f}"
                f"{m.lower_gain_margin_dB:10.1f}{m.phase_margin_deg:10.1f}{m.crossover_rad_s:8.3f}"
                f"{m.stability_margin:10.2f}{m.bandwidth_rad_s:8.3f}{m.open_loop_rhp_poles:5d}"
            )
        lines.append("(frequencies in rad/s; GM/PM with every other loop closed, 1.5-frame input delay)")
        lines.append("")
        lines.append("gains:")
        for k, v in asdict(self.gains).items():
            lines.append(f"  {k:<26}{v: .5g}")
        cl = self.closed_loop_poles
        slow = cl[np.argmax(cl.real)]
        ol = self.open_loop_poles
        lines.append("")
        lines.append(
            f"open loop: max Re(pole) = {ol.real.max():+.4f} /s; closed loop: max Re(pole) = "
            f"{slow.real:+.4f} /s ({'stable' if self.stable else 'UNSTABLE'})"
        )
        for k, v in self.extra.items():
            lines.append(f"{k}: {v}")
        return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# Linear model for the design
# ---------------------------------------------------------------------------------------------
#: State order of the design model: aircraft states (lat, lon and heading dropped), then the
#: guidance states (cross-track error outward [m], course error outward [rad], along-track
#: error, positive behind the reference [m]).
_XN = (
    "airspeed_m_s",
    "alpha_rad",
    "pitch_rad",
    "q_rad_s",
    "beta_rad",
    "roll_rad",
    "p_rad_s",
    "r_rad_s",
    "altitude_m",
    "cross_m",
    "course_rad",
    "along_m",
)
_UN = ("throttle", "aileron", "elevator", "rudder")


@dataclass(frozen=True)
class _DesignPlant:
    A: np.ndarray
    B: np.ndarray
    x0: dict
    radius_m: float
    ground_speed_m_s: float


def design_plant(lin: LinearModel, radius_m: float, ground_speed_m_s: float | None = None) -> _DesignPlant:
    """Reduce a :class:`LinearModel` of a counter-clockwise turn to the design model.

    Latitude, longitude, heading and engine speed are dropped. JSBSim's engine-speed state
    (constant-speed propeller on its governor) feeds no other state (its column is zero but for
    its own +0.03 /s entry), so it is neither a flight mode nor observable. The heading's columns
    in JSBSim's linearization come from the tow force (fixed in the local frame during the
    linearization, while the real cable turns with the track) and the earth's rotation. The
    heading-rate row drives the course-error state:
    d(course)/dt = d(psi-dot) + dV/R - V e / R^2, d(e)/dt = V course, d(along)/dt = -dV.
    """
    idx = [lin.index(n) for n in _XN[:9]]
    i_psi = lin.index("heading_rad")
    uidx = [lin.u_names.index(n) for n in _UN]
    n = len(_XN)
    A = np.zeros((n, n))
    B = np.zeros((n, 4))
    A[:9, :9] = lin.A[np.ix_(idx, idx)]
    B[:9] = lin.B[np.ix_(idx, uidx)]
    x0 = {name: float(lin.x0[i]) for name, i in zip(_XN[:9], idx, strict=True)}
    v = x0["airspeed_m_s"] if ground_speed_m_s is None else ground_speed_m_s
    R = float(radius_m)
    ic, ich, ia = _XN.index("cross_m"), _XN.index("course_rad"), _XN.index("along_m")
    iv = _XN.index("airspeed_m_s")
    A[ic, ich] = v
    A[ich, :9] = lin.A[i_psi, idx]
    A[ich, iv] += 1.0 / R
    A[ich, ic] -= v / R**2
    B[ich] = lin.B[i_psi, uidx]
    A[ia, iv] = -1.0
    return _DesignPlant(A=A, B=B, x0=x0, radius_m=R, ground_speed_m_s=v)


def _row(**entries: float) -> np.ndarray:
    r = np.zeros(len(_XN))
    for k, val in entries.items():
        r[_XN.index(k)] = val
    return r


def _jacobian_row(fun, names: tuple[str, ...], x0: dict, h: float = 1e-6) -> np.ndarray:
    """Row of d fun / d state (central differences) at the trim, for a signal of the run-time law."""
    args = [x0[n] for n in names]
    r = np.zeros(len(_XN))
    for k, n in enumerate(names):
        a, b = list(args), list(args)
        a[k] += h
        b[k] -= h
        r[_XN.index(n)] = (fun(*a) - fun(*b)) / (2 * h)
    return r


def _signal_rows(plant: _DesignPlant) -> dict[str, np.ndarray]:
    """Linearized feedback signals of the run-time law, as rows acting on the design state."""
    x0 = plant.x0
    return {
        "phi": _row(roll_rad=1.0),
        "phidot": _jacobian_row(
            euler_roll_rate, ("p_rad_s", "q_rad_s", "r_rad_s", "roll_rad", "pitch_rad"), x0
        ),
        "theta": _row(pitch_rad=1.0),
        "thetadot": _jacobian_row(euler_pitch_rate, ("q_rad_s", "r_rad_s", "roll_rad"), x0),
        "beta": _row(beta_rad=1.0),
        "r_dev": _row(r_rad_s=1.0)
        - _jacobian_row(coordinated_yaw_rate, ("roll_rad", "pitch_rad", "airspeed_m_s"), x0),
        "V": _row(airspeed_m_s=1.0),
        "h": _row(altitude_m=1.0),
        "hdot": plant.A[_XN.index("altitude_m")].copy(),
        "cross": _row(cross_m=1.0),
        "cross_rate": plant.A[_XN.index("cross_m")].copy(),
        "along": _row(along_m=1.0),
    }


# ---------------------------------------------------------------------------------------------
# Loop algebra (python-control)
# ---------------------------------------------------------------------------------------------
def _ct():
    import control

    return control


def _pid_block(ct, name, out_name, row1, row2, k1, k2, wi, cmd=None, ff_row=None):
    """Out = -(k1 (s1 + wi * int s1) + k2 s2) [+ ff_row y]; s1 = row1 y - cmd, s2 = row2 y.

    Inputs: the design state y (named y[i]) and optionally the command input `cmd` (a name).
    """
    n = len(_XN)
    m = n + (1 if cmd else 0)
    b1 = np.concatenate([row1, [-1.0] if cmd else []])
    d = -(k1 * b1 + k2 * np.concatenate([row2, [0.0] if cmd else []]))
    if ff_row is not None:
        d[:n] += ff_row
    inputs = [f"y[{i}]" for i in range(n)] + ([cmd] if cmd else [])
    if wi > 0.0:
        sys = ct.ss([[0.0]], b1.reshape(1, m), [[-k1 * wi]], d.reshape(1, m))
    else:
        sys = ct.ss(np.zeros((0, 0)), np.zeros((0, m)), np.zeros((1, 0)), d.reshape(1, m))
    return ct.ss(sys, inputs=inputs, outputs=[out_name], name=name)


def _plant_sys(ct, plant: _DesignPlant, dt_s: float, delay_frames: float, rename: dict):
    n = len(_XN)
    P = ct.ss(
        plant.A,
        plant.B,
        np.eye(n),
        np.zeros((n, 4)),
        inputs=[f"ud[{i}]" for i in range(4)],
        outputs=[f"y[{i}]" for i in range(n)],
        name="plant",
    )
    blocks = [P]
    for i, sig in enumerate(_SIG):
        if delay_frames > 0:
            num, den = ct.pade(delay_frames * dt_s, 2)
            d = ct.tf2ss(ct.tf(num, den))
        else:
            d = ct.ss([], [], [], [[1.0]])
        blocks.append(ct.ss(d, inputs=[rename.get(sig, sig)], outputs=[f"ud[{i}]"], name=f"delay{i}"))
    return blocks


#: Controller output names of the four actuators, in the order of _UN.
_SIG = ("thr", "ail", "ele", "rud")
#: Loop name -> the signal at which it is broken (a controller output; its destination input is
#: renamed to "open_in").
_LOOPS = {
    "yaw": "rud",
    "roll": "ail",
    "pitch": "ele",
    "speed": "thr",
    "altitude": "theta_c",
    "guidance": "phi_c",
    "along": "V_c",
}


def _controller_blocks(ct, plant: _DesignPlant, g: Gains, rows: dict, mode: str, rename: dict):
    """Controller blocks for gains `g`; mode 'orbit' (no along-track loop) or 'path'."""
    x0 = plant.x0
    phi0 = x0["roll_rad"]
    c2 = math.cos(phi0) ** 2
    # Lateral acceleration gains -> bank gains at the trim bank: dphi = -(cos^2 phi0 / g) da_left,
    # and on a counter-clockwise circle e_left = -cross.
    k_e, k_d = g.cross_m_s2_m * c2 / _G, g.cross_rate_s * c2 / _G
    ff = -(c2 / _G) * (2.0 * plant.ground_speed_m_s / plant.radius_m) * rows["V"]
    r = rename.get
    b = [
        _pid_block(
            ct,
            "yaw",
            "rud",
            rows["beta"],
            -rows["r_dev"],
            g.sideslip,
            g.yaw_rate_s,
            g.sideslip_integral_rad_s,
        ),
        _pid_block(
            ct,
            "roll",
            "ail",
            rows["phi"],
            rows["phidot"],
            g.roll_rad,
            g.roll_rate_s,
            g.roll_integral_rad_s,
            cmd=r("phi_c", "phi_c"),
        ),
        _pid_block(
            ct,
            "pitch",
            "ele",
            -rows["theta"],
            -rows["thetadot"],
            g.pitch,
            g.pitch_rate_s,
            0.0,
            cmd="theta_c_neg",
        ),
        _pid_block(
            ct,
            "speed",
            "thr",
            rows["V"],
            0 * rows["V"],
            g.speed_per_m_s,
            0.0,
            g.speed_integral_rad_s,
            cmd=r("V_c", "V_c"),
        ),
        _pid_block(
            ct,
            "altitude",
            "theta_c",
            rows["h"],
            rows["hdot"],
            g.altitude_rad_m,
            g.climb_rad_s_m,
            g.altitude_integral_rad_s,
        ),
        _pid_block(
            ct,
            "guidance",
            "phi_c",
            rows["cross"],
            rows["cross_rate"],
            k_e,
            k_d,
            g.cross_integral_rad_s,
            ff_row=ff,
        ),
        # The pitch block's error is theta_c - theta: feed it -theta_c through a sign block.
        ct.ss([], [], [], [[-1.0]], inputs=[r("theta_c", "theta_c")], outputs=["theta_c_neg"], name="neg"),
    ]
    along = g.along_s if mode == "path" else 0.0
    b.append(_pid_block(ct, "along", "V_c", -rows["along"], 0 * rows["V"], along, 0.0, 0.0))
    return b


def _closed(ct, plant, g, rows, mode, dt_s, delay_frames, open_loop: str | None, extra_out=()):
    """Interconnection (by signal name) with every loop closed except `open_loop`.

    The open loop's input is "open_in" (where its signal would enter), its first output the
    controller's signal for that loop, then `extra_out`.
    """
    rename = {_LOOPS[open_loop]: "open_in"} if open_loop else {}
    blocks = _plant_sys(ct, plant, dt_s, delay_frames, rename)
    blocks += _controller_blocks(ct, plant, g, rows, mode, rename)
    inplist = ["open_in"] if open_loop else []
    outlist = ([_LOOPS[open_loop]] if open_loop else []) + list(extra_out)
    return ct.interconnect(blocks, inplist=inplist, outlist=outlist, check_unused=False)


def _pi_gain(G: complex, w: float, wi: float) -> float:
    """Gain k of a PI law k (1 + wi/s) that puts the loop's crossover at `w` for a plant G(jw)."""
    return 1.0 / abs((1.0 + wi / (1j * w)) * G)


def _solve_pd(G1: complex, G2: complex, wc: float, pm: float, wi_ratio: float) -> tuple[float, float]:
    """Gains (k1, k2) with k1 (1 + wi/(j wc)) G1 + k2 G2 = -exp(j pm): crossover wc, margin pm.

    When the exact solution needs a negative gain (the plant already has the phase, e.g. a
    well-damped roll mode needs no rate feedback), the rate gain is set to zero and k1 alone
    gives the crossover; the phase margin is then whatever the plant leaves (reported by
    :func:`analyze`).
    """
    a1 = (1.0 + wi_ratio * wc / (1j * wc)) * G1
    target = -np.exp(1j * pm)
    M = np.array([[a1.real, G2.real], [a1.imag, G2.imag]])
    k1, k2 = np.linalg.solve(M, [target.real, target.imag])
    if k1 <= 0.0 or k2 < 0.0:
        k1, k2 = 1.0 / abs(a1), 0.0
    return float(k1), float(k2)


def _dutch_roll(poles: np.ndarray) -> complex:
    """The Dutch-roll pole: the complex pole nearest 2 rad/s (the open-loop one is -0.59 +- 1.96j)."""
    c = poles[poles.imag > 0.3]
    return complex(c[np.argmin(np.abs(np.abs(c) - 2.0))])


def _yaw_damper_gain(ct, plant, g, rows, dt_s, delay_frames, zeta: float) -> float:
    """Smallest yaw-damper gain giving the Dutch roll damping ratio `zeta`.

    A scan of the root locus; the gain of best damping if `zeta` is out of reach.
    """
    L = -_closed(ct, plant, g, rows, "orbit", dt_s, delay_frames, "yaw")
    # rudder = +k r_dev: L is from the rudder to -(yaw block output); scale a unit-gain loop.
    gains = np.linspace(0.0, 3.0, 301)
    best_k, best_z = 0.0, -1.0
    for k in gains:
        g_k = replace(g, yaw_rate_s=float(k))
        cl = ct.feedback(-_closed(ct, plant, g_k, rows, "orbit", dt_s, delay_frames, "yaw"), 1)
        p = _dutch_roll(np.linalg.eigvals(cl.A))
        z = -p.real / abs(p)
        if z >= zeta:
            return float(k)
        if z > best_z:
            best_k, best_z = float(k), z
    del L
    return best_k


def _open_response(ct, plant, g, rows, mode, dt_s, delay_frames, loop, w, signal_rows):
    """Responses at frequency w from the open end of `loop` to linear signals (rows on y)."""
    n = len(_XN)
    sys = _closed(ct, plant, g, rows, mode, dt_s, delay_frames, loop, extra_out=[f"y[{i}]" for i in range(n)])
    resp = np.asarray(sys(1j * w)).reshape(-1)[1:]  # first output is the loop's own signal
    return [complex(r @ resp) for r in signal_rows]


def design_gains(
    lin: LinearModel,
    radius_m: float = DESIGN_RADIUS_M,
    *,
    dt_s: float = 1.0 / 120.0,
    targets: DesignTargets | None = None,
) -> Gains:
    """Design the gains by sequential loop shaping on the linearized JSBSim towplane.

    Parameters
    ----------
    lin : LinearModel
        From :meth:`Towplane.linearize` at a counter-clockwise orbit trim (see
        :func:`linearize_design_point`).
    radius_m : float
        Orbit radius of the trim [m].
    dt_s : float
        Controller (JSBSim) step, for the delay in the analysis.
    targets : DesignTargets, optional

    Returns
    -------
    Gains

    Notes
    -----
    Order: yaw (rudder), roll (aileron), pitch (elevator), altitude (pitch command), speed
    (throttle), guidance (bank command), along-track (airspeed command). Each loop is designed
    with the loops before it closed and the ones after it open (their gains zero). For the
    two-gain loops the complex equation L(j wc) = -exp(j PM) is linear in the two gains and is
    solved exactly; the single-gain loops (speed PI, along-track P) are scaled to |L(j wc)| = 1.
    """
    ct = _ct()
    t = targets or DesignTargets()
    plant = design_plant(lin, radius_m)
    rows = _signal_rows(plant)
    zero = Gains(*([0.0] * len(Gains.__dataclass_fields__)))
    g = zero
    d = t.delay_frames

    def resp(loop, w, names, mode="orbit"):
        return _open_response(ct, plant, g, rows, mode, dt_s, d, loop, w, [sig(n) for n in names])

    def sig(name):
        # Signals as the controller blocks see them (sign conventions of _controller_blocks).
        return {
            "-r_dev": -rows["r_dev"],
            "-theta": -rows["theta"],
            "-thetadot": -rows["thetadot"],
        }.get(name, rows.get(name))

    def pi_loop(loop, signal, w, integral_ratio):
        # Gain and integral corner of a PI law with |L(j w)| = 1.
        (G1,) = resp(loop, w, [signal])
        wi = integral_ratio * w
        return _pi_gain(G1, w, wi), wi

    def pd_loop(loop, signals, w, phase_margin, integral_ratio):
        # Gains of a PD (PID) law with crossover w and that phase margin there.
        G1, G2 = resp(loop, w, signals)
        return _solve_pd(G1, G2, w, phase_margin, integral_ratio)

    # 1. yaw damper on the yaw-rate deviation: the gain that damps the Dutch roll to the target
    #    damping ratio (closed-loop eigenvalues over a gain scan, the root locus), then a
    #    side-slip PI to the side-slip crossover.
    kr = _yaw_damper_gain(ct, plant, g, rows, dt_s, d, t.dutch_roll_damping)
    g = replace(g, yaw_rate_s=kr)
    k, wi = pi_loop("yaw", "beta", t.sideslip_crossover_rad_s, t.sideslip_integral_ratio)
    g = replace(g, sideslip=k, sideslip_integral_rad_s=wi)
    # 2. roll
    w = t.roll_crossover_rad_s
    kp, kd = pd_loop("roll", ["phi", "phidot"], w, t.roll_phase_margin_rad, t.roll_integral_ratio)
    g = replace(g, roll_rad=kp, roll_rate_s=kd, roll_integral_rad_s=t.roll_integral_ratio * w)
    # 3. pitch
    kp, kd = pd_loop("pitch", ["-theta", "-thetadot"], t.pitch_crossover_rad_s, t.pitch_phase_margin_rad, 0.0)
    g = replace(g, pitch=kp, pitch_rate_s=kd)
    # 4. altitude (break at the pitch command)
    w = t.altitude_crossover_rad_s
    kp, kd = pd_loop("altitude", ["h", "hdot"], w, t.altitude_phase_margin_rad, t.altitude_integral_ratio)
    g = replace(g, altitude_rad_m=kp, climb_rad_s_m=kd, altitude_integral_rad_s=t.altitude_integral_ratio * w)
    # 5. speed PI: |L(j wc)| = 1
    k, wi = pi_loop("speed", "V", t.speed_crossover_rad_s, t.speed_integral_ratio)
    g = replace(g, speed_per_m_s=k, speed_integral_rad_s=wi)
    # 6. guidance (break at the bank command); gains converted to lateral acceleration.
    w = t.guidance_crossover_rad_s
    ke, kd = pd_loop(
        "guidance", ["cross", "cross_rate"], w, t.guidance_phase_margin_rad, t.guidance_integral_ratio
    )
    c2 = math.cos(plant.x0["roll_rad"]) ** 2
    g = replace(
        g,
        cross_m_s2_m=ke * _G / c2,
        cross_rate_s=kd * _G / c2,
        cross_integral_rad_s=t.guidance_integral_ratio * w,
    )
    # 7. along-track P (path mode), break at the airspeed command.
    w = t.along_crossover_rad_s
    g = replace(g, along_s=1.0)
    (G1,) = resp("along", w, ["along"], mode="path")
    g = replace(g, along_s=1.0 / abs(G1))
    return g


_OMEGA = np.logspace(-3, 3, 4000)


def _bandwidth(ct, L) -> float:
    """Closed-loop bandwidth [rad/s].

    The highest frequency where |L / (1 + L)| is still within 3 dB of its value at the lowest
    frequency of the grid.
    """
    resp = np.asarray(L(1j * _OMEGA)).reshape(-1)
    T = np.abs(resp / (1.0 + resp))
    above = np.nonzero(T >= T[0] / math.sqrt(2.0))[0]
    return float(_OMEGA[above[-1]]) if above.size else float("nan")


def _margins(ct, name: str, sig: str, L) -> LoopMargins:
    """Margins of loop transfer L from a dense frequency response (python-control; no slycot)."""
    gm, pm, sm, wg, wp, ws = ct.stability_margins(ct.frd(L, _OMEGA), returnall=True)
    gm, pm, wg, wp = (np.atleast_1d(np.asarray(a, dtype=float)) for a in (gm, pm, wg, wp))
    up = gm > 1.0
    down = (gm < 1.0) & (gm > 0.0)
    i_up = np.argmin(np.where(up, gm, np.inf)) if up.any() else None
    hi = int(np.argmax(wp)) if wp.size else None
    resp = np.asarray(L(1j * _OMEGA)).reshape(-1)
    return LoopMargins(
        name=name,
        break_point=sig,
        gain_margin_dB=float(20 * np.log10(gm[i_up])) if i_up is not None else float("inf"),
        phase_crossover_rad_s=float(wg[i_up]) if i_up is not None else float("nan"),
        lower_gain_margin_dB=float(20 * np.log10(gm[down].max())) if down.any() else float("-inf"),
        phase_margin_deg=float(pm[hi]) if hi is not None else float("inf"),
        crossover_rad_s=float(wp[hi]) if hi is not None else float("nan"),
        stability_margin=float(np.min(np.abs(1.0 + resp))),
        bandwidth_rad_s=_bandwidth(ct, L),
        open_loop_rhp_poles=int(np.sum(np.linalg.eigvals(L.A).real > 1e-9)),
    )


def analyze(
    lin: LinearModel,
    gains: Gains,
    radius_m: float = DESIGN_RADIUS_M,
    *,
    dt_s: float = 1.0 / 120.0,
    delay_frames: float = 1.5,
    trim: dict | None = None,
) -> DesignReport:
    """Margins of every loop (broken in turn, all others closed) and the closed-loop poles."""
    ct = _ct()
    plant = design_plant(lin, radius_m)
    rows = _signal_rows(plant)
    loops = []
    for name, sig in _LOOPS.items():
        mode = "path" if name == "along" else "orbit"
        # Negative feedback convention: L = -(open-end output / open-end input).
        L = -_closed(ct, plant, gains, rows, mode, dt_s, delay_frames, name)
        loops.append(_margins(ct, name, sig, L))
    # All loops closed (path mode): close the along-track loop, the last one analyzed, again.
    poles = np.linalg.eigvals(ct.feedback(L, 1).A)
    ol = np.linalg.eigvals(plant.A[:9, :9])
    x0 = plant.x0
    trim = dict(trim or {})
    trim.setdefault("airspeed_m_s", x0["airspeed_m_s"])
    trim.setdefault("radius_m", radius_m)
    trim.setdefault("altitude_m", x0["altitude_m"])
    trim.setdefault("bank_rad", x0["roll_rad"])
    trim.setdefault("throttle", float(lin.u0[lin.u_names.index("throttle")]))
    trim.setdefault("tow_tension_N", float("nan"))
    return DesignReport(
        trim=trim,
        gains=gains,
        loops=tuple(loops),
        closed_loop_poles=poles,
        open_loop_poles=ol,
        stable=bool(poles.real.max() < 0.0),
    )


def design_tow_force(
    azimuth_rad: float,
    direction: int = 1,
    tension_N: float = DESIGN_TOW_TENSION_N,
    depression_rad: float = DESIGN_TOW_DEPRESSION_RAD,
) -> np.ndarray:
    """The baseline cable's pull at the design point [N, ENU].

    `tension_N` at `depression_rad` below the horizontal, its horizontal part straight aft.
    """
    forward = direction * np.array([-math.sin(azimuth_rad), math.cos(azimuth_rad), 0.0])
    return tension_N * (-math.cos(depression_rad) * forward + np.array([0.0, 0.0, -math.sin(depression_rad)]))


def linearize_design_point(
    model: str = "towplane",
    radius_m: float = DESIGN_RADIUS_M,
    airspeed_m_s: float = DESIGN_AIRSPEED_M_S,
    altitude_m: float = DESIGN_ALTITUDE_M,
    tow_tension_N: float = DESIGN_TOW_TENSION_N,
    dt_s: float = 1.0 / 120.0,
) -> tuple[LinearModel, dict]:
    """Trim a private :class:`Towplane` on a counter-clockwise orbit with the tow load; linearize it.

    ``Towplane.linearize`` disturbs the state, so it never runs on the flying towplane.

    Returns the linear model and a dict describing the trim.
    """
    tp = Towplane(model, dt_s=dt_s)
    force = design_tow_force(0.0, 1, tow_tension_N)
    trim = tp.initialize_orbit(radius_m, airspeed_m_s, altitude_m, 0.0, tow_force_enu_N=force)
    if not trim.success:
        raise RuntimeError(f"design trim failed: {trim.message} (residual {trim.residual_norm:.3g})")
    lin = tp.linearize()
    info = {
        "airspeed_m_s": airspeed_m_s,
        "radius_m": radius_m,
        "altitude_m": altitude_m,
        "bank_rad": trim.bank_rad,
        "alpha_rad": trim.alpha_rad,
        "pitch_rad": trim.pitch_rad,
        "throttle": trim.throttle,
        "tow_tension_N": tow_tension_N,
    }
    return lin, info


@functools.lru_cache(maxsize=8)
def design(
    model: str = "towplane",
    radius_m: float = DESIGN_RADIUS_M,
    airspeed_m_s: float = DESIGN_AIRSPEED_M_S,
    altitude_m: float = DESIGN_ALTITUDE_M,
    tow_tension_N: float = DESIGN_TOW_TENSION_N,
    dt_s: float = 1.0 / 120.0,
    *,
    margins: bool = True,
) -> tuple[Gains, DesignReport | None]:
    """Trim, linearize, design and analyze at an orbit (cached per process).

    With ``margins=False`` the analysis (the report, most of the cost) is skipped and None
    returned in its place: what flying needs (:func:`cosim.flight.design_cache.design_gains`).
    """
    lin, info = linearize_design_point(model, radius_m, airspeed_m_s, altitude_m, tow_tension_N, dt_s)
    targets = DesignTargets()
    gains = design_gains(lin, radius_m, dt_s=dt_s, targets=targets)
    if not margins:
        return gains, None
    report = analyze(lin, gains, radius_m, dt_s=dt_s, delay_frames=targets.delay_frames, trim=info)
    return gains, report


def main() -> None:
    """Print the design report at the baseline design point (``python -m cosim.flight.autopilot_design``)."""
    _, report = design()
    print(report.format())


if __name__ == "__main__":
    main()
