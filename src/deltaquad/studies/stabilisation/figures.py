"""Figures of thesis 6.1 (fig. 6.2-6.10), titled like the thesis, PNG + SVG.

Attitude plots show both tilt axes under their real names: roll (about body x, the axis
the base move excites; the thesis calls it "pitch" in its frame) and pitch (about body y).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import runs

_COLORS = {"baseline": "tab:red", "ctf": "tab:blue", "ctf_l1": "tab:green", "parallel": "tab:green",
           "serial": "tab:purple", "ctf_preview": "tab:cyan", "ctf_l1_preview": "tab:orange", "oracle": "black",
           "oracle_preview": "0.45",
           "ctf_l1_ideal": "tab:olive", "parallel_ideal": "tab:olive", "serial_ideal": "tab:pink"}
_LABELS = {"baseline": "baseline (PI/PID)", "ctf": "CTF", "ctf_l1": "CTF + L1", "parallel": "parallel (Delta)",
           "serial": "serial", "ctf_preview": "CTF, servo-aware + preview + CoM hold", "ctf_l1_preview":
           "CTF + L1, servo-aware + preview + payload + CoM hold", "oracle": "oracle (true reaction, fed ahead)",
           "oracle_preview": "oracle, servo lead (the new controller's arm timing)",
           "ctf_l1_ideal": "CTF + L1, ideal servos", "parallel_ideal": "parallel, ideal servos",
           "serial_ideal": "serial, ideal servos"}
_ZERO_DEG = 1e-6  # below this an angle is numerical zero (the noise-free base move leaves pitch ~1e-13 deg)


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
        ax.plot(1e3 * p[0, 1], 1e3 * p[0, 2], "o", color="tab:blue", ms=8, label="start")
        ax.plot(1e3 * p[-1, 1], 1e3 * p[-1, 2], "s", color="tab:red", ms=8, label="end")
        ax.set_xlabel("y_D [mm]")
        ax.set_ylabel("z_D [mm]")
        ax.set_aspect("equal", adjustable="datalim")
    else:
        ax = fig.add_subplot(1, 2, 1, projection="3d")
        ax.plot(1e3 * p[:, 0], 1e3 * p[:, 1], 1e3 * p[:, 2], "k-", lw=2, label="reference")
        if flown is not None:
            q = flown["p_D_mm"]
            ax.plot(q[:, 0], q[:, 1], q[:, 2], "g--", label="flown (truth)")
        ax.scatter(*(1e3 * p[0]), color="tab:blue", s=50, marker="o", label="start")
        for q0, q1, t0, T in runs.segments(path):
            ax.scatter(*(1e3 * q1), color="tab:red", s=25, marker="s")
        ax.scatter([], [], color="tab:red", s=25, marker="s", label="segment ends (the last: the end)")
        ax.set_xlabel("x_D [mm]")
        ax.set_ylabel("y_D [mm]")
        ax.set_zlabel("z_D [mm]")
    ax.set_title("workspace (platform in D)")
    ax.legend(fontsize=8)
    ax = fig.add_subplot(1, 2, 2)
    # the base move is symmetric about the y-z plane: theta_2 and theta_3 are equal (drawn dashed
    # and dotted so that both show)
    styles = ("-", (0, (6, 3)), (0, (1, 2)))
    widths = (1.6, 2.6, 1.6)
    for i in range(3):
        ax.plot(t, th[:, i], color=f"C{i}", ls=styles[i], lw=widths[i], label=f"theta_{i + 1} reference")
        if flown is not None:
            ax.plot(flown["t"], flown["theta_deg"][:, i], color=f"C{i}", ls="-", lw=0.7, alpha=0.6,
                    label=f"theta_{i + 1} flown")
    if path == "base":
        ax.text(0.98, 0.95, "theta_2 = theta_3 (symmetric move)", transform=ax.transAxes, fontsize=7, ha="right",
                va="top")
    ax.set_xlabel("t [s] (experiment time, after the settle hover)")
    ax.set_ylabel("joint angle [deg]")
    ax.set_title("joint space")
    ax.legend(fontsize=7, ncol=2)
    fig.suptitle(f"Figure {figure}: {runs.TITLES[figure]}")
    fig.tight_layout()
    return _save(fig, out, stem)


def fig_attitude(out: Path, figure: str, series: dict[str, dict], note: str = "", stem: str | None = None) -> list[str]:
    """Roll (excited axis; thesis 'pitch') of each variant against time, linear and |roll| on a
    log scale (so that the small curves stay readable beside the baseline), and pitch unless it
    is numerical zero in every run (then the title says so instead of plotting 1e-13 deg)."""
    import matplotlib.pyplot as plt

    pitch_zero = all(float(np.max(np.abs(s["pitch_deg"]))) < _ZERO_DEG for s in series.values())
    n = 2 if pitch_zero else 3
    fig, axs = plt.subplots(n, 1, figsize=(8, 2.6 * n + 0.6), sharex=True)
    for v, s in series.items():
        kw = {"color": _COLORS.get(v), "label": _LABELS.get(v, v), "lw": 1.2}
        axs[0].plot(s["t"], s["roll_deg"], **kw)
        axs[1].semilogy(s["t"], np.maximum(np.abs(s["roll_deg"]), 1e-5), **kw)
        if not pitch_zero:
            axs[2].plot(s["t"], s["pitch_deg"], **kw)
    axs[0].set_ylabel("roll error [deg]\n(excited axis; thesis 'pitch')")
    axs[1].set_ylabel("|roll error| [deg]\n(log scale)")
    axs[1].set_ylim(1e-4, None)
    if not pitch_zero:
        axs[2].set_ylabel("pitch error [deg]\n(about body y)")
    axs[-1].set_xlabel("t [s] (experiment time, after the settle hover)")
    for ax in axs:
        ax.axvline(runs.MOVE_T0, color="0.6", lw=0.8, ls=":")
        ax.grid(alpha=0.3)
    axs[0].legend(fontsize=8)
    extra = [note] if note else []
    if pitch_zero:
        extra.append("pitch (about body y) is numerical zero in these runs (< 1e-6 deg): not plotted")
    fig.suptitle(f"Figure {figure}: {runs.TITLES[figure]}" + "".join(f"\n{x}" for x in extra), fontsize=10)
    fig.tight_layout()
    return _save(fig, out, stem or f"fig{figure.replace('.', '_')}")


def fig_comparison(out: Path, series: dict[str, dict], stem: str = "fig6_5_comparison") -> list[str]:
    """|excited-axis error| of every controller of 6.5 on one log-scale plot, the oracle's
    included: how far each is from the limit of feedforward with these rotors."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 5.6))
    for v, s in series.items():
        ax.semilogy(s["t"], np.maximum(np.abs(s["roll_deg"]), 1e-5), color=_COLORS.get(v), lw=1.2,
                    label=_LABELS.get(v, v))
    ax.axhline(0.005, color="0.3", lw=0.8, ls="--", label="thesis' stated 0.005 deg (ideal servo)")
    ax.axvline(runs.MOVE_T0, color="0.6", lw=0.8, ls=":")
    ax.set_ylim(1e-4, None)
    ax.set_xlabel("t [s] (experiment time)")
    ax.set_ylabel("|roll error| [deg] (excited axis, log scale)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)  # below: off the curves
    fig.suptitle("Thesis 6.5 conditions (25 g unknown payload): every controller against the oracle", fontsize=10)
    fig.tight_layout()
    return _save(fig, out, stem)


def fig_6_7(out: Path, parallel: dict, serial: dict | None, analytic: dict) -> list[str]:
    """tau_m about body x (roll; thesis 'pitch' axis): flown parallel, serial flown or model;
    absolute above, the change from the move's start below (what the thesis' "0 -> -5 mNm"
    reads). The first and last 0.1 s (the zero-phase filter's edges) are not drawn."""
    import matplotlib.pyplot as plt

    edge = 0.1

    def trim(t, y):
        k = (t >= t[0] + edge) & (t <= t[-1] - edge)
        return t[k], y[k]

    def at_start(t, y):
        return float(np.interp(runs.MOVE_T0, t, y))

    fig, axs = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    ta = analytic["t"] + runs.MOVE_T0
    curves = [(parallel["t"], parallel["tau_m_mNm"][:, 0], dict(color=_COLORS["parallel"], lw=1),
               "parallel, flown (tau_m x)"),
              (ta, analytic["parallel_mNm"][:, 0], dict(color="k", ls="--", lw=1.2),
               "parallel, model on the reference path")]
    if serial is not None:
        curves.append((serial["t"], serial["tau_m_mNm"][:, 0], dict(color=_COLORS["serial"], lw=1), "serial, flown"))
    curves.append((ta, analytic["serial_mNm"][:, 0], dict(color=_COLORS["serial"], ls="--", lw=1.2),
                   "serial (compact, elbow servo on the arm), model on the reference path"))
    for t, y, kw, lab in curves:
        tt, yy = trim(np.asarray(t), np.asarray(y))
        axs[0].plot(tt, yy, label=lab, **kw)
        axs[1].plot(tt, yy - at_start(tt, yy), **kw)
    axs[0].set_ylabel("tau_m about body x [mN m]\n(absolute, weight included)")
    axs[1].set_ylabel("tau_m change since t = 2 s [mN m]\n(thesis: parallel 0 -> -5, serial 0 -> -30)")
    axs[1].set_xlabel("t [s] (experiment time, after the settle hover)")
    for ax in axs:
        ax.axvline(runs.MOVE_T0, color="0.6", lw=0.8, ls=":")
        ax.grid(alpha=0.3)
    axs[0].legend(fontsize=7)
    fig.suptitle(f"Figure 6.7: {runs.TITLES['6.7']}", fontsize=10)
    fig.tight_layout()
    return _save(fig, out, "fig6_7")


def fig_sensitivity(out: Path, rows: list[dict]) -> list[str]:
    """Serial/parallel ratio of the peak torque change by design, duration and definition."""
    import matplotlib.pyplot as plt

    from .serial_vs_parallel import DEFINITIONS, DESIGNS, DURATIONS

    fig, axs = plt.subplots(1, len(DURATIONS), figsize=(13, 5.2), sharey=True)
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
        ax.set_xticks(x, [n.replace("+", "\n+").replace("_", " ") for n in DESIGNS], fontsize=8, rotation=45,
                      ha="right", rotation_mode="anchor")
        ax.set_title(f"move {T:g} s", fontsize=9)
        ax.set_yscale("log")
    axs[0].set_ylabel("serial / parallel, peak tau_m change")
    axs[0].legend(fontsize=7, title="torque definition", title_fontsize=7)
    axs[-1].text(len(DESIGNS) - 1, 6.3, "thesis ~6x", fontsize=7, ha="right")
    fig.suptitle("Parallel vs serial: which comparison gives the thesis' 6x (model, same path, same servos)",
                 fontsize=10)
    fig.tight_layout()
    return _save(fig, out, "fig6_7_sensitivity")
