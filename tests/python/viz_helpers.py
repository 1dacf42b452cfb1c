"""Shared runs of the visualisation tests: short seeded flights written to disk as
``deltaquad run`` writes them."""

from pathlib import Path

from deltaquad.sim.runner import run_scenario
from deltaquad.sim.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
# perfect sensors, calm air, the vehicle starting 0.1 m off its setpoint so that it moves
# (no settle hover: the flight starts off its setpoint)
MOVING = ["sensors.perfect=true", "wind.mean=[0,0,0]", "wind.sigma=[0,0,0]", "radio.loss=0.0",
          "initial.position=[0.1,0.0,0.95]", "trajectory.settle=0.0"]


def write_run(out: Path, duration: float = 1.0, arm: str = "delta", extra=()) -> Path:
    arm_track = ["trajectory.arm={tool = [0.0, 0.0, -0.18]}"] if arm == "serial" else []  # the tool at rest
    s = load_scenario(ROOT / "scenarios" / "hover.toml", [*MOVING, f"duration={duration!r}", f"arm={arm}",
                                                          *arm_track, *extra])
    m = run_scenario(s, out)
    assert m["termination"] == "completed", m
    return out
