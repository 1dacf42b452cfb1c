"""Figure of a Delta workspace: side slices, a top slice, the cylinder profile."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .workspace import Workspace

# Core status codes -> colours (reachable, joint limit, passive limit, out of reach).
_COLOURS = {0: "#2b8cbe", 3: "#fdae6b", 4: "#d7301f", 2: "#f0f0f0", 5: "#636363", 1: "#000000"}
_LABELS = {0: "reachable", 3: "actuated-joint limit", 4: "passive-joint limit", 2: "out of reach"}


def _rgb(codes: np.ndarray) -> np.ndarray:
    from matplotlib.colors import to_rgb

    img = np.ones(codes.shape + (3,))
    for c, col in _COLOURS.items():
        img[codes == c] = to_rgb(col)
    return img


def plot_workspace(ws: Workspace, path_stem: Path, *, marks: dict[str, np.ndarray] | None = None) -> list[Path]:
    """Write ``<stem>.png`` and ``<stem>.svg``; returns the paths. ``marks`` are labelled points in D [m]."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Patch, Rectangle

    mm = 1000.0
    cyl = ws.cylinder
    fig, axes = plt.subplots(1, 4, figsize=(17, 4.4))
    ext_x = [ws.x[0] * mm, ws.x[-1] * mm]
    ext_z = [ws.z[0] * mm, ws.z[-1] * mm]
    iy0 = int(np.argmin(np.abs(ws.y)))
    ix0 = int(np.argmin(np.abs(ws.x)))
    zmid = 0.5 * (cyl.z_min + cyl.z_max)
    iz = int(np.argmin(np.abs(ws.z - zmid)))
    panels = [
        (axes[0], ws.codes[:, iy0, :].T, ext_x + ext_z, "x [mm]", "z [mm]", "side slice y = 0"),
        (axes[1], ws.codes[ix0, :, :].T, ext_x + ext_z, "y [mm]", "z [mm]", "side slice x = 0"),
        (axes[2], ws.codes[:, :, iz].T, ext_x + ext_x, "x [mm]", "y [mm]", f"top slice z = {ws.z[iz] * mm:.0f} mm"),
    ]
    for ax, c, ext, xl, yl, title in panels:
        ax.imshow(_rgb(c), origin="lower", extent=ext, interpolation="nearest", aspect="equal")
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.set_title(title)
    # Crop to the part of the grid where the loop closes at all, plus a margin.
    closes = ws.codes != 2
    if closes.any():
        ix = np.where(closes.any(axis=(1, 2)))[0]
        iy = np.where(closes.any(axis=(0, 2)))[0]
        izs = np.where(closes.any(axis=(0, 1)))[0]
        pad = 0.02 * mm
        xr = (ws.x[ix[0]] * mm - pad, ws.x[ix[-1]] * mm + pad)
        yr = (ws.y[iy[0]] * mm - pad, ws.y[iy[-1]] * mm + pad)
        zr = (ws.z[izs[0]] * mm - pad, min(ws.z[izs[-1]] * mm + pad, 0.0))
        for ax, (a, b) in zip(axes[:3], ((xr, zr), (yr, zr), (xr, yr))):
            ax.set_xlim(*a)
            ax.set_ylim(*b)
    for ax in axes[:2]:
        ax.add_patch(Rectangle((-cyl.radius * mm, cyl.z_min * mm), 2 * cyl.radius * mm, cyl.height * mm,
                               fill=False, ec="k", lw=1.5, ls="--"))
    axes[2].add_patch(Circle((0, 0), cyl.radius * mm, fill=False, ec="k", lw=1.5, ls="--"))
    if marks:
        for name, p in marks.items():
            p = np.asarray(p) * mm
            axes[1].plot(p[1], p[2], "k^", ms=7)
            axes[1].annotate(name, (p[1], p[2]), textcoords="offset points", xytext=(-10, 8), fontsize=8,
                             rotation=30)
            axes[2].plot(p[0], p[1], "k^", ms=7)
    ok = ws.slice_radius >= 0
    axes[3].plot(ws.slice_radius[ok] * mm, ws.slice_z[ok] * mm, "-", color="#2b8cbe", label="largest disc r(z)")
    axes[3].add_patch(Rectangle((0, cyl.z_min * mm), cyl.radius * mm, cyl.height * mm, fill=False, ec="k", ls="--",
                                label=f"cylinder r = {cyl.radius * mm:.0f} mm, h = {cyl.height * mm:.0f} mm"))
    axes[3].set_xlabel("radius [mm]")
    axes[3].set_ylabel("z [mm]")
    axes[3].set_title("inscribed vertical cylinder")
    axes[3].legend(fontsize=8, loc="lower right")
    axes[3].set_xlim(left=0)
    # the legend names only what the three slices show
    shown = set(np.unique(np.concatenate([c.ravel() for _, c, *_ in panels])).tolist())
    fig.legend(handles=[Patch(color=_COLOURS[c], label=lab) for c, lab in _LABELS.items() if c in shown],
               loc="lower center", ncol=4, fontsize=9)
    fig.suptitle(f"Delta workspace with joint limits (reachable volume {ws.volume * 1e6:.0f} cm$^3$)")
    fig.tight_layout(rect=(0, 0.07, 1, 0.95))
    out = []
    for ext in ("png", "svg"):
        p = Path(f"{path_stem}.{ext}")
        fig.savefig(p, dpi=130)
        out.append(p)
    plt.close(fig)
    return out
