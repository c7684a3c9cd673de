"""``[drogue] target_m`` (issue 22 item 3): the drogue's revolution mean put over a ground target.

The planner moves the periodic towplane path by the target less the drogue's predicted mean.
That is right only because a wind that depends on altitude alone leaves the cable's equations
unchanged under a horizontal translation; the test checks it against an independent solve: the
periodic steady state of the moved path found from scratch (the cable hanging straight down, six
periods of spin-up, Newton on X(T) = X0), which knows nothing of the shift, must hold its drogue's
revolution mean over the target. Then short prescribed-motion flights (the tow point moved exactly
along the plan): in wind the flown revolution means, in calm air the drogue's circle, on the target.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cosim.app import cli
from cosim.app.metrics_table import metric_value
from cosim.app.run_job import choose_plan
from cosim.app.scenario import load_scenario
from cosim.planning.periodic_state import periodic_steady_state

TARGET = (30.0, 40.0)


@pytest.fixture(scope="module")
def placed():
    """The shipped target scenario's plan (10 links, for speed) and its scenario."""
    scenario = load_scenario("wind_target_orbit", ["cable.links=10"])
    return scenario, choose_plan(scenario)


def test_the_moved_path_holds_the_drogue_over_the_target_by_an_independent_periodic_solve(placed):
    scenario, plan = placed
    facts = plan.target
    # the unmoved orbit's drogue hangs far downwind (about 880 m): a wrong shift cannot pass
    assert math.hypot(*(facts.unshifted_mean_m[:2] - np.array(TARGET))) > 800.0
    state = periodic_steady_state(
        scenario.setup.cable_model(), plan.state.orbit, steps_per_period=plan.state.time_s.size, initial=None
    )
    assert state.converged
    mean = state.drogue_mean_m
    assert math.hypot(mean[0] - TARGET[0], mean[1] - TARGET[1]) < 0.05
    # the planner's own prediction (a forward period of the moved state) agrees with the solve
    assert np.allclose(plan.state.drogue_mean_m, mean, atol=0.05)
    assert plan.state.periodicity_error_m < 1e-3
    # and the shape of the motion is unchanged by the move: the same excursion, the same tension
    assert state.drogue_excursion_m == pytest.approx(plan.state.drogue_excursion_m, abs=0.05)
    assert state.min_tension_N == pytest.approx(plan.state.min_tension_N, rel=1e-4)


def _run(args: list[str], tmp_path, capsys) -> dict:
    args = ["run", *args, "--set", "simulation.host=prescribed", "-o", str(tmp_path / "out"), "--json"]
    code = cli.main(args)
    out = capsys.readouterr().out
    assert code == 0, out
    return json.loads(out)


def test_flown_revolution_means_on_the_target_in_wind(tmp_path, capsys):
    payload = _run(["wind_target_orbit", "--set", "cable.links=10", "--set", "simulation.duration_s=70"],
                   tmp_path, capsys)  # fmt: skip
    target = payload["drogue_target"]
    assert target["target_m"] == list(TARGET)
    assert len(target["flown_means_m"]) == 2  # two whole 32.7 s revolutions in 70 s
    for mean in target["flown_means_m"]:
        assert math.hypot(mean[0] - TARGET[0], mean[1] - TARGET[1]) < 0.1
    assert metric_value(payload, "target_flown_to_target_m", "run") < 0.1
    assert metric_value(payload, "target_predicted_to_target_m", "run") < 0.01
    # the RMS after the first revolution: here the second revolution's distance, computed again
    second = math.hypot(target["flown_means_m"][1][0] - TARGET[0], target["flown_means_m"][1][1] - TARGET[1])
    assert metric_value(payload, "target_flown_to_target_rms_m", "run") == pytest.approx(second, rel=1e-12)
    # the towplane orbit is where the drogue's offset puts it: about 880 m upwind of the target
    assert payload["towplane_center_m"][0] == pytest.approx(TARGET[0] - 880.0, abs=15.0)
    assert (tmp_path / "out" / "drogue_target.png").is_file()


def test_calm_drogue_circle_is_centred_on_the_target(tmp_path, capsys):
    target = ["--set", "drogue.target_m=[-120.0, 75.0]"]
    payload = _run(["paper_circle", *target, "--set", "simulation.duration_s=70"], tmp_path, capsys)
    # the circle fitted to the flown drogue, and its revolution means, are centred on the target
    assert payload["drogue_center_m"] == pytest.approx([-120.0, 75.0], abs=0.05)
    assert payload["drogue_target"]["flown_to_target_m"] < 0.05
    assert payload["orbit"]["center_m"] == [-120.0, 75.0]
