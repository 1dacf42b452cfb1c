"""Sensor and estimator parameters (mirrors of ``dqp::InertialAxisParams``,
``dqp::ImuParams``, ``dqp::MocapParams``, ``dqp::EstimatorParams``;
``plant/include/dqp/imu.hpp``, ``mocap.hpp``, ``estimator.hpp``).

IMU per axis: y = sat(quant(x + b + n)), n white with the noise density, b a random walk;
Allan deviation of the white part N / sqrt(tau). Defaults: the Crazyflie 2.0's
InvenSense MPU-9250 (datasheet: gyro 0.01 deg/s/sqrt(Hz), +-2000 deg/s at 16.4 LSB/(deg/s);
accelerometer 300 ug/sqrt(Hz), +-16 g at 2048 LSB/g).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .. import _plant
from ..params import param
from ._mirror import check_finite_positive, check_nonneg, check_rate, fail, to_native

G0 = 9.80665
DEG = math.pi / 180


@dataclass(frozen=True)
class InertialAxisParams:
    noise_density: float = param(0.0, "unit/sqrt(Hz)", "set by the sensor")
    bias_random_walk: float = param(0.0, "unit/sqrt(s)", "set by the sensor")
    bias_initial: float = param(0.0, "unit", "set by the sensor")
    quantum: float = param(0.0, "unit", "set by the sensor (0: none)")
    range: float = param(1e9, "unit", "set by the sensor")

    def __post_init__(self) -> None:
        for name in ("noise_density", "bias_random_walk", "bias_initial", "quantum"):
            check_nonneg(self, name)
        check_finite_positive(self, "range")

    def native(self) -> _plant.InertialAxisParams:
        return to_native(self, _plant.InertialAxisParams())


def _gyro() -> InertialAxisParams:
    return InertialAxisParams(noise_density=0.01 * DEG, bias_random_walk=3e-5, bias_initial=5e-3,
                              quantum=DEG / 16.4, range=2000 * DEG)


def _accel() -> InertialAxisParams:
    return InertialAxisParams(noise_density=300e-6 * G0, bias_random_walk=1e-3, bias_initial=0.05,
                              quantum=G0 / 2048, range=16 * G0)


@dataclass(frozen=True)
class ImuParams:
    """Gyro [rad/s] and accelerometer [m/s^2] of the Crazyflie 2.0."""

    gyro: InertialAxisParams = field(default_factory=_gyro, metadata={
        "unit": "rad/s", "source": "MPU-9250 datasheet: 0.01 deg/s/sqrt(Hz) noise, 16.4 LSB/(deg/s), +-2000 deg/s; "
        "assumed: bias random walk 3e-5 rad/s/sqrt(s), residual turn-on bias 5e-3 rad/s after calibration"})
    accel: InertialAxisParams = field(default_factory=_accel, metadata={
        "unit": "m/s^2", "source": "MPU-9250 datasheet: 300 ug/sqrt(Hz) noise, 2048 LSB/g, +-16 g; assumed: bias "
        "random walk 1e-3 m/s^2/sqrt(s), residual turn-on bias 0.05 m/s^2"})
    rate_hz: float = param(1000.0, "Hz", "Crazyflie 2.0 firmware: IMU read at 1 kHz; a scenario that does not "
                           "set it samples once per physics tick, at most 1 kHz (500 Hz at the 2 ms step)")

    def __post_init__(self) -> None:
        for name in ("gyro", "accel"):
            if not isinstance(getattr(self, name), InertialAxisParams):
                raise fail(self, name, getattr(self, name), "an InertialAxisParams")
        check_rate(self, "rate_hz")

    def native(self) -> _plant.ImuParams:
        n = _plant.ImuParams()
        n.gyro, n.accel, n.rate_hz = self.gyro.native(), self.accel.native(), self.rate_hz
        return n


@dataclass(frozen=True)
class MocapParams:
    rate_hz: float = param(100.0, "Hz", "assumed: motion-capture pose streamed to the Crazyflie at 100 Hz")
    latency: float = param(0.01, "s", "assumed: camera exposure + processing + radio, typical Vicon/OptiTrack")
    position_noise: float = param(5e-4, "m", "assumed: sub-millimetre marker tracking, 1 sigma per axis")
    attitude_noise: float = param(3.5e-3, "rad", "assumed: 0.2 deg 1 sigma per axis on a ~0.3 m marker base")

    def __post_init__(self) -> None:
        check_rate(self, "rate_hz")
        check_nonneg(self, "latency")
        if self.latency > 0.5:
            raise fail(self, "latency", self.latency, "<= 0.5 s (the delay queue's length)")
        check_nonneg(self, "position_noise")
        check_nonneg(self, "attitude_noise")

    def native(self) -> _plant.MocapParams:
        return to_native(self, _plant.MocapParams())


@dataclass(frozen=True)
class EstimatorParams:
    """Complementary filter (IMU strapdown corrected by delayed motion capture)."""

    k_p: float = param(24.0, "1/s", "assumed: 2 zeta w_c with w_c = 15 rad/s, zeta = 0.8")
    k_v: float = param(225.0, "1/s^2", "assumed: w_c^2 with w_c = 15 rad/s")
    k_q: float = param(5.0, "1/s", "assumed: attitude crossover ~0.8 Hz, the gyro carries the rest")
    k_b: float = param(0.5, "1/s^2", "assumed: gyro-bias time constant ~10 s")

    def __post_init__(self) -> None:
        for name in ("k_p", "k_v", "k_q", "k_b"):
            check_nonneg(self, name)

    def native(self) -> _plant.EstimatorParams:
        return to_native(self, _plant.EstimatorParams())


@dataclass(frozen=True)
class SensorSwitch:
    perfect: bool = param(False, "-", "True: the controller sees the true state (no noise, no latency)")

    def __post_init__(self) -> None:
        if not isinstance(self.perfect, bool):
            raise fail(self, "perfect", self.perfect, "true or false")
