"""The scenarios shipped with deltaquad, and the one way to find and read a scenario file.

The repository's top-level ``scenarios/`` directory is installed into the package as
``deltaquad/scenarios/`` (pyproject ``[tool.scikit-build] wheel.packages``), so the same
names work from a source checkout (editable install: the files are read where they are
edited) and from a wheel. :func:`find` is the one place that resolves a scenario:

>>> find("hover")                     # doctest: +SKIP
PosixPath('.../deltaquad/scenarios/hover.toml')
>>> find("ch6/6.5-ctf_l1")            # doctest: +SKIP
>>> find("./my_run.toml")             # a file of the user's, as given

Lookups go through :mod:`importlib.resources`, never through ``__file__``.

:func:`read` returns a file's tables with its ``base`` chain merged in
(docs/scenarios.md): ``base = "other.toml"`` (relative to the file) names a file whose
tables this one starts from; the file's own keys override, tables merge key by key, lists
(segments, events) are replaced whole. :func:`kind` tells a planner mission (a
``[mission]`` table) from a flight. Files whose name starts with ``_`` are base files,
not scenarios (:func:`names` leaves them out).
"""

from __future__ import annotations

import importlib.resources
import tomllib
from pathlib import Path

SUFFIX = ".toml"


class ScenarioNotFound(FileNotFoundError):
    """Neither a file nor a shipped scenario of that name."""


class ScenarioFileError(ValueError):
    """A scenario file cannot be read or merged with its base."""


def _root():
    """The shipped scenarios' directory (a Traversable; several directories in an
    editable install, merged)."""
    return importlib.resources.files(__name__)


def _concrete(t) -> Path:
    """A shipped file or directory as a filesystem path (wheels install unzipped)."""
    if not hasattr(t, "__fspath__"):
        raise ScenarioNotFound(f"{t} is not on the filesystem (a zipped install is not supported)")
    return Path(t)


def _shipped(name: str):
    t = _root()
    for part in Path(name).parts:
        t = t.joinpath(part)
    return t


def find(name_or_path: str | Path, relative_to: str | Path | None = None) -> Path:
    """The scenario file (or directory of scenarios) ``name_or_path`` names.

    An existing path (relative to ``relative_to`` first when given, then as given) is
    returned as such. Otherwise it is a shipped scenario's name relative to
    ``scenarios/``, with or without ``.toml`` (``"hover"``, ``"ch6_2/fig6_11"``) or a
    shipped directory (``"ch6"``). Raises :class:`ScenarioNotFound` naming the value and
    the shipped names.
    """
    p = Path(name_or_path)
    if relative_to is not None and not p.is_absolute() and (Path(relative_to) / p).exists():
        return Path(relative_to) / p
    if p.exists():
        return p
    name = str(name_or_path)
    if name.startswith("scenarios/"):  # a repository-relative path, outside the repository
        name = name[len("scenarios/"):]
    for cand in (name, name + SUFFIX) if not name.endswith(SUFFIX) else (name,):
        t = _shipped(cand)
        if t.is_file() or t.is_dir():
            return _concrete(t)
    all_names = names()
    top = [n for n in all_names if "/" not in n]
    dirs = sorted({n.split("/")[0] + "/" for n in all_names if "/" in n})
    raise ScenarioNotFound(f"scenario {str(name_or_path)!r} is invalid: it is neither an existing file nor a "
                           f"shipped scenario (shipped: {', '.join(top + dirs)}; "
                           "`deltaquad.scenarios.names()` lists every file)")


def names() -> list[str]:
    """Every shipped scenario file, as its name relative to ``scenarios/`` (sorted), base
    files (``_*.toml``) left out."""
    out: list[str] = []

    def walk(t, prefix: str) -> None:
        for c in t.iterdir():
            if c.is_dir() and not c.name.startswith(("_", ".")):
                walk(c, f"{prefix}{c.name}/")
            elif c.is_file() and c.name.endswith(SUFFIX) and not c.name.startswith("_"):
                out.append(prefix + c.name)

    walk(_root(), "")
    return sorted(out)


def _load(path: Path) -> dict:
    if path.is_dir():
        raise ScenarioFileError(f"{path}: is a directory, not a scenario file")
    try:
        data = path.read_bytes()
    except OSError as e:
        raise ScenarioFileError(f"{path}: cannot be read: {e.strerror or e}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ScenarioFileError(f"{path}: is not UTF-8 text (byte {e.start}): a binary file?") from None
    if "\x00" in text:
        raise ScenarioFileError(f"{path}: contains NUL bytes: a binary file, not TOML")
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
    """The tables of the file ``path`` names (:func:`find`) merged onto its ``base`` chain
    (the ``base`` key removed)."""
    p = find(path).resolve()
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
    ``arm.type = "planar_two_link"``), ``"vehicle"`` (the quad with its Delta in 3-D:
    planned, then flown) or ``"pick_place"`` (``mission.kind = "pick_place"``: the whole
    pick-and-place job, planned leg by leg, flown and judged; docs/missions.md)."""
    mi = raw.get("mission", {})
    if isinstance(mi, dict) and mi.get("kind") == "pick_place":
        return "pick_place"
    arm = raw.get("arm", {})
    return "planar" if isinstance(arm, dict) and arm.get("type") == "planar_two_link" else "vehicle"


def scenario_name(path: str | Path) -> str:
    """A run's default name: the path below the nearest ``scenarios`` directory without
    ``.toml`` (``"ch6/6.5-ctf_l1"``), else the file's stem."""
    p = Path(path).resolve()
    parts = p.parts
    for i in range(len(parts) - 2, -1, -1):
        if parts[i] == "scenarios":
            rel = "/".join(parts[i + 1:])
            return rel[:-len(SUFFIX)] if rel.endswith(SUFFIX) else rel
    return p.stem


__all__ = ["find", "names", "read", "merge", "kind", "mission_kind", "scenario_name", "ScenarioNotFound",
           "ScenarioFileError"]
