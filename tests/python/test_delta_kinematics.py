"""Delta kinematics through the Python API: properties, cross-checks against an
independent reference written here, error behaviour."""

import math

import numpy as np
import pytest

import deltaquad as dq
from deltaquad import delta

PHI = np.array(delta.ARM_AZIMUTH)


def rz(phi):
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def ref_elbows(g, theta):
    """Elbow positions straight from the definition in docs/conventions.md."""
    return np.array([rz(PHI[i]) @ [g.base_radius + g.upper_arm * math.cos(theta[i]), 0.0,
                                   -g.upper_arm * math.sin(theta[i])] for i in range(3)])


def ref_joints(g, p):
    return np.array([p + rz(PHI[i]) @ [g.platform_radius, 0.0, 0.0] for i in range(3)])


def ref_ik(g, p):
    """Independent IK: E cos + F sin + G = 0 solved with atan2/acos (not the core's half-angle form),
    knee-out root picked as the one where the residual decreases with theta."""
    th = np.empty(3)
    for i in range(3):
        q = rz(-PHI[i]) @ p
        u = q[0] + g.platform_radius - g.base_radius
        E, F = -2 * u * g.upper_arm, 2 * q[2] * g.upper_arm
        G = u * u + q[1] ** 2 + q[2] ** 2 + g.upper_arm**2 - g.lower_arm**2
        rho, alpha = math.hypot(E, F), math.atan2(F, E)
        cands = [alpha + math.acos(-G / rho), alpha - math.acos(-G / rho)]
        slope = [-E * math.sin(t) + F * math.cos(t) for t in cands]
        t = cands[int(np.argmin(slope))]
        th[i] = math.atan2(math.sin(t), math.cos(t))
    return th


def test_forward_inverse_round_trip(geom, reachable_points):
    theta = delta.inverse_kinematics(geom, reachable_points)
    p = delta.forward_kinematics(geom, theta)
    assert np.abs(p - reachable_points).max() < 1e-12
    theta2 = delta.inverse_kinematics(geom, p)
    assert np.abs(theta2 - theta).max() < 1e-10


def test_loop_closure(geom, reachable_points):
    theta = delta.inverse_kinematics(geom, reachable_points)
    worst = 0.0
    for p, th in zip(reachable_points[:2000], theta[:2000]):
        d = np.linalg.norm(ref_joints(geom, p) - ref_elbows(geom, th), axis=1)
        worst = max(worst, np.abs(d - geom.lower_arm).max())
    assert worst < 1e-12


def test_ik_matches_independent_reference(geom, reachable_points):
    theta = delta.inverse_kinematics(geom, reachable_points[:1000])
    ref = np.array([ref_ik(geom, p) for p in reachable_points[:1000]])
    assert np.abs(theta - ref).max() < 1e-9


def test_jacobian_against_central_differences(geom, reachable_points):
    theta = delta.inverse_kinematics(geom, reachable_points[:2000])
    J = delta.jacobian(geom, theta)
    h = 1e-6
    Jfd = np.empty_like(J)
    for k in range(3):
        dt = np.zeros(3)
        dt[k] = h
        Jfd[:, :, k] = (delta.forward_kinematics(geom, theta + dt, check_limits=False)
                        - delta.forward_kinematics(geom, theta - dt, check_limits=False)) / (2 * h)
    rel = np.linalg.norm(J - Jfd, axis=(1, 2)) / np.linalg.norm(J, axis=(1, 2))
    assert rel.max() < 1e-6
    Jinv = delta.inverse_jacobian(geom, theta)
    assert np.abs(Jinv @ J - np.eye(3)).max() < 1e-9


def test_joint_motion_matches_jacobian(geom, reachable_points):
    rng = np.random.default_rng(7)
    p = reachable_points[:500]
    v = rng.normal(size=p.shape) * 0.3
    a = rng.normal(size=p.shape) * 3.0
    th, td, tdd = delta.joint_motion(geom, p, v, a)
    # the batch IK may use SLEEF's vectorised atan (1 ulp), joint_motion std::atan
    assert np.abs(th - delta.inverse_kinematics(geom, p)).max() < 1e-15
    Jinv = delta.inverse_jacobian(geom, th)
    assert np.abs(td - np.einsum("nij,nj->ni", Jinv, v)).max() < 1e-9
    # pddot = J thetaddot + Jdot thetadot: check by differencing J along thetadot
    h = 1e-6
    J = delta.jacobian(geom, th)
    Jdot = (delta.jacobian(geom, th + h * td) - delta.jacobian(geom, th - h * td)) / (2 * h)
    a_back = np.einsum("nij,nj->ni", J, tdd) + np.einsum("nij,nj->ni", Jdot, td)
    assert np.abs(a_back - a).max() / np.abs(a).max() < 1e-6


def test_scalar_and_batch_agree(geom, reachable_points):
    batch = delta.inverse_kinematics(geom, reachable_points[:50])
    for p, th in zip(reachable_points[:50], batch):
        single = delta.inverse_kinematics(geom, p)
        assert single.shape == (3,)
        assert np.array_equal(single, th)
    J = delta.jacobian(geom, batch)
    assert J.shape == (50, 3, 3)
    assert delta.jacobian(geom, batch[0]).shape == (3, 3)
    assert delta.inverse_kinematics(geom, reachable_points[:12].reshape(3, 4, 3)).shape == (3, 4, 3)


def test_thesis_move_is_reachable(geom):
    path = np.linspace([0.0, 0.08, -0.18], [0.0, 0.0, -0.18], 200)
    theta = delta.inverse_kinematics(geom, path)
    assert np.all(theta >= geom.theta_min) and np.all(theta <= geom.theta_max)
    assert np.degrees(np.abs(delta.passive_angles(geom, path))).max() < 81


def test_unreachable_raises_naming_point(geom):
    with pytest.raises(dq.UnreachableError, match=r"\[0, 0, -0\.5\].*reach") as e:
        delta.inverse_kinematics(geom, [0.0, 0.0, -0.5])
    assert isinstance(e.value, ValueError)
    assert e.value.reason == "unreachable"
    with pytest.raises(dq.UnreachableError, match=r"joint 1 angle -30\.8\d deg outside \[-30\.00, 100\.00\]"):
        delta.inverse_kinematics(geom, [0.0, 0.0, -0.10])
    pts = np.array([[0.0, 0.0, -0.18], [0.0, 0.0, -0.5], [0.0, 0.0, -0.19]])
    with pytest.raises(dq.UnreachableError, match=r"row 1 of 3; 1 failed") as e:
        delta.inverse_kinematics(geom, pts)
    assert e.value.index == 1
    th = delta.inverse_kinematics(geom, pts, strict=False)
    assert np.isnan(th[1]).all() and np.isfinite(th[[0, 2]]).all()


def test_passive_limit_enforced():
    # Tight passive travel: a point swinging the links sideways fails on it.
    g = dq.DeltaGeometry(passive_max=math.radians(21))  # the thesis' spherical joints
    p = np.array([0.09, 0.0, -0.2])
    beta = np.degrees(np.abs(delta.passive_angles(g, p))).max()
    assert beta > 21
    assert delta.reachability(g, p) == 4  # passive_limit
    with pytest.raises(dq.UnreachableError, match=r"passive joint \d swing .* beyond \+-21\.00 deg"):
        delta.inverse_kinematics(g, p)
    assert delta.reachability(dq.DeltaGeometry(), p) == 0


def _boundary_along_rays(g, centre, dirs, tol=1e-13):
    """Bisect along each ray for the last reachable scale (workspace with limits)."""
    lo = np.zeros(len(dirs))
    hi = np.full(len(dirs), 0.4)
    while (hi - lo).max() > tol:
        mid = 0.5 * (lo + hi)
        ok = delta.reachability(g, centre + dirs * mid[:, None]) == 0
        lo = np.where(ok, mid, lo)
        hi = np.where(ok, hi, mid)
    return lo, hi


def test_boundary_points_are_finite_or_raise(geom):
    """On the workspace envelope: the last reachable point is finite and round-trips,
    the first point past it raises (strict) or is NaN (strict=False)."""
    rng = np.random.default_rng(3)
    d = rng.normal(size=(500, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    centre = np.array([0.0, 0.0, -0.2])
    lo, hi = _boundary_along_rays(geom, centre, d)
    inside = centre + d * lo[:, None]
    outside = centre + d * hi[:, None]
    th = delta.inverse_kinematics(geom, inside)
    assert np.isfinite(th).all()
    assert np.abs(delta.forward_kinematics(geom, th) - inside).max() < 1e-9
    th_out = delta.inverse_kinematics(geom, outside, strict=False)
    assert np.isnan(th_out).all()
    for p in outside[:20]:
        with pytest.raises(dq.UnreachableError):
            delta.inverse_kinematics(geom, p)


def test_singular_configurations_flagged(geom):
    # Inverse singularity: push outward until an arm is stretched (no limits):
    # J_q,i -> 0. Singularity measure stays finite; the inverse Jacobian either
    # stays finite or raises SingularError, never returns NaN silently.
    rng = np.random.default_rng(11)
    d = rng.normal(size=(200, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    centre = np.array([0.0, 0.0, -0.2])
    lo = np.zeros(len(d))
    hi = np.full(len(d), 0.5)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        ok = ~np.isnan(delta.inverse_kinematics(geom, centre + d * mid[:, None], strict=False,
                                                check_limits=False)).any(axis=1)
        lo = np.where(ok, mid, lo)
        hi = np.where(ok, hi, mid)
    p_edge = centre + d * lo[:, None]
    th = delta.inverse_kinematics(geom, p_edge, check_limits=False)
    assert np.isfinite(th).all()
    m = delta.singularity(geom, th)
    ok = np.isfinite(m).all(axis=1)  # NaN only where FK picks the other assembly mode's... none expected
    assert ok.mean() > 0.5
    assert np.median(m[ok, 2]) < 1e-5  # an arm is (nearly) stretched or folded there
    for t in th[:50]:
        try:
            Jinv = delta.inverse_jacobian(geom, t)
            assert np.isfinite(Jinv).all()
        except dq.SingularError:
            pass
    # Direct singularity: all sphere centres coincide.
    tc = math.acos(-(geom.base_radius - geom.platform_radius) / geom.upper_arm)
    with pytest.raises(dq.UnreachableError, match="singular"):
        delta.forward_kinematics(geom, [tc, tc, tc], check_limits=False)
    assert np.isnan(delta.forward_kinematics(geom, [tc, tc, tc], strict=False, check_limits=False)).all()
    # Near it: finite J or SingularError.
    for eps in (1e-2, 1e-4, 1e-6):
        th = np.full(3, tc - eps)
        try:
            J = delta.jacobian(geom, th)
            assert np.isfinite(J).all()
        except (dq.SingularError, dq.UnreachableError):
            pass


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        ({"upper_arm": -0.1}, r"DeltaGeometry\.upper_arm = -0\.1 is invalid: must be > 0"),
        ({"lower_arm": float("nan")}, r"DeltaGeometry\.lower_arm = nan is invalid: must be finite"),
        ({"base_radius": 0.0}, r"DeltaGeometry\.base_radius = 0\.0 is invalid: must be > 0"),
        ({"theta_min": 1.0, "theta_max": 0.5}, r"theta_max = 0\.5 is invalid: must be > theta_min"),
        ({"passive_max": 2.0}, r"passive_max = 2\.0 is invalid: must be <= pi/2"),
        ({"base_radius": 0.6}, r"lower_arm = 0\.2 is invalid: must be > .*cannot close"),
        ({"upper_arm": "x"}, r"upper_arm = 'x' is invalid: must be a real number"),
    ],
)
def test_bad_geometry_names_field(kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        dq.DeltaGeometry(**kwargs)


def test_bad_shapes_rejected(geom):
    with pytest.raises(ValueError, match=r"p must have shape \(3,\) or \(N, 3\), got \(4,\)"):
        delta.inverse_kinematics(geom, [0.0, 0.0, -0.18, 1.0])
    with pytest.raises(ValueError, match=r"theta must have shape"):
        delta.forward_kinematics(geom, np.zeros((5, 2)))


def test_geometry_parameters_documented():
    from deltaquad.params import describe

    rows = describe(dq.DeltaGeometry())
    assert {r["name"] for r in rows} >= {"base_radius", "platform_radius", "upper_arm", "lower_arm"}
    for r in rows:
        assert r["unit"] and r["source"], r
