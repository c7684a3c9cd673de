"""The autopilot design's loop algebra (python-control): the loops as blocks, closed and broken by name.

Every computation shares a :class:`ClosedLoopModel` (the design plant, its signal rows and the
control delay); the controller's blocks follow the run-time law's structure, with the gains and
the feed-forward's aircraft model of an :class:`cosim.flight.gains.AutopilotTuning`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from cosim.flight.design_plant import STATE_NAMES, DesignPlant
from cosim.flight.gains import AutopilotTuning


def control_module():
    """python-control, imported where the design needs it (flying does not)."""
    import control

    return control


@dataclass(frozen=True)
class ClosedLoopModel:
    """What every closed-loop computation of the design shares.

    Attributes
    ----------
    plant : DesignPlant
        The design plant (:func:`cosim.flight.design_plant.design_plant`).
    rows : dict of str to numpy.ndarray
        The run-time law's feedback signals as rows on the design state
        (:func:`cosim.flight.design_plant.signal_rows`).
    dt_s : float
        The controller (JSBSim) step [s].
    delay_frames : float
        The control delay on every input [frames] (second-order Pade; 0: none).
    """

    plant: DesignPlant
    rows: dict[str, np.ndarray]
    dt_s: float
    delay_frames: float


@dataclass(frozen=True)
class PidGains:
    """The gains of one PID block: ``out = -(proportional (s1 + integral_corner * int s1) + rate s2)``."""

    proportional: float
    rate: float
    integral_corner_rad_s: float


def pid_block(
    name: str,
    output: str,
    signal_row: np.ndarray,
    rate_row: np.ndarray,
    law: PidGains,
    *,
    command: str | None = None,
    feedforward_row: np.ndarray | None = None,
):
    """One PID block: out = -(k1 (s1 + wi * int s1) + k2 s2) [+ feedforward_row y].

    With s1 = signal_row y - command and s2 = rate_row y; (k1, k2, wi) are the proportional and rate
    gains and the integral corner of `law`.

    Inputs: the design state y (named y[i]) and optionally the command input `command` (a name).
    """
    ct = control_module()
    k1, k2, wi = law.proportional, law.rate, law.integral_corner_rad_s
    n = len(STATE_NAMES)
    m = n + (1 if command else 0)
    b1 = np.concatenate([signal_row, [-1.0] if command else []])
    d = -(k1 * b1 + k2 * np.concatenate([rate_row, [0.0] if command else []]))
    if feedforward_row is not None:
        d[:n] += feedforward_row
    inputs = [f"y[{i}]" for i in range(n)] + ([command] if command else [])
    if wi > 0.0:
        sys = ct.ss([[0.0]], b1.reshape(1, m), [[-k1 * wi]], d.reshape(1, m))
    else:
        sys = ct.ss(np.zeros((0, 0)), np.zeros((0, m)), np.zeros((1, 0)), d.reshape(1, m))
    return ct.ss(sys, inputs=inputs, outputs=[output], name=name)


def plant_blocks(model: ClosedLoopModel, rename: dict[str, str]) -> list:
    """The design plant and the delay (and, on the throttle, the thrust's lags) on each of its inputs."""
    ct = control_module()
    plant, dt_s, delay_frames = model.plant, model.dt_s, model.delay_frames
    n = len(STATE_NAMES)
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
    for i, sig in enumerate(ACTUATOR_SIGNALS):
        if delay_frames > 0:
            num, den = ct.pade(delay_frames * dt_s, 2)
            d = ct.tf2ss(ct.tf(num, den))
        else:
            d = ct.ss([], [], [], [[1.0]])
        if sig == "thr":  # the engine's and propeller's lags behind the throttle (not in JSBSim's A, B)
            for tau in plant.thrust_time_constants_s:
                if tau > 0.0:
                    d = ct.series(d, ct.tf2ss(ct.tf([1.0], [tau, 1.0])))
        blocks.append(ct.ss(d, inputs=[rename.get(sig, sig)], outputs=[f"ud[{i}]"], name=f"delay{i}"))
    return blocks


#: Controller output names of the four actuators, in the order of INPUT_NAMES.
ACTUATOR_SIGNALS = ("thr", "ail", "ele", "rud")


#: Loop name -> the signal at which it is broken (a controller output; its destination input is
#: renamed to "open_in").
LOOPS = {
    "yaw": "rud",
    "roll": "ail",
    "pitch": "ele",
    "speed": "thr",
    "altitude": "theta_c",
    "guidance": "phi_c",
    "along": "V_c",
}


def controller_blocks(
    model: ClosedLoopModel, tuning: AutopilotTuning, mode: str, rename: dict[str, str]
) -> list:
    """Controller blocks for `tuning`; mode 'orbit' (no along-track loop) or 'path'."""
    ct = control_module()
    plant, rows = model.plant, model.rows
    g, aircraft = tuning.gains, tuning.aircraft
    # Lateral acceleration gains -> bank gains at the trim: dphi = (d bank / d a_left) da_left of
    # the point-mass feed-forward, and on a counter-clockwise circle e_left = -cross. The orbit
    # mode's reference moves at the hitch's tangential speed (the airspeed state here): its
    # feed-forward bank and pitch follow it.
    k_bank = -plant.bank_per_left_acceleration
    k_e, k_d = g.cross_m_s2_m * k_bank, g.cross_rate_s * k_bank
    ff = plant.bank_per_speed * rows["V"]
    ff_pitch = plant.pitch_per_speed * rows["V"]
    r = rename.get
    b = [
        pid_block(
            "yaw",
            "rud_fb",
            rows["beta"],
            -rows["r_dev"],
            PidGains(g.sideslip, g.yaw_rate_s, g.sideslip_integral_rad_s),
            feedforward_row=aircraft.rudder_per_roll_rate_s * rows["phidot"],
        ),
        # the aileron-rudder interconnect: the controller's aileron (not the loop's open end)
        ct.ss(
            [],
            [],
            [],
            [[1.0, aircraft.rudder_per_aileron]],
            inputs=["rud_fb", "ail"],
            outputs=["rud"],
            name="ari",
        ),
        pid_block(
            "roll",
            "ail",
            rows["phi"],
            rows["phidot"],
            PidGains(g.roll_rad, g.roll_rate_s, g.roll_integral_rad_s),
            command=r("phi_c", "phi_c"),
        ),
        pid_block(
            "pitch",
            "ele",
            -rows["theta"],
            -rows["thetadot"],
            PidGains(g.pitch, g.pitch_rate_s, g.pitch_integral_rad_s),
            command="theta_c_neg",
        ),
        pid_block(
            "speed",
            "thr",
            rows["V"],
            0 * rows["V"],
            PidGains(g.speed_per_m_s, 0.0, g.speed_integral_rad_s),
            command=r("V_c", "V_c"),
        ),
        pid_block(
            "altitude",
            "theta_c",
            rows["h"],
            rows["hdot"],
            PidGains(g.altitude_rad_m, g.climb_rad_s_m, g.altitude_integral_rad_s),
            feedforward_row=ff_pitch,
        ),
        pid_block(
            "guidance",
            "phi_c",
            rows["cross"],
            rows["cross_rate"],
            PidGains(k_e, k_d, g.cross_integral_rad_s),
            feedforward_row=ff,
        ),
        # The pitch block's error is theta_c - theta: feed it -theta_c through a sign block.
        ct.ss([], [], [], [[-1.0]], inputs=[r("theta_c", "theta_c")], outputs=["theta_c_neg"], name="neg"),
    ]
    along, along_i = (g.along_s, g.along_integral_rad_s) if mode == "path" else (0.0, 0.0)
    b.append(pid_block("along", "V_c", -rows["along"], 0 * rows["V"], PidGains(along, 0.0, along_i)))
    return b


def closed_loop(
    model: ClosedLoopModel,
    tuning: AutopilotTuning,
    mode: str,
    open_loop: str | None,
    extra_out: Sequence[str] = (),
):
    """Interconnection (by signal name) with every loop closed except `open_loop`.

    The open loop's input is "open_in" (where its signal would enter), its first output the
    controller's signal for that loop, then `extra_out`.
    """
    rename = {LOOPS[open_loop]: "open_in"} if open_loop else {}
    blocks = plant_blocks(model, rename)
    blocks += controller_blocks(model, tuning, mode, rename)
    inplist = ["open_in"] if open_loop else []
    outlist = ([LOOPS[open_loop]] if open_loop else []) + list(extra_out)
    return connect_by_name(blocks, inplist, outlist)


def connect_by_name(blocks: Sequence, inputs: Sequence[str], outputs: Sequence[str]):
    """The linear interconnection of state-space `blocks`, each input fed by the output of its name.

    What ``control.interconnect`` does for linear blocks connected by signal name, by matrix
    algebra (python-control builds it through its nonlinear systems and linearizes them: about
    0.2 s per call, against milliseconds here). A block input named like an external input of
    `inputs` is fed by it; one named like no output and no external input is left at zero. With
    every block's matrices stacked block-diagonally (states in the order of the blocks, as
    python-control orders them) and the block inputs u = M y + N r of the block outputs
    y = C x + D u and the external inputs r, u = (I - M D)^-1 (M C x + N r).

    Returns
    -------
    control.StateSpace
        From `inputs` to `outputs` (a list of block output names).
    """
    from scipy.linalg import block_diag

    ct = control_module()
    A = block_diag(*[np.asarray(b.A, dtype=float).reshape(b.nstates, b.nstates) for b in blocks])
    B = block_diag(*[np.asarray(b.B, dtype=float).reshape(b.nstates, b.ninputs) for b in blocks])
    C = block_diag(*[np.asarray(b.C, dtype=float).reshape(b.noutputs, b.nstates) for b in blocks])
    D = block_diag(*[np.asarray(b.D, dtype=float).reshape(b.noutputs, b.ninputs) for b in blocks])
    in_names = [name for b in blocks for name in b.input_labels]
    out_names = [name for b in blocks for name in b.output_labels]
    source = {name: k for k, name in enumerate(out_names)}
    if len(source) != len(out_names):
        raise ValueError("two blocks have an output of the same name")
    M = np.zeros((len(in_names), len(out_names)))
    N = np.zeros((len(in_names), len(inputs)))
    for i, name in enumerate(in_names):
        if name in source:
            M[i, source[name]] = 1.0
        elif name in inputs:
            N[i, list(inputs).index(name)] = 1.0
    K = np.linalg.solve(np.eye(len(in_names)) - M @ D, np.hstack([M @ C, N]))
    KC, KN = K[:, : A.shape[0]], K[:, A.shape[0] :]
    rows = [source[name] for name in outputs]
    return ct.ss(A + B @ KC, B @ KN, (C + D @ KC)[rows], (D @ KN)[rows])


def pi_gain(G: complex, w: float, wi: float) -> float:
    """Gain k of a PI law k (1 + wi/s) that puts the loop's crossover at `w` for a plant G(jw)."""
    return 1.0 / abs((1.0 + wi / (1j * w)) * G)


def solve_pd(
    G1: complex, G2: complex, wc: float, pm: float, wi_ratio: float, fixed: complex = 0.0
) -> tuple[float, float]:
    """Gains (k1, k2) with k1 (1 + wi/(j wc)) G1 + k2 G2 + fixed = -exp(j pm): crossover wc, margin pm.

    `fixed` is the part of the loop transfer the two gains do not scale (a feed-forward of the
    block on a measured signal). When the exact solution needs a negative gain (the plant already
    has the phase, e.g. a well-damped roll mode needs no rate feedback), the rate gain is set to
    zero and k1 alone gives the crossover; the phase margin is then whatever the plant leaves
    (reported by :func:`analyze`).
    """
    a1 = (1.0 + wi_ratio * wc / (1j * wc)) * G1
    target = -np.exp(1j * pm) - fixed
    M = np.array([[a1.real, G2.real], [a1.imag, G2.imag]])
    k1, k2 = np.linalg.solve(M, [target.real, target.imag])
    if k1 <= 0.0 or k2 < 0.0:
        k1, k2 = 1.0 / abs(a1), 0.0
    return float(k1), float(k2)


def _dutch_roll(poles: np.ndarray) -> complex:
    """The Dutch-roll pole: the complex pole nearest 2 rad/s (the open-loop one is -0.59 +- 1.96j)."""
    c = poles[poles.imag > 0.3]
    return complex(c[np.argmin(np.abs(np.abs(c) - 2.0))])


def yaw_closed_loop_matrix(model: ClosedLoopModel, tuning: AutopilotTuning, yaw_rate_s: float) -> np.ndarray:
    """The state matrix of the orbit mode's closed loop with the yaw damper's gain `yaw_rate_s`."""
    ct = control_module()
    g_k = replace(tuning, gains=replace(tuning.gains, yaw_rate_s=float(yaw_rate_s)))
    return np.asarray(ct.feedback(-closed_loop(model, g_k, "orbit", "yaw"), 1).A)


def yaw_damper_gain(model: ClosedLoopModel, tuning: AutopilotTuning, zeta: float) -> float:
    """Smallest yaw-damper gain giving the Dutch roll damping ratio `zeta`.

    A scan of the root locus; the gain of best damping if `zeta` is out of reach. The damper's
    gain is a static gain on a measured state (the yaw rate's deviation) with no feed-through
    to it, so the closed loop's state matrix is affine in it: A(k) = A(0) + k (A(1) - A(0)).
    Two interconnections give every gain of the scan.
    """
    # rudder = +k r_dev: L is from the rudder to -(yaw block output); scale a unit-gain loop.
    gains = np.linspace(0.0, 3.0, 301)
    at_zero = yaw_closed_loop_matrix(model, tuning, 0.0)
    per_gain = yaw_closed_loop_matrix(model, tuning, 1.0) - at_zero
    best_k, best_z = 0.0, -1.0
    for k in gains:
        p = _dutch_roll(np.linalg.eigvals(at_zero + k * per_gain))
        z = -p.real / abs(p)
        if z >= zeta:
            return float(k)
        if z > best_z:
            best_k, best_z = float(k), z
    return best_k


def open_response(
    model: ClosedLoopModel,
    tuning: AutopilotTuning,
    mode: str,
    loop: str,
    frequency_rad_s: float,
    signal_rows: Sequence[np.ndarray],
) -> list[complex]:
    """Responses at `frequency_rad_s` from the open end of `loop` to linear signals (rows on y)."""
    n = len(STATE_NAMES)
    sys = closed_loop(model, tuning, mode, loop, extra_out=[f"y[{i}]" for i in range(n)])
    resp = np.asarray(sys(1j * frequency_rad_s)).reshape(-1)[1:]  # first output is the loop's own signal
    return [complex(r @ resp) for r in signal_rows]
