"""RX-24F servo: speed and torque limits from the datasheet scaled with the supply
voltage, 0.29 deg resolution, compliance margin, bus rate."""

import math

import numpy as np
import pytest

from deltaquad import _plant
from deltaquad.sim.servo import ServoParams

J = 2e-4  # kg m^2: a Delta upper arm with the rods, reflected to the output


@pytest.mark.parametrize("volts", [12.0, 11.1, 10.0])
def test_speed_limit_respected_and_reached(volts):
    s = ServoParams()
    n = 4000
    _, omega, torque, _ = _plant.servo_run(s.native(), np.full(n, 2.0), volts, 1e-4, J, 0.0, 0.0)
    w0 = s.speed_limit(volts)
    assert np.max(np.abs(omega)) <= w0 * (1 + 1e-9)
    assert np.max(np.abs(omega)) >= 0.95 * w0
    assert np.max(np.abs(torque)) <= s.torque_max(volts) * (1 + 1e-12)


def test_stall_torque_against_a_wall():
    s = ServoParams()
    # a huge inertia: the output barely moves, torque = duty-1 stall torque
    _, _, torque, current = _plant.servo_run(s.native(), np.full(10, 1.0), 11.1, 1e-3, 1e6, 0.0, 0.0)
    assert torque[0] == pytest.approx(2.6 * 11.1 / 12, rel=1e-6)
    assert current[0] == pytest.approx(0.05 + 2.4 * 11.1 / 12, rel=1e-6)


def test_settles_within_the_compliance_margin_and_resolution():
    s = ServoParams()
    goal = math.radians(30.0)
    theta, omega, _, _ = _plant.servo_run(s.native(), np.full(20000, goal), 11.1, 1e-4, J, 0.01, 0.0)
    assert abs(theta[-1] - goal) <= s.compliance_margin + 1.5 * s.resolution
    assert abs(omega[-1]) < 1e-2


def test_goal_held_between_bus_updates():
    s = ServoParams(bus_rate_hz=50.0)
    dt = 1e-3
    goal = np.linspace(0, 1, 1000)  # ramps every tick; the bus samples it every 20 ms
    theta, _, _, _ = _plant.servo_run(s.native(), goal, 11.1, dt, J, 0.0, 0.0)
    theta_fast, _, _, _ = _plant.servo_run(ServoParams(bus_rate_hz=1000.0).native(), goal, 11.1, dt, J, 0.0, 0.0)
    assert not np.allclose(theta, theta_fast)


def test_resolution_is_0_29_deg():
    assert math.degrees(ServoParams().resolution) == pytest.approx(0.2933, abs=1e-3)


def test_the_stall_torque_is_the_firmware_headers():
    """2.6 N m is written once, as DQ_SB_RX24F_STALL_TORQUE_NM_D in firmware/include/
    dq_servo_bus.h: the plant's servo model (dqp::ServoParams' stall torque and present-load
    full scale), its Python mirror and the stand's servo loop take that double, the firmware's
    bus driver (the present load in N m) the float of it."""
    import re
    from pathlib import Path

    from deltaquad import servo_bus
    from deltaquad.sim.params import ServoLoop
    from deltaquad.sim.servo import STALL_TORQUE

    root = Path(__file__).resolve().parents[2]
    header = (root / "firmware/include/dq_servo_bus.h").read_text()
    assert re.search(r"^#define DQ_SB_RX24F_STALL_TORQUE_NM_D 2\.6$", header, re.M)
    n, s = _plant.ServoParams(), ServoParams()
    assert STALL_TORQUE == 2.6
    assert n.stall_torque == n.load_full_scale == s.stall_torque == s.load_full_scale == ServoLoop().stall_torque == 2.6
    assert s.load_noise == 2.6 / 1023
    assert servo_bus.STALL_TORQUE_NM == float(np.float32(2.6))
    # no other definition of the figure in the servo model's sources
    for f in ("plant/include/dqp/servo.hpp", "src/deltaquad/sim/servo.py", "src/deltaquad/sim/params.py"):
        code = "\n".join(ln.split("//")[0] for ln in (root / f).read_text().splitlines())
        assert not re.search(r"[=(]\s*2\.6\b", code), f
