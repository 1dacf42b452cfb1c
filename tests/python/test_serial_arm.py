"""Serial 3-DoF arm (thesis 6.1.4 comparison) through the package (core)."""
from __future__ import annotations

import pathlib
import sys

import numpy as np
import pytest

import deltaquad as dq

sys.path.insert(0, str(pathlib.Path(__file__).parent))
import dyn_reference as ref  # noqa: E402


def _ref(s):
    return dict(d1=s.shoulder_drop, a2=s.upper_link, a3=s.fore_link, mass=s.link_mass,
                com=[np.array(c) for c in s.link_com], inertia=[np.array(i) for i in s.link_inertia],
                mpl=s.payload_mass)


def test_reference_arm_has_the_delta_actuators_and_reach():
    s, m = dq.SerialArm(), dq.DeltaInertia()
    assert s.reach == pytest.approx(0.29)
    # shoulder servo on link 1, elbow servo on link 2: each link carries >= one RX-24F
    assert s.link_mass[0] >= m.actuator_mass and s.link_mass[1] >= m.actuator_mass
    assert s == dq.SerialArm.reference()


def test_ik_fk_round_trip():
    s = dq.SerialArm()
    rng = np.random.default_rng(2)
    p = np.array([0.0, 0.05, -0.2]) + 0.025 * rng.standard_normal((200, 3))
    q = dq.serial.inverse_kinematics(s, p)
    np.testing.assert_allclose(dq.serial.forward_kinematics(s, q), p, atol=1e-13)
    assert np.all(q[:, 2] >= 0)
    with pytest.raises(dq.UnreachableError, match="unreachable"):
        dq.serial.inverse_kinematics(s, [0, 0, -0.4])


def test_rnea_matches_momentum_reference():
    s = dq.SerialArm(link_com=((0.0, 0.002, -0.03), (0.11, 0.003, -0.002), (0.09, -0.002, 0.001)))
    rs = _ref(s)
    rng = np.random.default_rng(4)
    q = rng.uniform([-3, 0.2, 0.3], [3, 1.4, 2.2], (25, 3))
    qd, qdd = 3 * rng.standard_normal((25, 3)), 30 * rng.standard_normal((25, 3))
    grav = np.array([0.5, 0.8, -9.7])
    tau, f, t = dq.serial.inverse_dynamics(s, q, qd, qdd, gravity_D=grav)
    for k in range(25):
        r = ref.serial_momentum(rs, q[k], qd[k], qdd[k], grav)
        np.testing.assert_allclose(tau[k], r["tau"], atol=1e-12)
        np.testing.assert_allclose(f[k], r["force_D"], atol=1e-12)
        np.testing.assert_allclose(t[k], r["torque_D"], atol=1e-12)


def test_static_torques_are_jacobian_transpose_plus_link_weights():
    """At rest the torques hold the weights: tau = sum over masses J_c^T (-m g)."""
    s = dq.SerialArm()
    q = np.array([[0.3, 0.7, 1.2]])
    grav = np.array([0.0, 0.0, -9.81])
    tau, f, _ = dq.serial.inverse_dynamics(s, q, np.zeros((1, 3)), np.zeros((1, 3)), gravity_D=grav)
    J = dq.serial.jacobian(s, q)[0]
    want = J.T @ (-s.payload_mass * grav)
    rs = _ref(s)
    h = 1e-6
    for k in range(3):  # link CoMs: finite-difference Jacobians of their positions
        def com(qq, k=k):
            frames, _, _ = ref.serial_frames(rs, qq)
            R, o = frames[k]
            return o + R @ rs["com"][k]
        Jc = np.column_stack([(com(q[0] + h * e) - com(q[0] - h * e)) / (2 * h) for e in np.eye(3)])
        want += Jc.T @ (-s.link_mass[k] * grav)
    np.testing.assert_allclose(tau[0], want, atol=1e-9)
    assert f[0] == pytest.approx([0, 0, -9.81 * (sum(s.link_mass) + s.payload_mass)], abs=1e-12)


def test_base_reaction_through_the_yaw_axis():
    """The thesis move ends on the yaw axis, in the arm's plane: well defined there."""
    s = dq.SerialArm()
    p = np.array([[0.0, 0.01, -0.18], [0.0, 0.0, -0.18]])
    v = np.array([[0.0, -0.2, 0.0], [0.0, -0.1, 0.0]])
    a = np.array([[0.0, 1.0, 0.0], [0.0, 2.0, 0.0]])
    r = dq.serial.base_reaction(s, p, v, a, yaw_hint=np.pi / 2, mount_offset_B=(0, 0, -0.04))
    assert np.isfinite(r.torque_D).all() and np.isfinite(r.force_B).all()
    with pytest.raises(dq.SingularError):
        dq.serial.base_reaction(s, [0.0, 0.0, -0.18], [0.0, 0.1, 0.0], [0, 0, 0])  # out of the plane


def test_bad_serial_parameters_are_named():
    with pytest.raises(ValueError, match=r"SerialArm\.upper_link = 0.0 is invalid: must be > 0"):
        dq.SerialArm(upper_link=0.0)
    with pytest.raises(ValueError, match=r"link_inertia .* triangle inequality"):
        dq.SerialArm(link_inertia=((1e-5, 1e-5, 1e-3), (1e-5, 1e-4, 1e-4), (1e-6, 7e-5, 7e-5)))
