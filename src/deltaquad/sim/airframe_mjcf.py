"""A minimal airframe-only MJCF built from :class:`deltaquad.QuadParams`, for the
simulator's development and tests until the full model (airframe + Delta or serial arm,
``deltaquad.sim.model``) is used: a free body with the airframe's mass and inertia,
sites ``imu`` and ``rotor_0..3`` (numbered and placed as ``core/include/dq/quadrotor.hpp``),
an ``end_effector`` site under the Delta mount, and a payload body held there by a weld
equality ``payload_grasp`` that the plant switches off (release) and on (grasp).
"""

from __future__ import annotations

import math

import numpy as np

from ..vehicle import QuadParams


def _f(x) -> str:
    return " ".join(f"{float(v):.12g}" for v in np.ravel(x))


def airframe_xml(quad: QuadParams, *, timestep: float = 1e-3, integrator: str = "Euler",
                 position=(0.0, 0.0, 1.0), yaw: float = 0.0, payload_mass: float = 0.025,
                 payload_offset_B=(0.0, 0.0, -0.22)) -> str:
    """Scene MJCF (floor + airframe + payload). ``payload_offset_B``: where the payload
    hangs when grasped, in B [m] (default: 0.18 m below the Delta base, thesis 6.1.1)."""
    c, s = math.cos(yaw / 2), math.sin(yaw / 2)
    rotors = "".join(f'\n      <site name="rotor_{i}" pos="{_f(p)}" size="0.01" rgba="0.9 0.2 0.2 1"/>'
                     for i, p in enumerate(quad.rotor_positions()))
    R = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])
    p_pay = np.asarray(position, float) + R @ np.asarray(payload_offset_B, float)
    payload = ""
    weld = ""
    if payload_mass > 0:
        payload = f'''
    <body name="payload" pos="{_f(p_pay)}" quat="{c:.12g} 0 0 {s:.12g}">
      <freejoint name="payload"/>
      <inertial pos="0 0 0" mass="{payload_mass:.12g}" diaginertia="2e-6 2e-6 2e-6"/>
      <geom name="payload" type="sphere" size="0.012" density="0" contype="2" conaffinity="1"/>
    </body>'''
        weld = '''
  <equality>
    <weld name="payload_grasp" body1="airframe" body2="payload" solref="0.004 1"/>
  </equality>'''
    I = quad.inertia
    return f'''<mujoco model="deltaquad_airframe">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="{timestep:.12g}" integrator="{integrator}"/>
  <default>
    <geom contype="1" conaffinity="1"/>
    <site group="4"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="10 10 0.1" rgba="0.8 0.8 0.8 1"/>
    <body name="airframe" pos="{_f(position)}" quat="{c:.12g} 0 0 {s:.12g}">
      <freejoint name="airframe"/>
      <inertial pos="0 0 0" mass="{quad.mass:.12g}" diaginertia="{_f(I)}"/>
      <geom name="airframe" type="box" size="0.12 0.12 0.03" density="0" contype="1" conaffinity="1"/>
      <site name="imu" pos="0 0 0" size="0.005"/>{rotors}
      <site name="delta_base" pos="{_f(quad.delta_mount_B)}" size="0.005"/>
      <site name="end_effector" pos="{_f(payload_offset_B)}" size="0.005"/>
    </body>{payload}
  </worldbody>{weld}
</mujoco>
'''
