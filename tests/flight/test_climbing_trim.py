"""The climbing turn trim: a start whose path climbs is trimmed in that climb, a steady helix.

An optimised wind orbit climbs at its start (about 1 m/s at the phase nearest a steady level
turn); trimmed level there, the feed-forward asks for the path's flight-path angle in the first
frame and the aircraft pitches up by it at once (at 40 deg / 30 m/s that step used the last 3 deg
of angle of attack and stalled the towplane 0.7 s after the start). Checked here against JSBSim's
own propagation, not the trim's residuals: the trimmed state flown open loop keeps its climb, its
turn and its airspeed, and the attitude function gives the flight-path angle it is asked for.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from towplane_helpers import AIRSPEED_M_S, ALTITUDE_M, RADIUS_M, baseline_tow_force, fit_circle, fly_open_loop

from cosim.flight.frames import air_velocity_body, local_to_body, steady_flight_attitude


@pytest.mark.parametrize("gamma_deg", [-4.0, 0.0, 2.5, 6.0])
@pytest.mark.parametrize("roll_deg", [0.0, -35.0, 40.0])
def test_the_attitude_flies_the_flight_path_angle_asked_for(gamma_deg, roll_deg):
    """The air velocity rotated to the local level climbs at exactly gamma, along the track asked for."""
    alpha, beta, roll = math.radians(11.0), math.radians(1.5), math.radians(roll_deg)
    track = math.radians(250.0)
    theta, psi = steady_flight_attitude(alpha, beta, roll, track, math.radians(gamma_deg))
    ned = local_to_body(roll, theta, psi).T @ air_velocity_body(1.0, alpha, beta)
    assert math.degrees(math.asin(-ned[2])) == pytest.approx(gamma_deg, abs=1e-9)
    assert math.atan2(ned[1], ned[0]) % (2 * math.pi) == pytest.approx(track, abs=1e-9)


def test_level_is_the_default_to_the_last_bit():
    """gamma = 0 is the level attitude of before, bit for bit (every level start is unchanged)."""
    args = (0.21, 0.013, -0.66, 4.0)
    assert steady_flight_attitude(*args) == steady_flight_attitude(*args, 0.0)
    ca, sa, cb, sb = math.cos(0.21), math.sin(0.21), math.cos(0.013), math.sin(0.013)
    theta_level = math.atan2(math.sin(-0.66) * sb + math.cos(-0.66) * sa * cb, ca * cb)
    assert steady_flight_attitude(*args)[0] == theta_level


@pytest.mark.jsbsim
def test_a_climbing_tow_point_trim_is_a_helix_that_jsbsim_flies_open_loop(new_towplane):
    """Trimmed climbing at 2 m/s on the baseline orbit, flown 10 s with the trimmed controls.

    The hitch starts on the requested point with the orbit's rotation and the climb (1e-3 m,
    1e-2 m/s); flown open loop, the climb stays 2 m/s within 0.1 m/s (the air thins by 0.2 % over
    the 20 m), the airspeed within 0.3 m/s, the turn on its circle within 1 %; the pitch is above
    the level trim's by about the flight-path angle (3.3 deg at 35 m/s; within 0.4 deg: the
    climb's extra thrust and the bank's share of it change the angle of attack a little).
    """
    climb, azimuth = 2.0, 0.4
    rate = AIRSPEED_M_S / RADIUS_M
    force0 = baseline_tow_force(azimuth)
    level = new_towplane().initialize_tow_point_orbit(RADIUS_M, rate, ALTITUDE_M, azimuth, force0)
    tp = new_towplane()
    trim = tp.initialize_tow_point_orbit(RADIUS_M, rate, ALTITUDE_M, azimuth, force0, climb_rate_m_s=climb)
    assert trim.success and level.success
    hitch, v_hitch = tp.hitch_state()
    target = np.array([RADIUS_M * math.cos(azimuth), RADIUS_M * math.sin(azimuth), ALTITUDE_M])
    assert np.linalg.norm(hitch - target) < 1e-3
    rigid = rate * np.array([-hitch[1], hitch[0], 0.0]) + np.array([0.0, 0.0, climb])
    assert np.linalg.norm(v_hitch - rigid) < 1e-2
    gamma = math.asin(climb / trim.airspeed_m_s)
    pitch_rise = trim.trim.pitch_rad - level.trim.pitch_rad
    assert math.degrees(pitch_rise) == pytest.approx(math.degrees(gamma), abs=0.4)
    assert trim.trim.throttle > level.trim.throttle  # the climb's power

    states = fly_open_loop(tp, force0, 10.0)
    climbs = [s.velocity_enu_m_s[2] for s in states]
    speeds = [s.airspeed_m_s for s in states]
    xy = [s.position_enu_m[:2] for s in states]
    assert np.max(np.abs(np.array(climbs) - climb)) < 0.1
    assert np.max(np.abs(np.array(speeds) - trim.airspeed_m_s)) < 0.3
    _, radius = fit_circle(np.array(xy))
    assert radius == pytest.approx(trim.cg_radius_m, rel=0.01)
