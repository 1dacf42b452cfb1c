"""Campaigns on a 2-worker Dask LocalCluster: the same spec gives the same table, a
failing run is a failed row, a campaign killed (SIGKILL) midway and restarted finishes
with every run exactly once, and the spec is read strictly."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import numpy as np
import pytest

from deltaquad.campaign import SpecError, load_spec, run_campaign
from deltaquad.campaign.spec import spec_from_dict
from deltaquad.campaign.worker import code_version

ROOT = Path(__file__).resolve().parents[2]
HOVER = ROOT / "tests" / "python" / "data" / "hover_now.toml"  # scenarios/hover.toml without its settle hover
VOLATILE = ("wall_time_s", "cpu_time_s", "real_time_factor")  # wall-clock columns: differ run to run


def _spec(tmp_path: Path, name: str, body: str, scenario: Path = HOVER) -> Path:
    p = tmp_path / f"{name}.toml"
    p.write_text(f'name = "{name}"\nscenario = "{scenario.as_posix()}"\n' + body)
    return p


TINY = '''set = ["duration = 0.5", "trajectory.settle = 0.0", "logging.chunk_s = 0.5", 'controller.entry = "deltaquad:no_such_controller"']
[grid]
seed = [1, 2]
"controller.kind" = ["baseline", "python"]
[success]
max_position_error_m = 0.1
[[report.map]]
metric = "max_attitude_error_deg"
x = "seed"
y = "controller.kind"
[[report.map]]
metric = "success"
x = "seed"
'''


def _stable(table):
    return table.drop_columns([c for c in VOLATILE if c in table.column_names]).to_pylist()


def test_tiny_campaign_same_table_failed_rows_and_resume(tmp_path):
    spec = load_spec(_spec(tmp_path, "tiny", TINY))
    a = run_campaign(spec, tmp_path / "a", workers=2, progress=False)
    assert (a.total, a.skipped, a.ran, a.failed) == (4, 0, 4, 2)
    rows = a.table.to_pylist()
    assert len({r["run_id"] for r in rows}) == 4
    for r in rows:
        if r["controller.kind"] == "python":  # its factory does not exist: the run raises in the worker
            assert r["status"] == "failed" and not r["success"]
            assert "no_such_controller" in r["error"] and r["termination"] is None
        else:
            assert r["status"] == "ok" and r["error"] == "" and r["termination"] == "completed"
            assert r["sim_time_s"] == pytest.approx(0.5)
            assert 0 < r["max_attitude_error_deg"] < 5 and r["success"]
    # the row files: one per run, named by the run id; the table is their union
    assert sorted(p.stem for p in (tmp_path / "a" / "runs").glob("*.parquet")) == sorted(r["run_id"] for r in rows)
    assert pq.read_table(tmp_path / "a" / "results.parquet").num_rows == 4
    assert (tmp_path / "a" / "index.md").is_file()
    for ext in ("png", "svg"):
        assert (tmp_path / "a" / "figures" / f"max_attitude_error_deg__seed__controller_kind.{ext}").stat().st_size > 0
    # resumed: nothing reruns, the table is the same (wall times included: the same rows)
    again = run_campaign(spec, tmp_path / "a", workers=2, progress=False)
    assert (again.skipped, again.ran) == (4, 0)
    assert again.table.to_pylist() == a.table.to_pylist()
    # the same spec from scratch gives the same table (but for wall-clock columns)
    b = run_campaign(spec, tmp_path / "b", workers=2, progress=False, report=False)
    assert _stable(b.table) == _stable(a.table)


def test_changed_spec_reruns_only_what_changed(tmp_path):
    code = code_version()
    one = load_spec(_spec(tmp_path, "one", '[grid]\nseed = [1, 2]\npayload_mass = [0.0, 0.025]\n')).runs(code)
    two = load_spec(_spec(tmp_path, "two", '[grid]\nseed = [1, 2]\npayload_mass = [0.0, 0.05]\n')).runs(code)
    ids1, ids2 = {r.run_id for r in one}, {r.run_id for r in two}
    assert len(ids1) == len(ids2) == 4
    assert len(ids1 & ids2) == 2  # payload 0 kg, seeds 1 and 2: unchanged, not re-run
    # the identity is the resolved scenario: a grid value equal to the base's default is the same run
    same = load_spec(_spec(tmp_path, "same", '[grid]\n"payload.mass" = [0.025]\nseed = [1]\n')).runs(code)
    plain = load_spec(_spec(tmp_path, "plain", '[grid]\nseed = [1]\n')).runs(code)
    assert same[0].run_id == plain[0].run_id
    assert one[0].run_id != load_spec(_spec(tmp_path, "one", '[grid]\nseed = [1, 2]\npayload_mass = [0.0, 0.025]\n')) \
        .runs(code + "x")[0].run_id  # new flight code: a new run


KILL = '''set = ["duration = 1.5", "logging.chunk_s = 0.5"]
[grid]
seed = {range = [1, 9]}
controller = ["baseline", "ctf"]
'''


def _campaign_proc(spec: Path, out: Path) -> subprocess.Popen:
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.Popen([sys.executable, "-m", "deltaquad.cli", "campaign", str(spec), "--out", str(out),
                             "--workers", "2", "--no-report"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env, start_new_session=True)


def test_killed_campaign_restarts_with_every_run_exactly_once(tmp_path):
    spec = _spec(tmp_path, "kill", KILL)
    out = tmp_path / "out"
    runs_dir = out / "runs"
    p = _campaign_proc(spec, out)
    t0 = time.monotonic()
    try:
        while len(list(runs_dir.glob("*.parquet"))) < 3:
            assert p.poll() is None, p.communicate()
            assert time.monotonic() - t0 < 240, "no run finished in 240 s"
            time.sleep(0.02)
    finally:
        os.killpg(p.pid, signal.SIGKILL)  # the campaign, its scheduler and its workers, mid-run
        p.communicate()
    assert p.returncode == -signal.SIGKILL
    before = {f.stem: (f.stat().st_mtime_ns, f.stat().st_ino) for f in runs_dir.glob("*.parquet")}
    assert 3 <= len(before) < 16, "the campaign finished before it was killed: nothing tested"
    r = subprocess.run([sys.executable, "-m", "deltaquad.cli", "campaign", str(spec), "--out", str(out),
                        "--workers", "2", "--no-report"], capture_output=True, text=True, timeout=300,
                       env=dict(os.environ, MPLBACKEND="Agg"))
    assert r.returncode == 0, r.stderr
    assert f"16 runs, {len(before)} already done, {16 - len(before)} to run" in r.stderr
    files = {f.stem: (f.stat().st_mtime_ns, f.stat().st_ino) for f in runs_dir.glob("*.parquet")}
    assert len(files) == 16 and not list(runs_dir.glob(".*"))  # every run, no stray temporary file
    assert all(files[k] == v for k, v in before.items())  # finished runs were not re-run
    table = pq.read_table(out / "results.parquet")
    ids = table.column("run_id").to_pylist()
    assert sorted(ids) == sorted(files) and len(set(ids)) == 16
    assert set(table.column("status").to_pylist()) == {"ok"}


@pytest.mark.parametrize("body, match", [
    ('colour = "red"\n[grid]\nseed = [1]\n', r"colour is not a key of a campaign spec \(known: name"),
    ('[grid]\npayload_mass = [0.0, -0.1]\n', r"grid.payload_mass = -0.1 is invalid: must be within \[0, 1\] kg"),
    ('[grid]\nradio_loss = [1.5]\n', r"grid.radio_loss = 1.5 is invalid: must be within \[0, 1\]"),
    ('[grid]\ncontroller = ["pid"]\n', r"grid.controller = 'pid' is invalid: must be one of 'baseline', 'ctf'"),
    ('[grid]\nseed = []\n', r"grid.seed = \[\] is invalid: must list at least one value"),
    ('[grid]\nseed = [1, 1]\n', r"grid.seed = \[1, 1\] is invalid: repeats a value"),
    ('[sample]\ncount = 0\n[sample.axes]\nwind_speed = {uniform = [0, 1]}\n',
     r"sample.count = 0 is invalid: must be an integer within \[1, 1000000\]"),
    ('[sample.axes]\nwind_speed = {uniform = [2, 1]}\n', r"sample.axes.wind_speed.uniform = \[2, 1\] is invalid"),
    ('[sample.axes]\nwind_speed = {beta = [2, 1]}\n', r"sample.axes.wind_speed.beta is not a distribution"),
    ('[success]\nmax_speed = 1.0\n[grid]\nseed = [1]\n', r"success.max_speed is not a key"),
    ('[sample.axes]\npayload_mass = {uniform = [-0.5, 0.5]}\n',
     r"sample.axes.payload_mass.uniform\[0\] = -0.5 is invalid: must be within \[0, 1\] kg"),
    ('[sample.axes]\nradio_loss = {choice = [0.1, 2.0]}\n',
     r"sample.axes.radio_loss.choice\[1\] = 2.0 is invalid: must be within \[0, 1\]"),
    ('[sample.axes]\nseed = {integers = [-3, 5]}\n',
     r"sample.axes.seed.integers\[0\] = -3 is invalid: must be an integer within \[0, "),
    ('[sample.axes]\ncontroller = {choice = ["ctf", "pid"]}\n',
     r"sample.axes.controller.choice\[1\] = 'pid' is invalid: must be one of 'baseline'"),
    ('[grid]\nseed = [1]\n[[report.map]]\nmetric = "x"\nx = "seed"\ntitle = 3\n',
     r"report.map\[0\].title = 3 is invalid: must be a string"),
    ('[grid]\nseed = [1]\n[[report.map]]\nmetric = "x"\nx = "wind_speed"\n',
     r"report.map\[0\].x = 'wind_speed' is invalid: must be an axis \(seed\)"),
])
def test_spec_is_read_strictly(tmp_path, body, match):
    with pytest.raises(SpecError, match=match):
        load_spec(_spec(tmp_path, "bad", body))


@pytest.mark.parametrize("body, match", [
    ('[grid]\n"radio.latency" = [-0.01]\n', r"the run radio.latency = -0.01: .*latency = -0.01 is invalid"),
    ('[grid]\n"wind.speed" = [1.0]\n', r"axis 'wind.speed' is neither a shorthand"),
    ('[grid]\n"gains.attitude.roll.angle.kq" = [1.0]\n', r"controller.gains.attitude.roll.angle.kq is not a gain"),
    ('[grid]\n"controller.gains.l1.omega" = [1.0]\n', r"controller.gains.l1.omega is not a gain of L1Params"),
    ('[sample]\ncount = 50\n[sample.axes]\npayload_mass = {normal = [0.0, 0.1]}\n',
     r"sample.axes.payload_mass = -0.\d+ is invalid: must be within \[0, 1\] kg"),
])
def test_bad_run_values_are_rejected_before_anything_runs(tmp_path, body, match):
    with pytest.raises(SpecError, match=match):
        load_spec(_spec(tmp_path, "bad", body)).runs(code_version())


def test_shorthands_resolve_to_scenario_fields(tmp_path):
    # a flight without an arm track (the arm rests), so that the arm type may change
    flight = tmp_path / "rest.toml"
    flight.write_text('name = "rest"\nduration = 0.5\n')
    base = load_spec(_spec(tmp_path, "b", '[grid]\nseed = [3]\n', flight)).runs("v")[0].scenario
    s = load_spec(_spec(tmp_path, "s", '[grid]\nseed = [3]\nwind_speed = [2.0]\nturbulence = [0.4]\n'
                        'sensor_noise = [2.0]\nradio_loss = [0.1]\npayload_offset = [[0.01, 0, 0]]\narm = ["serial"]\n'
                        '"gains.attitude.roll.angle.kp" = [4.0]\n'
                        'payload_mass = [0.0]\n', flight)).runs("v")[0].scenario
    assert s.seed == 3 and s.wind.mean == (2.0, 0.0, 0.0) and s.wind.sigma == (0.4, 0.4, 0.4)
    assert s.imu.gyro.noise_density == pytest.approx(2 * base.imu.gyro.noise_density)
    assert s.mocap.attitude_noise == pytest.approx(2 * base.mocap.attitude_noise)
    assert s.radio.loss == 0.1 and s.payload.offset == (0.01, 0.0, 0.0) and s.arm == "serial"
    assert s.controller.gains == {"attitude": {"roll": {"angle": {"kp": 4.0}}}}


def test_sampled_axes_are_seeded_and_independent(tmp_path):
    one = load_spec(_spec(tmp_path, "a", '[sample]\ncount = 4\nseed = 5\n[sample.axes]\n'
                          'wind_speed = {uniform = [0, 3]}\n')).runs("v")
    two = load_spec(_spec(tmp_path, "b", '[sample]\ncount = 6\nseed = 5\n[sample.axes]\n'
                          'wind_speed = {uniform = [0, 3]}\nseed = {integers = [0, 1000]}\n')).runs("v")
    w1 = [r.params["wind_speed"] for r in one]
    assert w1 == [r.params["wind_speed"] for r in two][:4]  # another axis and more draws: same draws
    assert len(set(w1)) == 4 and all(0 <= w < 3 for w in w1)


def test_gain_overrides_reach_the_flight_controller():
    from deltaquad.control.gains import with_gains

    p = with_gains(None, {"attitude": {"roll": {"angle": {"kp": 4.0}}}, "l1": {"omega_c": 80}})
    assert p.attitude.roll.angle.kp == 4.0 and p.l1.omega_c == 80.0
    assert p.attitude.pitch.angle.kp != 4.0
    with pytest.raises(ValueError, match=r"controller.gains.position.mass is not a gain of PositionParams"):
        with_gains(None, {"position": {"mass": 2.0}})


def test_spec_from_dict_needs_a_scenario(tmp_path):
    with pytest.raises(SpecError, match="scenario is missing"):
        spec_from_dict({"name": "x", "grid": {"seed": [1]}}, tmp_path / "x.toml")


@pytest.mark.parametrize("name", ["hover.toml", "hover_serial.toml", "ch6/6.5-ctf_l1.toml"])
def test_a_job_carries_the_scenario_unchanged(name):
    from deltaquad.campaign import scenario_adapter as sa

    s = sa.resolve(ROOT / "scenarios" / name, ["controller.gains.l1.omega_c=90.0", "disturbance.duration=inf"])
    import pickle

    back = sa.rebuild(pickle.loads(pickle.dumps(sa.portable(s))))
    # the trajectory is parsed again (its objects compare by identity): the same table and setpoints
    import dataclasses

    from deltaquad.sim.reference import setpoint_table

    assert dataclasses.replace(back, trajectory=s.trajectory) == s and sa.plain(back) == sa.plain(s)
    np.testing.assert_array_equal(setpoint_table(back.trajectory, back.arm, 0.01, back.duration),
                                  setpoint_table(s.trajectory, s.arm, 0.01, s.duration))
    # the many-runs resolver (the file parsed once) gives the loader's own result
    r = sa.Resolver(ROOT / "scenarios" / name)(["controller.gains.l1.omega_c=90.0", "disturbance.duration=inf"])
    assert dataclasses.replace(r, trajectory=s.trajectory) == s and sa.plain(r) == sa.plain(s)


def test_payload_offset_moves_the_payload_on_the_platform():
    import mujoco

    from deltaquad.sim.plant import build_model, build_plant
    from deltaquad.sim.scenario import ScenarioError, load_scenario

    s = load_scenario(HOVER, ["payload.offset=[0.02, -0.01, 0.0]"])
    plant = build_plant(s)
    m, d = plant.model, plant.data
    ee = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "end_effector")
    plat = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "platform")
    pay = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "payload")
    R = d.site_xmat[plat].reshape(3, 3)
    # the payload sits at the offset from the platform centre, in the platform's axes
    assert R.T @ (d.xpos[pay] - d.site_xpos[plat]) == pytest.approx([0.02, -0.01, 0.0], abs=1e-9)
    assert R.T @ (d.site_xpos[ee] - d.site_xpos[plat]) == pytest.approx([0.02, -0.01, 0.0], abs=1e-9)
    with pytest.raises(ScenarioError, match=r"payload.offset = \[0.02, 0.0, 0.0\] is invalid: arm = 'serial'"):
        build_model(load_scenario(ROOT / "scenarios" / "hover_serial.toml", ["payload.offset=[0.02, 0, 0]"]))
    with pytest.raises(ScenarioError, match=r"Payload.offset = .* is invalid: must be within \+-0.1 m of the platform"):
        load_scenario(HOVER, ["payload.offset=[0.2, 0, 0]"])


def test_gains_change_the_flight():
    from deltaquad.sim.runner import run_scenario
    from deltaquad.sim.scenario import load_scenario

    base = ["duration=1.0", "logging.chunk_s=1.0"]
    a = run_scenario(load_scenario(HOVER, base), None)
    b = run_scenario(load_scenario(HOVER, base + ["controller.gains.position.z.kp=1.0"]), None)
    c = run_scenario(load_scenario(HOVER, base + ["controller.gains.position.z.kp=4.0"]), None)  # the default
    assert a["max_position_error_m"] == c["max_position_error_m"]
    assert b["max_position_error_m"] != a["max_position_error_m"]


def test_campaign_on_a_scheduler_address(tmp_path):
    import logging

    from dask.distributed import LocalCluster

    spec = load_spec(_spec(tmp_path, "remote", 'set = ["duration = 0.3", "logging.chunk_s = 0.3"]\n'
                           '[grid]\nseed = [4, 5]\n'))
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=logging.ERROR) as cluster:
        r = run_campaign(spec, tmp_path / "out", scheduler=cluster.scheduler_address, progress=False, report=False)
    assert (r.total, r.ran, r.failed) == (2, 2, 0)
    assert r.table.column("seed").to_pylist() != [None, None] and set(r.table.column("seed").to_pylist()) == {4, 5}


def test_base_scenario_by_shipped_name_or_relative_file(tmp_path):
    (tmp_path / "mine.toml").write_text('duration = 1.0\n')
    by_file = spec_from_dict({"name": "a", "scenario": "mine.toml", "grid": {"seed": [1]}}, tmp_path / "a.toml")
    assert by_file.scenario == (tmp_path / "mine.toml").resolve()
    by_name = spec_from_dict({"name": "b", "scenario": "hover", "grid": {"seed": [1]}}, tmp_path / "b.toml")
    assert by_name.scenario.name == "hover.toml" and by_name.scenario.is_file()
    with pytest.raises(SpecError, match=r"scenario = 'nope': scenario 'nope' is invalid: it is neither"):
        spec_from_dict({"name": "c", "scenario": "nope", "grid": {"seed": [1]}}, tmp_path / "c.toml")


def test_cli_reports_a_bad_spec_without_a_traceback(tmp_path, capsys):
    from deltaquad.cli import main

    bad = _spec(tmp_path, "bad", '[grid]\nturbulence = [20.0]\n')
    assert main(["campaign", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("deltaquad campaign: grid.turbulence = 20.0 is invalid: must be within [0, 10] m/s")
    assert main(["campaign", str(bad), "--out", str(tmp_path / "o"), "--workers", "0"]) == 2
    assert "--workers = 0 is invalid: must be within [1, 1024]" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_map_cells_take_percentiles_over_the_runs_of_a_cell(tmp_path):
    import numpy as np
    import pyarrow as pa

    from deltaquad.campaign.report import MapError, cells, plot_map
    from deltaquad.campaign.spec import MapSpec

    t = pa.table({"payload_mass": [0.1, 0.0, 0.1, 0.0, 0.1], "controller": ["ctf", "ctf", "ctf", "ctf", "ctf"],
                  "err": [5.0, 1.0, 7.0, 3.0, None], "success": [True, True, False, True, False],
                  "status": ["ok", "ok", "ok", "ok", "failed"], "termination": ["completed"] * 4 + [None]})
    xo, yo, c = cells(t, MapSpec("err", "payload_mass"))
    assert xo == [0.0, 0.1] and yo == [None]
    assert c == {(0, 0): [1.0, 3.0], (1, 0): [5.0, 7.0]}  # the failed run has no metric
    xo, _, c = cells(t, MapSpec("success", "payload_mass"))
    assert [np.mean(c[(i, 0)]) for i in range(2)] == [1.0, pytest.approx(1 / 3)]  # failed = not a success
    files, md = plot_map(t, MapSpec("err", "payload_mass", "controller", (50.0, 100.0)), tmp_path)
    assert "| ctf | 0 | 2 | 2 | 3 |" in md and "| ctf | 0.1 | 2 | 6 | 7 |" in md
    assert all(f.stat().st_size > 0 for f in files)
    with pytest.raises(MapError, match=r"`termination` is not a number or a boolean"):
        cells(t, MapSpec("termination", "payload_mass"))


def test_a_worker_that_dies_under_a_run_is_a_failed_row(tmp_path):
    import dask

    spec = load_spec(_spec(tmp_path, "die", 'set = ["duration = 0.3", "logging.chunk_s = 0.3", '
                           '\'controller.entry = "campaign_helpers:die"\']\n'
                           '[grid]\nseed = [1]\n"controller.kind" = ["baseline", "python"]\n'))
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        r = run_campaign(spec, tmp_path / "out", workers=2, progress=False, report=False)
    rows = {row["controller.kind"]: row for row in r.table.to_pylist()}
    assert rows["baseline"]["status"] == "ok" and rows["baseline"]["termination"] == "completed"
    assert rows["python"]["status"] == "failed" and "KilledWorker" in rows["python"]["error"]


def test_the_spec_in_docs_reads_and_resolves(tmp_path):
    text = (ROOT / "docs" / "campaigns.md").read_text()
    block = text.split("```toml\n", 1)[1].split("```", 1)[0]
    p = tmp_path / "doc.toml"
    p.write_text(block)
    spec = load_spec(p)
    runs = spec.runs("v")
    assert len(runs) == 3 * 5 * 5 * 2 * 4 and spec.maps[0].y == "controller"


@pytest.mark.parametrize("name, n", [("smoke", 8), ("payload-robustness", 300)])
def test_shipped_specs_resolve(name, n):
    spec = load_spec(ROOT / "campaigns" / f"{name}.toml")
    assert len(spec.runs("v")) == n


PLANNED = '''set = ["duration = 0.5", "trajectory.settle = 0.5", "logging.chunk_s = 0.5"]
[grid]
seed = [1, 2]
'''


def test_planned_mission_flies_on_workers_that_cannot_read_its_plan(tmp_path):
    """A base scenario flying a planner mission (trajectory segments ``{plan = ...}``, the
    mission file in a folder beside the flight): the workers get the mission's tables and
    its planned reference with the job, so they read no plan file and plan nothing. The
    flight names its plan relative to itself, a path the workers (started elsewhere) could
    not resolve; the mission is moved away once the runs are resolved, so a worker that
    tried to read it would fail its run."""
    from deltaquad.campaign import engine

    work = tmp_path / "user"
    (work / "plans").mkdir(parents=True)
    (work / "plans" / "pick.toml").write_text((ROOT / "scenarios" / "pick_shelf.toml").read_text())
    flight = (ROOT / "scenarios" / "pick_shelf_flight.toml").read_text().replace('"pick_shelf.toml"',
                                                                                 '"plans/pick.toml"')
    assert flight.count("plans/pick.toml") == 2
    (work / "flight.toml").write_text(flight)
    spec = load_spec(_spec(tmp_path, "planned", PLANNED, work / "flight.toml"))
    runs = spec.runs(code_version())
    assert len(runs) == 2 and all(set(r.plans) == {"plans/pick.toml"} for r in runs)
    real_execute = engine.execute

    def execute_without_the_plan_file(*args, **kw):
        (work / "plans" / "pick.toml").rename(work / "moved.toml")
        return real_execute(*args, **kw)

    engine.execute = execute_without_the_plan_file
    try:
        r = run_campaign(spec, tmp_path / "out", workers=2, progress=False, report=False)
    finally:
        engine.execute = real_execute
    assert not (work / "plans" / "pick.toml").exists()
    rows = r.table.to_pylist()
    assert [row["status"] for row in rows] == ["ok", "ok"], [row["error"] for row in rows]
    assert all(row["termination"] == "completed" and row["sim_time_s"] == pytest.approx(1.0) for row in rows)
    # the workers flew the flight the client resolved: the same figures as flying it here
    from deltaquad.sim.runner import run_scenario

    for row in rows:
        here = run_scenario(next(x for x in runs if x.run_id == row["run_id"]).scenario, None)
        for k in ("max_position_error_m", "rms_attitude_error_deg", "energy_used_J"):
            assert row[k] == here[k], (k, row[k], here[k])
    # the mission's tables are part of each run's identity: an edited mission is a new run
    (work / "moved.toml").rename(work / "plans" / "pick.toml")
    text = (work / "plans" / "pick.toml").read_text()
    (work / "plans" / "pick.toml").write_text(text.replace("margin = 0.05", "margin = 0.06"))
    edited = load_spec(_spec(tmp_path, "planned", PLANNED, work / "flight.toml")).runs(code_version())
    assert {x.run_id for x in edited}.isdisjoint({x.run_id for x in runs})


def test_runs_per_task_is_guided_by_the_runs_left():
    from deltaquad.campaign.engine import runs_per_task

    assert [runs_per_task(n, 2) for n in (1, 3, 4, 7, 8, 11, 12, 15, 16, 300, 10_000)] == [1, 1, 1, 1, 2, 2, 3, 3, 4, 4, 4]
    assert runs_per_task(300, 2, cap=1) == 1 and runs_per_task(100, 0) == 4  # no thread yet: as for one
    # a campaign's tasks: every run exactly once, large tasks first, single runs at the end
    left, sizes = 300, []
    while left:
        sizes.append(min(runs_per_task(left, 2), left))
        left -= sizes[-1]
    assert sum(sizes) == 300 and sizes == sorted(sizes, reverse=True) and sizes[0] == 4 and sizes[-7:] == [1] * 7 and sizes[-8] == 2


def test_a_batch_whose_worker_dies_is_split_into_its_runs(tmp_path):
    """Tasks of several runs (a campaign of 34 runs goes out four runs per task at first): a
    task whose worker dies is sent again run by run, so only the run that kills its worker
    is a failed row and its task-mate flies."""
    import pickle

    import dask
    from dask.distributed import Client

    from deltaquad.campaign import engine
    from deltaquad.campaign.worker import job

    code = code_version()
    ok = load_spec(_spec(tmp_path, "ok", 'set = ["duration = 0.1", "trajectory.settle = 0.0", "logging.chunk_s = 0.1"]\n'
                         '[grid]\nseed = {range = [1, 34]}\n')).runs(code)
    die = load_spec(_spec(tmp_path, "die", 'set = ["duration = 0.1", "trajectory.settle = 0.0", "logging.chunk_s = 0.1", '
                          '\'controller.entry = "campaign_helpers:die"\', \'controller.kind = "python"\']\n'
                          '[grid]\nseed = [1]\n')).runs(code)
    jobs = [job(r, "batch", code) for r in die + ok]
    rows = []

    class Rows:
        def write(self, row):
            rows.append(row)

    class Spy:  # the engine's view of the client, recording the runs of each task
        def __init__(self, c):
            self.c, self.sizes = c, []

        def nthreads(self):
            return self.c.nthreads()

        def map(self, fn, batches, **kw):
            self.sizes += [len(pickle.loads(b)) for b in batches]  # each task's jobs, packed
            return self.c.map(fn, batches, **kw)

    # no retry of a task whose worker died, and one task per worker at a time (the others
    # wait on the scheduler), so no task but the killer's is on a dying worker
    with dask.config.set({"distributed.scheduler.allowed-failures": 0, "distributed.scheduler.worker-saturation": 1.0}):
        cluster = engine.local_cluster(2)
    client = Client(cluster)
    try:
        spy = Spy(client)
        failed = engine.execute(jobs, Rows(), client=spy)
    finally:
        engine.close_cluster(client, cluster)
    assert failed == 1 and len(rows) == 34 and {r["run_id"] for r in rows} == {j["run_id"] for j in jobs}
    by_id = {r["run_id"]: r for r in rows}
    assert by_id[die[0].run_id]["status"] == "failed" and "KilledWorker" in by_id[die[0].run_id]["error"]
    assert all(by_id[r.run_id]["status"] == "ok" for r in ok)
    # the first task held the killer and three more runs; after it died, each went again alone
    assert spy.sizes[:5] == [4, 4, 4, 4, 4] and sum(spy.sizes) == 34 + 4, spy.sizes


def test_runs_go_out_longest_first(tmp_path):
    """The engine sends the runs with the most physics steps first (a job's ``ticks``: its
    simulated time over the physics step), equal ones in the spec's order, so the short
    runs fill the workers' ends."""
    import pickle

    from dask.distributed import Client

    from deltaquad.campaign import engine
    from deltaquad.campaign.worker import job

    code = code_version()
    runs = load_spec(_spec(tmp_path, "lengths", 'set = ["trajectory.settle = 0.0", "logging.chunk_s = 0.1"]\n'
                           '[grid]\nduration = [0.1, 0.3, 0.2]\nseed = [1, 2]\n')).runs(code)
    jobs = [job(r, "lengths", code) for r in runs]
    dt = runs[0].scenario.physics.timestep
    assert [j["ticks"] for j in jobs] == [round(r.scenario.duration / dt) for r in runs]
    assert sorted({j["ticks"] for j in jobs}) == [round(0.1 / dt), round(0.2 / dt), round(0.3 / dt)]
    order = engine.longest_first(jobs)
    ticks = [j["ticks"] for j in order]
    assert ticks == sorted(ticks, reverse=True) and sorted(j["run_id"] for j in order) == sorted(j["run_id"] for j in jobs)
    for t in set(ticks):  # equal lengths keep the given order
        assert [j["run_id"] for j in order if j["ticks"] == t] == [j["run_id"] for j in jobs if j["ticks"] == t]

    sent = []

    class Spy:
        def __init__(self, c):
            self.c = c

        def nthreads(self):
            return self.c.nthreads()

        def map(self, fn, batches, **kw):
            sent.extend(j["run_id"] for b in batches for j in pickle.loads(b))
            return self.c.map(fn, batches, **kw)

    rows = []

    class Rows:
        def write(self, row):
            rows.append(row)

    cluster = engine.local_cluster(2)
    client = Client(cluster)
    try:
        assert engine.execute(jobs, Rows(), client=Spy(client)) == 0
    finally:
        engine.close_cluster(client, cluster)
    assert sent == [j["run_id"] for j in order] and len(rows) == 6


def test_a_local_cluster_gives_the_environment_back(tmp_path, monkeypatch):
    """A nanny writes its pre-spawn variables (OMP_NUM_THREADS=1, ...; with Dask's defaults
    MALLOC_TRIM_THRESHOLD_ too) and PYTHONHASHSEED, __DASK_PARENT_PID into this process's
    environment before it spawns a worker: the engine's close_cluster puts back the whole
    environment (unset where nothing was), for a cluster of local_cluster and for the one
    run_campaign makes itself (the test passes alone: nothing left by an earlier cluster)."""
    for k in ("PYTHONHASHSEED", "__DASK_PARENT_PID"):
        monkeypatch.delenv(k, raising=False)
    from dask.distributed import Client

    from deltaquad.campaign import engine

    for k in ("OMP_NUM_THREADS", "MALLOC_TRIM_THRESHOLD_"):
        monkeypatch.delenv(k, raising=False)
    monkeypatch.setenv("MKL_NUM_THREADS", "3")  # set before: kept (the nanny takes the process's value)
    before = dict(os.environ)
    cluster = engine.local_cluster(1, {})  # Dask's own settings
    client = Client(cluster)
    try:
        seen = {k: os.environ.get(k) for k in ("OMP_NUM_THREADS", "MALLOC_TRIM_THRESHOLD_", "MKL_NUM_THREADS")}
    finally:
        engine.close_cluster(client, cluster)
    assert seen == {"OMP_NUM_THREADS": "1", "MALLOC_TRIM_THRESHOLD_": "65536", "MKL_NUM_THREADS": "3"}
    assert dict(os.environ) == before
    spec = load_spec(_spec(tmp_path, "env", 'set = ["duration = 0.2", "logging.chunk_s = 0.2"]\n[grid]\nseed = [1]\n'))
    r = run_campaign(spec, tmp_path / "out", workers=1, progress=False, report=False)
    assert (r.ran, r.failed) == (1, 0) and dict(os.environ) == before
