"""Campaign specs: a TOML file naming a base scenario and the axes to sweep or sample,
read strictly (an unknown key or a bad value is a :class:`SpecError` naming the field,
the value and what is allowed), expanded into runs, each a resolved scenario.

A run is one point of the grid (every combination of the ``[grid]`` axes) crossed with one
seeded random draw of the ``[sample.axes]`` (``sample.count`` draws). An axis is a named
shorthand (:data:`SHORTHANDS`) or any scenario field by its dotted path, the paths of
``deltaquad run --set``; ``gains.PATH`` is short for ``controller.gains.PATH``.
Draw ``i`` of axis ``a`` comes from its own generator seeded by (``sample.seed``, ``i``,
CRC-32 of ``a``), so adding an axis or draws leaves the other draws as they were.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import tomllib
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from . import scenario_adapter as sa


class SpecError(ValueError):
    """A campaign spec key is unknown or one of its values is out of range."""


# ---------------------------------------------------------------- shorthands


def _number(lo: float | None = None, hi: float | None = None, unit: str = "") -> Callable[[str, Any], float]:
    def check(where: str, v: Any) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise SpecError(f"{where} = {v!r} is invalid: must be a finite number{unit}")
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            rng = f"[{lo:g}, {hi:g}]" if lo is not None and hi is not None else (f">= {lo:g}" if lo is not None
                                                                                  else f"<= {hi:g}")
            raise SpecError(f"{where} = {v!r} is invalid: must be within {rng}{unit}")
        return float(v)
    return check


def _integer(lo: int, hi: int) -> Callable[[str, Any], int]:
    def check(where: str, v: Any) -> int:
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not lo <= v < hi:
            raise SpecError(f"{where} = {v!r} is invalid: must be an integer within [{lo}, {hi})")
        return int(v)
    return check


def _vector(where: str, v: Any) -> list:
    if (not isinstance(v, (list, tuple)) or len(v) != 3
            or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v)):
        raise SpecError(f"{where} = {v!r} is invalid: must be 3 finite numbers [m]")
    return [float(x) for x in v]


def _one_of(*choices: str) -> Callable[[str, Any], str]:
    def check(where: str, v: Any) -> str:
        if v not in choices:
            raise SpecError(f"{where} = {v!r} is invalid: must be one of {', '.join(map(repr, choices))}")
        return v
    return check


@dataclass(frozen=True)
class Shorthand:
    """A named axis: its check (the value, normalised) and the overrides it makes
    (``(value, base)`` -> ``--set`` strings; ``base`` is the plain base scenario)."""

    check: Callable[[str, Any], Any]
    overrides: Callable[[Any, dict], list[str]]
    doc: str


SHORTHANDS: dict[str, Shorthand] = {
    "seed": Shorthand(_integer(0, 2**63), lambda v, b: [sa.override("seed", v)],
                      "the scenario's seed (every random source derives from it)"),
    "payload_mass": Shorthand(_number(0.0, 1.0, " kg"), lambda v, b: [sa.override("payload.mass", v)],
                              "payload.mass [kg]"),
    "payload_offset": Shorthand(_vector, lambda v, b: [sa.override("payload.offset", v)],
                                "payload.offset [m], the payload centre from the platform centre"),
    "wind_speed": Shorthand(_number(0.0, 30.0, " m/s"), lambda v, b: [sa.override("wind.mean", [v, 0.0, 0.0])],
                            "mean wind along +x of W [m/s] (wind.mean = [v, 0, 0])"),
    "turbulence": Shorthand(_number(0.0, 10.0, " m/s"), lambda v, b: [sa.override("wind.sigma", [v, v, v])],
                            "Dryden turbulence intensity on every axis [m/s] (wind.sigma = [s, s, s])"),
    "sensor_noise": Shorthand(_number(0.0, 100.0, " (scale)"),
                              lambda v, b: [sa.override(p, v * float(sa.value_at(b, p))) for p in sa.NOISE_PATHS],
                              "scale of every sensor-noise parameter of the base scenario "
                              "(IMU noise density, bias walk and turn-on bias; mocap noise)"),
    "radio_loss": Shorthand(_number(0.0, 1.0), lambda v, b: [sa.override("radio.loss", v)],
                            "radio.loss, the packet loss probability"),
    "arm": Shorthand(_one_of("delta", "serial", "none"), lambda v, b: _arm_overrides(v, b),
                     "the arm: 'delta', 'serial' or 'none' (a Delta platform track flies as the serial "
                     "arm's tool point and back: both are end-effector points in D)"),
    "controller": Shorthand(_one_of("baseline", "ctf", "ctf_l1"), lambda v, b: [sa.override("controller.kind", v)],
                            "controller.kind: 'baseline', 'ctf' or 'ctf_l1'"),
}

def _arm_overrides(arm: str, base: dict) -> list[str]:
    """``arm = ...`` and, where the base's arm track is an end-effector point of the other
    arm (``platform`` for the Delta, ``tool`` for the serial arm), the same track under the
    key the new arm takes; joint tracks are left as they are (the loader refuses a mismatch)."""
    out = [sa.override("arm", arm)]
    track = (base.get("trajectory") or {}).get("arm")
    rename = {"serial": ("platform", "tool"), "delta": ("tool", "platform")}.get(arm)
    if isinstance(track, dict) and rename and rename[0] in track:
        old, new = rename
        moved = {(new if k == old else k): v for k, v in track.items()}
        if isinstance(moved.get("segments"), list):
            moved["segments"] = [{(new if k == old else k): v for k, v in seg.items()} for seg in moved["segments"]]
        out.append(sa.override("trajectory.arm", moved))
    return out


RESERVED = ("run_id", "draw", "status", "error", "success", "wall_time_s", "cpu_time_s", "scenario_json",
            "code_version", "campaign")


def _axis_path(name: str) -> str | None:
    """The dotted scenario path of a non-shorthand axis."""
    if name.startswith("gains."):
        return "controller." + name
    return name


# ---------------------------------------------------------------- values


def _grid_values(where: str, raw: Any) -> list:
    if isinstance(raw, list):
        if not raw:
            raise SpecError(f"{where} = [] is invalid: must list at least one value")
        return list(raw)
    if isinstance(raw, dict):
        if len(raw) != 1:
            raise SpecError(f"{where} = {raw!r} is invalid: must be a list or one of {{range = [start, stop(, step)]}}, "
                            "{linspace = [lo, hi, n]}")
        (kind, args), = raw.items()
        if kind == "range":
            if (not isinstance(args, list) or len(args) not in (2, 3)
                    or not all(isinstance(a, int) and not isinstance(a, bool) for a in args)):
                raise SpecError(f"{where}.range = {args!r} is invalid: must be [start, stop] or [start, stop, step] "
                                "integers")
            vals = list(range(*args))
            if not vals:
                raise SpecError(f"{where}.range = {args!r} is invalid: gives no values")
            return vals
        if kind == "linspace":
            if (not isinstance(args, list) or len(args) != 3 or not all(isinstance(a, (int, float))
                                                                     and not isinstance(a, bool) for a in args)
                    or not isinstance(args[2], int) or args[2] < 1):
                raise SpecError(f"{where}.linspace = {args!r} is invalid: must be [lo, hi, n] with n >= 1 an integer")
            return [float(v) for v in np.linspace(args[0], args[1], args[2])]
        raise SpecError(f"{where} = {raw!r} is invalid: the table's key must be 'range' or 'linspace'")
    raise SpecError(f"{where} = {raw!r} is invalid: must be a list of values or a {{range}}/{{linspace}} table")


_DISTRIBUTIONS = ("uniform", "normal", "integers", "choice")


def _check_distribution(where: str, raw: Any) -> tuple[str, Any]:
    if not isinstance(raw, dict) or len(raw) != 1:
        raise SpecError(f"{where} = {raw!r} is invalid: must be one of {{uniform = [lo, hi]}}, {{normal = [mean, std]}}, "
                        "{integers = [lo, hi]} (lo <= k < hi), {choice = [values]}")
    (kind, args), = raw.items()
    if kind not in _DISTRIBUTIONS:
        raise SpecError(f"{where}.{kind} is not a distribution (known: {', '.join(_DISTRIBUTIONS)})")
    if kind == "choice":
        if not isinstance(args, list) or not args:
            raise SpecError(f"{where}.choice = {args!r} is invalid: must be a non-empty list")
        return kind, args
    nums = isinstance(args, list) and len(args) == 2 and all(
        isinstance(a, (int, float)) and not isinstance(a, bool) and math.isfinite(a) for a in args)
    if not nums:
        raise SpecError(f"{where}.{kind} = {args!r} is invalid: must be two finite numbers")
    a, b = args
    if kind == "uniform" and not a < b:
        raise SpecError(f"{where}.uniform = {args!r} is invalid: must be [lo, hi] with lo < hi")
    if kind == "normal" and not b > 0:
        raise SpecError(f"{where}.normal = {args!r} is invalid: must be [mean, std] with std > 0")
    if kind == "integers" and not (isinstance(a, int) and isinstance(b, int) and a < b):
        raise SpecError(f"{where}.integers = {args!r} is invalid: must be integers [lo, hi] with lo < hi (hi excluded)")
    return kind, args


def _draw(dist: tuple[str, Any], rng: np.random.Generator) -> Any:
    kind, args = dist
    if kind == "uniform":
        return float(rng.uniform(args[0], args[1]))
    if kind == "normal":
        return float(rng.normal(args[0], args[1]))
    if kind == "integers":
        return int(rng.integers(args[0], args[1]))
    return args[int(rng.integers(0, len(args)))]


# ---------------------------------------------------------------- the spec


@dataclass(frozen=True)
class MapSpec:
    """One robustness map of the report: ``metric`` over ``x`` (and ``y``), the
    ``percentiles`` over the runs that share a cell (seeds, draws); a boolean metric
    (``success``) is shown as its rate."""

    metric: str
    x: str
    y: str | None = None
    percentiles: tuple = (50.0, 90.0, 100.0)
    title: str = ""


@dataclass(frozen=True)
class Run:
    """One run: its identity, the axis values (normalised), the resolved scenario."""

    run_id: str
    draw: int
    params: dict
    scenario: Any
    plain: dict
    plans: dict = field(default_factory=dict)  # the planner missions it flies (scenario_adapter.Resolver.plans)


@dataclass(frozen=True)
class CampaignSpec:
    name: str
    path: Path
    scenario: Path
    fixed: tuple
    grid: dict
    sample: dict
    sample_count: int
    sample_seed: int
    success: dict
    maps: tuple
    description: str = ""
    _cache: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def axes(self) -> list[str]:
        return list(self.grid) + list(self.sample)

    def runs(self, code_version: str) -> list[Run]:
        """Every run, in grid order then draw order; each scenario resolved and validated
        (a bad value is a SpecError naming the axis, the value and the loader's limit)."""
        key = ("runs", code_version)
        if key in self._cache:
            return self._cache[key]
        try:
            resolve = sa.Resolver(self.scenario)
            base = resolve(list(self.fixed))
        except sa.ScenarioError as e:
            raise SpecError(f"{self.path}: the base scenario with set = {list(self.fixed)!r}: {e}") from None
        base_plain = sa.plain(base)
        for name in self.axes:
            if name not in SHORTHANDS and not _axis_path(name).startswith("controller.gains."):
                try:  # the gains table is open (its paths are checked when each run resolves)
                    sa.value_at(base_plain, _axis_path(name))
                except sa.ScenarioError:
                    raise SpecError(f"axis {name!r} is neither a shorthand ({', '.join(SHORTHANDS)}) nor a "
                                    "field of the scenario (a dotted path as for --set)") from None
        names_g = list(self.grid)
        points = list(itertools.product(*(self.grid[n] for n in names_g))) if names_g else [()]
        runs, seen = [], {}
        cache_res: dict = {}
        for point in points:
            for draw in range(self.sample_count):
                params = dict(zip(names_g, point))
                for a, dist in self.sample.items():
                    rng = np.random.default_rng([self.sample_seed, draw, zlib.crc32(a.encode())])
                    params[a] = self._check_value(f"sample.axes.{a}", a, _draw(dist, rng))
                overrides = list(self.fixed)
                for a, v in params.items():
                    overrides += SHORTHANDS[a].overrides(v, base_plain) if a in SHORTHANDS else \
                        [sa.override(_axis_path(a), v)]
                ck = tuple(overrides)
                if ck not in cache_res:
                    try:
                        s = resolve(overrides)
                    except sa.ScenarioError as e:
                        where = ", ".join(f"{a} = {v!r}" for a, v in params.items())
                        raise SpecError(f"{self.path}: the run {where}: {e}") from None
                    cache_res[ck] = s
                s = cache_res[ck]
                plain = sa.plain(s)
                for a in params:  # the value as the scenario holds it (typed by the loader)
                    if a not in SHORTHANDS:
                        params[a] = sa.value_at(plain, _axis_path(a))
                plans = resolve.plans(s)
                rid = run_id(plain, code_version, {k: v["mission"] for k, v in plans.items()})
                if rid in seen:
                    raise SpecError(f"{self.path}: runs {seen[rid]!r} and {params!r} resolve to the same scenario "
                                    "(duplicate axis values)")
                seen[rid] = dict(params)
                runs.append(Run(rid, draw, params, s, plain, plans))
        self._cache[key] = runs
        return runs

    def _check_value(self, where: str, axis: str, v: Any) -> Any:
        return SHORTHANDS[axis].check(where, v) if axis in SHORTHANDS else v


def run_id(plain: dict, code_version: str, missions: dict | None = None) -> str:
    """SHA-256 (first 20 hex digits) of the canonical JSON of the resolved scenario (seed
    included), the code version and the tables of the planner missions it flies (file ->
    tables; an edited mission file reruns its runs): the run's file name."""
    ident = {"scenario": plain, "code": code_version}
    if missions:
        ident["missions"] = missions
    text = json.dumps(ident, sort_keys=True, separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


# ---------------------------------------------------------------- reading

_TOP = {"name": str, "description": str, "scenario": str, "set": list, "grid": dict, "sample": dict,
        "success": dict, "report": dict}
# Bounds a run must hold to count as a success (besides completing): metric -> upper bound.
SUCCESS_METRICS = ("max_position_error_m", "max_attitude_error_deg", "rms_attitude_error_deg")


def _unknown(where: str, keys, known) -> None:
    for k in keys:
        if k not in known:
            raise SpecError(f"{where}{k} is not a key of a campaign spec{' ' + where.rstrip('.') if where else ''} "
                            f"(known: {', '.join(known)})")


def load_spec(path: str | Path) -> CampaignSpec:
    """Read and check a campaign spec (runs are resolved later, by :meth:`CampaignSpec.runs`)."""
    p = Path(path)
    try:
        raw = tomllib.loads(p.read_text())
    except FileNotFoundError:
        raise SpecError(f"{p}: no such campaign spec") from None
    except tomllib.TOMLDecodeError as e:
        raise SpecError(f"{p}: not valid TOML: {e}") from None
    return spec_from_dict(raw, p)


def spec_from_dict(raw: dict, path: Path) -> CampaignSpec:
    _unknown("", raw, _TOP)
    for k, t in _TOP.items():
        if k in raw and not isinstance(raw[k], t):
            raise SpecError(f"{k} = {raw[k]!r} is invalid: must be a {'table' if t is dict else t.__name__}")
    for k in ("name", "scenario"):
        if k not in raw:
            raise SpecError(f"{path}: {k} is missing (a campaign spec needs name and scenario)")
    if not raw["scenario"].strip():
        raise SpecError("scenario = '' is invalid: must name a scenario file (relative to the spec) or a shipped "
                        "scenario")
    name = raw["name"]
    if not name or not all(c.isalnum() or c in "-_." for c in name):
        raise SpecError(f"name = {name!r} is invalid: must be a non-empty word of letters, digits, '-', '_', '.'")
    try:
        scen = sa.locate(raw["scenario"], path.parent)
    except sa.ScenarioError as e:
        raise SpecError(f"scenario = {raw['scenario']!r}: {e}") from None
    fixed = raw.get("set", [])
    if not all(isinstance(t, str) and "=" in t for t in fixed):
        raise SpecError(f"set = {fixed!r} is invalid: must be a list of 'dotted.key=value' strings")

    grid: dict = {}
    for a, v in raw.get("grid", {}).items():
        _check_axis_name(f"grid.{a}", a)
        vals = _grid_values(f"grid.{a}", v)
        grid[a] = [SHORTHANDS[a].check(f"grid.{a}", x) if a in SHORTHANDS else x for x in vals]
        keys = [json.dumps(x, sort_keys=True) for x in grid[a]]
        if len(set(keys)) != len(keys):
            raise SpecError(f"grid.{a} = {v!r} is invalid: repeats a value")

    smp = raw.get("sample", {})
    _unknown("sample.", smp, ("count", "seed", "axes"))
    count, seed = smp.get("count", 1), smp.get("seed", 0)
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= 1_000_000:
        raise SpecError(f"sample.count = {count!r} is invalid: must be an integer within [1, 1000000]")
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63:
        raise SpecError(f"sample.seed = {seed!r} is invalid: must be an integer within [0, 2^63)")
    axes_s = smp.get("axes", {})
    if not isinstance(axes_s, dict):
        raise SpecError(f"sample.axes = {axes_s!r} is invalid: must be a table of distributions")
    if "count" in smp and not axes_s:
        raise SpecError("sample.count is set but sample.axes is empty (nothing to draw)")
    sample = {}
    for a, d in axes_s.items():
        _check_axis_name(f"sample.axes.{a}", a)
        if a in grid:
            raise SpecError(f"sample.axes.{a} is invalid: {a} is already a grid axis")
        sample[a] = _check_distribution(f"sample.axes.{a}", d)
        if a in SHORTHANDS:
            _check_support(f"sample.axes.{a}", SHORTHANDS[a], sample[a])
    if not grid and not sample:
        raise SpecError(f"{path}: no axes (give a [grid] or [sample.axes] table)")

    success = raw.get("success", {})
    _unknown("success.", success, SUCCESS_METRICS)
    for k, v in success.items():
        _number(0.0, None)(f"success.{k}", v)
        if not v > 0:
            raise SpecError(f"success.{k} = {v!r} is invalid: must be > 0")

    rep = raw.get("report", {})
    _unknown("report.", rep, ("map",))
    maps = []
    axes = list(grid) + list(sample)
    for i, m in enumerate(rep.get("map", [])):
        where = f"report.map[{i}]"
        if not isinstance(m, dict):
            raise SpecError(f"{where} = {m!r} is invalid: must be a table")
        _unknown(where + ".", m, ("metric", "x", "y", "percentiles", "title"))
        for k in ("metric", "x"):
            if not isinstance(m.get(k), str):
                raise SpecError(f"{where}.{k} = {m.get(k)!r} is invalid: must be a string")
        for k in ("x", "y"):
            if m.get(k) is not None and m[k] not in axes:
                raise SpecError(f"{where}.{k} = {m[k]!r} is invalid: must be an axis ({', '.join(axes)})")
        pct = m.get("percentiles", [50.0, 90.0, 100.0])
        if (not isinstance(pct, list) or not pct or not all(isinstance(q, (int, float)) and not isinstance(q, bool)
                                                             and 0 <= q <= 100 for q in pct)):
            raise SpecError(f"{where}.percentiles = {pct!r} is invalid: must be numbers within [0, 100]")
        if not isinstance(m.get("title", ""), str):
            raise SpecError(f"{where}.title = {m['title']!r} is invalid: must be a string")
        maps.append(MapSpec(m["metric"], m["x"], m.get("y"), tuple(float(q) for q in pct), m.get("title", "")))
    return CampaignSpec(name=name, path=path, scenario=scen, fixed=tuple(fixed), grid=grid, sample=sample,
                        sample_count=count if sample else 1, sample_seed=seed, success=dict(success),
                        maps=tuple(maps), description=raw.get("description", ""))


def _check_support(where: str, sh: Shorthand, dist: tuple[str, Any]) -> None:
    """Every value a bounded distribution can draw is a valid value of the shorthand: its
    bounds (uniform: lo and hi; integers: lo and hi - 1) and every choice, each checked by
    the shorthand (the error names the bound, its value and the allowed range). A normal
    distribution is unbounded: each draw is checked as it is made."""
    kind, args = dist
    if kind == "choice":
        for i, v in enumerate(args):
            sh.check(f"{where}.choice[{i}]", v)
    elif kind == "uniform":
        sh.check(f"{where}.uniform[0]", args[0])
        sh.check(f"{where}.uniform[1]", args[1])
    elif kind == "integers":
        sh.check(f"{where}.integers[0]", args[0])
        sh.check(f"{where}.integers[1] - 1", args[1] - 1)


def _check_axis_name(where: str, name: str) -> None:
    if name in RESERVED:
        raise SpecError(f"{where} is invalid: {name!r} is a column of the results (reserved)")
    if name in SHORTHANDS:
        return
    if not name or any(not part for part in name.split(".")) or name == "gains":
        raise SpecError(f"{where} is not an axis: shorthands are {', '.join(SHORTHANDS)}; any other axis is a "
                        "scenario field by its dotted path (e.g. wind.mean, radio.latency) or gains.PATH")
