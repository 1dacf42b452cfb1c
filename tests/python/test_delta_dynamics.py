"""Delta dynamics through the package (core): against the test-only numpy reference,
statics, momentum balance, power balance, variants, bad input."""
from __future__ import annotations

import pathlib
import sys

import numpy as np
import pytest

import deltaquad as dq

sys.path.insert(0, str(pathlib.Path(__file__).parent))
import dyn_reference as ref  # noqa: E402

G = np.array([0.0, 0.0, -9.81])


@pytest.fixture(scope="module")
def geometry():
    return dq.DeltaGeometry()


@pytest.fixture(scope="module")
def inertia():
    return dq.DeltaInertia()


def _ref_params(g, m):
    geo = dict(R=g.base_radius, r=g.platform_radius, L=g.upper_arm, l=g.lower_arm)
    mi = dict(m1=m.upper_arm_mass, l1c=m.upper_arm_com, I1=m.upper_arm_inertia, m2=m.lower_link_mass,
              I2=m.lower_link_inertia, mp=m.platform_mass, mpl=m.payload_mass, off=np.array(m.payload_offset))
    return geo, mi


def _states(n, seed):
    rng = np.random.default_rng(seed)
    p = np.array([0.01, 0.02, -0.2]) + 0.025 * rng.standard_normal((n, 3))
    return p, 0.5 * rng.standard_normal((n, 3)), 6.0 * rng.standard_normal((n, 3))


@pytest.mark.parametrize("model, fn", [("full", ref.delta_newton_euler), ("lumped", ref.delta_lumped),
                                       ("thesis", ref.delta_thesis)])
def test_core_matches_reference(model, fn):
    g, m = dq.DeltaGeometry(), dq.DeltaInertia(payload_offset=(0.004, -0.002, -0.01))
    geo, mi = _ref_params(g, m)
    p, v, a = _states(40, 3)
    grav = np.array([0.6, -0.9, -9.74])
    r = dq.delta.base_reaction(g, m, p, v, a, gravity_D=grav, model=model)
    want = ref.batch(fn, geo, mi, p, v, a, grav)
    for key in ("force_D", "torque_D", "tau"):
        got = getattr(r, key)
        assert got.shape == (40, 3)
        np.testing.assert_allclose(got, want[key], rtol=0, atol=1e-12 * np.abs(want[key]).max())


def test_newton_euler_equals_momentum_balance_and_couples_matter():
    """Joint-force route == weight minus momentum rate; without the parallelogram couples
    the torque is wrong by ~10-20 % on these states."""
    g, m = dq.DeltaGeometry(), dq.DeltaInertia()
    geo, mi = _ref_params(g, m)
    p, v, a = _states(30, 11)
    r = dq.delta.base_reaction(g, m, p, v, a, gravity_D=G)
    mom = ref.batch(ref.delta_momentum_wrench, geo, mi, p, v, a, G)
    np.testing.assert_allclose(r.force_D, mom["force_D"], atol=1e-13)
    np.testing.assert_allclose(r.torque_D, mom["torque_D"], atol=1e-14)
    nc = [ref.delta_newton_euler(geo, mi, p[k], v[k], a[k], G, couples=False)["torque_D"] for k in range(30)]
    err = np.linalg.norm(np.array(nc) - mom["torque_D"]) / np.linalg.norm(mom["torque_D"])
    assert err > 0.05


def test_static_torques_are_jacobian_transpose(geometry, inertia):
    """At rest: tau = J^T F (weight of platform, payload, half links) + the arms' own weight."""
    g, m = geometry, inertia
    p = np.array([[0.0, 0.08, -0.18], [0.0, 0.0, -0.18], [0.03, -0.04, -0.24]])
    grav = np.array([1.1, 0.4, -9.7])
    z = np.zeros_like(p)
    th = dq.delta.inverse_kinematics(g, p)
    J = dq.delta.jacobian(g, th)
    M = m.platform_mass + m.payload_mass + 1.5 * m.lower_link_mass
    want = np.einsum("nji,j->ni", J, -M * grav)
    for i, phi in enumerate(dq.delta.ARM_AZIMUTH):
        r_hat = np.array([np.cos(phi), np.sin(phi), 0.0])
        e1 = g.upper_arm * (-np.sin(th[:, i])[:, None] * r_hat - np.cos(th[:, i])[:, None] * [0, 0, 1])
        want[:, i] -= (m.upper_arm_mass * m.upper_arm_com / g.upper_arm + m.lower_link_mass / 2) * (e1 @ grav)
    for model in dq.delta.MODELS:
        tau = dq.delta.actuator_torques(g, m, p, z, z, gravity_D=grav, model=model)
        np.testing.assert_allclose(tau, want, rtol=0, atol=1e-9)


def test_power_balance(geometry, inertia):
    g, m = geometry, inertia
    geo, mi = _ref_params(g, m)

    def traj(t):
        w = 2 * np.pi * 2
        p = np.array([0.04 * np.sin(w * t), 0.04 * np.sin(2 * w * t + 0.3), -0.19 + 0.03 * np.sin(3 * w * t)])
        v = np.array([0.04 * w * np.cos(w * t), 0.08 * w * np.cos(2 * w * t + 0.3), 0.09 * w * np.cos(3 * w * t)])
        a = np.array([-0.04 * w**2 * np.sin(w * t), -0.16 * w**2 * np.sin(2 * w * t + 0.3),
                      -0.27 * w**2 * np.sin(3 * w * t)])
        return p, v, a

    def energy(t):
        p, v, a = traj(t)
        th, thd, _ = ref.joint_motion(geo, p, v, a)
        M = mi["mp"] + mi["mpl"]
        E = 0.5 * M * v @ v - M * G @ p
        for i in range(3):
            El, e1, _ = ref.elbow_terms(geo, i, th[i])
            B = geo["R"] * ref.radial(i)
            E += 0.5 * mi["I1"] * thd[i] ** 2 - mi["m1"] * G @ (B + mi["l1c"] / geo["L"] * (El - B))
            P = p + geo["r"] * ref.radial(i)
            s, sd = P - El, v - e1 * thd[i]
            w = np.cross(s, sd) / geo["l"] ** 2
            vc = 0.5 * (v + e1 * thd[i])
            E += 0.5 * mi["m2"] * vc @ vc + 0.5 * mi["I2"] * w @ w - mi["m2"] * G @ (0.5 * (El + P))
        return E

    for t in (0.02, 0.11, 0.23):
        p, v, a = traj(t)
        tau = dq.delta.actuator_torques(g, m, p, v, a)
        _, thd, _ = dq.delta.joint_motion(g, p, v, a)
        h = 1e-5
        dE = (energy(t + h) - energy(t - h)) / (2 * h)
        assert tau @ thd == pytest.approx(dE, rel=1e-6)


def test_thesis_variant_projects_actuator_torques(geometry, inertia):
    p, v, a = _states(10, 5)
    r = dq.delta.base_reaction(geometry, inertia, p, v, a, model="thesis")
    u = np.array([[-np.sin(f), np.cos(f), 0.0] for f in dq.delta.ARM_AZIMUTH])
    np.testing.assert_allclose(r.torque_D, -r.tau @ u, atol=1e-15)
    assert np.all(r.torque_D[:, 2] == 0)


def test_mount_offset_and_body_frame(geometry, inertia):
    p, v, a = _states(5, 8)
    off = np.array([0.01, -0.005, -0.04])
    r = dq.delta.base_reaction(geometry, inertia, p, v, a, mount_offset_B=off)
    np.testing.assert_allclose(r.force_B, r.force_D)
    np.testing.assert_allclose(r.torque_B, r.torque_D + np.cross(off, r.force_D), atol=1e-15)


def test_inertia_cancellation_eq_3_10(geometry, inertia):
    g, m = geometry, inertia
    p = np.array([[0.02, 0.03, -0.21], [0.0, 0.0, -0.18]])
    aW = np.array([[0.5, -1.0, 2.0], [0.0, 3.0, 0.0]])
    c, s = np.cos(0.4), np.sin(0.4)
    R = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    tau = dq.delta.inertia_cancellation(g, m, p, aW, R_WB=R)
    J = dq.delta.jacobian(g, dq.delta.inverse_kinematics(g, p))
    want = np.einsum("nji,nj->ni", J, (m.platform_mass + m.payload_mass) * aW @ R)
    np.testing.assert_allclose(tau, want, atol=1e-14)


def test_bad_input_is_named(geometry, inertia):
    with pytest.raises(ValueError, match=r"DeltaInertia\.upper_arm_mass = -1.0 is invalid: must be > 0"):
        dq.DeltaInertia(upper_arm_mass=-1.0)
    with pytest.raises(ValueError, match=r"upper_arm_inertia = 1e-06 is invalid: must be >= upper_arm_mass"):
        dq.DeltaInertia(upper_arm_inertia=1e-6)
    with pytest.raises(ValueError, match=r"payload_offset .* 3 finite numbers"):
        dq.DeltaInertia(payload_offset=(0, 0))
    with pytest.raises(ValueError, match=r"model = 'exact' is invalid: must be one of"):
        dq.delta.base_reaction(geometry, inertia, [0, 0, -0.2], [0, 0, 0], [0, 0, 0], model="exact")
    with pytest.raises(dq.UnreachableError, match=r"point \[0, 0, -0.5\] is not reachable"):
        dq.delta.actuator_torques(geometry, inertia, [0, 0, -0.5], [0, 0, 0], [0, 0, 0])
    tau = dq.delta.actuator_torques(geometry, inertia, [[0, 0, -0.5], [0, 0, -0.2]], np.zeros((2, 3)),
                                    np.zeros((2, 3)), strict=False)
    assert np.isnan(tau[0]).all() and np.isfinite(tau[1]).all()
    with pytest.raises(ValueError, match=r"gravity_D must have 3 or 6 elements"):
        dq.delta.actuator_torques(geometry, inertia, np.zeros((2, 3)) + [0, 0, -0.2], np.zeros((2, 3)),
                                  np.zeros((2, 3)), gravity_D=np.zeros((3, 3)))


def test_parameters_carry_units_and_sources():
    from deltaquad.params import describe
    for obj in (dq.DeltaInertia(), dq.SerialArm()):
        for row in describe(obj):
            assert row["unit"] and row["source"], row


def test_ctf_step_is_the_checked_wrench_and_refuses_bad_parameters():
    """The CTF step (its parameters not checked again per step) gives the checked arm
    reaction's torque at its predicted joint state; the binding refuses parameters that
    ctf_validate rejects, by name, and the checked reaction says invalid_input."""
    from deltaquad import _core

    p = _core.reference_flight_controller_params().ctf
    s = _core.CtfState()
    i = _core.CtfInput()
    i.theta_cmd = np.array([0.3, 0.5, 0.2])
    i.gravity_B = np.array([0.4, -0.2, -9.8])
    i.accel_B = np.zeros(3)
    for _ in range(20):
        o = _core.ctf_update(p, s, i, 0.002)
        assert o.status == _core.Status.ok
        st, T = _core.ctf_arm_reaction(p, o.theta, o.theta_dot, o.theta_ddot, i.gravity_B)
        assert st == _core.Status.ok
        np.testing.assert_array_equal(T, o.torque_arm_B)
    m = p.inertia
    m.platform_mass = -1.0
    p.inertia = m
    with pytest.raises(ValueError, match=r"CtfParams\.inertia"):
        _core.ctf_update(p, s, i, 0.002)
    st, T = _core.ctf_arm_reaction(p, o.theta, o.theta_dot, o.theta_ddot, i.gravity_B)
    assert st == _core.Status.invalid_input
