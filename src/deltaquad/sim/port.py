"""The layout of the controller port (``plant/include/dqp/controller_port.hpp``): the
fields of the input and output arrays a controller's ``step(inp, out)`` receives, and what
a controller may know about the vehicle when it is made (:class:`ControllerContext`).

Kept apart from :mod:`deltaquad.sim.controller` (which makes the controllers) so that a
controller implementation can read the layout without importing the simulator's factory.
"""

from __future__ import annotations

from dataclasses import dataclass

from .. import _plant
from ..vehicle import QuadParams

INPUT_FIELDS: dict[str, tuple[int, int]] = {}
_off = 0
for _name, _n in (("t", 1), ("dt", 1), ("pos_W", 3), ("vel_W", 3), ("quat_WB", 4), ("omega_B", 3),
                  ("sp_pos_W", 3), ("sp_vel_W", 3), ("sp_acc_W", 3), ("sp_yaw", 1), ("sp_arm", 3), ("battery_V", 1),
                  ("arm_angle", 3), ("gyro_B", 3), ("accel_B", 3), ("sp_arm_ahead", 3), ("sp_torque_ff_B", 3),
                  ("sp_force_ff_B", 3)):
    INPUT_FIELDS[_name] = (_off, _n)
    _off += _n
OUTPUT_FIELDS = {"motor_cmd": (0, 4), "servo_goal": (4, 3)}
assert _off == _plant.CONTROLLER_INPUT_SIZE and _plant.CONTROLLER_OUTPUT_SIZE == 7


@dataclass(frozen=True)
class ControllerContext:
    """What a controller may know about the vehicle when it is made (SI)."""

    quad: QuadParams
    mass: float            # total mass the controller assumes [kg]
    gravity: float         # [m/s^2]
    control_dt: float      # [s]
    v_nominal: float       # pack voltage at which quad.omega_max holds [V]
    arm: str               # "none", "delta" or "serial"
    serial: object = None  # arm = "serial": the controller's SerialArm model (payload 0: unknown)
    servo_ideal: bool = False  # the plant's servos are ideal (ServoParams.ideal): the controller is told

    def command_for_speed(self, omega: float, voltage: float) -> float:
        """ESC command that gives rotor speed ``omega`` at pack ``voltage`` (the ESC's line)."""
        return omega / (self.quad.omega_max * max(voltage, 1.0) / self.v_nominal)


__all__ = ["INPUT_FIELDS", "OUTPUT_FIELDS", "ControllerContext"]
