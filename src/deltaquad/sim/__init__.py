"""The plant: MuJoCo multibody model of the vehicle and its arm, built from parameters."""

from __future__ import annotations

from .mjcf import HOME_D, delta_home, delta_home_qpos
from .model import ROBOT_FILE, airframe_mass, load, robot_xml, scene_xml, total_mass
from .params import PhysicsOptions, ServoLoop

__all__ = ["PhysicsOptions", "ServoLoop", "robot_xml", "scene_xml", "load", "airframe_mass", "total_mass",
           "delta_home", "delta_home_qpos", "HOME_D", "ROBOT_FILE"]
