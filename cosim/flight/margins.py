"""The autopilot design's margins report: each loop broken in turn, the others closed (:func:`analyze`)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from cosim.flight.design_plant import design_plant, signal_rows
from cosim.flight.design_point import DesignPoint
from cosim.flight.design_verdict import DesignVerdict
from cosim.flight.gains import AutopilotTuning
from cosim.flight.linearization import LinearModel
from cosim.flight.loop_algebra import LOOPS, ClosedLoopModel, closed_loop, control_module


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
    #: The smallest phase margin over the gain crossovers [deg], and its crossover [rad/s].
    phase_margin_deg: float
    crossover_rad_s: float
    #: Stability margin min |1 + L(j w)| (the distance of the Nyquist curve from -1).
    stability_margin: float
    #: Closed-loop bandwidth of L / (1 + L) (-3 dB) [rad/s].
    bandwidth_rad_s: float
    #: Open-loop unstable poles of L (the loop broken here).
    open_loop_rhp_poles: int
    #: Every gain crossover (|L| = 1) [rad/s].
    gain_crossovers_rad_s: tuple[float, ...] = ()


@dataclass(frozen=True)
class DesignReport:
    """Result of :func:`analyze`: the design point, the gains, margins and closed-loop poles."""

    trim: dict
    gains: AutopilotTuning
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
        for k, v in (asdict(self.gains.gains) | asdict(self.gains.aircraft)).items():
            if k == "thrust_map":
                knots = ", ".join(f"{a:.3f}: {b:.0f} N" for a, b in v)
                lines.append(f"  {k:<26}{knots or '(none: linear)'}")
            else:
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


_OMEGA = np.logspace(-3, 3, 4000)


def _bandwidth(L) -> float:
    """Closed-loop bandwidth [rad/s].

    The highest frequency where |L / (1 + L)| is still within 3 dB of its value at the lowest
    frequency of the grid.
    """
    resp = np.asarray(L(1j * _OMEGA)).reshape(-1)
    T = np.abs(resp / (1.0 + resp))
    above = np.nonzero(T >= T[0] / math.sqrt(2.0))[0]
    return float(_OMEGA[above[-1]]) if above.size else float("nan")


def _margins(name: str, sig: str, L) -> LoopMargins:
    """Margins of loop transfer L from a dense frequency response (python-control; no slycot)."""
    ct = control_module()
    gm, pm, sm, wg, wp, ws = ct.stability_margins(ct.frd(L, _OMEGA), returnall=True)
    gm, pm, wg, wp = (np.atleast_1d(np.asarray(a, dtype=float)) for a in (gm, pm, wg, wp))
    up = gm > 1.0
    down = (gm < 1.0) & (gm > 0.0)
    i_up = np.argmin(np.where(up, gm, np.inf)) if up.any() else None
    worst = int(np.argmin(np.abs(pm))) if wp.size else None  # the crossover nearest -180 deg
    resp = np.asarray(L(1j * _OMEGA)).reshape(-1)
    return LoopMargins(
        name=name,
        break_point=sig,
        gain_margin_dB=float(20 * np.log10(gm[i_up])) if i_up is not None else float("inf"),
        phase_crossover_rad_s=float(wg[i_up]) if i_up is not None else float("nan"),
        lower_gain_margin_dB=float(20 * np.log10(gm[down].max())) if down.any() else float("-inf"),
        phase_margin_deg=float(pm[worst]) if worst is not None else float("inf"),
        crossover_rad_s=float(wp[worst]) if worst is not None else float("nan"),
        gain_crossovers_rad_s=tuple(float(w) for w in np.sort(wp)),
        stability_margin=float(np.min(np.abs(1.0 + resp))),
        bandwidth_rad_s=_bandwidth(L),
        open_loop_rhp_poles=int(np.sum(np.linalg.eigvals(L.A).real > 1e-9)),
    )


def analyze(
    lin: LinearModel,
    gains: AutopilotTuning,
    point: DesignPoint | None = None,
    *,
    dt_s: float = 1.0 / 120.0,
    delay_frames: float = 1.5,
) -> DesignReport:
    """Margins of every loop (broken in turn, all others closed) and the closed-loop poles.

    Parameters
    ----------
    lin : LinearModel
        The linear model to analyze (need not be the one the gains were designed on: an
        off-design check).
    gains : AutopilotTuning
    point : DesignPoint, optional
        The trim `lin` was taken at (see :func:`design_gains`).
    dt_s, delay_frames : float
        The control delay of the analysis.
    """
    ct = control_module()
    plant = design_plant(lin, point)
    rows = signal_rows(plant)
    model = ClosedLoopModel(plant, rows, dt_s, delay_frames)
    loops = []
    for name, sig in LOOPS.items():
        mode = "path" if name == "along" else "orbit"
        # Negative feedback convention: L = -(open-end output / open-end input).
        L = -closed_loop(model, gains, mode, name)
        loops.append(_margins(name, sig, L))
    # All loops closed (path mode): close the along-track loop, the last one analyzed, again.
    poles = np.linalg.eigvals(ct.feedback(L, 1).A)
    ol = np.linalg.eigvals(plant.A[:9, :9])
    x0 = plant.x0
    if point is not None:
        op = point.operating_point
        trim = {
            "airspeed_m_s": point.airspeed_m_s, "radius_m": op.radius_m, "altitude_m": op.altitude_m,
            "bank_rad": point.bank_rad, "throttle": point.throttle, "tow_tension_N": op.tow_tension_N,
            "tow_depression_deg": math.degrees(op.tow_depression_rad),
            "tow_inward_deg": math.degrees(op.tow_inward_rad),
        }  # fmt: skip
    else:
        trim = {
            "airspeed_m_s": x0["airspeed_m_s"], "radius_m": plant.radius_m, "altitude_m": x0["altitude_m"],
            "bank_rad": x0["roll_rad"], "throttle": float(lin.u0[lin.u_names.index("throttle")]),
            "tow_tension_N": float("nan"), "tow_depression_deg": float("nan"), "tow_inward_deg": float("nan"),
        }  # fmt: skip
    return DesignReport(
        trim=trim,
        gains=gains,
        loops=tuple(loops),
        closed_loop_poles=poles,
        open_loop_poles=ol,
        stable=bool(poles.real.max() < 0.0),
    )


def verdict(
    lin: LinearModel,
    gains: AutopilotTuning,
    point: DesignPoint | None = None,
    *,
    dt_s: float = 1.0 / 120.0,
    delay_frames: float = 1.5,
) -> DesignVerdict:
    """The stability check of `gains` on the linear model `lin` (:mod:`cosim.flight.design_verdict`).

    The closed loop has every loop closed, in path mode (the along-track loop too), with the
    control delay; the open loop is the design model's aircraft part.
    """
    plant = design_plant(lin, point)
    model = ClosedLoopModel(plant, signal_rows(plant), dt_s, delay_frames)
    closed = closed_loop(model, gains, "path", None)
    return DesignVerdict(
        closed_loop_max_real_s=float(np.linalg.eigvals(closed.A).real.max()),
        open_loop_max_real_s=float(np.linalg.eigvals(plant.A[:9, :9]).real.max()),
    )
