"""Reproduce thesis section 6.2 (figures 6.11–6.15) from ``scenarios/ch6_2``.

``reproduce_6_2(out_dir, quick=False)`` runs the five missions (plus the
kinetic-energy variant of 6.12, see docs/planner.md), writes one PNG and one
SVG figure per run and ``metrics_6_2.json`` into ``out_dir``, and returns the
metrics keyed "6.11" … "6.15".
"""

from __future__ import annotations

import json
from pathlib import Path

from deltaquad.plan.metrics import mission_metrics
from deltaquad.plan.planner import plan
from deltaquad.plan.scenario import load_mission
from deltaquad.scenarios import find

from .figures import plot_mission, save_figure

#: Scenario file per figure (in ``scenarios/ch6_2`` of the repository).
FIGURES = {
    "6.11": "fig6_11.toml",
    "6.12": "fig6_12.toml",
    "6.13": "fig6_13.toml",
    "6.14": "fig6_14.toml",
    "6.15": "fig6_15.toml",
}
#: 6.12 run again with physical kinetic-energy weights (reported under "ke_*").
KINETIC_ENERGY_VARIANT = "fig6_12_kinetic_energy.toml"


def default_scenario_dir() -> Path:
    """The shipped ``scenarios/ch6_2``."""
    return find("ch6_2")


def run_mission(path: str | Path, out_dir: str | Path | None = None, quick: bool = False):
    """Plan one scenario file; optionally save its figure. Returns (mission, result, metrics)."""
    mission = load_mission(path, quick=quick)
    result = plan(mission)
    metrics = mission_metrics(mission, result)
    if out_dir is not None:
        save_figure(plot_mission(mission, result), out_dir, Path(path).stem)
    return mission, result, metrics


def reproduce_6_2(out_dir: str | Path, quick: bool = False, scenario_dir: str | Path | None = None) -> dict:
    """Run thesis fig. 6.11–6.15, write figures (PNG + SVG) and metrics JSON into out_dir.

    ``quick`` uses each file's [quick] overrides (a coarser time step) for
    tests. Returns {"6.11": metrics, …, "6.15": metrics}; see
    :func:`deltaquad.plan.metrics.mission_metrics` for the keys. The 6.12
    entry also carries ``ke_reached``, ``ke_arm_joint_travel_rad``,
    ``ke_quad_travel`` and ``ke_arm_share`` from the same mission with
    kinetic-energy weights.
    """
    sdir = Path(scenario_dir) if scenario_dir is not None else default_scenario_dir()
    if not sdir.is_dir():
        raise ValueError(f"scenario directory {sdir} does not exist")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    metrics: dict[str, dict] = {}
    for key, name in FIGURES.items():
        _, _, metrics[key] = run_mission(sdir / name, out, quick)
    _, _, ke = run_mission(sdir / KINETIC_ENERGY_VARIANT, out, quick)
    for k in ("reached", "arm_joint_travel_rad", "quad_travel", "arm_share"):
        metrics["6.12"][f"ke_{k}"] = ke[k]
    with (out / "metrics_6_2.json").open("w") as fh:
        json.dump(metrics, fh, indent=2, sort_keys=True)
    return metrics
