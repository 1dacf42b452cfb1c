"""Build the simulated world of a scenario: the MuJoCo model and data (kept alive
here), the native parameter structs, the multi-rate schedule in physics ticks, and
the C++ stepping loop (``deltaquad._plant.Sim``).

Rates must divide the physics rate exactly (every task runs on whole ticks, which is
what makes a run reproducible bit for bit); the error names the field otherwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from .. import _plant
from ..rotation import GRAVITY
from .faults import fault_rows, release_events
from .mjcf import airframe_model, delta_home_qpos, delta_joints, robot_model
from .port import ControllerContext
from .reference import arm_setpoints, setpoint_table
from .scenario import Scenario, ScenarioError

SHELF_GEOM = "shelf"               # the obstacle box of a planned mission in the scene
ENVELOPE_GEOM = "rotor_envelope"   # the planner's quad box on the airframe (deltaquad.sim.model)


def ticks_per(physics_hz: float, rate_hz: float, where: str) -> int:
    n = physics_hz / rate_hz
    k = int(round(n))
    if k < 1 or abs(n - k) > 1e-9 * n:
        raise ScenarioError(f"{where} = {rate_hz:g} Hz is invalid: must divide the physics rate "
                            f"{physics_hz:g} Hz (one task per whole tick)")
    return k


@dataclass
class Plant:
    """Everything one run needs; holds the MuJoCo objects for the C++ loop's lifetime."""

    scenario: Scenario
    model: mujoco.MjModel
    data: mujoco.MjData
    sim: _plant.Sim
    context: ControllerContext
    hover_omega: float
    total_mass: float
    setpoints: np.ndarray   # (K, 14) the setpoint table the plant interpolates (reference.setpoint_table)


def build_model(s: Scenario, *, boxes=(), envelope_B=None, payload_size=None, gripper=None,
                gear_height=None, free_payload: bool | None = None) -> mujoco.MjModel:
    """The scene (deltaquad.sim.mjcf): airframe only (``arm = 'none'``, with a graspable
    payload) or the airframe with the closed-chain Delta (``arm = 'delta'``) or the serial arm
    (``arm = 'serial'``); with an arm the payload is a free body welded to the platform / tool
    point (``payload_grasp``) when it can leave it (:func:`payload_moves`), else rigid with it;
    the rotor and servo actuators are left out (the loop applies both itself). With an arm,
    ``boxes`` (name, lo, hi) are static obstacle boxes in the scene and ``envelope_B`` (lo, hi)
    a collision box on the airframe. A trajectory that flies a planned mission
    (deltaquad.sim.reference) brings the mission's shelf (geom ``shelf``) and the planner's quad
    box unless ``boxes``/``envelope_B`` are given.
    ``payload_size``, ``gripper``, ``gear_height``: the free payload as a box, the adhesion
    gripper at the end effector and the landing legs (deltaquad.sim.mjcf.robot_spec; with an arm).
    ``free_payload``: the payload as its own welded free body (True) or rigid with the carrier
    (False); default: free exactly when it can leave the end effector (:func:`payload_moves`)."""
    if s.trajectory.planned and not boxes and envelope_B is None:
        for i, (_, pick) in enumerate(s.trajectory.planned.values()):
            sh = pick.shelf
            boxes = (*boxes, (SHELF_GEOM if i == 0 else f"{SHELF_GEOM}_{i}", sh.center - sh.half,
                              sh.center + sh.half))
            envelope_B = (-pick.extent_below, pick.extent_above)
    if s.arm != "delta" and any(v != 0.0 for v in s.payload.offset):
        raise ScenarioError(f"payload.offset = {list(s.payload.offset)} is invalid: arm = {s.arm!r} holds the payload "
                            "at its tool point (an offset needs arm = 'delta')")
    if s.arm == "none":
        return airframe_model(s.vehicle, timestep=s.physics.timestep, integrator=s.physics.integrator,
                              position=s.initial.position, yaw=s.initial.yaw, payload_mass=s.payload.mass)
    from .params import PhysicsOptions

    opts = PhysicsOptions(timestep=s.physics.timestep, integrator=s.physics.integrator,
                          delta_model=s.physics.delta_model)
    if free_payload is None:
        free_payload = payload_moves(s, gripper, payload_size)
    elif not free_payload and payload_moves(s, gripper, payload_size):
        raise ScenarioError("free_payload = False is invalid here: the scenario's payload leaves the end effector "
                            "(payload.attached = false, payload.events, a payload_release fault, a gripper or a shape)")
    free = s.payload.mass > 0 and free_payload
    # no rotor / servo actuators: the loop applies the rotor wrench and the servo torques itself
    extra = dict(payload_size=payload_size, gripper=gripper, gear_height=gear_height, actuators=False)
    if s.arm == "delta":
        from .. import DeltaGeometry, DeltaInertia

        return robot_model("delta", DeltaGeometry(), DeltaInertia(payload_mass=s.payload.mass,
                                                                  payload_offset=s.payload.offset),
                           vehicle=s.vehicle, options=opts, free_payload=free, envelope_B=envelope_B, boxes=boxes,
                           **extra)
    if s.arm == "serial":
        from .. import SerialArm

        return robot_model(SerialArm(payload_mass=s.payload.mass), vehicle=s.vehicle, options=opts,
                           free_payload=free, envelope_B=envelope_B, boxes=boxes, **extra)
    raise ScenarioError(f"arm = {s.arm!r} is invalid: must be 'none', 'delta' or 'serial'")


def bare_hover_data(s: Scenario, model: mujoco.MjModel) -> mujoco.MjData:
    """Data for stepping ``model`` bare (no plant around it; the benchmarks' baseline): the
    hover keyframe at ``s.initial.position``, at rest, held in static equilibrium by constant
    generalized forces on the driven joints only (the airframe's and the payload's free joints,
    the servo hinges), the closed chains' constraints carrying the rest: the loop-closure forces
    f solve J_p' f = g_p on the passive joints (g: gravity's generalized force, ``qfrc_bias`` at
    rest; least squares), the driven joints get g - J' f. The arm is then loaded as in flight
    and the constraint solver works as it does there."""
    data = mujoco.MjData(model)
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "hover")
    if key >= 0:
        mujoco.mj_resetDataKeyframe(model, data, key)
    data.qpos[0:3] = s.initial.position
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)
    g = data.qfrc_bias.copy()
    driven = np.zeros(model.nv, bool)
    for j in range(model.njnt):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or ""
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE or name.startswith(("theta_", "q_")):
            a = int(model.jnt_dofadr[j])
            driven[a:a + (6 if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE else 1)] = True
    tau = g
    if data.nefc and not driven.all():
        J = np.zeros((data.nefc, model.nv))
        if mujoco.mj_isSparse(model):
            mujoco.mju_sparse2dense(J, data.efc_J, data.efc_J_rownnz, data.efc_J_rowadr, data.efc_J_colind)
        else:
            J[:] = data.efc_J.reshape(data.nefc, model.nv)
        f = np.linalg.lstsq(J[:, ~driven].T, g[~driven], rcond=None)[0]
        tau = g - J.T @ f
        tau[~driven] = 0.0
    data.qfrc_applied[:] = tau
    return data


def payload_moves(s: Scenario, gripper=None, payload_size=None) -> bool:
    """Whether the payload can leave the end effector in this run: it starts detached, the
    scenario grasps or releases it, a fault releases it, or a gripper or a payload shape is
    asked for. Only then is it its own free body held by the weld ``payload_grasp``
    (6 dof and 6 constraint rows); otherwise it is a rigid child of the platform / last link
    (the validation stand's payload), which moves the same without the weld's compliance and
    costs 19 % less per physics tick (docs/simulator.md, "Measured figures")."""
    return (not s.payload.attached or bool(s.payload.events) or gripper is not None or payload_size is not None
            or any(f.kind == "payload_release" for f in s.faults))


def _place_payload(s: Scenario, model: mujoco.MjModel, data: mujoco.MjData, cfg) -> None:
    """The payload (free body) at the end effector, oriented as its carrier, the weld's
    relative pose set to that (attached), or at ``payload.position`` (detached)."""
    e = cfg.payload_eq
    if e < 0 or s.arm == "none":
        return
    b1 = int(model.eq_obj1id[e])
    jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "payload")
    a, v = int(model.jnt_qposadr[jid]), int(model.jnt_dofadr[jid])
    ee = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "end_effector")
    if s.payload.attached:
        data.qpos[a:a + 3] = data.site_xpos[ee]
        data.qpos[a + 3:a + 7] = data.xquat[b1]
        R1 = data.xmat[b1].reshape(3, 3)
        model.eq_data[e, 0:3] = 0.0
        model.eq_data[e, 3:6] = R1.T @ (data.site_xpos[ee] - data.xpos[b1])
        model.eq_data[e, 6:10] = [1.0, 0.0, 0.0, 0.0]
    else:
        data.qpos[a:a + 3] = s.payload.position
        data.qpos[a + 3:a + 7] = [1.0, 0.0, 0.0, 0.0]
    data.qvel[v:v + 6] = 0.0
    data.eq_active[e] = 1 if s.payload.attached else 0
    mujoco.mj_forward(model, data)


def _prepare_arm(s: Scenario, model: mujoco.MjModel, data: mujoco.MjData, cfg) -> None:
    """Servo joints to the plant's RX-24F model: the builder's position-loop actuators are
    switched off (their torque comes from dqp::servo_torque); start at the hover keyframe,
    moved to the scenario's initial pose. Delta: theta_0..2; serial arm: q_0..2."""
    names = [f"theta_{i}" for i in range(3)] if s.arm == "delta" else [f"q_{i}" for i in range(3)]
    jid = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in names]
    cfg.n_servos = 3
    cfg.servo_qpos = [int(model.jnt_qposadr[j]) for j in jid]
    cfg.servo_dof = [int(model.jnt_dofadr[j]) for j in jid]
    for d in cfg.servo_dof:  # the gearbox's reflected rotor inertia (ServoParams.armature)
        model.dof_armature[d] += s.servo.armature
    grip = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, "gripper")
    for a in range(model.nu):
        if a == grip:  # the adhesion gripper keeps its gain (its control is the plant's, 0 = off)
            continue
        model.actuator_gainprm[a, :] = 0.0
        model.actuator_biasprm[a, :] = 0.0
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "hover")
    mujoco.mj_resetDataKeyframe(model, data, key)
    data.ctrl[:] = 0.0
    _arm_to_first_waypoint(s, model, data)
    data.qpos[0:3] = s.initial.position
    data.qpos[3:7] = [math.cos(s.initial.yaw / 2), 0.0, 0.0, math.sin(s.initial.yaw / 2)]
    mujoco.mj_forward(model, data)
    base = "delta_base" if s.arm == "delta" else "serial_base"
    cfg.arm_force_adr = int(model.sensor("arm_force").adr[0])
    cfg.arm_torque_adr = int(model.sensor("arm_torque").adr[0])
    cfg.arm_site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, base)


def _arm_to_first_waypoint(s: Scenario, model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """The arm starts where its trajectory starts (instead of the keyframe's rest pose):
    Delta: the consistent closed-chain pose for that platform position (mjcf.delta_home_qpos;
    only the arm's joints are set); serial arm: its joint angles."""
    arm0 = arm_setpoints(s.trajectory, s.arm, s.trajectory.arm.start[None, :])[0]
    if s.arm == "delta":
        from .. import DeltaGeometry

        q = delta_home_qpos(model, DeltaGeometry(), arm0)
        for j in delta_joints(model):
            a = int(model.jnt_qposadr[j])
            n = 4 if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_BALL else 1
            data.qpos[a:a + n] = q[a:a + n]
    else:
        for i in range(3):
            j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"q_{i}")
            data.qpos[int(model.jnt_qposadr[j])] = arm0[i]


def build_plant(s: Scenario, model: mujoco.MjModel | None = None, *, profile: bool = False,
                contact_gate: bool = True) -> Plant:
    """``profile``: the loop times MuJoCo, the controller and itself (Sim.state()).
    ``contact_gate``: skip MuJoCo's collision pass on ticks where no collision geoms can touch
    (SimConfig.contact_gate; the same run bit for bit); False runs the pass on every tick."""
    model = model if model is not None else build_model(s)
    data = mujoco.MjData(model)
    dt = float(model.opt.timestep)
    hz = 1.0 / dt
    q = s.vehicle
    cfg = _plant.SimConfig()
    cfg.seed = s.seed
    cfg.airframe_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "airframe")
    cfg.imu_site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "imu")
    cfg.rotor_pos_B = [float(v) for v in q.rotor_positions().ravel()]
    cfg.rotor_spin = [float(v) for v in q.rotor_spins()]
    cfg.payload_eq = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_EQUALITY, "payload_grasp")
    cfg.gripper_actuator = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, "gripper")
    cfg.imu_every = ticks_per(hz, s.imu.rate_hz, "imu.rate_hz")
    cfg.ctrl_every = ticks_per(hz, s.rates.control_hz, "rates.control_hz")
    cfg.mocap_every = ticks_per(hz, s.mocap.rate_hz, "mocap.rate_hz")
    cfg.radio_every = ticks_per(hz, s.radio.rate_hz, "radio.rate_hz")
    cfg.bus_every = ticks_per(hz, s.servo.bus_rate_hz, "servo.bus_rate_hz")
    cfg.mocap_latency_ticks = int(round(s.mocap.latency / dt))
    if cfg.mocap_latency_ticks // cfg.mocap_every + 1 >= 64:
        raise ScenarioError(f"mocap.latency = {s.mocap.latency:g} s is invalid: more than 63 samples in flight")
    if (s.radio.latency + s.radio.jitter) * s.radio.rate_hz + 2 >= 128:
        raise ScenarioError(f"radio.latency = {s.radio.latency:g} s is invalid: more than 126 packets in flight")
    lg = s.logging
    cfg.log_every = [ticks_per(hz, lg.truth_hz, "logging.truth_hz"), ticks_per(hz, lg.motors_hz, "logging.motors_hz"),
                     ticks_per(hz, lg.battery_hz, "logging.battery_hz"), ticks_per(hz, lg.air_hz, "logging.air_hz")]
    cfg.perfect_sensors = s.sensors.perfect
    cfg.profile = profile
    cfg.contact_gate = bool(contact_gate)
    cfg.crash_height = s.termination.crash_height
    cfg.max_tilt = s.termination.max_tilt
    cfg.overload_altitude_loss = s.termination.overload_altitude_loss
    cfg.overload_time = s.termination.overload_time
    cfg.n_servos = 0
    cfg.ee_site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "end_effector")
    if s.arm in ("delta", "serial"):
        _prepare_arm(s, model, data, cfg)
        _place_payload(s, model, data, cfg)
    pay = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "payload")
    cfg.payload_body = int(model.eq_obj2id[cfg.payload_eq]) if cfg.payload_eq >= 0 else pay
    dist = s.disturbance
    settle = s.settle  # file times are experiment time; the plant runs in sim time = t + settle
    if any(v != 0.0 for v in dist.torque_B):
        cfg.dist_tick = int(round((dist.t + settle) / dt))
        cfg.dist_end_tick = (int(round((dist.t + settle + dist.duration) / dt)) if math.isfinite(dist.duration)
                             else -1)
        cfg.dist_torque_B = [float(v) for v in dist.torque_B]

    try:
        wps = setpoint_table(s.trajectory, s.arm, 1.0 / s.radio.rate_hz, s.duration)
    except ValueError as e:  # an arm point the inverse/forward kinematics cannot take
        raise ScenarioError(str(e) if str(e).startswith("trajectory.") else f"trajectory.arm: {e}") from None
    from .servo import IDEAL_OMEGA

    if s.controller.preview:
        # the ground sends the arm target servo_lead + preview_lead ahead: the setpoint table
        # (the trajectory sampled) read that far ahead (sim.controller.sim_params gives the
        # controller the same; the ideal servo's lead is its own 2 / omega)
        from ..control.params import ArmFeedforwardParams

        a = ArmFeedforwardParams()
        cfg.preview_horizon = (2.0 / IDEAL_OMEGA if s.servo.ideal else a.servo_lead) + a.preview_lead
    cfg.feedback_latency_ticks = int(round(s.servo.feedback_latency / dt))
    if s.servo.ideal:
        cfg.ideal_servo_omega = IDEAL_OMEGA
    dur_ticks = int(round(s.sim_duration / dt))
    events = np.array([[int(round((e.t + settle) / dt)), 1 if e.action == "grasp" else 0] for e in s.payload.events
                       if (e.t + settle) * hz < dur_ticks] + release_events(s.faults, dt, dur_ticks, settle),
                      dtype=float).reshape(-1, 2)
    if len(events) and cfg.payload_eq < 0:
        raise ScenarioError("payload.events is invalid: the model has no payload (payload.mass = 0)")

    sim = _plant.Sim(model, data, cfg, s.propulsion.native(q), s.battery.native(), s.atmosphere.native(),
                     s.wind.native(), s.imu.native(), s.mocap.native(), s.estimator.native(), s.radio.native(),
                     s.servo.native(), wps, events)
    if s.faults:
        sim.set_faults(fault_rows(s.faults, dt, settle))
    af = cfg.airframe_body
    if cfg.payload_eq >= 0:  # a free payload (welded while held): outside the airframe's subtree
        known_mass = float(model.body_subtreemass[af])
        total_mass = known_mass + (float(s.payload.mass) if s.arm == "none" or s.payload.attached else 0.0)
    else:  # a rigid payload (payload_moves): in the airframe's subtree, unknown to the controller
        total_mass = float(model.body_subtreemass[af])
        known_mass = total_mass - (float(model.body_mass[pay]) if pay >= 0 else 0.0)
    rho = s.atmosphere.density(s.initial.position[2])
    hover_omega = math.sqrt(total_mass * GRAVITY / (4 * q.k_F * rho / s.propulsion.rho_ref))
    serial = None
    if s.arm == "serial":
        from .. import SerialArm

        serial = SerialArm(payload_mass=0.0)  # the controller's model: the payload is unknown
    ctx = ControllerContext(quad=q, mass=known_mass, gravity=GRAVITY,  # the payload is unknown to the controller
                            control_dt=cfg.ctrl_every * dt, v_nominal=s.propulsion.v_nominal, arm=s.arm,
                            serial=serial, servo_ideal=s.servo.ideal)
    return Plant(s, model, data, sim, ctx, hover_omega, total_mass, wps)
