"""The arms in the simulator with the core FlightController (C++ port): the truth
reaction of the arm on the airframe (stream "arm") against the core's Delta model,
the end-effector position, the payload released and grasped at run time on the
Delta and on the serial arm, the external disturbance torque, the serial arm with
its CTF."""

import mujoco
import numpy as np
import pytest

import deltaquad as dq
from deltaquad.sim.scenario import ScenarioError, load_scenario

from sim_helpers import CALM, HOVER, at, col, during, run_streams


def _arm(kind, start, end=None, t=0.0, duration=1.0):
    """``--set`` of the whole arm track: ``kind`` at ``start``, a linear move to ``end``."""
    v = lambda p: f"[{p[0]}, {p[1]}, {p[2]}]"  # noqa: E731
    seg = "" if end is None else (f", segments = [{{t = {t}, duration = {duration}, profile = 'linear', "
                                  f"{kind} = {v(end)}}}]")
    return f"trajectory.arm={{{kind} = {v(start)}{seg}}}"


@pytest.mark.parametrize("yaw", [0.0, 1.0])
def test_static_reaction_torque_matches_the_core_delta_model(yaw):
    p_D = (0.05, 0.0, -0.18)
    st, out = run_streams(["duration=3.0", *CALM, f"trajectory.vehicle.yaw={yaw}",
                            _arm("platform", p_D)])
    assert st == 0
    arm = out["arm"]
    k = during(arm, 2.0)  # the last second, settled
    g, m = dq.DeltaGeometry(), dq.DeltaInertia(payload_mass=0.025)
    r = dq.delta.base_reaction(g, m, np.array([p_D]), np.zeros((1, 3)), np.zeros((1, 3)))
    tau_B = r.torque_D[0] + np.cross(dq.QuadParams().delta_mount_B, r.force_D[0])
    assert abs(tau_B[1]) > 0.03  # 0.037 N m: the platform 50 mm forward
    assert col(arm, "tau_m_y")[k].mean() == pytest.approx(tau_B[1], rel=0.03)
    assert col(arm, "f_m_z")[k].mean() == pytest.approx(r.force_D[0][2], rel=0.02)
    assert abs(col(arm, "tau_m_x")[k].mean()) < 0.002
    # end effector in W: airframe position + R_WB (mount + p_D), the servos' sag within 5 mm
    tr = out["truth"]
    ee = np.array([col(arm, f"ee_{a}")[-1] for a in "xyz"])
    q = tr[1][-1, 7:11]
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, q)
    R = R.reshape(3, 3)
    expect = tr[1][-1, 1:4] + R @ (np.array(dq.QuadParams().delta_mount_B) + p_D)
    assert np.linalg.norm(ee - expect) < 0.005


def test_disturbance_torque_step_and_the_l1_rejecting_it():
    peaks = {}
    for kind in ("baseline", "ctf_l1"):
        st, out = run_streams(["duration=4.0", *CALM, f"controller.kind={kind}", "disturbance.t=2.0",
                               "disturbance.torque_B=[0.0196, 0, 0]"])
        assert st == 0
        arm = out["arm"]
        dt = float(np.diff(col(arm, "t"))[0])
        dist = col(arm, "dist_x")
        assert at(arm, "dist_x", 2.0 - dt) == 0.0 and at(arm, "dist_x", 2.0) == 0.0196 and dist[-1] == 0.0196
        roll = col(arm, "roll")
        assert np.abs(roll[during(arm, 1.0, 2.0)]).max() < 1e-6  # calm before the step
        peaks[kind] = np.abs(roll[during(arm, 2.0)]).max()
        if kind == "ctf_l1":  # the L1's torque settles against the step
            tel = out["telemetry"]
            assert col(tel, "torque_l1_x")[during(tel, 3.5)].mean() == pytest.approx(-0.0196, rel=0.2)
    assert peaks["baseline"] > 0.03  # 2 gf at 0.1 m tilts the PID-only vehicle by > 1.7 deg
    assert peaks["ctf_l1"] < 0.3 * peaks["baseline"]
    with pytest.raises(ScenarioError, match="duration"):
        load_scenario(HOVER, ["disturbance.duration=0"])


def test_disturbance_with_a_duration_ends():
    st, out = run_streams(["duration=1.0", *CALM, "disturbance.t=0.2", "disturbance.duration=0.3",
                           "disturbance.torque_B=[0, 0.01, 0]"])
    arm = out["arm"]
    dt = float(np.diff(col(arm, "t"))[0])
    assert at(arm, "dist_y", 0.2 - dt) == 0 and at(arm, "dist_y", 0.2) == 0.01
    assert at(arm, "dist_y", 0.5 - dt) == 0.01 and at(arm, "dist_y", 0.5) == 0


@pytest.mark.parametrize("arm", ["delta", "serial"])
def test_payload_released_and_grasped_at_run_time(arm):
    extra = []
    if arm == "serial":
        extra = ["arm=serial", _arm("joints", (0.0, 0.6149566, 1.91167945))]
    plants = []
    st, out = run_streams(["duration=2.5", *CALM, *extra,
                           "payload.events=[{t = 0.8, action = 'release'}, {t = 0.82, action = 'grasp'}, "
                           "{t = 1.4, action = 'release'}]"], plant_out=plants)
    assert st == 0
    arm = out["arm"]
    fz = col(arm, "f_m_z")
    w = 0.025 * 9.81
    held, regrasped, released = (fz[during(arm, 0.3, 0.8)].mean(), fz[during(arm, 1.0, 1.4)].mean(),
                                 fz[during(arm, 2.0)].mean())
    # the arm no longer carries it (the vehicle accelerating in z moves the figure by up to ~25 %)
    assert released - held == pytest.approx(w, rel=0.3)
    assert regrasped == pytest.approx(held, abs=0.3 * w)
    d = plants[0].data
    assert d.body("payload").xpos[2] < 0.1  # it fell to the floor after the last release
    assert d.site("end_effector").xpos[2] > 0.6


def test_detached_payload_rests_where_told():
    plants = []
    st, out = run_streams(["duration=0.5", *CALM, "payload.attached=false", "payload.position=[0.4, 0.1, 0.012]"],
                          plant_out=plants)
    assert st == 0
    np.testing.assert_allclose(plants[0].data.body("payload").xpos, [0.4, 0.1, 0.012], atol=2e-3)
    assert plants[0].context.mass == pytest.approx(plants[0].total_mass)  # nothing unknown on board


def test_serial_arm_flies_and_its_ctf_halves_the_pitch_excursion():
    home, fwd = (0.0, 0.6149566, 1.91167945), (0.0, 0.2226993, 1.7162794)  # tool at x = 0, then 80 mm forward
    peaks = {}
    for kind in ("baseline", "ctf"):
        st, out = run_streams(["duration=2.0", *CALM, "arm=serial", f"controller.kind={kind}",
                               _arm("joints", home, fwd)])
        assert st == 0
        tr = out["truth"]
        np.testing.assert_allclose(tr[1][-1, 14:17], fwd, atol=0.03)  # RX-24F servos track the joints
        peaks[kind] = np.abs(col(out["arm"], "pitch")).max()
        assert np.abs(col(out["arm"], "tau_m_y")).max() > 0.05  # the arm's reaction is there
    assert peaks["ctf"] < 0.7 * peaks["baseline"]


def test_serial_scenario_file_holds_the_tool_where_it_says():
    from sim_helpers import ROOT

    scen = ROOT / "scenarios" / "hover_serial.toml"
    st, out = run_streams(["duration=1.0", "trajectory.settle=0.0"], scenario=scen)
    assert st == 0
    arm = out["arm"]
    ee = np.array([col(arm, f"ee_{a}")[-1] for a in "xyz"])
    pos = out["truth"][1][-1, 1:4]
    mount = np.array(dq.QuadParams().delta_mount_B)
    np.testing.assert_allclose(ee - pos, mount + [0.0, 0.0, -0.18], atol=0.01)  # the tool 0.18 m below D
    assert load_scenario(scen).arm == "serial" and load_scenario(HOVER, ["arm=none"]).arm == "none"


def test_ctf_model_reaction_against_the_truth_and_the_unknown_payload():
    """The controller's model (telemetry ctf_arm_y, payload 0) against MuJoCo's tau_m_y
    while the platform moves 80 mm forward in 1 s and rests there: without a payload they
    agree; the 25 g payload the controller does not know is the gap m g x."""
    move = _arm("platform", (0.0, 0.0, -0.18), (0.08, 0.0, -0.18))
    gap = {}
    for pm in (0.0, 0.025):
        st, out = run_streams(["duration=3.0", *CALM, "controller.kind=ctf", f"payload.mass={pm}", move])
        assert st == 0
        arm, tel = out["arm"], out["telemetry"]
        truth, model = col(arm, "tau_m_y"), col(tel, "ctf_arm_y")
        gap[pm] = truth[during(arm, 2.5)].mean() - model[during(tel, 2.5)].mean()
        if pm == 0.0:
            assert model[during(tel, 2.5)].mean() == pytest.approx(truth[during(arm, 2.5)].mean(), rel=0.05)  # 0.039
            dt_a, dt_c = (float(np.diff(col(x, "t"))[0]) for x in (arm, tel))
            n = int(round(0.02 / dt_a))  # 20 ms mean, sampled at the control rate
            filt = np.convolve(truth, np.ones(n) / n, "same")[::int(round(dt_c / dt_a))]
            rms = lambda x: np.sqrt(np.mean(x**2))  # noqa: E731
            mv = during(tel, 0.5, 1.5)  # during the move
            assert rms(filt[mv] - model[mv]) < 0.3 * rms(model[mv])
    assert abs(gap[0.0]) < 0.003
    assert gap[0.025] == pytest.approx(0.025 * 9.81 * 0.08, rel=0.25)


def test_rigid_payload_loads_the_airframe_as_the_welded_one():
    """A payload that never leaves the end effector is a rigid child of the platform in the
    flight model (deltaquad.sim.plant.payload_moves: 6 dof and the weld's 6 rows fewer), as on
    the validation stand (test_dynamics_mujoco: within 0.35 / 0.73 % of the fine truth). The
    welded free payload, needed only when it can leave, adds the weld's compliance (time
    constant 4 ms): in hover both load the airframe alike (2.3e-7 of the vertical force; the
    bound is 1e-5), and during a fast platform
    move (60 mm in 0.3 s, ideal servos) the welded one's reaction torque is 2.7 % RMS off the
    rigid one's. The logged payload pose follows the end effector either way."""
    from deltaquad.sim.controller import attach, load_controller
    from deltaquad.sim.mjcf import total_mass
    from deltaquad.sim.plant import build_model, build_plant
    from deltaquad.sim.port import STREAMS

    s = load_scenario(HOVER, ["duration=1.2", *CALM, "servo.ideal=true",
                              _arm("platform", (0.0, 0.0, -0.18), (0.06, 0.03, -0.15), t=0.5, duration=0.3)])
    out = {}
    for free in (False, True):
        model = build_model(s, free_payload=free)
        assert (mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_EQUALITY, "payload_grasp") >= 0) == free
        p = build_plant(s, model)
        attach(p.sim, load_controller(s.controller.kind, s.controller.entry, p.context, spec=s.controller))
        n = int(round(s.sim_duration / float(model.opt.timestep)))
        p.sim.reserve_logs(n)
        p.sim.reset(p.hover_omega)
        assert p.sim.run(n) == 0
        assert p.context.mass == pytest.approx(total_mass("delta", dq.DeltaInertia(payload_mass=0.0), dq.QuadParams()),
                                               rel=1e-12)  # the payload is unknown to the controller either way
        assert p.total_mass == pytest.approx(total_mass("delta", dq.DeltaInertia(payload_mass=0.025), dq.QuadParams()))
        out[free] = {name: (p.sim.columns(i), p.sim.take(i)) for i, name in enumerate(STREAMS)}
    rms = lambda x: float(np.sqrt(np.mean(np.square(x))))  # noqa: E731
    hover, move = during(out[True]["arm"], 0.2, 0.5), during(out[True]["arm"], 0.4, 1.2)
    rigid_fz, welded_fz = col(out[False]["arm"], "f_m_z")[hover].mean(), col(out[True]["arm"], "f_m_z")[hover].mean()
    # in a steady hover the weld carries the payload's weight statically: measured 2.3e-7 relative
    assert rigid_fz == pytest.approx(welded_fz, rel=1e-5)
    # the welded payload's lag (the weld's compliance) makes the difference, not noise: the run
    # is calm (perfect sensors, no wind), and over the default seed and seeds 2-7 the RMS
    # difference is 2.728-2.745 % of the rigid payload's torque about x and 2.692-2.708 % about
    # y (std 0.006 points); 3 % is 0.26 points (40 std) above the largest
    for c in ("tau_m_x", "tau_m_y"):
        rigid, welded = col(out[False]["arm"], c)[move], col(out[True]["arm"], c)[move]
        assert rms(welded) > 0.01  # the move loads the airframe (N m)
        assert 0.025 * rms(rigid) < rms(rigid - welded) < 0.03 * rms(rigid), c
    for free in (False, True):
        arm = out[free]["arm"]
        pay = np.column_stack([col(arm, f"payload_p{a}") for a in "xyz"])
        ee = np.column_stack([col(arm, f"ee_{a}") for a in "xyz"])
        assert np.abs(pay - ee).max() < 2e-3, free


def test_flight_model_without_actuators_flies_bit_for_bit_as_with_them():
    """The flight model leaves out the rotor and servo actuators (the plant applies the rotor
    wrench and the servo torques itself and zeroes those actuators' gains): the same run on
    the model with them gives the same figures, bit for bit."""
    from deltaquad.sim.mjcf import robot_model
    from deltaquad.sim.params import PhysicsOptions
    from deltaquad.sim.plant import build_model
    from deltaquad.sim.runner import run_scenario

    s = load_scenario(HOVER, ["duration=1.5"])
    with_act = robot_model("delta", dq.DeltaGeometry(), dq.DeltaInertia(payload_mass=s.payload.mass),
                           vehicle=s.vehicle, options=PhysicsOptions(timestep=s.physics.timestep), free_payload=False)
    without = build_model(s)
    assert with_act.nu == 7 and without.nu == 0
    a, b = run_scenario(s, model=with_act), run_scenario(s, model=without)
    assert a["termination"] == b["termination"] == "completed"
    for k in a:
        if k not in ("wall_time_s", "real_time_factor"):
            assert a[k] == b[k], k
