"""``deltaquad run``: the scenario file, --duration/--seed/--set, metrics.json, errors
that name the field, the value and the limit."""

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PY = ["--set", "controller.kind=python", "--set", "controller.entry=hover_controller:factory"]


def run(*args):
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).parent))
    return subprocess.run([sys.executable, "-m", "deltaquad.cli", "run", *args], capture_output=True, text=True,
                          env=env, cwd=ROOT, timeout=300)


def test_run_hover_writes_log_and_metrics(tmp_path):
    r = run("scenarios/hover.toml", "--out", str(tmp_path), "--duration", "2", "--seed", "5", "--no-progress",
            "--set", "payload.mass=0.04", "--set", "wind.mean=[2,0,0]", *PY)
    assert r.returncode == 0, r.stderr
    m = json.loads((tmp_path / "metrics.json").read_text())
    for key in ("sim_time_s", "wall_time_s", "max_position_error_m", "rms_attitude_error_deg", "energy_used_J",
                "battery_voltage_min_V", "radio_packets_lost"):
        assert key in m
    assert m["sim_time_s"] == 2.0 and m["seed"] == 5
    meta = json.loads((tmp_path / "log" / "meta.json").read_text())
    assert meta["scenario"]["payload"]["mass"] == 0.04
    assert meta["scenario"]["wind"]["mean"] == [2.0, 0.0, 0.0]
    import pyarrow.parquet as pq

    truth = pq.read_table(tmp_path / "log" / "truth")  # a stream directory reads as one table
    assert truth.num_rows == round(2.0 * meta["scenario"]["logging"]["truth_hz"])  # 2 s at the truth rate
    assert truth.column_names[:4] == ["t", "px", "py", "pz"]


def test_bad_override_names_field_value_and_limit(tmp_path):
    r = run("scenarios/hover.toml", "--out", str(tmp_path), "--set", "battery.soc_initial=1.5", *PY)
    assert r.returncode == 2
    assert "BatteryParams.soc_initial = 1.5 is invalid: must be within [0, 1]" in r.stderr
    r = run("scenarios/hover.toml", "--out", str(tmp_path), "--set", "wind.meen=[1,0,0]", *PY)
    assert r.returncode == 2 and "wind.meen is not a field of WindParams" in r.stderr


def test_baseline_controller_needs_the_core_flight_controller(tmp_path):
    import deltaquad._core as core

    r = run("scenarios/hover.toml", "--out", str(tmp_path), "--duration", "0.2", "--no-progress")
    if hasattr(core, "FlightController"):
        assert r.returncode == 0, r.stderr
    else:
        assert r.returncode == 2 and "FlightController" in r.stderr


def test_no_progress_bar_when_stderr_is_not_a_terminal(tmp_path):
    # stderr captured into a pipe (a log file, CI): no bar and no carriage returns or escape codes
    r = run("scenarios/hover.toml", "--out", str(tmp_path), "--duration", "0.5")
    assert r.returncode == 0, r.stderr
    assert "\r" not in r.stderr and "\x1b" not in r.stderr and "sim s" not in r.stderr, r.stderr[:200]
    assert "run: completed" in r.stdout
