"""The weighted step against a direct least-squares solve; saturations; singular arms."""

import numpy as np
import pytest

from deltaquad.plan.arm import PlanarTwoLink
from deltaquad.plan.constraints import SoftConstraint, buffer_weight, joint_limit_constraints
from deltaquad.plan.step import (
    configuration_jacobian,
    limit_rates,
    position_task_velocity,
    resolve_step,
    sat,
    unified_jacobian,
    weighted_step,
)


def _sqrtm(a):
    w, v = np.linalg.eigh(a)
    return (v * np.sqrt(np.clip(w, 0, None))) @ v.T


def _spd(rng, n, floor=0.0):
    a = rng.normal(size=(n, n))
    return a @ a.T + floor * np.eye(n)


def test_step_equals_stacked_least_squares():
    rng = np.random.default_rng(2017)
    for trial in range(50):
        n, na = (2, 2) if trial % 2 else (3, 3)
        m = n + na
        J_u = unified_jacobian(rng.normal(size=(n, na)))
        W, W_A, W_T = _spd(rng, n), _spd(rng, m, 0.1), _spd(rng, na)
        lam = rng.uniform(0.1, 2.0)
        xdot, qdot_T = rng.normal(size=n), rng.normal(size=na)
        J_T = configuration_jacobian(n, na)
        cons = [SoftConstraint(f"c{k}", rng.normal(size=m), rng.normal(), rng.uniform(0, 50), 0.1)
                for k in range(3)]
        qdot = weighted_step(J_u, xdot, W, W_A, lam, J_T, W_T, qdot_T, cons)
        A = [_sqrtm(W) @ J_u, _sqrtm(W_T) @ J_T, lam * _sqrtm(W_A)]
        b = [_sqrtm(W) @ xdot, _sqrtm(W_T) @ qdot_T, np.zeros(m)]
        for c in cons:
            A.append(np.sqrt(c.weight) * c.row[None, :])
            b.append(np.array([np.sqrt(c.weight) * c.target]))
        ref, *_ = np.linalg.lstsq(np.vstack(A), np.concatenate(b), rcond=None)
        np.testing.assert_allclose(qdot, ref, rtol=0, atol=1e-9 * (1 + np.abs(ref).max()))


def test_thesis_form_without_constraints():
    """eq. 5.5: (J_uᵀJ_u + λ²I)⁻¹J_uᵀẋ with W = I, W_A = I."""
    rng = np.random.default_rng(4)
    J_u = unified_jacobian(rng.normal(size=(2, 2)))
    xdot = rng.normal(size=2)
    ref = np.linalg.solve(J_u.T @ J_u + 0.75**2 * np.eye(4), J_u.T @ xdot)
    np.testing.assert_allclose(weighted_step(J_u, xdot, np.eye(2), np.eye(4), 0.75), ref, atol=1e-13)


def test_singular_arm_gives_finite_bounded_rates():
    """Straight arm (θ1 = θ2): J rank 1. q̇ stays finite and ‖q̇‖_{W_A} ≤ √Φ(0)/λ."""
    arm = PlanarTwoLink(joint_min=np.deg2rad([30, 30]), joint_max=np.deg2rad([150, 150]))
    for theta in (np.deg2rad([90, 90]), np.deg2rad([45, 45]), np.deg2rad([90, 90 + 1e-12])):
        J = arm.jacobian(theta)
        assert np.linalg.matrix_rank(J, tol=1e-9) == 1
        J_u = unified_jacobian(J)
        for lam in (0.75, 1e-3):
            for xdot_raw in ([1e6, -1e6], [0.0, 1e9], [-3.0, 3.0]):
                xdot = position_task_velocity(np.asarray(xdot_raw), np.zeros(2), 5.0, 3.0)
                J_T = configuration_jacobian(2, 2)
                qdot_T = sat(np.array([1e3, -1e3]), 10.0)
                W, W_T, W_A = 2 * np.eye(2), 50 * np.eye(2), np.eye(4)
                qdot = weighted_step(J_u, xdot, W, W_A, lam, J_T, W_T, qdot_T)
                assert np.all(np.isfinite(qdot))
                phi0 = xdot @ W @ xdot + qdot_T @ W_T @ qdot_T
                assert np.sqrt(qdot @ W_A @ qdot) <= np.sqrt(phi0) / lam + 1e-9
                # And in practice far smaller: bounded by the saturations, not by 1/λ.
                assert np.max(np.abs(qdot)) <= 3.0 * np.sqrt(2) + 10.0


def test_sat_and_task_velocity():
    np.testing.assert_array_equal(sat(np.array([5.0, -5.0, 1.0]), 3.0), [3.0, -3.0, 1.0])
    np.testing.assert_array_equal(position_task_velocity([-11.5, 6.0], [-0.5, 4.0], 5.0, 3.0), [-3.0, 3.0])
    with pytest.raises(ValueError, match="beta"):
        sat(np.ones(2), -1.0)
    with pytest.raises(ValueError, match="k_x"):
        position_task_velocity([0, 0], [1, 1], 0.0, 3.0)


def test_buffer_weight_is_smooth_and_bounded():
    w = [buffer_weight(d, 0.2, 5000.0) for d in np.linspace(-0.1, 0.3, 4001)]
    assert max(w) == 5000.0 and min(w) == 0.0
    assert np.max(np.abs(np.diff(w))) < 5000.0 * np.pi / 2 / 0.2 * 1e-4 * 1.01  # |w'| ≤ π w_max/(2 width)
    assert buffer_weight(0.0, 0.2, 5000.0) == 5000.0 and buffer_weight(0.2, 0.2, 5000.0) == 0.0
    np.testing.assert_allclose(buffer_weight(0.1, 0.2, 5000.0), 2500.0)
    with pytest.raises(ValueError, match="width"):
        buffer_weight(0.1, 0.0, 1.0)


def test_one_sided_joint_limit():
    """A joint in its upper buffer is braked when moving up, free when moving down."""
    arm = PlanarTwoLink(joint_min=np.deg2rad([30, 30]), joint_max=np.deg2rad([150, 150]))
    theta = np.deg2rad([146.0, 90.0])
    cons = joint_limit_constraints(theta, arm.joint_min, arm.joint_max, 2, np.deg2rad(10), 5000.0, 5.0, 1.0)
    assert [c.name for c in cons] == ["joint_limit:q1_max"]
    J_u = unified_jacobian(arm.jacobian(theta))
    col = J_u[:, 2]
    for sign, expect_active in ((+1.0, True), (-1.0, False)):
        xdot = sign * col / np.linalg.norm(col)  # pure joint-1 direction of the end-effector
        free = weighted_step(J_u, xdot, np.eye(2), np.eye(4), 0.75)
        qdot, active = resolve_step(J_u, xdot, np.eye(2), np.eye(4), 0.75, cons)
        assert bool(active) == expect_active
        if expect_active:
            assert 0 < qdot[2] < 0.1 * free[2]
        else:
            np.testing.assert_array_equal(qdot, free)
        assert all(c.row @ qdot >= c.target - 1e-3 * abs(free[2]) for c in cons if c in active)


def test_limit_rates_scales_uniformly():
    q, s = limit_rates(np.array([6.0, -1.0, 0.5]), np.array([3.0, 3.0, 10.0]))
    np.testing.assert_allclose(q, [3.0, -0.5, 0.25])
    assert s == 0.5
    with pytest.raises(ValueError, match="rate_max"):
        limit_rates(np.ones(2), np.array([1.0, 0.0]))


def test_bad_weights_raise():
    J_u = unified_jacobian(np.eye(2))
    with pytest.raises(ValueError, match="W_A must be positive definite"):
        weighted_step(J_u, np.zeros(2), np.eye(2), np.diag([1.0, 1.0, 0.0, 1.0]), 0.75)
    with pytest.raises(ValueError, match="damping"):
        weighted_step(J_u, np.zeros(2), np.eye(2), np.eye(4), 0.0)
    with pytest.raises(ValueError, match="xdot"):
        weighted_step(J_u, np.zeros(3), np.eye(2), np.eye(4), 0.75)
