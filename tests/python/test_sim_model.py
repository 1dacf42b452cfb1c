"""The model builder (MjSpec): every robot and scene compiles, steps with bounded random controls, and
raises no MuJoCo warning; sites and sensors exist; numbers come from the parameters."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

import deltaquad as dq
from deltaquad import sim

G, M = dq.DeltaGeometry(), dq.DeltaInertia()
S = dq.SerialArm()
CASES = {
    "delta_scene": lambda: sim.robot_model("delta", G, M),
    "serial_scene": lambda: sim.robot_model(S, m=M),
    "delta_stand": lambda: sim.robot_model("delta", G, M, fixed_base=True),
    "serial_stand": lambda: sim.robot_model(S, fixed_base=True),
    "delta_pairs_scene": lambda: sim.robot_model("delta", G, M, options=sim.PhysicsOptions(delta_model="pairs")),
    "delta_lumped_scene": lambda: sim.robot_model("delta", G, M, options=sim.PhysicsOptions(delta_model="lumped")),
    "delta_pairs_stand": lambda: sim.robot_model("delta", G, M, fixed_base=True,
                                                 options=sim.PhysicsOptions(delta_model="pairs")),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_load_and_step_without_warnings(name):
    model = CASES[name]()
    data = mujoco.MjData(model)
    if model.nkey:
        mujoco.mj_resetDataKeyframe(model, data, 0)
    elif "delta" in name:
        data.qpos[:] = sim.delta_home_qpos(model, G, sim.HOME_D)
    rng = np.random.default_rng(0)
    lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
    home = data.ctrl.copy() if model.nkey else np.clip(data.qpos[model.actuator_trnid[:, 0]], lo, hi)
    for step in range(400):
        if step % 20 == 0:  # bounded random servo targets around home, random thrusts
            ctrl = home + rng.uniform(-0.15, 0.15, model.nu)
            ctrl[:model.nu - 3] = rng.uniform(0.8, 1.2, model.nu - 3) * home[:model.nu - 3]
            data.ctrl[:] = np.clip(ctrl, lo, hi)
        mujoco.mj_step(model, data)
    assert all(w.number == 0 for w in data.warning), [(i, w.number) for i, w in enumerate(data.warning) if w.number]
    assert np.isfinite(data.qpos).all()


def test_named_sites_and_sensors():
    model = CASES["delta_scene"]()
    for site in ("imu", "rotor_0", "rotor_1", "rotor_2", "rotor_3", "platform", "end_effector", "delta_base"):
        model.site(site)
    for sensor in ("arm_force", "arm_torque", "imu_acc", "imu_gyro"):
        model.sensor(sensor)
    serial = CASES["serial_scene"]()
    for site in ("imu", "rotor_0", "platform", "end_effector", "serial_base"):
        serial.site(site)


def test_model_numbers_come_from_the_parameters():
    q = dq.QuadParams()
    model = CASES["delta_scene"]()
    np.testing.assert_allclose(model.body("airframe").mass, q.mass)
    np.testing.assert_allclose(model.body("upper_arm_1").mass, M.upper_arm_mass)
    np.testing.assert_allclose(model.body("lower_link_2").mass, M.lower_link_mass)
    np.testing.assert_allclose(model.body("payload").mass, M.payload_mass)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    for k, r in enumerate(q.rotor_positions()):
        np.testing.assert_allclose(data.site(f"rotor_{k}").xpos - data.body("airframe").xpos, r, atol=1e-12)
    np.testing.assert_allclose(data.site("delta_base").xpos - data.body("airframe").xpos, q.delta_mount_B, atol=1e-12)
    np.testing.assert_allclose(data.site("platform").xpos - data.site("delta_base").xpos, sim.HOME_D, atol=1e-12)
    # upper-arm inertia about its hinge axis = I1 (parallel-axis from the CoM value)
    ic = model.body_inertia[model.body("upper_arm_0").id]
    assert ic.max() + M.upper_arm_mass * M.upper_arm_com**2 == pytest.approx(M.upper_arm_inertia, rel=1e-9)
    # the keyframe hovers: total thrust = total weight
    assert data.ctrl[:4].sum() == pytest.approx(dq.GRAVITY * sim.total_mass("delta", M, q))


def test_hover_keyframe_holds_the_delta_vehicle():
    model = CASES["delta_scene"]()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    z0 = data.qpos[2]
    for _ in range(300):
        mujoco.mj_step(model, data)
    assert abs(data.qpos[2] - z0) < 2e-3  # 0.3 s of hover, arm symmetric at home


def test_home_off_axis_is_rejected():
    with pytest.raises(ValueError, match=r"home p_D = \[0.01, 0.0, -0.18\] is invalid"):
        sim.robot_spec("delta", G, M, home_D=(0.01, 0.0, -0.18))


def test_the_spec_round_trips_through_mjcf_text():
    """robot_spec(...).to_xml() is the MJCF of the same model (for viewers and files), to the
    6 significant digits MuJoCo's writer prints."""
    spec = sim.robot_spec("delta", G, dq.DeltaInertia(payload_mass=0.025), free_payload=True,
                          boxes=[("shelf", (0.3, -0.2, 0.0), (0.5, 0.2, 0.6))])
    a = spec.compile()
    b = mujoco.MjModel.from_xml_string(spec.to_xml())
    assert (a.nbody, a.njnt, a.ngeom, a.nsite, a.neq, a.nu, a.nsensor, a.nkey) == \
        (b.nbody, b.njnt, b.ngeom, b.nsite, b.neq, b.nu, b.nsensor, b.nkey)
    for k in ("body_mass", "body_inertia", "body_pos", "jnt_axis", "jnt_range", "eq_data", "actuator_gainprm",
              "actuator_biasprm", "geom_size", "key_qpos", "key_ctrl"):
        np.testing.assert_allclose(getattr(a, k), getattr(b, k), rtol=5e-6, atol=1e-9, err_msg=k)


@pytest.mark.parametrize("rep, nv_arm, rows", [("rods", 12, 9), ("pairs", 21, 18), ("lumped", 6, 3)])
def test_delta_representations_close_their_loops_and_keep_the_mass(rep, nv_arm, rows):
    """Each representation of docs/dynamics.md (section 5) on the stand: its dof and loop
    constraint rows; at a platform pose off the axis (delta_home_qpos) and at the hover
    keyframe of the scene every loop closes; the moving mass is the same."""
    from deltaquad.studies.dynamics.stand import loop_gap

    opts = sim.PhysicsOptions(delta_model=rep)
    stand = sim.robot_model("delta", G, M, fixed_base=True, options=opts)
    d = mujoco.MjData(stand)
    assert stand.nv == nv_arm
    d.qpos[:] = sim.delta_home_qpos(stand, G, (0.03, -0.05, -0.2))
    mujoco.mj_forward(stand, d)
    assert d.nefc == rows and loop_gap(stand, d) < 1e-9
    np.testing.assert_allclose(d.site("platform").xpos, (0.03, -0.05, -0.2), atol=1e-12)
    np.testing.assert_allclose(stand.body_subtreemass[0], M.moving_mass, rtol=1e-12)
    scene = sim.robot_model("delta", G, M, options=opts)
    ds = mujoco.MjData(scene)
    mujoco.mj_resetDataKeyframe(scene, ds, 0)
    mujoco.mj_forward(scene, ds)
    assert loop_gap(scene, ds) < 1e-9


def test_unknown_representation_names_the_field():
    with pytest.raises(ValueError, match=r"delta_model.*'beams'.*one of pairs, rods, lumped"):
        sim.PhysicsOptions(delta_model="beams")
    from deltaquad.sim.scenario import ScenarioError, load_scenario

    with pytest.raises(ScenarioError, match=r"physics: PhysicsSpec.delta_model = .beams. is invalid: must be one of pairs, rods, lumped"):
        load_scenario("hover", ["physics.delta_model=beams"])
    with pytest.raises(ScenarioError, match=r"physics: PhysicsSpec.timestep = 0.004 is invalid: must be <= 0.002 s"):
        load_scenario("hover", ["physics.timestep=0.004"])
