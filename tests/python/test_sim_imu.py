"""IMU model against its own physics: Allan deviation at 1 s equals the configured
noise density (within 10 %), outputs on the quantisation grid, saturation, bias
random walk growth."""

import numpy as np
import pytest

from deltaquad import _plant
from deltaquad.sim.sensors import ImuParams, InertialAxisParams

G = 9.80665


def allan_deviation(y, dt, tau):
    """Overlapping Allan deviation of rate samples y at averaging time tau."""
    m = int(round(tau / dt))
    theta = np.concatenate([[0.0], np.cumsum(y) * dt])
    d = theta[2 * m:] - 2 * theta[m:-m] + theta[:-2 * m]
    return np.sqrt(np.mean(d**2) / (2 * (m * dt) ** 2))


@pytest.fixture(scope="module")
def stationary():
    p = ImuParams()
    n = 600_000  # 600 s at 1 kHz
    omega = np.zeros((n, 3))
    f = np.tile([0.0, 0.0, G], (n, 1))
    g, a = _plant.imu_run(p.native(), omega, f, 7)
    return p, g, a


@pytest.mark.parametrize("sensor", ["gyro", "accel"])
def test_allan_deviation_at_1s_is_the_noise_density(stationary, sensor):
    p, g, a = stationary
    y = g if sensor == "gyro" else a
    spec = getattr(p, sensor)
    dt = 1 / p.rate_hz
    for axis in range(3):
        adev = allan_deviation(y[:, axis], dt, 1.0)
        assert adev == pytest.approx(spec.noise_density, rel=0.10), (sensor, axis, adev)


def test_outputs_are_quantised(stationary):
    p, g, a = stationary
    q = p.gyro.quantum
    np.testing.assert_allclose(g[:1000] / q, np.round(g[:1000] / q), atol=1e-6)
    q = p.accel.quantum
    np.testing.assert_allclose(a[:1000] / q, np.round(a[:1000] / q), atol=1e-6)


def test_saturation():
    p = ImuParams()
    g, _ = _plant.imu_run(p.native(), np.full((10, 3), 100.0), np.zeros((10, 3)), 1)
    assert np.all(g <= p.gyro.range + 1e-12)


def test_bias_random_walk_grows_as_sqrt_time():
    axis = InertialAxisParams(noise_density=0.0, bias_random_walk=1e-3, bias_initial=0.0)
    p = ImuParams(gyro=axis, accel=axis, rate_hz=100.0)
    n_runs, n = 200, 10000
    ends = []
    for seed in range(n_runs):
        g, _ = _plant.imu_run(p.native(), np.zeros((n, 3)), np.zeros((n, 3)), seed)
        ends.append(g[-1])
    ends = np.array(ends)
    expect = 1e-3 * np.sqrt(n / p.rate_hz)
    assert ends.std() == pytest.approx(expect, rel=0.1)
