"""The autopilot's design: python-control loop shaping on the towplane's linear model, and its margins.

The design point is the operating point the autopilot flies
(:class:`cosim.flight.design_point.OperatingPoint`): the tow point's level orbit and the cable's
pull there, magnitude *and* direction (the baseline cable leaves the hitch 49.5 degrees below the
horizontal, its horizontal part 46.5 degrees inward of straight aft).
:func:`cosim.flight.design_point.linearize_design_point` trims a private towplane with its tow
hitch on that orbit, measures the feed-forward's aircraft model by a few more trims and
linearizes it.

The gains (:class:`cosim.flight.gains.LoopGains`, with the feed-forward's aircraft model
:class:`cosim.flight.gains.AircraftModel`) come from :func:`design_gains`, loop by loop (yaw, roll,
pitch, altitude, speed, guidance, along-track). The guidance and altitude loops see the *hitch's*
errors: the design model adds the lever arm from the CG to the hitch (its offset turns with the
Euler angles, so a pitch-up first drops the hitch, and a turn-in first swings it out). Every PD/PID
pair is solved exactly for a crossover frequency and a phase margin at that frequency (the loop
transfer is linear in the two gains; the block's feed-forward on measured signals is part of it).
The first pass designs each loop with the loops before it closed and the ones after it open; further
passes re-solve every loop with *all* the others closed, until the gains settle, so that the margins
the targets ask for are the margins of the closed-loop system. :func:`analyze` then breaks each loop
in turn with all the others closed and reports gain and phase margins (the smallest phase margin
over all gain crossovers), crossover and closed-loop bandwidth (:class:`DesignReport`; ``python -m
cosim.flight.autopilot_design`` prints it, ``--schedule`` also the margins over the transitions'
airspeeds). The controls act one JSBSim frame late and are held over a frame: the analysis includes
a 1.5-frame delay (second-order Pade) on every input. The run-time law is
:class:`cosim.flight.autopilot.Autopilot`.

:func:`design` (trim, linearize, design, analyze) is a pure function of its arguments, the
aircraft and the operating point, so that it can be cached.

Modules: the design plant (:mod:`cosim.flight.design_plant`), the loop algebra in python-control
(:mod:`cosim.flight.loop_algebra`), the loop shaping (:mod:`cosim.flight.loop_shaping`), the
margins report (:mod:`cosim.flight.margins`), the gain schedule's check
(:mod:`cosim.flight.gain_schedule`) and the command line (:mod:`cosim.flight.autopilot_design_cli`);
the design at an operating point (:mod:`cosim.flight.point_design`, :func:`design`); this module
re-exports their public names.
"""

from __future__ import annotations

from cosim.flight.autopilot_design_cli import main
from cosim.flight.design_plant import DEFAULT_RADIUS_M, DesignPlant, design_plant
from cosim.flight.design_point import BASELINE, DesignPoint, OperatingPoint
from cosim.flight.gain_schedule import (
    SCHEDULED_GAINS,
    TRANSITION_AIRSPEEDS_BANKS,
    off_design,
    schedule_table,
    scheduled,
    transition_points,
)
from cosim.flight.gains import AircraftModel, AutopilotTuning, LoopGains
from cosim.flight.loop_shaping import DesignTargets, aircraft_model, astuple_gains, design_gains
from cosim.flight.margins import DesignReport, LoopMargins, analyze, verdict
from cosim.flight.point_design import design, design_at

__all__ = [
    "BASELINE",
    "DEFAULT_RADIUS_M",
    "SCHEDULED_GAINS",
    "TRANSITION_AIRSPEEDS_BANKS",
    "AircraftModel",
    "AutopilotTuning",
    "DesignPlant",
    "DesignPoint",
    "DesignReport",
    "DesignTargets",
    "LoopGains",
    "LoopMargins",
    "OperatingPoint",
    "aircraft_model",
    "analyze",
    "astuple_gains",
    "design",
    "design_at",
    "design_gains",
    "design_plant",
    "main",
    "off_design",
    "schedule_table",
    "scheduled",
    "transition_points",
    "verdict",
]

if __name__ == "__main__":  # python -m cosim.flight.autopilot_design [--schedule]
    main()
