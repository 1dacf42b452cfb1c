"""What a run may claim: the output directory it owns and metrics that are plain,
strict JSON.

- :func:`prepare_out`: ``--out`` must be empty or absent; a previous run there is
  replaced only with ``overwrite`` (cleared first, so no part of the old log survives
  next to the new one), and a directory that is not a run is never cleared.
- :func:`strict_json`: NaN and infinities become ``null`` (strict JSON readers reject
  them); ``json.dumps(..., allow_nan=False)`` then guarantees it.
"""

from __future__ import annotations

import errno
import json
import math
import shutil
from pathlib import Path

import numpy as np

from .scenario import ScenarioError

#: Files and directories a run writes into its --out directory; a directory holding
#: only these (and at least ``metrics.json`` or ``log``) is a previous run.
RUN_ENTRIES = ("log", "metrics.json")


class OutputDirError(ScenarioError):
    """--out cannot be used: not empty, not a run directory, or not writable."""


def _is_run_dir(p: Path) -> bool:
    return (p / "metrics.json").is_file() or (p / "log").is_dir()


def prepare_out(out: str | Path, overwrite: bool = False) -> Path:
    """Create ``out`` (or clear a previous run there with ``overwrite``); OutputDirError else."""
    p = Path(out)
    try:
        if p.exists() and not p.is_dir():
            raise OutputDirError(f"--out {str(p)!r} is a file, not a directory")
        if p.is_dir() and any(p.iterdir()):
            if not overwrite:
                raise OutputDirError(f"--out {str(p)!r} is not empty (a previous run?): give --overwrite to "
                                     "replace it, or choose another directory")
            if not _is_run_dir(p):
                raise OutputDirError(f"--out {str(p)!r} is not empty and does not look like a run directory "
                                     f"(no {' or '.join(RUN_ENTRIES)}): not cleared, even with --overwrite")
            for c in p.iterdir():
                if c.is_dir() and not c.is_symlink():
                    shutil.rmtree(c)
                else:
                    c.unlink()
        p.mkdir(parents=True, exist_ok=True)
        probe = p / ".write-test"
        probe.write_bytes(b"")
        probe.unlink()
    except OutputDirError:
        raise
    except OSError as e:
        raise OutputDirError(os_error_message(p, e)) from None
    return p


def os_error_message(p: Path, e: OSError) -> str:
    """A one-line message for a file-system error under --out."""
    if e.errno == errno.ENOSPC:
        why = "the disk is full"
    elif e.errno in (errno.EACCES, errno.EPERM):
        why = "permission denied"
    elif e.errno == errno.EROFS:
        why = "read-only file system"
    else:
        why = e.strerror or str(e)
    where = f" ({e.filename})" if getattr(e, "filename", None) else ""
    return f"--out {str(p)!r} cannot be written: {why}{where}"


def strict_json(obj):
    """``obj`` with every non-finite float replaced by None (recursively)."""
    if isinstance(obj, dict):
        return {k: strict_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [strict_json(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def dumps(metrics: dict) -> str:
    """Strict JSON text of ``metrics`` (no NaN, no Infinity)."""
    return json.dumps(strict_json(metrics), indent=2, allow_nan=False)
