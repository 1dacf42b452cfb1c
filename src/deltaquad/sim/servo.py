"""Dynamixel RX-24F servo parameters (mirror of ``dqp::ServoParams``,
``plant/include/dqp/servo.hpp``): compliance position loop, DC-motor torque-speed line
scaled with the supply voltage, 0.29 deg resolution, bus rate.

This is the plant's servo. The controller's own actuator model (CTF, thesis 4.4 step 2)
is a separate, simpler model in core/.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .. import _plant
from ..params import param
from ._mirror import check_finite_positive, check_nonneg, check_range, check_rate, fail, to_native

STEP = math.radians(300.0 / 1023.0)  # one position step, 0.293 deg
#: RX-24F stall torque at 12 V [N m], 2.6: the firmware's figure (dq_servo_bus.h,
#: DQ_SB_RX24F_STALL_TORQUE_NM_D) through the plant's default (dqp::ServoParams).
STALL_TORQUE = float(_plant.ServoParams().stall_torque)
IDEAL_OMEGA = 100.0  # rad/s: the ideal servo's loop bandwidth (its lag 2/omega = 20 ms)


@dataclass(frozen=True)
class ServoParams:
    stall_torque: float = param(STALL_TORQUE, "N m", "RX-24F datasheet: 2.6 N m at 12 V")
    no_load_speed: float = param(126 * 2 * math.pi / 60, "rad/s", "RX-24F datasheet: 126 rpm at 12 V")
    stall_current: float = param(2.4, "A", "RX-24F datasheet: 2.4 A at 12 V, stall")
    idle_current: float = param(0.05, "A", "RX-24F datasheet: 50 mA standby")
    v_ref: float = param(12.0, "V", "RX-24F datasheet: ratings at 12 V (runs off the 3S pack, scaled)")
    resolution: float = param(STEP, "rad", "RX-24F datasheet: 0.29 deg (300 deg / 1023 steps)")
    compliance_margin: float = param(STEP, "rad", "RX-24F control table default: compliance margin 1 step")
    compliance_slope: float = param(32 * STEP, "rad", "RX-24F control table default: compliance slope 32 steps")
    punch: float = param(32 / 1023, "-", "RX-24F control table default: punch 32 of 1023")
    torque_limit: float = param(1.0, "-", "RX-24F control table default: torque limit 1023 of 1023")
    bus_rate_hz: float = param(100.0, "Hz", "assumed: goal positions synced over RS-485 at 100 Hz (thesis 2.1)")
    load_full_scale: float = param(STALL_TORQUE, "N m", "RX-24F control table: present load (40-41) is 10 bits of "
                                   "magnitude, 1023 = the maximum torque (the stall torque, 2.6 N m), and a direction "
                                   "bit")
    load_noise: float = param(STALL_TORQUE / 1023, "N m", "assumed: the present load is inferred from the drive's "
                              "output, not measured; its noise one register step (std) before the quantisation")
    read_load: bool = param(False, "-", "the controller reads the present load with the present position (the "
                            "payload estimate then takes the mass from it, docs/missions.md); off: present positions "
                            "only, as the thesis' runs")
    armature: float = param(3e-3, "kg m^2",
                            "assumed: the gearbox's reflected rotor inertia J_rotor N^2 at the output, ~8e-8 kg m^2 "
                            "(a 17 mm coreless motor) x 193^2 (RX-24F 1/193 reduction); MuJoCo dof armature of "
                            "each servo joint (without it the servo loop rings at ~480 Hz, docs/ch6.md)")

    feedback_latency: float = param(0.002, "s", "assumed: a present-position read (sync read, 1 Mbps) arrives this "
                                    "long after the bus tick that sampled it; read at the bus rate")
    ideal: bool = param(False, "-", "the thesis' assumption: the joints follow the goal (refreshed every tick, no "
                        "bus hold, quantisation or compliance margin) through a stiff critically damped loop of "
                        "IDEAL_OMEGA on the joint's inertia; the controller is told (its servo model and rate)")

    def __post_init__(self) -> None:
        for name in ("ideal", "read_load"):
            if not isinstance(getattr(self, name), bool):
                raise fail(self, name, getattr(self, name), "true or false")
        check_nonneg(self, "feedback_latency")
        for name in ("stall_torque", "no_load_speed", "stall_current", "v_ref"):
            check_finite_positive(self, name)
        for name in ("idle_current", "resolution", "compliance_margin", "armature", "load_noise"):
            check_nonneg(self, name)
        check_finite_positive(self, "compliance_slope")
        check_finite_positive(self, "load_full_scale")
        check_range(self, "punch", 0.0, 1.0)
        check_range(self, "torque_limit", 0.0, 1.0)
        check_rate(self, "bus_rate_hz")

    def native(self) -> _plant.ServoParams:
        return to_native(self, _plant.ServoParams())

    def speed_limit(self, voltage: float) -> float:
        """No-load speed at the supply voltage [rad/s]."""
        return self.no_load_speed * voltage / self.v_ref

    def torque_max(self, voltage: float) -> float:
        """Stall torque at the supply voltage, times the torque limit [N m]."""
        return self.torque_limit * self.stall_torque * voltage / self.v_ref
