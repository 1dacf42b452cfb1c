"""The pick-and-place mission (scenarios/missions/pick_place.toml, docs/missions.md):
planned leg by leg, flown with every sensor model on, and judged from the scene.

- the shipped mission completes: grasped, placed within its tolerance, the end effector
  within 5 mm of its plan over the grasp and place windows, no unplanned contact;
- the payload estimate from the servos' present load is within the load register's
  resolution of the box's mass;
- the box moved off the planned spot: the pad finds nothing, the mission is
  ``mission_failed`` in the lift with ``grasp missed`` (never ``completed``);
- a lift faster than the pad's attraction can hold the box: ``object dropped`` in the lift;
  the same pad with a gentle lift holds it;
- seeds 1-5 with every sensor model on all complete (slow);
- a bad field is an error naming it, and the take-off from the floor is not a crash.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest

from deltaquad.plan.pick_place import LEGS, pick_place_from_dict, plan_pick_place
from deltaquad.run import run_file
from deltaquad.scenarios import find, read
from deltaquad.sim.mission import planned_contact

MISSION = "missions/pick_place"


@pytest.fixture(scope="module")
def raw() -> dict:
    return read(find(MISSION))


@pytest.fixture(scope="module")
def flown(tmp_path_factory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("pick_place")
    return out, run_file(MISSION, out / "run")


def test_the_mission_completes(flown):
    out, m = flown
    print(f"\npick-place: {m['termination']}, place {m['place_error_mm']:.1f} mm, EE grasp "
          f"{m['ee_world_error_grasp_mm']:.1f} / place {m['ee_world_error_place_mm']:.1f} mm, vehicle "
          f"{m['max_vehicle_tracking_error_mm']:.0f} mm, sag {m['takeoff_sag_mm']:.1f} mm, clearance "
          f"{m['min_rotor_clearance_mm']:.0f} mm, energy {m['energy_used_J']:.0f} J")
    assert m["termination"] == "completed", m.get("failure_reason")
    assert m["grasped"] and m["placed"]
    assert m["place_error_mm"] <= 10.0
    assert m["ee_world_error_grasp_mm"] <= 5.0 and m["ee_world_error_place_mm"] <= 5.0
    assert m["unplanned_contacts"] == 0
    assert [g["name"] for g in m["legs"]] == list(LEGS)
    assert (out / "run" / "mission.png").stat().st_size > 0
    assert json.loads((out / "run" / "metrics.json").read_text())["termination"] == "completed"
    # the flight started on the floor and flew the whole reference (not crashed at take-off)
    assert m["flight"]["termination"] == "completed"
    assert m["flight"]["sim_time_s"] >= m["mission_time_s"]


def test_the_payload_estimate_is_within_the_load_registers_resolution(flown, raw):
    """The estimate from the servos' present load (median over the carry) against the box's
    mass, within one present-load step (2.6 N m / 1023) on each of the three servos at the
    rest pose mapped to mass by the static load model, |s|_1 lsb / |s|^2 = 6.1 g.

    What spreads the estimate: not the rounding (the register's 1 lsb of noise dithers it: no
    bias of half a step) nor the noise itself (1.04 lsb a joint, 3.7 g a reading, averaged
    away), but the compliance control's chatter, about 17 lsb a joint from one bus reading to
    the next (60 g a reading), through the estimator's 0.3 s low-pass and the median over the
    carry, and the static model's own bias over the carry (-0.6 g against the true torques,
    seed 1, docs/missions.md). Measured over seeds 1-17: error mean -0.5 g, std 1.6 g, from
    -2.6 to +2.5 g (seed 1 as flown now: -1.2 g); 6.1 g is the mean and 3.4 std, and no bound derived from
    that spread is tighter (mean + 4 std: 7.1 g)."""
    import deltaquad as dq
    from deltaquad.sim.servo import ServoParams

    _, m = flown
    g = dq.DeltaGeometry()
    th = dq.delta.inverse_kinematics(g, raw["mission"]["rest_platform_D"])
    _, s = dq.delta.static_load(g, dq.DeltaInertia(), th)
    lsb = ServoParams().load_full_scale / 1023
    tol_g = 1000 * np.abs(s).sum() * lsb / (s @ s)
    assert 5.0 < tol_g < 7.0
    est, true_g = m["payload_mass_estimate_g"], 1000 * raw["object"]["mass"]
    print(f"\npayload estimate {est:.1f} g, box {true_g:.0f} g, tolerance {tol_g:.1f} g")
    assert abs(est - true_g) <= tol_g


def test_the_object_rests_on_shelf_b(flown, raw):
    out, m = flown
    w = np.load(out / "run" / "flight" / "mission_watch.npz")
    mp = pick_place_from_dict(copy.deepcopy(raw))
    end = w["obj"][-1]
    assert abs(end[2] - mp.place_target[2]) < 2e-3        # standing on shelf B's top
    assert np.linalg.norm(end[:2] - mp.place_target[:2]) <= mp.place_tolerance
    start = w["obj"][0]
    assert np.linalg.norm(start - mp.object_actual) < 2e-3  # it began on shelf A


def test_a_displaced_object_is_not_grasped(tmp_path):
    # the pad (20 mm radius) comes down 50 mm off the box's centre (25 mm half width): no contact
    m = run_file(MISSION, tmp_path / "moved", overrides=["object.displacement=[0.0, 0.05]"])
    assert m["termination"] == "mission_failed"
    assert not m["grasped"] and not m["placed"]
    assert m["failed_leg"] == "lift"
    assert m["failure_reason"].startswith("grasp missed")


def test_a_lift_too_fast_for_the_pad_drops_the_box(tmp_path):
    """A weak pad (1.5 N: it holds the 50 g box up to 20 m/s^2 of lift) and a 0.15 s lift
    (the reference's peak 38 m/s^2): the box is pulled off in the lift. The same pad with a
    1 s lift holds it into the carry (both flights stop in the carry)."""
    weak = ["gripper.force=1.5"]
    m = run_file(MISSION, tmp_path / "violent", overrides=weak + ["legs.lift_s=0.15"], max_time=19.0)
    assert m["termination"] == "mission_failed" and not m["grasped"]
    assert m["failed_leg"] == "lift"
    assert m["failure_reason"].startswith("object dropped: pulled off the pad in the lift")
    m = run_file(MISSION, tmp_path / "gentle", overrides=weak + ["legs.lift_s=1.0"], max_time=19.0)
    assert m["grasped"]
    assert m["failed_leg"] == "carry" and m["failure_reason"].startswith("timeout")


def test_the_timed_lift_is_smooth_and_lifts_by_the_clearance(raw):
    r = copy.deepcopy(raw)
    r["legs"]["lift_s"] = 0.3
    mp = plan_pick_place(pick_place_from_dict(r))
    ref, lift = mp.reference, mp.leg("lift")
    sel = (ref.t >= lift.t0) & (ref.t <= lift.t0 + 0.3)
    dz = ref.s_W[sel, 2].max() - ref.s_W[sel, 2].min()
    assert dz == pytest.approx(r["legs"]["clearance"], abs=2e-3)
    peak = np.abs(ref.s_ddot_W[sel, 2]).max()
    assert peak == pytest.approx(5.7735 * r["legs"]["clearance"] / 0.3**2, rel=0.02)
    # velocity and position continuous across the lift's ends; the grasp still rests
    assert np.abs(np.diff(ref.s_W[:, 2])).max() < 2 * 1.875 * r["legs"]["clearance"] / 0.3 * ref.dt
    a, b = mp.leg("grasp").still
    g = (ref.t >= a) & (ref.t <= b)
    assert np.abs(ref.s_dot_W[g]).max() < 1e-9
    # the legs after it are where the plan without the timed lift puts them
    base = plan_pick_place(pick_place_from_dict(copy.deepcopy(raw)))
    np.testing.assert_allclose(ref.s_W[-1], base.reference.s_W[-1], atol=1e-9)
    bad = copy.deepcopy(raw)
    bad["legs"]["lift_s"] = 0.001
    with pytest.raises(ValueError, match="legs.lift_s"):
        pick_place_from_dict(bad)


def test_a_capped_flight_is_a_timeout(tmp_path):
    m = run_file(MISSION, tmp_path / "short", max_time=4.0)
    assert m["termination"] == "mission_failed"
    assert m["failure_reason"].startswith("timeout") and m["failed_leg"] == "takeoff"
    # stopped at the end of the settle (1 s on the floor): judged and drawn all the same
    m = run_file(MISSION, tmp_path / "settle", max_time=1.0)  # its last sample at t = 0
    assert m["termination"] == "mission_failed" and m["failure_reason"].startswith("timeout")
    assert (tmp_path / "settle" / "mission.png").stat().st_size > 0


def test_the_arm_is_the_flights_arm(tmp_path):
    """``flight.arm`` is the one choice of the arm: the serial arm flies (the flight's
    scenario), and the plan is moved for it (the vehicle starts SERIAL_TOOL_OFFSET_D behind
    the take-off spot); without it the Delta, on the spot."""
    import inspect

    from deltaquad.sim.logio import read_stream_numpy
    from deltaquad.sim.mission import SERIAL_TOOL_OFFSET_D, fly_mission, flight_dict

    assert "arm" not in inspect.signature(fly_mission).parameters
    assert "arm" not in inspect.signature(flight_dict).parameters
    start = read(find(MISSION))["mission"]["start_xy"]
    for arm, over in (("serial", ["flight.arm=serial"]), ("delta", [])):
        m = run_file(MISSION, tmp_path / arm, overrides=over, max_time=1.5)
        assert m["arm"] == arm and m["failure_reason"].startswith("timeout")
        meta = json.loads((tmp_path / arm / "flight" / "log" / "meta.json").read_text())
        assert meta["scenario"]["arm"] == arm
        tr = read_stream_numpy(tmp_path / arm / "flight", "truth")
        dx = SERIAL_TOOL_OFFSET_D[0] if arm == "serial" else 0.0
        assert tr["px"][0] == pytest.approx(start[0] - dx, abs=1e-12)
        assert tr["py"][0] == pytest.approx(start[1], abs=1e-12)


def test_the_flight_tables_leave_their_base_as_it_is():
    """A flight's tables are its own: an override written into them (the flight's ``--set``,
    applied in place) does not reach FLIGHT_BASE, which every later mission starts from."""
    from deltaquad.sim.mission import FLIGHT_BASE, flight_tables

    before = copy.deepcopy(FLIGHT_BASE)
    fl = flight_tables({}, {"segments": []}, {"segments": []}, {"mass": 0.05})
    fl["controller"]["kind"] = "baseline"
    fl["trajectory"]["settle"] = 9.0
    assert FLIGHT_BASE == before


def test_the_flown_plan_is_the_arms(raw):
    """The references the judge and the figure compare against are the ones the arm flew:
    the Delta's are the plan's; the serial arm's vehicle SERIAL_TOOL_OFFSET_D behind, its tool
    point the pad's radius higher, the end effector on the plan's path raised by that radius."""
    from deltaquad.sim.mission import SERIAL_TOOL_OFFSET_D, flown_plan

    mp = plan_pick_place(pick_place_from_dict(copy.deepcopy(raw)))
    same, below = flown_plan(mp, "delta")
    assert same is mp and below == 0.0
    ser, below = flown_plan(mp, "serial")
    r = float(raw["gripper"]["radius"])
    assert below == r > 0
    np.testing.assert_array_equal(ser.reference.s_W, mp.reference.s_W - np.asarray(SERIAL_TOOL_OFFSET_D))
    np.testing.assert_array_equal(ser.reference.x_W, mp.reference.x_W + np.array([0.0, 0.0, r]))
    np.testing.assert_array_equal(ser.reference.p_D,
                                  mp.reference.p_D + np.asarray(SERIAL_TOOL_OFFSET_D) + np.array([0.0, 0.0, r]))


@pytest.mark.slow
@pytest.mark.parametrize("seed", [2, 3, 4, 5])
def test_seeds_with_every_sensor_model_complete(tmp_path, seed):
    m = run_file(MISSION, tmp_path / f"s{seed}", overrides=[f"seed={seed}"])
    assert m["termination"] == "completed", (seed, m.get("failure_reason"))
    assert m["ee_world_error_grasp_mm"] <= 5.0 and m["ee_world_error_place_mm"] <= 5.0


def test_a_bad_field_is_named(raw):
    bad = copy.deepcopy(raw)
    bad["object"]["size"] = [0.05, 0.05]
    with pytest.raises(ValueError, match=r"\[object\]\.size = \[0\.05, 0\.05\] is invalid"):
        pick_place_from_dict(bad)
    bad = copy.deepcopy(raw)
    bad["legs"]["gap"] = 0.01
    with pytest.raises(ValueError, match="legs.gap"):
        pick_place_from_dict(bad)
    bad = copy.deepcopy(raw)
    del bad["shelf_b"]["max"]
    with pytest.raises(ValueError, match=r"\[shelf_b\] needs max \(missing\)"):
        pick_place_from_dict(bad)


def test_the_legs_join_smoothly_and_the_holds_rest(raw):
    mp = plan_pick_place(pick_place_from_dict(copy.deepcopy(raw)))
    ref = mp.reference
    assert all(r.status == "reached" for r in mp.plans.values())
    # smooth: velocity and acceleration bounded, no jumps between samples
    assert np.abs(np.diff(ref.s_dot_W, axis=0)).max() < 0.05
    for name in ("grasp", "place"):
        a, b = mp.leg(name).still
        sel = (ref.t >= a) & (ref.t <= b)
        assert np.abs(ref.s_dot_W[sel]).max() < 1e-9
    assert mp.leg("grasp").still[0] <= mp.grasp_on < mp.leg("grasp").still[1]
    assert mp.leg("place").still[0] <= mp.release < mp.leg("place").still[1]
    # the end effector at rest over the box, standing off by legs.gap
    k = np.searchsorted(ref.t, mp.grasp_on)
    np.testing.assert_allclose(ref.x_W[k], mp.mission.grasp_point, atol=2e-3)
    # takes off from and lands on the floor
    assert ref.s_W[0, 2] == pytest.approx(mp.mission.gear_height)
    assert ref.s_W[-1, 2] == pytest.approx(mp.mission.gear_height)


def test_planned_contacts(raw):
    mp = plan_pick_place(pick_place_from_dict(copy.deepcopy(raw)))
    assert planned_contact(("object", "shelf_a"), 1.0, mp)
    assert not planned_contact(("object", "shelf_b"), mp.leg("carry").t0 + 1.0, mp)
    assert planned_contact(("object", "shelf_b"), mp.leg("place").t0, mp)
    assert planned_contact(("floor", "gear"), 0.5, mp)
    assert not planned_contact(("floor", "gear"), mp.leg("carry").t0, mp)
    assert not planned_contact(("rotors", "shelf_a"), 1.0, mp)


def _pad_and_box(gap: float, on: bool, steps: int = 400) -> float:
    """The Delta with the gripper and a 50 g box ``gap`` below the pad, the vehicle weightless,
    the gripper on or off; the box's weight applied as a force after 100 ms (before that it
    rests, as on a shelf, while the attraction builds up); the pad-to-box gap after ``steps``
    ms [m]."""
    import mujoco

    import deltaquad as dq
    from deltaquad.sim.mjcf import Gripper, robot_model

    m = robot_model("delta", dq.DeltaGeometry(), dq.DeltaInertia(payload_mass=0.05), free_payload=True,
                    payload_size=(0.05, 0.05, 0.08), gripper=Gripper(force=10.0, reach=0.006), gear_height=0.26)
    m.opt.gravity[:] = 0.0
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    d.eq_active[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, "payload_grasp")] = 0
    a = m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "payload")]
    mujoco.mj_forward(m, d)
    ee = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "end_effector")
    d.qpos[a:a + 3] = d.site_xpos[ee] - [0.0, 0.0, 0.04 + gap]
    d.qpos[a + 3:a + 7] = [1.0, 0.0, 0.0, 0.0]
    grip = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, "gripper")
    assert grip == m.nu - 1  # rotors and servos keep their indices
    for i in range(m.nu - 1):  # rotors and servos off: the arm rests where it is built
        m.actuator_gainprm[i, :] = 0.0
        m.actuator_biasprm[i, :] = 0.0
    d.ctrl[:] = 0.0
    d.ctrl[grip] = 1.0 if on else 0.0
    box = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "payload")
    for k in range(steps):
        d.xfrc_applied[box, 2] = -0.05 * 9.80665 if k >= 100 else 0.0
        if k < 100:
            d.qvel[m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "payload")]:][:6] = 0.0
        mujoco.mj_step(m, d)
    return float(d.site_xpos[ee][2] - (d.xpos[box][2] + 0.04))


def test_the_pad_holds_a_box_within_its_reach_and_nothing_beyond():
    # the arm is unpowered here (it may drift a few mm towards the box): 15 mm is well beyond
    held = _pad_and_box(0.005, on=True)
    assert 0.0 < held < 0.006          # hangs inside the reach
    assert _pad_and_box(0.005, on=False) > 0.05   # off: the box falls away
    assert _pad_and_box(0.015, on=True) > 0.05    # well beyond the reach: nothing to attract


def test_the_judges_tilt_and_up_axis_are_the_rotation_helpers():
    """The judge's object tilt and z axis come from deltaquad.rotation.rotation_from_quat:
    on seeded random quaternions they equal the closed form of R_WB's third column,
    (2(xz + wy), 2(yz - wx), 1 - 2(x² + y²)), to round-off, and a rotation by a about a
    horizontal axis is a tilt of a."""
    import math

    from deltaquad.rotation import rotation_from_quat
    from deltaquad.sim.mission import _tilt_deg

    rng = np.random.default_rng(5)
    q = rng.standard_normal((200, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    up = np.column_stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])
    # round-off: the core normalises q again and sums its products in another order; over
    # 200 000 quaternions of this stream the largest difference is 7 ulp of 1 (1.6e-15)
    eps = 2e-15
    np.testing.assert_allclose(rotation_from_quat(q)[:, :, 2], up, rtol=0, atol=eps)
    closed = np.degrees(np.arccos(np.clip(up[:, 2], -1, 1)))
    got = np.array([_tilt_deg(qk) for qk in q])
    # d(acos c)/dc = -1/sin: the tilt's round-off is eps / sin(tilt) rad
    assert np.all(np.abs(got - closed) <= np.degrees(eps / np.sin(np.radians(closed))) + 1e-12)
    for a_deg in (1.0, 5.0, 30.0, 90.0, 179.0):
        axis = np.array([math.cos(0.7), math.sin(0.7), 0.0])
        h = math.radians(a_deg) / 2
        qa = np.r_[math.cos(h), math.sin(h) * axis]
        assert _tilt_deg(qa) == pytest.approx(a_deg, abs=1e-9)
