"""The 3-D shelf pick: reached, no collision, limits kept, the shelf matters, a flyable reference."""

import json
import tomllib

import numpy as np
import pytest

pytest.importorskip("deltaquad.geometry", reason="compiled core not available")

import deltaquad as dq  # noqa: E402
from deltaquad.studies.shelf_pick.experiment import pick_shelf  # noqa: E402
from deltaquad.plan.pick_scenario import SCENARIO, pick_from_dict  # noqa: E402
from deltaquad.studies.shelf_pick.plan import arm_clearance, run_pick  # noqa: E402
from deltaquad.plan.retime import load_reference  # noqa: E402


@pytest.fixture(scope="module")
def run():
    return run_pick()


def _data():
    with SCENARIO.open("rb") as fh:
        return tomllib.load(fh)


def test_reached_within_a_millimetre(run):
    r, ref, sc = run.result, run.reference, run.scenario
    assert r.status == "reached" and not r.collision
    assert r.position_error <= 1e-3
    assert np.linalg.norm(ref.x_W[-1] - sc.grasp) <= 1e-3
    np.testing.assert_allclose(sc.grasp, [2.12, 0.10, 1.08])      # top face of the object


def test_shelf_is_an_obstacle_that_matters(run):
    """Without the obstacle term the rotors hit the shelf's front edge; with it the gap never
    drops below the required margin, in the plan and in the smoothed reference."""
    sc = run.scenario
    assert run.free.status == "reached"
    assert sc.gap(run.free.q[:, :3]).min() < -0.02              # overlap: a collision
    assert sc.zone.signed_distance(run.free.q[:, :3]).min() < -0.05
    assert sc.gap(run.result.q[:, :3]).min() >= sc.margin
    assert sc.gap(run.reference.s_W).min() >= sc.margin
    assert sc.zone.signed_distance(run.reference.s_W).min() > 0
    assert arm_clearance(sc, run.reference.s_W, run.reference.theta).min() > 0.02


def test_joint_and_passive_limits_every_step(run):
    g = run.scenario.arm.geometry
    for theta in (run.result.q[:, 3:], run.reference.theta):
        assert theta.min() >= g.theta_min and theta.max() <= g.theta_max
        assert np.abs(run.scenario.arm.passive(theta)).max() <= g.passive_max
        assert np.all(dq.delta.reachability(g, dq.delta.forward_kinematics(g, theta)) == 0)


def test_weights_from_the_real_masses(run):
    sc = run.scenario
    W = sc.mission.actuation.matrix(sc.mission.q_start)
    moving = 3 * (0.015 + 0.010) + 0.030                       # scenario file: no payload yet
    np.testing.assert_allclose(np.diag(W)[:3], dq.QuadParams().mass + moving)
    assert np.all(np.diag(W)[3:] < 1e-3)                       # kg m^2: the arm is cheap to move


def test_reference_is_flyable(run):
    ref, r = run.reference, run.result
    assert ref.dt == pytest.approx(0.01)
    np.testing.assert_allclose(np.diff(ref.t), 0.01)
    np.testing.assert_allclose(ref.q[0], r.q[0], atol=1e-12)
    np.testing.assert_allclose(ref.q[-1], r.q[-1], atol=1e-12)
    assert np.abs(ref.s_dot_W[[0, -1]]).max() < 1e-12 and np.abs(ref.theta_dot[[0, -1]]).max() < 1e-12
    vel = np.hstack([ref.s_dot_W, ref.theta_dot])
    acc = np.hstack([ref.s_ddot_W, ref.theta_ddot])
    jerk = np.gradient(acc, ref.dt, axis=0)
    assert np.all(np.abs(vel) <= ref.bound_vel + 1e-12)
    assert np.all(np.abs(acc) <= ref.bound_acc + 1e-9)
    assert np.all(np.abs(jerk) <= ref.bound_jerk + 1e-6)
    np.testing.assert_allclose(ref.bound_acc[:3], 2 * 0.5 / 0.6)   # m/s^2
    # platform and end-effector consistent with the core's FK; p_D_dot = J theta_dot
    arm = run.scenario.arm
    np.testing.assert_allclose(ref.x_W, ref.s_W + arm.mount_B + ref.p_D, atol=1e-12)
    np.testing.assert_allclose(ref.p_D_dot, np.gradient(ref.p_D, ref.dt, axis=0), atol=2e-3)


def test_pick_shelf_writes_files(tmp_path, run):
    m = pick_shelf(tmp_path, quick=True)
    for key in ("reached", "final_error_m", "min_clearance_m", "max_passive_deg", "max_theta_deg",
                "min_theta_deg", "quad_travel_m", "arm_joint_travel_rad", "steps", "duration_s"):
        assert key in m
    assert m["reached"] and m["min_clearance_m"] >= m["clearance_required_m"]
    assert m["no_obstacle_min_clearance_m"] < 0
    assert m["steps"] == run.result.steps
    assert json.loads((tmp_path / "metrics_pick_shelf.json").read_text())["steps"] == m["steps"]
    assert (tmp_path / "pick_shelf.png").stat().st_size > 10_000
    back = load_reference(tmp_path / "pick_shelf_reference.npz")
    np.testing.assert_array_equal(back.s_W, run.reference.s_W)
    np.testing.assert_array_equal(back.theta, run.reference.theta)
    assert back.dt == run.reference.dt


@pytest.mark.parametrize("section, key, value, match", [
    ("object", "center_xy", [2.5, 0.0], "stand on the shelf top"),
    ("shelf", "margin", 0.0, "margin"),
    ("mission", "body_start", [2.2, 0.0, 0.9], "inside the clearance zone"),
    ("vehicle", "rotor_disc_radius", -0.1, "rotor_disc_radius"),
    ("shelf", "colour", "red", "unknown keys"),
])
def test_bad_scenario_raises(section, key, value, match):
    data = _data()
    data[section][key] = value
    with pytest.raises(ValueError, match=match):
        pick_from_dict(data)


def test_same_scenario_same_reference_bit_for_bit(run):
    again = run_pick().reference
    np.testing.assert_array_equal(again.s_W, run.reference.s_W)
    np.testing.assert_array_equal(again.theta_ddot, run.reference.theta_ddot)
