"""The plant: MuJoCo multibody model of the vehicle and its arm, built from parameters."""

from __future__ import annotations

from .mjcf import HOME_D, delta_home, delta_home_qpos
from .model import ROBOT_FILE, load, robot_xml, scene_xml
from .params import Airframe, PhysicsOptions, ServoLoop

__all__ = ["Airframe", "PhysicsOptions", "ServoLoop", "robot_xml", "scene_xml", "load",
           "delta_home", "delta_home_qpos", "HOME_D", "ROBOT_FILE"]
