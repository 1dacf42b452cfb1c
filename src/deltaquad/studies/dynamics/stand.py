"""Test stand: the arm's base fixed to the world, its servos driven along the inverse
kinematics of a platform trajectory, the truth read from MuJoCo.

This is the validation rig of docs/dynamics.md. Gravity expressed in D stands for the
airframe's tilt. Each step records the state it starts from and what MuJoCo computed
there (with ``mj_step`` the sensors, accelerations and energies belong to the state
before the integration), so every row is one consistent (q, qdot, qddot, wrench) sample.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from deltaquad.delta import GRAVITY_D
from deltaquad.sim.mjcf import HOME_D, delta_home_qpos, robot_model
from deltaquad.sim.params import PhysicsOptions, ServoLoop
from deltaquad.trajectory import min_jerk


def lissajous(centre, amplitude, freq_hz, t, ratios=(1.0, 1.5, 2.0), phase=(0.0, math.pi / 2, 0.0),
              ramp: float = 0.25):
    """3D Lissajous p = c + A_k e(t) sin(2 pi f r_k t + phase_k), with v, a; (N,3) each.

    e(t) is a minimum-jerk ramp from 0 to 1 over ``ramp`` seconds, so the figure starts at
    rest at the centre (the stand settles there first) and reaches full amplitude."""
    t = np.asarray(t, float)[:, None]
    w = 2 * math.pi * freq_hz * np.asarray(ratios, float)
    A = np.asarray(amplitude, float)
    arg = w * t + np.asarray(phase, float)
    e, ed, edd = min_jerk(0.0, 1.0, ramp, t[:, 0])
    s, c = np.sin(arg), np.cos(arg)
    p = np.asarray(centre, float) + A * e * s
    v = A * (ed * s + e * w * c)
    a = A * (edd * s + 2 * ed * w * c - e * w**2 * s)
    return p, v, a


@dataclass
class StandRun:
    """Samples of one stand run, all at the step's starting state. SI units, frame D."""

    t: np.ndarray            # (N,) s
    qpos: np.ndarray         # (N, nq)
    qvel: np.ndarray         # (N, nv)
    qacc: np.ndarray         # (N, nv)
    p_D: np.ndarray          # (N,3) platform (or tool point) position
    v_D: np.ndarray          # (N,3)
    a_D: np.ndarray          # (N,3)
    joint: np.ndarray        # (N,3) actuated joint angles
    joint_vel: np.ndarray    # (N,3)
    joint_acc: np.ndarray    # (N,3)
    actuator_torque: np.ndarray  # (N,3) N m, what the servos applied
    force_D: np.ndarray      # (N,3) N, wrench the arm exerts on its base (weight included)
    torque_D: np.ndarray     # (N,3) N m, about the D origin
    loop_violation: np.ndarray   # (N,) m, largest loop-closure gap (stand.loop_gap)
    energy: np.ndarray       # (N,2) J, potential and kinetic (NaN unless options.energy)
    step_seconds: float      # wall time per mj_step [s]


def servo_ctrl(servo: ServoLoop, theta_ref, theta_dot_ref):
    """ctrl of the builder's affine servo so that it applies
    kp (theta_ref - theta) + kv (theta_dot_ref - theta_dot)."""
    return np.asarray(theta_ref) + servo.kv / servo.kp * np.asarray(theta_dot_ref)


def _ids(model, names, kind):
    import mujoco

    return [mujoco.mj_name2id(model, kind, n) for n in names]


def run_delta(g, m, traj, duration: float, *, gravity_D=GRAVITY_D, options=None,
              servo=None, record_every: int = 1, settle: float = 0.3) -> StandRun:
    """Drive the Delta on the stand along ``traj(t) -> (p, v, a)`` (arrays (N,3)) for
    ``duration`` seconds; servo targets from the core IK and joint motion at each step.

    The arm first holds the trajectory's start for ``settle`` seconds (not recorded) so
    that the servos' sag under gravity has died out: the trajectory must start at rest."""
    import mujoco

    from deltaquad import delta as _delta

    opts = options or PhysicsOptions()
    servo = servo or ServoLoop()
    model = robot_model("delta", g, m, servo=servo, options=opts, fixed_base=True, tilt_gravity_D=gravity_D)
    data = mujoco.MjData(model)
    h = model.opt.timestep
    n = int(round(duration / h))
    t = np.arange(n) * h
    p, v, a = traj(t)
    th, thd, _ = _delta.joint_motion(g, p, v, a)
    ctrl = servo_ctrl(servo, th, thd)
    data.qpos[:] = delta_home_qpos(model, g, p[0])
    # initial joint rates consistent with the trajectory (rods from a least-squares solve)
    hinge = _ids(model, [f"theta_{i}" for i in range(3)], mujoco.mjtObj.mjOBJ_JOINT)
    slide = _ids(model, [f"platform_{x}" for x in "xyz"], mujoco.mjtObj.mjOBJ_JOINT)
    hq = np.array([model.jnt_qposadr[j] for j in hinge])
    hv = np.array([model.jnt_dofadr[j] for j in hinge])
    sq = np.array([model.jnt_qposadr[j] for j in slide])
    sv = np.array([model.jnt_dofadr[j] for j in slide])
    _set_consistent_velocity(model, data, hv, sv, thd[0], v[0])
    _settle(model, data, ctrl[0], settle)
    return _run(model, data, n, t, ctrl, record_every, hq, hv, sq, sv, loops=True)


def _settle(model, data, ctrl0, seconds: float) -> None:
    import mujoco

    data.ctrl[-3:] = ctrl0
    for _ in range(int(round(seconds / model.opt.timestep))):
        mujoco.mj_step(model, data)


def _loop_jacobian(model, data):
    """(rows, nv) Jacobian of the loop-closure constraints (every equality row of the stand
    model, whatever the Delta's representation; the builder's Jacobians are dense)."""
    import mujoco

    J = data.efc_J.reshape(data.nefc, model.nv)
    return J[data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY]


def loop_gap(model, data) -> float:
    """Largest loop-closure violation [m] at the state MuJoCo last computed: per equality,
    the norm of its rows' residuals (a connect's site gap; a tendon's length error)."""
    import mujoco

    eq = data.efc_type[:data.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    if not eq.any():
        return 0.0
    ids, pos = data.efc_id[:data.nefc][eq], data.efc_pos[:data.nefc][eq]
    return float(max(np.linalg.norm(pos[ids == e]) for e in np.unique(ids)))


def _set_consistent_velocity(model, data, hv, sv, thd0, v0):
    """qvel with the hinge and slide rates given and the rods' rates from the loop Jacobian."""
    import mujoco

    mujoco.mj_forward(model, data)
    qvel = np.zeros(model.nv)
    qvel[hv], qvel[sv] = thd0, v0
    J = _loop_jacobian(model, data)
    free = np.setdiff1d(np.arange(model.nv), np.concatenate([hv, sv]))
    if free.size:
        qvel[free] = np.linalg.lstsq(J[:, free], -J @ qvel, rcond=None)[0]
    data.qvel[:] = qvel
    mujoco.mj_forward(model, data)


def _run(model, data, n, t, ctrl, every, hq, hv, sq, sv, loops: bool) -> StandRun:
    import time

    import mujoco

    fs = model.sensor("arm_force").adr[0]
    ts = model.sensor("arm_torque").adr[0]
    tip = model.site("platform").id
    k = (n + every - 1) // every
    out = {key: np.empty((k, w)) for key, w in (("qpos", model.nq), ("qvel", model.nv), ("qacc", model.nv),
                                                  ("tau", 3), ("force", 3), ("torque", 3), ("energy", 2),
                                                  ("tip", 3))}
    viol = np.zeros(k)
    j = 0
    t0 = time.perf_counter()
    for step in range(n):
        rec = step % every == 0
        if rec:
            out["qpos"][j] = data.qpos
            out["qvel"][j] = data.qvel
        data.ctrl[-3:] = ctrl[step]
        mujoco.mj_step(model, data)
        if rec:
            out["qacc"][j] = data.qacc
            out["tau"][j] = data.actuator_force[-3:]
            out["force"][j] = -data.sensordata[fs:fs + 3]
            out["torque"][j] = -data.sensordata[ts:ts + 3]
            out["energy"][j] = data.energy
            out["tip"][j] = data.site_xpos[tip]
            if loops:
                viol[j] = loop_gap(model, data)
            j += 1
    dt = (time.perf_counter() - t0) / n
    tt = t[::every]
    if sq is not None:
        p, v, a = out["qpos"][:, sq], out["qvel"][:, sv], out["qacc"][:, sv]
    else:
        p, v, a = out["tip"], np.full((k, 3), np.nan), np.full((k, 3), np.nan)
    return StandRun(t=tt, qpos=out["qpos"], qvel=out["qvel"], qacc=out["qacc"], p_D=p, v_D=v, a_D=a,
                    joint=out["qpos"][:, hq], joint_vel=out["qvel"][:, hv], joint_acc=out["qacc"][:, hv],
                    actuator_torque=out["tau"], force_D=out["force"], torque_D=out["torque"],
                    loop_violation=viol, energy=out["energy"], step_seconds=dt)


def run_serial(s, q_traj, duration: float, *, gravity_D=GRAVITY_D, options=None, servo=None,
               record_every: int = 1, settle: float = 0.3) -> StandRun:
    """Drive the serial arm on the stand along joint trajectory ``q_traj(t) -> (q, qd, qdd)``,
    after holding its start for ``settle`` seconds (see :func:`run_delta`)."""
    import mujoco

    opts = options or PhysicsOptions()
    servo = servo or ServoLoop()
    model = robot_model(s, servo=servo, options=opts, fixed_base=True, tilt_gravity_D=gravity_D)
    data = mujoco.MjData(model)
    h = model.opt.timestep
    n = int(round(duration / h))
    t = np.arange(n) * h
    q, qd, _ = q_traj(t)
    hinge = _ids(model, [f"q_{i}" for i in range(3)], mujoco.mjtObj.mjOBJ_JOINT)
    hq = np.array([model.jnt_qposadr[j] for j in hinge])
    hv = np.array([model.jnt_dofadr[j] for j in hinge])
    data.qpos[hq] = q[0]
    data.qvel[hv] = qd[0]
    mujoco.mj_forward(model, data)
    ctrl = servo_ctrl(servo, q, qd)
    _settle(model, data, ctrl[0], settle)
    return _run(model, data, n, t, ctrl, record_every, hq, hv, None, None, loops=False)


THESIS_MOVE = dict(p0=(0.0, 0.08, -0.18), p1=HOME_D, duration=0.5)
