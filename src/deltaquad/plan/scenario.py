"""Read planner missions from TOML scenario files (``scenarios/ch6_2/*.toml``).

Angles are in degrees in the files (keys ending in ``_deg``) and radians in
the returned :class:`~deltaquad.plan.mission.Mission`; everything else SI.
Unknown keys raise ValueError, so a typo can not silently fall back to a
default; every value is checked for its kind and range first
(:mod:`deltaquad.plan.validate`: :class:`MissionError` names ``[section].key``,
the value and the range). See ``scenarios/ch6_2/fig6_11.toml`` for the layout.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..scenarios import find
from .arm import PlanarTwoLink
from .mission import (
    ConfigurationTask,
    JointLimitPotential,
    Mission,
    ObstacleAvoidance,
    PositionTask,
    Settings,
)
from .obstacle import Box, SineCurve
from .validate import PLANAR, PLANAR_BY_TYPE, MissionError, check_values
from .weights import ConstantWeights, MovingMassWeights

_SECTIONS = {
    "mission": {"name", "title", "body_start", "joints_start_deg"},
    "arm": {"type", "lengths", "joint_min_deg", "joint_max_deg", "link_masses", "tip_mass"},
    "position": {"goal", "gain", "speed_limit", "weight", "tolerance"},
    "configuration": {"target_deg", "gain", "rate_limit_deg", "weight", "tolerance_deg"},
    "joint_limits": {"buffer_deg", "weight", "return_gain", "rate_limit_deg"},
    "actuation": {"type", "diagonal", "body_mass", "full"},
    "obstacle": {"type", "amplitude", "length_scale", "offset", "free_side", "center", "half",
                 "influence", "weight", "repel_gain", "rate_limit", "name"},
    "settings": {"dt", "t_max", "damping", "rate_max", "stall_rate", "stall_time",
                 "relax_on_stall"},
    "quick": {"dt"},
}


def check_sections(data: dict, source: str, sections: dict[str, set[str]], required) -> None:
    """Reject unknown sections and keys of a scenario file and name missing required sections."""
    for section, body in data.items():
        if section not in sections:
            raise MissionError(f"{source}: unknown section [{section}]; known: {sorted(sections)}")
        if not isinstance(body, dict):
            raise MissionError(f"{source}: [{section}] = {body!r} is invalid: must be a table")
        extra = set(body) - sections[section]
        if extra:
            raise MissionError(f"{source}: unknown keys {sorted(extra)} in [{section}]")
    missing = [r for r in required if r not in data]
    if missing:
        raise MissionError(f"{source}: missing section{'s' if len(missing) > 1 else ''} "
                         + ", ".join(f"[{r}]" for r in missing))


def _check_keys(data: dict, source: str) -> None:
    check_sections(data, source, _SECTIONS, ("mission", "arm", "position", "actuation"))
    check_values(data, source, PLANAR, PLANAR_BY_TYPE)


def built(source: str, build, *args):
    """``build(*args)``, a ValueError of the model classes (a consistency check across
    keys: joint_min above joint_max, a goal of the wrong dimension, ...) as a MissionError
    naming the file."""
    try:
        return build(*args)
    except MissionError:
        raise
    except (ValueError, TypeError) as e:
        raise MissionError(f"{source}: {e}") from None


def _arm(spec: dict) -> PlanarTwoLink:
    if spec.get("type") != "planar_two_link":
        raise ValueError(f"arm type {spec.get('type')!r} not supported by scenario files")
    return PlanarTwoLink(
        lengths=tuple(spec["lengths"]),
        joint_min=np.deg2rad(spec["joint_min_deg"]),
        joint_max=np.deg2rad(spec["joint_max_deg"]),
        link_masses=tuple(spec.get("link_masses", (0.0, 0.0))),
        tip_mass=float(spec.get("tip_mass", 0.0)),
    )


def _obstacle(spec: dict) -> ObstacleAvoidance:
    kind = spec.get("type")
    if kind == "sine_curve":
        ob = SineCurve(amplitude=spec["amplitude"], length_scale=spec["length_scale"],
                       offset=spec["offset"], free_side=spec.get("free_side", "below"),
                       name=spec.get("name", "sine_curve"))
    elif kind == "box":
        ob = Box(center=spec["center"], half=spec["half"], name=spec.get("name", "box"))
    else:
        raise ValueError(f"obstacle type {kind!r}, expected 'sine_curve' or 'box'")
    keys = ("influence", "weight", "repel_gain", "rate_limit")
    return ObstacleAvoidance(ob, **{k: float(spec[k]) for k in keys if k in spec})


def _actuation(spec: dict, arm: PlanarTwoLink):
    kind = spec.get("type")
    if kind == "constant":
        return ConstantWeights(spec["diagonal"])
    if kind == "moving_masses":
        return MovingMassWeights(arm, float(spec["body_mass"]), bool(spec.get("full", False)))
    raise ValueError(f"actuation type {kind!r}, expected 'constant' or 'moving_masses'")


def mission_from_dict(data: dict, source: str = "<dict>", quick: bool = False) -> Mission:
    """Build a Mission from parsed TOML ``data``; ``quick`` applies the [quick] overrides.
    Bad input raises :class:`MissionError` (a ValueError) naming the file and the key."""
    _check_keys(data, source)
    return built(source, _mission, data, source, quick)


def _mission(data: dict, source: str, quick: bool) -> Mission:
    arm = _arm(data["arm"])
    mi, po = data["mission"], data["position"]
    position = PositionTask(goal=po["goal"], **{k: po[k] for k in po if k != "goal"})
    configuration = None
    if "configuration" in data:
        c = data["configuration"]
        configuration = ConfigurationTask(
            target=np.deg2rad(c["target_deg"]), gain=c.get("gain", 5.0),
            rate_limit=np.deg2rad(c.get("rate_limit_deg", np.rad2deg(10.0))),
            weight=c.get("weight", 50.0), tolerance=np.deg2rad(c.get("tolerance_deg", 0.05)),
        )
    joint_limits = None
    if "joint_limits" in data:
        j = data["joint_limits"]
        joint_limits = JointLimitPotential(
            buffer=np.deg2rad(j["buffer_deg"]), weight=j.get("weight", 5000.0),
            return_gain=j.get("return_gain", 5.0),
            rate_limit=np.deg2rad(j.get("rate_limit_deg", np.rad2deg(1.0))),
        )
    obstacles = (_obstacle(data["obstacle"]),) if "obstacle" in data else ()
    se = dict(data.get("settings", {}))
    if quick and "quick" in data:
        se.update(data["quick"])
    settings = Settings(**se)
    return Mission(
        arm=arm, body_start=mi["body_start"], joints_start=np.deg2rad(mi["joints_start_deg"]),
        position=position, actuation=_actuation(data["actuation"], arm),
        configuration=configuration, joint_limits=joint_limits, obstacles=obstacles,
        settings=settings, name=mi.get("name", Path(source).stem), title=mi.get("title", ""),
    )


def load_mission(path: str | Path, quick: bool = False) -> Mission:
    """Read one mission file (a path, or a shipped scenario's name:
    :func:`deltaquad.scenarios.find`; its ``base`` chain merged) into a Mission."""
    from ..scenarios import read

    path = find(path)
    return mission_from_dict(read(path), str(path), quick)
