"""Passive-joint limits of the Delta adapter (LimitModel): margins, gradients, rows, planning."""

import dataclasses

import numpy as np
import pytest

pytest.importorskip("deltaquad.geometry", reason="compiled core not available")

import deltaquad as dq  # noqa: E402
from deltaquad.plan import JointLimitPotential, Mission, plan  # noqa: E402
from deltaquad.plan.arm import LimitModel  # noqa: E402
from deltaquad.plan.constraints import buffer_weight, margin_constraints  # noqa: E402
from deltaquad.plan.delta_arm import DeltaArm  # noqa: E402
from deltaquad.plan.pick_scenario import load_pick  # noqa: E402
from deltaquad.plan.weights import MovingMassWeights  # noqa: E402

PHI = np.deg2rad([-90.0, 30.0, 150.0])


def _reference_passive(g, theta):
    """Test-only reference from docs/conventions.md: the angle between lower link i and the plane of its
    upper arm (normal to the hinge axis a_i = Rz(phi_i) e_y), |beta_i| = asin(|s_i . a_i| / l)."""
    p = dq.delta.forward_kinematics(g, theta, check_limits=False)
    out = []
    for i, phi in enumerate(PHI):
        c, s = np.cos(phi), np.sin(phi)
        elbow = np.array([c * (g.base_radius + g.upper_arm * np.cos(theta[i])),
                          s * (g.base_radius + g.upper_arm * np.cos(theta[i])),
                          -g.upper_arm * np.sin(theta[i])])
        link = p + g.platform_radius * np.array([c, s, 0.0]) - elbow
        out.append(np.arcsin(abs(link @ np.array([-s, c, 0.0])) / g.lower_arm))
    return np.array(out)


def _lateral_thetas(g, rng, n):
    """Joint vectors of platform points far to the side (large swings), via the core's IK."""
    ang = rng.uniform(0, 2 * np.pi, n)
    r = rng.uniform(0.06, 0.10, n)
    p = np.column_stack([r * np.cos(ang), r * np.sin(ang), rng.uniform(-0.22, -0.14, n)])
    th = dq.delta.inverse_kinematics(g, p, strict=False, check_limits=False)
    return th[np.all(np.isfinite(th), axis=1)]


def test_margins_match_reference_and_gradients_match_finite_differences():
    g = dq.DeltaGeometry()
    arm = DeltaArm(g, (0.0, 0.0, -0.04))
    assert isinstance(arm, LimitModel)
    rng = np.random.default_rng(11)
    thetas = _lateral_thetas(g, rng, 12)
    assert len(thetas) >= 8
    for th in thetas:
        lm = arm.limit_margins(th, buffer=np.pi)          # every row carries a gradient
        ref = g.passive_max - _reference_passive(g, th)
        np.testing.assert_allclose(lm.margin, ref, atol=1e-9)
        assert np.degrees(g.passive_max - lm.margin).max() > 10.0   # swings worth checking
        h = 1e-5
        fd = np.column_stack([(g.passive_max - _reference_passive(g, th + h * e)
                               - (g.passive_max - _reference_passive(g, th - h * e))) / (2 * h)
                              for e in np.eye(3)])
        np.testing.assert_allclose(lm.gradient, fd, atol=1e-6)


def test_gradient_only_inside_buffer_and_rows():
    g = dq.DeltaGeometry()
    arm = DeltaArm(g)
    th = dq.delta.inverse_kinematics(g, [0.0, 0.0, -0.18])
    assert np.all(np.isnan(arm.limit_margins(th, buffer=0.1).gradient))   # far from the limits
    th = _lateral_thetas(g, np.random.default_rng(2), 1)[0]
    lm = arm.limit_margins(th, buffer=np.pi)
    k = int(np.argmin(lm.margin))
    buffer = 0.5 * (np.sort(lm.margin)[0] + np.sort(lm.margin)[1])   # only the smallest is inside
    rows = margin_constraints(lm, 3, buffer, 5000.0, 5.0, 1.0)
    assert [r.name for r in rows] == [f"limit:passive{k + 1}"]
    np.testing.assert_array_equal(rows[0].row[:3], 0.0)
    np.testing.assert_allclose(rows[0].row[3:], lm.gradient[k])
    assert rows[0].target == 0.0
    np.testing.assert_allclose(rows[0].weight, buffer_weight(lm.margin[k], buffer, 5000.0))
    with pytest.raises(ValueError, match="buffer"):
        margin_constraints(lm, 3, 0.0, 5000.0, 5.0, 1.0)


def test_arm_limits_need_a_limit_model():
    sc = load_pick()
    from deltaquad.plan import PlanarTwoLink, PositionTask, ConstantWeights

    with pytest.raises(ValueError, match="limit_margins"):
        Mission(arm=PlanarTwoLink(), body_start=[0, 0], joints_start=[1.0, 1.0],
                position=PositionTask(goal=[1, 1]), actuation=ConstantWeights(np.ones(4)),
                arm_limits=JointLimitPotential())
    assert sc.mission.arm_limits is not None


def test_planner_keeps_spherical_joints_inside_their_travel():
    """The shelf pick with spherical passive joints (+-21 deg, docs/conventions.md): the swing reaches
    29 deg without the passive potential and stays inside with it, and the pick is still reached."""
    sc = load_pick()
    g = dataclasses.replace(sc.arm.geometry, passive_max=np.deg2rad(21.0))
    arm = DeltaArm(g, sc.arm.mount_B, sc.arm.masses)
    base = {**sc.mission.__dict__, "arm": arm, "actuation": MovingMassWeights(arm, sc.quad.mass)}
    free = plan(Mission(**{**base, "arm_limits": None}))
    assert np.degrees(np.abs(arm.passive(free.q[:, 3:])).max()) > 25.0
    r = plan(Mission(**base))
    assert r.status == "reached"
    assert np.degrees(np.abs(arm.passive(r.q[:, 3:])).max()) < 21.0
