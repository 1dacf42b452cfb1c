"""Contract every ArmModel passes: shapes, limits, J against central differences of p."""

import numpy as np
import pytest

from deltaquad.plan.arm import ArmModel, PlanarTwoLink
from deltaquad.plan.weights import MovingMassWeights, unified_mass_matrix


def _planar():
    return PlanarTwoLink(lengths=(3.0, 2.0), joint_min=np.deg2rad([30, 30]),
                         joint_max=np.deg2rad([150, 150]), link_masses=(0.3, 0.2), tip_mass=0.025)


def _delta():
    dq = pytest.importorskip("deltaquad.geometry", reason="compiled core not available")
    from deltaquad.plan.delta_arm import DeltaArm

    return DeltaArm(dq.DeltaGeometry(), mount_B=(0.0, 0.0, -0.03))


ARMS = {"planar_two_link": _planar, "delta": _delta}


def _samples(arm, rng, n=20):
    lo, hi = arm.joint_min, arm.joint_max
    margin = 0.1 * (hi - lo)
    return rng.uniform(lo + margin, hi - margin, size=(n, arm.n_joints))


@pytest.fixture(params=sorted(ARMS))
def arm(request):
    return ARMS[request.param]()


def test_protocol_and_limits(arm):
    assert isinstance(arm, ArmModel)
    assert arm.joint_min.shape == (arm.n_joints,) == arm.joint_max.shape
    assert np.all(arm.joint_min < arm.joint_max)


def test_shapes_and_chain(arm):
    q = _samples(arm, np.random.default_rng(1), 1)[0]
    p, J, chain = arm.position(q), arm.jacobian(q), arm.chain(q)
    assert p.shape == (arm.dim,) and J.shape == (arm.dim, arm.n_joints)
    assert chain.ndim == 2 and chain.shape[1] == arm.dim
    np.testing.assert_allclose(chain[-1], p, atol=1e-12)


def test_jacobian_matches_central_differences(arm):
    rng = np.random.default_rng(7)
    h = 1e-6
    for q in _samples(arm, rng):
        J = arm.jacobian(q)
        fd = np.column_stack([
            (arm.position(q + h * e) - arm.position(q - h * e)) / (2 * h) for e in np.eye(arm.n_joints)
        ])
        np.testing.assert_allclose(J, fd, rtol=0, atol=1e-7 * (1 + np.abs(J).max()))


def test_bad_joint_vector_raises(arm):
    with pytest.raises(ValueError, match="shape"):
        arm.position(np.zeros(arm.n_joints + 1))
    with pytest.raises(ValueError, match="not finite"):
        arm.jacobian(np.full(arm.n_joints, np.nan))


def test_planar_closed_form_and_singularity():
    arm = _planar()
    np.testing.assert_allclose(arm.position(np.deg2rad([90, 90])), [0.0, 5.0], atol=1e-12)
    np.testing.assert_allclose(arm.position(np.deg2rad([120, 60])), [-0.5, 3 * np.sin(np.pi / 3) + np.sqrt(3)],
                               atol=1e-12)
    # det J = l1 l2 sin(θ2 − θ1): zero for the straight arm.
    assert abs(np.linalg.det(arm.jacobian(np.deg2rad([90, 90])))) < 1e-12
    np.testing.assert_allclose(np.linalg.det(arm.jacobian(np.deg2rad([50, 80]))), 6 * np.sin(np.deg2rad(30)))


def test_planar_bad_parameters():
    with pytest.raises(ValueError, match="lengths"):
        PlanarTwoLink(lengths=(3.0, -2.0))
    with pytest.raises(ValueError, match="joint limits"):
        PlanarTwoLink(joint_min=np.deg2rad([30, 160]), joint_max=np.deg2rad([150, 150]))


def test_planar_kinetic_energy_matches_point_masses():
    """½ q̇ᵀ M q̇ equals the kinetic energy summed from finite-difference velocities of the masses."""
    arm, body = _planar(), 1.0
    l1, l2 = arm.lengths
    m1, m2 = arm.link_masses

    def points(q):  # body, rod samples and tip, with their masses and rod inertia handled by sampling
        s, (t1, t2) = q[:2], q[2:]
        u1, u2 = np.array([np.cos(t1), np.sin(t1)]), np.array([np.cos(t2), np.sin(t2)])
        k = 2001
        f = (np.arange(k) + 0.5) / k
        rod1 = s + f[:, None] * l1 * u1
        rod2 = s + l1 * u1 + f[:, None] * l2 * u2
        pts = np.vstack([s[None], rod1, rod2, (s + l1 * u1 + l2 * u2)[None]])
        mass = np.concatenate([[body], np.full(k, m1 / k), np.full(k, m2 / k), [arm.tip_mass]])
        return pts, mass

    rng = np.random.default_rng(3)
    for _ in range(5):
        q = np.concatenate([rng.normal(size=2), rng.uniform(0.7, 2.4, size=2)])
        qd = rng.normal(size=4)
        h = 1e-6
        (pp, mass), (pm, _) = points(q + h * qd), points(q - h * qd)
        vel = (pp - pm) / (2 * h)
        ke_ref = 0.5 * np.sum(mass * np.sum(vel**2, axis=1))
        M = unified_mass_matrix(arm, body, q)
        np.testing.assert_allclose(0.5 * qd @ M @ qd, ke_ref, rtol=1e-5)
        assert np.all(np.linalg.eigvalsh(M) > 0)
        W = MovingMassWeights(arm, body).matrix(q)
        np.testing.assert_allclose(W, np.diag(np.diag(M)))
