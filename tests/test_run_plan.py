"""`cosim run` of a flatness-planned transition: prescribed and closed-loop JSBSim flights."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from cosim.app.cli import main
from cosim.app.run_job import plan_comparison, run_scenario
from cosim.app.scenario import load_scenario

# The 20 m -> 10 m equilibrium transition, shortened: 40 s of the 20 m orbit, 200 s exp blend.
SHORT = ["path.start_s=40", "simulation.duration_s=300"]


def test_prescribed_flight_of_the_plan_reproduces_its_drogue():
    """The coupling loop moving the tow point exactly along the plan gives the plan's drogue.

    This is the replay check through the co-simulation loop (1/120 s steps, Hermite tow motion):
    the drogue must stay within 5 cm of the plan (DESIGN.md section 3: centimetres at the drogue).
    """
    scenario = load_scenario("scenarios/fig8_band_limited_transition.toml", SHORT)
    result, plan = run_scenario(scenario, host="prescribed")
    assert result.completed
    comparison = plan_comparison(result.log, plan)
    assert comparison["drogue_deviation_max_m"] < 0.05
    assert comparison["hitch_deviation_max_m"] < 1e-6


def test_strict_run_of_an_infeasible_plan_exits_2(capsys):
    code = main(["run", "scenarios/fig8_cosine_transition.toml", "--strict", "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert err[-1].startswith("cosim: error: plan infeasible:")


@pytest.mark.jsbsim
@pytest.mark.physics
def test_closed_loop_transition_ends_on_the_planned_orbit(tmp_path: Path, capsys):
    """JSBSim + autopilot flying the plan: the drogue ends on the 10 m circle of the plan.

    Tolerance: the drogue radius within 0.25 m of 10 m. The autopilot tracks the path to about
    2 m along track (docs/autopilot.md); with the ~85x leverage of the towplane over the drogue
    radius, a 2 m towplane error is 2-3 cm at the drogue once settled, but the final orbit is only
    ~60 s old here, so we allow 10x that.
    """
    code = main(
        [
            "run",
            "scenarios/fig8_band_limited_transition.toml",
            *sum((["--set", s] for s in SHORT), []),
            "-o",
            str(tmp_path),
            "--json",
            "--quiet",
        ]
    )
    payload = json.loads(capsys.readouterr().out)
    assert code == 0, payload.get("message")
    assert payload["host"] == "jsbsim"
    assert payload["drogue_radius_m"] == pytest.approx(10.0, abs=0.25)
    assert payload["closed_loop_vs_plan"]["drogue_deviation_final_m"] < 2.0
    assert payload["max_bank_deg"] <= 45.0


@pytest.mark.jsbsim
@pytest.mark.physics
def test_planner_fastest_transition_is_planned_and_flown(tmp_path: Path, capsys):
    """cosim.planning.planner picks the fastest feasible duration; the plan is flown closed loop.

    The plan must be feasible at 1.1x the fastest duration, and the flight must end on the 10 m
    equilibrium: drogue radius within 0.25 m of 10 m and the drogue's mean altitude within 5 m of
    the equilibrium's 306.5 m (DESIGN.md section 3). The altitude check catches an autopilot that
    loses height after the manoeuvre (the drogue then hangs 100 m low).
    """
    code = main(["run", "scenarios/fig8_fastest_transition.toml", "-o", str(tmp_path), "--json", "--quiet"])
    payload = json.loads(capsys.readouterr().out)
    assert code == 0, payload.get("message")
    assert payload["plan"]["status"] == "feasible"
    assert payload["drogue_radius_m"] == pytest.approx(10.0, abs=0.25)
    assert payload["drogue_mean_altitude_m"] == pytest.approx(306.5, abs=5.0)
    assert payload["closed_loop_vs_plan"]["drogue_deviation_final_m"] < 2.0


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
