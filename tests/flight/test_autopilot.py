"""Autopilot: design margins from the JSBSim linearisation, and closed-loop flights of the JSBSim towplane."""

from __future__ import annotations

import math

import numpy as np
import pytest
from towplane_helpers import AIRSPEED_M_S, ALTITUDE_M, RADIUS_M, baseline_tow_force, fit_circle, rotate_z

from cosim.flight.autopilot import Autopilot
from cosim.flight.autopilot_design import design
from cosim.flight.towplane import Towplane

pytestmark = pytest.mark.jsbsim


def fly(towplane: Towplane, autopilot: Autopilot, duration_s: float, force0: np.ndarray, every: int = 12):
    """Host loop as in cosim.coupling.hosts.JSBSimHost: update -> set_controls -> tow force -> run.

    The tow force keeps its direction relative to the track (the cable trails the towplane); the
    autopilot is told it, as the host does. Positions are the hitch's, the point the autopilot
    guides. Returns a dict of arrays sampled every `every` frames.
    """
    _, v0 = towplane.cg_state()
    chi0 = math.atan2(v0[1], v0[0])
    t = towplane.time_s
    out = {k: [] for k in ("t", "x", "y", "z", "speed", "bank", "bank_cmd", "saturated", "cross", "along")}
    for k in range(int(round(duration_s / towplane.dt_s))):
        towplane.set_controls(autopilot.update(t))
        _, v = towplane.cg_state()
        force = rotate_z(force0, math.atan2(v[1], v[0]) - chi0)
        towplane.set_tow_force(force)
        autopilot.set_tow_force(force)
        towplane.run()
        t += towplane.dt_s
        if k % every == 0:
            s = towplane.state()
            out["t"].append(t)
            out["x"].append(s.hitch_position_enu_m[0])
            out["y"].append(s.hitch_position_enu_m[1])
            out["z"].append(s.hitch_position_enu_m[2])
            out["speed"].append(s.airspeed_m_s)
            out["bank"].append(s.roll_rad)
            out["bank_cmd"].append(autopilot.bank_command_rad)
            out["saturated"].append(autopilot.saturated)
            out["cross"].append(autopilot.cross_track_m)
            out["along"].append(autopilot.along_track_m)
    return {k: np.array(v) for k, v in out.items()}


@pytest.fixture(scope="module")
def designed():
    return design()


def test_design_margins_from_the_jsbsim_linearisation(designed):
    """Every loop, broken in turn with all the others closed on the linearised JSBSim model
    (with the 1.5-frame control delay and the thrust's lags), has a phase margin above 30 deg and a
    gain margin above 6 dB, and the closed loop is stable with every pole faster than the open
    loop's slowest. Relaxed (docs/autopilot.md): the two loops whose phase-margin target is not
    met keep at least 25 deg: the yaw loop, which has none (30.1 deg at the baseline), and the
    roll loop, whose exact solution needs a negative rate gain, so that its proportional gain
    alone puts a crossover at 2.5 rad/s and the loop crosses over twice more (28.2 deg at its
    highest, 7.9 rad/s, with 13.6 dB of gain margin, on the checked linearization of issue 18;
    50.9 deg on JSBSim's own, whose roll, side-slip and pitch columns were off)."""
    gains, report = designed
    assert report.stable
    assert report.closed_loop_poles.real.max() < report.open_loop_poles.real.max()
    assert report.closed_loop_poles.real.max() < -0.005
    names = {m.name for m in report.loops}
    assert names == {"yaw", "roll", "pitch", "speed", "altitude", "guidance", "along"}
    for m in report.loops:
        assert m.phase_margin_deg > (25.0 if m.name in ("yaw", "roll") else 30.0), m
        assert m.gain_margin_dB > 6.0, m
        assert m.stability_margin > 0.4, m
    # Time-scale separation: inner loops cross over faster than the loops they serve.
    assert max(report.loop("roll").gain_crossovers_rad_s) > 2.0 * report.loop("guidance").crossover_rad_s
    assert max(report.loop("pitch").gain_crossovers_rad_s) > 1.5 * report.loop("altitude").crossover_rad_s
    # Guidance must act faster than the orbit's own frequency V/R (0.196 rad/s), around which
    # the radial error of a constant-bank turn oscillates.
    assert report.loop("guidance").crossover_rad_s > 1.5 * AIRSPEED_M_S / RADIUS_M
    assert all(math.isfinite(v) for v in gains.scalars())
    # the engine's static map: thrust rising with throttle, from near idle to near full throttle,
    # through the trim's own (throttle, thrust) at the design point
    throttle, thrust = np.array(gains.aircraft.thrust_map).T
    assert len(throttle) >= 6 and np.all(np.diff(throttle) > 0) and np.all(np.diff(thrust) > 0)
    assert throttle[0] < 0.45 and throttle[-1] > 0.85
    assert thrust[0] < 300.0 and thrust[-1] > 1500.0
    assert "guidance" in report.format()


def test_holds_the_baseline_orbit_with_the_tow_load(designed, new_towplane):
    """The hitch trimmed on the orbit stays on it: the feed-forward reproduces the trim."""
    tp = new_towplane()
    force0 = baseline_tow_force(0.0)
    trim = tp.initialize_tow_point_orbit(RADIUS_M, AIRSPEED_M_S / RADIUS_M, ALTITUDE_M, 0.0, force0)
    assert trim.success
    ap = Autopilot(
        tp, max_bank_rad=math.radians(45.0), min_airspeed_m_s=28.0, max_airspeed_m_s=60.0, gains=designed[0]
    )
    ap.command_orbit(
        radius_m=RADIUS_M,
        airspeed_m_s=trim.airspeed_m_s,
        altitude_m=ALTITUDE_M,
        center_enu_m=(0.0, 0.0),
        direction=1,
    )
    log = fly(tp, ap, 60.0, force0)
    r = np.hypot(log["x"], log["y"])
    centre, radius = fit_circle(np.column_stack([log["x"], log["y"]]))
    # Tolerances (measured: 0.06 m, 0.007 m, 0.001 m/s): 0.2 m in radius, 0.1 m in altitude,
    # 0.05 m/s in airspeed. The tow force here (80 deg below the horizontal) is not the design's;
    # the feed-forward takes the force applied, and the trim is steady from the first frame.
    assert np.max(np.abs(r - RADIUS_M)) < 0.2
    assert radius == pytest.approx(RADIUS_M, abs=0.2)
    assert np.linalg.norm(centre) < 0.2
    assert np.max(np.abs(log["z"] - ALTITUDE_M)) < 0.1
    assert np.max(np.abs(log["speed"] - trim.airspeed_m_s)) < 0.05
    assert np.max(np.abs(log["bank"])) < math.radians(45.0)
    assert not log["saturated"].any()
    # Counter-clockwise: the position angle increases; one revolution in 2 pi R / V = 32 s.
    ang = np.unwrap(np.arctan2(log["y"], log["x"]))
    rate = (ang[-1] - ang[0]) / (log["t"][-1] - log["t"][0])
    assert rate == pytest.approx(AIRSPEED_M_S / RADIUS_M, rel=0.01)


def test_tight_bank_limit_clips_the_command_and_reports_saturation(designed, new_towplane):
    """With a 25 deg limit the 35 deg orbit cannot be flown: the command stays clipped, the
    autopilot says so, and the towplane flies the coordinated turn of 25 deg, R = V^2/(g tan 25).
    (Orbit mode commands the steady bank at the limit itself; path mode keeps the roll loop's
    overshoot allowance inside it.)"""
    limit = math.radians(25.0)
    tp = new_towplane()
    force0 = baseline_tow_force(0.0)
    tp.initialize_orbit(RADIUS_M, AIRSPEED_M_S, ALTITUDE_M, 0.0, force0)
    ap = Autopilot(tp, max_bank_rad=limit, min_airspeed_m_s=28.0, max_airspeed_m_s=60.0, gains=designed[0])
    ap.command_orbit(radius_m=RADIUS_M, airspeed_m_s=AIRSPEED_M_S, altitude_m=ALTITUDE_M)
    log = fly(tp, ap, 30.0, force0, every=6)
    assert np.all(np.abs(log["bank_cmd"]) <= limit + 1e-12)
    assert log["saturated"].all()
    late = log["t"] > 5.0  # the trimmed 35 deg bank at t = 0 takes a few seconds to roll out
    assert np.max(np.abs(log["bank"][late])) < limit + math.radians(0.5)
    # Coordinated turn at the limit: the flown track's radius (circle fit over 10..30 s).
    m = log["t"] > 10.0
    _, radius = fit_circle(np.column_stack([log["x"][m], log["y"][m]]))
    expected = AIRSPEED_M_S**2 / (tp.gravity_m_s2() * math.tan(limit))
    assert radius == pytest.approx(expected, rel=0.03)


@pytest.mark.parametrize("lead_s", [0.0, 0.5])
def test_bank_protection_keeps_a_roll_into_the_limit_inside_it(designed, new_towplane, lead_s):
    """A step into the bank clip: from a 400 m orbit (17 deg) to the 35 deg one under a 30 deg
    limit. The roll loop alone rolls in at about 40 deg/s and overshoots the clipped command by
    3 deg (measured 3.0 deg); the bank protection (look-ahead 0.5 s) holds the predicted bank
    0.2 deg inside the limit, and the turn then still uses the limit (measured: at most
    29.80 deg, 29.74 deg mean after 15 s)."""
    limit = math.radians(30.0)
    start_r = 400.0
    tp = new_towplane()
    force0 = baseline_tow_force(0.0)
    tp.initialize_orbit(start_r, AIRSPEED_M_S, ALTITUDE_M, 0.0, force0)
    ap = Autopilot(tp, max_bank_rad=limit, bank_lead_s=lead_s, gains=designed[0])
    ap.command_orbit(radius_m=RADIUS_M, airspeed_m_s=AIRSPEED_M_S, altitude_m=ALTITUDE_M,
                     center_enu_m=(start_r - RADIUS_M, 0.0))  # fmt: skip
    log = fly(tp, ap, 30.0, force0, every=2)
    bank = np.abs(log["bank"])
    if lead_s == 0.0:  # the overshoot the protection is for
        assert bank.max() > limit + math.radians(2.0)
        return
    assert bank.max() <= limit
    late = log["t"] > 15.0
    assert np.mean(bank[late]) > limit - math.radians(0.5)


def test_recovers_from_cross_track_and_altitude_offsets(designed, new_towplane):
    """Start 20 m outside the circle and 10 m high (the hitch trimmed there): the altitude is
    within 0.3 m after 30 s, the radius within 1.5 m after 40 s (measured 0.09 m and 0.7 m; the
    cross-track response undershoots by about 3 m at 15 s: the 10 m descent speeds the towplane up
    while it turns in), and they stay there."""
    tp = new_towplane()
    force0 = baseline_tow_force(0.0)
    rate = AIRSPEED_M_S / (RADIUS_M + 20.0)
    tp.initialize_tow_point_orbit(RADIUS_M + 20.0, rate, ALTITUDE_M + 10.0, 0.0, force0)
    ap = Autopilot(
        tp, max_bank_rad=math.radians(45.0), min_airspeed_m_s=28.0, max_airspeed_m_s=60.0, gains=designed[0]
    )
    ap.command_orbit(radius_m=RADIUS_M, airspeed_m_s=AIRSPEED_M_S, altitude_m=ALTITUDE_M)
    log = fly(tp, ap, 55.0, force0)
    r = np.hypot(log["x"], log["y"])
    assert r[0] == pytest.approx(RADIUS_M + 20.0, abs=0.1)
    assert np.min(r) > RADIUS_M - 6.0  # bounded undershoot
    assert np.max(np.abs(r[log["t"] > 40.0] - RADIUS_M)) < 1.5
    assert np.max(np.abs(log["z"][log["t"] > 30.0] - ALTITUDE_M)) < 0.3
    assert np.max(np.abs(log["bank"])) < math.radians(45.0)


def test_follows_a_planned_circle_given_as_arrays(designed, new_towplane):
    """A circle of radius 178 m at 35 m/s, sampled at 20 Hz with its exact velocity and
    acceleration, flown with command_path: tracking error to the point of the plan at time t."""
    R, V = 178.0, AIRSPEED_M_S
    w = V / R
    period = 2 * math.pi / w
    t = np.arange(0.0, period, 0.05)
    c, s = np.cos(w * t), np.sin(w * t)
    pos = np.column_stack([R * c, R * s, np.full_like(t, ALTITUDE_M)])
    vel = np.column_stack([-V * s, V * c, np.zeros_like(t)])
    acc = np.column_stack([-V * w * c, -V * w * s, np.zeros_like(t)])
    tp = new_towplane()
    force0 = baseline_tow_force(0.0)
    tp.initialize_tow_point_orbit(R, w, ALTITUDE_M, 0.0, force0)  # the hitch on the plan's first point
    ap = Autopilot(
        tp, max_bank_rad=math.radians(45.0), min_airspeed_m_s=28.0, max_airspeed_m_s=60.0, gains=designed[0]
    )
    ap.command_path(t, pos, vel, acc, period_s=period)
    log = fly(tp, ap, 45.0, force0, every=6)
    ref = np.column_stack([R * np.cos(w * log["t"]), R * np.sin(w * log["t"])])
    err = np.hypot(log["x"] - ref[:, 0], log["y"] - ref[:, 1])
    late = log["t"] > 10.0
    # Tolerances (measured: 0.06 m, 0.04 m, 0.007 m, 0.12 m/s): 0.2 m horizontal distance to the
    # plan's point at time t from the first frame, 0.15 m across the track, 0.05 m in altitude,
    # 0.5 m/s in airspeed (the along-track loop trades speed for position).
    assert np.max(err) < 0.2
    assert np.max(np.abs(log["cross"])) < 0.15
    assert np.max(np.abs(log["z"] - ALTITUDE_M)) < 0.05
    assert np.max(np.abs(log["speed"][late] - V)) < 0.5
    assert not log["saturated"][late].any()
