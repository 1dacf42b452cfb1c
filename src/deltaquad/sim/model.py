"""Assemble robot and scene MJCF (robot file separate from the scene file) and load them.

``robot_xml``: airframe on a free joint with the arm under it (or, with ``fixed_base``,
the arm alone on a stand welded to the world, for validation). ``scene_xml``: floor,
light and the robot as an included file. ``load`` compiles both into an ``MjModel``.
"""

from __future__ import annotations

import numpy as np

from ..inertia import RX24F_MASS, RX24F_SIZE
from .mjcf import HOME_D, PHI, _f, _quat, _ry, _rz, delta_home, delta_home_qpos, delta_xml, serial_xml
from ..vehicle import QuadParams
from .params import PhysicsOptions, ServoLoop

#: Half sizes of the airframe's collision box (landing gear) [m], assumed: 7-inch frame.
COLLISION_HALF_SIZE = (0.12, 0.12, 0.03)

ROBOT_FILE = "robot.xml"


def _defaults() -> str:
    return '''
  <default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="2" density="0" rgba="0.6 0.6 0.65 1"/>
    </default>
    <default class="collision">
      <geom contype="1" conaffinity="1" group="3" density="0" rgba="0.8 0.3 0.3 0.3"/>
    </default>
    <site rgba="0.2 0.8 0.2 1" group="4"/>
  </default>'''


def _options(opts: PhysicsOptions, contact: bool) -> str:
    flags = []
    if opts.energy:
        flags.append('energy="enable"')
    if not contact:
        flags.append('contact="disable"')
    flag = f"\n    <flag {' '.join(flags)}/>" if flags else ""
    return (f'''
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="{opts.timestep:.12g}" integrator="{opts.integrator}" solver="{opts.solver}"
          iterations="{opts.iterations}" tolerance="{opts.tolerance:.6g}" jacobian="dense">{flag}
  </option>''')


def _servo_housings(g, m) -> str:
    """RX-24F housings of the Delta behind each hinge: visual only, their mass is in
    QuadParams.mass (the airframe includes the servo housings)."""
    a, b, c = RX24F_SIZE
    out = []
    for i in range(3):
        pos = _rz(PHI[i]) @ np.array([g.base_radius - a / 2, 0.0, c / 2])
        R = _rz(PHI[i])
        out.append(f'''
      <geom name="servo_housing_{i}" class="visual" type="box" pos="{_f(pos)}" quat="{_f(_quat(R))}"
            size="{a / 2:.6g} {b / 2:.6g} {c / 2:.6g}" rgba="0.1 0.1 0.1 1"/>''')
    return "".join(out)


def robot_xml(arm, g=None, m=None, *, vehicle: QuadParams | None = None, servo: ServoLoop | None = None,
              options: PhysicsOptions | None = None, fixed_base: bool = False, home_D=HOME_D,
              tilt_gravity_D=None, serial_home_q=None, free_payload: bool = False, envelope_B=None) -> str:
    """MJCF of the robot.

    arm: ``"delta"`` (needs ``g`` DeltaGeometry and ``m`` DeltaInertia) or a
    :class:`~deltaquad.SerialArm`. ``fixed_base``: the arm's base (frame D) welded to the
    world with no airframe, for validation; ``tilt_gravity_D`` then sets gravity in D
    (default (0, 0, -9.81)), which is how an airframe tilt is represented on the stand.
    ``envelope_B``: optional (lo, hi) corners in B [m] of an extra collision box
    ``rotor_envelope`` on the airframe (the rotor discs' envelope, say), for contact and
    clearance checks against obstacles (massless, like every collision geom here).
    ``free_payload`` (on the airframe only): the payload is its own free body held at the
    end effector by the weld equality ``payload_grasp`` (the simulator switches it off to
    release and on to grasp); otherwise it is rigid with the platform / last link.
    """
    import dataclasses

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
    if isinstance(arm, str):
        if arm != "delta":
            raise ValueError(f"arm = {arm!r} is invalid: must be 'delta' or a SerialArm")
        if g is None or m is None:
            raise ValueError("arm = 'delta' needs the DeltaGeometry g and the DeltaInertia m")
        parts = delta_xml(g, m, servo, opts, delta_home(g, home_D))
        base = "delta_base"
        housings = _servo_housings(g, m)
    else:
        if serial_home_q is None:  # the tool at home_D, from the core's IK
            from .. import serial as _serial
            serial_home_q = _serial.inverse_kinematics(arm, home_D)
        parts = serial_xml(arm, servo, serial_home_q)
        base = "serial_base"
        a, b, c = RX24F_SIZE
        housings = f'''
      <geom name="servo_housing_yaw" class="visual" type="box" pos="0 0 {c / 2:.6g}"
            size="{a / 2:.6g} {b / 2:.6g} {c / 2:.6g}" rgba="0.1 0.1 0.1 1"/>'''
    arm_body = f'''
      <body name="{base}">
        <site name="{base}" size="0.005"/>{parts["bodies"]}
      </body>'''
    sensors = f'''
    <force name="arm_force" site="{base}"/>
    <torque name="arm_torque" site="{base}"/>
    <framepos name="platform_pos" objtype="site" objname="platform"/>'''
    if fixed_base:
        gvec = np.array([0.0, 0.0, -9.81]) if tilt_gravity_D is None else np.asarray(tilt_gravity_D, float)
        world = f'''
  <worldbody>{arm_body}
  </worldbody>'''
        opt = _options(opts, contact=False).replace("<option ", f'<option gravity="{_f(gvec)}" ', 1)
    else:
        q = vehicle or QuadParams()
        body_mass = airframe_mass(arm, m, q)
        envelope = ""
        if envelope_B is not None:
            lo, hi = (np.asarray(v, float) for v in envelope_B)
            envelope = (f'\n      <geom name="rotor_envelope" class="collision" type="box" pos="{_f(0.5 * (lo + hi))}" '
                        f'size="{_f(0.5 * (hi - lo))}"/>')
        payload_body = ""
        if pay_mass > 0:
            payload_body = f'''
    <body name="payload" pos="0 0 0">
      <freejoint name="payload"/>
      <inertial pos="0 0 0" mass="{pay_mass:.12g}" diaginertia="2e-6 2e-6 2e-6"/>
      <geom name="payload" type="sphere" size="0.012" density="0" contype="2" conaffinity="1" group="2"/>
    </body>'''
            weld = (f'<weld name="payload_grasp" body1="{carrier}" body2="payload" '
                    f'relpose="{_f(pay_off)} 1 0 0 0" solref="0.004 1"/>')
            parts["equality"] = (parts["equality"] + "\n    " + weld) if parts["equality"] else weld
        rotors = [f'\n        <site name="rotor_{k}" pos="{_f(r)}" size="0.01"/>' for k, r in enumerate(q.rotor_positions())]
        world = f'''
  <worldbody>
    <body name="airframe" pos="0 0 0.5">
      <freejoint name="airframe"/>
      <inertial pos="0 0 0" mass="{body_mass:.12g}" diaginertia="{_f(q.inertia)}"/>
      <geom class="collision" type="box" size="{_f(COLLISION_HALF_SIZE)}"/>
      <geom class="visual" type="box" size="{_f([COLLISION_HALF_SIZE[0], COLLISION_HALF_SIZE[1], 0.01])}"/>{envelope}
      <site name="imu" size="0.005"/>{"".join(rotors)}
      <body name="arm_mount" pos="{_f(q.delta_mount_B)}">{housings}{arm_body}
      </body>
    </body>{payload_body}
  </worldbody>'''
        opt = _options(opts, contact=True)
        sensors += '''
    <accelerometer name="imu_acc" site="imu"/>
    <gyro name="imu_gyro" site="imu"/>'''
        # ctrl = rotor thrust k_F w^2 [N]; drag torque -spin k_Q w^2 about z_B (quadrotor.hpp)
        rot = [f'<motor name="rotor_{k}" site="rotor_{k}" gear="0 0 1 0 0 {-spin * q.k_Q / q.k_F:.9g}" '
               f'ctrlrange="0 {q.max_thrust / 4:.12g}"/>' for k, spin in enumerate(q.rotor_spins())]
        parts["actuator"] = "\n    ".join(rot) + "\n    " + parts["actuator"]
    key = ""
    if not fixed_base:
        qarm = (" ".join(f"{th:.12g} 0 0" for th in parts["home_theta"]) + " " + _f(parts["home_p"])
                if isinstance(arm, str) else _f(parts["home_q"]))
        if pay_mass > 0:  # the payload's free joint: held at the end effector at the hover pose
            if isinstance(arm, str):
                R_c = np.eye(3)
                c_pos = np.asarray(parts["home_p"], float)
            else:
                q0, q1, q2 = parts["home_q"]
                R_c = _rz(q0) @ _ry(q1 + q2)
                c_pos = _rz(q0) @ (np.array([0.0, 0.0, -arm.shoulder_drop]) + _ry(q1) @ [arm.upper_link, 0.0, 0.0])
            p_pay = np.array([0.0, 0.0, 0.5]) + np.asarray(q.delta_mount_B, float) + c_pos + R_c @ pay_off
            qarm += f" {_f(p_pay)} {_f(_quat(R_c))}"
        hover = (total_mass(arm, m, q) + pay_mass) * 9.81 / 4
        ctrl = " ".join([f"{hover:.12g}"] * 4 + [f"{x:.12g}" for x in parts["home_ctrl"]])
        key = (f'\n  <keyframe>\n    <key name="hover" qpos="0 0 0.5 1 0 0 0 {qarm}" ctrl="{ctrl}"/>'
               '\n  </keyframe>')
    eq = f"\n  <equality>\n    {parts['equality']}\n  </equality>" if parts["equality"] else ""
    return f'''<mujoco model="deltaquad_{'delta' if isinstance(arm, str) else 'serial'}">{opt}{_defaults()}{world}{eq}
  <actuator>
    {parts["actuator"]}
  </actuator>
  <sensor>{sensors}
  </sensor>{key}
</mujoco>
'''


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


def scene_xml(robot_file: str = ROBOT_FILE, boxes=()) -> str:
    """Scene: floor, light, and the robot file included. ``boxes``: obstacles as
    (name, lo, hi) axis-aligned world boxes [m], static collision geoms (a shelf, say)."""
    obstacles = "".join(
        f'\n    <geom name="{name}" type="box" class="collision" pos="{_f(0.5 * (np.asarray(hi, float) + np.asarray(lo, float)))}" '
        f'size="{_f(0.5 * (np.asarray(hi, float) - np.asarray(lo, float)))}" rgba="0.55 0.4 0.25 1"/>'
        for name, lo, hi in boxes)
    return f'''<mujoco model="deltaquad_scene">
  <include file="{robot_file}"/>
  <visual><headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3"/></visual>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="5 5 0.1" class="collision" rgba="0.8 0.8 0.8 1"/>{obstacles}
  </worldbody>
</mujoco>
'''


def load(robot: str, scene: bool = True, boxes=()):
    """Compile the robot (inside the scene by default, with the obstacle ``boxes`` of
    :func:`scene_xml`) into an ``mujoco.MjModel``."""
    import mujoco

    if not scene:
        return mujoco.MjModel.from_xml_string(robot)
    return mujoco.MjModel.from_xml_string(scene_xml(boxes=boxes), assets={ROBOT_FILE: robot.encode()})


__all__ = ["robot_xml", "scene_xml", "load", "delta_home_qpos", "ROBOT_FILE"]
