"""``deltaquad reproduce``: the thesis' results, one command.

Runs each experiment in turn, adds its section to the report as soon as it
finishes (``DIR/index.md`` with figures as PNG and SVG, ``DIR/metrics.json``),
and shows progress. ``quick=True`` runs shortened versions (for tests).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Callable

import numpy as np

from .analysis.report import Report, Section, markdown_table

Experiment = Callable[[Path, bool], tuple[Section, dict]]


def workspace_experiment(out: Path, quick: bool) -> tuple[Section, dict]:
    """Thesis 3.2 / fig. 3.3: the Delta's workspace with joint limits."""
    from . import DeltaGeometry, delta
    from .analysis.workspace import workspace
    from .analysis.workspace_plot import plot_workspace

    g = DeltaGeometry()
    ws = workspace(g, spacing=0.008 if quick else 0.004)
    start, end = np.array([0.0, 0.08, -0.18]), np.array([0.0, 0.0, -0.18])
    path = np.linspace(start, end, 81)
    theta = delta.inverse_kinematics(g, path)
    files = plot_workspace(ws, out / "workspace", marks={"move start": start, "move end": end})
    c = ws.cylinder
    m = {
        "workspace": {
            "reachable_volume_m3": ws.volume,
            "cylinder_radius_m": c.radius,
            "cylinder_z_min_m": c.z_min,
            "cylinder_z_max_m": c.z_max,
            "thesis_move_theta_start_deg": np.degrees(theta[0]),
            "thesis_move_theta_end_deg": np.degrees(theta[-1]),
            "thesis_move_max_passive_deg": float(np.degrees(np.abs(delta.passive_angles(g, path)).max())),
        }
    }
    rows = [{"quantity": "reachable volume [L]", "value": ws.volume * 1e3},
            {"quantity": "inscribed cylinder radius [mm]", "value": c.radius * 1e3},
            {"quantity": "cylinder z range [mm]", "value": f"{c.z_min * 1e3:.0f} .. {c.z_max * 1e3:.0f}"},
            {"quantity": "thesis move: theta at start [deg]", "value": str(np.round(np.degrees(theta[0]), 1))},
            {"quantity": "thesis move: theta at end [deg]", "value": str(np.round(np.degrees(theta[-1]), 1))}]
    text = ("Reachability of the reference Delta (assumed geometry, `DeltaGeometry()`), with the actuated limits "
            f"[{np.degrees(g.theta_min):.0f}, {np.degrees(g.theta_max):.0f}] deg and the Bezier flexures' "
            f"+-{np.degrees(g.passive_max):.0f} deg passive travel, and the largest vertical cylinder inside it. "
            "The thesis' move (80 mm lateral offset to below the centre) lies inside.")
    sec = Section("workspace", "Delta workspace (thesis 3.2)", text, [f.name for f in files],
                  [markdown_table(rows)])
    return sec, m


def experiments() -> list[tuple[str, Experiment]]:
    """The experiments, in order, as (name, function)."""
    return [("workspace", workspace_experiment)]


def reproduce(out_dir: str | Path, *, quick: bool = False, progress: bool = True) -> Report:
    """Run every experiment into ``out_dir``; returns the report (already written)."""
    from tqdm import tqdm

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rep = Report(out, "deltaquad: reproduction of Haberfeld 2017",
                 intro=("Each section reproduces part of the thesis with deltaquad's models and states where and "
                        "why the numbers differ. " + ("**Quick mode**: shortened runs." if quick else "")))
    exps = experiments()
    bar = tqdm(exps, desc="reproduce", unit="exp", disable=not progress)
    t0 = time.perf_counter()
    for name, fn in bar:
        bar.set_postfix_str(name)
        sec, m = fn(out, quick)
        rep.add(sec, m)
    rep.metrics["_run"] = {"quick": quick, "wall_time_s": time.perf_counter() - t0}
    rep.write()
    return rep
