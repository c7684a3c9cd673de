"""`cosim run` of a flatness-planned transition: the flown tow point and drogue against the plan.

The tolerances are those of issue 9 (calm air, JSBSim host): the tow point within 0.5 m RMS and
2 m at most of its plan over the whole flight, the drogue within 1 m of its planned path
throughout. CI flies a short form of the band-limited transition (40 s on the 20 m orbit, the
200 s exp blend, 60 s on the 10 m orbit; COSIM_LONG=1 flies the shipped scenario whole) and the
fastest transition whole (500 s of flight, about 40 s).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from cosim.app.cli import main
from cosim.app.run_job import run_scenario
from cosim.app.scenario import load_scenario
from cosim.coupling.metrics import path_tracking

# The 20 m -> 10 m equilibrium transition, shortened: 40 s of the 20 m orbit, 200 s exp blend.
SHORT = ["path.start_s=40", "simulation.duration_s=300"]


def test_prescribed_flight_of_the_plan_reproduces_its_drogue():
    """The coupling loop moving the tow point exactly along the plan gives the plan's drogue.

    This is the replay check through the co-simulation loop (1/120 s steps, Hermite tow motion):
    the drogue must stay within 5 cm of the plan (docs/architecture.md section 5: centimetres at the drogue),
    and the tracking metric must see the tow point exactly on its plan.
    """
    scenario = load_scenario("scenarios/fig8_band_limited_transition.toml", SHORT)
    result, plan = run_scenario(scenario, host="prescribed")
    assert result.completed
    tracking = path_tracking(result.log, plan.path).summary()
    assert tracking["drogue"]["max_m"] < 0.05
    assert tracking["tow_point"]["max_m"] < 1e-6


def test_strict_run_of_an_infeasible_plan_exits_2(tmp_path: Path, capsys):
    code = main(["run", "scenarios/fig8_cosine_transition.toml", "--strict", "--quiet", "-o", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert err[-1].startswith("cosim: error: plan infeasible:")


def _fly(tmp_path: Path, capsys, scenario: str, overrides: list[str]) -> dict:
    args = [
        "run",
        scenario,
        *sum((["--set", s] for s in overrides), []),
        "-o",
        str(tmp_path),
        "--json",
        "--quiet",
    ]
    code = main(args)
    payload = json.loads(capsys.readouterr().out)
    assert code == 0, payload.get("message")
    assert payload["host"] == "jsbsim"
    return payload


@pytest.mark.jsbsim
@pytest.mark.slow
def test_closed_loop_tow_point_tracks_the_band_limited_transition(tmp_path: Path, capsys, long_run):
    """JSBSim + autopilot flying the plan: the tow point and the drogue on their plan throughout.

    Issue 9 asks 0.5 m RMS and 2 m at most at the tow point and 1 m at the drogue; README reports
    the whole flight (COSIM_LONG=1) at 0.109 m RMS, 0.253 m at most and 0.345 m at the drogue, and
    the short form here measures 0.14 m, 0.24 m and 0.34 m: asserted within 2x of both (issue 13),
    0.22 m RMS, 0.48 m at most, 0.68 m at the drogue. The drogue ends on the 10 m circle, the orbit
    of the plan's end (radius within 0.25 m: the final orbit is only 60 s old here).
    """
    overrides = [] if long_run else SHORT
    payload = _fly(tmp_path, capsys, "scenarios/fig8_band_limited_transition.toml", overrides)
    tow, drogue = payload["tracking"]["tow_point"], payload["tracking"]["drogue"]
    assert tow["rms_m"] < 0.22 and tow["max_m"] < 0.48, tow
    assert drogue["max_m"] < 0.68, drogue
    for part in ("along_track", "cross_track", "vertical"):
        assert tow[f"{part}_rms_m"] <= tow["rms_m"] + 1e-12
    assert payload["drogue_radius_m"] == pytest.approx(10.0, abs=0.25)
    assert payload["max_bank_deg"] <= 45.0
    # the plan flown is in the run folder, and the tracking figure
    for name in ("towplane_path.csv", "drogue_path.csv", "deviation.png", "top_view.png"):
        assert (tmp_path / name).stat().st_size > 500


@pytest.mark.jsbsim
@pytest.mark.slow
def test_planner_fastest_transition_is_planned_and_flown(tmp_path: Path, capsys):
    """cosim.planning.planner picks the fastest feasible duration; the plan is flown closed loop.

    The plan must be feasible at 1.1x the fastest duration, and the flight must end on the 10 m
    equilibrium: drogue radius within 0.25 m of 10 m and the drogue's mean altitude within 5 m of
    the equilibrium's 306.5 m (docs/architecture.md section 7). Tracking, issue 9's tolerances: the tow point
    within 0.5 m RMS and 2 m at most of its plan over the whole flight, the drogue within 1 m of
    its planned path throughout. This plan dives 92 m, accelerates from 35 to 51 m/s and back to
    31 m/s, with 6-9 s oscillations of the tow point's planned acceleration (the cable's link modes
    at the band limit). Measured: 0.38 m RMS, 1.69 m at most at the tow point (cross-track 1.56 m),
    0.84 m at the drogue (before the thrust's lags were modelled and the roll and guidance loops
    made faster: 0.65 m, 3.11 m and 2.04 m); issue 9's tolerances are within 2x of those figures
    (issue 13). The drogue ends on 9.9982 m (README), asserted within 2x of its 1.8 mm from the
    10 m circle. The whole flight (500 s, about 40 s of planning and flying) runs by default.
    """
    payload = _fly(tmp_path, capsys, "scenarios/fig8_fastest_transition.toml", [])
    assert payload["plan"]["status"] == "feasible"
    assert payload["drogue_radius_m"] == pytest.approx(10.0, abs=0.0036)
    assert payload["drogue_mean_altitude_m"] == pytest.approx(306.5, abs=5.0)
    tow, drogue = payload["tracking"]["tow_point"], payload["tracking"]["drogue"]
    assert tow["rms_m"] < 0.5 and tow["max_m"] < 2.0, tow
    assert drogue["max_m"] < 1.0, drogue
    for part in ("along_track", "cross_track", "vertical"):
        assert tow[f"{part}_max_m"] <= tow["max_m"] + 1e-12


def test_plan_reports_the_planner_duration(tmp_path: Path, capsys):
    code = main(["plan", "scenarios/fig8_fastest_transition.toml", "-o", str(tmp_path), "--json"])
    payload = json.loads(capsys.readouterr().out)
    assert code == 0
    planner = payload["planner"]
    # the duration flown is the margin times the fastest, and a slightly faster one was infeasible
    assert planner["flown_duration_s"] == pytest.approx(1.1 * planner["fastest_duration_s"])
    assert planner["infeasible_faster_duration_s"] < planner["fastest_duration_s"]
    assert planner["faster_violates"]
    assert payload["status"] == "feasible"
    assert payload["path"]["duration_s"] == pytest.approx(planner["flown_duration_s"])
