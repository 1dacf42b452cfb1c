"""``deltaquad replay RUN_DIR --out replay.html``: a self-contained HTML page that replays
a run in 3D (three.js, WebGL).

The page holds everything: the pinned three.js build (deltaquad.viz.assets), the scene's
shapes and the poses of every frame at the display rate, gzip-compressed and base64
encoded, unpacked in the browser (``DecompressionStream``). It opens from disk with no
server and fetches nothing.

Display decimation: poses are the log's own samples taken every ``step`` rows
(``display_hz``, 50 Hz by default), not averaged, so a displayed pose is exactly the
logged one at that time; the log itself is untouched. The plot keeps each display
bin's minimum and maximum of every series, so short peaks stay visible. The rotors turn
at ``ROTOR_VISUAL_SCALE`` of their logged speed (at the true speed, ~100 rev/s, the
blades would alias at any display frame rate); their discs' opacity follows the
logged speed.
"""

from __future__ import annotations

import base64
import gzip
import html
import json
import math
from importlib import resources
from pathlib import Path

import numpy as np

from .assets import AssetError, fetch, three_notice, three_sources
from ..vehicle import QuadParams
from .poses import RunView, load_run, rotor_angles

DISPLAY_HZ = 50.0
#: Displayed rotor rate over the logged one (hover ~700 rad/s shows as ~1.4 rev/s).
ROTOR_VISUAL_SCALE = 1.0 / 80.0


class _Blob:
    """Arrays packed into one binary buffer (8-byte aligned), referenced from the JSON."""

    def __init__(self) -> None:
        self.parts: list[bytes] = []
        self.size = 0

    def add(self, a: np.ndarray, dtype=np.float32) -> dict:
        data = np.ascontiguousarray(np.asarray(a, dtype=dtype)).tobytes()
        ref = {"offset": self.size, "count": int(np.asarray(a).size), "type": "f64" if dtype == np.float64 else "f32"}
        pad = (-len(data)) % 8
        self.parts.append(data + b"\0" * pad)
        self.size += len(data) + pad
        return ref

    def bytes(self) -> bytes:
        return b"".join(self.parts)


def display_indices(t: np.ndarray, display_hz: float) -> np.ndarray:
    """Row indices shown: every ``step``-th row (step = log rate / display rate, >= 1), the last row included."""
    if not (math.isfinite(display_hz) and display_hz > 0):
        raise ValueError(f"display_hz = {display_hz} is invalid: must be a finite rate > 0 Hz")
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    step = max(1, int(round(1.0 / (display_hz * dt))))
    idx = np.arange(0, len(t), step)
    if idx[-1] != len(t) - 1:
        idx = np.append(idx, len(t) - 1)
    return idx


def envelope(t: np.ndarray, x: np.ndarray, edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Min and max of x in each bin [edges[i], edges[i+1]): times (2M,) and values (2M,)
    (min first, max second at each bin's start time); empty bins are NaN."""
    k = np.searchsorted(edges, t, side="right") - 1
    M = len(edges) - 1
    ok = (k >= 0) & (k < M) & np.isfinite(x)
    lo = np.full(M, np.inf)
    hi = np.full(M, -np.inf)
    np.minimum.at(lo, k[ok], x[ok])
    np.maximum.at(hi, k[ok], x[ok])
    lo[~np.isfinite(lo)] = np.nan
    hi[~np.isfinite(hi)] = np.nan
    tt = np.repeat(edges[:-1], 2)
    return tt, np.column_stack([lo, hi]).ravel()


def attitude_error_deg(run: RunView) -> tuple[np.ndarray, np.ndarray, str]:
    """Attitude error [deg] (N,3) at the arm stream's times: the rotation vector of
    R_cmd^T R_WB, R_cmd from the controller's attitude command (telemetry att_cmd_*,
    Z-Y-X angles, held between control ticks); without a logged command, against the
    reference heading (yaw setpoint, roll = pitch = 0), as the run's metrics do."""
    from scipy.spatial.transform import Rotation

    truth = run.streams["truth"]
    t = truth["t"]
    q = np.column_stack([truth["qx"], truth["qy"], truth["qz"], truth["qw"]])
    R = Rotation.from_quat(q)
    tel = run.streams.get("telemetry")
    label = "attitude error vs command [deg]"
    cmd = None
    if tel is not None and len(tel["t"]) and "att_cmd_roll" in tel:
        c = np.column_stack([tel["att_cmd_roll"], tel["att_cmd_pitch"], tel["att_cmd_yaw"]])
        if np.all(np.isfinite(c)):
            j = np.clip(np.searchsorted(tel["t"], t, side="right") - 1, 0, len(tel["t"]) - 1)
            cmd = c[j]
    if cmd is None:
        ctl = run.streams.get("control")
        yaw = np.zeros_like(t)
        if ctl is not None and len(ctl["t"]):
            j = np.clip(np.searchsorted(ctl["t"], t, side="right") - 1, 0, len(ctl["t"]) - 1)
            yaw = ctl["sp_yaw"][j]
        cmd = np.column_stack([np.zeros_like(t), np.zeros_like(t), yaw])
        label = "attitude error vs level + yaw setpoint [deg]"
    Rc = Rotation.from_euler("ZYX", cmd[:, ::-1])
    e = np.degrees((Rc.inv() * R).as_rotvec())
    return t, e, label


def build_payload(run: RunView, display_hz: float = DISPLAY_HZ) -> tuple[dict, bytes]:
    """The page's JSON header and binary buffer for ``run``."""
    blob = _Blob()
    tr0 = run.track("airframe")
    t = tr0.t
    idx = display_indices(t, display_hz)
    td = t[idx]
    bodies = []
    for tr in run.tracks:
        if tr.name == "end_effector":
            continue
        p, q = tr.p[idx], tr.q[idx]
        if tr.name.startswith("rotor_") and run.rotor_omega is not None:
            k = int(tr.name.split("_")[1])
            spin = QuadParams.rotor_spins()[k]
            ang = rotor_angles(t, run.rotor_omega[:, k:k + 1] * ROTOR_VISUAL_SCALE, [spin])[idx, 0]
            q = np.column_stack([np.cos(ang / 2), np.zeros_like(ang), np.zeros_like(ang), np.sin(ang / 2)])
        static = bool(np.all(p == p[:1]) and np.all(q == q[:1]))
        entry = {"name": tr.name, "parent": tr.parent, "shapes": [s.to_dict() for s in run.shapes.get(tr.name, [])],
                 "static": static, "p": blob.add(p[:1] if static else p), "q": blob.add(q[:1] if static else q)}
        if tr.name.startswith("rotor_"):
            entry["rotor"] = int(tr.name.split("_")[1])
        bodies.append(entry)
    pw = tr0.p[idx]
    trails = {"vehicle": blob.add(pw)}
    ee = None
    try:
        ee = run.track("end_effector").p[idx]
        trails["end_effector"] = blob.add(ee)
    except KeyError:
        pass
    omega = blob.add(run.rotor_omega[idx]) if run.rotor_omega is not None else None
    # plot: attitude error and the arm's reaction torque on the airframe
    edges = np.append(td, td[-1] + 1e-9)
    ta, e_att, att_label = attitude_error_deg(run)
    series_att = []
    tt = None
    for k in range(3):
        tt, v = envelope(ta, e_att[:, k], edges)
        series_att.append(blob.add(v))
    panels = [{"title": att_label, "labels": ["roll", "pitch", "yaw"], "series": series_att}]
    arm = run.streams.get("arm")
    if arm is not None and len(arm["t"]):
        series_tau = []
        for c in "xyz":
            _, v = envelope(arm["t"], arm[f"tau_m_{c}"], edges)
            series_tau.append(blob.add(v))
        panels.append({"title": "arm reaction torque, B [N m]", "labels": ["x", "y", "z"],
                       "series": series_tau})
    pts = pw if ee is None else np.vstack([pw, ee])
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if len(pts) == 0:  # a run that went non-finite at once: look at the origin
        pts = np.zeros((1, 3))
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = 0.5 * (lo + hi)
    radius = float(min(30.0, max(1.2, 1.6 * np.linalg.norm(hi - lo))))
    metrics_path = run.run_dir / "metrics.json"
    term = ""
    if metrics_path.is_file():
        try:
            term = json.loads(metrics_path.read_text()).get("termination", "")
        except (OSError, json.JSONDecodeError):
            term = "metrics.json unreadable"
    rate = 1.0 / float(np.median(np.diff(t)))
    info = [f"{run.scenario.get('name', run.run_dir.name)} · arm: {run.arm}" + (f" · {term}" if term else ""),
            f"{t[-1] - t[0]:.2f} s logged at {rate:.0f} Hz, shown at {len(idx) / max(t[-1] - t[0], 1e-9):.0f} Hz "
            f"({len(idx)} frames)",
            "drag: orbit · wheel: zoom · space: play · arrows: step"]
    meta = {"frames": int(len(idx)), "t": blob.add(td, np.float64), "bodies": bodies, "world": run.world,
            "trails": trails, "omega": omega, "omega_max": run.omega_max, "centre": centre.tolist(),
            "view_radius": radius, "plot": {"t": blob.add(tt, np.float64), "panels": panels}, "info": info}
    return meta, blob.bytes()


def _b64gz(data: bytes) -> str:
    return base64.b64encode(gzip.compress(data, compresslevel=9, mtime=0)).decode("ascii")


def render_page(meta: dict, binary: bytes, title: str) -> str:
    """The HTML text: template + app + three.js + data (inlined)."""
    try:
        src = three_sources()
    except AssetError:  # not fetched yet (an installed wheel, a fresh cache): fetch the pinned package now
        fetch(verbose=True)
        src = three_sources()
    module = src["three.module.js"]
    if module.count("'./three.core.js'") != 2:
        raise RuntimeError("three.module.js no longer imports './three.core.js' twice; the page's loader needs a look")
    pkg = resources.files("deltaquad.viz")
    page = pkg.joinpath("replay_page.html").read_text()
    app = pkg.joinpath("replay_app.js").read_text()
    meta_json = json.dumps(meta, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    for name, text in (("app", app),):
        if "</script" in text.lower():
            raise RuntimeError(f"the replay {name} contains '</script'")
    return (page.replace("@@TITLE@@", html.escape(title)).replace("@@META@@", meta_json)
            .replace("@@BIN@@", _b64gz(binary)).replace("@@THREE_CORE@@", _b64gz(src["three.core.js"].encode()))
            .replace("@@THREE_MODULE@@", _b64gz(module.encode())).replace("@@APP@@", app)
            .replace("@@THREE_NOTICE@@", html.escape(three_notice())))


def write_replay(run_dir: str | Path, out: str | Path, *, display_hz: float = DISPLAY_HZ) -> Path:
    """Write the replay page of ``run_dir`` to ``out``; returns the path."""
    run = load_run(run_dir)
    meta, binary = build_payload(run, display_hz)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    title = f"deltaquad replay: {run.scenario.get('name', Path(run_dir).name)}"
    out.write_text(render_page(meta, binary, title), encoding="utf-8")
    return out


__all__ = ["write_replay", "build_payload", "display_indices", "envelope", "attitude_error_deg",
           "DISPLAY_HZ", "ROTOR_VISUAL_SCALE"]
