"""Parameter dataclasses of the flight controller, one per core struct, field
for field (core/include/dq/{pid,attitude_control,position_control,l1_adaptive,
servo_model,ctf,flight_controller}.hpp), each with a unit and a source.

``native`` builds the core struct; the core's ``reference_flight_controller_params()``
holds the same defaults (a test checks they agree). Gains were tuned on the
reference vehicle (QuadParams defaults, total inertia +10 % for the arm at
rest): margins and the step-torque figures are in docs/control.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from .. import _core
from ..geometry import DeltaGeometry
from ..inertia import DeltaInertia
from ..params import param
from ..vehicle import G0, QuadParams

_DEG = math.pi / 180
_TUNE = "tuned: loop at the plant input PM >= 40 deg, GM >= 20 dB with motor lag and ZOH (docs/control.md)"


def _fill(native, obj, names):
    for n in names:
        setattr(native, n, getattr(obj, n))
    return native


def _check(status, obj, field: str | None = None):
    """A ValueError naming the class, the failing field (when known) and its value; never the
    whole parameter tree (its repr runs to kilobytes)."""
    if status == _core.Status.ok:
        return
    cls = type(obj).__name__
    if field is None:
        raise ValueError(f"{cls} rejected by the core: {status.name}")
    value = obj
    for part in field.replace("]", "").replace("[", ".").split("."):
        value = _field_value(value, part)
    shown = repr(value)
    shown = shown if len(shown) <= 120 else shown[:117] + "..."
    raise ValueError(f"{cls}.{field} = {shown} is invalid ({status.name}; the core's check)")


def _field_value(value, part: str):
    """One step of a core dotted name on the Python mirror (attitude.axis[1] -> .pitch, ...)."""
    if value is None:
        return None
    if part.isdigit():
        names = {"0": ("roll", "x"), "1": ("pitch", "y"), "2": ("yaw", "z")}[part] if part in "012" else ()
        for n in names:
            if hasattr(value, n):
                return getattr(value, n)
        try:
            return value[int(part)]
        except (TypeError, IndexError, KeyError):
            return None
    if part == "axis":
        return value
    if part == "ee_hold":
        return value
    if part == "geom" and hasattr(value, "ee_geom"):
        return value.ee_geom
    if part == "delta_mount_B" and hasattr(value, "quad") and not hasattr(value, "delta_mount_B"):
        return value.quad.delta_mount_B
    if part == "max_correction" and hasattr(value, "ee_max_correction"):
        return value.ee_max_correction
    return getattr(value, part, None)


@dataclass(frozen=True)
class PidParams:
    """One PID element (pid.hpp): out = sat(kp e + ki int e - kd x_D + ff)."""

    kp: float = param(1.0, "out/err", "assumed")
    ki: float = param(0.0, "out/(err s)", "assumed")
    kd: float = param(0.0, "out/(err/s)", "assumed")
    tau_d: float = param(0.005, "s", "assumed: derivative filter, 2.5 attitude periods")
    i_limit: float = param(1.0, "out", "assumed")
    out_limit: float = param(1.0, "out", "assumed")

    @property
    def native(self) -> _core.PidParams:
        n = _fill(_core.PidParams(), self, [f.name for f in fields(self)])
        _check(_core.pid_validate(n), self)
        return n


_ANGLE_RP = PidParams(3.5, 1.05, 0.05, 0.005, 0.5, 4.0)
_RATE_RP = PidParams(0.06, 0.09, 0.0, 0.005, 0.15, 0.6)
_ANGLE_Y = PidParams(2.0, 0.2, 0.0, 0.005, 0.2, 2.0)
_RATE_Y = PidParams(0.04, 0.04, 0.0, 0.005, 0.05, 0.1)


@dataclass(frozen=True)
class AttitudeAxisParams:
    """Attitude PID (rad -> rad/s, D on the filtered gyro) feeding a rate PI (rad/s -> N m)."""

    angle: PidParams = param(_ANGLE_RP, "rad -> rad/s", _TUNE)
    rate: PidParams = param(_RATE_RP, "rad/s -> N m", _TUNE)

    @property
    def native(self) -> _core.AttitudeAxisParams:
        n = _core.AttitudeAxisParams()
        n.angle, n.rate = self.angle.native, self.rate.native
        return n


@dataclass(frozen=True)
class AttitudeParams:
    """Baseline attitude controller (thesis 4.2), roll, pitch, yaw."""

    roll: AttitudeAxisParams = param(AttitudeAxisParams(), "-", _TUNE)
    pitch: AttitudeAxisParams = param(AttitudeAxisParams(), "-", _TUNE)
    yaw: AttitudeAxisParams = param(AttitudeAxisParams(_ANGLE_Y, _RATE_Y), "-",
                                    "tuned: yaw rate crossover ~6 rad/s (k_Q authority is small)")

    @property
    def native(self) -> _core.AttitudeParams:
        n = _core.AttitudeParams()
        n.axis = [self.roll.native, self.pitch.native, self.yaw.native]
        return n


_POS_XY = PidParams(1.0, 0.2, 1.4, 0.02, 1.0, 4.0)
_POS_Z = PidParams(4.0, 2.0, 3.0, 0.02, 2.0, 5.0)


@dataclass(frozen=True)
class PositionParams:
    """Position loop (100 Hz): PID per world axis -> acceleration -> thrust, roll/pitch."""

    x: PidParams = param(_POS_XY, "m -> m/s^2", "tuned: ~1 rad/s, a third of the attitude loop's 3.5 rad/s")
    y: PidParams = param(_POS_XY, "m -> m/s^2", "tuned: as x")
    z: PidParams = param(_POS_Z, "m -> m/s^2", "tuned: 2 rad/s, zeta 0.75, integrator at 0.5 rad/s (hover scenario in the simulator)")
    mass: float = param(1.10, "kg", "assumed: take-off mass with the arm (docs/conventions.md)")
    gravity: float = param(G0, "m/s^2", "standard gravity")
    tilt_max: float = param(0.5, "rad", "assumed: ~29 deg, leaves roll/pitch authority at full tilt")
    thrust_max: float = param(4 * 3.0e-6 * 1400.0**2, "N", "4 k_F omega_max^2 of QuadParams (thesis 2.1: 2.4 kgf)")

    @property
    def native(self) -> _core.PositionParams:
        n = _fill(_core.PositionParams(), self, ["mass", "gravity", "tilt_max", "thrust_max"])
        n.axis = [self.x.native, self.y.native, self.z.native]
        _check(_core.position_validate(n), self)
        return n


@dataclass(frozen=True)
class L1Params:
    """L1 augmentation of roll and pitch (thesis 4.3; l1_adaptive.hpp)."""

    omega_c: float = param(100.0, "rad/s",
                           "tuned: C(s) = wc^2/(s+wc)^2; peak and recovery figures vs time-delay margin")
    leak: float = param(2.0, "rad/s", "assumed: well below the attitude loop (3.5 rad/s), above its slowest mode")
    u_limit: float = param(0.3, "N m", "assumed: half the roll torque authority at hover")
    Ts: float = param(0.002, "s", "Crazyflie firmware: the 500 Hz attitude period")

    @property
    def native(self) -> _core.L1Params:
        return _fill(_core.L1Params(), self, [f.name for f in fields(self)])


@dataclass(frozen=True)
class ServoModelParams:
    """Servo model for the CTF's prediction (servo_model.hpp), Dynamixel RX-24F."""

    omega_n: float = param(40.0, "rad/s", "assumed: RX-24F position loop")
    zeta: float = param(0.8, "-", "assumed")
    rate_max: float = param(13.2, "rad/s", "datasheet: 126 rpm no-load at 12 V")
    acc_max: float = param(150.0, "rad/s^2", "assumed: 2.6 N m stall torque on the arm's ~10 g m^2 reflected inertia, derated")

    @property
    def native(self) -> _core.ServoParams:
        n = _fill(_core.ServoParams(), self, [f.name for f in fields(self)])
        _check(_core.servo_validate(n), self)
        return n


@dataclass(frozen=True)
class CtfParams:
    """Computed-torque feedforward (thesis 3.3, 4.4; ctf.hpp) over the Delta model of delta_dynamics.hpp."""

    servo: ServoModelParams = param(ServoModelParams(), "-", "see ServoModelParams")
    geom: DeltaGeometry = param(DeltaGeometry(), "-", "DeltaGeometry defaults")
    inertia: DeltaInertia = param(DeltaInertia(payload_mass=0.0), "-",
                                  "DeltaInertia defaults with payload_mass = 0: the payload is unknown to the controller")
    model: str = param("full", "-", "assumed: the full Newton-Euler model (docs/dynamics.md); 'lumped', 'thesis' (eq. 3.7-3.9) selectable")
    inertia_cancellation: bool = param(True, "-", "thesis eq. 3.10")
    torque_limit: float = param(0.2, "N m", "assumed: a third of the roll authority at hover")

    def native_with_mount(self, mount_B) -> _core.CtfParams:
        if self.model not in ("full", "lumped", "thesis"):
            raise ValueError(f"CtfParams.model = {self.model!r} is invalid: must be 'full', 'lumped' or 'thesis'")
        n = _fill(_core.CtfParams(), self, ["inertia_cancellation", "torque_limit"])
        n.servo, n.geom, n.inertia = self.servo.native, self.geom.native, self.inertia.native
        n.mount_B = np.asarray(mount_B, dtype=float)
        n.model = getattr(_core.DeltaModel, self.model)
        _check(_core.ctf_validate(n), self)
        return n

    @property
    def native(self) -> _core.CtfParams:
        """With the reference Delta mount (QuadParams().delta_mount_B)."""
        return self.native_with_mount(QuadParams().delta_mount_B)


@dataclass(frozen=True)
class ArmFeedforwardParams:
    """Preview, servo feedback and payload estimate around the CTF (arm_feedforward.hpp)."""

    servo: ServoModelParams = param(ServoModelParams(omega_n=57.0, zeta=0.49, acc_max=780.0), "-",
                                    "identified on the plant's RX-24F model (deltaquad.control.servo_id: step responses "
                                    "2-20 deg through the 100 Hz bus hold; acc_max = 2.5 N m stall at 11.7 V / 3.22e-3 "
                                    "kg m^2); the CTF's servo model when servo feedback is on")
    preview_lead: float = param(0.030, "s", "tuned: the 6.5 quick run's peak over 0-60 ms is lowest at 30 ms (about the "
                                "rotor lag, 35 ms), three servo-bus periods (the previewed goal held in phase with "
                                "the real one); docs/control.md")
    servo_lead: float = param(0.025, "s", "identified: the RX-24F model's lag on a 10 deg minimum-jerk move over "
                              "0.5 s (deltaquad.control.servo_id.move_lag; 21-33 ms for 20-5 deg)")
    feedback_latency: float = param(0.007, "s", "mean age of a present-position reading: ServoParams.feedback_latency "
                                    "2 ms + half a 100 Hz bus period")
    feedback_rate: float = param(2.0, "1/s", "assumed: offset observer far below the servo's own bandwidth")
    offset_max: float = param(0.035, "rad", "assumed: 2 deg, several compliance margins")
    payload_max: float = param(0.2, "kg", "assumed: the Delta's rated load")
    payload_tau: float = param(0.3, "s", "assumed: residual-torque low-pass, above the L1's settling")
    payload_forget: float = param(5.0, "s", "assumed: RLS memory")
    payload_sigma_m: float = param(0.05, "kg", "assumed: prior std of the payload mass")
    payload_sigma_mc: float = param(0.0, "kg m", "prior std of m c; 0: the offset is not estimated (at one pose m and m c are not separable: the estimate drifted along that direction and fed the CTF a wrong inertia); 1e-3 for a 25 g payload 40 mm off-centre when the arm moves enough")
    payload_offset_max: float = param(0.03, "m", "assumed: the platform's size")
    static_rate: float = param(0.05, "rad/s", "assumed: quasi-static below this joint and body rate")
    load_rate: float = param(0.5, "rad/s", "the load estimate's gate on the model's joint rates and the body rates: "
                             "below it the static model's estimate over the pick-and-place legs is within 1 g of "
                             "the box's 50 g (docs/missions.md); the velocity terms it omits are below one "
                             "load-register step up to 1 rad/s")

    @property
    def native(self) -> _core.ArmFeedforwardParams:
        n = _fill(_core.ArmFeedforwardParams(), self, [f.name for f in fields(self) if f.name != "servo"])
        n.servo = self.servo.native
        _check(_core.arm_feedforward_validate(n), self)
        return n


@dataclass(frozen=True)
class FlightControllerParams:
    """The whole flight controller (flight_controller.hpp)."""

    quad: QuadParams = param(QuadParams(), "-", "QuadParams defaults (reference vehicle)")
    inertia_total: tuple[float, float, float] = param(
        (3.85e-3, 3.85e-3, 6.6e-3), "kg m^2", "lead: airframe inertia + ~10 % for the arm at rest")
    attitude: AttitudeParams = param(AttitudeParams(), "-", "see AttitudeParams")
    position: PositionParams = param(PositionParams(), "-", "see PositionParams")
    l1: L1Params = param(L1Params(), "-", "see L1Params")
    ctf: CtfParams = param(CtfParams(), "-", "see CtfParams")
    ee_geom: DeltaGeometry = param(DeltaGeometry(), "-", "DeltaGeometry defaults (EeHoldParams.geom)")
    ee_max_correction: float = param(0.0, "m", "EeHoldParams.max_correction around FK(theta setpoint); 0: "
                                     "unlimited. Flying a plan: 0.04 (assumed: half the Delta's 80 mm reach)")
    att_rate_hz: float = param(500.0, "Hz", "Crazyflie firmware: attitude and rate loops")
    pos_rate_hz: float = param(100.0, "Hz", "Crazyflie firmware: position loop at 100 Hz")
    servo_rate_hz: float = param(100.0, "Hz", "assumed: RX-24F RS-485 bus, 3 servos at 1 Mbps")
    sensor_timeout: float = param(0.1, "s", "assumed: 50 attitude periods of held data before the failsafe")
    enable_position: bool = param(True, "-", "assumed: on; every part can be switched off (docs/control.md)")
    enable_ctf: bool = param(True, "-", "assumed: on; every part can be switched off (docs/control.md)")
    enable_l1: bool = param(True, "-", "assumed: on; every part can be switched off (docs/control.md)")
    enable_ee_hold: bool = param(False, "-", "assumed: off (direct joint commands); switched on to fly a plan")
    arm_ff: ArmFeedforwardParams = param(ArmFeedforwardParams(), "-", "see ArmFeedforwardParams")
    enable_preview: bool = param(False, "-", "use the previewed arm reference when the setpoint carries one")
    enable_servo_feedback: bool = param(False, "-", "correct the CTF's joint model with the present positions")
    enable_payload_estimate: bool = param(False, "-", "estimate the payload, feed it into the CTF model")
    enable_force_ff: bool = param(False, "-", "the arm's reaction force into the position loop")
    enable_com_hold: bool = param(False, "-", "hold the vehicle's centre of mass through the arm's moves")
    com_hold_tau: float = param(1.5, "s", "assumed: slower than the position loop's tilt response (~0.3 s), "
                                "so the arm's moves leave the position loop's tilt alone")

    @property
    def native(self) -> _core.FlightControllerParams:
        n = _core.FlightControllerParams()
        n.quad = self.quad.native
        n.inertia_total = np.asarray(self.inertia_total, dtype=float)
        n.attitude, n.position, n.l1 = self.attitude.native, self.position.native, self.l1.native
        n.ctf = self.ctf.native_with_mount(self.quad.delta_mount_B)
        ee = _core.EeHoldParams()
        ee.geom = self.ee_geom.native
        ee.delta_mount_B = np.asarray(self.quad.delta_mount_B, dtype=float)
        ee.max_correction = float(self.ee_max_correction)
        n.ee_hold = ee
        n.arm_ff = self.arm_ff.native
        for name in ("att_rate_hz", "pos_rate_hz", "servo_rate_hz", "sensor_timeout", "enable_position",
                     "enable_ctf", "enable_l1", "enable_ee_hold", "enable_preview", "enable_servo_feedback",
                     "enable_payload_estimate", "enable_force_ff", "enable_com_hold", "com_hold_tau"):
            setattr(n, name, getattr(self, name))
        _check(_core.flight_controller_validate(n), self, _core.flight_controller_invalid_parameter(n))
        return n
