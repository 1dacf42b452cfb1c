"""Fault injection: every shipped fault scenario flown by ``deltaquad faults``, each
outcome asserted (docs/robustness.md has the table), plus the fault table's validation."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from deltaquad.sim.fault_runs import default_dir
from deltaquad.sim.faults import KINDS, Fault
from deltaquad.sim.runner import HEALTH_FLAGS
from deltaquad.sim.scenario import ScenarioError, scenario_from_dict

ROOT = Path(__file__).resolve().parents[2]

# fault -> (outcome, detected by the flight code, max tilt bound [deg], max position error bound [m])
EXPECTED = {
    "servo_stall": ("survived", True, 5, 0.15),
    "servo_silent": ("survived", True, 5, 0.15),
    "imu_dropout": ("survived", True, 5, 0.15),
    "imu_stuck": ("survived", True, 5, 0.15),
    "mocap_loss": ("survived", True, 5, 0.15),
    "radio_blackout": ("survived", True, 10, 0.15),
    "battery_sag": ("landed", True, 5, 0.85),
    "motor_loss": ("survived", False, 10, 0.4),
    "payload_release": ("survived", False, 5, 0.15),
    "wind_gust": ("survived", False, 5, 0.15),
}


@pytest.fixture(scope="module")
def faults(tmp_path_factory):
    out = tmp_path_factory.mktemp("faults")
    r = subprocess.run([sys.executable, "-m", "deltaquad.cli", "faults", "--out", str(out)], cwd=ROOT,
                       capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, r.stdout + r.stderr  # 0: none lost
    return out, json.loads((out / "faults.json").read_text())


def test_every_fault_kind_has_a_scenario(faults):
    _, res = faults
    assert sorted(res) == sorted(KINDS) == sorted(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_fault_outcome(faults, name):
    out, res = faults
    r = res[name]
    outcome, detected, tilt, err = EXPECTED[name]
    assert r["outcome"] == outcome
    assert (r["detected_at_s"] is not None) == detected
    if detected:  # within half a second of the onset
        assert r["fault_t_s"] <= r["detected_at_s"] <= r["fault_t_s"] + 0.5 or name == "battery_sag"
    assert r["max_tilt_deg"] < tilt and r["max_position_error_m"] < err
    m = json.loads((out / name / "metrics.json").read_text())
    assert m["termination"] == ("landed" if outcome == "landed" else "completed")


def test_battery_sag_lands_before_the_cut_off(faults):
    out, res = faults
    r = res["battery_sag"]
    from deltaquad.sim.logio import read_stream_numpy

    b = read_stream_numpy(out / "battery_sag", "battery")
    assert b["voltage"].min() > 3 * 3.3 - 0.3  # never held below the cut-off long enough to die
    assert r["end_height_m"] < 0.35 and r["end_speed_ms"] < 0.2
    assert r["detected_at_s"] > r["fault_t_s"]  # the voltage takes seconds to sag


# fault -> (its health flag, detection delay bound after the onset [s]: the test's
# length (20 IMU samples; 10 fix or packet periods) plus the last arrival's latency; None:
# from the fault scenario's IMU rate, 20 samples + 5 ms)
LINK_DETECTIONS = {"imu_stuck": (HEALTH_FLAGS["imu_stuck"], None), "mocap_loss": (HEALTH_FLAGS["mocap_lost"], 0.125),
                   "radio_blackout": (HEALTH_FLAGS["radio_lost"], 0.125)}
HOLD, ARM_FROZEN, LANDING = HEALTH_FLAGS["hold"], HEALTH_FLAGS["arm_frozen"], HEALTH_FLAGS["landing"]


@pytest.mark.parametrize("name", sorted(LINK_DETECTIONS))
def test_lost_inputs_are_detected_and_held_through(faults, name):
    """A stuck IMU, lost motion capture, a radio blackout: detected by the health monitor
    in the time its test needs, the hold flown (arm frozen) while it lasts, rejoining the
    plan after; the detection in metrics.json's health_first_s."""
    out, res = faults
    from deltaquad.sim.logio import read_stream_numpy
    from deltaquad.sim.scenario import load_scenario

    bit, delay = LINK_DETECTIONS[name]
    if delay is None:
        from deltaquad import scenarios

        imu_hz = load_scenario(scenarios.find(f"faults/{name}")).imu.rate_hz
        delay = 20 / imu_hz + 0.005
    r = res[name]
    assert r["fault_t_s"] < r["detected_at_s"] <= r["fault_t_s"] + delay
    tel = read_stream_numpy(out / name, "telemetry")
    flags = np.nan_to_num(tel["flags"]).astype(np.int64)
    first = np.argmax((flags & bit) != 0)
    assert tel["t"][first] == r["detected_at_s"]
    hold = (flags & HOLD) != 0
    s = load_scenario(default_dir() / f"{name}.toml")
    end = s.settle + s.faults[0].t + s.faults[0].duration
    during = (tel["t"] >= r["detected_at_s"]) & (tel["t"] < end)
    assert hold[during].all() and (flags[during] & ARM_FROZEN).all()
    # released after the rejoin (the arm back at 1 rad/s: the thesis move turns it 0.67 rad), never to return
    after = tel["t"] > end + 1.0
    assert after.sum() > 100 and not hold[after].any() and not (flags[after] & (ARM_FROZEN | LANDING)).any()
    on = np.nonzero(hold)[0]
    assert hold[on[0]:on[-1] + 1].all()  # one hold, then the rejoin, then the plan
    m = json.loads((out / name / "metrics.json").read_text())
    key = {"imu_stuck": "imu_stuck", "mocap_loss": "mocap_lost", "radio_blackout": "radio_lost"}[name]
    assert m["health_first_s"][key] == r["detected_at_s"] and "hold" in m["health"]


def test_stalled_servo_freezes_the_arm(faults):
    out, _ = faults
    from deltaquad.sim.logio import read_stream_numpy

    tel = read_stream_numpy(out / "servo_stall", "telemetry")
    flags = np.nan_to_num(tel["flags"]).astype(np.int64)
    frozen = (flags & ARM_FROZEN) != 0
    assert frozen.any() and frozen[np.argmax(frozen):].all()  # once frozen, it stays frozen


@pytest.mark.parametrize("raw,msg", [
    ({"kind": "meteor"}, "Fault.kind = 'meteor' is invalid"),
    ({"kind": "motor_loss", "magnitude": 1.5}, r"magnitude = 1.5 is invalid: must be within \[0, 1\]"),
    ({"kind": "motor_loss", "index": 4}, r"index = 4 is invalid: must be within \[-1, 3\]"),
    ({"kind": "imu_dropout", "magnitude": 0.5}, "magnitude = 0.5 is invalid: must be absent"),
    ({"kind": "mocap_loss", "duration": 0.0}, "duration = 0.0 is invalid"),
    ({"kind": "wind_gust", "vector": [1, 0]}, "vector = .* is invalid"),
    ({"kind": "radio_blackout", "t": -1.0}, "t = -1.0 is invalid"),
    ({"kind": "motor_loss", "severity": 0.3}, "faults\\[0\\].severity is not a field of Fault"),
])
def test_bad_fault_tables_name_the_field(raw, msg):
    with pytest.raises(ScenarioError, match=msg):
        scenario_from_dict({"faults": [raw]})


def test_fault_defaults():
    assert Fault(kind="motor_loss").magnitude == 0.3
    assert math.isnan(Fault(kind="mocap_loss").magnitude)
    assert str(default_dir()).endswith("scenarios/faults")


def test_a_long_radio_blackout_lands(tmp_path):
    """Past the 2 s hold the health monitor lands: a 5 s blackout (the shipped one
    lasts 2 s and is ridden out) ends with the vehicle at rest on the floor.

    The termination is ``landed``, never ``completed``: the reference stays at the hover
    height while the landing descends at land_rate (0.5 m/s, dq::reference_health_params)
    from 1 m, so the vehicle is termination.overload_altitude_loss (0.5 m) below it 1 s into
    the landing and the plant ends the run termination.overload_time (1 s) later, at
    landing + 2 s plus the position loop's lag behind the ramp (0.11 s measured), about
    4.2 s into the 7 s experiment; the runner names an overload during a landing of the
    flight code ``landed``."""
    from deltaquad.scenarios import read
    from deltaquad.sim.fault_runs import classify
    from deltaquad.sim.runner import run_scenario

    raw = read(default_dir() / "radio_blackout.toml")
    raw["faults"][0]["duration"] = 5.0
    raw["duration"] = 7.0
    s = scenario_from_dict(raw, base_dir=default_dir(), name="radio_blackout_long")
    m = run_scenario(s, tmp_path / "r")
    r = classify(m, tmp_path / "r", s.settle)
    assert r["outcome"] == "landed" and m["termination"] == "landed"
    first = m["health_first_s"]
    assert s.settle < first["radio_lost"] <= s.settle + 0.125
    assert first["landing"] - first["radio_lost"] == pytest.approx(2.0, abs=0.01)  # the hold's 2 s, then land
    to_overload = s.termination.overload_altitude_loss / 0.5 + s.termination.overload_time
    assert to_overload < m["sim_time_s"] - first["landing"] < to_overload + 0.2
    assert m["sim_time_s"] < s.sim_duration - 2.0
    assert r["max_tilt_deg"] < 5  # the Delta centred for the touch-down (frozen 80 mm aside it tips over 27 deg)
