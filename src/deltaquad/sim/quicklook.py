"""The quick-look figure of a flight's run directory: ``quicklook.png`` beside metrics.json.

Six panels over experiment time (t = sim time - settle), from the last second of the
settle hover (shaded, t < 0) to the end: attitude (roll, pitch, yaw) and its command,
position and its setpoint, the arm's joints (measured and commanded) and its end
effector in W, the reaction torque the arm
exerts on the airframe, the motor commands, and the battery (voltage, current). Reads
only the log (``log/<stream>`` and ``log/meta.json``), so ``deltaquad plot RUN_DIR``
redraws it for any finished or cut-short run. matplotlib's backend is the caller's
choice (the CLI picks Agg).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .logio import read_stream_numpy

FIGURE = "quicklook.png"


SETTLE_SHOWN_S = 1.0  # s of the settle hover drawn before t = 0


def _stream(run_dir: Path, name: str, t0: float) -> dict | None:
    """The stream in experiment time (``t`` shifted by -t0), from -SETTLE_SHOWN_S on."""
    try:
        s = read_stream_numpy(run_dir, name)
    except (FileNotFoundError, OSError):
        return None
    if not len(s.get("t", ())):
        return None
    t = s["t"] - t0
    keep = t >= -min(t0, SETTLE_SHOWN_S) - 1e-9
    out = {k: v[keep] for k, v in s.items()}
    out["t"] = t[keep]
    return out if len(out["t"]) else None


def settle_of(run_dir: str | Path) -> float:
    """The run's settle time [s] from its log's metadata (0 when it has none)."""
    meta = Path(run_dir) / "log" / "meta.json"
    try:
        sc = json.loads(meta.read_text()).get("scenario", {})
    except (OSError, ValueError):
        return 0.0
    return float((sc.get("trajectory") or {}).get("settle", 0.0) or 0.0)


def plot_run(run_dir: str | Path, out: str | Path | None = None) -> Path:
    """Draw the quick-look figure of ``run_dir`` into ``out`` (default RUN_DIR/quicklook.png)."""
    import matplotlib.pyplot as plt

    run_dir = Path(run_dir)
    if not (run_dir / "log").is_dir():
        raise FileNotFoundError(f"{run_dir} is not a run directory (no log/ in it)")
    path = Path(out) if out is not None else run_dir / FIGURE
    if path.is_dir() or not path.suffix:
        raise ValueError(f"--out {str(path)!r} is invalid: must be a figure file with its format's extension "
                         "(.png, .svg, .pdf, ...)")
    t0 = settle_of(run_dir)
    arm, tel, ctl, tru, srv, mot, bat = (_stream(run_dir, n, t0) for n in (
        "arm", "telemetry", "control", "truth", "servo", "motors", "battery"))
    fig, ax = plt.subplots(3, 2, figsize=(13, 9.5), sharex=True)
    ax = ax.ravel()
    c3 = ("C0", "C1", "C2")

    a = ax[0]
    if arm is not None:
        for i, k in enumerate(("roll", "pitch", "yaw")):
            a.plot(arm["t"], np.degrees(arm[k]), c3[i], lw=0.9, label=k)
    if tel is not None:
        for i, k in enumerate(("roll", "pitch", "yaw")):
            a.plot(tel["t"], np.degrees(tel[f"att_cmd_{k}"]), c3[i], lw=0.8, ls="--", label=f"{k} command")
    a.set_ylabel("attitude [deg]")
    a.set_title("attitude (solid) and its command (dashed)")

    a = ax[1]
    b = a.twinx()  # z on its own axis: a hover height would flatten x and y
    for i, k in enumerate("xyz"):
        axis = b if k == "z" else a
        if tru is not None:
            axis.plot(tru["t"], tru[f"p{k}"], c3[i], lw=0.9, label=k)
        if ctl is not None:
            axis.plot(ctl["t"], ctl[f"sp_p{k}"], c3[i], lw=0.8, ls="--", label=f"{k} setpoint")
    a.set_ylabel("x, y in W [m]")
    b.set_ylabel("z in W [m] (green)")
    a.set_title("position (solid) and its setpoint (dashed)")

    a = ax[2]
    if srv is not None:
        for i in range(3):
            a.plot(srv["t"], np.degrees(srv[f"theta{i}"]), c3[i], lw=0.9, label=f"joint {i}")
            a.plot(srv["t"], np.degrees(srv[f"goal{i}"]), c3[i], lw=0.8, ls="--")
        a.set_ylabel("arm joints [deg]")
    a.set_title("arm joints (solid) and their goals (dashed)")
    if arm is not None:
        b = a.twinx()
        for i, k in enumerate("xyz"):
            b.plot(arm["t"], arm[f"ee_{k}"] * 1e3, c3[i], lw=0.6, ls=":")
        b.set_ylabel("end effector in W [mm] (dotted)")

    a = ax[3]
    if arm is not None:
        for i, k in enumerate("xyz"):
            a.plot(arm["t"], arm[f"tau_m_{k}"] * 1e3, c3[i], lw=0.9, label=f"about {k}")
    a.set_ylabel("arm reaction torque [mN m]")
    a.set_title("reaction torque on the airframe (body axes)")

    a = ax[4]
    if mot is not None:
        for i in range(4):
            a.plot(mot["t"], mot[f"u{i}"], lw=0.7, label=f"motor {i}")
    a.set_ylabel("motor command [-]")
    a.set_title("motor commands")

    a = ax[5]
    if bat is not None:
        a.plot(bat["t"], bat["voltage"], "C0", lw=0.9, label="voltage")
        a.set_ylabel("battery voltage [V]")
        b = a.twinx()
        b.plot(bat["t"], bat["current"], "C3", lw=0.6, label="current")
        b.set_ylabel("current [A] (red)")
    a.set_title("battery")

    for a in ax:
        if t0 > 0:
            a.axvspan(-min(t0, SETTLE_SHOWN_S), 0.0, color="0.9", zorder=-1)
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=7, loc="best", ncol=2)
        a.grid(alpha=0.3)
    for a in ax[4:]:
        a.set_xlabel("experiment time t [s]" + (f" (shaded: the end of the {t0:g} s settle hover)" if t0 > 0
                                                else ""))
    fig.suptitle(f"{run_dir.name}: quick look", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


__all__ = ["plot_run", "settle_of", "FIGURE"]
