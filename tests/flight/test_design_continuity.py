"""The towplane's linear model and the autopilot design are continuous in their inputs (issue 18).

JSBSim's own linearization (1e-5 steps, the engine re-settled to a round-off-dependent state at
every evaluation) moved a pole of the design model from +0.002 to +2.16 /s between the rounded
baseline and the same point 1e-7 further on, and the design diverged on some machines. The
project's linearization (:mod:`cosim.flight.linearization`) is checked here against

- the kinematics, entry by entry, where they fix the derivative independently of the
  aerodynamics (JSBSim's had three of these wrong by factors of 2.5 to infinity);
- JSBSim's own nonlinear response to a small perturbation of the trim (the linear model must
  predict its first 0.4 s to second order in the perturbation);
- itself at operating points perturbed by 1e-6 and 1e-3 relative in each input in turn: the
  model and the gains move by no more than the perturbation explains, and the stability verdict
  stays the same.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.linalg import expm
from towplane_helpers import trimmed_at

from cosim.flight import autopilot_design
from cosim.flight.design_point import BASELINE, OperatingPoint, linearize_design_point
from cosim.flight.frames import M_PER_FT

pytestmark = pytest.mark.jsbsim

#: The operating point of the default run, exactly (the rounded BASELINE differs by ~1e-7).
RUN_POINT = dataclasses.replace(
    BASELINE,
    radius_m=180.68781112737742,
    airspeed_m_s=35.47796875193681,
    tow_tension_N=232.04320479059407,
)
#: Inputs of the operating point perturbed in turn.
INPUTS = ("radius_m", "airspeed_m_s", "altitude_m", "tow_tension_N", "tow_depression_rad", "tow_inward_rad")


@pytest.fixture(scope="module")
def baseline_model(new_towplane):
    tp = trimmed_at(BASELINE, new_towplane)
    return tp, tp.linearize()


def test_kinematic_entries_match_their_closed_forms(baseline_model):
    """Entries fixed by the kinematics alone (body-axis airspeed, alpha, beta held as states)."""
    tp, lin = baseline_model
    x = dict(zip(lin.x_names, lin.x0, strict=True))
    V, a, th, ph = x["airspeed_m_s"], x["alpha_rad"], x["pitch_rad"], x["roll_rad"]
    i = lin.index
    w = V * math.sin(a)
    # dh/dt = u sin(theta) - v sin(phi) cos(theta) - w cos(phi) cos(theta)
    assert lin.A[i("altitude_m"), i("roll_rad")] == pytest.approx(w * math.sin(ph) * math.cos(th), rel=1e-3)
    assert lin.A[i("altitude_m"), i("beta_rad")] == pytest.approx(-V * math.sin(ph) * math.cos(th), rel=1e-3)
    # phi-dot = p + (q sin(phi) + r cos(phi)) tan(theta)
    assert lin.A[i("roll_rad"), i("r_rad_s")] == pytest.approx(math.cos(ph) * math.tan(th), rel=1e-3)
    assert lin.A[i("roll_rad"), i("p_rad_s")] == pytest.approx(1.0, rel=1e-6)
    # in the steady turn, d(phi-dot)/d(phi) = (q cos(phi) - r sin(phi)) tan(theta) = 0
    assert abs(lin.A[i("roll_rad"), i("roll_rad")]) < 1e-3
    # the two steps agree (the model's own check)
    assert lin.step_disagreement < 1e-3


def test_the_linear_model_predicts_jsbsims_response_to_a_small_perturbation(baseline_model, new_towplane):
    """JSBSim flown 0.4 s from the trim plus a small perturbation of one state (both signs: the odd
    part is linear to third order): every state's trajectory within 5 % of its peak of the linear
    prediction exp(A t) dx. (JSBSim's own linearization predicted a 0.079 m climb after a 0.01 rad
    side-slip as 0.009 m.)"""
    _, lin = baseline_model
    i = lin.index
    samples = np.arange(6, 49, 6)  # frames: every 0.05 s up to 0.4 s
    for name, size in (("alpha_rad", 0.01), ("q_rad_s", 0.02), ("beta_rad", 0.01), ("p_rad_s", 0.02),
                       ("roll_rad", 0.01), ("airspeed_m_s", 0.5)):  # fmt: skip
        dx = np.zeros(len(lin.x_names))
        dx[i(name)] = size
        runs = []
        for sign in (1.0, -1.0):
            tp = trimmed_at(BASELINE, new_towplane)
            fdm = tp.fdm
            x0 = _state(fdm)
            _write_state(fdm, x0 + sign * dx)
            trajectory = []
            for frame in range(1, samples[-1] + 1):
                fdm.run()
                if frame in samples:
                    trajectory.append(_state(fdm) - x0)
            runs.append(np.array(trajectory))
        measured = 0.5 * (runs[0] - runs[1])
        predicted = np.array([expm(lin.A * k * tp.dt_s) @ dx for k in samples])
        peak = np.max(np.abs(predicted), axis=0)
        worst = np.max(np.abs(measured - predicted), axis=0)
        for k, state in enumerate(lin.x_names):
            if state == "heading_rad":  # the tow force is fixed in the local frame: not a model state
                continue
            assert worst[k] <= 0.05 * peak[k] + 1e-3 * np.max(peak), (name, state, worst[k], peak[k])


def _state(fdm) -> np.ndarray:
    u, v, w = (fdm[f"velocities/{c}-fps"] * M_PER_FT for c in "uvw")
    V = math.sqrt(u * u + v * v + w * w)
    return np.array([V, math.atan2(w, u), fdm["attitude/theta-rad"], fdm["velocities/q-rad_sec"],
                     math.asin(v / V), fdm["attitude/phi-rad"], fdm["velocities/p-rad_sec"],
                     fdm["attitude/psi-rad"], fdm["velocities/r-rad_sec"],
                     fdm["position/h-sl-ft"] * M_PER_FT])  # fmt: skip


def _write_state(fdm, x: np.ndarray) -> None:
    from cosim.flight.linearization import _STATE_PROPERTIES, _initial_condition

    trimmed_ic = {ic: fdm[prop] for ic, prop in _STATE_PROPERTIES}
    for name, value in _initial_condition(trimmed_ic, x).items():
        fdm[name] = value
    assert fdm.run_ic()


def _perturbed(point: OperatingPoint, name: str, relative: float) -> OperatingPoint:
    return dataclasses.replace(point, **{name: getattr(point, name) * (1.0 + relative)})


def _design_args(point: OperatingPoint) -> tuple:
    return ("towplane", point.radius_m, point.airspeed_m_s, point.altitude_m, point.tow_tension_N,
            point.tow_depression_rad, point.tow_inward_rad)  # fmt: skip


def assert_continuous(
    point: OperatingPoint, names: tuple[str, ...], relatives: tuple[float, ...], full: bool, new_towplane
) -> None:
    """Each input in turn perturbed: the linear model (trim and linearization) moves by at most a
    few times the perturbation, the gains designed on it likewise, and every design is accepted.

    Without `full` the design point's feed-forward data are the unperturbed point's (their trims
    are the expensive part of a design and were not what jumped); with it, the whole design.
    """
    lin0, point0 = linearize_design_point("towplane", point)
    gains0 = np.array(autopilot_design.astuple_gains(autopilot_design.design_gains(lin0, point0)))
    assert autopilot_design.verdict(lin0, autopilot_design.design_gains(lin0, point0), point0).accepted
    scale0 = np.abs(lin0.A).max(axis=0) + 1e-9
    for name in names:
        for relative in relatives:
            moved_point = _perturbed(point, name, relative)
            lin = trimmed_at(moved_point, new_towplane).linearize()
            if full:
                gains, verdict = autopilot_design.design(*_design_args(moved_point), margins=False)
            else:
                design_point = dataclasses.replace(point0, operating_point=moved_point)
                gains = autopilot_design.design_gains(lin, design_point)
                verdict = autopilot_design.verdict(lin, gains, design_point)
            assert verdict.accepted, (name, relative, verdict)
            # the model: 1e-6 moves it by round-off only; 1e-3 by about the perturbation
            moved = np.max(np.abs(lin.A - lin0.A) / scale0)
            assert moved < (2e-4 if abs(relative) < 1e-5 else 0.05), (name, relative, moved)
            g = np.array(autopilot_design.astuple_gains(gains))
            change = np.max(np.abs(g - gains0) / np.maximum(np.abs(gains0), 1e-6))
            assert change < (1e-3 if abs(relative) < 1e-5 else 0.05), (name, relative, change)


def test_the_model_and_the_gains_are_continuous_at_the_baseline(long_run, new_towplane):
    """+-1e-6 and +-1e-3 relative in each input in turn (COSIM_LONG=1: every input, full designs).

    The short form: the orbit's two inputs (its radius and airspeed) and the tow tension, at
    +1e-6 and -1e-3 (round-off and a small step; each evaluation is a trim, a linearization and
    a design)."""
    names = INPUTS if long_run else ("radius_m", "airspeed_m_s", "tow_tension_N")
    relatives = (1e-6, -1e-6, 1e-3, -1e-3) if long_run else (1e-6, -1e-3)
    assert_continuous(BASELINE, names, relatives, long_run, new_towplane)


@pytest.mark.slow
@pytest.mark.parametrize("airspeed_bank", [autopilot_design.TRANSITION_AIRSPEEDS_BANKS[0],
                                           autopilot_design.TRANSITION_AIRSPEEDS_BANKS[-1]])  # fmt: skip
def test_the_model_and_the_gains_are_continuous_at_the_transition_corners(
    airspeed_bank, long_run, new_towplane
):
    """The slowest and the fastest point of the transitions (their orbit from airspeed and bank)."""
    v, bank_deg = airspeed_bank
    radius = v * v / (9.81 * math.tan(math.radians(bank_deg)))
    point = dataclasses.replace(BASELINE, radius_m=radius, airspeed_m_s=v)
    names = INPUTS if long_run else ("airspeed_m_s",)
    relatives = (1e-6, -1e-6, 1e-3, -1e-3) if long_run else (1e-6, -1e-3)
    assert_continuous(point, names, relatives, long_run, new_towplane)


def test_the_rounded_baseline_and_the_runs_exact_point_give_the_same_stable_design():
    """The issue's case: 1e-7 apart, once a pole at +2.16 /s and a diverging design.

    (The verdicts carry the poles; the margin analysis, a report, is not needed here.)"""
    at_baseline, verdict = autopilot_design.design(margins=False)
    at_run, run_verdict = autopilot_design.design(*_design_args(RUN_POINT), margins=False)
    assert verdict.stable and run_verdict.stable
    assert verdict.open_loop_max_real_s < 0.05 and run_verdict.open_loop_max_real_s < 0.05
    a = np.array(autopilot_design.astuple_gains(at_baseline))
    b = np.array(autopilot_design.astuple_gains(at_run))
    np.testing.assert_allclose(b, a, rtol=1e-3, atol=1e-9)

