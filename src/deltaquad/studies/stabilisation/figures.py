"""Figures of thesis 6.1 (fig. 6.2-6.10), titled like the thesis, PNG + SVG.

Attitude plots show both tilt axes under their real names: roll (about body x, the axis
the base move excites; the thesis calls it "pitch" in its frame) and pitch (about body y).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import runs

_COLORS = {"baseline": "tab:red", "ctf": "tab:blue", "ctf_l1": "tab:green", "parallel": "tab:green",
           "serial": "tab:purple"}
_LABELS = {"baseline": "baseline (PI/PID)", "ctf": "CTF", "ctf_l1": "CTF + L1", "parallel": "parallel (Delta)",
           "serial": "serial"}


def _save(fig, out: Path, stem: str) -> list[str]:
    names = []
    for ext in ("png", "svg"):
        fig.savefig(out / f"{stem}.{ext}", dpi=110 if ext == "png" else None)
        names.append(f"{stem}.{ext}")
    import matplotlib.pyplot as plt

    plt.close(fig)
    return names


def fig_6_2(out: Path, flown: dict | None, path: str = "base", stem: str = "fig6_2", figure: str = "6.2") -> list[str]:
    """Workspace (platform path in D) and joint-space trajectories: reference and flown."""
    import matplotlib.pyplot as plt

    from deltaquad import DeltaGeometry, delta

    t = np.arange(0.0, 6.0, 0.002)
    p, _, _ = runs.platform_reference(path, t)
    th = np.degrees(delta.inverse_kinematics(DeltaGeometry(), p))
    fig = plt.figure(figsize=(10, 4))
    if path == "base":
        ax = fig.add_subplot(1, 2, 1)
        ax.plot(1e3 * p[:, 1], 1e3 * p[:, 2], "k-", lw=2, label="reference")
        if flown is not None:
            ax.plot(flown["p_D_mm"][:, 1], flown["p_D_mm"][:, 2], "g--", label="flown (truth)")
        ax.set_xlabel("y_D [mm]")
        ax.set_ylabel("z_D [mm]")
        ax.set_aspect("equal", adjustable="datalim")
    else:
        ax = fig.add_subplot(1, 2, 1, projection="3d")
        ax.plot(1e3 * p[:, 0], 1e3 * p[:, 1], 1e3 * p[:, 2], "k-", lw=2, label="reference")
        if flown is not None:
            q = flown["p_D_mm"]
            ax.plot(q[:, 0], q[:, 1], q[:, 2], "g--", label="flown (truth)")
        ax.set_xlabel("x_D [mm]")
        ax.set_ylabel("y_D [mm]")
        ax.set_zlabel("z_D [mm]")
    ax.set_title("workspace (platform in D)")
    ax.legend(fontsize=8)
    ax = fig.add_subplot(1, 2, 2)
    for i in range(3):
        ax.plot(t, th[:, i], f"C{i}-", label=f"theta_{i + 1} reference")
        if flown is not None:
            ax.plot(flown["t"], flown["theta_deg"][:, i], f"C{i}--", lw=1, label=f"theta_{i + 1} flown")
    ax.set_xlabel("t [s] (experiment time, after the settle hover)")
    ax.set_ylabel("joint angle [deg]")
    ax.set_title("joint space")
    ax.legend(fontsize=7, ncol=2)
    fig.suptitle(f"Figure {figure}: {runs.TITLES[figure]}")
    fig.tight_layout()
    return _save(fig, out, stem)


def fig_attitude(out: Path, figure: str, series: dict[str, dict], note: str = "", stem: str | None = None) -> list[str]:
    """Roll (excited axis; thesis 'pitch') and pitch of each variant against time."""
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for v, s in series.items():
        kw = {"color": _COLORS.get(v), "label": _LABELS.get(v, v), "lw": 1.2}
        axs[0].plot(s["t"], s["roll_deg"], **kw)
        axs[1].plot(s["t"], s["pitch_deg"], **kw)
    axs[0].set_ylabel("roll error [deg]\n(excited axis; thesis 'pitch')")
    axs[1].set_ylabel("pitch error [deg]\n(about body y)")
    axs[1].set_xlabel("t [s] (experiment time, after the settle hover)")
    for ax in axs:
        ax.axvline(runs.MOVE_T0, color="0.6", lw=0.8, ls=":")
        ax.grid(alpha=0.3)
    axs[0].legend(fontsize=8)
    fig.suptitle(f"Figure {figure}: {runs.TITLES[figure]}" + (f"\n{note}" if note else ""), fontsize=10)
    fig.tight_layout()
    return _save(fig, out, stem or f"fig{figure.replace('.', '_')}")


def fig_6_7(out: Path, parallel: dict, serial: dict | None, analytic: dict) -> list[str]:
    """tau_m about body x (roll; thesis 'pitch' axis): flown parallel, serial flown or model."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(parallel["t"], parallel["tau_m_mNm"][:, 0], color=_COLORS["parallel"], lw=1,
            label="parallel, flown (tau_m x)")
    ta = analytic["t"] + runs.MOVE_T0
    ax.plot(ta, analytic["parallel_mNm"][:, 0], "k--", lw=1.2, label="parallel, model on the reference path")
    if serial is not None:
        ax.plot(serial["t"], serial["tau_m_mNm"][:, 0], color=_COLORS["serial"], lw=1, label="serial, flown")
    ax.plot(ta, analytic["serial_mNm"][:, 0], color=_COLORS["serial"], ls="--", lw=1.2,
            label="serial (compact, elbow servo on the arm), model on the reference path")
    ax.set_xlabel("t [s] (experiment time, after the settle hover)")
    ax.set_ylabel("tau_m about body x [mN m]")
    ax.axvline(runs.MOVE_T0, color="0.6", lw=0.8, ls=":")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(f"Figure 6.7: {runs.TITLES['6.7']}", fontsize=10)
    fig.tight_layout()
    return _save(fig, out, "fig6_7")


def fig_sensitivity(out: Path, rows: list[dict]) -> list[str]:
    """Serial/parallel ratio of the peak torque change by design, duration and definition."""
    import matplotlib.pyplot as plt

    from .serial_vs_parallel import DEFINITIONS, DESIGNS, DURATIONS

    fig, axs = plt.subplots(1, len(DURATIONS), figsize=(12, 4), sharey=True)
    x = np.arange(len(DESIGNS))
    wdt = 0.8 / len(DEFINITIONS)
    for k, T in enumerate(DURATIONS):
        ax = axs[k]
        for j, d in enumerate(DEFINITIONS):
            vals = [next(r["ratio_peak_torque_change"] for r in rows if r["design"] == n and
                         r["move_duration_s"] == T and r["torque_definition"] == d) for n in DESIGNS]
            ax.bar(x + (j - 1.5) * wdt, vals, wdt, label=d)
        ax.axhline(6.0, color="k", ls="--", lw=0.8)
        ax.axhline(1.0, color="0.5", lw=0.6)
        ax.set_xticks(x, [n.replace("+", "\n+") for n in DESIGNS], fontsize=6, rotation=60)
        ax.set_title(f"move {T:g} s", fontsize=9)
        ax.set_yscale("log")
    axs[0].set_ylabel("serial / parallel, peak tau_m change")
    axs[0].legend(fontsize=7, title="torque definition", title_fontsize=7)
    axs[-1].text(len(DESIGNS) - 1, 6.3, "thesis ~6x", fontsize=7, ha="right")
    fig.suptitle("Parallel vs serial: which comparison gives the thesis' 6x (model, same path, same servos)",
                 fontsize=10)
    fig.tight_layout()
    return _save(fig, out, "fig6_7_sensitivity")
