"""Analytic arm models (the core, through :mod:`deltaquad.delta` / :mod:`deltaquad.serial`)
against the MuJoCo stand: error figures of docs/dynamics.md.

The model is evaluated at the motion MuJoCo actually produced (platform p, v, a read
from its slide joints; serial joints q, qd, qdd), so the figures measure the model's
mechanics, not the servos' tracking. Errors are in percent of the truth:
RMS = sqrt(mean |e|^2) / sqrt(mean |truth|^2), peak = max |e| / max |truth|.
"""

from __future__ import annotations

import math

import numpy as np

from deltaquad import delta as _delta
from deltaquad import serial as _serial
from deltaquad.sim.mjcf import HOME_D
from deltaquad.sim.params import PhysicsOptions
from deltaquad.trajectory import min_jerk

from .stand import THESIS_MOVE, lissajous, run_delta, run_serial

G = 9.81
#: Delta moves of docs/dynamics.md: (trajectory, duration [s]).
MOVES = {
    "thesis_move": (lambda t: min_jerk(THESIS_MOVE["p0"], THESIS_MOVE["p1"], THESIS_MOVE["duration"], t), 0.6),
    "lissajous_2hz": (lambda t: lissajous((0.0, 0.0, -0.2), (0.06, 0.06, 0.04), 2.0, t), 1.25),
}


def tilt_gravity(roll_deg: float, pitch_deg: float = 0.0) -> np.ndarray:
    """Gravity in D for an airframe rolled then pitched (R_WB = Rx(roll) Ry(pitch)):
    g_D = R_WB^T (0, 0, -9.81)."""
    r, p = math.radians(roll_deg), math.radians(pitch_deg)
    Rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    Ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    return (Rx @ Ry).T @ np.array([0.0, 0.0, -G])


def errors(model: np.ndarray, truth: np.ndarray) -> tuple[float, float]:
    """(RMS %, peak %) of model - truth relative to the truth, rows are vectors."""
    e = model - truth
    rms = math.sqrt(np.mean(np.sum(e**2, axis=1)) / np.mean(np.sum(truth**2, axis=1)))
    peak = np.max(np.linalg.norm(e, axis=1)) / np.max(np.linalg.norm(truth, axis=1))
    return 100 * rms, 100 * peak


def power_residual(run, tau_model) -> dict:
    """Power balance: sum tau_i thetadot_i against d(KE + PE)/dt of MuJoCo (central
    differences of mj energies); residual RMS in % of the RMS power, for the model's
    torques and for the servos' own torques (both O(timestep): the integrator's energy
    error), and the model's power against the servos' power."""
    E = run.energy.sum(axis=1)
    h = run.t[1] - run.t[0]
    dE = (E[2:] - E[:-2]) / (2 * h)
    sl = slice(1, -1)
    p_model = np.sum(tau_model[sl] * run.joint_vel[sl], axis=1)
    p_servo = np.sum(run.actuator_torque[sl] * run.joint_vel[sl], axis=1)
    ref = math.sqrt(np.mean(dE**2))
    return dict(model=100 * math.sqrt(np.mean((p_model - dE) ** 2)) / ref,
                servo=100 * math.sqrt(np.mean((p_servo - dE) ** 2)) / ref,
                model_vs_servo=100 * math.sqrt(np.mean((p_model - p_servo) ** 2)) / ref, rms_power=ref)


def delta_case(g, m, move: str, gravity_D=(0.0, 0.0, -G), options: PhysicsOptions | None = None,
               record_every: int = 1) -> dict:
    """Run one Delta move on the stand and compare every model variant with the truth."""
    traj, duration = MOVES[move]
    run = run_delta(g, m, traj, duration, gravity_D=gravity_D, options=options, record_every=record_every)
    out = dict(run=run, loop_violation_mm=1e3 * float(run.loop_violation.max()),
               step_us=1e6 * run.step_seconds)
    for model in _delta.MODELS:
        r = _delta.base_reaction(g, m, run.p_D, run.v_D, run.a_D, gravity_D=gravity_D, model=model,
                                 check_limits=False)
        out[model] = dict(torque=errors(r.torque_D, run.torque_D), force=errors(r.force_D, run.force_D),
                          tau=errors(r.tau, run.actuator_torque), reaction=r)
    return out


#: Serial-arm tool paths: the thesis move, and a 2 Hz Lissajous kept off the yaw axis
#: (where the yaw rate of an out-of-plane motion is undefined).
SERIAL_MOVES = {
    "thesis_move": MOVES["thesis_move"],
    "lissajous_2hz": (lambda t: lissajous((0.0, 0.08, -0.19), (0.05, 0.05, 0.03), 2.0, t), 1.25),
}


def serial_moves(s):
    """Serial-arm joint trajectories along :data:`SERIAL_MOVES` (core IK / joint motion)."""
    def of(path):
        def q_traj(t):
            p, v, a = path(t)
            return _serial.joint_motion(s, p, v, a, yaw_hint=math.pi / 2)
        return q_traj
    return {name: (of(path), T) for name, (path, T) in SERIAL_MOVES.items()}


def serial_case(s, move: str, gravity_D=(0.0, 0.0, -G), options: PhysicsOptions | None = None) -> dict:
    """Run one serial-arm move on the stand; the RNEA at MuJoCo's joint motion vs the truth."""
    q_traj, duration = serial_moves(s)[move]
    run = run_serial(s, q_traj, duration, gravity_D=gravity_D, options=options)
    tau, f, t = _serial.inverse_dynamics(s, run.joint, run.joint_vel, run.joint_acc, gravity_D=gravity_D)
    return dict(run=run, torque=errors(t, run.torque_D), force=errors(f, run.force_D),
                tau=errors(tau, run.actuator_torque), tau_model=tau, step_us=1e6 * run.step_seconds)


__all__ = ["MOVES", "tilt_gravity", "errors", "power_residual", "delta_case", "serial_case", "serial_moves",
           "HOME_D", "SERIAL_MOVES"]
