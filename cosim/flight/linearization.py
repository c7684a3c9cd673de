"""The towplane's linear model about a trimmed state, by checked central differences, in SI.

Why not JSBSim's own ``FGLinearization``
----------------------------------------
``FGLinearization`` perturbs each state by a fixed 1e-5 of its own unit (ft, ft/s, rad) and
differentiates one-sidedly in two runs. Before every evaluation its state space re-initialises
the model and brings the engine to a steady state by iterating until the *sum* of all its states
(engine speed in rpm and altitude in ft among them) changes by less than machine epsilon; where
that loop stops depends on the last digits of the state. Divided by the 1e-5 step, the engine's
leftover transient and the previous pass's body accelerations (which JSBSim's alpha-dot and
beta-dot use) become entries of order 0.1-1 in A. Measured at the baseline: d(alpha-dot)/d(altitude)
was -0.25 /(m s) at the rounded operating point and 0 at the same point 1e-7 further on, which
moved a pole of the design model from +0.002 to +2.15 /s (issue 18). The engine-speed state it adds
is re-settled at every evaluation, so its column is zero and its row is not a derivative.

What this module does instead
-----------------------------
:func:`linearize` writes each perturbed state as a complete initial condition (position,
attitude, then the body velocities from airspeed, angle of attack and side-slip, body rates),
settles the engine with the airframe frozen (:func:`cosim.flight.trim.settle_engine`: the engine
is quasi-steady, as in JSBSim's linearization; its lags behind the throttle are measured apart,
:func:`cosim.flight.design_point.thrust_response`), and evaluates the derivatives at zero time
step to their fixed point (:func:`cosim.flight.trim.body_derivatives`, which makes alpha-dot
depend on the state only). Each column is a central difference at a step chosen for its state
(:data:`STEPS`) and again at twice that step: the two must agree (:data:`STEP_AGREEMENT`), else
:class:`LinearizationError`. The aerodynamics are table look-ups, piecewise linear, so a step of
a milliradian (not 1e-5) also makes the model continuous in the operating point: a kink within
the step is averaged, not jumped.

States (SI): airspeed, angle of attack, pitch, pitch rate, side-slip, roll, roll rate, heading,
yaw rate, altitude. Inputs: the normalised throttle, aileron, elevator and rudder commands.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from cosim.flight.frames import M_PER_FT
from cosim.flight.trim import body_derivatives, settle_engine

#: State names of the linear model, in order.
STATE_NAMES = (
    "airspeed_m_s",
    "alpha_rad",
    "pitch_rad",
    "q_rad_s",
    "beta_rad",
    "roll_rad",
    "p_rad_s",
    "heading_rad",
    "r_rad_s",
    "altitude_m",
)
#: Input names (as :class:`cosim.flight.controls.Controls`) and their JSBSim command properties.
INPUT_NAMES = ("throttle", "aileron", "elevator", "rudder")
_INPUT_PROPERTIES = (
    "fcs/throttle-cmd-norm",
    "fcs/aileron-cmd-norm",
    "fcs/elevator-cmd-norm",
    "fcs/rudder-cmd-norm",
)
#: Central-difference step of each state (SI) and of each input (normalised): about a thousandth
#: of the state's range in flight, well above the round-off of the evaluation (1e-9 m/s^2 here)
#: and small against the look-up tables' spacing (0.02-0.05 rad in alpha).
STEPS = {
    "airspeed_m_s": 0.05,
    "alpha_rad": 1e-3,
    "pitch_rad": 1e-3,
    "q_rad_s": 1e-3,
    "beta_rad": 1e-3,
    "roll_rad": 1e-3,
    "p_rad_s": 1e-3,
    "heading_rad": 1e-3,
    "r_rad_s": 1e-3,
    "altitude_m": 1.0,
    "throttle": 2e-3,
    "aileron": 1e-3,
    "elevator": 1e-3,
    "rudder": 1e-3,
}
#: The differences at one step and at twice it must agree to this fraction of the column's
#: largest entry (plus :data:`_ABSOLUTE_FLOOR`): measured at the baseline 2e-5 of it.
STEP_AGREEMENT = 0.02
_ABSOLUTE_FLOOR = 1e-6
#: Engine-speed tolerance of the settling at every evaluation [rpm per settling chunk].
_SETTLE_RPM_TOL = 1e-7

#: The propagated state written as the IC, in the order JSBSim must see it (attitude before the
#: body velocities, so that these are not rotated into the new attitude).
_STATE_PROPERTIES = (
    ("ic/lat-geod-rad", "position/lat-geod-rad"),
    ("ic/long-gc-rad", "position/long-gc-rad"),
    ("ic/h-sl-ft", "position/h-sl-ft"),
    ("ic/phi-rad", "attitude/phi-rad"),
    ("ic/theta-rad", "attitude/theta-rad"),
    ("ic/psi-true-rad", "attitude/psi-rad"),
    ("ic/u-fps", "velocities/u-fps"),
    ("ic/v-fps", "velocities/v-fps"),
    ("ic/w-fps", "velocities/w-fps"),
    ("ic/p-rad_sec", "velocities/p-rad_sec"),
    ("ic/q-rad_sec", "velocities/q-rad_sec"),
    ("ic/r-rad_sec", "velocities/r-rad_sec"),
)


class LinearizationError(RuntimeError):
    """The central differences at two steps disagree: the model is not differentiable there."""


@dataclass(frozen=True)
class LinearModel:
    """Linear model dx/dt = A x + B u about a trim point, in SI.

    Attributes
    ----------
    A, B : numpy.ndarray
        (n, n) and (n, m) Jacobians of the state derivatives.
    x_names, u_names : tuple of str
        State and input names (:data:`STATE_NAMES`, :data:`INPUT_NAMES`).
    x0, u0 : numpy.ndarray
        The trim state and inputs.
    step_disagreement : float
        The largest difference between the central differences at one step and at twice it, as
        a fraction of the column's largest entry (the model's own accuracy check).
    """

    A: np.ndarray
    B: np.ndarray
    x_names: tuple[str, ...]
    u_names: tuple[str, ...]
    x0: np.ndarray
    u0: np.ndarray
    step_disagreement: float = 0.0

    def index(self, name: str) -> int:
        """Index of a state name in ``x_names``."""
        return self.x_names.index(name)


def linearize(aircraft: Any) -> LinearModel:
    """Linear model about the current (trimmed) state of a JSBSim towplane.

    Parameters
    ----------
    aircraft : cosim.flight.towplane.Towplane
        Trimmed. Its state is restored (the trim's IC written back) when done, but JSBSim's
        integrator history is not: linearize a private model, never the one flying
        (:func:`cosim.flight.design_point.linearize_design_point` does so).

    Returns
    -------
    LinearModel

    Raises
    ------
    LinearizationError
        When the differences at one step and at twice it disagree by more than
        :data:`STEP_AGREEMENT` of a column's scale.
    """
    fdm = aircraft.fdm
    trimmed = {ic: fdm[prop] for ic, prop in _STATE_PROPERTIES}
    x0 = _state_vector(trimmed)
    u0 = np.array([fdm[name] for name in _INPUT_PROPERTIES])
    evaluate = _Evaluator(aircraft, trimmed, x0, u0)
    try:
        A, err_a = _jacobian(lambda dx: evaluate(dx, np.zeros(len(u0))), [STEPS[n] for n in STATE_NAMES])
        B, err_b = _jacobian(lambda du: evaluate(np.zeros(len(x0)), du), [STEPS[n] for n in INPUT_NAMES])
    finally:
        evaluate(np.zeros(len(x0)), np.zeros(len(u0)))  # the trim, as it was
    disagreement = max(err_a, err_b)
    if disagreement > STEP_AGREEMENT:
        raise LinearizationError(
            f"linearization: central differences at two steps disagree by {disagreement:.1%} of a "
            f"column's scale (allowed {STEP_AGREEMENT:.0%}): the model is not smooth at this trim"
        )
    return LinearModel(
        A=A, B=B, x_names=STATE_NAMES, u_names=INPUT_NAMES, x0=x0, u0=u0, step_disagreement=disagreement
    )


class _Evaluator:
    """The state derivatives of the towplane at the trim plus a perturbation of states and inputs."""

    def __init__(self, aircraft: Any, trimmed: dict[str, float], x0: np.ndarray, u0: np.ndarray) -> None:
        self.aircraft, self.trimmed, self.x0, self.u0 = aircraft, trimmed, x0, u0

    def __call__(self, dx: np.ndarray, du: np.ndarray) -> np.ndarray:
        fdm = self.aircraft.fdm
        for name, value in zip(_INPUT_PROPERTIES, self.u0 + du, strict=True):
            fdm[name] = value
        ic = _initial_condition(self.trimmed, self.x0 + dx)
        for name, value in ic.items():
            fdm[name] = value
        if not fdm.run_ic():
            raise RuntimeError("JSBSim run_ic() failed in the linearization")
        settle_engine(fdm, self.aircraft.dt_s, rpm_tolerance=_SETTLE_RPM_TOL)
        # the settling ran with the airframe frozen while the earth turned: the IC again
        for name, value in ic.items():
            fdm[name] = value
        if not fdm.run_ic():
            raise RuntimeError("JSBSim run_ic() failed in the linearization")
        return _state_derivatives(fdm)


def _jacobian(evaluate: Any, steps: list[float]) -> tuple[np.ndarray, float]:
    """Central differences at each step and at twice it; the first, and their worst disagreement."""
    columns, worst = [], 0.0
    for j, h in enumerate(steps):
        dz = np.zeros(len(steps))
        differences = []
        for step in (h, 2.0 * h):
            dz[j] = step
            plus = evaluate(dz.copy())
            dz[j] = -step
            minus = evaluate(dz.copy())
            differences.append((plus - minus) / (2.0 * step))
        fine, coarse = differences
        scale = float(np.max(np.abs(fine))) + _ABSOLUTE_FLOOR
        worst = max(worst, float(np.max(np.abs(fine - coarse))) / scale)
        columns.append(fine)
    return np.column_stack(columns), worst


def _state_vector(state: dict[str, float]) -> np.ndarray:
    """:data:`STATE_NAMES` of a propagated state given as IC property values."""
    u, v, w = (state[f"ic/{c}-fps"] * M_PER_FT for c in "uvw")
    airspeed = math.sqrt(u * u + v * v + w * w)
    return np.array(
        [
            airspeed,
            math.atan2(w, u),
            state["ic/theta-rad"],
            state["ic/q-rad_sec"],
            math.asin(v / airspeed),
            state["ic/phi-rad"],
            state["ic/p-rad_sec"],
            state["ic/psi-true-rad"],
            state["ic/r-rad_sec"],
            state["ic/h-sl-ft"] * M_PER_FT,
        ]
    )


def _initial_condition(trimmed: dict[str, float], x: np.ndarray) -> dict[str, float]:
    """The IC property values of state `x` (position and calm air otherwise as trimmed)."""
    airspeed, alpha, pitch, q, beta, roll, p, heading, r, altitude = x
    ic = dict(trimmed)
    ic.update(
        {
            "ic/h-sl-ft": altitude / M_PER_FT,
            "ic/phi-rad": roll,
            "ic/theta-rad": pitch,
            "ic/psi-true-rad": heading,
            "ic/u-fps": airspeed * math.cos(alpha) * math.cos(beta) / M_PER_FT,
            "ic/v-fps": airspeed * math.sin(beta) / M_PER_FT,
            "ic/w-fps": airspeed * math.sin(alpha) * math.cos(beta) / M_PER_FT,
            "ic/p-rad_sec": p,
            "ic/q-rad_sec": q,
            "ic/r-rad_sec": r,
        }
    )
    return ic


def _state_derivatives(fdm: Any) -> np.ndarray:
    """d/dt of :data:`STATE_NAMES` at the current state (body accelerations at their fixed point)."""
    udot, vdot, wdot = body_derivatives(fdm)[:3]
    u, v, w = (fdm[f"velocities/{c}-fps"] * M_PER_FT for c in "uvw")
    airspeed = math.sqrt(u * u + v * v + w * w)
    airspeed_dot = (u * udot + v * vdot + w * wdot) / airspeed
    return np.array(
        [
            airspeed_dot,
            (u * wdot - w * udot) / (u * u + w * w),
            fdm["velocities/thetadot-rad_sec"],
            fdm["accelerations/qdot-rad_sec2"],
            (vdot * airspeed - v * airspeed_dot) / (airspeed * math.sqrt(u * u + w * w)),
            fdm["velocities/phidot-rad_sec"],
            fdm["accelerations/pdot-rad_sec2"],
            fdm["velocities/psidot-rad_sec"],
            fdm["accelerations/rdot-rad_sec2"],
            fdm["velocities/h-dot-fps"] * M_PER_FT,
        ]
    )
