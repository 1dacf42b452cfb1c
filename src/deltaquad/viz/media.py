"""A run's animation and replay page, side by side in a report directory (used by the
``deltaquad reproduce`` report; any study can call it)."""

from __future__ import annotations

from pathlib import Path

from .animate import animate
from .replay import write_replay


def run_media(run_dir: str | Path, out_dir: str | Path, stem: str, *, start: float | None = None,
              end: float | None = None, speed: float = 1.0, quick: bool = False) -> dict:
    """Write ``out_dir/<stem>.gif`` (the run from ``start`` to ``end`` [s], ``speed`` sim
    seconds per video second) and ``out_dir/<stem>.html`` (the replay page of the whole
    run); returns {"animation", "replay", "renderer", "frames"} (file names relative to
    ``out_dir``). ``quick``: a small, short GIF (for tests)."""
    out = Path(out_dir)
    fps, size = (6.0, (240, 180)) if quick else (12.0, (480, 360))
    if quick and start is not None:
        end = start + 1.0 if end is None else min(end, start + 1.0)
    anim = animate(run_dir, out / f"{stem}.gif", fps=fps, speed=speed, width=size[0], height=size[1],
                   start=start, end=end)
    page = write_replay(run_dir, out / f"{stem}.html")
    return {"animation": anim.path.name, "replay": page.name, "renderer": anim.renderer, "frames": anim.frames}
