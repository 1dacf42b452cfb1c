"""A rigid-body test plant for the flight controller (a reference model that
lives only in the tests; the simulator's plant is MuJoCo, deltaquad.sim).

Airframe rotational dynamics J w' = tau - w x J w + tau_dist (thesis 3.1.3)
with the total inertia (airframe + arm at rest), attitude kept as a rotation
matrix, four rotors with first-order speed lag (motor_tau) whose thrust
k_F w^2 and drag torque -spin k_Q w^2 are summed here from the rotor
positions (independently of the core's mixer matrix). Integrated with RK4 at
``plant_dt`` (1 kHz), the controller called at 500 Hz with zero-order-held
motor commands. Translation is not simulated (hover, attitude only).
"""

from __future__ import annotations

import numpy as np

from deltaquad import _core


def euler_zyx(R: np.ndarray) -> np.ndarray:
    """roll, pitch, yaw of R_WB = Rz(yaw) Ry(pitch) Rx(roll) (eq. 3.1)."""
    return np.array([np.arctan2(R[2, 1], R[2, 2]), -np.arcsin(np.clip(R[2, 0], -1, 1)), np.arctan2(R[1, 0], R[0, 0])])


def _skew(w):
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def _expso3(v):
    th = np.linalg.norm(v)
    K = _skew(v)
    if th < 1e-12:
        return np.eye(3) + K
    return np.eye(3) + np.sin(th) / th * K + (1 - np.cos(th)) / th**2 * K @ K


class RigidBodyPlant:
    def __init__(self, params, plant_dt: float = 1e-3):
        q = params.quad
        self.J = np.diag(np.asarray(params.inertia_total))
        self.Jinv = np.linalg.inv(self.J)
        self.kF, self.kQ, self.tau_m = q.k_F, q.k_Q, q.motor_tau
        s = q.arm_length / np.sqrt(2)
        self.r = np.array([[s, -s], [-s, -s], [-s, s], [s, s]])  # rotor 1..4: FR, BR, BL, FL (quadrotor.hpp)
        self.spin = np.array([1.0, -1.0, 1.0, -1.0])             # CCW, CW, CCW, CW
        self.dt = plant_dt
        hover = np.sqrt(params.position.mass * params.position.gravity / (4 * q.k_F))
        self.omega = np.full(4, hover)
        self.R = np.eye(3)
        self.w = np.zeros(3)

    def torque(self, omega):
        F = self.kF * omega**2
        return np.array([np.sum(self.r[:, 1] * F), -np.sum(self.r[:, 0] * F), -np.sum(self.spin * self.kQ * omega**2)])

    def advance(self, omega_cmd, tau_dist, duration):
        n = int(round(duration / self.dt))
        a = 1 - np.exp(-self.dt / self.tau_m)
        for _ in range(n):
            om0 = self.omega
            om1 = om0 + a * (omega_cmd - om0)  # exact first-order lag over the substep
            f = lambda w, om: self.Jinv @ (self.torque(om) + tau_dist - np.cross(w, self.J @ w))
            h = self.dt
            omm = 0.5 * (om0 + om1)
            k1 = f(self.w, om0)
            k2 = f(self.w + 0.5 * h * k1, omm)
            k3 = f(self.w + 0.5 * h * k2, omm)
            k4 = f(self.w + h * k3, om1)
            w_new = self.w + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            self.R = self.R @ _expso3(0.5 * h * (self.w + w_new))
            self.w = w_new
            self.omega = om1

    def sensors(self):
        s = _core.Sensors()
        s.att = euler_zyx(self.R)
        s.rate_B = self.w.copy()
        return s


def step_torque_response(params, *, enable_l1: bool, torque_B=(0.0196, 0.0, 0.0), t_step=0.5, t_end=10.0):
    """Hover, level attitude command; a body torque step at t_step. Returns (t, rpy (N,3), telemetry list)."""
    params.enable_position = False
    params.enable_ctf = False
    params.enable_ee_hold = False
    params.enable_l1 = enable_l1
    fc = _core.FlightController()
    assert fc.init(params) == _core.Status.ok
    plant = RigidBodyPlant(params)
    sp = _core.Setpoints()
    sp.thrust = params.position.mass * params.position.gravity
    sp.theta = np.array([0.5, 0.5, 0.5])
    dt = 1.0 / params.att_rate_hz
    n = int(round(t_end / dt))
    t = np.arange(n) * dt
    rpy = np.zeros((n, 3))
    ua = np.zeros((n, 2))
    tau = np.asarray(torque_B, dtype=float)
    for k in range(n):
        s = plant.sensors()
        rpy[k] = s.att
        out = fc.step(dt, s, sp)
        ua[k] = out.telemetry.torque_l1_B[:2]
        plant.advance(np.asarray(out.omega), tau if t[k] >= t_step else np.zeros(3), dt)
    return t, rpy, ua


def peak_and_recovery(t, x, t_step):
    """Peak |x| after t_step and the time after the step from which |x| stays within 10 % of it."""
    m = t >= t_step
    a = np.abs(x[m])
    pk = a.max()
    above = np.nonzero(a > 0.1 * pk)[0]
    return pk, (t[m][above[-1]] - t_step) if len(above) else 0.0
