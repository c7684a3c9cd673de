"""The tow point the autopilot guides: the hitch against the CG with the lever arm, and the
guidance errors computed at the hitch, not at the CG.

The lever arm is rebuilt here from JSBSim's own properties (the tow force's location and the CG
in the structural frame) and rotated with scipy's Euler rotation, independently of
cosim.flight.hitch and cosim.flight.frames.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from towplane_helpers import AIRSPEED_M_S, ALTITUDE_M, RADIUS_M, baseline_tow_force

pytestmark = pytest.mark.jsbsim

jsbsim = pytest.importorskip("jsbsim")

from cosim.flight.autopilot import Autopilot  # noqa: E402
from cosim.flight.design_cache import design_gains  # noqa: E402
from cosim.flight.towplane import Towplane  # noqa: E402

INCH = 0.0254


def lever_arm_body(tp: Towplane) -> np.ndarray:
    """Hitch minus CG in body axes (x forward, y right, z down) [m], from the XML's structural frame."""
    f = tp.fdm
    d = np.array(
        [f[f"external_reactions/tow/location-{a}-in"] - f[f"inertia/cg-{a}-in"] for a in "xyz"]
    )  # structural: x aft, y right, z up
    return INCH * np.array([-d[0], d[1], -d[2]])


def body_to_enu(tp: Towplane) -> np.ndarray:
    """Body-to-ENU rotation from the Euler angles (scipy, intrinsic z-y-x), local level at the aircraft."""
    f = tp.fdm
    body_to_ned = Rotation.from_euler(
        "ZYX", [f["attitude/psi-rad"], f["attitude/theta-rad"], f["attitude/phi-rad"]]
    ).as_matrix()
    ned_to_enu = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    return ned_to_enu @ body_to_ned


def test_hitch_is_the_cg_plus_the_rotated_lever_arm_and_moves_with_omega_cross_r(new_towplane):
    """p_hitch = p_cg + R r_b and v_hitch = v_cg + R (omega x r_b), in a banked, rolling turn.

    Tolerances: 2 mm and 2 mm/s. The fixed ENU axes of the wrapper differ from the local level at
    the aircraft by the angle the 180 m from the origin subtend at the earth's centre (3e-5 rad),
    which on the 3.8 m lever arm is 0.1 mm.
    """
    tp = new_towplane()
    tp.initialize_orbit(RADIUS_M, AIRSPEED_M_S, ALTITUDE_M, 0.7, baseline_tow_force(0.7))
    tp.set_controls(aileron=0.4, elevator=tp.controls.elevator - 0.15)  # roll and pitch rates
    checked = 0
    for k in range(120):
        tp.run()
        if k % 20:
            continue
        r_b = lever_arm_body(tp)
        assert np.linalg.norm(r_b) == pytest.approx(3.81, abs=0.01)  # 3.8 m aft, 0.3 m below
        R = body_to_enu(tp)
        omega = np.array([tp.fdm[f"velocities/{a}-rad_sec"] for a in "pqr"])
        cg, v_cg = tp.cg_state()
        hitch, v_hitch = tp.hitch_state()
        assert np.linalg.norm(hitch - (cg + R @ r_b)) < 2e-3
        assert np.linalg.norm(v_hitch - (v_cg + R @ np.cross(omega, r_b))) < 2e-3
        assert np.linalg.norm(np.cross(omega, r_b)) > 0.3  # the rotation part matters
        checked += 1
    assert checked == 6


def test_tow_point_trim_puts_the_hitch_on_the_orbit_turning_rigidly(new_towplane):
    """The tow-point trim: the hitch (not the CG) on the requested circle with omega z x r.

    The CG sits about 0.5 m inside the hitch's circle and 0.7 m above it; the hitch velocity is
    the rigid rotation of the orbit to 1e-4 m/s (the trim's residual accelerations are 1e-6).
    """
    tp = new_towplane()
    rate = AIRSPEED_M_S / RADIUS_M
    trim = tp.initialize_tow_point_orbit(RADIUS_M, rate, ALTITUDE_M, 0.4, baseline_tow_force(0.4))
    assert trim.success
    target = np.array([RADIUS_M * math.cos(0.4), RADIUS_M * math.sin(0.4), ALTITUDE_M])
    hitch, v_hitch = tp.hitch_state()
    cg, _ = tp.cg_state()
    assert np.linalg.norm(hitch - target) < 1e-3
    assert np.linalg.norm(v_hitch - rate * np.array([-hitch[1], hitch[0], 0.0])) < 1e-4
    assert np.hypot(cg[0], cg[1]) < RADIUS_M - 0.2  # the CG's circle is a different one
    assert trim.cg_radius_m == pytest.approx(np.hypot(cg[0], cg[1]), abs=1e-3)
    assert trim.airspeed_m_s == pytest.approx(rate * trim.cg_radius_m, rel=1e-9)


def test_guidance_errors_are_the_hitchs(new_towplane):
    """Orbit mode: the cross-track error is the hitch's distance inside the commanded circle and
    the altitude error the hitch's height above the command, computed here from hitch_state();
    at the CG they would be off by the lever arm's 0.5 m radially and 0.7 m vertically."""
    tp = new_towplane()
    rate = AIRSPEED_M_S / RADIUS_M
    trim = tp.initialize_tow_point_orbit(RADIUS_M, rate, ALTITUDE_M, 0.0, baseline_tow_force(0.0))
    gains = design_gains()  # the baseline design (the session's disk cache: designed once)
    ap = Autopilot(tp, gains=gains)
    commanded = RADIUS_M + 3.0
    ap.command_orbit(radius_m=commanded, airspeed_m_s=trim.airspeed_m_s, altitude_m=ALTITUDE_M - 2.0)
    ap.update(0.0)
    hitch, _ = tp.hitch_state()
    cg, _ = tp.cg_state()
    assert ap.cross_track_m == pytest.approx(commanded - np.hypot(hitch[0], hitch[1]), abs=1e-9)
    assert ap.altitude_error_m == pytest.approx(hitch[2] - (ALTITUDE_M - 2.0), abs=1e-9)
    assert abs(ap.cross_track_m - (commanded - np.hypot(cg[0], cg[1]))) > 0.3
    assert abs(ap.altitude_error_m - (cg[2] - (ALTITUDE_M - 2.0))) > 0.5
