"""Step-torque response from simulator logs: baseline against L1 at hover (docs/control.md).

At hover a step of unknown body torque hits the airframe at ``t_step``; the
baseline's integrators remove it in steady state, so the transient is judged:

    dev(t)   = angle(t) - mean(angle over [t_step - 1 s, t_step))     (deg)
    peak     = max |dev(t)|, t >= t_step
    recovery = (last t >= t_step with |dev(t)| > 0.1 peak) - t_step   (s)

With sensor noise on, the attitude jitters by about 0.05 deg rms, which is above
10 % of the L1's peak, so the last excursion above the band would be a noise
spike, not the recovery. The response to the step is then isolated by a paired
run: the same scenario and seed without the torque (same noise realisations,
same radio losses) is subtracted, ``dev = angle_step - angle_nostep``. In the
noise-free setting the paired difference equals the plain deviation (the
undisturbed hover is exactly level), which the test checks.

Angles are the ZYX Euler angles of the truth log (MuJoCo), roll = axis 0.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from deltaquad.scenarios import find
from deltaquad.sim.logio import read_stream_numpy

RECOVERY_BAND = 0.1  # recovery: back within 10 % of the peak (docs/control.md)


def euler_zyx(qw, qx, qy, qz) -> np.ndarray:
    """(N, 3) roll, pitch, yaw [rad] of unit quaternions q_WB (w, x, y, z), ZYX (eq. 3.1)."""
    roll = np.arctan2(2 * (qw * qx + qy * qz), 1 - 2 * (qx * qx + qy * qy))
    pitch = np.arcsin(np.clip(2 * (qw * qy - qz * qx), -1.0, 1.0))
    yaw = np.arctan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
    return np.column_stack([roll, pitch, yaw])


def truth_attitude(run_dir: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """(t (N,) s, rpy (N, 3) rad) from a run's truth log."""
    tr = read_stream_numpy(run_dir, "truth")
    return tr["t"], euler_zyx(tr["qw"], tr["qx"], tr["qy"], tr["qz"])


def peak_and_recovery(t: np.ndarray, dev: np.ndarray, t_step: float,
                      band: float = RECOVERY_BAND) -> tuple[float, float, float]:
    """(peak |dev| after t_step, time of the peak after t_step [s], recovery time [s]):
    recovery = last instant with |dev| > band * peak, minus t_step (0 if never above)."""
    m = t >= t_step
    a = np.abs(dev[m])
    k = int(np.argmax(a))
    pk = float(a[k])
    above = np.nonzero(a > band * pk)[0]
    rec = float(t[m][above[-1]] - t_step) if len(above) else 0.0
    return pk, float(t[m][k] - t_step), rec


@dataclass(frozen=True)
class StepResponse:
    """Step-torque figures of one run (angles in degrees, times in seconds)."""

    peak_deg: float
    t_peak_s: float
    recovery_s: float
    end_dev_deg: float       # |dev| over the last second
    other_axes_peak_deg: float  # largest |dev| of the two other Euler angles

    def as_dict(self) -> dict:
        return dict(self.__dict__)


def step_response(run_dir: str | Path, t_step: float, axis: int = 0,
                  paired_dir: str | Path | None = None, band: float = RECOVERY_BAND) -> StepResponse:
    """Figures of the step response on Euler angle ``axis`` (0 roll, 1 pitch, 2 yaw) of
    ``run_dir``; ``paired_dir``: the same scenario and seed without the torque, subtracted
    (module doc). Otherwise the deviation is from the mean over the second before the step."""
    t, rpy = truth_attitude(run_dir)
    if paired_dir is not None:
        t0, rpy0 = truth_attitude(paired_dir)
        if len(t0) != len(t) or np.max(np.abs(t0 - t)) > 1e-9:
            raise ValueError(f"{paired_dir} is not a paired run of {run_dir}: different time base")
        dev = rpy - rpy0
    else:
        pre = (t >= t_step - 1.0) & (t < t_step)
        if not pre.any():
            raise ValueError(f"t_step = {t_step} s leaves no second of hover before it")
        dev = rpy - rpy[pre].mean(axis=0)
    dev = np.degrees(dev)
    pk, tpk, rec = peak_and_recovery(t, dev[:, axis], t_step, band)
    end = t >= t[-1] - 1.0
    others = [i for i in range(3) if i != axis]
    return StepResponse(peak_deg=pk, t_peak_s=tpk, recovery_s=rec,
                        end_dev_deg=float(np.abs(dev[end, axis]).max()),
                        other_axes_peak_deg=float(np.abs(dev[t >= t_step][:, others]).max()))


def l1_step_experiment(out_dir: str | Path, perfect_sensors: bool,
                       scenario_dir: str | Path | None = None) -> dict:
    """Run ``scenarios/l1_step_baseline.toml`` and ``l1_step_l1.toml`` (with the given sensor
    setting) and, with noisy sensors, their paired runs without the torque; return the
    figures of both and the ratios baseline / L1 (peak, recovery)."""
    from deltaquad.sim.runner import run_scenario
    from deltaquad.sim.scenario import load_scenario

    def scenario_file(kind: str) -> Path:
        name = f"l1_step_{kind}.toml"
        return Path(scenario_dir) / name if scenario_dir is not None else find(name)

    out = Path(out_dir)
    tag = "perfect" if perfect_sensors else "noisy"
    res: dict = {"sensors": "perfect" if perfect_sensors else "all models on (IMU, mocap, estimator, radio, servo)"}
    for kind in ("baseline", "l1"):
        over = [f"sensors.perfect={'true' if perfect_sensors else 'false'}"]
        s = load_scenario(scenario_file(kind), over)
        d = out / f"l1_step_{kind}_{tag}"
        m = run_scenario(s, d)
        if m["termination"] != "completed":
            raise RuntimeError(f"{s.name}: {m['termination']}")
        paired = None
        if not perfect_sensors:
            paired = out / f"l1_step_{kind}_{tag}_nostep"
            run_scenario(load_scenario(scenario_file(kind), over + ["disturbance.torque_B=[0, 0, 0]"]),
                         paired)
        r = step_response(d, s.disturbance.t, axis=0, paired_dir=paired)
        res[kind] = r.as_dict()
        res["torque_B"] = list(s.disturbance.torque_B)
        res["t_step"] = s.disturbance.t
        if not perfect_sensors:  # also the plain deviation (noise included)
            res[kind + "_unpaired"] = step_response(d, s.disturbance.t, axis=0).as_dict()
    b, l1 = res["baseline"], res["l1"]
    res["peak_ratio"] = b["peak_deg"] / l1["peak_deg"]
    res["recovery_ratio"] = b["recovery_s"] / max(l1["recovery_s"], 1e-9)
    return res


__all__ = ["euler_zyx", "truth_attitude", "peak_and_recovery", "StepResponse", "step_response",
           "l1_step_experiment", "RECOVERY_BAND"]
