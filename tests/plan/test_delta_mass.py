"""Kinetic-energy terms of the Delta (eq. 5.9 weights, from the core's dynamics) against sampled part masses."""

import numpy as np
import pytest

pytest.importorskip("deltaquad.geometry", reason="compiled core not available")

import deltaquad as dq  # noqa: E402
from deltaquad.plan.delta_arm import DeltaArm  # noqa: E402
from deltaquad.plan.weights import MovingMassWeights, unified_mass_matrix  # noqa: E402

PHI = np.deg2rad([-90.0, 30.0, 150.0])


def _points(g, m, body, q, k=801):
    """Test-only reference: point masses of body, upper arms (two points matching m1, l1c, I1),
    rods sampled uniformly (I2 = m l^2/12), platform + payload; elbows from docs/conventions.md."""
    s, th = q[:3], q[3:]
    p = s + dq.delta.forward_kinematics(g, th, check_limits=False)
    # two masses at radii r_a, r_b with sum m1, first moment m1 l1c, second moment I1
    mean, var = m.upper_arm_com, m.upper_arm_inertia / m.upper_arm_mass - m.upper_arm_com**2
    radii = (mean - np.sqrt(var), mean + np.sqrt(var))
    pts, mass = [s, p], [body, m.platform_mass + m.payload_mass]
    f = (np.arange(k) + 0.5) / k
    for i, phi in enumerate(PHI):
        c, sn = np.cos(phi), np.sin(phi)
        u = np.array([c * np.cos(th[i]), sn * np.cos(th[i]), -np.sin(th[i])])
        hinge = s + g.base_radius * np.array([c, sn, 0.0])
        for r in radii:
            pts.append(hinge + r * u)
            mass.append(m.upper_arm_mass / 2)
        elbow = hinge + g.upper_arm * u
        joint = p + g.platform_radius * np.array([c, sn, 0.0])
        pts.extend(elbow + f[:, None] * (joint - elbow))
        mass.extend(np.full(k, m.lower_link_mass / k))
    return np.array(pts), np.array(mass)


def test_kinetic_energy_matches_sampled_parts():
    g, m, body = dq.DeltaGeometry(), dq.DeltaInertia(payload_mass=0.025), 1.0
    arm = DeltaArm(g, (0.0, 0.0, -0.04), m)
    rng = np.random.default_rng(5)
    h = 1e-6
    for _ in range(5):
        p = np.array([*rng.uniform(-0.06, 0.06, 2), rng.uniform(-0.22, -0.15)])
        q = np.concatenate([rng.normal(size=3), dq.delta.inverse_kinematics(g, p)])
        qd = rng.normal(size=6)
        (pp, mass), (pm, _) = _points(g, m, body, q + h * qd), _points(g, m, body, q - h * qd)
        ke_ref = 0.5 * np.sum(mass * np.sum(((pp - pm) / (2 * h)) ** 2, axis=1))
        M = unified_mass_matrix(arm, body, q)
        np.testing.assert_allclose(0.5 * qd @ M @ qd, ke_ref, rtol=2e-6)
        assert np.all(np.linalg.eigvalsh(M) > 0)


def test_weights_from_real_masses():
    """Body entries = airframe + moving arm mass; joint entries = diag of the arm's metric."""
    quad, m = dq.QuadParams(), dq.DeltaInertia()
    arm = DeltaArm(dq.DeltaGeometry(), quad.delta_mount_B, m)
    th = dq.delta.inverse_kinematics(arm.geometry, [0.0, 0.0, -0.18])
    W = MovingMassWeights(arm, quad.mass).matrix(np.concatenate([np.zeros(3), th]))
    np.testing.assert_allclose(np.diag(W)[:3], quad.mass + m.moving_mass)
    assert m.moving_mass == pytest.approx(3 * 0.025 + 0.055)
    # the arm's metric: platform + payload through J, plus I1 and the rods (>= (m_p + m_e) |J_i|^2 + I1)
    J = arm.jacobian(th)
    floor = (m.platform_mass + m.payload_mass) * np.sum(J**2, axis=0) + m.upper_arm_inertia
    assert np.all(np.diag(W)[3:] > floor) and np.all(np.diag(W)[3:] < 2 * floor)


def test_bad_masses_raise():
    with pytest.raises(ValueError, match="DeltaInertia"):
        DeltaArm(dq.DeltaGeometry(), masses=object())
    with pytest.raises(ValueError, match="no masses"):
        DeltaArm(dq.DeltaGeometry()).mass_terms(np.zeros(3))
