"""Metrics of the thesis 6.1 runs from their logs (definitions: docs/ch6.md).

Time: every series here is in EXPERIMENT time t_exp = t_sim - ``runs.SETTLE`` and cut to
t_exp >= 0 (the settle hover before it is not part of the experiment); the metric windows
(t_exp >= ``runs.MOVE_T0``) are in experiment time too.

Frames: W world (z up), B body (x forward, y left, z up), D Delta base (parallel to B,
origin at ``QuadParams.delta_mount_B``). Angles: ZYX Euler (eq. 3.1) of the TRUE attitude
(the truth stream). The commanded attitude in these runs is level (hover), so the
attitude error about an axis is the Euler angle about it; the position loop's own small
tilt commands count as error (they are part of what the arm's motion causes).

tau_m, the arm's reaction torque on the airframe about the vehicle's centre of mass in
B: from the plant's truth telemetry when the log has it (a column group ``tau_m_*`` in
any stream; integ's telemetry stream), else from the core's validated analytic model
(``deltaquad.delta.base_reaction``, < 0.2 % against MuJoCo) evaluated along the TRUE
joint trajectory of the run (truth stream: theta -> forward kinematics -> platform p;
v, a from a Savitzky-Golay fit, 41 ms window, cubic), with gravity in D from the true
attitude. The analytic model treats the airframe as not accelerating or rotating; at
these attitude rates the omitted terms are below 1 % of the torque (the metric says which
source it used: ``tau_m_source``).

tau_m is low-passed before its peaks are taken: zero-phase 2nd-order Butterworth at
``TAU_CUTOFF_HZ`` = 50 Hz (scipy filtfilt), far above anything the airframe responds to
(rotor lag 35 ms); ``peak_tau_m_raw_mNm`` keeps the unfiltered peak.
tau_m rate: zero-phase 2nd-order Butterworth low-pass at 20 Hz of tau_m, then central
differences.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from . import runs

TAU_RATE_CUTOFF_HZ = 20.0
TAU_CUTOFF_HZ = 50.0
SG_WINDOW_S = 0.041


def euler(qw, qx, qy, qz):
    """roll, pitch, yaw [rad] (ZYX, eq. 3.1) from unit quaternions (arrays)."""
    roll = np.arctan2(2 * (qw * qx + qy * qz), 1 - 2 * (qx * qx + qy * qy))
    pitch = np.arcsin(np.clip(2 * (qw * qy - qz * qx), -1, 1))
    yaw = np.arctan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
    return roll, pitch, yaw


def rotation(qw, qx, qy, qz) -> np.ndarray:
    """R_WB (N,3,3) from unit quaternions."""
    R = np.empty((len(qw), 3, 3))
    R[:, 0, 0] = 1 - 2 * (qy * qy + qz * qz)
    R[:, 0, 1] = 2 * (qx * qy - qw * qz)
    R[:, 0, 2] = 2 * (qx * qz + qw * qy)
    R[:, 1, 0] = 2 * (qx * qy + qw * qz)
    R[:, 1, 1] = 1 - 2 * (qx * qx + qz * qz)
    R[:, 1, 2] = 2 * (qy * qz - qw * qx)
    R[:, 2, 0] = 2 * (qx * qz - qw * qy)
    R[:, 2, 1] = 2 * (qy * qz + qw * qx)
    R[:, 2, 2] = 1 - 2 * (qx * qx + qy * qy)
    return R


def derivatives(x: np.ndarray, dt: float, window_s: float = SG_WINDOW_S):
    """(v, a) of samples x (N,3) at spacing dt: Savitzky-Golay, cubic, ``window_s``."""
    from scipy.signal import savgol_filter

    n = max(5, int(round(window_s / dt)) | 1)
    n = min(n, (len(x) // 2) * 2 - 1)
    v = savgol_filter(x, n, 3, deriv=1, delta=dt, axis=0)
    a = savgol_filter(x, n, 3, deriv=2, delta=dt, axis=0)
    return v, a


def torque_rate(tau: np.ndarray, dt: float, cutoff_hz: float = TAU_RATE_CUTOFF_HZ) -> np.ndarray:
    """d tau / dt (N,k): zero-phase Butterworth (2nd order, ``cutoff_hz``) then central differences."""
    from scipy.signal import butter, filtfilt

    b, a = butter(2, cutoff_hz * 2 * dt)
    f = filtfilt(b, a, tau, axis=0) if len(tau) > 12 else tau
    return np.gradient(f, dt, axis=0)


def lowpass(x: np.ndarray, dt: float, cutoff_hz: float = TAU_CUTOFF_HZ) -> np.ndarray:
    """Zero-phase 2nd-order Butterworth low-pass along axis 0."""
    from scipy.signal import butter, filtfilt

    if len(x) <= 12:
        return x
    b, a = butter(2, cutoff_hz * 2 * dt)
    return filtfilt(b, a, x, axis=0)


def _stream(run_dir: Path, name: str) -> dict:
    """A log stream in experiment time: ``t`` shifted by -SETTLE, rows with t_exp >= 0."""
    from deltaquad.sim.logio import read_stream_numpy

    s = read_stream_numpy(run_dir, name)
    t = np.asarray(s["t"], float) - runs.SETTLE
    keep = t >= -1e-9
    out = {k: np.asarray(v)[keep] for k, v in s.items() if k != "t" and np.ndim(v) == 1 and len(v) == len(t)}
    out["t"] = t[keep]
    return out


def _tau_m(run_dir: Path):
    """(t, tau_m_B (N, 3)): the arm's reaction torque on the airframe the plant logs (``arm`` stream)."""
    s = _stream(run_dir, "arm")
    return s["t"], np.column_stack([s["tau_m_x"], s["tau_m_y"], s["tau_m_z"]])


def _att_cmd(run_dir: Path):
    """(t, roll_cmd, pitch_cmd) [rad] the controller commanded (the plant's telemetry stream,
    ``att_cmd_roll/pitch``), experiment time; None for a controller that reports none."""
    s = _stream(run_dir, "telemetry")
    if len(s["t"]) and np.isfinite(s["att_cmd_roll"]).all():
        return s["t"], s["att_cmd_roll"], s["att_cmd_pitch"]
    return None


def delta_tau_m(theta: np.ndarray, R_WB: np.ndarray, dt: float, payload: float):
    """(p_D, tau_m_B, tau_m_static_B) from the analytic Delta model along a joint trajectory."""
    from deltaquad import DeltaGeometry, DeltaInertia, QuadParams, delta

    g = DeltaGeometry()
    m = DeltaInertia(payload_mass=payload)
    p = delta.forward_kinematics(g, theta, strict=False, check_limits=False)
    v, a = derivatives(p, dt)
    g_D = np.einsum("nji,j->ni", R_WB, np.array([0.0, 0.0, -9.81]))  # R_WB^T g_W
    mount = QuadParams().delta_mount_B
    r = delta.base_reaction(g, m, p, v, a, gravity_D=g_D, mount_offset_B=mount, strict=False, check_limits=False)
    r0 = delta.base_reaction(g, m, p, 0 * v, 0 * a, gravity_D=g_D, mount_offset_B=mount, strict=False,
                             check_limits=False)
    return p, r.torque_B, r0.torque_B


def serial_tau_m(q: np.ndarray, R_WB: np.ndarray, dt: float):
    """(p_D, tau_m_B, tau_m_static_B) from the serial-arm model (RNEA) along a joint trajectory."""
    from deltaquad import QuadParams, serial

    arm = runs.serial_arm()
    p = serial.forward_kinematics(arm, q)
    qd, qdd = derivatives(q, dt)
    g_D = np.einsum("nji,j->ni", R_WB, np.array([0.0, 0.0, -9.81]))
    mount = np.asarray(QuadParams().delta_mount_B)
    _, f, t = serial.inverse_dynamics(arm, q, qd, qdd, gravity_D=g_D)
    _, f0, t0 = serial.inverse_dynamics(arm, q, 0 * qd, 0 * qdd, gravity_D=g_D)
    return p, t + np.cross(mount, f), t0 + np.cross(mount, f0)


def arm_tau_m(run: "runs.Run", theta: np.ndarray, R_WB: np.ndarray, dt: float):
    """The model's (p_D, tau_m_B, tau_m_static_B) for the run's arm."""
    if run.arm == "serial":
        return serial_tau_m(theta, R_WB, dt)
    return delta_tau_m(theta, R_WB, dt, run.payload)


def run_metrics(run: "runs.Run", run_dir: str | Path) -> dict:
    """The metrics of one flown run (defined in docs/ch6.md), plus diagnostics."""
    from deltaquad import QuadParams

    run_dir = Path(run_dir)
    tr = _stream(run_dir, "truth")
    t = tr["t"]
    dt = float(np.median(np.diff(t)))
    roll, pitch, _ = euler(tr["qw"], tr["qx"], tr["qy"], tr["qz"])
    R = rotation(tr["qw"], tr["qx"], tr["qy"], tr["qz"])
    w = t >= runs.MOVE_T0 - 1e-9
    pre = (t >= runs.MOVE_T0 - 0.5) & (t < runs.MOVE_T0)
    tilt = np.hypot(roll, pitch)
    excited = np.abs(roll) if run.excited_axis == "roll" else tilt
    deg = math.degrees

    theta = np.column_stack([tr["arm0"], tr["arm1"], tr["arm2"]])
    p_D, _, tau_static = arm_tau_m(run, theta, R, dt)
    tt, tau = _tau_m(run_dir)
    tau = np.column_stack([np.interp(t, tt, tau[:, k]) for k in range(3)])
    source = "truth (logged tau_m)"
    raw_xy = np.linalg.norm(tau[:, :2], axis=1)
    tau = lowpass(tau, dt)
    tau_xy = np.linalg.norm(tau[:, :2], axis=1)
    rate = np.linalg.norm(torque_rate(tau[:, :2], dt), axis=1)
    dyn = np.linalg.norm((tau - tau_static)[:, :2], axis=1)
    i0 = int(np.argmax(w))
    change = np.linalg.norm((tau - tau[i0])[:, :2], axis=1)

    pos = np.column_stack([tr["px"], tr["py"], tr["pz"]])
    drift = np.linalg.norm(pos - np.asarray(runs.HOVER_W), axis=1)
    mount = np.asarray(QuadParams().delta_mount_B)
    ee_W = pos + np.einsum("nij,nj->ni", R, mount + p_D)
    p_ref, _, _ = runs.platform_reference(run.path, t)
    ee_ref = np.asarray(runs.HOVER_W) + mount + p_ref
    ee_err = np.linalg.norm(ee_W - ee_ref, axis=1)

    bat = _stream(run_dir, "battery")
    e0 = float(np.interp(runs.MOVE_T0, bat["t"], bat["energy_J"]))

    def rms(x):
        return float(np.sqrt(np.mean(x[w] ** 2)))

    track = {}
    cmd = _att_cmd(run_dir)
    if cmd is not None:
        tc, rc, pc = cmd
        er = roll - np.interp(t, tc, rc)
        ep = pitch - np.interp(t, tc, pc)
        ex = np.abs(er) if run.excited_axis == "roll" else np.hypot(er, ep)
        track = {"peak_excited_axis_tracking_error_deg": deg(float(ex[w].max())),
                 "rms_excited_axis_tracking_error_deg": deg(rms(ex)),
                 "peak_excited_axis_command_deg": deg(float(
                     (np.abs(np.interp(t, tc, rc)) if run.excited_axis == "roll" else
                      np.hypot(np.interp(t, tc, rc), np.interp(t, tc, pc)))[w].max()))}

    return {
        "peak_pitch_error_deg": deg(float(np.abs(pitch[w]).max())),
        "rms_pitch_error_deg": deg(rms(pitch)),
        "peak_roll_error_deg": deg(float(np.abs(roll[w]).max())),
        "rms_roll_error_deg": deg(rms(roll)),
        "excited_axis": run.excited_axis,
        "peak_excited_axis_error_deg": deg(float(excited[w].max())),
        "rms_excited_axis_error_deg": deg(rms(excited)),
        "pre_move_peak_excited_axis_error_deg": deg(float(excited[pre].max())) if pre.any() else math.nan,
        "peak_tau_m_mNm": 1e3 * float(tau_xy[w].max()),
        "peak_tau_m_raw_mNm": 1e3 * float(raw_xy[w].max()),
        "peak_tau_m_change_mNm": 1e3 * float(change[w].max()),
        "peak_tau_m_dynamic_mNm": 1e3 * float(dyn[w].max()),
        "peak_tau_m_rate_mNm_per_s": 1e3 * float(rate[w].max()),
        "tau_m_source": source,
        "max_position_drift_mm": 1e3 * float(drift[w].max()),
        "max_ee_world_error_mm": 1e3 * float(ee_err[w].max()),
        "energy_used_J": float(bat["energy_J"][-1]) - e0,
        "window_s": [runs.MOVE_T0, float(t[-1])],
        **track,
    }


def series(run: "runs.Run", run_dir: str | Path) -> dict[str, np.ndarray]:
    """Time series for the figures (experiment time t): t, roll, pitch [deg], tau_m_B [mNm] (N,3),
    controller torques."""
    run_dir = Path(run_dir)
    tr = _stream(run_dir, "truth")
    t = tr["t"]
    dt = float(np.median(np.diff(t)))
    roll, pitch, _ = euler(tr["qw"], tr["qx"], tr["qy"], tr["qz"])
    R = rotation(tr["qw"], tr["qx"], tr["qy"], tr["qz"])
    theta = np.column_stack([tr["arm0"], tr["arm1"], tr["arm2"]])
    p_D, _, _ = arm_tau_m(run, theta, R, dt)
    tt, tl = _tau_m(run_dir)
    tau = np.column_stack([np.interp(t, tt, tl[:, k]) for k in range(3)])
    tau = lowpass(tau, dt)
    out = {"t": t, "roll_deg": np.degrees(roll), "pitch_deg": np.degrees(pitch), "tau_m_mNm": 1e3 * tau,
           "theta_deg": np.degrees(theta), "p_D_mm": 1e3 * p_D}
    return out
