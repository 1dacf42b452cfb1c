"""Command line: ``deltaquad <command> ...``."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

#: Workspace grid spacing bounds [m]: below a millimetre the grid runs to billions of
#: points; above 0.1 m it has fewer points than the workspace has features.
SPACING_MIN, SPACING_MAX = 1e-3, 0.1


def _cmd_workspace(args: argparse.Namespace) -> int:
    from . import DeltaGeometry, delta
    from .analysis.workspace import workspace
    from .analysis.workspace_plot import plot_workspace

    if not (math.isfinite(args.spacing) and SPACING_MIN <= args.spacing <= SPACING_MAX):
        print(f"deltaquad workspace: --spacing {args.spacing!r} is invalid: must be within "
              f"[{SPACING_MIN:g}, {SPACING_MAX:g}] m", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    g = DeltaGeometry()
    print(f"workspace: evaluating reachability (grid {args.spacing * 1000:.1f} mm) ...", flush=True)
    ws = workspace(g, spacing=args.spacing)
    start = np.array([0.0, 0.08, -0.18])
    end = np.array([0.0, 0.0, -0.18])
    path = np.linspace(start, end, 81)
    theta = delta.inverse_kinematics(g, path)  # raises if the thesis move leaves the workspace
    files = plot_workspace(ws, out / "workspace", marks={"move start": start, "move end": end})
    report = {
        "geometry": {k: getattr(g, k) for k in ("base_radius", "platform_radius", "upper_arm", "lower_arm",
                                                 "theta_min", "theta_max", "passive_max")},
        "reachable_volume_m3": ws.volume,
        "cylinder": {"radius_m": ws.cylinder.radius, "z_min_m": ws.cylinder.z_min, "z_max_m": ws.cylinder.z_max,
                     "volume_m3": ws.cylinder.volume},
        "thesis_move": {
            "start_m": start.tolist(), "end_m": end.tolist(),
            "theta_start_deg": np.degrees(theta[0]).tolist(), "theta_end_deg": np.degrees(theta[-1]).tolist(),
            "max_passive_deg": float(np.degrees(np.abs(delta.passive_angles(g, path)).max())),
        },
        "figures": [p.name for p in files],
    }
    (out / "workspace.json").write_text(json.dumps(report, indent=2))
    c = ws.cylinder
    print(f"workspace: reachable volume {ws.volume * 1e6:.0f} cm^3; inscribed cylinder r = {c.radius * 1000:.1f} mm, "
          f"z = {c.z_min * 1000:.0f}..{c.z_max * 1000:.0f} mm")
    print(f"workspace: thesis move theta {np.round(np.degrees(theta[0]), 1)} -> "
          f"{np.round(np.degrees(theta[-1]), 1)} deg; wrote {', '.join(str(out / p.name) for p in files)}")
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from .sim.outcome import OutputDirError
    from .studies.reproduce import reproduce

    try:
        rep = reproduce(args.out, quick=args.quick, progress=not args.no_progress, overwrite=args.overwrite)
    except OutputDirError as e:  # --out (or a run's directory under it) unusable: not empty, not writable
        print(f"deltaquad reproduce: {e}", file=sys.stderr)
        return 2
    print(f"reproduce: wrote {Path(args.out) / 'index.md'} and metrics.json "
          f"({len(rep.sections)} sections, {rep.metrics['_run']['wall_time_s']:.1f} s)")
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="deltaquad", description=__doc__)
    sub = ap.add_subparsers(dest="command", required=True)
    w = sub.add_parser("workspace", help="Delta workspace map, inscribed cylinder and figure")
    w.add_argument("--out", required=True, help="output directory")
    w.add_argument("--spacing", type=float, default=0.004, help="grid spacing [m] (default 0.004)")
    w.set_defaults(func=_cmd_workspace)
    r = sub.add_parser("reproduce", help="reproduce the thesis' results into a report (index.md, figures, metrics)")
    r.add_argument("--out", required=True, help="output directory")
    r.add_argument("--quick", action="store_true", help="shortened runs (for tests)")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    r.add_argument("--overwrite", action="store_true",
                   help="replace an earlier reproduction in --out (a directory holding anything else is refused)")
    r.set_defaults(func=_cmd_reproduce)
    from .run import add_parsers  # `run` (any scenario file) and `plot` (a run's quick look)

    add_parsers(sub)
    from .sim.summary import add_parser as _add_summary  # a run's metrics, finished or partial

    _add_summary(sub)
    from .sim.fault_runs import add_parser as _add_faults  # the fault scenarios and their outcomes

    _add_faults(sub)
    from .viz.cli import add_parsers as _add_viz  # replay, export-mcap, animate

    _add_viz(sub)
    from .campaign.cli import add_parser as _add_campaign

    _add_campaign(sub)
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")  # the commands write figures to files; no display (the library never picks a backend)
    try:
        return int(args.func(args))
    except OSError as e:  # an output path that cannot be written (read-only, full disk, ...)
        where = f" ({e.filename})" if getattr(e, "filename", None) else ""
        print(f"deltaquad {args.command}: cannot write the output: {e.strerror or e}{where}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
