"""The simulated world: the MuJoCo model of the robot (mjcf), the environment models
and the C++ stepping loop (plant, runner)."""

from .mjcf import (HOME_D, airframe_mass, airframe_model, airframe_spec, delta_home, delta_home_qpos, robot_model,
                   robot_spec, total_mass)
from .params import PhysicsOptions, ServoLoop

__all__ = ["PhysicsOptions", "ServoLoop", "robot_spec", "robot_model", "airframe_spec", "airframe_model",
           "airframe_mass", "total_mass", "delta_home", "delta_home_qpos", "HOME_D"]
