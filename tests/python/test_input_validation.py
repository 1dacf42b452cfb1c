"""Planner mission files and the command line's paths: a bad value, a missing key or a
damaged input gives an error naming the file, the key, the value and the allowed range,
exit code 2 and no traceback."""

import copy
import json
import subprocess
import sys
from pathlib import Path

import pytest

from deltaquad.plan.pick_scenario import pick_from_dict
from deltaquad.plan.scenario import mission_from_dict
from deltaquad.plan.validate import MAX_STEPS, MissionError
from deltaquad.scenarios import read

ROOT = Path(__file__).resolve().parents[2]
PLANAR = read(ROOT / "scenarios" / "ch6_2" / "fig6_11.toml")
PICK = read(ROOT / "scenarios" / "pick_shelf.toml")


def _with(base: dict, path: str, value):
    d = copy.deepcopy(base)
    *head, last = path.split(".")
    t = d
    for k in head:
        t = t[k]
    if value is _DROP:
        del t[last]
    else:
        t[last] = value
    return d


_DROP = object()


@pytest.mark.parametrize("path,value,msg", [
    ("position.goal", _DROP, r"\[position\] needs goal \(missing\)"),
    ("position.goal", "far", r"\[position\]\.goal = 'far' is invalid: must be a list of 2 or 3 numbers"),
    ("position.gain", -1.0, r"\[position\]\.gain = -1\.0 is invalid: must be a number within \(0, 1000\]"),
    ("position.gain", float("nan"), r"\[position\]\.gain = nan is invalid"),
    ("position.gain", True, r"\[position\]\.gain = True is invalid: must be a number"),
    ("arm.lengths", [3.0, 2.0, 1.0], r"\[arm\]\.lengths = \[3\.0, 2\.0, 1\.0\] is invalid: must be a list of 2 numbers"),
    ("arm.lengths", [1e-9, 2.0], r"\[arm\]\.lengths = .* each within \[0\.001, 100\]"),
    ("settings.t_max", 1e12, r"\[settings\]\.t_max = 1000000000000\.0 is invalid: must be a number within \(0, 100000\]"),
    ("settings.dt", 1e-12, r"\[settings\]\.dt = 1e-12 is invalid: must be a number within \[1e-06, 1\]"),
    ("actuation.diagonal", _DROP, r"\[actuation\] needs diagonal \(missing\)"),
    ("actuation.full", "yes", r"\[actuation\]\.full = 'yes' is invalid: must be true or false"),
    ("position", 3, r"\[position\] = 3 is invalid: must be a table"),
    ("position.gian", 3.0, r"unknown keys \['gian'\] in \[position\]"),
    ("arm.joint_min_deg", [170.0, 170.0], r"fig6_11.toml: joint limits .* min < max"),
])
def test_planar_mission_values_are_checked(path, value, msg):
    with pytest.raises(MissionError, match=msg) as e:
        mission_from_dict(_with(PLANAR, path, value), "fig6_11.toml")
    assert str(e.value).startswith("fig6_11.toml: ")


def test_a_mission_that_would_plan_for_hours_is_refused():
    d = _with(_with(PLANAR, "settings.t_max", 1e5), "settings.dt", 1e-6)
    with pytest.raises(MissionError, match=r"t_max / dt = 100000 / 1e-06 = 1e\+11 steps is invalid: must be at most"):
        mission_from_dict(d, "m.toml")
    assert 15.0 / 0.001 < MAX_STEPS  # the shipped missions are far inside


@pytest.mark.parametrize("path,value,msg", [
    ("retime", _DROP, r"missing section \[retime\]"),
    ("retime.smoothing_s", [1.0], r"\[retime\]\.smoothing_s = \[1\.0\] is invalid: must be a list of 2 numbers"),
    ("object.mass", -0.1, r"\[object\]\.mass = -0\.1 is invalid: must be a number within \[0, 10\]"),
    ("vehicle.extent_above", _DROP, r"\[vehicle\] needs extent_above \(missing\)"),
    ("mission.rest_platform_D", [0.0, 0.0, -5.0], r"\[mission\]\.rest_platform_D = \[0\.0, 0\.0, -5\.0\] is invalid: "
                                                  r"point .* is not reachable"),
    ("arm.masses.bogus", 1.0, r"\[arm\.masses\]\.bogus is not a field of DeltaInertia \(known: upper_arm_mass"),
    ("arm.masses.platform_mass", -1.0, r"DeltaInertia\.platform_mass = -1\.0 is invalid"),
    ("settings.rate_max", [1.0, "x"], r"\[settings\]\.rate_max = \[1\.0, 'x'\] is invalid: must be a list of numbers"),
])
def test_pick_mission_values_are_checked(path, value, msg):
    with pytest.raises(MissionError, match=msg):
        pick_from_dict(_with(PICK, path, value), "pick.toml")


PICK_PLACE = read(ROOT / "scenarios" / "missions" / "pick_place.toml")


@pytest.mark.parametrize("path,value,msg", [
    ("settings.dt", "x", r"\[settings\]\.dt = 'x' is invalid: must be a number within \[1e-06, 1\]"),
    ("settings.rate_max", [0.5, 0.5, 0.5], r"\[settings\]\.rate_max = \[0\.5, 0\.5, 0\.5\] is invalid: must be a "
                                           r"list of 6 numbers"),
    ("mission.cruise_height", "high", r"\[mission\]\.cruise_height = 'high' is invalid: must be a number within "
                                      r"\(0, 100\]"),
    ("mission.start_xy", [0.0, 0.0, 0.0], r"\[mission\]\.start_xy = .* is invalid: must be a list of 2 numbers"),
    ("vehicle.gear_height", -0.1, r"\[vehicle\]\.gear_height = -0\.1 is invalid: must be a number within \(0, 10\]"),
    ("shelf_a.min", [0.9, "a", 0.0], r"\[shelf_a\]\.min = \[0\.9, 'a', 0\.0\] is invalid: must be a list of 3"),
    ("object.size", [0.05, 0.05], r"\[object\]\.size = \[0\.05, 0\.05\] is invalid: must be a list of 3 numbers"),
    ("object.displacement", "left", r"\[object\]\.displacement = 'left' is invalid: must be a list of 2 numbers"),
    ("gripper.force", "strong", r"\[gripper\]\.force = 'strong' is invalid: must be a number within \(0, 10000\]"),
    ("legs.speed", float("inf"), r"\[legs\]\.speed = inf is invalid: must be a number within \(0, 1000\]"),
    ("legs.lift_s", True, r"\[legs\]\.lift_s = True is invalid: must be a number"),
    ("legs.grasp_s", _DROP, r"\[legs\] needs grasp_s \(missing\)"),
    ("position.weight", "heavy", r"\[position\]\.weight = 'heavy' is invalid: must be a number or a list"),
    ("avoidance.margin", 0.0, r"\[avoidance\]\.margin = 0\.0 is invalid: must be a number within \(0, 10\]"),
    ("retime.smoothing_s", [1.5], r"\[retime\]\.smoothing_s = \[1\.5\] is invalid: must be a list of 2 numbers"),
    ("mission.title", 3, r"\[mission\]\.title = 3 is invalid: must be a string"),
    ("arm.masses.platform_mass", "x", r"\[arm\.masses\]\.platform_mass = 'x' is invalid: must be a finite number"),
    ("shelf_b.max", _DROP, r"\[shelf_b\] needs max \(missing\)"),
    ("place.tolerance", "1 cm", r"\[place\]\.tolerance = '1 cm' is invalid: must be a number within \(0, 10\]"),
    # the [flight] tables, as the flight scenario checks them, at load (before any planning)
    ("flight.seed", "x", r"\[flight\]\.seed = 'x' is invalid: must be an integer"),
    ("flight.arm", "scara", r"\[flight\]\.arm = 'scara' is invalid: must be 'none', 'delta' or 'serial'"),
    ("flight.controller.kind", "pid", r"\[flight\.controller\]\.kind = 'pid' is invalid: must be 'baseline', 'ctf', "
                                      r"'ctf_l1' or 'python'"),
    ("flight.controller.ee_max_correction", -0.01, r"\[flight\.controller\]\.ee_max_correction = -0\.01 is invalid: "
                                                   r"must be >= 0"),
    ("flight.trajectory.settle", -1.0, r"\[flight\.trajectory\]\.settle = -1\.0 is invalid: must be >= 0"),
    ("flight.sensors.perfect", 1, r"\[flight\.sensors\]\.perfect = 1 is invalid: must be true or false"),
    ("flight.physics", {"timestep": 0.01}, r"\[flight\.physics\]\.timestep = 0\.01 is invalid: must be <= 0\.002 s"),
    ("flight.nosuch", 1, r"\[flight\]\.nosuch is not a flight field \(known: name, duration, seed"),
])
def test_pick_place_values_are_checked(path, value, msg):
    from deltaquad.plan.pick_place import pick_place_from_dict

    with pytest.raises(MissionError, match=msg) as e:
        pick_place_from_dict(_with(PICK_PLACE, path, value), "pick_place.toml")
    assert str(e.value).startswith("pick_place.toml: ")


def _cli(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "deltaquad.cli", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=240)


def test_cli_bad_mission_file_and_override(tmp_path):
    bad = tmp_path / "m.toml"
    bad.write_text((ROOT / "scenarios" / "ch6_2" / "fig6_11.toml").read_text().replace("goal = [-11.5, 6.0]", ""))
    r = _cli("run", str(bad), "--out", str(tmp_path / "o1"))
    assert r.returncode == 2 and "Traceback" not in r.stderr and "[position] needs goal (missing)" in r.stderr
    r = _cli("run", "ch6_2/fig6_11.toml", "--out", str(tmp_path / "o2"), "--set", "settings.dt=1e-12")
    assert r.returncode == 2 and "Traceback" not in r.stderr and "[settings].dt = 1e-12 is invalid" in r.stderr


def test_cli_summary_of_damaged_runs(tmp_path):
    bad = {
        "meta_list": ("[1]", None, "is not a run's metadata"),
        "meta_no_scenario": ("{}", None, "is not a run's metadata"),
        "part_damaged": (json.dumps({"scenario": {"duration": 1.0}, "reference": [[0, 0, 0, 1]]}), b"PAR1 broken",
                         "cannot be read"),
    }
    for name, (meta, part, msg) in bad.items():
        d = tmp_path / name
        (d / "log" / "truth").mkdir(parents=True)
        (d / "log" / "meta.json").write_text(meta)
        if part is not None:
            (d / "log" / "truth" / "part-00000.parquet").write_bytes(part)
        r = _cli("summary", str(d))
        assert r.returncode == 2 and "Traceback" not in r.stderr and msg in r.stderr, (name, r.stderr)
    (tmp_path / "m" / "log").mkdir(parents=True)
    (tmp_path / "m" / "metrics.json").write_text("[1]")
    r = _cli("summary", str(tmp_path / "m"))
    assert r.returncode == 2 and "is not a run's metrics" in r.stderr


def test_cli_faults_only_an_unknown_fault_and_plot_into_a_directory(tmp_path):
    r = _cli("faults", "--out", str(tmp_path / "f"), "--only", "meteor")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "--only meteor is invalid: no such fault scenario" in r.stderr and "imu_stuck" in r.stderr
    assert not (tmp_path / "f").exists()  # refused before anything is written
    from deltaquad.sim.quicklook import plot_run

    (tmp_path / "run" / "log").mkdir(parents=True)
    with pytest.raises(ValueError, match="must be a figure file with its format's extension"):
        plot_run(tmp_path / "run", tmp_path)


@pytest.mark.parametrize("raw,msg", [
    ({"trajectory": {"settle": 1.7e308}}, r"trajectory\.settle = 1\.7e\+308 is invalid: must be <= 100000"),
    ({"duration": 1e300}, r"Scenario\.duration = 1e\+300 is invalid: must be <= 100000 s"),
    ({"trajectory": {"vehicle": {"segments": [{"t": -1e300, "duration": 1.0, "position": [0.0, 0.0, 1.0]}]}}},
     r"trajectory\.vehicle\.segments\[0\]\.t = -1e\+300 is invalid: must be >= -100000"),
])
def test_scenario_times_are_bounded(raw, msg):
    """A settle of 1.7e308 s would overflow the setpoint sampling (times rounded to the
    microsecond): it is refused with the field named."""
    from deltaquad.sim.scenario import ScenarioError, scenario_from_dict

    with pytest.raises(ScenarioError, match=msg):
        scenario_from_dict(raw)


@pytest.mark.parametrize("raw,msg", [
    ({"trajectory": {"vehicle": {"position": [0.0, 0.0, 1.7e308], "segments": [
        {"t": 0.0, "duration": 0.25, "profile": "linear", "position": [0.0, 0.0, 0.0]}]}}},
     r"trajectory\.vehicle\.position = \[0\.0, 0\.0, 1\.7e\+308\] is invalid: each value must be within \[-1e\+06, 1e\+06\]"),
    ({"trajectory": {"vehicle": {"yaw": 1e300}}}, r"trajectory\.vehicle\.yaw = 1e\+300 is invalid: must be <= 1e\+06"),
    ({"trajectory": {"vehicle": {"segments": [{"t": 0.0, "duration": 1e-224, "profile": "min_jerk",
                                               "position": [0.0, 0.0, 0.0]}]}}},
     r"trajectory\.vehicle\.segments\[0\]\.duration = 1e-224 is invalid: must be >= 1e-06"),
])
def test_trajectory_values_are_bounded(raw, msg):
    """A start position of 1.7e308 m would overflow the linear interpolation to the segment's
    end, a 1e-224 s minimum-jerk segment its 1/T^5: both are refused with the field named."""
    from deltaquad.sim.scenario import ScenarioError, scenario_from_dict

    with pytest.raises(ScenarioError, match=msg):
        scenario_from_dict(raw)


@pytest.mark.parametrize("override,msg", [
    ('settings.dt="x"', "[settings].dt = 'x' is invalid: must be a number within [1e-06, 1]"),
    ("object.mass=-0.05", "[object].mass = -0.05 is invalid: must be a number within (0, 10]"),
    ('gripper.reach="far"', "[gripper].reach = 'far' is invalid: must be a number within (0, 1]"),
    ("retime.smoothing_s=[1.5, 0.8, 0.1]", "[retime].smoothing_s = [1.5, 0.8, 0.1] is invalid: must be a list of 2 "
                                           "numbers"),
    ('arm.masses.platform_mass="heavy"', "[arm.masses].platform_mass = 'heavy' is invalid: must be a finite number"),
    ('flight.seed="x"', "[flight].seed = 'x' is invalid: must be an integer"),
    ('flight.controller.kind="pid"', "[flight.controller].kind = 'pid' is invalid: must be 'baseline', 'ctf', "
                                     "'ctf_l1' or 'python'"),
    ("flight.logging.part_s=0", "[flight.logging].part_s = 0.0 is invalid: must be > 0"),
    ("flight.duration=5", "[flight].duration = 5 is not allowed: the mission sets it (the plan's length)"),
    ("flight.trajectory.vehicle={segments=[]}", "[flight.trajectory].vehicle is not allowed: the mission sets it"),
])
def test_cli_bad_pick_place_override(tmp_path, override, msg):
    """``deltaquad run missions/pick_place --set ...`` with a bad value of the mission's own
    sections or of its [flight] tables: exit code 2, one line naming the file, the field, the
    value and the limit, before anything is planned or written."""
    r = _cli("run", "missions/pick_place", "--out", str(tmp_path / "o"), "--set", override)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    line, = r.stderr.strip().splitlines()
    assert line.startswith("deltaquad run: ") and "pick_place.toml: " in line and msg in line, line
    assert not (tmp_path / "o").exists()  # refused before anything is written
