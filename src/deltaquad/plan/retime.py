"""Time-parameterised flight references from a plan (quad position s(t), joints θ(t)).

The planner (eq. 5.10 integrated with explicit Euler at dt, rates scaled so
|q̇_i| ≤ rate_max_i) gives q_k = (s_k, θ_k) every dt with bounded steps but a
velocity jump at the start and at active-set switches. The flight reference
is that sequence smoothed by two cascaded moving averages (an FIR filter),
windows T1 and T2, applied to every coordinate, with the start held before
and the end held after (``lead_s`` seconds at rest first, ``hold_s`` seconds
of hover at the end):

    y = MA_T2(MA_T1(q)),     MA_T(u)(t) = (1/T) ∫_{t−T}^{t} u(τ) dτ.

With V_i = rate_max_i, for the forward differences of the samples (and so for
the central differences stored here) this gives, exactly,

    |ẏ_i| ≤ V_i,     |ÿ_i| ≤ 2 V_i / T1,     |y⃛_i| ≤ 4 V_i / (T1 T2),

and the reference starts at rest at q_0 and ends at rest exactly at the
plan's last q (the filter has finite memory). Smoothing moves the path off
the planned one by a few cm on curves (corners are cut towards their inside),
so clearance and limits are re-checked on the smoothed samples
(:func:`deltaquad.plan.pick_shelf.pick_shelf`). Frames: s and x in W, θ and
the platform p_D in the Delta base frame D (parallel to B; yaw = 0).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from .. import delta as _delta
from .delta_arm import DeltaArm


@dataclass(frozen=True, eq=False)
class FlightReference:
    """Reference for the flight controller, sampled every ``dt`` s (N samples).

    ``t`` (N,) s; ``s_W``, ``s_dot_W``, ``s_ddot_W`` (N, 3) quad CoM position
    (m), velocity (m/s), acceleration (m/s²) in W; ``yaw`` (N,) rad (0);
    ``theta``, ``theta_dot``, ``theta_ddot`` (N, 3) actuated joints rad, rad/s,
    rad/s²; ``p_D``, ``p_D_dot``, ``p_D_ddot`` (N, 3) platform centre in D, m,
    m/s, m/s² (FK and J θ̇ from the core); ``x_W`` (N, 3) end-effector in W
    (s + mount_B + p_D, level attitude); ``bound_vel``, ``bound_acc``,
    ``bound_jerk`` (6,) the guaranteed per-coordinate bounds of (s, θ) (see the
    module doc); ``smoothing_s`` (2,) T1, T2 s; ``dt`` s.
    """

    t: np.ndarray
    s_W: np.ndarray
    s_dot_W: np.ndarray
    s_ddot_W: np.ndarray
    yaw: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    theta_ddot: np.ndarray
    p_D: np.ndarray
    p_D_dot: np.ndarray
    p_D_ddot: np.ndarray
    x_W: np.ndarray
    bound_vel: np.ndarray
    bound_acc: np.ndarray
    bound_jerk: np.ndarray
    smoothing_s: np.ndarray
    dt: float

    @property
    def rate_hz(self) -> float:
        """Sample rate, Hz."""
        return 1.0 / self.dt

    @property
    def q(self) -> np.ndarray:
        """(N, 6) unified coordinates (s, θ)."""
        return np.hstack([self.s_W, self.theta])

    def save(self, path: str | Path) -> Path:
        """Write every field to a compressed ``.npz``; returns the path."""
        path = Path(path)
        np.savez_compressed(path, **{f.name: np.asarray(getattr(self, f.name)) for f in fields(self)})
        return path


def load_reference(path: str | Path) -> FlightReference:
    """Read a :class:`FlightReference` written by :meth:`FlightReference.save`."""
    with np.load(Path(path)) as data:
        values = {f.name: data[f.name] for f in fields(FlightReference)}
    values["dt"] = float(values["dt"])
    return FlightReference(**values)


def moving_average(x: np.ndarray, n: int) -> np.ndarray:
    """Causal moving average over n samples of x (K, m), the first row held before the
    start and the last row held for n − 1 samples after the end: (K + n − 1, m)."""
    if n < 1:
        raise ValueError(f"moving-average window = {n} samples must be >= 1")
    pad = np.vstack([np.repeat(x[:1], n - 1, axis=0), x, np.repeat(x[-1:], n - 1, axis=0)])
    c = np.cumsum(np.vstack([np.zeros((1, x.shape[1])), pad]), axis=0)
    return (c[n:] - c[:-n]) / n


def retime(q: np.ndarray, dt: float, arm: DeltaArm, rate_max: np.ndarray,
           smoothing_s: tuple[float, float], hold_s: float = 1.0,
           lead_s: float = 0.1) -> FlightReference:
    """Smooth planner samples q (K, 6) = (s, θ) taken every dt into a FlightReference.

    ``rate_max`` (6,) the planner's rate bounds (m/s, rad/s); ``smoothing_s``
    (T1, T2) s, each ≥ dt; ``lead_s`` ≥ 0 s at rest before the plan starts and
    ``hold_s`` ≥ 0 s of hover appended at the end.
    """
    q = np.asarray(q, float)
    rate_max = np.asarray(rate_max, float)
    if q.ndim != 2 or q.shape[1] != 6 or q.shape[0] < 2:
        raise ValueError(f"q has shape {q.shape}, expected (K >= 2, 6)")
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt = {dt} must be > 0 s")
    if rate_max.shape != (6,) or not np.all(rate_max > 0):
        raise ValueError(f"rate_max = {rate_max} must be six values > 0")
    t1, t2 = (float(v) for v in smoothing_s)
    if not (t1 >= dt and t2 >= dt):
        raise ValueError(f"smoothing windows T1 = {t1}, T2 = {t2} s must be >= dt = {dt} s")
    if not (hold_s >= 0 and lead_s >= 0):
        raise ValueError(f"hold_s = {hold_s}, lead_s = {lead_s} must be >= 0 s")
    steps = np.abs(np.diff(q, axis=0)) / dt
    if np.any(steps > rate_max * (1 + 1e-9)):
        raise ValueError(f"plan steps reach {steps.max(axis=0)} per s, above rate_max = {rate_max}")
    n1, n2 = int(round(t1 / dt)), int(round(t2 / dt))
    hold, lead = int(round(hold_s / dt)), int(round(lead_s / dt))
    y = moving_average(moving_average(q, n1), n2)
    y = np.vstack([np.repeat(y[:1], lead, axis=0), y, np.repeat(y[-1:], hold, axis=0)])
    yd = np.gradient(y, dt, axis=0)
    ydd = np.gradient(yd, dt, axis=0)
    theta, theta_dot = y[:, 3:], yd[:, 3:]
    p_D = _delta.forward_kinematics(arm.geometry, theta, check_limits=False)
    J = _delta.jacobian(arm.geometry, theta)
    p_D_dot = np.einsum("nij,nj->ni", J, theta_dot)
    T1, T2 = n1 * dt, n2 * dt
    return FlightReference(
        t=dt * np.arange(y.shape[0]), s_W=y[:, :3], s_dot_W=yd[:, :3], s_ddot_W=ydd[:, :3],
        yaw=np.zeros(y.shape[0]), theta=theta, theta_dot=theta_dot, theta_ddot=ydd[:, 3:],
        p_D=p_D, p_D_dot=p_D_dot, p_D_ddot=np.gradient(p_D_dot, dt, axis=0),
        x_W=y[:, :3] + arm.mount_B + p_D, bound_vel=rate_max.copy(), bound_acc=2 * rate_max / T1,
        bound_jerk=4 * rate_max / (T1 * T2), smoothing_s=np.array([T1, T2]), dt=float(dt),
    )
