"""Figure of a flown pick-and-place mission: the 3-D paths of the vehicle, the end effector
and the object among the shelves and the obstacle (left), and below each other over
reference time the vehicle's position error, the end-effector world error and the object's
height, with the legs marked (shaded alternately, named at the top) and the grasp and
place windows (green)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from ...plan.pick_place import MissionPlan


def _box3d(ax, lo, hi, color, alpha=0.25) -> None:
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    x0, y0, z0 = lo
    x1, y1, z1 = hi
    v = np.array([[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0],
                  [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]])
    faces = [[v[i] for i in f] for f in ((0, 1, 2, 3), (4, 5, 6, 7), (0, 1, 5, 4), (2, 3, 7, 6), (1, 2, 6, 5),
                                         (0, 3, 7, 4))]
    ax.add_collection3d(Poly3DCollection(faces, facecolor=color, edgecolor="0.3", linewidth=0.4, alpha=alpha))


def _legs(ax, mp: MissionPlan, top: bool) -> None:
    for k, leg in enumerate(mp.legs):
        if k % 2:
            ax.axvspan(leg.t0, leg.t1, color="0.92", zorder=0)
        if leg.still is not None:
            ax.axvspan(*leg.still, color="tab:green", alpha=0.15, zorder=0)
        if top:
            ax.text(0.5 * (leg.t0 + leg.t1), 1.02, leg.name, rotation=60, fontsize=7, ha="left", va="bottom",
                    transform=ax.get_xaxis_transform())


def plot_mission(mp: MissionPlan, flight_dir: str | Path, path: str | Path, arm: str = "delta") -> Path:
    """Draw the mission flown into ``flight_dir`` (its ``mission_watch.npz``) to ``path``;
    ``mp`` holds the references as the arm flew them (``sim.mission.flown_plan``), and the
    title names the arm when it is not the Delta the mission's title speaks of."""
    flight_dir, path = Path(flight_dir), Path(path)
    with np.load(flight_dir / "mission_watch.npz") as d:
        w = {k: d[k] for k in d.files}
    mi, ref = mp.mission, mp.reference
    t = w["t"]
    sel = t >= 0
    s_ref = np.column_stack([np.interp(t, ref.t, ref.s_W[:, i]) for i in range(3)])
    x_ref = np.column_stack([np.interp(t, ref.t, ref.x_W[:, i]) for i in range(3)])
    fig = plt.figure(figsize=(14, 7.5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    for name, lo, hi in mi.boxes:
        _box3d(ax, lo, hi, "tab:red" if name == "obstacle" else "tan")
    ax.plot(*ref.s_W.T, "--", color="tab:blue", lw=0.8, label="vehicle reference")
    ax.plot(*w["vehicle"][sel].T, color="tab:blue", lw=1.5, label="vehicle (truth)")
    ax.plot(*w["ee"][sel].T, color="tab:green", lw=1.2, label="end effector")
    ax.plot(*w["obj"][sel].T, color="tab:orange", lw=2, label="object")
    ax.scatter(*mi.object_start, color="tab:orange", marker="s", s=30)
    ax.scatter(*mi.place_target, color="k", marker="x", s=40, label="place target")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    lo = np.min([b[1] for b in mi.boxes] + [w["vehicle"].min(axis=0)], axis=0)
    hi = np.max([b[2] for b in mi.boxes] + [w["vehicle"].max(axis=0)], axis=0)
    ax.set_box_aspect(hi - lo)
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(mi.title if arm == "delta" else f"{mi.title}\n(flown with the {arm} arm)", fontsize=9)
    e_v = 1000 * np.linalg.norm(w["vehicle"] - s_ref, axis=1)
    e_x = 1000 * np.linalg.norm(w["ee"] - x_ref, axis=1)
    axes = [fig.add_subplot(3, 2, k) for k in (2, 4, 6)]
    axes[0].plot(t[sel], e_v[sel], color="tab:blue")
    axes[0].axhline(20, color="k", ls=":", lw=0.8)
    axes[0].set_ylabel("vehicle error [mm]")
    axes[1].plot(t[sel], e_x[sel], color="tab:green")
    axes[1].axhline(5, color="k", ls=":", lw=0.8)
    axes[1].set_ylabel("EE world error [mm]")
    axes[1].set_yscale("log")
    axes[2].plot(t[sel], w["obj"][sel, 2], color="tab:orange", label="object z")
    axes[2].plot(t[sel], w["ee"][sel, 2] - mi.object_size[2] / 2, color="tab:green", lw=0.8, ls="--",
                 label="EE z - half box")
    axes[2].set_ylabel("height [m]")
    axes[2].set_xlabel("reference time [s]")
    axes[2].legend(fontsize=7, loc="upper left")
    try:  # the controller's payload estimate (telemetry), against the object's mass
        from ...sim.logio import read_stream_numpy

        tel = read_stream_numpy(flight_dir, "telemetry")
        settle = float(mi.flight.get("trajectory", {}).get("settle", 1.0))
        tt, pm = tel["t"] - settle, 1000 * tel["payload_mass"]
        ok = (tt >= 0) & np.isfinite(pm)
        if ok.any():
            tw = axes[2].twinx()
            tw.plot(tt[ok], pm[ok], color="tab:purple", lw=0.7, label="payload estimate")
            tw.axhline(1000 * mi.object_mass, color="tab:purple", ls=":", lw=0.8, label="object mass")
            tw.set_ylabel("payload estimate [g]", color="tab:purple")
            tw.legend(fontsize=7, loc="upper right")
    except (FileNotFoundError, OSError, KeyError):
        pass
    # the time axes span at least the first leg: a flight stopped in the settle, or at its
    # end (t[-1] = 0 to round-off, an empty span), is drawn all the same
    t_end = max(float(t[-1]) if len(t) else 0.0, mp.legs[0].t1)
    for k, a in enumerate(axes):
        _legs(a, mp, top=k == 0)
        a.set_xlim(0, t_end)
    fig.subplots_adjust(left=0.02, right=0.98, top=0.88, bottom=0.07, wspace=0.12, hspace=0.3)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


__all__ = ["plot_mission"]
