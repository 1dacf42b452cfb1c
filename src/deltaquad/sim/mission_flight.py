"""A pick-and-place mission's flight tables: :data:`FLIGHT_BASE` under the file's
``[flight]`` ones (:func:`flight_tables`), and their check when the file is read
(:func:`check_flight`), apart from the flight itself (``sim.mission``) so that the mission's
loader (``plan.pick_place``) can check them without importing the flight."""

from __future__ import annotations

import copy
from pathlib import Path

#: The flight's tables under a mission file's ``[flight]`` ones (:func:`flight_tables`).
FLIGHT_BASE = {"arm": "delta", "seed": 1,
               "controller": {"kind": "ctf_l1", "ee_hold": True, "ee_max_correction": 0.04},
               "trajectory": {"settle": 1.0}}


def flight_tables(flight: dict, vehicle: dict, arm: dict, payload: dict) -> dict:
    """:data:`FLIGHT_BASE` with a mission file's ``[flight]`` tables on top, the trajectory's
    ``vehicle`` and ``arm`` tables and the ``payload`` table the mission's (not the file's)."""
    from ..scenarios import merge

    fl = merge(copy.deepcopy(FLIGHT_BASE), flight)  # (merge copies one level: the base stays as it is)
    traj = dict(fl.get("trajectory", {}))
    traj.update({"vehicle": vehicle, "arm": arm})
    fl["trajectory"] = traj
    fl["payload"] = payload
    return fl


_FIELD = r"[A-Za-z_][\w.\[\]]*"


def check_flight(flight: dict, source: str, payload: dict) -> None:
    """A mission file's ``[flight]`` tables checked as the flight scenario checks them, before
    anything is planned: the tables :func:`flight_dict` makes, with the vehicle's and the arm's
    tracks at their defaults (the plan's come later) and the mission's ``payload``. A bad value
    raises :class:`~deltaquad.plan.validate.MissionError` naming the file, the key as the file
    writes it (``[flight].seed``, ``[flight.controller].kind``), the value and its limit.
    ``duration`` is the plan's, as in :func:`flight_dict`."""
    import re

    from ..plan.validate import MissionError
    from .scenario import ScenarioError, scenario_from_dict

    p = Path(source)
    # what the mission sets itself: a value in the file would be dropped without a word
    owned = {"duration": "the plan's length", "payload": "the [object] table and the gripper's events"}
    for k, why in owned.items():
        if k in flight:
            raise MissionError(f"{source}: [flight].{k} = {flight[k]!r} is not allowed: the mission sets it "
                               f"({why})")
    for k in ("vehicle", "arm"):
        if k in (flight.get("trajectory") or {}):
            raise MissionError(f"{source}: [flight.trajectory].{k} is not allowed: the mission sets it (the "
                               "plan's track)")
    try:
        fl = flight_tables(flight, {}, {}, payload)
        fl.pop("duration", None)
        scenario_from_dict(fl, base_dir=p.parent if p.is_file() else None)
    except (ScenarioError, ValueError) as e:
        msg = str(e)
        # "path: Class.key = v is invalid: ..." (a table's own check) -> "path.key = v ..."
        m = re.match(rf"({_FIELD}): [A-Z]\w*\.(\w+)( = .*)$", msg, re.S)
        if m:
            msg = f"{m[1]}.{m[2]}{m[3]}" if m[1] != "scenario" else f"{m[2]}{m[3]}"
        msg = msg.replace(" is not a field of Scenario (known:", " is not a flight field (known:", 1)
        # the leading dotted path as the file's table and key: [flight.controller].kind
        m = re.match(rf"({_FIELD})(.*)$", msg, re.S)
        table, _, key = m[1].rpartition(".") if m else ("", "", "")
        where = f"[flight.{table}].{key}" if table else f"[flight].{key}"
        raise MissionError(f"{source}: {where}{m[2]}" if m else f"{source}: [flight]: {msg}") from None


__all__ = ["FLIGHT_BASE", "flight_tables", "check_flight"]
