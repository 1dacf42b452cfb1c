"""Bad input, honest results: one test per case an adversarial user found handled poorly.

Library cases call the API; run cases fly short scenarios (0.3 ... 3 s of simulated time)
through ``deltaquad run`` or :func:`deltaquad.sim.runner.run_scenario`.
"""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import deltaquad as dq
from deltaquad.sim.runner import run_scenario
from deltaquad.sim.scenario import ScenarioError, load_scenario, scenario_from_dict

ROOT = Path(__file__).resolve().parents[2]
HOVER = ROOT / "scenarios" / "hover.toml"


def cli(*args, cwd=ROOT):
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).parent))
    return subprocess.run([sys.executable, "-m", "deltaquad.cli", *args], capture_output=True, text=True, env=env,
                          cwd=cwd, timeout=300)


def quiet(**over) -> dict:
    """A short, noise-free hover scenario as a dict (perfect sensors, no wind, no radio loss)."""
    raw = {"name": "t", "duration": 0.5, "seed": 3, "arm": "delta", "controller": {"kind": "baseline"},
           "sensors": {"perfect": True}, "radio": {"loss": 0.0}, "payload": {"mass": 0.025},
           "trajectory": {"settle": 0.0, "vehicle": {"position": [0, 0, 1.0]}, "arm": {"platform": [0, 0, -0.18]}}}
    for k, v in over.items():
        raw[k] = v
    return raw


# ------------------------------------------------------------------ silently wrong results

def test_ik_rejects_points_above_the_elbow_plane(geom):
    # the closure of every arm has a solution at z = +0.095 m, but FK of those angles is the
    # mirror point ~0.3 m below: IK must call it unreachable
    with pytest.raises(dq.UnreachableError) as e:
        dq.delta.inverse_kinematics(geom, [0.0, 0.0, 0.095])
    assert e.value.reason == "unreachable" and "assembly mode" in str(e.value)
    th = dq.delta.inverse_kinematics(geom, np.array([[0.0, 0.0, 0.095]]), strict=False, check_limits=False)
    assert np.isnan(th).all()
    # every point IK accepts (a grid through the whole reach, limits off) comes back under FK
    x = np.linspace(-0.3, 0.3, 31)
    z = np.linspace(-0.35, 0.35, 36)
    P = np.array(np.meshgrid(x, x[::3], z, indexing="ij")).reshape(3, -1).T
    th = dq.delta.inverse_kinematics(geom, P, strict=False, check_limits=False)
    ok = np.isfinite(th).all(axis=1)
    assert ok.sum() > 1000
    back = dq.delta.forward_kinematics(geom, th[ok], strict=False, check_limits=False)
    assert np.nanmax(np.abs(back - P[ok])) < 1e-9
    assert np.isfinite(back).all()


def test_overloaded_vehicle_is_not_completed(tmp_path):
    # 2 kg of payload on a 2.4 kgf vehicle: it cannot hold its setpoint
    s = scenario_from_dict(quiet(duration=3.0, payload={"mass": 2.0}))
    m = run_scenario(s, tmp_path / "r")
    assert m["termination"] == "overloaded"
    assert m["sim_time_s"] < 3.0
    # physical from t = 0: the rotors start at most at full speed, no 0 V, no kiloampere inrush
    from deltaquad.sim.logio import read_stream_numpy

    b = read_stream_numpy(tmp_path / "r", "battery")
    bp = s.battery
    assert b["voltage"][0] > 0.5 * bp.cells * max(bp.ocv)
    assert b["current"].max() < bp.cells * max(bp.ocv) / bp.resistance
    assert m["battery_voltage_min_V"] > 0.0


def test_overloaded_cli_exit_code(tmp_path):
    r = cli("run", str(HOVER), "--out", str(tmp_path / "o"), "--duration", "3", "--no-progress",
            "--set", "payload.mass=2.0", "--set", "sensors.perfect=true")
    assert r.returncode == 1, r.stderr
    assert json.loads((tmp_path / "o" / "metrics.json").read_text())["termination"] == "overloaded"
    assert "run: overloaded" in r.stdout


def test_unreachable_later_arm_point_is_an_error_at_load_naming_it():
    # a scripted arm point outside the workspace is known before the flight: the scenario
    # does not load (one mechanism: the trajectory's reach check), naming the point and its time
    traj = {"settle": 0.0, "vehicle": {"position": [0, 0, 1.0]},
            "arm": {"platform": [0, 0, -0.18],
                    "segments": [{"t": 0.4, "duration": 0.4, "profile": "linear", "platform": [0.4, 0, -0.18]}]}}
    with pytest.raises(ScenarioError) as e:
        run_scenario(scenario_from_dict(quiet(duration=1.2, trajectory=traj)))
    msg = str(e.value)
    import re

    t = float(re.search(r"at t = ([0-9.]+) s \(experiment time\)", msg).group(1))
    assert msg.startswith("trajectory.arm: the platform point") and 0.4 < t < 0.8, msg
    assert "outside the arm's workspace" in msg


def test_unreachable_first_arm_point_is_a_message(tmp_path):
    r = cli("run", str(HOVER), "--out", str(tmp_path / "o"), "--duration", "0.2", "--no-progress",
            "--set", "trajectory.arm.platform=[0.5,0,-0.18]")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "0.5" in r.stderr and "trajectory" in r.stderr, r.stderr


def test_battery_empty_ends_the_run_with_soc_at_zero_and_physical_current():
    s = scenario_from_dict(quiet(duration=2.0, battery={"soc_initial": 0.0005}))
    m = run_scenario(s)
    assert m["termination"] == "battery_empty"
    assert m["soc_end"] >= 0.0
    # the state of charge never goes negative, the current never beyond the pack's short circuit
    s2 = scenario_from_dict(quiet(duration=0.3, battery={"soc_initial": 0.0005}))
    bp = s2.battery
    i_short = bp.cells * max(bp.ocv) / bp.resistance
    m2 = run_scenario(s2)
    assert m2["soc_end"] >= 0.0 and m2["charge_used_C"] / max(m2["sim_time_s"], 1e-9) <= i_short


def test_battery_current_and_soc_bounded_by_the_pack(tmp_path):
    # a near-empty pack under a heavy load: soc stays >= 0, current <= OCV / R
    s = scenario_from_dict(quiet(duration=1.0, payload={"mass": 0.6}, battery={"soc_initial": 0.001}))
    run_scenario(s, tmp_path / "r")
    from deltaquad.sim.logio import read_stream_numpy

    b = read_stream_numpy(tmp_path / "r", "battery")
    bp = s.battery
    assert b["soc"].min() >= 0.0
    assert b["current"].max() <= bp.cells * max(bp.ocv) / bp.resistance + 1e-9
    assert b["voltage"].min() >= 0.0


def test_crash_is_crashed():
    # rotors whose top speed lifts a quarter of the weight: the airframe falls to the floor
    s = scenario_from_dict(quiet(duration=3.0, arm="none", vehicle={"omega_max": 500.0, "omega_min": 50.0},
                                 termination={"crash_height": 0.3}))
    m = run_scenario(s)
    assert m["termination"] == "crashed" and m["sim_time_s"] < 1.0


def test_sitting_on_the_floor_with_the_arm_is_overloaded():
    # the same rotors with the Delta: the arm props the airframe up above the crash height,
    # 0.78 m below its setpoint; that is not a completed hover
    s = scenario_from_dict(quiet(duration=3.0, vehicle={"omega_max": 500.0, "omega_min": 50.0}))
    m = run_scenario(s)
    assert m["termination"] == "overloaded" and m["sim_time_s"] < 3.0


def test_total_radio_loss_counts_every_packet():
    s = scenario_from_dict(quiet(duration=0.5, radio={"loss": 1.0}))
    m = run_scenario(s)
    assert m["radio_packets_sent"] == 50
    assert m["radio_packets_lost"] == 50


def test_rerun_into_existing_out_is_refused_unless_overwrite(tmp_path):
    out = tmp_path / "o"
    s = scenario_from_dict(quiet(duration=0.3))
    run_scenario(s, out)
    stale = out / "log" / "truth" / "part-00099.parquet"
    stale.write_bytes(b"old")
    with pytest.raises(ScenarioError, match="not empty.*--overwrite"):
        run_scenario(s, out)
    m = run_scenario(s, out, overwrite=True)
    assert not stale.exists() and m["termination"] == "completed"
    # a non-empty directory that is not a run is never cleared
    other = tmp_path / "mine"
    other.mkdir()
    (other / "thesis.tex").write_text("x")
    with pytest.raises(ScenarioError, match="does not look like a run"):
        run_scenario(s, other, overwrite=True)
    assert (other / "thesis.tex").exists()
    r = cli("run", str(HOVER), "--out", str(out), "--duration", "0.2", "--no-progress")
    assert r.returncode == 2 and "--overwrite" in r.stderr


@pytest.mark.parametrize("name,value", [("base_radius", 1e-77), ("upper_arm", 1e76), ("lower_arm", 1e-5),
                                        ("platform_radius", 50.0)])
def test_geometry_scales_within_physical_bounds(name, value):
    with pytest.raises(ValueError, match=rf"DeltaGeometry.{name} = .* must be within \[0.001, 10\] m"):
        dq.DeltaGeometry(**{name: value})


def test_geometry_must_close_its_chains():
    with pytest.raises(ValueError, match="cannot close"):
        dq.DeltaGeometry(base_radius=0.5, platform_radius=0.01, upper_arm=0.1, lower_arm=0.2)


def test_base_reaction_strict_raises_on_overflow_and_nan_mount(geom):
    m = dq.DeltaInertia()
    p = [0.0, 0.0, -0.18]
    with pytest.raises(ValueError, match="overflows"):
        dq.delta.base_reaction(geom, m, p, [1e200, 0, 0], [0, 0, 0])
    with pytest.raises(ValueError, match="mount_offset_B .* must be finite"):
        dq.delta.base_reaction(geom, m, p, [0, 0, 0], [0, 0, 0], mount_offset_B=[np.nan, 0, 0])
    r = dq.delta.base_reaction(geom, m, p, [1e200, 0, 0], [0, 0, 0], strict=False)
    assert np.isnan(r.torque_D).all()


def test_metrics_json_is_strict_json(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes its warning log (MUJOCO_LOG.TXT) into the working directory
    # a run whose physics state goes non-finite (NaN forced into MuJoCo's state by an
    # observer, as a diverging model would) writes null, never NaN, and is not completed
    class Poison:
        every_s = 0.1

        def __call__(self, plant):
            if plant.sim.time > 0.15:
                plant.data.qvel[:] = np.nan

    s = scenario_from_dict(quiet(duration=0.5))
    m = run_scenario(s, tmp_path / "r", observer=Poison())
    text = (tmp_path / "r" / "metrics.json").read_text()
    saved = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-strict JSON constant {c}"))
    assert m["termination"] != "completed" and saved["termination"] == m["termination"]
    assert "NaN" not in text and "Infinity" not in text


def test_nan_yaw_never_reaches_metrics_json(tmp_path):
    # a NaN heading in the trajectory used to fly and write "rms_attitude_error_deg": NaN
    out = tmp_path / "o"
    r = cli("run", str(HOVER), "--out", str(out), "--duration", "0.3", "--no-progress",
            "--set", "trajectory.vehicle.yaw=nan")
    if (out / "metrics.json").exists():
        json.loads((out / "metrics.json").read_text(), parse_constant=lambda c: pytest.fail(f"JSON constant {c}"))
    assert r.returncode == 2 and "trajectory.vehicle.yaw = nan is invalid: must be a finite number" in r.stderr
    from deltaquad.sim.outcome import dumps

    assert json.loads(dumps({"a": math.nan, "b": [math.inf, 1.0]})) == {"a": None, "b": [None, 1.0]}


def test_ik_nan_is_reported_as_nan(geom):
    with pytest.raises(dq.UnreachableError) as e:
        dq.delta.inverse_kinematics(geom, [np.nan, 0.0, -0.18])
    assert e.value.reason == "invalid_input" and "not finite" in str(e.value) and "reach" not in str(e.value)


def test_nan_in_v_or_a_blames_v_or_a(geom):
    p = [0.01, 0.0, -0.18]
    with pytest.raises(ValueError, match=r"v = \[nan, 0, 0\] is not finite"):
        dq.delta.joint_motion(geom, p, [np.nan, 0, 0], [0, 0, 0])
    with pytest.raises(ValueError, match=r"a = \[0, inf, 0\] is not finite"):
        dq.delta.base_reaction(geom, dq.DeltaInertia(), p, [0, 0, 0], [0, np.inf, 0])


def test_flight_controller_binding_errors_name_the_field():
    s = dq._core.Sensors()
    with pytest.raises(ValueError, match=r"Sensors.pos_W = \[1, 2\] is invalid: must be 3 numbers"):
        s.pos_W = [1, 2]
    sp = dq._core.Setpoints()
    with pytest.raises(ValueError, match=r"Setpoints.yaw = 'north' is invalid: must be a number"):
        sp.yaw = "north"
    n = dq._core.reference_flight_controller_params()
    n.sensor_timeout = -1.0
    assert dq._core.flight_controller_invalid_parameter(n) == "sensor_timeout"
    n = dq._core.reference_flight_controller_params()
    n.com_hold_tau = 0.0
    assert dq._core.flight_controller_invalid_parameter(n) is None   # unused while the hold is off
    n.enable_com_hold = True
    assert dq._core.flight_controller_invalid_parameter(n) == "com_hold_tau"
    n = dq._core.reference_flight_controller_params()
    pos = n.position
    pos.mass = float("nan")
    n.position = pos
    assert dq._core.flight_controller_invalid_parameter(n) == "position.mass"
    assert dq._core.flight_controller_invalid_parameter(dq._core.reference_flight_controller_params()) is None


def test_params_error_is_short_and_names_the_field():
    from deltaquad.control.params import FlightControllerParams

    p = FlightControllerParams(sensor_timeout=-1.0)
    with pytest.raises(ValueError) as e:
        p.native
    msg = str(e.value)
    assert len(msg) < 300, msg
    assert "FlightControllerParams.sensor_timeout = -1.0 is invalid" in msg


def test_dt_nonpositive_is_reported_as_invalid_dt():
    fc = dq._core.FlightController()
    assert fc.init(dq._core.reference_flight_controller_params()) == dq._core.Status.ok
    for dt in (0.0, -0.002, float("nan")):
        out = fc.step(dt, dq._core.Sensors(), dq._core.Setpoints())
        flags = out.telemetry.flags
        assert flags & int(dq._core.FcFlag.invalid_dt)
        assert not flags & int(dq._core.FcFlag.not_initialised)
    fresh = dq._core.FlightController()
    out = fresh.step(0.002, dq._core.Sensors(), dq._core.Setpoints())
    assert out.telemetry.flags & int(dq._core.FcFlag.not_initialised)


# ------------------------------------------------------------------ poor errors: no tracebacks

@pytest.mark.parametrize("case", ["missing", "directory", "binary", "unreadable"])
def test_scenario_file_problems_are_messages(tmp_path, case):
    if case == "missing":
        path, want = tmp_path / "nope.toml", "neither an existing file nor a shipped scenario"
    elif case == "directory":
        path, want = tmp_path, "is a directory"
    elif case == "binary":
        path, want = tmp_path / "b.toml", "binary"
        path.write_bytes(bytes(range(256)) * 4)
    else:
        if os.geteuid() == 0:
            pytest.skip("root reads any file")
        path, want = tmp_path / "u.toml", "permission denied"
        path.write_text("name = 'x'\n")
        path.chmod(0)
    with pytest.raises(ScenarioError, match=want):
        load_scenario(path)
    r = cli("run", str(path), "--out", str(tmp_path / "o"), "--no-progress")
    assert r.returncode == 2 and "Traceback" not in r.stderr and want in r.stderr


def test_unreadable_scenario_file_is_a_message(tmp_path):
    # an existing path that cannot be read as a file, even by root: a FIFO opened without a writer
    # would block, so a path through a file stands in (ENOTDIR)
    from deltaquad.sim.scenario import read_toml

    (tmp_path / "file.toml").write_text("x = 1\n")
    with pytest.raises(ScenarioError, match="cannot be read"):
        read_toml(tmp_path / "file.toml" / "inner.toml")


def test_read_only_out_is_a_message(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    if os.geteuid() == 0:
        target = "/proc/deltaquad-out"  # not creatable, even for root
    else:
        ro.chmod(0o500)
        target = str(ro / "run")
    r = cli("run", str(HOVER), "--out", target, "--duration", "0.2", "--no-progress")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "cannot be written" in r.stderr


def test_full_out_is_a_message(tmp_path, monkeypatch, capsys):
    # the disk fills up while the log is written: the background writer's ENOSPC reaches the
    # CLI as a message, not a traceback
    import errno

    import deltaquad.sim.logio as logio
    from deltaquad.cli import main

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "o" / "log" / "x.parquet"))

    monkeypatch.setattr(logio.pq, "write_table", full)
    rc = main(["run", str(HOVER), "--out", str(tmp_path / "o"), "--duration", "0.3", "--no-progress",
               "--set", "sensors.perfect=true"])
    err = capsys.readouterr().err
    assert rc == 2 and "the disk is full" in err and "Traceback" not in err


def test_missing_controller_module_is_a_message(tmp_path):
    r = cli("run", str(HOVER), "--out", str(tmp_path / "o"), "--duration", "0.2", "--no-progress",
            "--set", "controller.kind=python", "--set", "controller.entry=no_such_module_xyz:factory")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "no module 'no_such_module_xyz'" in r.stderr


def test_initial_yaw_inf_is_a_message(tmp_path):
    r = cli("run", str(HOVER), "--out", str(tmp_path / "o"), "--no-progress", "--set", "initial.yaw=inf")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "Initial.yaw = inf is invalid: must be finite" in r.stderr


def test_workspace_spacing_zero_is_a_message(tmp_path):
    r = cli("workspace", "--out", str(tmp_path / "w"), "--spacing", "0")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "--spacing 0.0 is invalid: must be within [0.001, 0.1] m" in r.stderr
