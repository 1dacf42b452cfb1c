"""Figures in the style of thesis fig. 6.11–6.15 (planar missions).

Quadcopter path, end-effector path, the arm drawn at intervals, start and
goal, and, when the mission has one, the obstacle (solid black) with its
region of influence (dashed).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from deltaquad.plan.mission import Mission
from deltaquad.plan.obstacle import SineCurve
from deltaquad.plan.planner import PlanResult

BODY_HALF_WIDTH = 0.6  # m, half the drawn quadcopter arm span (drawing only)
MIN_SPAN = 10.0  # m, smallest plotted extent per axis


def _draw_obstacles(ax, mission: Mission, xlim: tuple[float, float]) -> None:
    for ob in mission.obstacles:
        shape = ob.obstacle
        if isinstance(shape, SineCurve):
            u = np.linspace(xlim[0], xlim[1], 600)
            f = shape.height(u)
            ax.plot(u, f, "k-", lw=2.5, label="obstacle")
            # Offset curve at distance ρ on the free side: c(u) + ρ ∇d (∇d is the unit normal).
            n = shape.gradient(np.column_stack([u, f]))
            ax.plot(u + ob.influence * n[:, 0], f + ob.influence * n[:, 1], "k--", lw=1,
                    label="region of influence")
        elif shape.dim == 2 and hasattr(shape, "center"):
            c, h = shape.center, shape.half
            ax.add_patch(plt.Rectangle(c - h, *(2 * h), color="k"))
            ax.add_patch(plt.Rectangle(c - h - ob.influence, *(2 * (h + ob.influence)),
                                       fill=False, ls="--", ec="k"))


def _draw_vehicle(ax, mission: Mission, q: np.ndarray, alpha: float) -> None:
    dim, arm = mission.arm.dim, mission.arm
    s = q[:dim]
    chain = s + arm.chain(q[dim:])
    ax.plot(chain[:, 0], chain[:, 1], "-o", color="0.35", lw=1.5, ms=3, alpha=alpha)
    ax.plot([s[0] - BODY_HALF_WIDTH, s[0] + BODY_HALF_WIDTH], [s[1], s[1]], "-", color="tab:blue",
            lw=3, alpha=alpha, solid_capstyle="butt")


def plot_mission(mission: Mission, result: PlanResult, n_poses: int = 8, ax=None):
    """Draw one planar mission; returns the matplotlib Figure."""
    if mission.arm.dim != 2:
        raise ValueError(f"plot_mission draws planar missions; arm dim = {mission.arm.dim}")
    fig = ax.figure if ax is not None else plt.figure(figsize=(7.5, 5.5))
    ax = ax if ax is not None else fig.add_subplot(111)
    dim = mission.arm.dim
    s, x = result.q[:, :dim], result.x
    pts = np.vstack([s, x, mission.position.goal[None, :]])
    lo, hi = pts.min(axis=0) - 1.5, pts.max(axis=0) + 1.5
    widen = np.maximum(0.0, MIN_SPAN - (hi - lo)) / 2.0  # keep some context around short paths
    lo, hi = lo - widen, hi + widen
    _draw_obstacles(ax, mission, (lo[0], hi[0]))
    for k in np.linspace(0, len(result.q) - 1, n_poses).round().astype(int):
        _draw_vehicle(ax, mission, result.q[k], alpha=0.35 + 0.65 * k / max(1, len(result.q) - 1))
    ax.plot(s[:, 0], s[:, 1], "-", color="tab:blue", lw=1.5, label="quadcopter")
    ax.plot(x[:, 0], x[:, 1], "-", color="tab:red", lw=1.5, label="end-effector")
    ax.plot(*x[0], "o", color="tab:green", label="start")
    ax.plot(*mission.position.goal, "*", color="tab:red", ms=14, label="goal")
    for t, text in result.events:
        if "dropped" in text:
            k = int(round(t / mission.settings.dt))
            ax.plot(*x[k], "X", color="k", ms=9, label="configuration task dropped")
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    # the thesis' 6.2 missions are in abstract units (its figures have no unit); so are ours
    ax.set_xlabel("x [thesis' units]")
    ax.set_ylabel("y [thesis' units]")
    ax.set_title(f"Fig. {mission.name}: {mission.title}\nstatus: {result.status}", fontsize=10)
    ax.legend(loc="best", fontsize=7)
    ax.grid(True, lw=0.3)
    return fig


def save_figure(fig, out_dir: str | Path, stem: str) -> list[Path]:
    """Write ``stem``.png and ``stem``.svg into out_dir; returns the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / f"{stem}.png", out / f"{stem}.svg"]
    fig.savefig(paths[0], dpi=150, bbox_inches="tight")
    fig.savefig(paths[1], bbox_inches="tight")
    plt.close(fig)
    return paths
