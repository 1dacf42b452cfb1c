"""Checks of a planner mission file's values before a mission is built from them.

Each key of a mission file (``scenarios/ch6_2/*.toml``, ``scenarios/pick_shelf.toml``)
has a kind (text, flag, number, list of numbers, table) and, for numbers, a physical
range; a value of the wrong kind or out of range, a missing required key, or a run
that would take more steps than :data:`MAX_STEPS` raises :class:`MissionError` naming
the file, ``[section].key``, the value and what it must be. Unknown sections and keys
are rejected by :func:`deltaquad.plan.scenario.check_sections` before this runs.
Ranges are bounds of physics and of the planner's arithmetic, not of good tuning:
a value inside them can still give a poor plan, never a hang or a NaN.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

#: The planner's step budget: settings.t_max / settings.dt above it would run for hours.
MAX_STEPS = 10_000_000

_BIG = 1e3      # positions, lengths [m]: the planar missions span tens of metres
_GAIN = 1e3     # gains [1/s], speeds [m/s]
_WEIGHT = 1e9   # task and potential weights [-]
_DEG = 360.0    # angles [deg]


class MissionError(ValueError):
    """A mission file's value is missing, of the wrong kind, or out of its range."""


@dataclass(frozen=True)
class Spec:
    """What one key holds: ``kind`` one of "text", "flag", "number", "vector" (a list of
    numbers, ``size`` of them when given; "number|vector" takes either), "table";
    numbers within [lo, hi] (``lo_open``: lo itself excluded)."""

    kind: str
    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    size: int | tuple[int, ...] | None = None
    required: bool = False

    def what(self) -> str:
        rng = f"{'(' if self.lo_open else '['}{self.lo:g}, {self.hi:g}]"
        if self.kind == "number":
            return f"a number within {rng}"
        if self.kind in ("vector", "number|vector"):
            n = ("" if self.size is None else
                 f"{self.size} " if isinstance(self.size, int) else f"{' or '.join(map(str, self.size))} ")
            one = "a number or " if self.kind == "number|vector" else ""
            return f"{one}a list of {n}numbers, each within {rng}"
        return {"text": "a string", "flag": "true or false", "table": "a table"}[self.kind]


def _num(lo=-math.inf, hi=math.inf, *, open_lo=False, req=False) -> Spec:
    return Spec("number", lo, hi, open_lo, required=req)


def _pos(hi: float, req: bool = False) -> Spec:
    return Spec("number", 0.0, hi, True, required=req)


def _vec(size, lo=-math.inf, hi=math.inf, *, open_lo=False, req=False) -> Spec:
    return Spec("vector", lo, hi, open_lo, size=size, required=req)


_TEXT, _FLAG = Spec("text"), Spec("flag")

#: [settings] of both kinds of mission (the planner's run settings).
SETTINGS = {
    "dt": Spec("number", 1e-6, 1.0, required=False),
    "t_max": _pos(1e5),
    "damping": _pos(1e6),
    "rate_max": _vec(None, 0.0, 1e6, open_lo=True),
    "stall_rate": _pos(_GAIN),
    "stall_time": _pos(1e5),
    "relax_on_stall": _FLAG,
}

#: The planar missions of thesis 6.2 (deltaquad.plan.scenario).
PLANAR = {
    "mission": {"name": _TEXT, "title": _TEXT, "body_start": _vec(2, -_BIG, _BIG, req=True),
                "joints_start_deg": _vec(2, -_DEG, _DEG, req=True)},
    "arm": {"type": Spec("text", required=True), "lengths": _vec(2, 1e-3, 100.0, req=True),
            "joint_min_deg": _vec(2, -_DEG, _DEG, req=True), "joint_max_deg": _vec(2, -_DEG, _DEG, req=True),
            "link_masses": _vec(2, 0.0, 1e3), "tip_mass": _num(0.0, 1e3)},
    "position": {"goal": _vec((2, 3), -_BIG, _BIG, req=True), "gain": _pos(_GAIN), "speed_limit": _pos(_GAIN),
                 "weight": Spec("number|vector", 0.0, _WEIGHT, True), "tolerance": _pos(_BIG)},
    "configuration": {"target_deg": _vec(None, -_DEG, _DEG, req=True), "gain": _pos(_GAIN),
                      "rate_limit_deg": _pos(1e5), "weight": Spec("number|vector", 0.0, _WEIGHT, True),
                      "tolerance_deg": _pos(_DEG)},
    "joint_limits": {"buffer_deg": Spec("number", 0.0, 180.0, True, required=True), "weight": _pos(_WEIGHT),
                     "return_gain": _pos(_GAIN), "rate_limit_deg": _pos(1e5)},
    "actuation": {"type": Spec("text", required=True), "diagonal": _vec(None, 0.0, _WEIGHT, open_lo=True),
                  "body_mass": _pos(1e4), "full": _FLAG},
    "obstacle": {"type": Spec("text", required=True), "amplitude": _num(-_BIG, _BIG), "length_scale": _pos(_BIG),
                 "offset": _num(-_BIG, _BIG), "free_side": _TEXT, "center": _vec(None, -_BIG, _BIG),
                 "half": _vec(None, 0.0, _BIG, open_lo=True), "influence": _pos(_BIG), "weight": _pos(_WEIGHT),
                 "repel_gain": _pos(_GAIN), "rate_limit": _pos(_GAIN), "name": _TEXT},
    "settings": SETTINGS,
    "quick": {"dt": SETTINGS["dt"]},
}

#: Keys a planar mission needs by the type it names.
PLANAR_BY_TYPE = {
    ("actuation", "constant"): ("diagonal",),
    ("actuation", "moving_masses"): ("body_mass",),
    ("obstacle", "sine_curve"): ("amplitude", "length_scale", "offset"),
    ("obstacle", "box"): ("center", "half"),
}

#: The vehicle's own missions (the quad with its Delta, deltaquad.plan.pick_scenario).
_R = {"required": True}
PICK = {
    "mission": {"name": Spec("text", **_R), "title": Spec("text", **_R), "body_start": _vec(3, -100.0, 100.0, req=True),
                "rest_platform_D": _vec(3, -10.0, 10.0, req=True)},
    "vehicle": {"rotor_disc_radius": _pos(1.0, True), "extent_above": _pos(10.0, True),
                "extent_below": _pos(10.0, True)},
    "arm": {"masses": Spec("table", **_R)},
    "shelf": {"min": _vec(3, -100.0, 100.0, req=True), "max": _vec(3, -100.0, 100.0, req=True),
              "margin": _pos(10.0, True)},
    "object": {"center_xy": _vec(2, -100.0, 100.0, req=True), "size": _vec(3, 0.0, 10.0, open_lo=True, req=True),
               "mass": Spec("number", 0.0, 10.0, required=True)},
    "position": {"gain": _pos(_GAIN), "speed_limit": _pos(_GAIN), "weight": Spec("number|vector", 0.0, _WEIGHT, True),
                 "tolerance": _pos(_BIG)},
    "configuration": {"gain": _pos(_GAIN, True), "rate_limit_deg": _pos(1e5, True),
                      "weight": Spec("number|vector", 0.0, _WEIGHT, True, required=True),
                      "tolerance_deg": _pos(_DEG, True)},
    "joint_limits": {"buffer_deg": Spec("number", 0.0, 180.0, True, required=True), "weight": _pos(_WEIGHT, True)},
    "passive_limits": {"buffer_deg": Spec("number", 0.0, 180.0, True, required=True),
                       "weight": _pos(_WEIGHT, True)},
    "obstacle": {"influence": _pos(_BIG), "weight": _pos(_WEIGHT), "repel_gain": _pos(_GAIN),
                 "rate_limit": _pos(_GAIN)},
    "settings": {**SETTINGS, "dt": Spec("number", 1e-6, 1.0, required=True), "t_max": _pos(1e5, True),
                 "damping": _pos(1e6, True), "rate_max": _vec(None, 0.0, 1e6, open_lo=True, req=True)},
    "retime": {"smoothing_s": _vec(2, 0.0, 100.0, open_lo=True, req=True),
               "hold_s": Spec("number", 0.0, 1e3, required=True)},
}

#: The pick-and-place mission (deltaquad.plan.pick_place); its [flight] tables are the
#: flight scenario's own (deltaquad.sim.scenario checks them).
PICK_PLACE = {
    "mission": {"kind": Spec("text", **_R), "name": Spec("text", **_R), "title": Spec("text", **_R),
                "start_xy": _vec(2, -100.0, 100.0, req=True), "land_xy": _vec(2, -100.0, 100.0, req=True),
                "cruise_height": _pos(100.0, True), "rest_platform_D": _vec(3, -10.0, 10.0, req=True)},
    "vehicle": {"rotor_disc_radius": _pos(1.0, True), "extent_above": _pos(10.0, True),
                "extent_below": _pos(10.0, True), "reach_below": _pos(10.0, True), "gear_height": _pos(10.0, True)},
    "arm": {"masses": Spec("table", **_R)},
    **{box: {"min": _vec(3, -100.0, 100.0, req=True), "max": _vec(3, -100.0, 100.0, req=True)}
       for box in ("shelf_a", "shelf_b", "obstacle")},
    "object": {"center_xy": _vec(2, -100.0, 100.0, req=True), "size": _vec(3, 0.0, 10.0, open_lo=True, req=True),
               "mass": _pos(10.0, True), "displacement": _vec(2, -100.0, 100.0)},
    "place": {"center_xy": _vec(2, -100.0, 100.0, req=True), "tolerance": _pos(10.0, True)},
    "gripper": {"force": _pos(1e4, True), "reach": _pos(1.0, True), "build_up": _pos(1e3, True),
                "radius": _pos(1.0, True), "friction": _pos(1e3, True)},
    "legs": {**{k: _pos(10.0, True) for k in ("clearance", "gap", "drop")}, "speed": _pos(_GAIN, True),
             **{k: _pos(1e4, True) for k in ("grasp_s", "place_s", "release_after_s", "land_s")},
             "lift_s": _pos(1e4)},
    "position": {k: dataclasses.replace(sp, required=True) for k, sp in PICK["position"].items()},
    "configuration": PICK["configuration"],
    "joint_limits": PICK["joint_limits"],
    "passive_limits": PICK["passive_limits"],
    "avoidance": {"margin": _pos(10.0, True), "influence": _pos(_BIG, True), "weight": _pos(_WEIGHT, True),
                  "repel_gain": _pos(_GAIN, True), "rate_limit": _pos(_GAIN, True)},
    "settings": {"dt": Spec("number", 1e-6, 1.0, required=True), "t_max": _pos(1e5, True),
                 "damping": _pos(1e6, True), "rate_max": _vec(6, 0.0, 1e6, open_lo=True, req=True)},
    "retime": {"smoothing_s": _vec(2, 0.0, 100.0, open_lo=True, req=True)},
}


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _fail(source: str, section: str, key: str, value, what: str) -> MissionError:
    shown = repr(value)
    if len(shown) > 80:
        shown = shown[:77] + "..."
    return MissionError(f"{source}: [{section}].{key} = {shown} is invalid: must be {what}")


def check_value(source: str, section: str, key: str, value, spec: Spec) -> None:
    """Raise MissionError unless ``value`` is what ``spec`` says."""
    if spec.kind == "text":
        ok = isinstance(value, str)
    elif spec.kind == "flag":
        ok = isinstance(value, bool)
    elif spec.kind == "table":
        ok = isinstance(value, dict)
    else:
        if spec.kind == "number|vector" and _is_number(value):
            values = [value]
        elif spec.kind == "number":
            values = [value] if _is_number(value) else None
        else:
            values = list(value) if isinstance(value, list) and all(_is_number(x) for x in value) else None
            sizes = (spec.size,) if isinstance(spec.size, int) else spec.size
            if values is not None and (not values or (sizes is not None and len(values) not in sizes)):
                values = None
        ok = values is not None and all(
            math.isfinite(x) and (x > spec.lo if spec.lo_open else x >= spec.lo) and x <= spec.hi for x in values)
    if not ok:
        raise _fail(source, section, key, value, spec.what())


def check_values(data: dict, source: str, schema: dict[str, dict[str, Spec]],
                 by_type: dict[tuple[str, str], tuple[str, ...]] | None = None) -> None:
    """Every key of ``data`` present in ``schema`` of the right kind and range, every
    required key given (sections given; a required section is check_sections' job), and
    the run within :data:`MAX_STEPS`. A key the schema does not list is checked by
    kind only: a finite number or a list of them, a string, a flag or a table."""
    for section, body in data.items():
        if not isinstance(body, dict):
            raise MissionError(f"{source}: [{section}] = {body!r} is invalid: must be a table")
        specs = schema.get(section, {})
        for key, value in body.items():
            spec = specs.get(key)
            if spec is None:
                if isinstance(value, (str, bool, dict)):
                    continue
                spec = Spec("number|vector")
            check_value(source, section, key, value, spec)
        need = [k for k, sp in specs.items() if sp.required]
        if by_type is not None and isinstance(body.get("type"), str):
            need += list(by_type.get((section, body["type"]), ()))
        missing = [k for k in need if k not in body]
        if missing:
            raise MissionError(f"{source}: [{section}] needs {', '.join(missing)} (missing)")
    st = data.get("settings", {})
    dt, t_max = st.get("dt", 1e-3), st.get("t_max", 7.0)
    if t_max / dt > MAX_STEPS:
        raise MissionError(f"{source}: [settings].t_max / dt = {t_max:g} / {dt:g} = {t_max / dt:.3g} steps is "
                           f"invalid: must be at most {MAX_STEPS:.0e} steps")


__all__ = ["MissionError", "Spec", "check_value", "check_values", "MAX_STEPS", "PLANAR", "PLANAR_BY_TYPE", "PICK",
           "PICK_PLACE"]
