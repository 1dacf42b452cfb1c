"""The health monitor's detections (core/include/dq/health.hpp) raise nothing on healthy
flights: the hover with every sensor model on, and every ch6 scenario (settle and the
whole move). A false detection would fly a hold or a landing the run never asked for."""

from pathlib import Path

import pytest

from deltaquad.sim.runner import HEALTH_FLAGS, run_scenario
from deltaquad.sim.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
CH6 = sorted(p for p in (ROOT / "scenarios" / "ch6").glob("*.toml") if not p.name.startswith("_"))
#: the detections; arm_frozen / hold / landing follow from them
DETECTIONS = {"battery_low", "arm_silent", "arm_stuck", "imu_lost", "imu_stuck", "mocap_lost", "radio_lost"}


def test_detection_names_are_health_flags():
    assert DETECTIONS <= set(HEALTH_FLAGS)


def test_hover_with_every_sensor_model_raises_nothing(tmp_path):
    s = load_scenario(ROOT / "scenarios" / "hover.toml", ["duration=6.0", "trajectory.settle=2.0"])
    assert not s.sensors.perfect and s.radio.loss > 0 and s.wind.sigma != (0.0, 0.0, 0.0)
    m = run_scenario(s, tmp_path / "hover")
    assert m["termination"] == "completed"
    assert m["health"] == [] and m["health_first_s"] == {}
    assert m["mocap_fixes"] > 700 and m["radio_packets_lost"] > 0  # the links were monitored, with losses


@pytest.mark.slow
@pytest.mark.parametrize("path", CH6, ids=lambda p: p.stem)
def test_ch6_scenarios_raise_nothing(tmp_path, path):
    m = run_scenario(load_scenario(path), None)  # the whole scenario: the settle and the moves
    assert m["termination"] == "completed", path.stem
    assert m["health"] == [], (path.stem, m["health_first_s"])
