"""The flight controller over the C++ core (flight_controller.hpp).

``FlightController(params).step(dt, sensors, setpoints)`` returns
``(omega, theta_cmd, telemetry)``: rotor speed commands [rad/s], servo
commands [rad] and the core's Telemetry (every P/I/D/ff/adaptive part). Call
it at the attitude rate (500 Hz); the position loop and servo commands run
on their own rates inside (see the header).
"""

from __future__ import annotations

import numpy as np

from .. import _core
from .params import FlightControllerParams

_SENSOR_FIELDS = ("pos_W", "vel_W", "att", "rate_B", "accel_B")
_SETPOINT_FIELDS = ("pos_W", "vel_W", "acc_W", "yaw", "att", "thrust", "ee_target_W", "theta")


def flag_names(flags: int) -> list[str]:
    """Names of the bits set in a telemetry flags word."""
    return [f.name for f in _core.FcFlag if flags & int(f.value)]


class FlightController:
    """Thin wrapper: params dataclass in, numpy out."""

    def __init__(self, params: FlightControllerParams | None = None):
        self.params = params or FlightControllerParams()
        self._fc = _core.FlightController()
        st = self._fc.init(self.params.native)
        if st != _core.Status.ok:
            raise ValueError(f"flight controller init failed: {st.name}")

    def reset(self) -> None:
        self._fc.reset()

    def l1_design(self, axis: int) -> _core.L1Design:
        """The L1 design of axis 0 (roll) or 1 (pitch): A_m, B_m, B_r, B_um, ..."""
        return self._fc.l1_design_axis(axis)

    def step(self, dt: float, sensors: dict, setpoints: dict):
        s = _core.Sensors()
        for k, v in sensors.items():
            if k not in _SENSOR_FIELDS:
                raise TypeError(f"unknown sensor field {k!r} (expected one of {_SENSOR_FIELDS})")
            setattr(s, k, np.asarray(v, dtype=float))
        sp = _core.Setpoints()
        for k, v in setpoints.items():
            if k not in _SETPOINT_FIELDS:
                raise TypeError(f"unknown setpoint field {k!r} (expected one of {_SETPOINT_FIELDS})")
            setattr(sp, k, float(v) if k in ("yaw", "thrust") else np.asarray(v, dtype=float))
        out = self._fc.step(float(dt), s, sp)
        return np.asarray(out.omega), np.asarray(out.theta_cmd), out.telemetry
