"""The campaign's one door into the scenario format.

A campaign names a base scenario file and changes it run by run through the same dotted
paths as ``deltaquad run --set`` (``wind.mean=[2,0,0]``): this module turns those into a
validated :class:`~deltaquad.sim.scenario.Scenario` with the scenario loader's own
``load_scenario``/override code, gives the resolved scenario as plain data (what a run's
identity hashes), reads a value back by its dotted path, and flies one run with the
simulator's runner. Nothing else in :mod:`deltaquad.campaign` knows the scenario format.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import tomllib
from pathlib import Path
from typing import Any

from ..sim.scenario import Scenario, ScenarioError, load_scenario, scenario_from_dict, scenario_to_dict
from ..trajectory import Trajectory

__all__ = ["ScenarioError", "locate", "resolve", "Resolver", "plain", "portable", "rebuild", "value_at", "toml_literal", "override", "fly",
           "NOISE_PATHS"]

# The sensor-noise parameters a noise scale multiplies (IMU white noise, bias random walk
# and turn-on bias of both triads; motion-capture position and attitude noise).
NOISE_PATHS = tuple(f"imu.{s}.{p}" for s in ("gyro", "accel") for p in ("noise_density", "bias_random_walk",
                                                                         "bias_initial")) + \
    ("mocap.position_noise", "mocap.attitude_noise")


def locate(name: str, spec_dir: Path) -> Path:
    """The base scenario a spec names: a file relative to the spec's folder, else a
    shipped scenario by name (``"hover"``, ``"ch6/6.5-ctf_l1"``; deltaquad.scenarios)."""
    from ..scenarios import ScenarioNotFound, find

    p = (spec_dir / name).resolve()
    if p.is_file():
        return p
    try:
        found = find(name)
    except ScenarioNotFound as e:
        raise ScenarioError(f"{e} (nor a file relative to the spec, {p})") from None
    if not found.is_file():
        raise ScenarioError(f"scenario {name!r} is invalid: {found} is a directory, not one scenario")
    return found.resolve()


def resolve(path: str | Path, overrides: list[str]) -> Scenario:
    """The scenario file ``path`` with ``overrides`` (``"dotted.key=value"``) applied and
    validated by the loader (a ScenarioError names the field, the value and the limit)."""
    return load_scenario(path, list(overrides))


class Resolver:
    """:func:`resolve` for many runs of one base file: the file is read and parsed once,
    each run's overrides applied to a copy by the loader (``scenario_from_dict``); a
    planner mission a run flies (a trajectory segment ``{plan = "mission.toml"}``, relative
    to the base file) is planned once for all the runs."""

    def __init__(self, path: str | Path):
        from ..scenarios import find, read, scenario_name

        load_scenario(path)  # the file alone must load (its errors name the file)
        self.path = find(path)
        self._raw = read(self.path)  # its base chain merged
        self._base_dir, self._name = self.path.parent, scenario_name(self.path)
        self._plans: dict = {}   # mission file (as the scenario names it) -> (reference, mission)
        self._tables: dict = {}  # mission file -> (its path, its tables with the base chain merged)

    def __call__(self, overrides: list[str]) -> Scenario:
        s = scenario_from_dict(copy.deepcopy(self._raw), list(overrides), base_dir=self._base_dir,
                               name=self._name, plans=self._plans)
        self._plans.update(s.trajectory.planned)
        return s

    def plans(self, s: Scenario) -> dict:
        """The planner missions ``s`` flies, as they travel to a worker (:func:`rebuild`
        takes them): mission file -> {``source``: its path, ``mission``: its tables (base
        chain merged; part of the run's identity), ``reference``: the planned reference}.
        A worker then reads no file and plans nothing (the mission files need not exist
        where it runs)."""
        from ..scenarios import find, read

        out = {}
        for name, (ref, _) in s.trajectory.planned.items():
            if name not in self._tables:
                p = find(name, relative_to=self._base_dir)
                self._tables[name] = (str(Path(p).resolve()), read(p))
            src, tables = self._tables[name]
            out[name] = {"source": src, "mission": tables, "reference": ref}
        return out


def plain(s: Scenario) -> dict:
    """The resolved scenario as plain JSON data (every field, defaults included; what a
    run's identity hashes and the table stores)."""
    return scenario_to_dict(s)


def portable(s: Scenario) -> dict:
    """The resolved scenario as plain data that :func:`rebuild` turns back into an equal
    Scenario: what crosses to a Dask worker (the parameter objects cache native structs,
    which do not pickle)."""
    if isinstance(s, Trajectory):  # its file table (the loader parses it again)
        return scenario_to_dict(s)
    if dataclasses.is_dataclass(s):
        return {f.name: portable(getattr(s, f.name)) for f in dataclasses.fields(s)}
    if isinstance(s, (tuple, list)):
        return [portable(v) for v in s]
    if isinstance(s, dict):
        return {k: portable(v) for k, v in s.items()}
    return s


def rebuild(data: dict, plans: dict | None = None) -> Scenario:
    """The Scenario of :func:`portable` data (validated again by the loader); ``plans``: the
    missions it flies (:meth:`Resolver.plans`), rebuilt here from their tables and planned
    references instead of being read and planned again."""
    given = None
    if plans:
        from ..plan.pick_scenario import pick_from_dict

        given = {name: (p["reference"], pick_from_dict(copy.deepcopy(p["mission"]), p["source"]))
                 for name, p in plans.items()}
    return scenario_from_dict(copy.deepcopy(data), plans=given)


def value_at(data: dict, dotted: str) -> Any:
    """The value at ``dotted`` (``"wind.mean"``) in :func:`plain` data."""
    node: Any = data
    for key in dotted.split("."):
        if not isinstance(node, dict) or key not in node:
            raise ScenarioError(f"{dotted} is not a field of the scenario")
        node = node[key]
    return node


def toml_literal(value: Any) -> str:
    """``value`` written as a TOML value (what ``--set key=VALUE`` parses back)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_literal(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {toml_literal(v)}" for k, v in value.items()) + "}"
    raise ScenarioError(f"{value!r} cannot be written as a scenario value")


def override(dotted: str, value: Any) -> str:
    """The ``--set`` string that puts ``value`` at ``dotted``."""
    return f"{dotted}={toml_literal(value)}"


def fly(s: Scenario | dict, plans: dict | None = None) -> dict:
    """Fly ``s`` (a Scenario, or its :func:`portable` data and the missions it flies,
    :meth:`Resolver.plans`) in the simulator (no log written); the runner's metrics."""
    from ..sim.runner import run_scenario

    return run_scenario(s if isinstance(s, Scenario) else rebuild(s, plans), None)
