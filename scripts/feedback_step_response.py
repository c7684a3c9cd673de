"""The plant of the drogue feedback: the drogue's revolution mean after a step of the path's centre.

The plain orbit of ``scenarios/wind_target_feedback.toml`` in the wind it was planned for (the
forecast right, no feedback) is flown by the prescribed host (the tow point exactly on the path)
from its periodic state, with the path's centre moved by ``--step-m`` east at t = 0, blended in
over one revolution by the feedback's own quintic blend (:class:`PathOffset`). The drogue's true
mean over each revolution, less the unmoved prediction, divided by the step, is the plant's step
response from the centre to the drogue's revolution mean (docs/drogue_target.md section 5): its
final value is the plant's gain (the translation argument says 1), its rise the cable's lag.

    python scripts/feedback_step_response.py            # about 2 minutes (400 s of flight)

Prints one line per revolution and the 63 % and 90 % times, the overshoot and the final value.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import replace

import numpy as np

from cosim.app.run_job import choose_plan
from cosim.app.scenario import load_scenario
from cosim.coupling.build import fly
from cosim.coupling.drogue_feedback import FeedbackConfig
from cosim.coupling.metrics import revolution_drift


def main() -> None:
    """Fly the step and print its response."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--step-m", type=float, default=50.0)
    parser.add_argument("--duration-s", type=float, default=400.0)
    parser.add_argument("--links", type=int, default=20)
    parser.add_argument("--set", action="append", default=[], metavar="TABLE.KEY=VALUE",
                        help="another scenario override (e.g. cable.length_m=1000)")
    args = parser.parse_args()
    paper = [f"{table}.{key}" for table in ("environment.wind", "planning.wind") for key in (
        "table_east_m_s=[1.52, 5.01, 8.0]", "table_north_m_s=[0.0, 0.0, 0.0]", "scale=1.0")]  # fmt: skip
    scenario = load_scenario("wind_target_feedback", [
        *paper, f"cable.links={args.links}", f"simulation.duration_s={args.duration_s}",
        "control.drogue_feedback=false", *args.set,
    ])  # fmt: skip
    plan = choose_plan(scenario)
    # a controller that never corrects (gain 0) carries the one step of the centre
    plan = plan.with_feedback(FeedbackConfig(noise_m=0.0, gain=1e-12))
    plan.feedback.offset.add(0.0, (args.step_m, 0.0))
    setup = replace(scenario.setup, feedback=None)
    result = fly(plan, setup, host="prescribed")
    T = plan.period_s
    means = np.array(revolution_drift(result.log, T)["drogue_mean_m"])
    before = plan.target.predicted_mean_m
    response = (means[:, 0] - before[0]) / args.step_m
    cross = (means[:, 1] - before[1]) / args.step_m
    print(f"period {T:.2f} s; step {args.step_m:g} m east at t = 0, blended over one period")
    for k, (r, c) in enumerate(zip(response, cross, strict=True)):
        t = (k + 0.5) * T
        print(f"  revolution {k + 1:2d} (mean at t = {t:6.1f} s): along {r:7.4f}, across {c:7.4f}")

    def first(level: float) -> float:
        above = np.nonzero(response >= level)[0]
        return (above[0] + 0.5) * T if above.size else math.nan

    print(f"63 % at {first(0.63):.0f} s, 90 % at {first(0.9):.0f} s (revolution mid-times); overshoot "
          f"{max(0.0, response.max() - 1.0) * 100:.1f} %; final {response[-1]:.4f} (across {cross[-1]:.4f}); "
          f"wall {result.wall_time_s:.0f} s")  # fmt: skip


if __name__ == "__main__":
    main()
