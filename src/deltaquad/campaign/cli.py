"""``deltaquad campaign SPEC --out DIR [--scheduler tcp://host:port] [--workers N]``."""

from __future__ import annotations

import argparse
import sys


def add_parser(sub) -> None:
    """Register ``campaign`` on the CLI's subparsers (called by deltaquad.cli)."""
    p = sub.add_parser("campaign", help="run a Monte Carlo campaign on Dask (resumable); write the table and report")
    p.add_argument("spec", help="campaign spec (TOML), e.g. campaigns/smoke.toml")
    p.add_argument("--out", required=True, help="output directory (reused: finished runs are not re-run)")
    p.add_argument("--scheduler", help="Dask scheduler address tcp://host:port (default: a local cluster)")
    p.add_argument("--workers", type=int, default=2, help="local cluster worker processes (default 2)")
    p.add_argument("--no-progress", action="store_true", help="no progress output")
    p.add_argument("--no-report", action="store_true", help="write the table only")
    p.set_defaults(func=_cmd_campaign)


def _cmd_campaign(args: argparse.Namespace) -> int:
    from ..sim.scenario import ScenarioError
    from .engine import run_campaign
    from .spec import SpecError, load_spec

    if args.workers < 1 or args.workers > 1024:
        print(f"deltaquad campaign: --workers = {args.workers} is invalid: must be within [1, 1024]", file=sys.stderr)
        return 2
    if args.scheduler is not None and not args.scheduler.startswith(("tcp://", "tls://", "ws://", "wss://", "inproc://")):
        print(f"deltaquad campaign: --scheduler = {args.scheduler!r} is invalid: must be an address such as "
              "tcp://host:8786", file=sys.stderr)
        return 2
    try:
        spec = load_spec(args.spec)
        r = run_campaign(spec, args.out, scheduler=args.scheduler, workers=args.workers,
                         progress=False if args.no_progress else None, report=not args.no_report)
    except (SpecError, ScenarioError) as e:
        print(f"deltaquad campaign: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"deltaquad campaign: {e}", file=sys.stderr)
        return 2
    ok = int(r.table.column("success").to_pylist().count(True)) if r.total else 0
    print(f"campaign {spec.name}: {r.total} runs ({r.skipped} already done, {r.ran} run now), {r.failed} failed, "
          f"{ok} succeeded, in {r.wall_time_s:.1f} s; wrote {r.results}" + (f" and {r.report}" if r.report else ""))
    return 0
