"""Gain overrides: a scenario's ``controller.gains`` table (nested like
:class:`~deltaquad.control.params.FlightControllerParams`) applied to the controller's
parameters, every path checked against the dataclasses."""

from __future__ import annotations

import dataclasses
import math

from .params import FlightControllerParams

# The tunable parts of FlightControllerParams a scenario's ``controller.gains`` may set;
# the rest (airframe, mass, gravity, rates, the Delta's geometry and inertia) follows the
# simulated vehicle (deltaquad.sim.controller.sim_params).
GAIN_ROOTS = ("attitude", "position", "l1", "ctf", "arm_ff", "com_hold_tau")
_NOT_GAINS = {("position", "mass"), ("position", "gravity"), ("l1", "Ts"), ("ctf", "geom"), ("ctf", "inertia"),
              ("ctf", "model")}


def with_gains(params, gains: dict, where: str = "controller.gains"):
    """``params`` (control.params.FlightControllerParams; None: its defaults) with the
    numbers of the nested table ``gains`` replaced, e.g. ``{"attitude": {"roll": {"angle":
    {"kp": 4.0}}}}``; a ValueError names a path that is not a tunable number."""
    def rec(obj, table, path):
        if not isinstance(table, dict):
            raise ValueError(f"{where}.{'.'.join(path)} = {table!r} is invalid: must be a table")
        names = {f.name for f in dataclasses.fields(obj)}
        if not path:
            names &= set(GAIN_ROOTS)
        changes = {}
        for key, value in table.items():
            sub = (*path, key)
            dotted = f"{where}.{'.'.join(sub)}"
            if key not in names or sub[:2] in _NOT_GAINS:
                known = sorted(n for n in names if (*path, n)[:2] not in _NOT_GAINS)
                raise ValueError(f"{dotted} is not a gain of {type(obj).__name__} (known: {', '.join(known)})")
            cur = getattr(obj, key)
            if dataclasses.is_dataclass(cur):
                changes[key] = rec(cur, value, sub)
            elif isinstance(cur, bool):
                if not isinstance(value, bool):
                    raise ValueError(f"{dotted} = {value!r} is invalid: must be true or false")
                changes[key] = value
            elif isinstance(cur, float):
                if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                    raise ValueError(f"{dotted} = {value!r} is invalid: must be a finite number")
                changes[key] = float(value)
            else:
                raise ValueError(f"{dotted} is not a tunable number (a {type(cur).__name__})")
        return dataclasses.replace(obj, **changes)

    return rec(params if params is not None else FlightControllerParams(), gains, ())


__all__ = ["GAIN_ROOTS", "with_gains"]
