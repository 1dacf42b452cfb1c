"""The MuJoCo model of the robot, built with MuJoCo's model-editing API (``mujoco.MjSpec``)
from the same parameter objects as the core's model: the airframe alone, or with the Delta
(closed chains) or the serial arm under it, or the arm alone on a fixed test stand.

Delta modelling (docs/dynamics.md, "MuJoCo model"): each upper arm is a body on a hinge
about its actuated axis (``theta_i``, read directly as the joint angle of
docs/conventions.md through the joint's ``ref``). Each lower parallelogram is ONE rod of
the whole link's mass and inertia on a universal joint at the elbow, closed onto the
platform by a ``connect`` equality between the rod-end site and the platform-joint site.
The parallelograms' only kinematic job, keeping the platform parallel to the base, is done
by three slide joints of the platform on the base (``platform_x/y/z``, read directly as p
in D): the couples the parallelograms would carry reach the base through the slides
instead of through the upper arms, which changes no body's motion and not the total base
wrench (they are internal). The rods then follow exactly the motion of the real
parallelogram rods (both rods of a parallelogram have the same velocity field).

Names: bodies ``airframe``, ``arm_mount``, ``delta_base`` / ``serial_base``, ``payload``;
sites ``imu``, ``rotor_0..3`` (numbered and placed as core/include/dq/quadrotor.hpp),
``delta_base`` / ``serial_base`` (frame D, with the force/torque sensors ``arm_force`` /
``arm_torque``: the wrench the airframe exerts on the arm), ``platform``,
``end_effector``; joints ``airframe`` (free), ``theta_i`` / ``q_i`` (servos); with
``free_payload``, the weld ``payload_grasp`` (payload held at the end effector; the plant
switches it off to release and on to grasp), else the payload body is rigid with the
platform / last link; the keyframe ``hover``; the actuators ``rotor_0..3`` and ``servo_i``
(unless ``actuators=False``: the flight plant applies both itself); with a :class:`Gripper`,
the geom ``gripper_pad`` and the last actuator ``gripper`` (adhesion); with landing legs, the
geoms ``gear_0..3``.

:func:`robot_spec` / :func:`airframe_spec` return the editable spec (``.to_xml()`` gives the
MJCF text, for viewers), :func:`robot_model` / :func:`airframe_model` the compiled model.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ..inertia import RX24F_MASS, RX24F_SIZE
from ..rotation import GRAVITY
from ..vehicle import QuadParams
from .params import PhysicsOptions, ServoLoop

PHI = (-math.pi / 2, math.pi / 6, 5 * math.pi / 6)  # arm azimuths (docs/conventions.md)
HOME_D = (0.0, 0.0, -0.18)  # thesis 6.1.1: end of the move, below the centre of mass
#: Half sizes of the airframe's collision box (landing gear) [m], assumed: 7-inch frame.
COLLISION_HALF_SIZE = (0.12, 0.12, 0.03)
#: Height of the airframe in the robot's home pose (qpos0 and the hover keyframe) [m].
HOME_HEIGHT = 0.5


@dataclass(frozen=True)
class Gripper:
    """An adhesion pad at the end effector (MuJoCo's adhesion actuator ``gripper`` on the
    carrier body, the platform or the serial arm's last link): a collision geom
    ``gripper_pad`` whose contacts within ``reach`` [m] carry an attraction of up to ``force``
    [N] (split over the pad's contacts) once the control is 1, building up with the time
    constant ``build_up`` [s] (a suction cup's or an electro-adhesive pad's). The pad is a
    disc of ``radius`` [m] and ``thickness`` [m] whose lower face is the end-effector site
    (on the serial arm, whose last link turns, a ball of ``radius`` centred on the tool point);
    the contact only attracts what it touches: a pad beyond ``reach`` of the object, or an
    object pulled away faster than the force holds it, is not grasped."""

    force: float = 2.0
    reach: float = 0.006
    build_up: float = 0.05
    radius: float = 0.02
    thickness: float = 0.004
    friction: float = 1.0

    def __post_init__(self) -> None:
        for name in ("force", "reach", "build_up", "radius", "thickness", "friction"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"gripper.{name} = {v!r} is invalid: must be finite and > 0")


def _add_gripper(spec, carrier, site_pos, gr: Gripper, serial: bool) -> None:
    """The pad under the end-effector site of ``carrier`` and its adhesion actuator."""
    t = gr.thickness
    kw = dict(name="gripper_pad", contype=1, conaffinity=1, group=2, density=0.0, rgba=(0.2, 0.2, 0.9, 1.0),
              margin=gr.reach, gap=gr.reach, friction=[gr.friction, 0.005, 0.0001], condim=4)
    if serial:  # the last link turns with q2 + q3: a ball pad centred on the tool point (the site)
        _geom(carrier, kw, type=mujoco.mjtGeom.mjGEOM_SPHERE, pos=list(site_pos), size=[gr.radius, 0, 0])
    else:  # the platform stays parallel to the base: a flat disc, its lower face at the site
        _geom(carrier, kw, type=mujoco.mjtGeom.mjGEOM_CYLINDER, pos=list(np.asarray(site_pos) + [0.0, 0.0, t / 2]),
              size=[gr.radius, t / 2, 0])
    a = spec.add_actuator(name="gripper", target=carrier.name, trntype=mujoco.mjtTrn.mjTRN_BODY,
                          dyntype=mujoco.mjtDyn.mjDYN_FILTEREXACT, gaintype=mujoco.mjtGain.mjGAIN_FIXED,
                          biastype=mujoco.mjtBias.mjBIAS_NONE)
    a.dynprm[0] = gr.build_up
    a.gainprm[0] = gr.force
    a.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    a.ctrlrange = [0.0, 1.0]

_VISUAL = dict(contype=0, conaffinity=0, group=2, density=0.0, rgba=(0.6, 0.6, 0.65, 1.0))
_COLLISION = dict(contype=1, conaffinity=1, group=3, density=0.0, rgba=(0.8, 0.3, 0.3, 0.3))
#: The rigid payload's sphere touches what the free payload's touches (contype 2, conaffinity 1).
_RIGID_PAYLOAD = dict(_VISUAL, contype=2, conaffinity=1)
_SITE = dict(rgba=(0.2, 0.8, 0.2, 1.0), group=4)
_T = mujoco.mjtObj


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _quat(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix (MuJoCo's mju_mat2Quat)."""
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).ravel())
    return q


def _geom(body, kind: dict, **kw):
    return body.add_geom(**{**kind, **kw})


def _site(body, name: str, pos=(0.0, 0.0, 0.0), size: float = 0.005, **kw):
    return body.add_site(name=name, pos=list(pos), size=[size, 0.005, 0.005], **{**_SITE, **kw})


def _inertial(body, mass: float, pos=(0.0, 0.0, 0.0), diag=None, full=None) -> None:
    body.explicitinertial = True
    body.mass = float(mass)
    body.ipos = list(pos)
    if full is not None:
        body.fullinertia = list(full)
    else:
        body.inertia = list(diag)


def _hinge(body, name: str, axis, *, ref: float = 0.0, limits=None):
    j = body.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(axis), ref=float(ref))
    if limits is not None:
        j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        j.range = list(limits)
    return j


_INTEGRATORS = {"Euler": mujoco.mjtIntegrator.mjINT_EULER, "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
                "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT, "RK4": mujoco.mjtIntegrator.mjINT_RK4}


def _new_spec(name: str, timestep: float, integrator: str) -> mujoco.MjSpec:
    """An empty spec: radians, inertias as given (not from geoms), limits where a range is set."""
    spec = mujoco.MjSpec()
    spec.modelname = name
    spec.compiler.degree = False
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.compiler.autolimits = True
    spec.option.timestep = float(timestep)
    spec.option.integrator = _INTEGRATORS[integrator]
    return spec


def _robot_spec_base(name: str, opts: PhysicsOptions, *, contact: bool = True, gravity=None) -> mujoco.MjSpec:
    """An empty spec with the solver settings of ``opts`` (docs/dynamics.md)."""
    spec = _new_spec(name, opts.timestep, opts.integrator)
    o = spec.option
    o.solver = {"Newton": mujoco.mjtSolver.mjSOL_NEWTON, "CG": mujoco.mjtSolver.mjSOL_CG,
                "PGS": mujoco.mjtSolver.mjSOL_PGS}[opts.solver]
    o.iterations = int(opts.iterations)
    o.tolerance = float(opts.tolerance)
    o.jacobian = mujoco.mjtJacobian.mjJAC_DENSE
    o.gravity = [0.0, 0.0, -GRAVITY] if gravity is None else [float(v) for v in gravity]
    if opts.energy:
        o.enableflags |= int(mujoco.mjtEnableBit.mjENBL_ENERGY)
    if not contact:
        o.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    if not opts.islands:  # one robot (and its payload): nothing for island discovery to split
        o.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_ISLAND)
    return spec


def _servo_actuator(spec, name: str, joint: str, servo: ServoLoop, lo: float, hi: float) -> None:
    """Position loop torque = kp (ctrl - q) - kv qdot within +-stall_torque (the plant
    switches these gains off and applies its own servo model)."""
    a = spec.add_actuator(name=name, target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                          gaintype=mujoco.mjtGain.mjGAIN_FIXED, biastype=mujoco.mjtBias.mjBIAS_AFFINE)
    a.gainprm[0] = servo.kp
    a.biasprm[:3] = [0.0, -servo.kp, -servo.kv]
    a.ctrllimited = a.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
    a.ctrlrange = [lo - 1.0, hi + 1.0]
    a.forcerange = [-servo.stall_torque, servo.stall_torque]


@dataclass(frozen=True)
class DeltaHome:
    """Home configuration the Delta is built in (qpos0): platform at ``p_D``."""

    p_D: tuple
    theta: tuple
    rod_dir: tuple  # unit link directions in each upper arm's frame at home


def _rod_direction(g, p, theta_i: float, i: int) -> np.ndarray:
    """Unit direction elbow -> platform joint of arm i, in the upper arm's frame."""
    R_arm = _rz(PHI[i]) @ _ry(theta_i)
    elbow = _rz(PHI[i]) @ np.array([g.base_radius + g.upper_arm * math.cos(theta_i), 0.0,
                                     -g.upper_arm * math.sin(theta_i)])
    s = p + _rz(PHI[i]) @ np.array([g.platform_radius, 0.0, 0.0]) - elbow
    return R_arm.T @ (s / np.linalg.norm(s))


def delta_home(g, p_D=HOME_D) -> DeltaHome:
    """Joint angles (core IK, docs/conventions.md) and rod directions at ``p_D``."""
    from .. import delta as _delta

    p = np.asarray(p_D, dtype=float)
    if abs(p[0]) > 1e-12 or abs(p[1]) > 1e-12:
        raise ValueError(f"home p_D = {p.tolist()} is invalid: must lie on the base axis (x = y = 0), "
                         "where every rod is in its upper arm's plane")
    th = _delta.inverse_kinematics(g, p)
    return DeltaHome(tuple(p), tuple(th), tuple(tuple(_rod_direction(g, p, th[i], i)) for i in range(3)))


def delta_home_qpos(model, g, p_D, theta=None) -> np.ndarray:
    """Consistent qpos of the Delta for platform position ``p_D`` (rods from the loop
    closure), for every representation of :data:`DELTA_MODELS`: the servo hinges, each rod's
    universal joint (``elbow_*_a``/``_b``), the platform's slides (its orientation joint, if
    any, level). The other joints keep ``model.qpos0``."""
    from .. import delta as _delta

    p = np.asarray(p_D, dtype=float)
    th = _delta.inverse_kinematics(g, p) if theta is None else np.asarray(theta, dtype=float)
    qpos = model.qpos0.copy()

    def adr(name: str) -> int:
        j = mujoco.mj_name2id(model, _T.mjOBJ_JOINT, name)
        return -1 if j < 0 else int(model.jnt_qposadr[j])

    psi = lambda v: math.atan2(-v[2], v[0])  # noqa: E731  angle about +y in the xz plane
    for i in range(3):
        qpos[adr(f"theta_{i}")] = th[i]
        d = _rod_direction(g, p, th[i], i)
        b = -math.asin(float(np.clip(d[1], -1, 1)))
        for rod in (f"lower_link_{i}", f"lower_link_{i}_0", f"lower_link_{i}_1"):
            bid = mujoco.mj_name2id(model, _T.mjOBJ_BODY, rod)
            if bid < 0:
                continue
            ipos = model.body_ipos[bid]
            d0 = ipos / np.linalg.norm(ipos)
            # rod direction = R_y(a) R_w(b) d0 with w = y x d0: R_w(b) d0 = cos b d0 - sin b y
            suffix = rod[len("lower_link"):]
            qpos[adr(f"elbow{suffix}_a")] = psi(d) - psi(d0)
            qpos[adr(f"elbow{suffix}_b")] = b
    for k, ax in enumerate("xyz"):
        qpos[adr(f"platform_{ax}")] = p[k]
    a = adr("platform_rot")
    if a >= 0:
        qpos[a:a + 4] = [1.0, 0.0, 0.0, 0.0]
    return qpos


def delta_joints(model) -> list[int]:
    """Ids of the Delta's joints (servo hinges, rod joints, platform joints): what
    :func:`delta_home_qpos` sets."""
    out = []
    for j in range(model.njnt):
        name = mujoco.mj_id2name(model, _T.mjOBJ_JOINT, j) or ""
        if name.startswith(("theta_", "elbow_", "platform_")):
            out.append(j)
    return out


#: Representations of the Delta in the MuJoCo model (PhysicsOptions.delta_model,
#: scenario ``physics.delta_model``; docs/dynamics.md "Representations").
DELTA_MODELS = ("pairs", "rods", "lumped")
#: Half the distance between a parallelogram's two rods (along the hinge axis) [m], assumed:
#: a 40 mm elbow bar. Only the ``pairs`` representation has it (the others need none).
PARALLELOGRAM_HALF_WIDTH = 0.02


def _upper_arm(base, g, m, home: DeltaHome, i: int, extra_mass: float = 0.0):
    """Upper arm i on its servo hinge ``theta_i`` (with ``extra_mass`` as a point mass at the elbow)."""
    L = g.upper_arm
    I1c = m.upper_arm_inertia - m.upper_arm_mass * m.upper_arm_com**2  # about the CoM (parallel axis)
    arm = base.add_body(name=f"upper_arm_{i}", pos=list(_rz(PHI[i]) @ [g.base_radius, 0.0, 0.0]),
                        quat=list(_quat(_rz(PHI[i]) @ _ry(home.theta[i]))))
    _hinge(arm, f"theta_{i}", (0.0, 1.0, 0.0), ref=home.theta[i], limits=(g.theta_min, g.theta_max))
    mass = m.upper_arm_mass + extra_mass
    com = (m.upper_arm_mass * m.upper_arm_com + extra_mass * L) / mass
    # about the combined CoM: the arm's own (parallel axis to com) + the point mass
    Iyy = I1c + m.upper_arm_mass * (m.upper_arm_com - com) ** 2 + extra_mass * (L - com) ** 2
    _inertial(arm, mass, (com, 0.0, 0.0), diag=(1e-3 * I1c + 1e-12, Iyy, Iyy))
    _geom(arm, _VISUAL, type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0.0, 0.0, 0.0, L, 0.0, 0.0], size=[0.004, 0, 0])
    return arm


def _rod(arm, g, name: str, suffix: str, d0: np.ndarray, mass: float, inertia: float, pos) -> None:
    """A thin rod body at ``pos`` of the upper arm on a universal joint (``elbow{suffix}_a``
    about the hinge axis, ``_b`` sideways), along ``d0`` at home, site ``rod_end{suffix}``."""
    l = g.lower_arm
    rod = arm.add_body(name=name, pos=list(pos))
    w0 = np.cross([0.0, 1.0, 0.0], d0)
    w0 /= np.linalg.norm(w0)
    _hinge(rod, f"elbow{suffix}_a", (0.0, 1.0, 0.0))
    _hinge(rod, f"elbow{suffix}_b", w0, limits=(-g.passive_max, g.passive_max))
    axial = mass * 0.002**2 / 2  # 2 mm rod radius: small, keeps M positive definite
    I = inertia * (np.eye(3) - np.outer(d0, d0)) + axial * np.outer(d0, d0)  # thin rod along d0
    _inertial(rod, mass, d0 * l / 2, full=(I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]))
    _geom(rod, _VISUAL, type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0.0, 0.0, 0.0, *(d0 * l)], size=[0.003, 0, 0])
    _site(rod, f"rod_end{suffix}", d0 * l, 0.003)


def _platform(base, g, m, home: DeltaHome, *, rotates: bool, extra_mass: float = 0.0):
    """The platform on three slides ``platform_x/y/z`` (read directly as p in D), with a
    ball joint ``platform_rot`` when ``rotates`` (its orientation then held by the loops);
    sites ``platform``, ``end_effector``, ``platform_joint_i``; the rigid payload body."""
    r = g.platform_radius
    plat = base.add_body(name="platform", pos=list(home.p_D))
    for k, ax in enumerate("xyz"):
        plat.add_joint(name=f"platform_{ax}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=list(np.eye(3)[k]),
                       ref=float(home.p_D[k]))
    if rotates:
        plat.add_joint(name="platform_rot", type=mujoco.mjtJoint.mjJNT_BALL)
    # a real plate's rotational inertia where it can rotate (disc of radius r), a token one otherwise
    mp = m.platform_mass + extra_mass
    Ip = (mp * r**2 / 4, mp * r**2 / 4, mp * r**2 / 2) if rotates else (1e-6, 1e-6, 1e-6)
    _inertial(plat, mp, diag=Ip)
    _geom(plat, _VISUAL, type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[r, 0.003, 0])
    off = np.asarray(m.payload_offset, dtype=float)
    _site(plat, "platform", size=0.004)
    _site(plat, "end_effector", off, 0.004)
    for i in range(3):
        _site(plat, f"platform_joint_{i}", _rz(PHI[i]) @ [r, 0.0, 0.0], 0.003)
    if m.payload_mass > 0:  # rigid with the platform
        pay = plat.add_body(name="payload", pos=list(off))
        _inertial(pay, m.payload_mass, diag=(0.0, 0.0, 0.0))
        _geom(pay, _RIGID_PAYLOAD, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.012, 0, 0])
    return plat


def _connect(spec, name: str, a: str, b: str, opts: PhysicsOptions) -> None:
    imp = opts.loop_impedance
    spec.add_equality(name=name, type=mujoco.mjtEq.mjEQ_CONNECT, objtype=_T.mjOBJ_SITE, name1=a, name2=b,
                      solref=[opts.solref_timeconst, 1.0], solimp=[imp, imp, 0.001, 0.5, 2.0])


def _add_delta(spec, base, g, m, opts: PhysicsOptions, home: DeltaHome) -> list:
    """The Delta's bodies under ``base`` (the body carrying frame D) and its loop closures, in
    the representation ``opts.delta_model``; returns the arm joints' home qpos (keyframe)."""
    return {"rods": _add_delta_rods, "pairs": _add_delta_pairs, "lumped": _add_delta_lumped}[opts.delta_model](
        spec, base, g, m, opts, home)


def _add_delta_rods(spec, base, g, m, opts: PhysicsOptions, home: DeltaHome) -> list:
    """``rods``: ONE rod per parallelogram, with the whole link's mass and inertia, on a
    universal joint at the elbow, closed onto the platform by a ``connect``; the platform's
    parallelism held by its three slides (docs/dynamics.md)."""
    for i in range(3):
        arm = _upper_arm(base, g, m, home, i)
        _rod(arm, g, f"lower_link_{i}", f"_{i}", np.array(home.rod_dir[i]), m.lower_link_mass,
             m.lower_link_inertia, (g.upper_arm, 0.0, 0.0))
    _platform(base, g, m, home, rotates=False)
    for i in range(3):
        _connect(spec, f"loop_{i}", f"rod_end_{i}", f"platform_joint_{i}", opts)
    return [v for th in home.theta for v in (th, 0.0, 0.0)] + list(home.p_D)


def _add_delta_pairs(spec, base, g, m, opts: PhysicsOptions, home: DeltaHome) -> list:
    """``pairs``: the parallelograms as built, two rods each (half the link's mass and
    inertia) PARALLELOGRAM_HALF_WIDTH either side of the elbow along the hinge axis, each on
    its universal joint and closed by a ``connect`` onto the matching point of the platform;
    the platform free to rotate (ball joint), its orientation held by the parallelograms."""
    h = PARALLELOGRAM_HALF_WIDTH
    for i in range(3):
        arm = _upper_arm(base, g, m, home, i)
        for k, sgn in enumerate((1.0, -1.0)):
            _rod(arm, g, f"lower_link_{i}_{k}", f"_{i}_{k}", np.array(home.rod_dir[i]), m.lower_link_mass / 2,
                 m.lower_link_inertia / 2, (g.upper_arm, sgn * h, 0.0))
    plat = _platform(base, g, m, home, rotates=True)
    for i in range(3):
        u = _rz(PHI[i]) @ [0.0, 1.0, 0.0]
        for k, sgn in enumerate((1.0, -1.0)):
            _site(plat, f"platform_joint_{i}_{k}", _rz(PHI[i]) @ [g.platform_radius, 0.0, 0.0] + sgn * h * u, 0.002)
            _connect(spec, f"loop_{i}_{k}", f"rod_end_{i}_{k}", f"platform_joint_{i}_{k}", opts)
    return [v for th in home.theta for v in (th, 0.0, 0.0, 0.0, 0.0)] + list(home.p_D) + [1.0, 0.0, 0.0, 0.0]


def _add_delta_lumped(spec, base, g, m, opts: PhysicsOptions, home: DeltaHome) -> list:
    """``lumped``: no rod bodies. Half of each link's mass rides at the elbow (on the upper
    arm), half on the platform (thesis table 3.1's lumping; the links' rotational inertia is
    lost); each loop is one tendon ``elbow_i`` -> ``platform_joint_i`` held at the link length
    by a tendon equality (one constraint row per arm instead of three)."""
    half = m.lower_link_mass / 2
    imp = opts.loop_impedance
    for i in range(3):
        arm = _upper_arm(base, g, m, home, i, extra_mass=half)
        _site(arm, f"elbow_{i}", (g.upper_arm, 0.0, 0.0), 0.003)
    _platform(base, g, m, home, rotates=False, extra_mass=3 * half)
    for i in range(3):
        t = spec.add_tendon(name=f"link_{i}")
        t.wrap_site(f"elbow_{i}")
        t.wrap_site(f"platform_joint_{i}")
        e = spec.add_equality(name=f"loop_{i}", type=mujoco.mjtEq.mjEQ_TENDON, name1=f"link_{i}",
                              solref=[opts.solref_timeconst, 1.0], solimp=[imp, imp, 0.001, 0.5, 2.0])
        e.data[0:5] = [0.0, 0.0, 0.0, 0.0, 0.0]  # length - its qpos0 length (= lower_arm at home) = 0
    return list(home.theta) + list(home.p_D)


def _add_serial(base, s) -> None:
    """The serial arm's links under ``base`` (yaw, shoulder pitch, elbow pitch)."""
    l0 = base.add_body(name="link_0")
    _hinge(l0, "q_0", (0.0, 0.0, 1.0))
    _inertial(l0, s.link_mass[0], s.link_com[0], diag=s.link_inertia[0])
    _geom(l0, _VISUAL, type=mujoco.mjtGeom.mjGEOM_BOX, pos=list(s.link_com[0]), size=[0.018, 0.025, 0.018])
    l1 = l0.add_body(name="link_1", pos=[0.0, 0.0, -s.shoulder_drop])
    _hinge(l1, "q_1", (0.0, 1.0, 0.0))
    _inertial(l1, s.link_mass[1], s.link_com[1], diag=s.link_inertia[1])
    _geom(l1, _VISUAL, type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0.0, 0.0, 0.0, s.upper_link, 0.0, 0.0],
          size=[0.005, 0, 0])
    l2 = l1.add_body(name="link_2", pos=[s.upper_link, 0.0, 0.0])
    _hinge(l2, "q_2", (0.0, 1.0, 0.0))
    _inertial(l2, s.link_mass[2], s.link_com[2], diag=s.link_inertia[2])
    _geom(l2, _VISUAL, type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0.0, 0.0, 0.0, s.fore_link, 0.0, 0.0],
          size=[0.004, 0, 0])
    _site(l2, "platform", (s.fore_link, 0.0, 0.0), 0.004)
    _site(l2, "end_effector", (s.fore_link, 0.0, 0.0), 0.004)
    if s.payload_mass > 0:  # rigid with the last link
        pay = l2.add_body(name="payload", pos=[s.fore_link, 0.0, 0.0])
        _inertial(pay, s.payload_mass, diag=(0.0, 0.0, 0.0))
        _geom(pay, _RIGID_PAYLOAD, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.012, 0, 0])


def _add_housings(mount, arm, g) -> None:
    """RX-24F housings behind the hinges: visual only, their mass is in QuadParams.mass."""
    a, b, c = RX24F_SIZE
    black = (0.1, 0.1, 0.1, 1.0)
    if isinstance(arm, str):
        for i in range(3):
            _geom(mount, _VISUAL, name=f"servo_housing_{i}", type=mujoco.mjtGeom.mjGEOM_BOX,
                  pos=list(_rz(PHI[i]) @ np.array([g.base_radius - a / 2, 0.0, c / 2])),
                  quat=list(_quat(_rz(PHI[i]))), size=[a / 2, b / 2, c / 2], rgba=black)
    else:
        _geom(mount, _VISUAL, name="servo_housing_yaw", type=mujoco.mjtGeom.mjGEOM_BOX, pos=[0.0, 0.0, c / 2],
              size=[a / 2, b / 2, c / 2], rgba=black)


def _add_scene(spec, boxes=()) -> None:
    """Floor, light and the static obstacle ``boxes`` (name, lo, hi) in world axes [m]."""
    spec.visual.headlight.diffuse = [0.6, 0.6, 0.6]
    spec.visual.headlight.ambient = [0.3, 0.3, 0.3]
    w = spec.worldbody
    w.add_light(pos=[0.0, 0.0, 3.0], dir=[0.0, 0.0, -1.0])
    _geom(w, _COLLISION, name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[5.0, 5.0, 0.1], rgba=(0.8, 0.8, 0.8, 1))
    for name, lo, hi in boxes:
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        _geom(w, _COLLISION, name=name, type=mujoco.mjtGeom.mjGEOM_BOX, pos=list(0.5 * (lo + hi)),
              size=list(0.5 * (hi - lo)), rgba=(0.55, 0.4, 0.25, 1.0))


def robot_spec(arm, g=None, m=None, *, vehicle: QuadParams | None = None, servo: ServoLoop | None = None,
               options: PhysicsOptions | None = None, fixed_base: bool = False, home_D=HOME_D,
               tilt_gravity_D=None, serial_home_q=None, free_payload: bool = False, envelope_B=None,
               scene: bool | None = None, boxes=(), payload_size=None, gripper: Gripper | None = None,
               gear_height: float | None = None, actuators: bool = True) -> mujoco.MjSpec:
    """The robot as an ``mujoco.MjSpec``.

    arm: ``"delta"`` (needs ``g`` DeltaGeometry and ``m`` DeltaInertia) or a
    :class:`~deltaquad.SerialArm`. ``fixed_base``: the arm's base (frame D) welded to the
    world with no airframe, for validation; ``tilt_gravity_D`` then sets gravity in D
    (default level, (0, 0, -GRAVITY)), which is how an airframe tilt is represented on the
    stand. ``envelope_B``: optional (lo, hi) corners in B [m] of an extra collision box
    ``rotor_envelope`` on the airframe (the rotor discs' envelope, say), for contact and
    clearance checks against obstacles (massless, like every collision geom here).
    ``free_payload`` (on the airframe only): the payload is its own free body held at the
    end effector by the weld ``payload_grasp``; otherwise it is rigid with the platform /
    last link. ``scene`` (default: on the airframe, not on the stand): floor, light and the
    obstacle ``boxes`` (name, lo, hi) in world axes [m].
    ``payload_size`` (with ``free_payload``): the payload is a box of these full sizes [m]
    (its inertia a uniform box's) instead of a small sphere. ``gripper``: an adhesion pad at
    the end effector (:class:`Gripper`). ``gear_height`` [m]: four landing legs reaching this
    far below the airframe's centre of mass (collision capsules at the rotor hubs), so that
    the vehicle stands on the floor with the arm and what it holds above it.
    ``actuators``: the rotor thrust and servo position-loop actuators (for stands, viewers
    and keyframe checks); the flight plant, which applies the rotor wrench and the servo
    torques itself, builds without them (their transmissions are ~5 % of a step; the
    gripper, when asked for, is then the only actuator).
    """
    pay_mass, pay_off, carrier = 0.0, np.zeros(3), ""
    if free_payload and not fixed_base:
        if isinstance(arm, str):
            pay_mass, pay_off = float(m.payload_mass), np.asarray(m.payload_offset, float)
            m = dataclasses.replace(m, payload_mass=0.0)
            carrier = "platform"
        else:
            pay_mass, pay_off = float(arm.payload_mass), np.array([arm.fore_link, 0.0, 0.0])
            arm = dataclasses.replace(arm, payload_mass=0.0)
            carrier = "link_2"
    servo = servo or ServoLoop()
    opts = options or PhysicsOptions()
    delta_arm = isinstance(arm, str)
    if delta_arm:
        if arm != "delta":
            raise ValueError(f"arm = {arm!r} is invalid: must be 'delta' or a SerialArm")
        if g is None or m is None:
            raise ValueError("arm = 'delta' needs the DeltaGeometry g and the DeltaInertia m")
        home = delta_home(g, home_D)
        base_name = "delta_base"
    else:
        if serial_home_q is None:  # the tool at home_D, from the core's IK
            from .. import serial as _serial
            serial_home_q = _serial.inverse_kinematics(arm, home_D)
        base_name = "serial_base"
    name = f"deltaquad_{'delta' if delta_arm else 'serial'}"
    if fixed_base:
        gvec = [0.0, 0.0, -GRAVITY] if tilt_gravity_D is None else np.asarray(tilt_gravity_D, float)
        spec = _robot_spec_base(name, opts, contact=False, gravity=gvec)
        parent = spec.worldbody
    else:
        spec = _robot_spec_base(name, opts)
        q = vehicle or QuadParams()
        af = spec.worldbody.add_body(name="airframe", pos=[0.0, 0.0, HOME_HEIGHT])
        af.add_freejoint(name="airframe")
        _inertial(af, airframe_mass(arm, m, q), diag=q.inertia)
        hx, hy, _ = COLLISION_HALF_SIZE
        _geom(af, _COLLISION, type=mujoco.mjtGeom.mjGEOM_BOX, size=list(COLLISION_HALF_SIZE))
        _geom(af, _VISUAL, type=mujoco.mjtGeom.mjGEOM_BOX, size=[hx, hy, 0.01])
        if envelope_B is not None:
            lo, hi = (np.asarray(v, float) for v in envelope_B)
            _geom(af, _COLLISION, name="rotor_envelope", type=mujoco.mjtGeom.mjGEOM_BOX, pos=list(0.5 * (lo + hi)),
                  size=list(0.5 * (hi - lo)))
        if gear_height is not None:
            if not (math.isfinite(gear_height) and gear_height > 0):
                raise ValueError(f"gear_height = {gear_height!r} is invalid: must be finite and > 0 m")
            for k, r in enumerate(q.rotor_positions()):
                _geom(af, _COLLISION, name=f"gear_{k}", type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                      fromto=[r[0], r[1], 0.0, r[0], r[1], -gear_height + 0.005],
                      size=[0.005, 0, 0])
        _site(af, "imu")
        for k, r in enumerate(q.rotor_positions()):
            _site(af, f"rotor_{k}", r, 0.01)
        parent = af.add_body(name="arm_mount", pos=list(q.delta_mount_B))
        _add_housings(parent, arm, g)
    base = parent.add_body(name=base_name)
    _site(base, base_name)
    qarm = None
    if delta_arm:
        qarm = _add_delta(spec, base, g, m, opts, home)
    else:
        _add_serial(base, arm)
    if not fixed_base and pay_mass > 0:
        pay = spec.worldbody.add_body(name="payload")
        pay.add_freejoint(name="payload")
        if payload_size is None:
            _inertial(pay, pay_mass, diag=(2e-6, 2e-6, 2e-6))
            pay.add_geom(name="payload", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.012, 0, 0], density=0.0,
                         contype=2, conaffinity=1, group=2)
        else:
            a, b, c = (float(v) for v in payload_size)
            if not all(math.isfinite(v) and v > 0 for v in (a, b, c)):
                raise ValueError(f"payload_size = {list(payload_size)} is invalid: must be three sizes > 0 m")
            _inertial(pay, pay_mass, diag=(pay_mass * (b * b + c * c) / 12, pay_mass * (a * a + c * c) / 12,
                                           pay_mass * (a * a + b * b) / 12))
            pay.add_geom(name="payload", type=mujoco.mjtGeom.mjGEOM_BOX, size=[a / 2, b / 2, c / 2], density=0.0,
                         contype=2, conaffinity=1, group=2, rgba=(0.85, 0.6, 0.2, 1.0), condim=4)
        weld = spec.add_equality(name="payload_grasp", type=mujoco.mjtEq.mjEQ_WELD, objtype=_T.mjOBJ_BODY,
                                 name1=carrier, name2="payload", solref=[0.004, 1.0])
        weld.data[0:10] = [0.0, 0.0, 0.0, *pay_off, 1.0, 0.0, 0.0, 0.0]  # anchor 0; relpose: at the end effector

    # ctrl = rotor thrust k_F w^2 [N]; drag torque -spin k_Q w^2 about z_B (quadrotor.hpp)
    if not fixed_base and actuators:
        for k, spin in enumerate(q.rotor_spins()):
            a = spec.add_actuator(name=f"rotor_{k}", target=f"rotor_{k}", trntype=mujoco.mjtTrn.mjTRN_SITE,
                                  gear=[0.0, 0.0, 1.0, 0.0, 0.0, -spin * q.k_Q / q.k_F])
            a.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            a.ctrlrange = [0.0, q.max_thrust / 4]
    if delta_arm and actuators:
        for i in range(3):
            _servo_actuator(spec, f"servo_{i}", f"theta_{i}", servo, g.theta_min, g.theta_max)
    elif actuators:
        for k in range(3):
            _servo_actuator(spec, f"servo_{k}", f"q_{k}", servo, -math.pi, math.pi)
    if gripper is not None:  # the last actuator: rotors 0..3 and servos keep their indices
        if fixed_base:
            raise ValueError("gripper needs the airframe (fixed_base = False)")
        carrier_body = spec.body("platform" if delta_arm else "link_2")
        site = m.payload_offset if delta_arm else (arm.fore_link, 0.0, 0.0)
        _add_gripper(spec, carrier_body, site, gripper, not delta_arm)
    spec.add_sensor(name="arm_force", type=mujoco.mjtSensor.mjSENS_FORCE, objtype=_T.mjOBJ_SITE, objname=base_name)
    spec.add_sensor(name="arm_torque", type=mujoco.mjtSensor.mjSENS_TORQUE, objtype=_T.mjOBJ_SITE, objname=base_name)
    spec.add_sensor(name="platform_pos", type=mujoco.mjtSensor.mjSENS_FRAMEPOS, objtype=_T.mjOBJ_SITE,
                    objname="platform")
    if not fixed_base:
        spec.add_sensor(name="imu_acc", type=mujoco.mjtSensor.mjSENS_ACCELEROMETER, objtype=_T.mjOBJ_SITE,
                        objname="imu")
        spec.add_sensor(name="imu_gyro", type=mujoco.mjtSensor.mjSENS_GYRO, objtype=_T.mjOBJ_SITE, objname="imu")
        _add_hover_key(spec, arm, m, q, home if delta_arm else None, serial_home_q, pay_mass, pay_off, qarm,
                       gripper is not None, actuators)
    if scene if scene is not None else not fixed_base:
        _add_scene(spec, boxes)
    return spec


def _add_hover_key(spec, arm, m, q: QuadParams, home, serial_home_q, pay_mass: float, pay_off, qarm_delta,
                   gripper: bool = False, actuators: bool = True) -> None:
    """Keyframe ``hover``: airframe level at HOME_HEIGHT, the arm at home, the payload (free
    body) held at the end effector, rotor thrusts carrying the take-off weight, servo targets
    at the home joints (without ``actuators``: the gripper's control only)."""
    if home is not None:
        qarm = list(qarm_delta)
        home_ctrl = list(home.theta)
    else:
        qarm = [float(v) for v in serial_home_q]
        home_ctrl = qarm[:]
    if pay_mass > 0:
        if home is not None:
            R_c, c_pos = np.eye(3), np.asarray(home.p_D, float)
        else:
            q0, q1, q2 = serial_home_q
            R_c = _rz(q0) @ _ry(q1 + q2)
            c_pos = _rz(q0) @ (np.array([0.0, 0.0, -arm.shoulder_drop]) + _ry(q1) @ [arm.upper_link, 0.0, 0.0])
        p_pay = np.array([0.0, 0.0, HOME_HEIGHT]) + np.asarray(q.delta_mount_B, float) + c_pos + R_c @ pay_off
        qarm += [*p_pay, *_quat(R_c)]
    hover = (total_mass(arm, m, q) + pay_mass) * GRAVITY / 4
    ctrl = [hover] * 4 + home_ctrl if actuators else []
    spec.add_key(name="hover", qpos=[0.0, 0.0, HOME_HEIGHT, 1.0, 0.0, 0.0, 0.0, *qarm], ctrl=ctrl + [0.0] * gripper)


def robot_model(arm, g=None, m=None, **kw) -> mujoco.MjModel:
    """The compiled model of :func:`robot_spec` (same arguments)."""
    return robot_spec(arm, g, m, **kw).compile()


def airframe_spec(quad: QuadParams, *, timestep: float = 1e-3, integrator: str = "Euler",
                  position=(0.0, 0.0, 1.0), yaw: float = 0.0, payload_mass: float = 0.025,
                  payload_offset_B=(0.0, 0.0, -0.22)) -> mujoco.MjSpec:
    """The airframe alone on a free joint (floor, light), at ``position`` and ``yaw``, with an
    ``end_effector`` site under the Delta mount and a payload body held there by the weld
    ``payload_grasp`` (``payload_mass`` > 0). ``payload_offset_B``: where the payload hangs
    when grasped, in B [m] (default: 0.18 m below the Delta base, thesis 6.1.1)."""
    spec = _new_spec("deltaquad_airframe", timestep, integrator)  # MuJoCo's default solver settings
    c, s = math.cos(yaw / 2), math.sin(yaw / 2)
    af = spec.worldbody.add_body(name="airframe", pos=list(position), quat=[c, 0.0, 0.0, s])
    af.add_freejoint(name="airframe")
    _inertial(af, quad.mass, diag=quad.inertia)
    _geom(af, _COLLISION, name="airframe", type=mujoco.mjtGeom.mjGEOM_BOX, size=list(COLLISION_HALF_SIZE))
    _site(af, "imu")
    for k, r in enumerate(quad.rotor_positions()):
        _site(af, f"rotor_{k}", r, 0.01)
    _site(af, "delta_base", quad.delta_mount_B)
    _site(af, "end_effector", payload_offset_B)
    if payload_mass > 0:
        p_pay = np.asarray(position, float) + _rz(yaw) @ np.asarray(payload_offset_B, float)
        pay = spec.worldbody.add_body(name="payload", pos=list(p_pay), quat=[c, 0.0, 0.0, s])
        pay.add_freejoint(name="payload")
        _inertial(pay, payload_mass, diag=(2e-6, 2e-6, 2e-6))
        pay.add_geom(name="payload", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.012, 0, 0], density=0.0, contype=2,
                     conaffinity=1, group=2)
        weld = spec.add_equality(name="payload_grasp", type=mujoco.mjtEq.mjEQ_WELD, objtype=_T.mjOBJ_BODY,
                                 name1="airframe", name2="payload", solref=[0.004, 1.0])
        weld.data[0:3] = [0.0, 0.0, 0.0]  # anchor 0; relpose (zero quaternion): from qpos0, held where it is built
    _add_scene(spec)
    return spec


def airframe_model(quad: QuadParams, **kw) -> mujoco.MjModel:
    """The compiled model of :func:`airframe_spec` (same arguments)."""
    return airframe_spec(quad, **kw).compile()


def airframe_mass(arm, m, vehicle: QuadParams) -> float:
    """Mass of the airframe body [kg]. QuadParams.mass includes the Delta's three servo
    housings; with the serial arm two of those servos ride on its links instead (their
    mass is in SerialArm.link_mass), so they leave the airframe."""
    if isinstance(arm, str):
        return vehicle.mass
    ms = m.actuator_mass if m is not None else RX24F_MASS
    return vehicle.mass - 2 * ms


def total_mass(arm, m, vehicle: QuadParams) -> float:
    """Take-off mass of the robot [kg]: airframe (with the housings on it) and moving arm."""
    if isinstance(arm, str):
        return airframe_mass(arm, m, vehicle) + m.moving_mass
    return airframe_mass(arm, m, vehicle) + sum(arm.link_mass) + arm.payload_mass


__all__ = ["robot_spec", "robot_model", "airframe_spec", "airframe_model", "airframe_mass", "total_mass",
           "delta_home", "delta_home_qpos", "delta_joints", "DeltaHome", "DELTA_MODELS", "Gripper",
           "PARALLELOGRAM_HALF_WIDTH", "HOME_D", "PHI", "COLLISION_HALF_SIZE", "HOME_HEIGHT"]
