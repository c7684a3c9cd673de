"""A periodic towplane path in wind, started settled, as a run plan (plain and optimised orbits).

The JSBSim towplane is trimmed on the path's first turn *through the air* and flies the path,
whatever its timing, in the autopilot's path mode; the prescribed host moves the tow point along
the path. The coupling compensates the tow force's one-frame lag, as every run does. The
report says how settled the run is and compares the flown drogue with the prescribed-motion
prediction.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from cosim.coupling.drogue_feedback import DrogueFeedback, FeedbackConfig, ShiftedMotion
from cosim.coupling.hosts import TrajectoryHost
from cosim.coupling.metrics import PathTracking, mean_offsets, path_tracking, revolution_drift
from cosim.coupling.path_run import PathPlan
from cosim.coupling.run_plan import DesignFallback, StartState, turn_from_curvature
from cosim.coupling.runlog import RunLog
from cosim.flight.design_point import OperatingPoint
from cosim.physics.atmosphere import WindField
from cosim.planning.drogue_target import TargetPlacement, place_on_target
from cosim.planning.engine_limits import engine_limits
from cosim.planning.limits import Limits, LimitsReport, check_limits
from cosim.planning.periodic_plan import PeriodicPlan, periodic_sample
from cosim.planning.periodic_state import PeriodicState
from cosim.planning.planned_path import PlannedPath

if TYPE_CHECKING:
    from cosim.coupling.settings import FlightSetup
    from cosim.flight.autopilot import Autopilot
    from cosim.flight.trim import TowPointTrim

__all__ = ["PeriodicRun"]


@dataclass
class PeriodicRun(PeriodicPlan):
    """A :class:`cosim.planning.periodic_plan.PeriodicPlan` flown as a :class:`RunPlan`."""

    #: The coupling's own force-lag compensation (None). It used to be switched off here: the plain
    #: extrapolation 2 F_k - F_(k-1) grew a three-frame tension oscillation into a slack cable within
    #: 1-30 s in the settled wind states, the added-mass instability that the compensation now
    #: avoids (cosim.coupling.frame_kernel.compensated_force; scripts/force_lag_added_mass.py).
    force_lag: ClassVar[str | None] = None
    #: How the orbit's radius was chosen (``[towplane] orbit = "tightest"``), for the summary.
    choice: dict[str, object] | None = None
    #: Where the path was placed for ``[drogue] target_m`` (None: no target).
    target: TargetPlacement | None = None
    #: ``[control] drogue_feedback``: the controller that moves the path in flight (None: open loop).
    feedback: DrogueFeedback | None = None

    @classmethod
    def of(cls, plan: PeriodicPlan) -> PeriodicRun:
        """The run plan of a periodic plan (the same fields)."""
        return cls(**{f.name: getattr(plan, f.name) for f in dataclasses.fields(PeriodicPlan)})

    def on_target(self, target_m: tuple[float, float], setup: FlightSetup) -> PeriodicRun:
        """The path moved so that the drogue's predicted revolution mean is over `target_m`.

        :func:`cosim.planning.drogue_target.place_on_target`, in the set-up's (the planner's) wind.
        """
        placed, facts = place_on_target(self, target_m, setup.cable_model)
        return replace(placed, target=facts)

    def with_feedback(self, config: FeedbackConfig, note=None) -> PeriodicRun:
        """The plan with a drogue feedback on its target (:mod:`cosim.coupling.drogue_feedback`).

        Both hosts fly the path moved by the controller's :class:`PathOffset`.
        """
        if self.target is None or self.switch_s is not None:
            raise ValueError("the drogue feedback needs a target and one periodic path (no switch)")
        return replace(self, feedback=DrogueFeedback(self.target.target_m, self.period_s, config, note))

    @property
    def figures(self) -> tuple[str, ...]:
        """The drogue's height against its position (Fig. 4), and the switch (Fig. 6) if switched."""
        return ("drogue_height", "switch") if self.switch_s is not None else ("drogue_height",)

    def path_plan(self, setup: FlightSetup) -> PathPlan:
        """The path as the tow-point path the autopilot follows."""
        return PathPlan(self.reference_path(setup), self.direction, self.source)

    def start_state(self, setup: FlightSetup) -> StartState:
        """The start of the path, its turn measured in the air.

        The towplane is trimmed in a steady turn through the air (its airspeed the turn rate times
        the radius) with its ground track along the tangent of that circle. So the circle's tangent
        is the path's ground track, and its rate and radius are those of the tow point's
        *air-relative* velocity v - w (in a wind that varies with height only, the ground and the
        air-relative acceleration of a level path are the same). The trimmed ground velocity is
        then the path's, whatever the wind's angle to the track, and the autopilot is designed at
        the tow point's airspeed.
        """
        start = self.path_plan(setup).initial_state()
        p, v, a = start.tow_position_m, start.tow_velocity_m_s, start.tow_acceleration_m_s2
        wind = np.asarray(setup.environment.wind.velocity(float(p[2])), float)
        rate, _, radius = turn_from_curvature(p, v - wind, a, self.direction)
        track = np.array([v[0], v[1]]) / float(np.hypot(v[0], v[1]))
        left = np.array([-track[1], track[0]])
        center = p[:2] + math.copysign(radius, rate) * left
        return replace(start, center_m=(float(center[0]), float(center[1])), turn_rate_rad_s=rate,
                       wind_m_s=wind, design_fallbacks=self.design_fallbacks(setup))  # fmt: skip

    def design_fallbacks(self, setup: FlightSetup) -> tuple[DesignFallback, ...]:
        """Where the autopilot is designed if the start's design is refused, in turn.

        The path's mean orbit (:meth:`mean_operating_point`); for an optimised orbit flown from
        the start, then the mean orbit of the plain orbit the optimiser started from, whose
        periodic state it kept. The optimum's start and mean can bank and pull harder than the
        plain orbit does, and be refused where the plain orbit's is not. (A run switched on
        part-way starts on the plain orbit already.)
        """
        wind = setup.environment.wind
        points = [DesignFallback("the path's mean orbit", self.mean_operating_point(setup))]
        if self.wind_orbit is not None and self.switch_s is None:  # a switched run starts on the plain orbit
            start = self.wind_orbit.start_state
            points.append(DesignFallback(
                "the optimiser's plain start orbit", mean_orbit_point(start, self.direction, wind)
            ))  # fmt: skip
        return tuple(points)

    def mean_operating_point(self, setup: FlightSetup) -> OperatingPoint:
        """The path's mean orbit: the autopilot's design point if the start's design is refused.

        A level orbit at the mean airspeed V over one period of the periodic state, with the radius
        V T / (2 pi) at which that airspeed turns once per period T (the air-relative heading turns
        once per period, as the ground track does), at the mean altitude, pulled by the mean tow
        force in the axes of the path (aft along the air velocity, inward, down). For an orbit's
        relative equilibrium in calm air it is that orbit's own operating point.
        """
        return mean_orbit_point(self.state, self.direction, setup.environment.wind)

    def reference_path(self, setup: FlightSetup) -> PlannedPath:
        """The path over the set-up's duration (:meth:`PeriodicPlan.planned_path`)."""
        sim = setup.simulation
        path = self.planned_path(sim.duration_s, sim.plan_dt_s)
        if self.feedback is None or not self.feedback.offset.steps:
            return path
        # the path as the feedback moved it in flight: no longer periodic, over the whole run
        t = np.arange(0.0, sim.duration_s + self.period_s, sim.plan_dt_s)
        (p, v, a), (d, dv, da) = self.motion(t), self.feedback.offset.arrays(t)
        force = periodic_sample(self.state, t, "tow_force_N")
        return replace(
            path, time_s=t, tow_position_m=p + d, tow_velocity_m_s=v + dv, tow_acceleration_m_s2=a + da,
            force_on_towplane_N=force, drogue_m=periodic_sample(self.state, t, "drogue_m") + d,
            top_tension_N=np.linalg.norm(force, axis=1), period_s=None,
        )  # fmt: skip

    def prescribed_host(self, setup: FlightSetup, start: StartState) -> TrajectoryHost:
        """The tow point moved exactly along the path (as the feedback moves it, if any)."""
        motion = self.motion if self.feedback is None else ShiftedMotion(self.motion, self.feedback.offset)
        return TrajectoryHost(motion, setup.simulation.dt_s, time_s=0.0, wind=setup.environment.wind)

    def command_autopilot(
        self, autopilot: Autopilot, setup: FlightSetup, start: StartState, trim: TowPointTrim
    ) -> None:
        """The path mode, whatever the path's timing (moved by the feedback, if any)."""
        self.path_plan(setup).command_autopilot(autopilot, setup, start, trim)
        if self.feedback is not None:
            autopilot.set_path_offset(self.feedback.offset.at)

    def limits_report(self, setup: FlightSetup, limits: Limits | None = None) -> LimitsReport:
        """The limits along one period of the path flown from t = 0 (periodic tow force).

        `limits` default: the set-up's, with the engine's whole range (:func:`engine_limits`).
        """
        state = self.state
        p, v, a = state.orbit(state.time_s)
        model = setup.cable_model()
        limits = limits or engine_limits(setup.limits, aircraft=setup.aircraft)
        return check_limits(
            state.time_s, p, v, a, state.tow_force_N, limits=limits,
            wind=model.wind, atmosphere=model.atmosphere, gravity=model.gravity, periodic=True,
            aircraft=setup.aircraft,
        )  # fmt: skip

    @property
    def what(self) -> str:
        """The path in a few words (for the limits line)."""
        return f"the towplane orbit ({self.geometry.radius_m:.1f} m at {self.airspeed_m_s:.1f} m/s)"

    def tracking(self, log: RunLog, setup: FlightSetup) -> PathTracking:
        """The tow point and the drogue against the path."""
        return path_tracking(log, self.reference_path(setup))

    def report(self, log: RunLog, metrics: Mapping[str, object], setup: FlightSetup) -> dict[str, object]:
        """The wind-run facts of ``summary.json``: how settled the run is, and flown against predicted.

        ``settled``: the drogue's mean position per revolution of the path's period from t = 0 (up
        to the switch, if any) and its drift per revolution. ``flown_vs_prediction``: the drogue's
        excursion over the metrics window (the last whole revolutions) against the periodic state
        of the path flown there (prescribed motion). ``switch``: a Figure 6 run's excursion before
        and after the optimised orbit is switched on.
        """
        settled = revolution_drift(log, self.period_s, end_s=self.switch_s)
        out: dict[str, object] = {
            "path": {
                "source": self.source,
                "timing": self.timing,
                "period_s": self.period_s,
                "direction": "ccw" if self.direction > 0 else "cw",
            },
            "settled": {
                "note": "the cable starts in the periodic steady state of the commanded path (prescribed "
                "motion); the drift is the change of the drogue's mean position from one revolution to "
                "the next, and the metrics are taken over the last whole revolutions (window_s)",
                **settled,
                "settled": bool(settled["drift_m"]) and max(settled["drift_m"]) < 1.0,
            },
            "prediction": self.prediction(),
            "drogue_mean_position": mean_offsets(
                settled["drogue_mean_m"][-1] if settled["drogue_mean_m"] else [math.nan] * 3,
                self.geometry.center_m, setup.environment.wind,
            ),
        }
        flown = float(metrics.get("drogue_altitude_excursion_m", math.nan))
        orbit = self.wind_orbit
        predicted = orbit.excursion_m if orbit is not None else self.state.drogue_excursion_m
        out["flown_vs_prediction"] = {
            "drogue_excursion_flown_m": flown,
            "drogue_excursion_predicted_m": predicted,
            "relative_difference": flown / predicted - 1.0 if predicted else math.nan,
        }
        if self.choice is not None:
            out["orbit_choice"] = self.choice
        if self.feedback is not None:
            out["drogue_feedback"] = self.feedback.report()
        if orbit is not None:
            facts = orbit.to_dict()
            out["wind_orbit"] = {k: v for k, v in facts.items() if k not in ("orbit", "periodic_state")}
        if self.switch_s is not None and orbit is not None:
            before = settled["drogue_excursion_m"]
            out["switch"] = {
                "switch_s": self.switch_s,
                "plain_excursion_flown_m": float(np.mean(before)) if before else math.nan,
                "plain_excursion_predicted_m": orbit.start_excursion_m,
                "optimised_excursion_flown_m": flown,
                "optimised_excursion_predicted_m": predicted,
                "reduction_flown": 1.0 - flown / float(np.mean(before)) if before else math.nan,
                "reduction_predicted": orbit.reduction,
            }
        return out

    def summary_text(self, payload: Mapping[str, object]) -> str:
        """The path, the tow point against it, how settled, and flown against predicted."""
        s, f = payload["settled"], payload["flown_vs_prediction"]
        tow = payload["tracking"]["tow_point"]
        return (
            f"  towplane path       {payload['path']['source']}; host {payload['host']}\n"
            f"  tow point vs plan   rms {tow['rms_m']:.2f} m, max {tow['max_m']:.2f} m\n"
            f"  settled             the drogue's mean position drifts {s['first_drift_m']:.3f} m in the "
            f"first revolution, at most {s['max_drift_m']:.3f} m per revolution\n"
            f"  flown vs predicted  drogue excursion {f['drogue_excursion_flown_m']:.1f} m flown, "
            f"{f['drogue_excursion_predicted_m']:.1f} m predicted (prescribed motion)"
        )


def mean_orbit_point(state: PeriodicState, direction: int, wind: WindField) -> OperatingPoint:
    """The mean orbit of a periodic state in `wind` (:meth:`PeriodicRun.mean_operating_point`).

    A level orbit at the mean airspeed V over one period T of the state's path (``orbit.period_s``),
    with the radius V T / (2 pi), at the mean altitude, pulled by the mean tow force in the axes
    of the path (aft along the air velocity, inward for the turn's `direction`, down).
    """
    p, v, _ = state.orbit(state.time_s)
    force = np.asarray(state.tow_force_N, float)
    v_air = v - wind.velocity(p[:, 2])
    forward = v_air[:, :2] / np.linalg.norm(v_air[:, :2], axis=1)[:, None]
    inward = direction * np.column_stack([-forward[:, 1], forward[:, 0]])
    aft = float(np.mean(-np.sum(force[:, :2] * forward, axis=1)))
    side = float(np.mean(np.sum(force[:, :2] * inward, axis=1)))
    down = float(np.mean(-force[:, 2]))
    tension = math.sqrt(aft * aft + side * side + down * down)
    airspeed = float(np.mean(np.linalg.norm(v_air, axis=1)))
    return OperatingPoint(
        radius_m=airspeed * state.orbit.period_s / (2.0 * math.pi), airspeed_m_s=airspeed,
        altitude_m=float(np.mean(p[:, 2])), tow_tension_N=tension,
        tow_depression_rad=math.asin(down / tension), tow_inward_rad=math.atan2(side, aft),
    )  # fmt: skip
