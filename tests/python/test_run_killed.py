"""A run killed with SIGKILL keeps its log readable up to the last finished part; readers
ignore temporary leftovers; ``deltaquad summary`` gives partial metrics."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from deltaquad.sim.logio import read_stream_numpy
from deltaquad.sim.summary import summarise, temp_leftovers

ROOT = Path(__file__).resolve().parents[2]


def test_sigkill_leaves_a_readable_partial_log(tmp_path):
    out = tmp_path / "run"
    # parts of 1 s made of four 0.25 s chunks (by simulated time only), so that several parts
    # land before the kill; perfect sensors for speed; 600 s on a 10 A h pack (the default pack
    # lands the vehicle after about 40 s), so that the run (480 s of flight at 140x real time or
    # less: 3.4 s or more) is still flying when the kill comes
    args = [sys.executable, "-m", "deltaquad.cli", "run", str(ROOT / "scenarios" / "hover.toml"), "--out", str(out),
            "--set", "duration=600", "--no-progress", "--set", "logging.chunk_s=0.25", "--set", "logging.part_s=1.0",
            "--set", "logging.part_wall_s=inf", "--set", "sensors.perfect=true", "--set", "battery.capacity_Ah=10"]
    proc = subprocess.Popen(args, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    rng = np.random.default_rng(17)
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and len(list((out / "log" / "truth").glob("part-*.parquet"))) < 3:
            time.sleep(0.05)
        time.sleep(float(rng.uniform(0.0, 0.5)))  # a random moment inside the run
        assert proc.poll() is None, "the run ended before it could be killed"
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    assert not (out / "metrics.json").exists()
    # a leftover temporary part (as a kill during a write leaves it) is never read as data
    tmp = out / "log" / "truth" / ".part-99999.parquet.tmp"
    tmp.write_bytes(b"PAR1 half written")
    truth = read_stream_numpy(out, "truth")
    n = len(truth["t"])
    from deltaquad.sim.scenario import load_scenario

    rows = round(1.0 * load_scenario(ROOT / "scenarios" / "hover.toml").logging.truth_hz)  # one part's
    assert n >= 3 * rows and n % rows == 0  # whole parts only: the chunks after the last part are lost
    assert np.all(np.diff(truth["t"]) > 0) and truth["t"][0] == 0.0
    assert pq.read_table(out / "log" / "truth").num_rows == n  # pyarrow skips dot-files too
    m = summarise(out)
    assert m["partial"] is True and m["termination"] == "incomplete"
    # planned: the 5 s settle hover and the 600 s experiment, in sim time like sim_time_s
    assert 2.9 <= m["sim_time_s"] < 605.0 and m["planned_duration_s"] == 605.0 and m["settle_s"] == 5.0
    assert m["max_position_error_m"] < 0.2  # a hover in light wind, not a drift away
    left = temp_leftovers(out)  # ours, and the part the kill interrupted if it struck mid-write
    assert tmp in left and all(p.name.startswith(".part-") and p.name.endswith(".parquet.tmp") for p in left)
    # the CLI: clean the leftovers, write partial metrics (strict JSON)
    r = subprocess.run([sys.executable, "-m", "deltaquad.cli", "summary", str(out), "--clean", "--write"], cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert not tmp.exists() and temp_leftovers(out) == []
    saved = json.loads((out / "metrics.json").read_text())
    assert saved["partial"] is True and saved["sim_time_s"] == m["sim_time_s"]


def test_summary_of_a_finished_run_and_of_a_non_run(tmp_path):
    from deltaquad.sim.runner import run_scenario
    from deltaquad.sim.scenario import load_scenario

    s = load_scenario(ROOT / "scenarios" / "hover.toml", ["duration=0.3", "sensors.perfect=true"])
    done = run_scenario(s, tmp_path / "r")
    m = summarise(tmp_path / "r")
    assert m["partial"] is False and m["termination"] == done["termination"] == "completed"
    r = subprocess.run([sys.executable, "-m", "deltaquad.cli", "summary", str(tmp_path)], cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "not a run directory" in r.stderr and "Traceback" not in r.stderr


def test_partial_summary_plans_the_settle_and_the_experiment(tmp_path):
    """A run cut short after its end (metrics.json lost): the partial summary's planned
    duration is the whole sim time, the settle hover included, and the log reached it."""
    from deltaquad.sim.runner import run_scenario
    from deltaquad.sim.scenario import load_scenario
    from deltaquad.sim.summary import planned_sim_time

    s = load_scenario(ROOT / "scenarios" / "hover.toml",
                      ["duration=0.2", "trajectory.settle=0.3", "sensors.perfect=true", "logging.chunk_s=0.1"])
    run_scenario(s, tmp_path / "r")
    (tmp_path / "r" / "metrics.json").unlink()
    m = summarise(tmp_path / "r")
    assert m["partial"] is True and m["planned_duration_s"] == 0.5 and m["settle_s"] == 0.3
    assert 0.48 < m["sim_time_s"] <= m["planned_duration_s"]  # the whole plan was logged (to its last row)
    # a log written without planned_sim_time_s: settle + duration from its scenario
    meta = json.loads((tmp_path / "r" / "log" / "meta.json").read_text())
    assert meta.pop("planned_sim_time_s") == 0.5
    assert planned_sim_time(meta) == 0.5
