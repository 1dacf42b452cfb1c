"""The shelf pick on the planning side: plan, flight reference, figure and metrics files.

``pick_shelf(out_dir, quick=False)`` plans ``scenarios/pick_shelf.toml`` with and
without the shelf term (:func:`deltaquad.studies.shelf_pick.plan.run_pick`), writes
``pick_shelf_reference.npz``, ``pick_shelf.png``/``.svg`` and ``metrics_pick_shelf.json``
and returns the metrics (:func:`deltaquad.studies.shelf_pick.plan.pick_metrics`).
"""

from __future__ import annotations

import json
from pathlib import Path

from .figures import plot_pick
from .plan import pick_metrics, run_pick


def pick_shelf(out_dir: str | Path, quick: bool = False) -> dict:
    """Plan, retime, check and draw the shelf pick; write the npz, figure (PNG + SVG) and
    ``metrics_pick_shelf.json`` into out_dir; return the metrics (see :func:`pick_metrics`).

    The plan takes well under a second, so ``quick`` only skips the SVG and
    lowers the PNG resolution.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    run = run_pick()
    metrics = pick_metrics(run)
    run.reference.save(out / "pick_shelf_reference.npz")
    fig = plot_pick(run)
    fig.savefig(out / "pick_shelf.png", dpi=70 if quick else 150)
    if not quick:
        fig.savefig(out / "pick_shelf.svg")
    import matplotlib.pyplot as plt

    plt.close(fig)
    with (out / "metrics_pick_shelf.json").open("w") as fh:
        json.dump(metrics, fh, indent=2, sort_keys=True)
    return metrics
