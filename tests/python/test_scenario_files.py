"""The scenario language (docs/scenarios.md): finding files by name, base files, strict
parsing (unknown keys rejected with the field named), arm kinds, and ``deltaquad run`` on
every shipped scenario (short: ``--duration`` caps each)."""

import json
from pathlib import Path

import pytest

from deltaquad import scenarios
from deltaquad.cli import main
from deltaquad.sim.scenario import ScenarioError, load_scenario

SHIPPED = [n[:-len('.toml')] for n in scenarios.names()]


def test_every_shipped_scenario_is_found_by_name_and_by_path():
    assert "ch6/6.5-ctf_l1" in SHIPPED and "hover" in SHIPPED and "ch6_2/fig6_11" in SHIPPED
    assert not any(Path(n).name.startswith("_") for n in SHIPPED)  # bases are not scenarios
    for n in SHIPPED:
        p = scenarios.find(n)
        assert scenarios.find(p) == p and scenarios.find(f"{n}.toml") == p
    with pytest.raises(FileNotFoundError, match="scenario 'ch6/6.5-ctf_l2' is invalid"):
        scenarios.find("ch6/6.5-ctf_l2")


def test_base_files_merge_and_the_file_wins(tmp_path):
    (tmp_path / "a.toml").write_text('seed = 4\nduration = 2.0\n[wind]\nmean = [1.0, 0.0, 0.0]\n'
                                     'sigma = [0.1, 0.1, 0.1]\n')
    (tmp_path / "b.toml").write_text('base = "a.toml"\nseed = 5\n[wind]\nmean = [2.0, 0.0, 0.0]\n')
    s = load_scenario(tmp_path / "b.toml")
    assert (s.seed, s.duration, s.wind.mean, s.wind.sigma) == (5, 2.0, (2.0, 0.0, 0.0), (0.1, 0.1, 0.1))
    assert s.name == "b"
    (tmp_path / "a.toml").write_text('base = "b.toml"\n')
    with pytest.raises(ScenarioError, match="cycle"):
        load_scenario(tmp_path / "b.toml")
    (tmp_path / "c.toml").write_text('base = "nowhere.toml"\n')
    with pytest.raises(ScenarioError, match="base = 'nowhere.toml'"):
        load_scenario(tmp_path / "c.toml")


@pytest.mark.parametrize("override, field", [
    ("wind.meen=[1,0,0]", "wind.meen"),
    ("trajectory.setle=2.0", "trajectory.setle"),
    ("trajectory.arm.segments=[{duration = 1.0, platfrom = [0.0, 0.0, -0.2]}]", "trajectory.arm.segments[0].platfrom"),
    ("trajectory.vehicle.segments=[{duration = 1.0, profile = 'cubic'}]", "trajectory.vehicle.segments[0].profile"),
    ("trajectory.vehicle.segments=[{duration = -1.0}]", "trajectory.vehicle.segments[0].duration"),
    ("trajectory.vehicle.segments=[{t = 3.0, duration = 1.0}, {t = 2.0, duration = 1.0}]",
     "trajectory.vehicle.segments[1].t"),
    ("trajectory.vehicle.positon=[0.0, 0.0, 1.0]", "trajectory.vehicle.positon"),
    ("trajectory.metrics='all'", "trajectory.metrics"),
])
def test_unknown_or_bad_flight_fields_are_rejected_by_name(override, field):
    with pytest.raises(ScenarioError) as e:
        load_scenario("ch6/6.5-ctf_l1", [override])
    assert field in str(e.value)


def test_an_arm_type_never_reinterprets_a_waypoint_kind():
    with pytest.raises(ScenarioError, match=r"trajectory.arm.platform is a Delta platform point in D \[m\]; "
                                            r"arm = 'serial' takes joints or tool"):
        load_scenario("ch6/6.5-ctf_l1", ["arm=serial"])
    with pytest.raises(ScenarioError, match="trajectory.arm.tool .* arm = 'delta' takes platform or joints"):
        load_scenario("ch6/6.7-serial", ["arm=delta"])
    with pytest.raises(ScenarioError, match="mixes kinds"):
        load_scenario("hover", ["trajectory.arm.joints=[0.0, 1.0, 1.0]"])
    s = load_scenario("hover", ["arm=serial", "trajectory.arm={tool = [0.0, 0.0, -0.18]}"])
    assert s.trajectory.arm_kind == "tool"


def test_an_arm_point_outside_the_workspace_is_named_with_its_time():
    with pytest.raises(ScenarioError, match=r"the platform point \[0.0, 0.16, -0.18\] at t = 2.16 s "
                                            r"\(experiment time\) is outside the arm's workspace"):
        load_scenario("ch6/6.5-ctf_l1", ["trajectory.arm.segments=[{t = 2.0, duration = 0.5, "
                                          "platform = [0.0, 0.5, -0.18]}]"])
    with pytest.raises(ScenarioError, match="the tool point .* is outside the arm's workspace"):
        load_scenario("ch6/6.7-serial", ["trajectory.arm.tool=[0.0, 0.5, -0.18]"])


def test_unknown_mission_keys_are_rejected_by_name(tmp_path, capsys):
    for name, bad, key in (("ch6_2/fig6_11", "[position]\ngaol = [1.0, 2.0]\n", "gaol"),
                           ("pick_shelf", "[shelf]\nmargn = 0.1\n", "margn")):
        src = scenarios.find(name)
        f = tmp_path / src.name
        f.write_text(f'base = "{src}"\n{bad}')
        r = main(["run", str(f), "--out", str(tmp_path / "o"), "--no-progress"])
        err = capsys.readouterr().err
        assert r == 2 and key in err and "Traceback" not in err, err


def test_a_metrics_window_follows_the_settle(tmp_path):
    from deltaquad.sim.runner import run_scenario

    calm = ["duration=1.0", "trajectory.settle=4.0", "sensors.perfect=true", "wind.mean=[0,0,0]", "wind.sigma=[0,0,0]"]
    exp = run_scenario(load_scenario("hover", calm))
    whole = run_scenario(load_scenario("hover", [*calm, "trajectory.metrics='whole_run'"]))
    print(exp["max_position_error_m"], whole["max_position_error_m"], exp["energy_used_J"], whole["energy_used_J"])
    assert exp["metrics_window"]["from_sim_s"] == 4.0 and whole["metrics_window"]["from_sim_s"] == 0.0
    # computed from the truth stream in Python, over the whole run it is the C++ loop's own figure
    assert whole["max_position_error_m"] == pytest.approx(whole["whole_run"]["max_position_error_m"], rel=1e-6)
    assert whole["rms_attitude_error_deg"] == pytest.approx(whole["whole_run"]["rms_attitude_error_deg"], rel=1e-3)
    # the start transient (the unknown payload's sag) is in the first second, outside the window
    assert exp["max_position_error_m"] < 0.5 * whole["max_position_error_m"]
    assert exp["energy_used_J"] == pytest.approx(whole["energy_used_J"] / 5, rel=0.1)  # 1 s of the 5 s flown
    assert exp["whole_run"] == whole["whole_run"]


@pytest.mark.parametrize("name", SHIPPED)
def test_deltaquad_run_runs_every_shipped_scenario(name, tmp_path):
    out = tmp_path / "run"
    raw = scenarios.read(scenarios.find(name))
    mission = scenarios.kind(raw) == "mission"
    r = main(["run", name, "--out", str(out), "--duration", "0.3", "--no-progress"])
    m = json.loads((out / "metrics.json").read_text())
    if mission and scenarios.mission_kind(raw) == "planar":
        assert r == 0 and m["termination"] == "planned" and (out / "mission.png").is_file()
        return
    run_dir = out / "flight" if mission else out
    fm = json.loads((run_dir / "metrics.json").read_text())
    if mission and scenarios.mission_kind(raw) == "pick_place":  # 0.3 s flown of a whole job: not done
        assert r == 1 and m["termination"] == "mission_failed" and m["failure_reason"].startswith("timeout")
        r = 0
    assert r == 0 and fm["termination"] == "completed" and fm["sim_time_s"] == pytest.approx(0.3)
    assert (run_dir / "quicklook.png").stat().st_size > 20_000


def test_deltaquad_plot_redraws_a_run_from_its_log(tmp_path):
    out = tmp_path / "run"
    assert main(["run", "ch6/6.5-ctf_l1", "--out", str(out), "--duration", "16.0", "--no-progress"]) == 0
    first = (out / "quicklook.png").stat().st_size
    (out / "quicklook.png").unlink()
    assert main(["plot", str(out)]) == 0
    assert (out / "quicklook.png").stat().st_size == pytest.approx(first, rel=0.05)
    m = json.loads((out / "metrics.json").read_text())
    assert m["metrics_window"]["from_sim_s"] == 15.0 and m["figure"] == "quicklook.png"
    assert main(["plot", str(tmp_path)]) == 2  # not a run directory: a message, no traceback
