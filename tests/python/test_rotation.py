"""The core's attitude conversions (core/include/dq/rotation.hpp, deltaquad.rotation)
against scipy's Rotation on seeded random quaternions, near gimbal lock included, and the
core's constants as the bindings export them."""

import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import deltaquad as dq
from deltaquad import _core, _plant
from deltaquad.rotation import euler_from_quat, rotation_from_quat


def _scipy_euler(q):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # scipy warns at gimbal lock
        return Rotation.from_quat(q, scalar_first=True).as_euler("ZYX")[..., ::-1]


def _random_quats(n, seed):
    q = np.random.default_rng(seed).normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def test_matrix_and_euler_match_scipy_on_random_quaternions():
    q = _random_quats(20000, 1)
    R = rotation_from_quat(q)
    np.testing.assert_allclose(R, Rotation.from_quat(q, scalar_first=True).as_matrix(), atol=2e-15)
    rpy = euler_from_quat(q)
    assert rpy.shape == (20000, 3)
    ref = _scipy_euler(q)
    away = np.abs(ref[:, 1]) < np.radians(89.0)  # roll and yaw are defined
    assert away.mean() > 0.95
    np.testing.assert_allclose(rpy[away], ref[away], atol=1e-12)
    np.testing.assert_allclose(rpy[:, 1], ref[:, 1], atol=2e-7)  # pitch everywhere (asin near +-pi/2)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_gimbal_lock_neighbourhood_reconstructs_the_rotation(sign):
    rng = np.random.default_rng(2)
    n = 4000
    roll, yaw = rng.uniform(-np.pi, np.pi, n), rng.uniform(-np.pi, np.pi, n)
    off = 10.0 ** rng.uniform(-12, -2, n)  # from 1e-12 rad to 0.6 deg off the lock, and the lock itself
    off[:50] = 0.0
    pitch = sign * (np.pi / 2 - off)
    q = Rotation.from_euler("ZYX", np.column_stack([yaw, pitch, roll])).as_quat(scalar_first=True)
    rpy = euler_from_quat(q)
    assert np.all(np.abs(rpy[:, 1]) <= np.pi / 2) and np.all(np.sign(rpy[:, 1]) == sign)
    np.testing.assert_allclose(rpy[:, 1], pitch, atol=2e-7)
    # the angles may split roll and yaw differently at the lock; the rotation they give is the same
    back = np.array([np.asarray(_core.rotation_from_euler(r)) for r in rpy])
    np.testing.assert_allclose(back, rotation_from_quat(q), atol=5e-7)
    ref = _scipy_euler(q)
    clear = off > 1e-4  # far enough from the lock for roll and yaw to be well conditioned
    np.testing.assert_allclose(rpy[clear], ref[clear], atol=1e-8)


def test_quaternion_length_sign_and_shapes():
    q = _random_quats(100, 3)
    np.testing.assert_allclose(euler_from_quat(3.7 * q), euler_from_quat(q), atol=1e-14)
    np.testing.assert_allclose(rotation_from_quat(-q), rotation_from_quat(q), atol=1e-15)  # q and -q: one rotation
    assert euler_from_quat(q[0]).shape == (3,) and rotation_from_quat(q.reshape(10, 10, 4)).shape == (10, 10, 3, 3)
    a = 0.3  # a pure roll
    np.testing.assert_allclose(euler_from_quat([np.cos(a / 2), np.sin(a / 2), 0.0, 0.0]), [a, 0.0, 0.0], atol=1e-15)
    with pytest.raises(ValueError, match=r"quat must have shape \(4,\) or \(\.\.\., 4\).*\(5, 3\)"):
        euler_from_quat(np.zeros((5, 3)))


def test_euler_round_trip_through_the_core():
    rpy = np.random.default_rng(4).uniform([-np.pi, -1.5, -np.pi], [np.pi, 1.5, np.pi], size=(500, 3))
    R = np.array([np.asarray(_core.rotation_from_euler(r)) for r in rpy])
    q = Rotation.from_matrix(R).as_quat(scalar_first=True)
    np.testing.assert_allclose(euler_from_quat(q), rpy, atol=1e-12)
    np.testing.assert_allclose(np.array([np.asarray(_core.euler_from_rotation(r)) for r in R]), rpy, atol=1e-12)


def test_constants_come_from_the_core():
    assert dq.GRAVITY == _core.GRAVITY == 9.81  # MuJoCo's default gravity: the world the vehicle flies in
    assert dq.rotation.STANDARD_GRAVITY == 9.80665 and dq.vehicle.G0 == dq.rotation.STANDARD_GRAVITY
    assert dq.delta.GRAVITY_D == (0.0, 0.0, -dq.GRAVITY)
    # the ESC map: u = omega / (omega_max V / V_nominal), clipped, NaN-safe
    assert _core.esc_command(700.0, 1400.0, 11.1, 11.1) == 0.5
    assert _core.esc_command(700.0, 1400.0, 22.2, 11.1) == 0.25
    assert _core.esc_command(5000.0, 1400.0, 11.1, 11.1) == 1.0 and _core.esc_command(-1.0, 1400.0, 11.1, 11.1) == 0
    assert _core.esc_command(float("nan"), 1400.0, 11.1, 11.1) == 0.0
    assert _core.esc_command(700.0, 1400.0, 0.0, 11.1) == 1.0  # V floored at 1 V
    # the end-effector hold's world target: sp_pos_W + R_z(yaw) (mount_B + sp_arm)
    v = lambda *x: np.array(x, float)  # noqa: E731
    t = np.asarray(_core.ee_target_from_setpoint(v(1.0, 2.0, 3.0), np.pi / 2, v(0.0, 0.0, -0.04), v(0.1, 0.0, -0.18)))
    np.testing.assert_allclose(t, [1.0, 2.1, 3.0 - 0.22], atol=1e-15)
    assert "t" == _plant.STREAM_COLUMNS["truth"][0] and _plant.STREAM_NAMES[0] == "truth"
