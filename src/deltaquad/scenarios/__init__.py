"""The scenarios shipped with deltaquad, found by name or by path.

The repository's top-level ``scenarios/`` directory is installed into the package as
``deltaquad/scenarios/`` (pyproject ``[tool.scikit-build] wheel.packages``), so the same
names work from a source checkout (editable install: the files are read where they are
edited) and from a wheel. :func:`find` is the one place that resolves a scenario:

>>> find("hover")                     # doctest: +SKIP
PosixPath('.../deltaquad/scenarios/hover.toml')
>>> find("ch6/6.5-ctf_l1.toml")       # doctest: +SKIP
>>> find("./my_run.toml")             # a file of the user's, as given

Lookups go through :mod:`importlib.resources`, never through ``__file__``.
"""

from __future__ import annotations

import importlib.resources
from pathlib import Path

SUFFIX = ".toml"


class ScenarioNotFound(FileNotFoundError):
    """Neither a file nor a shipped scenario of that name."""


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


def find(name_or_path: str | Path) -> Path:
    """The scenario file (or directory of scenarios) ``name_or_path`` names.

    An existing path (absolute, or relative to the working directory) is returned as
    given. Otherwise it is a shipped scenario's name relative to ``scenarios/``, with or
    without ``.toml`` (``"hover"``, ``"ch6_2/fig6_11"``) or a shipped directory
    (``"ch6"``). Raises :class:`ScenarioNotFound` naming the value and the shipped names.
    """
    p = Path(name_or_path)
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
    """Every shipped scenario file, as its name relative to ``scenarios/`` (sorted)."""
    out: list[str] = []

    def walk(t, prefix: str) -> None:
        for c in t.iterdir():
            if c.is_dir() and not c.name.startswith(("_", ".")):
                walk(c, f"{prefix}{c.name}/")
            elif c.is_file() and c.name.endswith(SUFFIX):
                out.append(prefix + c.name)

    walk(_root(), "")
    return sorted(out)


__all__ = ["find", "names", "ScenarioNotFound"]
