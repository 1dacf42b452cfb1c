"""Figure of the shelf pick: side (x–z) and top (x–y) views, clearance and limits over time.

Views: the shelf (grey), its clearance zone for the quad's CoM (dashed: the
shelf grown by the quad's box and the margin), the object (orange), the
flight reference of the quad CoM (blue), the plan without the obstacle term
(red, dotted), the end-effector path (green) and, at intervals, the quad's
box (rotor discs included) and the three Delta arms. Below: the quad–shelf
gap with the required margin, and the joint angles and passive swings with
their limits.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from .plan import PickRun

SNAPSHOTS = 7  # arm drawings along the reference


def _rect(ax, lo, hi, axes, **kw):
    i, j = axes
    ax.add_patch(plt.Rectangle((lo[i], lo[j]), hi[i] - lo[i], hi[j] - lo[j], **kw))


def _view(ax, run: PickRun, axes: tuple[int, int], label: str) -> None:
    sc, ref, free = run.scenario, run.reference, run.free
    i, j = axes
    sh, zone = sc.shelf, sc.zone
    _rect(ax, sh.center - sh.half, sh.center + sh.half, axes, color="0.75", label="shelf")
    _rect(ax, zone.center - zone.half, zone.center + zone.half, axes, fill=False, ls="--",
          ec="k", lw=1, label="clearance zone (CoM)")
    _rect(ax, sc.object_min, sc.object_max, axes, color="tab:orange", label="object")
    ax.plot(free.q[:, i], free.q[:, j], ":", color="tab:red", lw=1.5, label="quad, no obstacle term")
    ax.plot(ref.s_W[:, i], ref.s_W[:, j], "-", color="tab:blue", lw=2, label="quad CoM reference")
    ax.plot(ref.x_W[:, i], ref.x_W[:, j], "-", color="tab:green", lw=1.5, label="end-effector")
    idx = np.linspace(0, len(ref.t) - 1, SNAPSHOTS).astype(int)
    links = sc.arm.links(ref.theta[idx]) + ref.s_W[idx, None, None, :]
    for k, n in enumerate(idx):
        s = ref.s_W[n]
        _rect(ax, s - sc.extent_below, s + sc.extent_above, axes, fill=False, ec="tab:blue",
              lw=0.6, alpha=0.6)
        for arm in links[k]:
            ax.plot(arm[:, i], arm[:, j], "-", color="k", lw=0.8)
        ax.plot([s[i], ref.x_W[n, i]], [s[j], ref.x_W[n, j]], ".", color="k", ms=2)
    ax.plot(*sc.grasp[[i, j]], "x", color="tab:green", ms=8, mew=2, label="grasp point")
    ax.set_xlabel("xyz"[i] + " (W) [m]")
    ax.set_ylabel("xyz"[j] + " (W) [m]")
    ax.set_aspect("equal")
    ax.set_title(label)


def plot_pick(run: PickRun):
    """The 2 × 2 figure of the pick; returns the matplotlib Figure."""
    sc, ref = run.scenario, run.reference
    fig, axs = plt.subplots(2, 2, figsize=(12, 9.5))
    _view(axs[0, 0], run, (0, 2), "side view")
    _view(axs[0, 1], run, (0, 1), "top view")
    axs[0, 0].set_xlim(0.9, 2.6)
    axs[0, 0].set_ylim(0.0, 1.6)
    axs[0, 1].set_xlim(0.9, 2.6)
    axs[0, 1].set_ylim(-0.7, 0.7)
    axs[0, 0].legend(loc="upper left", fontsize=7)
    ax = axs[1, 0]
    ax.plot(ref.t, sc.gap(ref.s_W), color="tab:blue", label="quad–shelf gap (reference)")
    free = run.free
    ax.plot(free.t, sc.gap(free.q[:, :3]), ":", color="tab:red", label="no obstacle term")
    ax.axhline(sc.margin, color="k", ls="--", lw=1, label=f"required {sc.margin:.2f} m")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("gap [m]")
    ax.legend(fontsize=8)
    ax.set_title("clearance")
    ax = axs[1, 1]
    g = sc.arm.geometry
    ax.plot(ref.t, np.degrees(ref.theta), lw=1.5)
    ax.plot(ref.t, np.degrees(np.abs(sc.arm.passive(ref.theta))), "--", lw=1)
    for v, name in ((g.theta_min, "θ limits"), (g.theta_max, None), (g.passive_max, "passive limit")):
        ax.axhline(np.degrees(v), color="k" if name != "passive limit" else "0.4", lw=0.8,
                   ls="-" if name != "passive limit" else ":", label=name)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("deg")
    ax.set_title("joints θ1..3 (solid), passive swings |β1..3| (dashed)")
    ax.legend(fontsize=8)
    fig.suptitle(f"{sc.mission.title}: {run.result.status}, final error "
                 f"{run.result.position_error * 1e3:.2f} mm, min gap {sc.gap(ref.s_W).min():.3f} m")
    fig.tight_layout()
    return fig
