"""What a plan was made for: the set-up recorded in ``plan.json`` and compared before it is flown.

``cosim plan`` writes :func:`setup_record` of its set-up into ``plan.json`` (key ``setup``):
every quantity the plan depends on, by its scenario key: the cable (its lumping included), the
drogue, the towplane, the altitude, atmosphere and wind, and the plan's step. ``cosim run --plan
DIR`` compares the record with its own set-up (:func:`check_setup_record`) and refuses a plan
made for anything else, naming the keys that differ. The record is built from the typed objects'
fields, so that a field added to them is recorded and compared without a change here.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping
from typing import Any

from cosim.coupling.settings import FlightSetup
from cosim.errors import InputError
from cosim.physics.storage import json_ready

__all__ = ["LUMPING", "check_setup_record", "setup_record"]

#: The cable's lumping (docs/architecture.md section 4: the paper's, the only one the model has).
LUMPING = "paper"


def setup_record(setup: FlightSetup) -> dict[str, Any]:
    """Every quantity a plan depends on, by scenario key (angles in degrees), as plain JSON data."""
    record: dict[str, Any] = {"cable.lumping": LUMPING}
    for table, value in (("cable", setup.cable), ("drogue", setup.drogue), ("towplane", setup.towplane)):
        record.update(_fields(table, value))
    env = setup.environment
    record["environment.altitude_m"] = env.altitude_m
    record.update(_fields("environment.atmosphere", env.atmosphere))
    record.update(_fields("environment.wind", env.wind))
    record["simulation.plan_dt_s"] = setup.simulation.plan_dt_s
    return json.loads(json.dumps(json_ready(record)))


def check_setup_record(stored: Any, setup: FlightSetup, where: str) -> None:
    """Refuse a plan whose recorded set-up differs from `setup`.

    Parameters
    ----------
    stored : any
        The ``setup`` object of a ``plan.json``.
    setup : FlightSetup
        The set-up the plan is to be flown with.
    where : str
        Names the plan in the message (``"--plan DIR"``).

    Raises
    ------
    InputError
        One line naming each key that differs, with the plan's value and this run's.
    """
    if not isinstance(stored, Mapping):
        raise InputError(
            f"{where}: plan.json does not record the set-up the plan was made for (key 'setup'); "
            "plan it again with this version's `cosim plan`"
        )
    current = setup_record(setup)
    differ = sorted(k for k in set(current) | set(stored) if not _same(stored.get(k), current.get(k)))
    if differ:
        first = differ[0]
        more = f" (and {', '.join(differ[1:])})" if len(differ) > 1 else ""
        raise InputError(
            f"{where}: the plan was made for {first} = {_show(stored.get(first))}, this run has "
            f"{_show(current.get(first))}{more}; plan it again or fly it with the same set-up"
        )


def _fields(table: str, value: object) -> dict[str, Any]:
    """The fields of a settings record by scenario key: radians as degrees (``*_rad`` -> ``*_deg``)."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(value):
        item = getattr(value, f.name)
        if f.name.endswith("_rad"):
            out[f"{table}.{f.name[:-4]}_deg"] = math.degrees(item)
        else:
            out[f"{table}.{f.name}"] = item
    return out


def _same(a: Any, b: Any) -> bool:
    return type(a) is type(b) and a == b or (_number(a) and _number(b) and float(a) == float(b))


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _show(value: Any) -> str:
    return "nothing" if value is None else json.dumps(value)
