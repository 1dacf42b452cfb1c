"""MJCF builder: the Delta (closed chains) and the serial arm, on the airframe or on a
fixed test stand, generated from the same parameter objects as the core's model.

Delta modelling (docs/dynamics.md, "MuJoCo model"): each upper arm is a body on a hinge
about its actuated axis (``theta_i``, read directly as the joint angle of docs/conventions.md through
the joint's ``ref``). Each lower parallelogram is ONE rod of the whole link's mass and
inertia on a universal joint at the elbow, closed onto the platform by a ``connect``
equality between the rod-end site and the platform-joint site. The parallelograms' only
kinematic job, keeping the platform parallel to the base, is done by three slide joints
of the platform on the base (``platform_x/y/z``, read directly as p in D): the couples the
parallelograms would carry reach the base through the slides instead of through the upper
arms, which changes no body's motion and not the total base wrench (they are internal).
The rods then follow exactly the motion of the real parallelogram rods (both rods of a
parallelogram have the same velocity field, see docs/dynamics.md).

Sites: ``imu``, ``rotor_0..3`` (airframe), ``delta_base`` / ``serial_base`` (frame D, with
the force/torque sensors ``arm_force`` / ``arm_torque``: the wrench the airframe exerts on
the arm), ``platform``, ``end_effector``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .params import PhysicsOptions, ServoLoop

PHI = (-math.pi / 2, math.pi / 6, 5 * math.pi / 6)  # arm azimuths (docs/conventions.md)
HOME_D = (0.0, 0.0, -0.18)  # thesis 6.1.1: end of the move, below the centre of mass


def _f(x) -> str:
    return " ".join(f"{float(v):.12g}" for v in np.ravel(x))


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _quat(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix."""
    q = np.empty(4)
    tr = np.trace(R)
    if tr > 0:
        s = 2 * math.sqrt(tr + 1)
        q[:] = (0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s)
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2 * math.sqrt(1 + R[i, i] - R[j, j] - R[k, k])
        q[0] = (R[k, j] - R[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (R[j, i] + R[i, j]) / s
        q[1 + k] = (R[k, i] + R[i, k]) / s
    return q / np.linalg.norm(q)


def _rod_inertia(d: np.ndarray, transverse: float, axial: float) -> str:
    """fullinertia (xx yy zz xy xz yz) of a thin rod along unit d."""
    I = transverse * (np.eye(3) - np.outer(d, d)) + axial * np.outer(d, d)
    return _f([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])


@dataclass(frozen=True)
class DeltaHome:
    """Home configuration the Delta's XML is written in (qpos0): platform at ``p_D``."""

    p_D: tuple
    theta: tuple
    rod_dir: tuple  # unit link directions in each upper arm's frame at home


def delta_home(g, p_D=HOME_D) -> DeltaHome:
    """Joint angles (core IK, docs/conventions.md) and rod directions at ``p_D``."""
    from .. import delta as _delta

    p = np.asarray(p_D, dtype=float)
    if abs(p[0]) > 1e-12 or abs(p[1]) > 1e-12:
        raise ValueError(f"home p_D = {p.tolist()} is invalid: must lie on the base axis (x = y = 0), "
                         "where every rod is in its upper arm's plane")
    th = _delta.inverse_kinematics(g, p)
    dirs = []
    for i in range(3):
        R_arm = _rz(PHI[i]) @ _ry(th[i])
        elbow = _rz(PHI[i]) @ np.array([g.base_radius + g.upper_arm * math.cos(th[i]), 0.0,
                                         -g.upper_arm * math.sin(th[i])])
        s = p + _rz(PHI[i]) @ np.array([g.platform_radius, 0.0, 0.0]) - elbow
        dirs.append(tuple(R_arm.T @ (s / np.linalg.norm(s))))
    return DeltaHome(tuple(p), tuple(th), tuple(dirs))


def _actuator(name: str, joint: str, servo: ServoLoop, lo: float, hi: float) -> str:
    return (f'<general name="{name}" joint="{joint}" gaintype="fixed" biastype="affine" gainprm="{servo.kp:.12g}" '
            f'biasprm="0 {-servo.kp:.12g} {-servo.kv:.12g}" ctrlrange="{lo - 1:.6g} {hi + 1:.6g}" '
            f'forcerange="{-servo.stall_torque:.12g} {servo.stall_torque:.12g}"/>')


def delta_xml(g, m, servo: ServoLoop, opts: PhysicsOptions, home: DeltaHome | None = None):
    """Body XML of the Delta (children of the body that carries frame D) and its
    <equality>, <actuator>, <sensor> items. Returns a dict of XML strings."""
    home = home or delta_home(g)
    L, l, R, r = g.upper_arm, g.lower_arm, g.base_radius, g.platform_radius
    I1c = m.upper_arm_inertia - m.upper_arm_mass * m.upper_arm_com**2  # about the CoM (parallel axis)
    rod_axial = m.lower_link_mass * 0.002**2 / 2  # 2 mm rod radius: small, keeps M positive definite
    sol = f'solref="{opts.solref_timeconst:.6g} 1" solimp="{opts.loop_impedance} {opts.loop_impedance} 0.001 0.5 2"'
    bodies, eq, act = [], [], []
    for i in range(3):
        Rb = _rz(PHI[i]) @ _ry(home.theta[i])
        d0 = np.array(home.rod_dir[i])
        w0 = np.cross([0.0, 1.0, 0.0], d0)
        w0 /= np.linalg.norm(w0)
        bodies.append(f'''
      <body name="upper_arm_{i}" pos="{_f(_rz(PHI[i]) @ [R, 0, 0])}" quat="{_f(_quat(Rb))}">
        <joint name="theta_{i}" type="hinge" axis="0 1 0" ref="{home.theta[i]:.15g}"
               range="{g.theta_min:.12g} {g.theta_max:.12g}"/>
        <inertial pos="{m.upper_arm_com:.12g} 0 0" mass="{m.upper_arm_mass:.12g}"
                  diaginertia="{1e-3 * I1c + 1e-12:.6g} {I1c:.12g} {I1c:.12g}"/>
        <geom class="visual" type="capsule" fromto="0 0 0 {L:.12g} 0 0" size="0.004"/>
        <body name="lower_link_{i}" pos="{L:.12g} 0 0">
          <joint name="elbow_{i}_a" type="hinge" axis="0 1 0"/>
          <joint name="elbow_{i}_b" type="hinge" axis="{_f(w0)}"
                 range="{-g.passive_max:.12g} {g.passive_max:.12g}"/>
          <inertial pos="{_f(d0 * l / 2)}" mass="{m.lower_link_mass:.12g}"
                    fullinertia="{_rod_inertia(d0, m.lower_link_inertia, rod_axial)}"/>
          <geom class="visual" type="capsule" fromto="0 0 0 {_f(d0 * l)}" size="0.003"/>
          <site name="rod_end_{i}" pos="{_f(d0 * l)}" size="0.003"/>
        </body>
      </body>''')
        eq.append(f'<connect name="loop_{i}" site1="rod_end_{i}" site2="platform_joint_{i}" {sol}/>')
        act.append(_actuator(f"servo_{i}", f"theta_{i}", servo, g.theta_min, g.theta_max))
    p = home.p_D
    joints = "".join(f'\n        <joint name="platform_{ax}" type="slide" axis="{_f(np.eye(3)[k])}" ref="{p[k]:.15g}"/>'
                     for k, ax in enumerate("xyz"))
    pj = "".join(f'\n        <site name="platform_joint_{i}" pos="{_f(_rz(PHI[i]) @ [r, 0, 0])}" size="0.003"/>'
                 for i in range(3))
    off = np.asarray(m.payload_offset, dtype=float)
    payload = ""
    if m.payload_mass > 0:
        payload = f'''
        <body name="payload" pos="{_f(off)}">
          <inertial pos="0 0 0" mass="{m.payload_mass:.12g}" diaginertia="0 0 0"/>
          <geom class="visual" type="sphere" size="0.012"/>
        </body>'''
    bodies.append(f'''
      <body name="platform" pos="{_f(p)}">{joints}
        <inertial pos="0 0 0" mass="{m.platform_mass:.12g}" diaginertia="1e-6 1e-6 1e-6"/>
        <geom class="visual" type="cylinder" size="{r:.12g} 0.003"/>
        <site name="platform" size="0.004"/>
        <site name="end_effector" pos="{_f(off)}" size="0.004"/>{pj}{payload}
      </body>''')
    return dict(bodies="".join(bodies), equality="\n    ".join(eq), actuator="\n    ".join(act),
                home_theta=home.theta, home_p=home.p_D, home_ctrl=home.theta)


def delta_home_qpos(model, g, p_D, theta=None) -> np.ndarray:
    """Consistent qpos of the Delta for platform position ``p_D`` (rods from the loop closure)."""
    import mujoco

    from .. import delta as _delta

    p = np.asarray(p_D, dtype=float)
    th = _delta.inverse_kinematics(g, p) if theta is None else np.asarray(theta, dtype=float)
    qpos = model.qpos0.copy()
    for i in range(3):
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"theta_{i}")
        qpos[model.jnt_qposadr[jid]] = th[i]
        R_arm = _rz(PHI[i]) @ _ry(th[i])
        elbow = _rz(PHI[i]) @ np.array([g.base_radius + g.upper_arm * math.cos(th[i]), 0.0,
                                         -g.upper_arm * math.sin(th[i])])
        s = p + _rz(PHI[i]) @ np.array([g.platform_radius, 0.0, 0.0]) - elbow
        d = R_arm.T @ (s / np.linalg.norm(s))
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"lower_link_{i}")
        ipos = model.body_ipos[bid]
        d0 = ipos / np.linalg.norm(ipos)
        # rod direction = R_y(a) R_w(b) d0 with w = y x d0: R_w(b) d0 = cos b d0 - sin b y
        b = -math.asin(float(np.clip(d[1], -1, 1)))
        psi = lambda v: math.atan2(-v[2], v[0])  # noqa: E731  angle about +y in the xz plane
        a = psi(d) - psi(d0)
        ja = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"elbow_{i}_a")
        jb = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"elbow_{i}_b")
        qpos[model.jnt_qposadr[ja]] = a
        qpos[model.jnt_qposadr[jb]] = b
    for k, ax in enumerate("xyz"):
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"platform_{ax}")
        qpos[model.jnt_qposadr[jid]] = p[k]
    return qpos


def serial_xml(s, servo: ServoLoop, home_q=(0.0, 0.0, 0.0), theta_range=(-math.pi, math.pi)):
    """Body XML of the serial arm (children of the body carrying frame D), actuators.
    ``home_q``: joint angles of the hover keyframe [rad]."""
    lo, hi = theta_range
    inert = []
    for k in range(3):
        inert.append(f'<inertial pos="{_f(s.link_com[k])}" mass="{s.link_mass[k]:.12g}" '
                     f'diaginertia="{_f(s.link_inertia[k])}"/>')
    payload = ""
    if s.payload_mass > 0:
        payload = f'''
            <body name="payload" pos="{s.fore_link:.12g} 0 0">
              <inertial pos="0 0 0" mass="{s.payload_mass:.12g}" diaginertia="0 0 0"/>
              <geom class="visual" type="sphere" size="0.012"/>
            </body>'''
    bodies = f'''
      <body name="link_0">
        <joint name="q_0" type="hinge" axis="0 0 1"/>
        {inert[0]}
        <geom class="visual" type="box" pos="{_f(s.link_com[0])}" size="0.018 0.025 0.018"/>
        <body name="link_1" pos="0 0 {-s.shoulder_drop:.12g}">
          <joint name="q_1" type="hinge" axis="0 1 0"/>
          {inert[1]}
          <geom class="visual" type="capsule" fromto="0 0 0 {s.upper_link:.12g} 0 0" size="0.005"/>
          <body name="link_2" pos="{s.upper_link:.12g} 0 0">
            <joint name="q_2" type="hinge" axis="0 1 0"/>
            {inert[2]}
            <geom class="visual" type="capsule" fromto="0 0 0 {s.fore_link:.12g} 0 0" size="0.004"/>
            <site name="platform" pos="{s.fore_link:.12g} 0 0" size="0.004"/>
            <site name="end_effector" pos="{s.fore_link:.12g} 0 0" size="0.004"/>{payload}
          </body>
        </body>
      </body>'''
    act = "\n    ".join(_actuator(f"servo_{k}", f"q_{k}", servo, lo, hi) for k in range(3))
    return dict(bodies=bodies, equality="", actuator=act, home_q=tuple(home_q), home_ctrl=tuple(home_q))
