"""The simulator in closed loop (C++ stepping loop, every model on) with the test-only
hover controller: bounded hover, energy balance from the log, state of charge vs.
capacity, reproducibility, clean ends (empty battery, crash), logs readable after a
killed run, payload release and grasp, schedule rates, perfect-sensor switch."""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import mujoco
import numpy as np
import pyarrow.parquet as pq
import pytest

from deltaquad.sim.controller import attach
from deltaquad.sim.logio import read_stream_numpy
from deltaquad.sim.plant import build_plant
from deltaquad.sim.port import STREAMS
from deltaquad.sim.runner import run_scenario
from deltaquad.sim.scenario import ScenarioError, load_scenario, scenario_from_dict

import hover_controller

ROOT = Path(__file__).resolve().parents[2]
HOVER = Path(__file__).resolve().parent / "data" / "hover_now.toml"  # scenarios/hover.toml, no settle
PY_CTRL = ["controller.kind=python", "controller.entry=hover_controller:factory"]


def hover(overrides=()):
    return load_scenario(HOVER, PY_CTRL + list(overrides))


@pytest.fixture(scope="module")
def hover30(tmp_path_factory):
    out = tmp_path_factory.mktemp("hover30")
    s = hover()
    assert s.duration == 30.0
    m = run_scenario(s, out)
    return s, m, out


def test_hover_30s_all_models_bounded(hover30):
    s, m, out = hover30
    assert m["termination"] == "completed"
    assert m["sim_time_s"] == pytest.approx(30.0)
    assert m["max_position_error_m"] < 0.10
    assert m["rms_attitude_error_deg"] < 2.0
    assert m["mujoco_warnings"] == 0
    assert m["radio_packets_lost"] > 0  # the link loses packets, the vehicle keeps flying
    saved = json.loads((out / "metrics.json").read_text())
    for key in ("sim_time_s", "wall_time_s", "max_position_error_m", "rms_attitude_error_deg", "energy_used_J",
                "battery_voltage_min_V", "radio_packets_lost"):
        assert key in saved
    truth = read_stream_numpy(out, "truth")
    err = np.sqrt(truth["px"] ** 2 + truth["py"] ** 2 + (truth["pz"] - 1.0) ** 2)
    assert err.max() == pytest.approx(m["max_position_error_m"], rel=1e-9)


def test_energy_is_the_integral_of_v_i_and_soc_follows_capacity(hover30):
    s, m, out = hover30
    b = read_stream_numpy(out, "battery")
    dt = np.diff(b["t"], prepend=0.0)
    dt[0] = b["t"][1] - b["t"][0]
    e_vi = float(np.sum(b["voltage"] * b["current"] * dt))
    assert m["energy_used_J"] == pytest.approx(e_vi, rel=0.01)
    charge = float(np.sum(b["current"] * dt))
    assert m["soc_start"] - m["soc_end"] == pytest.approx(charge / (3600 * s.battery.capacity_Ah), rel=0.01)
    assert b["voltage"].min() == pytest.approx(m["battery_voltage_min_V"])
    # the motors' current is what the battery carries, plus avionics (no servos here)
    mot = read_stream_numpy(out, "motors")
    sv = read_stream_numpy(out, "servo")
    np.testing.assert_allclose(b["current"], mot["current"] + sv["current"] + s.battery.avionics_current, rtol=1e-12)


def test_each_stream_at_its_own_rate(hover30):
    s, m, out = hover30
    phys = 1.0 / s.physics.timestep  # truth, motors, battery and servo at the physics rate by default
    assert s.logging.truth_hz == s.logging.motors_hz == s.logging.battery_hz == phys
    expect = {"truth": phys, "motors": phys, "battery": phys, "servo": phys, "air": 100, "imu": s.imu.rate_hz,
              "estimate": s.rates.control_hz, "control": s.rates.control_hz, "radio": s.radio.rate_hz}
    for name, hz in expect.items():
        t = read_stream_numpy(out, name)["t"]
        assert len(t) == round(30.0 * hz), name
        np.testing.assert_allclose(np.diff(t), 1 / hz, rtol=1e-6, err_msg=name)
    mc = read_stream_numpy(out, "mocap")
    np.testing.assert_allclose(mc["t"] - mc["t_meas"], s.mocap.latency, atol=1e-9)
    assert m["log_rows_dropped"] == {}


def test_estimator_tracks_truth(hover30):
    s, m, out = hover30
    est = read_stream_numpy(out, "estimate")
    truth = read_stream_numpy(out, "truth")
    idx = np.searchsorted(truth["t"], est["t"])
    e = np.sqrt(sum((est[f"p{a}"] - truth[f"p{a}"][idx]) ** 2 for a in "xyz"))
    assert np.sqrt(np.mean(e**2)) < 0.005


def _logs(out):
    return {n: read_stream_numpy(out, n) for n in STREAMS if any((Path(out) / "log" / n).glob("part-*"))}


def test_bit_for_bit_reproducible(tmp_path):
    s = hover(["duration=1.5", "seed=3"])
    run_scenario(s, tmp_path / "a")
    run_scenario(s, tmp_path / "b")
    run_scenario(hover(["duration=1.5", "seed=4"]), tmp_path / "c")
    a, b, c = _logs(tmp_path / "a"), _logs(tmp_path / "b"), _logs(tmp_path / "c")
    for name in a:
        for col in a[name]:
            assert np.array_equal(a[name][col], b[name][col], equal_nan=True), (name, col)
    assert not np.array_equal(a["imu"]["gx"], c["imu"]["gx"])


def test_perfect_sensors_switch(tmp_path):
    run_scenario(hover(["duration=0.5", "sensors.perfect=true"]), tmp_path)
    est = read_stream_numpy(tmp_path, "estimate")
    truth = read_stream_numpy(tmp_path, "truth")
    idx = np.searchsorted(truth["t"], est["t"])
    for a in "xyz":
        np.testing.assert_array_equal(est[f"p{a}"], truth[f"p{a}"][idx])


def test_empty_battery_ends_the_flight_cleanly(tmp_path):
    m = run_scenario(hover(["battery.soc_initial=0.004", "duration=20"]), tmp_path)
    assert m["termination"] == "battery_empty"
    assert m["sim_time_s"] < 20
    assert m["soc_end"] <= 0.0 or m["battery_voltage_end_V"] < 3 * 3.3
    b = read_stream_numpy(tmp_path, "battery")
    assert b["t"][-1] == pytest.approx(m["sim_time_s"] - 1e-3, abs=1.5e-3)
    assert json.loads((tmp_path / "metrics.json").read_text())["termination"] == "battery_empty"


def test_crash_ends_the_flight_cleanly(tmp_path):
    class Off:
        def step(self, inp, out):
            out[:4] = 0.0

    m = run_scenario(hover(["duration=10", "payload.mass=0", "arm=\"none\""]), tmp_path, controller=Off())
    assert m["termination"] == "crashed"
    assert 0.3 < m["sim_time_s"] < 1.0  # ~0.45 s to fall 0.9 m


def test_log_of_a_killed_run_is_readable(tmp_path):
    code = ("import sys; sys.path.insert(0, %r)\n"
            "from deltaquad.sim.scenario import load_scenario\n"
            "from deltaquad.sim.runner import run_scenario\n"
            "s = load_scenario(%r, %r)\n"
            "run_scenario(s, %r)\n") % (str(Path(__file__).parent), str(HOVER),
                                       PY_CTRL + ["duration=600", "logging.chunk_s=0.2", "logging.part_s=0.2",
                                                 "logging.part_wall_s=inf"], str(tmp_path))
    proc = subprocess.Popen([sys.executable, "-c", code])
    try:
        deadline = time.time() + 60
        while time.time() < deadline and not (tmp_path / "log" / "truth" / "part-00003.parquet").exists():
            time.sleep(0.05)
        time.sleep(0.1)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    assert not (tmp_path / "metrics.json").exists()
    truth = read_stream_numpy(tmp_path, "truth")
    assert truth["t"][-1] >= 0.79  # at least four whole parts of 0.2 s (one chunk each, by simulated time only)
    parts = sorted((tmp_path / "log" / "truth").glob("part-*.parquet"))
    assert [p.name for p in parts] == [f"part-{k:05d}.parquet" for k in range(len(parts))]
    assert {pq.read_table(p).num_rows for p in parts} == {round(0.2 * 500)}  # 0.2 s of 500 Hz rows each
    assert np.all(np.diff(truth["t"]) > 0)
    bat = read_stream_numpy(tmp_path, "battery")
    assert bat["t"][-1] >= 0.79


def _payload_rel(plant):
    m, d = plant.model, plant.data
    af = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "airframe")
    pl = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "payload")
    R = d.xmat[af].reshape(3, 3)
    return R.T @ (d.xpos[pl] - d.xpos[af]), d.xpos[pl].copy()


def _run_plant(s, seconds):
    plant = build_plant(s)
    attach(plant.sim, hover_controller.factory(plant.context))
    plant.sim.reserve_logs(int(seconds * 1000) + 10)
    plant.sim.reset(plant.hover_omega)
    return plant


def test_payload_release_and_grasp():
    s = hover(["arm=\"none\"", "payload.events=[{t = 0.5, action = \"release\"}, {t = 0.6, action = \"grasp\"}]"])
    plant = _run_plant(s, 3)
    rel0, _ = _payload_rel(plant)
    assert plant.sim.run(550) == 0
    mujoco.mj_forward(plant.model, plant.data)
    rel_release, _ = _payload_rel(plant)
    assert rel_release[2] < rel0[2] - 1e-3  # falling away from the airframe
    assert plant.sim.run(60) == 0  # grasped at 0.6 s
    mujoco.mj_forward(plant.model, plant.data)
    rel_grasp, _ = _payload_rel(plant)
    assert plant.sim.run(1400) == 0
    mujoco.mj_forward(plant.model, plant.data)
    rel_end, _ = _payload_rel(plant)
    assert rel_grasp[2] < rel0[2] - 0.02  # held lower than it started
    np.testing.assert_allclose(rel_end, rel_grasp, atol=2e-3)  # and held there


def test_released_payload_drops_to_the_floor():
    s = hover(["arm=\"none\"", "payload.events=[{t = 0.2, action = \"release\"}]"])
    plant = _run_plant(s, 2)
    assert plant.sim.run(2000) == 0
    _, pos = _payload_rel(plant)
    assert pos[2] < 0.05


def test_rates_must_divide_the_physics_rate():
    with pytest.raises(ScenarioError, match=r"imu.rate_hz = 300 Hz is invalid: must divide the physics rate"):
        build_plant(scenario_from_dict({"imu": {"rate_hz": 300.0}}))


def test_rms_attitude_error_definition(hover30):
    s, m, out = hover30
    truth = read_stream_numpy(out, "truth")
    ang = 2 * np.arccos(np.clip(np.abs(truth["qw"]), 0, 1))
    assert m["rms_attitude_error_deg"] == pytest.approx(math.degrees(np.sqrt(np.mean(ang**2))), rel=1e-6)
    # the peak over every physics tick bounds the logged samples' peak and is close to it (1 kHz log)
    assert m["max_attitude_error_deg"] == pytest.approx(math.degrees(ang.max()), rel=1e-6)


def test_delta_hover_servos_hold_and_draw_current(tmp_path):
    """The Delta model of deltaquad.sim.mjcf in the loop: RX-24F torques on the actuated
    joints, the pack carries motors + servos + avionics."""
    s = hover(["duration=3"])
    assert s.arm == "delta"
    m = run_scenario(s, tmp_path)
    assert m["termination"] == "completed" and m["mujoco_warnings"] == 0
    assert m["max_position_error_m"] < 0.10
    sv = read_stream_numpy(tmp_path, "servo")
    for i in range(3):
        assert np.ptp(sv[f"theta{i}"]) < 0.01  # arm at rest within ~2 servo steps
        assert np.all(np.abs(sv[f"torque{i}"]) <= 2.6 * 12.6 / 12)
    b = read_stream_numpy(tmp_path, "battery")
    mot = read_stream_numpy(tmp_path, "motors")
    np.testing.assert_allclose(b["current"], mot["current"] + sv["current"] + s.battery.avionics_current, rtol=1e-12)


def test_reference_is_the_setpoint_table_interpolated_at_any_time_order():
    """Sim::reference walks from the segment it found last (no scan of the table per tick):
    queried forwards, backwards and at random times it gives the setpoint table's linear
    interpolation (position, yaw, arm), held at the ends."""
    from deltaquad.sim.plant import build_plant
    from deltaquad.sim.scenario import load_scenario

    s = load_scenario(ROOT / "scenarios" / "ch6" / "6.5-ctf_l1.toml", ["duration=6.0"])
    p = build_plant(s)
    tab = p.setpoints
    assert len(tab) > 40  # many segments: the walk matters
    rng = np.random.default_rng(3)
    ts = np.concatenate([np.linspace(-1.0, tab[-1, 0] + 1.0, 400), np.linspace(tab[-1, 0] + 1.0, -1.0, 400),
                         rng.uniform(-1.0, tab[-1, 0] + 1.0, 400), tab[:, 0]])
    for t in ts:
        pos, yaw, arm = p.sim.reference(float(t))
        want = [np.interp(t, tab[:, 0], tab[:, c]) for c in (1, 2, 3, 7, 8, 9, 10)]
        np.testing.assert_allclose([*pos, yaw, *arm], want, rtol=0, atol=1e-12, err_msg=f"t = {t}")
