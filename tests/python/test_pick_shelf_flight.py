"""The shelf pick flown: the flight controller through the C++ port
(position loop with the planned reference acceleration, CTF, L1, end-effector world
hold eq. 3.11 with a 40 mm correction limit) flies the planned
shelf pick in the MuJoCo simulator with the shelf as a collision box. Quick version
(perfect sensors, 2 s hold): end-effector error at the goal <= 5 mm over the hold,
no vehicle-shelf contact, the quad box (rotor discs included) clear of the shelf by
the planner's 50 mm margin, the arm clear of it.
"""

import json

import numpy as np
import pytest

from deltaquad.studies.shelf_pick.flight import fly_pick_shelf, load_pick_flight


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    out = tmp_path_factory.mktemp("pick_flight")
    return out, fly_pick_shelf(out, quick=True)


def test_end_effector_holds_the_goal_within_5_mm(flown):
    _, m = flown
    print(f"\nee goal error max {m['ee_goal_error_max_m'] * 1e3:.2f} mm (rms {m['ee_goal_error_rms_m'] * 1e3:.2f}), "
          f"track max {m['ee_track_error_max_m'] * 1e3:.1f} mm, quad track max {m['quad_track_error_max_m'] * 1e3:.0f} mm, "
          f"clearance {m['min_clearance_m'] * 1e3:.0f} mm, arm {m['min_arm_clearance_m'] * 1e3:.0f} mm, "
          f"contacts {m['contacts']}")
    assert m["termination"] == "completed"
    assert m["ee_goal_error_max_m"] <= 5e-3
    assert m["ee_goal_error_final_m"] <= 5e-3


def test_no_collision_with_the_shelf(flown):
    _, m = flown
    assert m["contacts"] == 0 and m["max_penetration_m"] == 0.0
    assert m["min_clearance_m"] >= m["clearance_required_m"]
    assert m["min_airframe_clearance_m"] > m["min_clearance_m"]  # the rotor box is the outer one
    assert m["min_arm_clearance_m"] > 0.0


def test_outputs_written(flown):
    out, m = flown
    assert (out / "pick_shelf_flight.png").stat().st_size > 10_000
    assert json.loads((out / "metrics_pick_shelf_flight.json").read_text())["contacts"] == m["contacts"]


def test_setpoints_are_the_planned_reference():
    from deltaquad.sim.reference import setpoint_table

    f = load_pick_flight(hold_s=2.0)
    ref, s = f.reference, f.scenario
    tab = setpoint_table(s.trajectory, s.arm, 1.0 / s.radio.rate_hz, s.duration)
    t_sim = ref.t - ref.t[0] + f.lead_in_s
    at = lambda c: np.column_stack([np.interp(t_sim, tab[:, 0], tab[:, i]) for i in c])  # noqa: E731
    np.testing.assert_allclose(at((1, 2, 3)), ref.s_W, atol=1e-12)          # position
    np.testing.assert_allclose(at((4, 5, 6)), ref.s_dot_W, atol=1e-12)      # velocity
    np.testing.assert_allclose(at((8, 9, 10)), ref.p_D, atol=1e-12)         # the platform in D
    np.testing.assert_allclose(at((11, 12, 13)), ref.s_ddot_W, atol=1e-12)  # the planned s'' as the feedforward
    assert tab[0, 0] == 0.0 and np.all(tab[0, 11:14] == 0.0) and np.abs(ref.s_ddot_W).max() > 0.5
    np.testing.assert_allclose(s.initial.position, ref.s_W[0])  # it starts where the plan starts
    assert f.lead_in_s == s.settle == 2.0
    assert f.scenario.controller.kind == "ctf_l1" and f.scenario.controller.impl == "cpp"  # the C++ port flies it
    assert f.scenario.controller.ee_hold is True and f.scenario.controller.ee_max_correction == 0.04
    assert f.scenario.duration == pytest.approx(ref.t[-1] - ref.t[0] + 2.0)


def test_without_the_hold_the_goal_is_missed(tmp_path):
    # the same flight with direct joint commands (planned p_D, no eq. 3.11): the body's
    # position error goes straight to the end-effector
    from deltaquad.studies.shelf_pick.flight import fly_pick

    f = load_pick_flight(overrides=["sensors.perfect=true", "controller.ee_hold=false"], hold_s=2.0)
    m, _ = fly_pick(f)
    print(f"\nno hold: ee goal error max {m['ee_goal_error_max_m'] * 1e3:.1f} mm")
    assert m["ee_goal_error_max_m"] > 5e-3


def test_the_observer_sees_a_contact_and_the_distance():
    import mujoco

    from deltaquad.studies.shelf_pick.flight import FlightObserver, build_scene

    f = load_pick_flight(hold_s=2.0)
    model = build_scene(f)
    data = mujoco.MjData(model)
    obs = FlightObserver(model)

    class P:  # the two fields the observer reads
        pass

    p = P()
    p.model, p.data = model, data
    sh = f.pick.shelf
    data.qpos[0:3] = [sh.center[0] - sh.half[0] - 0.3, 0.0, 0.5]  # 0.3 m in front of the face
    data.qpos[3:7] = [1, 0, 0, 0]
    mujoco.mj_forward(model, data)
    obs(p)
    assert obs.contact_ticks == 0
    # the quad box reaches extent_above/below and 0.195 m sideways: gap 0.3 - 0.195
    assert obs.d_env[-1] == pytest.approx(0.3 - f.pick.extent_above[0], abs=1e-6)
    data.qpos[0] = sh.center[0] - sh.half[0] - 0.1  # the rotor box 95 mm into the shelf
    mujoco.mj_forward(model, data)
    obs.k = 0
    obs(p)
    assert obs.contact_ticks == 1 and obs.max_penetration > 0.05
