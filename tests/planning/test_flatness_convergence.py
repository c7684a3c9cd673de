"""The flatness inverse converges as the step shrinks on transitions, down to Delta t = 0.02 s.

The paper's inverse got worse as its step shrank: noise up to the Nyquist frequency grew
geometrically up the cable once pi/dt passed the links' cut-off omega_c = 2 sqrt(tau/(m l))
(docs/architecture.md section 5). The project's inverse differentiates whole histories spectrally and keeps
only content below 0.7 omega_c of each link, so its plan must settle as the step halves, and its
figure of merit, the replay error (the plan's towplane path flown through the forward cable model,
at the plan's own step), must not grow.

Three 20 m -> 10 m transitions between the relative equilibria at 35 m/s (the drogue's radius,
rate and altitude blended together), with more and more content near the cut-offs:

- the band-limited transition of ``fig8_band_limited_transition.toml``: C-infinity exp blend over
  200 s (README: replays to 6e-6 m);
- the same blend over 131.5 s, the planner's fastest transition within every limit, at 1.1x
  (``fig8_fastest_transition.toml``; README: replays to 0.9 mm);
- the paper's C^1 1 - cos blend over 100 s, whose request has content at every frequency: it is
  band-limited at the drogue link's cut-off and reported (README: replays only to 0.52 m).

Each runs at Delta t = 0.16, 0.08, 0.04 and 0.02 s (COSIM_LONG=1 adds 0.01 s), with 30 s of steady
orbit before and after the blend. Bounds on README figures are within 2x of them; the convergence
criteria have no absolute slack.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from cosim.physics.cable import CableModel, CableParameters, DrogueParameters
from cosim.planning.flatness import FlatnessTrajectory, invert
from cosim.planning.paths import CosineBlend, ExpBlend, equilibrium_transition
from cosim.planning.replay import ReplayReport, replay

pytestmark = pytest.mark.slow

STEPS = [0.16, 0.08, 0.04, 0.02]
#: The finer step of the long form (COSIM_LONG=1: the ``long_run`` fixture of tests/conftest.py).
LONG_STEPS = [*STEPS, 0.01]
#: Steady orbit before and after the blend in the compared window [s].
MARGIN_S = 30.0
#: Times at which the plans of every step are compared: every sample of the coarsest grid.
COMMON_DT = STEPS[0]


@dataclass
class Study:
    steps: list[float]
    plans: list[FlatnessTrajectory]
    replays: list[ReplayReport]

    def _paths(self) -> list[np.ndarray]:
        common = self.plans[0].time_s
        pairs = zip(self.plans, self.steps, strict=True)
        return [p.tow_position_m[np.round(common / dt).astype(int)] for p, dt in pairs]

    def towplane_changes_m(self) -> list[float]:
        """Largest towplane-path change between successive halvings, at the coarsest step's times."""
        paths = self._paths()
        return [float(np.max(np.linalg.norm(b - a, axis=1))) for a, b in zip(paths, paths[1:], strict=False)]

    def towplane_departures_m(self) -> list[float]:
        """Largest towplane-path difference of every step from the finest one."""
        paths = self._paths()
        return [float(np.max(np.linalg.norm(p - paths[-1], axis=1))) for p in paths[:-1]]

    @property
    def replay_errors_m(self) -> list[float]:
        assert all(r.status == "ok" for r in self.replays), [r.status for r in self.replays]
        return [r.error_max_m for r in self.replays]


def _study(blend, duration_s: float, steps: list[float] = STEPS, **inverse_options) -> Study:
    model = CableModel(CableParameters(links=20, lumping="paper"), DrogueParameters())
    margin = MARGIN_S + 0.5 * (-(2 * MARGIN_S + duration_s) % COMMON_DT)  # window: whole coarse steps
    path = equilibrium_transition(model, 35.0, 20.0, 10.0, margin, duration_s, blend)
    window = 2 * margin + duration_s
    plans, replays = [], []
    for dt in steps:
        plan = invert(path, model, (0.0, window, dt), **inverse_options)
        assert plan.time_s[-1] == pytest.approx(window) and plan.dt_s == pytest.approx(dt)
        plans.append(plan)
        replays.append(replay(plan, model, output_every=int(round(COMMON_DT / dt))))  # same times
    return Study(list(steps), plans, replays)


@pytest.fixture(scope="module")
def band_limited(long_run) -> Study:
    return _study(ExpBlend(), 200.0, LONG_STEPS if long_run else STEPS)


@pytest.fixture(scope="module")
def fastest(long_run) -> Study:
    return _study(ExpBlend(), 131.5, LONG_STEPS if long_run else STEPS)


@pytest.fixture(scope="module")
def paper_cosine(long_run) -> Study:
    return _study(CosineBlend(), 100.0, LONG_STEPS if long_run else STEPS)


def test_band_limited_transition_plan_settles_as_the_step_halves(band_limited):
    assert all(p.feasibility.feasible for p in band_limited.plans)
    departures = band_limited.towplane_departures_m()
    # Measured against the 0.02 s plan: 1.4e-7, 9.1e-8, 7.3e-9 m at 0.16, 0.08, 0.04 s. Each step
    # is closer than the coarser one, and all are within 1e-6 m: 1.2e-8 m at the drogue through the
    # cable's 85x leverage, a five-hundredth of the replay error. An inverse that depended on the
    # step (causal differences, a filter tied to the Nyquist frequency) would be metres off.
    assert all(b < a for a, b in zip(departures, departures[1:], strict=False)), departures
    assert max(departures) <= 1e-6, departures


def test_band_limited_transition_replay_error_does_not_grow_as_the_step_halves(band_limited):
    errors = band_limited.replay_errors_m
    # Measured 1.1051e-5, 1.1051e-5, 6.87e-6, 6.63e-6 m (0.16 ... 0.02 s). Where two steps give
    # the same largest error to four digits (0.16 and 0.08 s: +5e-5 relative), it is set by what
    # the step does not change (the low-pass); that is the only allowance, 1e-3 relative.
    assert all(fine <= coarse * (1 + 1e-3) for coarse, fine in zip(errors, errors[1:], strict=False)), errors
    assert errors[-1] < 0.7 * errors[0]
    assert errors[-1] <= 1.2e-5  # README: 6e-6 m


def test_fastest_transition_replays_within_2x_of_its_figure_at_every_step(fastest):
    # A blend this fast carries content close to the lower links' cut-offs: the low-pass at
    # 0.7 omega_c removes some of it (the replay error is that loss: 1.05 mm at every step), and
    # content let through above the cut-off would be amplified up the cable (at 1.5 omega_c: 6 mm).
    assert all(p.feasibility.feasible for p in fastest.plans)
    errors = fastest.replay_errors_m
    assert max(errors) <= 1.8e-3, errors  # README: 0.9 mm
    # Converged: successive halvings change it by at most 1 % (measured +0.02 %, +0.4 %, +0.02 %:
    # the low-pass frequency is set from a percentile of the sampled tension, which moves with the
    # sampling).
    assert all(abs(b - a) <= 0.01 * a for a, b in zip(errors, errors[1:], strict=False)), errors


def test_paper_cosine_transition_is_band_limited_and_its_plan_converges(paper_cosine):
    for plan in paper_cosine.plans:
        kinds = {v.kind for v in plan.feasibility.violations}
        assert "band_limit" in kinds  # the C^1 request cannot be followed as it is: reported
        assert "slack" not in kinds  # but its band-limited version keeps the cable taut
    errors = paper_cosine.replay_errors_m
    assert max(errors) <= 1.04, errors  # README: 0.52 m (measured 0.552 m here at every step)
    changes = paper_cosine.towplane_changes_m()
    # Measured 4.5e-3, 1.2e-3, 3.2e-4 m: each halving moves the towplane path about 4x less
    # (second order); asserted: at least 2x less.
    assert all(b <= a / 2 for a, b in zip(changes, changes[1:], strict=False)), changes


def report() -> None:
    """Print the figures the tests above assert (``python tests/planning/test_flatness_convergence.py``)."""
    for name, blend, duration in (
        ("band-limited exp, 200 s", ExpBlend(), 200.0),
        ("fastest exp, 131.5 s", ExpBlend(), 131.5),
        ("paper's 1 - cos, 100 s", CosineBlend(), 100.0),
    ):
        study = _study(blend, duration)
        print(f"{name}: steps {study.steps} s")
        print("  replay error [m]:", ", ".join(f"{e:.5g}" for e in study.replay_errors_m))
        print("  towplane change per halving [m]:", ", ".join(f"{c:.2g}" for c in study.towplane_changes_m()))
        print("  towplane off the finest [m]:", ", ".join(f"{c:.2g}" for c in study.towplane_departures_m()))
        permissive = _study(blend, duration, [0.04], cutoff_fraction=1.5)
        kinds = sorted({v.kind for v in permissive.plans[0].feasibility.violations})
        error = permissive.replay_errors_m[0]
        print(f"  low-pass at 1.5 omega_c, 0.04 s: replay {error:.4g} m, violations {kinds}")


if __name__ == "__main__":
    report()
