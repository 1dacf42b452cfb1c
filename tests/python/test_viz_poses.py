"""Body poses of the viewers (deltaquad.viz.poses): the arm's frames against the library's
kinematics, the logged poses carried exactly, the payload at the end effector."""

import numpy as np
import pytest

import deltaquad as dq
from deltaquad.viz.poses import RunError, arm_tracks, load_run, quat_mul, quat_rotate
from viz_helpers import write_run


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    return load_run(write_run(tmp_path_factory.mktemp("viz_poses") / "run", duration=0.5))


def _compose(tracks, name, k):
    by = {t.name: t for t in tracks}
    p, q = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])
    chain = []
    while name in by:
        chain.append(by[name])
        name = by[name].parent
    for tr in reversed(chain):
        p = p + quat_rotate(q, tr.p[k])
        q = quat_mul(q, tr.q[k])
    return p, q


def test_serial_chain_tool_point_matches_core_fk():
    rng = np.random.default_rng(16)
    q = rng.uniform([-np.pi, -0.5, -0.5], [np.pi, 1.5, 1.5], size=(50, 3))
    tracks, _ = arm_tracks("serial", np.arange(50.0), q)
    sa = dq.SerialArm(payload_mass=0.0)
    tool = []
    for k in range(50):
        p2, q2 = _compose(tracks, "link_2", k)
        tool.append(p2 + quat_rotate(q2, [sa.fore_link, 0.0, 0.0]))
    np.testing.assert_allclose(tool, dq.serial.forward_kinematics(sa, q), atol=1e-12)


def test_delta_links_close_the_chains(geom):
    p = np.array([[0.0, 0.0, -0.18], [0.06, -0.03, -0.2], [-0.05, 0.07, -0.16]])
    theta = dq.delta.inverse_kinematics(geom, p)
    tracks, _ = arm_tracks("delta", np.arange(3.0), theta)
    by = {t.name: t for t in tracks}
    np.testing.assert_allclose(by["platform"].p, p, atol=1e-12)
    el = dq.delta.elbows(geom, theta)
    phi = np.radians([-90.0, 30.0, 150.0])
    for i in range(3):
        up = by[f"upper_arm_{i}"]
        tip = up.p + quat_rotate(up.q, [geom.upper_arm, 0.0, 0.0])  # end of the upper arm = elbow
        np.testing.assert_allclose(tip, el[:, i], atol=1e-12)
        lo = by[f"lower_link_{i}"]
        end = lo.p + quat_rotate(lo.q, [geom.lower_arm, 0.0, 0.0])  # end of the rods = platform joint
        joint = p + geom.platform_radius * np.array([np.cos(phi[i]), np.sin(phi[i]), 0.0])
        np.testing.assert_allclose(end, joint, atol=1e-9)
        hinge = np.array([-np.sin(phi[i]), np.cos(phi[i]), 0.0])  # the two rods sit side by side along the hinge
        y = quat_rotate(lo.q, np.array([0.0, 1.0, 0.0]))
        assert np.all(y @ hinge > 0.9)


def test_logged_airframe_pose_carried_exactly(run):
    from deltaquad.sim.logio import read_stream_numpy

    tr = read_stream_numpy(run.run_dir, "truth")
    p, q = run.world_pose("airframe")
    assert np.array_equal(p, np.column_stack([tr["px"], tr["py"], tr["pz"]]))
    assert np.array_equal(q, np.column_stack([tr["qw"], tr["qx"], tr["qy"], tr["qz"]]))
    # the platform composed along the tree lands on the logged end effector (the payload
    # offset is 0 in the reference inertia, so end_effector = platform centre)
    pp, _ = run.world_pose("platform")
    ee = run.track("end_effector").p
    assert np.abs(pp - ee).max() < 2e-3  # closed-chain constraint slack of the MuJoCo model


def test_payload_held_at_the_end_effector(run):
    d = np.linalg.norm(run.track("payload").p - run.track("end_effector").p, axis=1)
    assert d.max() < 1e-3, d.max()


def test_rotor_angle_is_the_integral_of_the_logged_speed(run):
    tr = run.track("rotor_0")
    ang = 2 * np.arctan2(tr.q[:, 3], tr.q[:, 0])
    dang = np.angle(np.exp(1j * np.diff(ang)))
    dt = np.diff(tr.t)
    w = run.rotor_omega[:, 0]
    spin = dq.QuadParams.rotor_spins()[0]
    np.testing.assert_allclose(dang, spin * 0.5 * (w[1:] + w[:-1]) * dt, atol=1e-9)


def test_not_a_run_directory(tmp_path):
    with pytest.raises(RunError, match="meta.json is missing"):
        load_run(tmp_path)
