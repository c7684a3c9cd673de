"""How a co-simulation run ended."""

from __future__ import annotations

from enum import StrEnum


class RunStatus(StrEnum):
    """The status of a run; every status but ``COMPLETED`` means that the run stopped early.

    The values are the strings written to ``summary.json`` and the ``--json`` output.
    """

    COMPLETED = "completed"
    SLACK = "slack"  # a link tension went negative: the cable would have to push
    NAN = "nan"  # a non-finite state or force
    GROUND = "ground"  # the towplane or the drogue at the ground
    STALL = "stall"  # angle of attack at C_L,max, or airspeed below the limit
    SATURATION = "saturation"  # the autopilot saturated for longer than its limit
    INTERRUPTED = "interrupted"  # stopped by the user (Ctrl-C); what was computed is kept
