"""The core FlightController in the simulator: the C++ port
(plant/include/dqp/flight_controller_port.hpp) against its Python reference
(fc_port_reference.py) step for step, the controller kinds and
switches, the telemetry stream, NaN safety of the port."""

import math

import numpy as np
import pytest

from deltaquad import _plant
from deltaquad.control.params import FlightControllerParams
from deltaquad.sim.controller import CppFlightController, attach, load_controller
from deltaquad.sim.plant import build_plant
from deltaquad.sim.port import INPUT_FIELDS, STREAMS
from deltaquad.sim.runner import run_scenario
from deltaquad.sim.scenario import ControllerSpec, ScenarioError, load_scenario

from fc_port_reference import ReferenceFlightController, reference_for
from sim_helpers import HOVER, run_streams
# the telemetry columns a host controller fills; the mcu_* ones (processor in the loop) stay NaN
HOST = [i for i, c in enumerate(_plant.TELEMETRY_COLUMNS) if not c.startswith("mcu_")]
MCU = [i for i, c in enumerate(_plant.TELEMETRY_COLUMNS) if c.startswith("mcu_")]


def _tee_run(kind: str, arm: str = "delta", duration: float = 0.6, extra=()):
    """Closed loop on the Python reference, the C++ port fed the same inputs every step."""
    ov = [f"duration={duration}", f"controller.kind={kind}", f"arm={arm}", *extra]
    if arm == "serial":
        ov.append("trajectory.arm={joints = [0.0, 1.2, 0.6]}")
    s = load_scenario(HOVER, ov)
    plant = build_plant(s)
    py = reference_for(s.controller, plant.context)
    cpp = load_controller(kind, "", plant.context, spec=s.controller).port()
    diffs, outs, tdiffs = [], [], []
    row = np.zeros(len(_plant.TELEMETRY_COLUMNS))

    class Tee:
        def reset(self):
            py.reset()
            cpp.reset()

        def step(self, inp, out):
            o2 = out.copy()
            py.step(inp, out)
            cpp.step(inp, o2)
            diffs.append(np.max(np.abs(out - o2)))
            outs.append(out.copy())
            assert py.telemetry_row(row)
            tdiffs.append(np.max(np.abs(row - np.asarray(cpp.telemetry()))[HOST]))

    attach(plant.sim, Tee())
    n = int(round(duration / plant.model.opt.timestep))
    plant.sim.reserve_logs(n)
    plant.sim.reset(plant.hover_omega)
    assert plant.sim.run(n) == 0
    assert max(tdiffs) <= 1e-12  # the telemetry rows agree too
    return np.array(diffs), np.array(outs), cpp


@pytest.mark.parametrize("kind,extra", [("baseline", ()), ("ctf_l1", ()),
                                        ("ctf_l1", ("controller.ee_hold=true", "controller.ctf_model=thesis"))])
def test_cpp_port_matches_python_reference_on_the_delta(kind, extra):
    d, outs, _ = _tee_run(kind, extra=extra)
    assert len(d) == 300  # 0.6 s at 500 Hz
    assert d.max() <= 1e-12
    assert np.ptp(outs[:, :4]) > 1e-4  # the commands moved: the comparison is not on constants


def test_cpp_port_matches_python_reference_on_the_serial_arm_with_its_ctf():
    d, outs, cpp = _tee_run("ctf", arm="serial", duration=0.3)
    assert d.max() <= 1e-12
    tm = dict(zip(_plant.TELEMETRY_COLUMNS, cpp.telemetry()))
    assert int(tm["flags"]) & (1 << 7)  # kFlagCtfExternal: the serial-arm model ran
    assert abs(tm["ctf_arm_y"]) > 1e-3  # the arm held out forward pitches the airframe


def test_kinds_select_the_parts():
    assert ControllerSpec(kind="baseline").switches()["enable_ctf"] is False
    assert ControllerSpec(kind="ctf").switches() == {"enable_ctf": True, "enable_l1": False,
                                                     "enable_position": True, "enable_ee_hold": False,
                                                     "enable_preview": False, "enable_servo_feedback": False,
                                                     "enable_payload_estimate": False, "enable_force_ff": False,
                                                     "enable_com_hold": False}
    assert ControllerSpec(kind="ctf_l1", com_hold=True).switches()["enable_com_hold"] is True
    with pytest.raises(ScenarioError, match="com_hold"):
        load_scenario(HOVER, ["controller.com_hold=1"])
    assert ControllerSpec(kind="ctf_l1", preview=True).switches()["enable_preview"] is True
    with pytest.raises(ScenarioError, match="preview"):
        load_scenario(HOVER, ["controller.preview=1"])
    assert ControllerSpec(kind="ctf_l1", l1=False).switches()["enable_l1"] is False
    assert ControllerSpec(kind="baseline", ctf=True).switches()["enable_ctf"] is True
    with pytest.raises(ScenarioError, match="ctf_model"):
        load_scenario(HOVER, ["controller.ctf_model=exact"])
    with pytest.raises(ScenarioError, match="l1 = 1"):
        load_scenario(HOVER, ["controller.l1=1"])


def test_telemetry_stream_parts_sum_to_the_command():
    st, out = run_streams(["duration=1.0", "controller.kind=ctf_l1"])
    assert st == 0
    c, tm = out["telemetry"]
    assert c[0] == "t" and c[1:] == list(_plant.TELEMETRY_COLUMNS)
    assert len(tm) == 500  # control rate
    col = {n: tm[:, i] for i, n in enumerate(c)}
    for ax in "xyz":
        total = col[f"torque_baseline_{ax}"] + col[f"torque_ff_{ax}"] + col[f"torque_l1_{ax}"]
        np.testing.assert_allclose(col[f"torque_cmd_{ax}"], total, atol=1e-12)
    assert np.abs(col["torque_l1_x"]).max() > 0  # the L1 is on
    assert np.isfinite(tm[:, 1:][:, HOST]).all() and np.isnan(tm[:, 1:][:, MCU]).all()
    # the baseline kind: no feedforward, no adaptive part
    st, out = run_streams(["duration=0.4", "controller.kind=baseline"])
    c, tm = out["telemetry"]
    i_ff, i_l1 = c.index("torque_ff_x"), c.index("torque_l1_y")
    assert np.abs(tm[:, i_ff]).max() == 0 and np.abs(tm[:, i_l1]).max() == 0


def test_python_controllers_log_nan_telemetry_unless_they_fill_it():
    st, out = run_streams(["duration=0.1", "controller.kind=python", "controller.entry=hover_controller:factory"])
    assert st == 0
    assert np.isnan(out["telemetry"][1][:, 1:]).all()
    s = load_scenario(HOVER, ["duration=0.1", "controller.kind=ctf_l1"])
    from deltaquad.sim.runner import run_scenario

    rows = []

    class Rec(ReferenceFlightController):
        def telemetry_row(self, row):
            ok = super().telemetry_row(row)
            rows.append(row.copy())
            return ok

    plant = build_plant(s)
    run_scenario(s, controller=Rec(plant.context, reference_for(s.controller, plant.context).params))
    tm = np.array(rows)
    assert len(tm) == 50 and np.isfinite(tm[:, HOST]).all()
    assert np.abs(tm[:, _plant.TELEMETRY_COLUMNS.index("thrust_cmd")]).min() > 5


def test_port_is_nan_safe_and_clips_the_esc_command():
    s = load_scenario(HOVER, ["duration=0.1"])
    plant = build_plant(s)
    port = load_controller("ctf_l1", "", plant.context, spec=s.controller).port()
    inp = np.zeros(_plant.CONTROLLER_INPUT_SIZE)
    f = {k: slice(o, o + n) for k, (o, n) in INPUT_FIELDS.items()}
    inp[f["dt"]] = plant.context.control_dt
    inp[f["quat_WB"]] = [1, 0, 0, 0]
    inp[f["pos_W"]] = [0, 0, 1]
    inp[f["sp_pos_W"]] = [0, 0, 1]
    inp[f["sp_arm"]] = [0, 0, -0.18]
    inp[f["battery_V"]] = 12.0
    out = np.zeros(_plant.CONTROLLER_OUTPUT_SIZE)
    port.step(inp, out)
    hover_u = out[:4].copy()
    assert np.all((hover_u > 0.2) & (hover_u < 0.9))
    # the same speed needs a larger command on a sagging pack: u ~ 1/V
    inp[f["battery_V"]] = 10.0
    port.step(inp, out)
    assert out[:4].mean() > hover_u.mean() * 1.1
    for bad in ("quat_WB", "pos_W", "omega_B", "sp_arm", "battery_V", "accel_B"):
        x = inp.copy()
        x[f[bad]] = math.nan
        port.step(x, out)
        assert np.isfinite(out).all() and (out[:4] >= 0).all() and (out[:4] <= 1).all(), bad
        if bad == "battery_V":  # the last finite voltage (10 V) stands in: the rotors keep turning
            assert out[:4].mean() > hover_u.mean() * 1.1
    inp[f["sp_arm"]] = [0.0, 0.0, -5.0]  # unreachable: the last joint command is held
    port.step(inp, out)
    assert np.isfinite(out[4:]).all()
    tm = dict(zip(_plant.TELEMETRY_COLUMNS, port.telemetry()))
    assert int(tm["flags"]) & (1 << 2)  # kFlagSetpointHold


def test_cpp_is_the_default():
    s = load_scenario(HOVER, ["duration=0.1"])
    plant = build_plant(s)
    assert isinstance(load_controller("baseline", "", plant.context, spec=s.controller), CppFlightController)
    assert "telemetry" in STREAMS and "arm" in STREAMS
    assert FlightControllerParams().enable_ctf  # the dataclass default is unchanged; kinds set the parts


def test_cpp_controller_runs_are_reproducible_bit_for_bit():
    runs = [run_streams(["duration=1.0", "controller.kind=ctf_l1", "seed=7"])[1] for _ in range(2)]
    for name in ("truth", "telemetry", "arm", "motors"):
        np.testing.assert_array_equal(runs[0][name][1], runs[1][name][1])
    other = run_streams(["duration=1.0", "controller.kind=ctf_l1", "seed=8"])[1]
    assert not np.array_equal(other["truth"][1], runs[0]["truth"][1])  # the seed matters (noise, wind, radio)


def test_end_effector_hold_moves_the_joints_to_hold_the_world_target():
    from sim_helpers import col

    st, out = run_streams(["duration=2.0", "controller.kind=ctf_l1", "controller.ee_hold=true"])
    assert st == 0
    flags = col(out["telemetry"], "flags").astype(int)
    assert ((flags >> 9) & 1).any()  # kFlagEeHeld
    assert np.ptp(col(out["control"], "goal0")[250:]) > 0.05  # the joints work against the vehicle's motion
    ee = out["arm"][1][-500:, 7:10].mean(axis=0)
    np.testing.assert_allclose(ee, [0.0, 0.0, 1.0 - 0.04 - 0.18], atol=0.05)  # sp_pos + mount + sp_arm


# a minimum-jerk vehicle move of 30 mm in x over 0.4 s: peak velocity 1.875 d/T = 0.141 m/s,
# peak acceleration 10/sqrt(3) d/T^2 = 1.083 m/s^2 (at tau = 0.211)
MOVE = "trajectory.vehicle.segments=[{t = 0.0, duration = 0.4, profile = 'min_jerk', position = [0.03, 0.0, 1.0]}]"


def test_cpp_port_matches_python_reference_with_reference_acceleration_and_correction_limit():
    d, outs, _ = _tee_run("ctf_l1", extra=("controller.ee_hold=true", "controller.ee_max_correction=0.01",
                                           "radio.loss=0.0", MOVE))
    assert d.max() <= 1e-12
    assert np.ptp(outs[:, :4]) > 1e-4


def test_trajectory_velocity_and_acceleration_reach_the_controller_input():
    s = load_scenario(HOVER, ["duration=0.6", "controller.kind=python", "controller.entry=hover_controller:factory",
                              "radio.loss=0.0", "radio.jitter=0.0", MOVE])
    plant = build_plant(s)
    seen = []
    acc = slice(*(lambda o, n: (o, o + n))(*INPUT_FIELDS["sp_acc_W"]))
    vel = slice(*(lambda o, n: (o, o + n))(*INPUT_FIELDS["sp_vel_W"]))

    class Rec:
        def step(self, inp, out):
            seen.append(np.concatenate([inp[vel], inp[acc]]))
            out[:4] = 0.5

    attach(plant.sim, Rec())
    plant.sim.reset(plant.hover_omega)
    plant.sim.run(int(round(0.6 / plant.model.opt.timestep)))
    a = np.array(seen)
    assert a[:, 0].max() == pytest.approx(1.875 * 0.03 / 0.4, rel=0.01)      # the trajectory's own velocity
    assert a[:, 3].max() == pytest.approx(10 / 3**0.5 * 0.03 / 0.16, rel=0.02)  # and acceleration
    assert a[:, 3].min() == pytest.approx(-10 / 3**0.5 * 0.03 / 0.16, rel=0.02)
    assert np.all(a[:, [1, 2, 4, 5]] == 0.0)
    assert np.all(a[-20:] == 0.0)  # after the move: at rest


def test_trajectory_fields_and_ee_max_correction_are_validated():
    with pytest.raises(ScenarioError, match=r"trajectory.vehicle.segments\[0\].position"):
        load_scenario(HOVER, ["trajectory.vehicle.segments=[{duration = 1.0, position = [0.0, 1.0]}]"])
    with pytest.raises(ScenarioError, match=r"trajectory.vehicle.segments\[0\].position"):
        load_scenario(HOVER, ["trajectory.vehicle.segments=[{duration = 1.0, position = [0.0, nan, 0.0]}]"])
    with pytest.raises(ScenarioError, match="ee_max_correction"):
        load_scenario(HOVER, ["controller.ee_max_correction=-0.01"])
    with pytest.raises(ScenarioError, match="ee_max_correction"):
        load_scenario(HOVER, ["controller.ee_max_correction=inf"])


def test_ee_max_correction_reaches_the_controller():
    s = load_scenario(HOVER, ["duration=0.1", "controller.kind=ctf_l1", "controller.ee_hold=true",
                              "controller.ee_max_correction=0.04"])
    c = load_controller(s.controller.kind, "", build_plant(s).context, spec=s.controller)
    assert c.params.ee_max_correction == 0.04 and c.params.native.ee_hold.max_correction == 0.04
    s = load_scenario(HOVER, ["duration=0.1", "controller.kind=ctf_l1"])
    c = load_controller(s.controller.kind, "", build_plant(s).context, spec=s.controller)
    assert c.params.native.ee_hold.max_correction == 0.0  # the core default: unlimited


def test_trajectory_feedforward_reaches_the_controller_command(tmp_path):
    """A [trajectory.feedforward] torque goes through the setpoint table and the radio into
    the command (the baseline kind: command = baseline + L1 + CTF + the sent torque)."""
    f = tmp_path / "ff.toml"
    f.write_text(f'base = "{HOVER.resolve()}"\nduration = 0.5\n\n[trajectory]\nsettle = 0.0\n\n'
                 "[trajectory.feedforward]\nt = [0.0, 0.1]\ntorque_B = [[0.0, 0.0, 0.0], [0.01, -0.02, 0.0]]\n"
                 "force_B = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]\n")
    s = load_scenario(f, ["controller.kind=baseline"])
    from deltaquad.sim.reference import setpoint_table

    tab = setpoint_table(s.trajectory, s.arm, 0.01, s.duration)
    assert tab.shape[1] == 20 and tab[-1, 14:17].tolist() == [0.01, -0.02, 0.0]
    assert np.interp(0.05, tab[:, 0], tab[:, 14]) == pytest.approx(0.005)
    st, out = run_streams(["controller.kind=baseline"], scenario=f)
    c, tm = out["telemetry"]
    col = {n: tm[:, i] for i, n in enumerate(c)}
    late = col["t"] > 0.2
    for ax, want in (("x", 0.01), ("y", -0.02), ("z", 0.0)):
        sent = col[f"torque_cmd_{ax}"] - col[f"torque_baseline_{ax}"] - col[f"torque_ff_{ax}"] - col[f"torque_l1_{ax}"]
        np.testing.assert_allclose(sent[late], want, atol=1e-9)
        assert abs(sent[0]) < 1e-9  # zero at the start of the table


def test_trajectory_feedforward_rejects_a_bad_table(tmp_path):
    f = tmp_path / "ff.toml"
    f.write_text(f'base = "{HOVER.resolve()}"\n\n[trajectory.feedforward]\nt = [0.0, 0.1]\n'
                 "torque_B = [[0.0, 0.0, 0.0]]\n")
    with pytest.raises(ScenarioError, match=r"trajectory.feedforward.torque_B has shape \(1, 3\): must be 2 rows"):
        load_scenario(f)
    f.write_text(f'base = "{HOVER.resolve()}"\n\n[trajectory.feedforward]\nt = [0.1, 0.1]\ntorque_B = [[0, 0, 0], [0, 0, 0]]\n')
    with pytest.raises(ScenarioError, match="strictly increasing"):
        load_scenario(f)
