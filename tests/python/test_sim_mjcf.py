"""Every MJCF scene the simulator uses loads and steps with bounded random inputs
without a MuJoCo warning (after MuJoCo Menagerie's model_test)."""

import mujoco
import numpy as np
import pytest

import deltaquad as dq
from deltaquad.sim.airframe_mjcf import airframe_xml


def scenes():
    q = dq.QuadParams()
    yield "airframe", airframe_xml(q)
    yield "airframe_no_payload", airframe_xml(q, payload_mass=0.0)
    yield "airframe_implicitfast", airframe_xml(q, integrator="implicitfast", timestep=5e-4)


@pytest.mark.parametrize("name,xml", list(scenes()), ids=[n for n, _ in scenes()])
def test_scene_steps_without_warnings(name, xml):
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    af = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "airframe")
    weight = m.body_subtreemass[af] * 9.81
    for k in range(3000):
        if k % 10 == 0:
            d.xfrc_applied[af, :3] = [0, 0, weight] + rng.uniform(-0.5, 0.5, 3) * weight
            d.xfrc_applied[af, 3:] = rng.uniform(-0.05, 0.05, 3)
            if m.nu:
                d.ctrl[:] = rng.uniform(m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1])
        mujoco.mj_step(m, d)
    assert all(w.number == 0 for w in d.warning), [(i, w.number) for i, w in enumerate(d.warning) if w.number]
    assert np.all(np.isfinite(d.qpos))


def test_named_sites():
    m = mujoco.MjModel.from_xml_string(airframe_xml(dq.QuadParams()))
    for s in ("imu", "rotor_0", "rotor_1", "rotor_2", "rotor_3", "end_effector", "delta_base"):
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, s) >= 0, s
    rotor = [m.site_pos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"rotor_{i}")] for i in range(4)]
    np.testing.assert_allclose(rotor, dq.QuadParams().rotor_positions())


def test_delta_scene_in_the_simulator_steps_without_warnings():
    from deltaquad.sim.plant import build_plant
    from deltaquad.sim.scenario import scenario_from_dict

    p = build_plant(scenario_from_dict({"arm": "delta"}))
    m, d = p.model, p.data
    rng = np.random.default_rng(1)
    af = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "airframe")
    weight = m.body_subtreemass[af] * 9.81
    for k in range(2000):
        if k % 10 == 0:
            d.xfrc_applied[af, :3] = [0, 0, weight] + rng.uniform(-0.3, 0.3, 3) * weight
            d.qfrc_applied[:] = 0.0
            for j in range(3):
                d.qfrc_applied[m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"theta_{j}")]] = \
                    rng.uniform(-0.3, 0.3)
        mujoco.mj_step(m, d)
    assert all(w.number == 0 for w in d.warning)
    assert np.all(np.isfinite(d.qpos))
