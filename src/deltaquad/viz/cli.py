"""The visualisation commands of the CLI: ``replay``, ``export-mcap``, ``animate``
(registered on ``deltaquad``'s subparsers by :func:`add_parsers`)."""

from __future__ import annotations

import argparse
import sys
import time


def _fail(cmd: str, e: Exception) -> int:
    print(f"deltaquad {cmd}: {e}", file=sys.stderr)
    return 2


def _cmd_replay(args: argparse.Namespace) -> int:
    from .assets import AssetError
    from .poses import RunError
    from .replay import write_replay

    t0 = time.perf_counter()
    try:
        out = write_replay(args.run_dir, args.out, display_hz=args.display_hz)
    except (RunError, AssetError, ValueError, OSError) as e:
        return _fail("replay", e)
    print(f"replay: wrote {out} ({out.stat().st_size / 1e6:.2f} MB in {time.perf_counter() - t0:.1f} s)")
    return 0


def _cmd_export_mcap(args: argparse.Namespace) -> int:
    from .mcap_export import export_mcap
    from .poses import RunError

    t0 = time.perf_counter()
    try:
        out, counts = export_mcap(args.run_dir, args.out)
    except (RunError, ValueError, OSError) as e:
        return _fail("export-mcap", e)
    print(f"export-mcap: wrote {out} ({out.stat().st_size / 1e6:.2f} MB, {sum(counts.values())} messages on "
          f"{len(counts)} topics in {time.perf_counter() - t0:.1f} s)")
    return 0


def _cmd_animate(args: argparse.Namespace) -> int:
    from .animate import animate
    from .poses import RunError

    t0 = time.perf_counter()
    try:
        res = animate(args.run_dir, args.out, fps=args.fps, speed=args.speed, width=args.width, height=args.height,
                      start=args.start, end=args.end)
    except (RunError, ValueError, OSError) as e:
        return _fail("animate", e)
    print(f"animate: wrote {res.path} ({res.frames} frames, renderer {res.renderer}, "
          f"{time.perf_counter() - t0:.1f} s)")
    return 0


def add_parsers(sub) -> None:
    """Register ``replay``, ``export-mcap`` and ``animate`` on the CLI's subparsers."""
    r = sub.add_parser("replay", help="write a self-contained 3D replay page (HTML) of a run")
    r.add_argument("run_dir", help="a run directory written by `deltaquad run`")
    r.add_argument("--out", required=True, help="output HTML file")
    r.add_argument("--display-hz", type=float, default=50.0, help="display frame rate [Hz] (default 50; the log keeps its rate)")
    r.set_defaults(func=_cmd_replay)
    m = sub.add_parser("export-mcap", help="write a run as MCAP with Foxglove schemas (3D view and plots in Foxglove)")
    m.add_argument("run_dir", help="a run directory written by `deltaquad run`")
    m.add_argument("--out", required=True, help="output .mcap file")
    m.set_defaults(func=_cmd_export_mcap)
    a = sub.add_parser("animate", help="render a run offscreen to MP4 or GIF (MuJoCo's renderer, else matplotlib)")
    a.add_argument("run_dir", help="a run directory written by `deltaquad run`")
    a.add_argument("--out", required=True, help="output file, .mp4 or .gif")
    a.add_argument("--fps", type=float, default=25.0, help="frames per second of the video (default 25)")
    a.add_argument("--speed", type=float, default=1.0, help="simulated seconds per video second (default 1)")
    a.add_argument("--width", type=int, default=640, help="frame width [px] (default 640)")
    a.add_argument("--height", type=int, default=480, help="frame height [px] (default 480)")
    a.add_argument("--start", type=float, default=None, help="first simulated time shown [s] (default: start)")
    a.add_argument("--end", type=float, default=None, help="last simulated time shown [s] (default: end)")
    a.set_defaults(func=_cmd_animate)
