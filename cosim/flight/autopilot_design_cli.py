"""``python -m cosim.flight.autopilot_design [--schedule]``: print the design report at the baseline."""

from __future__ import annotations

from cosim.flight.gain_schedule import schedule_table
from cosim.flight.point_design import design


def main(argv: list[str] | None = None) -> None:
    """Print the design report at the baseline (``python -m cosim.flight.autopilot_design [--schedule]``).

    ``--schedule`` also prints the margins of the baseline design over the transitions' airspeed
    range, with and without the dynamic-pressure schedule (:func:`schedule_table`).
    """
    import sys

    args = sys.argv[1:] if argv is None else argv
    gains, report = design()
    print(report.format())
    if "--schedule" in args:
        print()
        print(schedule_table(gains))
