"""JSBSim's one-frame tow-force lag against the coupling loop's compensation, on the JSBSim host.

JSBSim's ``run()`` first integrates with the derivatives of the previous call and then evaluates
new ones at the new state, with the tow force written before that call (docs/architecture.md section 8). In
the coupling loop, step k runs JSBSim from t_{k-1} to t_k and only then steps the cable to t_k,
whose force F_k is written for ``run()`` k + 1. So the force in JSBSim's derivative at t_k is the
one written after step k - 1: the cable's F_{k-1} if it is written as it is (a pure one-frame
delay, error -dt F'), or 2 F_{k-1} - F_{k-2} with the loop's compensation (error
-(F_k - 2 F_{k-1} + F_{k-2}), the residual of a linear extrapolation, O(dt^2 F'')).

The force JSBSim applies is recovered from JSBSim's own force accounting at every frame: the total
body-axis force that it divides by the mass for its accelerations (``forces/fb*-total-lbs``; see
``test_towplane.py::test_tow_force_changes_acceleration_by_F_over_m``) minus its aerodynamic,
propulsive and gear forces, rotated to the local frame by JSBSim's own Tl2b matrix. Nothing here
reads back the tow-force properties that ``cosim.flight.towplane`` writes.

In the steady orbit of the paper scenario the horizontal part of the tow force, |F_h|, turns at
the orbit rate omega and its vertical part is nearly constant (numbers from the equilibrium
solver, not from the run): a one-frame delay is then off by about |F_h| omega dt (0.25 N)
*behind* the force, across it, and the extrapolation by (omega dt)^2 |F_h| (4e-4 N) *outside* the
turning force, along it.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import pytest

from cosim.app.run_job import build_simulation
from cosim.app.scenario import load_scenario

pytestmark = pytest.mark.jsbsim

N_PER_LBF = 4.4482216152605  # written here, not imported: the test checks the JSBSim boundary
#: The cable's start-up transient (the first 0.25 s, force jumps of up to 70 N per frame while the
#: equilibrium shape meets the trimmed hitch) is left out of the frame-by-frame comparisons.
SETTLED_S = 1.0


def _jsbsim_tow_force_enu(fdm) -> np.ndarray:
    """The force JSBSim applies at the external reactions now, in ENU [N], from its force totals."""
    body = np.array(
        [
            fdm[f"forces/fb{c}-total-lbs"]
            - fdm[f"forces/fb{c}-aero-lbs"]
            - fdm[f"forces/fb{c}-prop-lbs"]
            - fdm[f"forces/fb{c}-gear-lbs"]
            for c in "xyz"
        ]
    )
    with warnings.catch_warnings():  # jsbsim returns numpy.matrix
        warnings.simplefilter("ignore", PendingDeprecationWarning)
        local_to_body = np.asarray(fdm.get_propagate().get_Tl2b())
    ned = local_to_body.T @ (body * N_PER_LBF)
    return np.array([ned[1], ned[0], -ned[2]])


def _paper_orbit(
    mode: str, duration_s: float, output_dt_s: float = 1.0, name: str = "paper_circle", overrides=()
):
    """The paper scenario (or `name`, with `overrides`) on the JSBSim host; ``mode="default"`` is what
    ``cosim run`` does."""
    scenario = load_scenario(
        name, [f"simulation.duration_s={duration_s:g}", f"simulation.output_dt_s={output_dt_s:g}", *overrides]
    )
    options = {} if mode == "default" else {"force_lag": mode}
    return build_simulation(scenario, host="jsbsim", **options)


def _fly_recording_forces(mode: str, duration_s: float = 6.0, name: str = "paper_circle", overrides=()):
    """Fly the paper orbit (or `name`); per frame k: JSBSim's force at t_k, the cable's, the loop's."""
    co, plan = _paper_orbit(mode, duration_s, name=name, overrides=overrides)
    host, cable = co.host, co.cable
    fdm = host.towplane.fdm
    applied, cable_force = [], []
    written = []
    advance, step, write = host.advance, cable.advance, host.set_tow_force

    def recording_advance():
        advance()  # run() k: derivatives at t_k
        applied.append(_jsbsim_tow_force_enu(fdm))

    def recording_step(*args, **kwargs):
        slack = step(*args, **kwargs)  # the cable at t_k
        cable_force.append(cable.tow_force_N.copy())
        return slack

    def recording_write(force):
        written.append(np.array(force, float))
        write(force)

    host.advance, cable.advance, host.set_tow_force = recording_advance, recording_step, recording_write
    result = co.run(duration_s)
    assert result.status == "completed", result.message
    keep = slice(int(round(SETTLED_S / co.dt_s)), None)
    forces = np.array(applied), np.array(cable_force), np.array(written)
    eq = getattr(plan, "equilibrium", None)  # a calm orbit's (None for a periodic wind orbit)
    if eq is None:
        return (*forces, keep, co.dt_s, math.nan, math.nan)
    horizontal = eq.top_tension_N * math.cos(math.radians(eq.top_tension_elevation_deg))
    return (*forces, keep, co.dt_s, horizontal, abs(eq.omega_rad_s))


@dataclass(frozen=True)
class ForceError:
    """The force JSBSim applies at t_k minus the cable's force at t_k, after the start-up."""

    applied: np.ndarray  # JSBSim's, every frame
    cable: np.ndarray  # the cable's, every frame
    written: np.ndarray  # the loop's, every frame (what JSBSim gets for the next)
    error: np.ndarray  # applied - cable, settled frames
    along_N: float  # time mean of its horizontal part along the force
    across_N: float  # ... across it, positive ahead in the (counter-clockwise) turn
    rms_N: float
    settled_from: int  # first frame of `error`
    curvature_N: float  # (omega dt)^2 |F_h|: the residual of a linear extrapolation
    delay_N: float  # 2 |F_h| sin(omega dt / 2): the error of a one-frame delay
    lag_N: float  # |F_h| omega dt


def force_error(mode: str, duration_s: float = 6.0) -> ForceError:
    applied, F, written, keep, dt, F_h, omega = _fly_recording_forces(mode, duration_s)
    error = (applied - F)[keep]
    h = F[keep, :2] / np.linalg.norm(F[keep, :2], axis=1)[:, None]
    ahead = np.column_stack([-h[:, 1], h[:, 0]])  # counter-clockwise orbit: the force turns this way
    return ForceError(
        applied=applied,
        cable=F,
        written=written,
        error=error,
        along_N=float(np.mean(np.sum(error[:, :2] * h, axis=1))),
        across_N=float(np.mean(np.sum(error[:, :2] * ahead, axis=1))),
        rms_N=math.sqrt(np.mean(np.sum(error**2, axis=1))),
        settled_from=keep.start,
        curvature_N=(omega * dt) ** 2 * F_h,
        delay_N=2 * F_h * math.sin(omega * dt / 2),
        lag_N=F_h * omega * dt,
    )


def test_compensated_force_jsbsim_applies_is_off_by_the_second_order_residual_only():
    e = force_error("default")  # compensated
    F = e.cable
    # What JSBSim uses at t_k is what the loop wrote after step k - 1 ...
    np.testing.assert_allclose(e.applied[1:], e.written[:-1], rtol=0, atol=1e-9)
    # ... the extrapolation 2 F_{k-1} - F_{k-2} with the added-mass part through the smoothed change
    # of the tow point's acceleration: within 0.05 N of the plain extrapolation once settled
    # (M_a of a few kg times the frame-rate change of the hitch's acceleration), so its error
    # against the cable's force at t_k is that of a linear extrapolation.
    plain = (2 * F[1:-1] - F[:-2])[e.settled_from - 2 :]
    assert np.max(np.linalg.norm(e.applied[2:][e.settled_from - 2 :] - plain, axis=1)) < 0.05
    # The systematic part is at most the turning force's curvature, (omega dt)^2 |F_h| = 4.0e-4 N,
    # the residual of a linear extrapolation (measured -4.2e-5 N along the force: the smoothed
    # added-mass part takes some of it back; 3.8e-4 N with the plain extrapolation); a first-order
    # scheme leaves F' dt (0.25 N). Nothing is left across the force.
    assert abs(e.along_N) < 1.15 * e.curvature_N
    assert abs(e.across_N) < 1e-3 * e.delay_N
    # All of it, frame-level jitter of the cable's force included: RMS 8e-4 N, 0.33 % of what a
    # one-frame delay costs (0.246 N).
    assert e.rms_N < 0.01 * e.delay_N


#: The bank the light wind's plain orbit needs (test_flown_wind_orbits.py: 46.2 deg planned).
NEEDED_BANK = ("towplane.max_bank_deg=47",)


@pytest.mark.slow
def test_compensation_holds_in_the_light_wind_where_the_plain_extrapolation_loses_the_cable(monkeypatch):
    """The paper's light wind (wind_plain_orbit): the top link's tension answers the hitch's
    acceleration with an added mass of about 12.7 kg (docs/architecture.md section 4). The
    compensated force JSBSim applies stays near the cable's force of the same instant (measured
    RMS 0.026 N over 30 s against 0.50 N for a one-frame delay); the plain extrapolation
    2 F_k - F_(k-1) (the smoothing's time constant at zero) grows into a slack cable (26.1 s).

    Flown with the 47 deg of bank this orbit needs in this wind (46.2 deg planned; the scenario's
    limit is 45 deg): where the bank protection holds a limit the path asks past, its command
    moves faster, the hitch's acceleration with it, and the compensated force's error grows
    (0.069 N RMS at 45 deg, against the bound of 0.050 N here)."""
    applied, F, written, keep, *_ = _fly_recording_forces("default", 30.0, "wind_plain_orbit", NEEDED_BANK)
    np.testing.assert_allclose(applied[1:], written[:-1], rtol=0, atol=1e-9)

    def rms(error):
        return math.sqrt(np.mean(np.sum(error[keep] ** 2, axis=1)))

    assert rms(applied[1:] - F[1:]) < 0.1 * rms(F[1:] - F[:-1])  # a one-frame delay's error
    from cosim.coupling import frame_kernel

    monkeypatch.setattr(frame_kernel, "ADDED_MASS_SMOOTHING_S", 0.0)
    result = _paper_orbit("default", 40.0, name="wind_plain_orbit", overrides=NEEDED_BANK)[0].run(40.0)
    assert result.status == "slack", result.message


def test_uncompensated_force_jsbsim_applies_is_one_frame_late():
    e = force_error("ignore")
    np.testing.assert_allclose(e.applied[1:], e.cable[:-1], rtol=0, atol=1e-9)  # F_{k-1} at t_k
    # A force one frame old lags the turning force by omega dt: -|F_h| omega dt across it
    # (measured -0.244 N against -0.246 N), and its size is the chord 2 |F_h| sin(omega dt / 2).
    assert e.across_N == pytest.approx(-e.lag_N, rel=0.03)
    assert e.rms_N == pytest.approx(e.delay_N, rel=0.03)


def _exactly_timed(co):
    """Make JSBSim's derivative at t_k use the cable's force at t_k itself.

    After the loop writes F_k (``force_lag="ignore"``), JSBSim re-evaluates its derivatives at the
    same state with it (a zero-length ``run()``, integration suspended, as the trim does); the next
    ``run()`` integrates with them. The flight control system is pure gains (no filter state), so
    the extra evaluation changes nothing else.
    """
    host = co.host
    fdm = host.towplane.fdm
    write = host.set_tow_force

    def write_and_reevaluate(force):
        write(force)
        fdm.suspend_integration()
        fdm.run()
        fdm.resume_integration()

    host.set_tow_force = write_and_reevaluate
    return co


COLUMNS = {
    # column: tolerance; the compensation's measured effect (ignore against compensate) in brackets
    "x_m": 5e-4,  # [2.0e-3 m]
    "y_m": 6e-4,  # [2.6e-3 m]
    "z_m": 3e-4,  # [1.3e-3 m]
    "drogue_x_m": 9e-5,  # [3.7e-4 m]
    "drogue_y_m": 9e-5,  # [3.9e-4 m]
    "drogue_z_m": 1.1e-4,  # [4.6e-4 m]
    "tension_top_N": 2.5e-3,  # [1.0e-2 N]
}


def closed_loop_gaps(duration_s: float = 64.0, name: str = "paper_circle") -> dict[str, dict[str, float]]:
    """Largest difference per column of the compensated and uncompensated runs from the exactly timed one."""
    reference = _exactly_timed(_paper_orbit("ignore", duration_s, name=name)[0]).run(duration_s)
    runs = {
        mode: _paper_orbit(mode, duration_s, name=name)[0].run(duration_s) for mode in ("default", "ignore")
    }
    for result in (reference, *runs.values()):
        assert result.status == "completed", result.message
    ref = reference.log.table()
    gaps = {}
    for mode, result in runs.items():
        table = result.log.table()
        gaps[mode] = {c: float(np.max(np.abs(table[c] - ref[c]))) for c in COLUMNS}
    return gaps


def test_compensated_closed_loop_follows_the_exactly_timed_coupling():
    """64 s of the paper orbit, closed loop: compensated against exactly timed, column by column.

    Measured: the compensated run is within 1.5e-5 m (towplane), 1.0e-5 m (drogue) and 7.8e-4 N
    (top tension) of the exactly timed one (1.6e-5 m, 1.2e-5 m and 1.1e-3 N with the plain
    extrapolation, before the added-mass part was smoothed); the uncompensated run is 2.6e-3 m, 4.6e-4 m and
    1.0e-2 N away (the autopilot with the 2.5 rad/s roll and 0.55 rad/s guidance loops holds the
    orbit against the lag more tightly than the earlier one: 1.6e-2 m, 2.3e-3 m, 2.2e-2 N). The
    tolerances sit between: at most a quarter of the lag's effect, at least twice what the
    compensation leaves.
    """
    gaps = closed_loop_gaps()
    assert all(gaps["default"][c] < tol for c, tol in COLUMNS.items()), gaps["default"]
    # The tolerances would see the lag: without the compensation every column is beyond them.
    assert all(gaps["ignore"][c] > tol for c, tol in COLUMNS.items()), gaps["ignore"]


def report() -> None:
    """Print the figures the tests above assert (``python tests/coupling/test_lag_compensation.py``)."""
    for mode in ("default", "ignore"):
        e = force_error(mode)
        print(
            f"{mode:>8}: force JSBSim applies at t_k minus the cable's at t_k: mean along the force"
            f" {e.along_N:.3g} N (analytic curvature {e.curvature_N:.3g} N), across {e.across_N:.3g} N"
            f" (one-frame lag {-e.lag_N:.3g} N), rms {e.rms_N:.3g} N (one-frame delay {e.delay_N:.3g} N)"
        )
    for mode, gap in closed_loop_gaps().items():
        columns = ", ".join(f"{c} {g:.2g}" for c, g in gap.items())
        print(f"{mode:>8} closed loop, 64 s, off the exactly timed coupling: {columns}")


if __name__ == "__main__":
    report()
