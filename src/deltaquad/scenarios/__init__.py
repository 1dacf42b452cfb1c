"""The shipped scenario files and the one way to find and read any scenario file.

``find(name)``: a path to a file, or the name of a shipped scenario relative to the
scenario directory, with or without ``.toml`` (``"ch6/6.5-ctf_l1"``, ``"hover"``).
``read(path)``: the file's tables with its ``base`` chain merged in (docs/scenarios.md):
``base = "other.toml"`` (relative to the file) names a file whose tables this one starts
from; the file's own keys override, tables merge key by key, lists (segments, events) are
replaced whole. ``kind(raw)``: ``"mission"`` (a planner mission: a ``[mission]`` table) or
``"flight"`` (a simulator flight).
"""

from __future__ import annotations

import tomllib
from pathlib import Path


class ScenarioFileError(ValueError):
    """A scenario file cannot be found, read or merged with its base."""


def directory() -> Path:
    """Where the shipped scenarios are: beside this module when installed with the
    package, else the source tree's ``scenarios/``."""
    here = Path(__file__).resolve().parent
    if any(here.glob("*/*.toml")) or any(here.glob("*.toml")):
        return here
    return here.parents[2] / "scenarios"


def find(name: str | Path, relative_to: str | Path | None = None) -> Path:
    """The file ``name`` names: an existing path (relative to ``relative_to`` first, if
    given), else a shipped scenario by name. Raises FileNotFoundError naming what was tried."""
    n = Path(name)
    tried = []
    cands = []
    if relative_to is not None and not n.is_absolute():
        cands.append(Path(relative_to) / n)
    cands.append(n)
    root = directory()
    cands += [root / n] if n.suffix == ".toml" else [root / n, root / f"{n}.toml"]  # "6.5-ctf" has a dot
    for c in cands:
        tried.append(str(c))
        if c.is_file():
            return c
    raise FileNotFoundError(f"no scenario file {str(name)!r} (tried {', '.join(tried)}); the shipped ones: "
                            f"{', '.join(shipped()[:6])}, ... (deltaquad.scenarios.shipped())")


def shipped() -> list[str]:
    """Names of the shipped scenarios (relative to :func:`directory`, without ``.toml``);
    files whose name starts with ``_`` are bases, not scenarios."""
    root = directory()
    return sorted(str(p.relative_to(root))[:-len(".toml")] for p in root.rglob("*.toml")
                  if not p.name.startswith("_"))


def _load(path: Path) -> dict:
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as e:
        raise ScenarioFileError(f"{path}: cannot be read: {e}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ScenarioFileError(f"{path}: not valid TOML: {e}") from None


def merge(base: dict, over: dict) -> dict:
    """``over`` on top of ``base``: tables merge key by key, anything else is replaced."""
    out = dict(base)
    for k, v in over.items():
        out[k] = merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def read(path: str | Path, _seen: tuple = ()) -> dict:
    """The file's tables merged onto its ``base`` chain (the ``base`` key removed)."""
    p = Path(path).resolve()
    if p in _seen:
        raise ScenarioFileError(f"{p}: base files form a cycle: {' -> '.join(map(str, (*_seen, p)))}")
    raw = _load(p)
    base = raw.pop("base", None)
    if base is None:
        return raw
    if not isinstance(base, str):
        raise ScenarioFileError(f"{p}: base = {base!r} is invalid: must be a file name (relative to the file)")
    bp = p.parent / base
    if not bp.is_file():
        raise ScenarioFileError(f"{p}: base = {base!r} is invalid: no file {bp}")
    return merge(read(bp, (*_seen, p)), raw)


def kind(raw: dict) -> str:
    """``"mission"`` for a planner mission (it has a ``[mission]`` table), else ``"flight"``."""
    return "mission" if isinstance(raw.get("mission"), dict) else "flight"


def mission_kind(raw: dict) -> str:
    """A mission's planner: ``"planar"`` (thesis 6.2: a planar quad with a two-link arm,
    ``arm.type = "planar_two_link"``) or ``"vehicle"`` (the quad with its Delta in 3-D:
    planned, then flown)."""
    arm = raw.get("arm", {})
    return "planar" if isinstance(arm, dict) and arm.get("type") == "planar_two_link" else "vehicle"


def scenario_name(path: str | Path) -> str:
    """A run's default name: the path relative to the shipped directory, else the stem."""
    p = Path(path).resolve()
    try:
        return str(p.relative_to(directory().resolve()))[:-len(".toml")]
    except ValueError:
        return p.stem


__all__ = ["directory", "find", "shipped", "read", "merge", "kind", "mission_kind", "scenario_name",
           "ScenarioFileError"]
