"""Linear analysis of the roll/pitch loop: the baseline's gain and phase
margins and the L1 loop's time-delay margin (docs/control.md); and of the position
loops around it (``position_margins``, docs/missions.md).

The loop is broken at the plant input (the torque command into the motors).
Two models:

* ``baseline_loop_continuous``: from the core's A_m and B_m (the L1 reference
  model *is* the linearised baseline loop with the motor lag): with
  k = motor_tau A_m[2, :] + e_2 the baseline's state feedback u_b = k x,
  L(s) = -k (sI - (A_m - B_m k))^-1 B_m, times e^{-s Ts/2} for the
  zero-order hold.
* ``loop_discrete``: the exact sampled loop at Ts: the airframe axis and
  motor lag discretised with a ZOH, the baseline PID/PI of pid.hpp and (with
  ``l1=True``) the L1 of l1_adaptive.hpp with the core's own matrices, all as
  one linear discrete-time system (``tests/python/test_control_analysis.py``
  checks it step for step against the core).

The time-delay margin is PM / w_gc of the discrete loop and is cross-checked
by closing it with whole-sample delays.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
import scipy.linalg as sla

from .. import _core
from .params import FlightControllerParams


@dataclass(frozen=True)
class Margins:
    gain_margin_db: float      # upper gain margin (phase crossover above w_gc) [dB]
    phase_margin_deg: float    # [deg]
    w_gc: float                # gain crossover [rad/s]
    w_pc: float                # phase crossover used for the gain margin [rad/s]

    @property
    def delay_margin(self) -> float:
        """PM / w_gc [s]."""
        return np.radians(self.phase_margin_deg) / self.w_gc


def _margins(w: np.ndarray, L: np.ndarray) -> Margins:
    mag = np.abs(L)
    ph = np.unwrap(np.angle(L))
    # gain crossover: the last |L| = 1 crossing
    i = np.nonzero(np.diff(np.sign(mag - 1)))[0]
    k = i[-1]
    f = (0 - np.log(mag[k])) / (np.log(mag[k + 1]) - np.log(mag[k]))
    wgc = w[k] + f * (w[k + 1] - w[k])
    phgc = ph[k] + f * (ph[k + 1] - ph[k])
    pm = (np.degrees(phgc) + 180) % 360
    pm = pm - 360 if pm > 180 else pm
    # phase crossovers above w_gc: phase = -180 (mod 360)
    x = (np.degrees(ph) + 180) / 360
    j = [m for m in np.nonzero(np.diff(np.floor(x)))[0] if w[m] > wgc]
    gm, wpc = np.inf, np.nan
    for m in j:
        g = -20 * np.log10(0.5 * (mag[m] + mag[m + 1]))
        if g < gm:
            gm, wpc = g, 0.5 * (w[m] + w[m + 1])
    return Margins(float(gm), float(pm), float(wgc), float(wpc))


def _axis_design(params: FlightControllerParams, axis: int) -> _core.L1Design:
    p = params.native
    plant = _core.L1Plant()
    plant.inertia = float(params.inertia_total[axis])
    plant.motor_tau = float(params.quad.motor_tau)
    st, d = _core.l1_design(p.l1, plant, p.attitude.axis[axis])
    if st != _core.Status.ok:
        raise ValueError(f"L1 design failed: {st.name}")
    return d


def am_eigenvalues(params: FlightControllerParams | None = None, axis: int = 0) -> np.ndarray:
    """Eigenvalues of A_m (the reference model) of axis 0 (roll) or 1 (pitch) [1/s]."""
    d = _axis_design(params or FlightControllerParams(), axis)
    return np.linalg.eigvals(np.asarray(d.Am))


def baseline_loop_continuous(params: FlightControllerParams | None = None, axis: int = 0,
                             w: np.ndarray | None = None):
    """(w, L(jw)) of the baseline loop broken at the plant input, from A_m, with the ZOH's e^{-s Ts/2}."""
    params = params or FlightControllerParams()
    d = _axis_design(params, axis)
    A, Bm = np.asarray(d.Am), np.asarray(d.Bm)
    tm = params.quad.motor_tau
    k = tm * A[2, :]
    k[2] += 1.0
    Aol = A - np.outer(Bm, k)
    w = np.logspace(-2, np.log10(np.pi / d.Ts), 6000) if w is None else w
    L = np.array([-k @ np.linalg.solve(1j * wi * np.eye(6) - Aol, Bm) for wi in w]) * np.exp(-1j * w * d.Ts / 2)
    return w, L


@dataclass
class DiscreteLoop:
    """x+ = A x + B u_p, u_c = C x + D u_p: plant input u_p to controller output u_c."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    Ts: float

    def response(self, w: np.ndarray) -> np.ndarray:
        """L(e^{jwTs}) = -(C (zI - A)^-1 B + D)."""
        n = self.A.shape[0]
        z = np.exp(1j * w * self.Ts)
        return np.array([-(self.C @ np.linalg.solve(zi * np.eye(n) - self.A, self.B) + self.D).item() for zi in z])

    def closed_loop_radius(self, delay_steps: int = 0) -> float:
        """Spectral radius of the loop closed (u_p = u_c) through delay_steps samples of delay."""
        n = self.A.shape[0]
        if delay_steps == 0:
            M = self.A + self.B @ np.linalg.solve(np.eye(1) - self.D, self.C)
            return float(max(abs(np.linalg.eigvals(M))))
        # shift register q_1..q_d: u_p = q_d, q_1+ = u_c
        N = n + delay_steps
        M = np.zeros((N, N))
        M[:n, :n] = self.A
        M[:n, N - 1:N] = self.B
        M[n:n + 1, :n] = self.C
        M[n:n + 1, N - 1:N] = self.D
        for i in range(1, delay_steps):
            M[n + i, n + i - 1] = 1.0
        return float(max(abs(np.linalg.eigvals(M))))


#: The L1's states in the sampled loops: predictor x_hat (6), the filters' z_c (2) and z_u (5),
#: the motor model's torque (1).
_L1_STATES = 6 + 2 + 5 + 1


def _cascade_blocks(params: FlightControllerParams, axis: int) -> SimpleNamespace:
    """The attitude controller's gains and the L1's matrices of ``axis`` (the core's design),
    as :func:`_cascade_step` uses them."""
    d = _axis_design(params, axis)
    ax = (params.attitude.roll, params.attitude.pitch)[axis]
    return SimpleNamespace(
        T=d.Ts, kP2=ax.angle.kp, kI2=ax.angle.ki, kD=ax.angle.kd, ad=1 - np.exp(-d.Ts / ax.angle.tau_d),
        kP1=ax.rate.kp, kI1=ax.rate.ki, motor_alpha=d.motor_alpha,
        **{k: np.asarray(getattr(d, k)) for k in ("eAT", "K", "Fc", "Gc", "Hc", "Fu", "Gu", "Hu", "Du", "PhiBm",
                                                  "PhiBum", "PhiBr")})


def _cascade_step(b: SimpleNamespace, c: np.ndarray, phi: float, w: float, r: float, l1: bool):
    """One sample of the baseline cascade (pid.hpp: the D filter first, the integrators after
    use) and, with ``l1``, the L1 (its reference model driven by PhiBr r), on the angle
    command r, the angle phi and the rate w. c = [x_I2, x_D, x_I1] (+ the L1's states, see
    _L1_STATES). Returns the torque command u_b + u_a and the next c."""
    xI2, xD, xI1 = c[0:3]
    xD_new = xD + b.ad * (w - xD)
    wc = b.kP2 * (r - phi) + b.kI2 * xI2 - b.kD * xD_new
    ub = b.kP1 * (wc - w) + b.kI1 * xI1
    ua = 0.0
    out = np.zeros(len(c))
    if l1:
        xh, zc, zu, tmod = c[3:9], c[9:11], c[11:16], c[16]
        xm = np.array([phi, w, tmod, xI1, xI2, xD_new])
        sig = b.K @ (xh - xm)
        zc = b.Fc @ zc + b.Gc * sig[0]
        zu = b.Fu @ zu + b.Gu @ sig[1:]
        ua = -(b.Hc @ zc) - (b.Hu @ zu + b.Du @ sig[1:])
        out[3:9] = b.eAT @ xh + b.PhiBr.ravel() * r + b.PhiBm * (ua + sig[0]) + b.PhiBum @ sig[1:]
        out[9:11], out[11:16] = zc, zu
        out[16] = tmod + b.motor_alpha * (ub + ua - tmod)
    out[0:3] = [xI2 + b.T * (r - phi), xD_new, xI1 + b.T * (wc - w)]
    return ub + ua, out


def loop_discrete(params: FlightControllerParams | None = None, axis: int = 0, *, l1: bool = True,
                  payload: bool = False) -> DiscreteLoop:
    """The sampled roll (axis 0) or pitch (1) loop at Ts, baseline (+ L1), broken at the plant input.

    ``payload``: with the payload estimate's loop (arm_feedforward.hpp) in its fastest, linear
    limit: the RLS at full gain sets the model's payload torque T_p to the low-passed residual,
    T_p+ = T_p + a (-(u_b + u_a) + T_p - T_p) = T_p - a (u_b + u_a), a = 1 - e^{-Ts/payload_tau},
    and the CTF adds -T_p: an integral action on the feedback torque. The preview, the servo
    feedback and the reaction torque itself are feedforward (outside this loop); the
    estimator's quasi-static gate only ever opens this loop further."""
    params = params or FlightControllerParams()
    b = _cascade_blocks(params, axis)
    T = b.T
    J, tm = params.inertia_total[axis], params.quad.motor_tau
    # plant [phi, w, tau], ZOH
    Ac = np.array([[0, 1, 0], [0, 0, 1 / J], [0, 0, -1 / tm]])
    Bc = np.array([[0], [0], [1 / tm]])
    E = sla.expm(np.block([[Ac, Bc], [np.zeros((1, 4))]]) * T)
    Ap, Bp = E[:3, :3], E[:3, 3:]
    n_c = 3 + (_L1_STATES if l1 else 0)
    n = 3 + n_c + (1 if payload else 0)
    a_p = 1 - np.exp(-T / params.arm_ff.payload_tau)

    def f(x, up):
        u, c = _cascade_step(b, x[3:3 + n_c], x[0], x[1], 0.0, l1)
        out = np.zeros(n)
        out[0:3] = Ap @ x[0:3] + Bp[:, 0] * up
        out[3:3 + n_c] = c
        if payload:
            tp = x[n - 1]
            out[n - 1] = tp - a_p * u
            return out, u - tp
        return out, u

    A = np.zeros((n, n))
    C = np.zeros((1, n))
    for i in range(n):
        e = np.zeros(n)
        e[i] = 1.0
        A[:, i], C[0, i] = f(e, 0.0)
    b, dd = f(np.zeros(n), 1.0)
    return DiscreteLoop(A, b[:, None], C, np.array([[dd]]), T)


def _attitude_closed(params: FlightControllerParams, axis: int, l1: bool, g: float):
    """The sampled attitude loop of ``axis`` closed, with the airframe's translation along the
    axis it tilts: x+ = A x + B r at Ts, r the angle command [rad]; x[0] the angle, x[-2:]
    (v, p), v' = g angle. The same blocks as :func:`loop_discrete` (baseline PID/PI and the
    L1 with the core's matrices), each given the command r: the angle error r - angle, the
    L1's reference model driven by PhiBr r."""
    b = _cascade_blocks(params, axis)
    T = b.T
    J, tm = params.inertia_total[axis], params.quad.motor_tau
    # plant [angle, w, tau, v, p], ZOH on the torque command
    Ac = np.zeros((5, 5))
    Ac[0, 1], Ac[1, 2], Ac[2, 2], Ac[3, 0], Ac[4, 3] = 1, 1 / J, -1 / tm, g, 1
    Bc = np.zeros((5, 1))
    Bc[2, 0] = 1 / tm
    E = sla.expm(np.block([[Ac, Bc], [np.zeros((1, 6))]]) * T)
    Ap, Bp = E[:5, :5], E[:5, 5:]
    n_c = 3 + (_L1_STATES if l1 else 0)
    n = 5 + n_c

    def f(x, r):
        u, c = _cascade_step(b, x[5:5 + n_c], x[0], x[1], r, l1)
        out = np.zeros(n)
        out[0:5] = Ap @ x[0:5] + Bp[:, 0] * u
        out[5:5 + n_c] = c
        return out

    A = np.column_stack([f(np.eye(n)[i], 0.0) for i in range(n)])
    B = f(np.zeros(n), 1.0)[:, None]
    return A, B, T


def position_loop_discrete(params: FlightControllerParams | None = None, axis: int = 0, *,
                           l1: bool = False) -> DiscreteLoop:
    """The sampled position loop of W axis 0 (x), 1 (y) or 2 (z), broken at its output, the
    acceleration command a (position_control.cpp), at the position loop's period.

    The controller: a = kp (-p) + ki x_I - kd x_D (D on the measured velocity through its
    filter, updated before use; x_I+ = x_I - p Ts), the position and velocity read at its
    step. The plant from a, held for one position period, to (p, v) at the next: x and y
    through the attitude loop, closed at its own rate (:func:`_attitude_closed`, pitch for x,
    roll for y, the angle command a / g from the small-angle thrust direction), the
    translation v' = g angle; z through the motors' first-order lag (thrust tracks m a with
    motor_tau), v' = thrust / m - g. Lifted exactly: the attitude rate's steps in one
    position period composed. The state estimate is taken as the truth (its latency is
    outside; the delay margin tells how much it may be)."""
    params = params or FlightControllerParams()
    pid = (params.position.x, params.position.y, params.position.z)[axis]
    Tp = 1.0 / params.pos_rate_hz
    g = params.position.gravity
    if axis == 2:
        tm = params.quad.motor_tau
        Ac = np.array([[0, 1, 0], [0, 0, 1], [0, 0, -1 / tm]])
        Bc = np.array([[0], [0], [1 / tm]])
        E = sla.expm(np.block([[Ac, Bc], [np.zeros((1, 4))]]) * Tp)
        As, Bs = E[:3, :3], E[:3, 3:]
        ip, iv = 0, 1
    else:
        Af, Bf, Ta = _attitude_closed(params, 1 if axis == 0 else 0, l1, g)
        m = int(round(Tp / Ta))
        if abs(m * Ta - Tp) > 1e-9 * Tp:
            raise ValueError(f"pos_rate_hz = {params.pos_rate_hz} must divide att_rate_hz = {params.att_rate_hz}")
        As = np.linalg.matrix_power(Af, m)
        Bs = sum(np.linalg.matrix_power(Af, i) for i in range(m)) @ Bf / g  # r = a / g
        ip, iv = 4, 3
    ns = As.shape[0]
    ad = 1 - np.exp(-Tp / pid.tau_d)
    n = ns + 2

    def f(x, up):
        p, v = x[ip], x[iv]
        xI, xD = x[ns], x[ns + 1]
        xD_new = xD + ad * (v - xD)
        a = pid.kp * (-p) + pid.ki * xI - pid.kd * xD_new
        out = np.zeros(n)
        out[:ns] = As @ x[:ns] + Bs[:, 0] * up
        out[ns], out[ns + 1] = xI + Tp * (-p), xD_new
        return out, a

    A = np.zeros((n, n))
    C = np.zeros((1, n))
    for i in range(n):
        A[:, i], C[0, i] = f(np.eye(n)[i], 0.0)
    b, dd = f(np.zeros(n), 1.0)
    return DiscreteLoop(A, b[:, None], C, np.array([[dd]]), Tp)


def position_margins(params: FlightControllerParams | None = None, axis: int = 0, *, l1: bool = False) -> Margins:
    """Gain/phase margins (and PM / w_gc) of the sampled position loop of W axis ``axis``
    (:func:`position_loop_discrete`), as :func:`margins` for the attitude loop."""
    loop = position_loop_discrete(params, axis, l1=l1)
    w = np.logspace(-2, np.log10(0.999 * np.pi / loop.Ts), 8000)
    return _margins(w, loop.response(w))


def margins(params: FlightControllerParams | None = None, axis: int = 0, *, l1: bool = False,
            payload: bool = False) -> Margins:
    """Gain/phase margins (and PM / w_gc) of the sampled loop at the plant input."""
    loop = loop_discrete(params, axis, l1=l1, payload=payload)
    w = np.logspace(-2, np.log10(0.999 * np.pi / loop.Ts), 8000)
    return _margins(w, loop.response(w))


def margins_continuous(params: FlightControllerParams | None = None, axis: int = 0) -> Margins:
    w, L = baseline_loop_continuous(params, axis)
    return _margins(w, L)
