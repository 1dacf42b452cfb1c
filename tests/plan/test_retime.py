"""Retiming by two cascaded moving averages: closed forms, bounds, endpoints, bad input."""

import numpy as np
import pytest

pytest.importorskip("deltaquad.geometry", reason="compiled core not available")

import deltaquad as dq  # noqa: E402
from deltaquad.plan.delta_arm import DeltaArm  # noqa: E402
from deltaquad.plan.retime import moving_average, retime  # noqa: E402


def test_moving_average_of_a_step_is_a_ramp():
    x = np.r_[np.zeros(5), np.ones(5)][:, None]
    y = moving_average(x, 4)
    assert y.shape == (13, 1)
    np.testing.assert_allclose(y[5:10, 0], [0.25, 0.5, 0.75, 1.0, 1.0])
    np.testing.assert_allclose(y[:5, 0], 0.0)


def _random_plan(rng, rate, dt, k=400):
    theta0 = dq.delta.inverse_kinematics(dq.DeltaGeometry(), [0.0, 0.0, -0.18])
    steps = rng.uniform(-1, 1, size=(k, 6)) * rate * dt
    steps[:, 3:] *= 0.1                                       # stay well inside the workspace
    return np.vstack([np.r_[0, 0, 1, theta0], np.r_[0, 0, 1, theta0] + np.cumsum(steps, axis=0)])


def test_bounds_hold_on_a_rough_plan():
    """A plan with random bounded steps (the worst case for smoothing): every bound holds."""
    rng = np.random.default_rng(4)
    dt, rate = 0.01, np.r_[0.5, 0.5, 0.5, 2.0, 2.0, 2.0]
    q = _random_plan(rng, rate, dt)
    ref = retime(q, dt, DeltaArm(dq.DeltaGeometry()), rate, (0.2, 0.1), hold_s=0.5)
    vel = np.hstack([ref.s_dot_W, ref.theta_dot])
    acc = np.hstack([ref.s_ddot_W, ref.theta_ddot])
    assert np.all(np.abs(vel) <= rate + 1e-12)
    assert np.all(np.abs(acc) <= 2 * rate / 0.2 + 1e-9)
    assert np.all(np.abs(np.gradient(acc, dt, axis=0)) <= 4 * rate / (0.2 * 0.1) + 1e-6)
    assert len(ref.t) == 10 + len(q) + 20 + 10 - 2 + 50
    np.testing.assert_allclose(ref.q[-1], q[-1], atol=1e-12)
    np.testing.assert_allclose(ref.q[0], q[0], atol=1e-12)


def test_bad_input_raises():
    arm, rate, dt = DeltaArm(dq.DeltaGeometry()), np.full(6, 0.5), 0.01
    q = _random_plan(np.random.default_rng(1), rate, dt, k=20)
    with pytest.raises(ValueError, match="rate_max"):
        retime(q * np.r_[10, 10, 10, 1, 1, 1], dt, arm, rate, (0.2, 0.1))
    with pytest.raises(ValueError, match="smoothing windows"):
        retime(q, dt, arm, rate, (0.005, 0.1))
    with pytest.raises(ValueError, match="shape"):
        retime(q[:, :3], dt, arm, rate, (0.2, 0.1))
    with pytest.raises(ValueError, match="window"):
        moving_average(q, 0)
