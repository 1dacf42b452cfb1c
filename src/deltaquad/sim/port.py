"""The layout of the controller port (``plant/include/dqp/controller_port.hpp``): the
fields of the input and output arrays a controller's ``step(inp, out)`` receives, and what
a controller may know about the vehicle when it is made (:class:`ControllerContext`).

Kept apart from :mod:`deltaquad.sim.controller` (which makes the controllers) so that a
controller implementation can read the layout without importing the simulator's factory.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _core, _plant
from ..vehicle import QuadParams

#: {field: (offset, size)} of the input array, from the C++ struct (dqp::kControllerInputFields).
INPUT_FIELDS: dict[str, tuple[int, int]] = dict(_plant.CONTROLLER_INPUT_FIELDS)
#: {field: (offset, size)} of the output array (dqp::kControllerOutputFields).
OUTPUT_FIELDS: dict[str, tuple[int, int]] = dict(_plant.CONTROLLER_OUTPUT_FIELDS)
#: The plant's log streams (dqp::kStreamNames; index = the Sim's stream id) and their columns.
STREAMS: tuple[str, ...] = tuple(_plant.STREAM_NAMES)
STREAM_COLUMNS: dict[str, tuple[str, ...]] = {k: tuple(v) for k, v in _plant.STREAM_COLUMNS.items()}


def field_views(arr: np.ndarray, fields: dict[str, tuple[int, int]] = INPUT_FIELDS) -> dict[str, np.ndarray]:
    """{field: view of ``arr``} by the port's layout (views: they follow the buffer the plant
    refills each period, so a controller can make them once)."""
    return {k: arr[o:o + n] for k, (o, n) in fields.items()}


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
        """ESC command in [0, 1] that gives rotor speed ``omega`` at pack ``voltage`` (the
        ESC's speed map, dq::esc_command)."""
        return _core.esc_command(float(omega), float(self.quad.omega_max), float(voltage), float(self.v_nominal))


__all__ = ["INPUT_FIELDS", "OUTPUT_FIELDS", "STREAMS", "STREAM_COLUMNS", "field_views", "ControllerContext"]
