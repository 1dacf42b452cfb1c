"""The Crazyflie servo bus task (firmware/crazyflie/src/dq_cf_servo_uart.c) run on the host
against stand-ins of the firmware's headers on a simulated clock (tests/firmware/cf_bus_test.c:
a 1 Mbaud USART, the driver-enable pin, the uart2 reception with its 1 ms tick timeout, three
simulated RX-24F): its real loop writes the goals, reads the three servos back, times out a
silent one at the tick after its deadline, skips echoes, and hands the readings over."""

import math
import shutil
import subprocess
from pathlib import Path

import pytest

from deltaquad import servo_bus as sb

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def bus(tmp_path_factory):
    cc = shutil.which("gcc") or shutil.which("cc")
    exe = tmp_path_factory.mktemp("cfbus") / "cf_bus_test"
    subprocess.run([cc, "-std=c11", "-Wall", "-Wextra", "-Werror", "-I", str(ROOT / "tests/firmware/cf_bus_standin"),
                    "-I", str(ROOT / "firmware/include"), "-I", str(ROOT / "firmware/crazyflie/src"),
                    str(ROOT / "tests/firmware/cf_bus_test.c"), str(ROOT / "firmware/src/dq_servo_bus.c"), "-lm",
                    "-o", str(exe)], check=True, capture_output=True, text=True)
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout
    return {k: float(v) for k, v in (ln.split("=") for ln in out.split())}


def test_every_cycle_writes_the_goals_and_reads_the_three_servos(bus):
    assert bus["all.sent"] == 3 and bus["all.reads"] == 9 and bus["all.ok"] == 9
    assert bus["all.timeouts"] == 0 and bus["all.late_replies"] == 0
    # the return delays read from the servos at the start (control table 5, 2 us a unit)
    assert (bus["all.rdt1"], bus["all.rdt2"], bus["all.rdt3"]) == (20, 20, 200)
    # goal 230 us, then per servo READ 80 us + its return delay + 120 us of status
    assert bus["all.cycle_max_us"] == 230 + 3 * (80 + 120) + 20 + 20 + 200
    # the bus is released after each packet, outside any suspended scheduler
    assert bus["all.collisions"] == 0 and bus["all.de_high_after"] == 0
    assert bus["all.suspend_depth"] == 1 and bus["all.suspended_after"] == 0


def test_readings_reach_the_controller_in_joint_angles_and_newton_metres(bus):
    tpr = sb.TICKS_PER_RAD
    assert bus["all.theta1"] == pytest.approx(100 / tpr, rel=1e-6)  # tick 612, zero 512
    assert bus["all.theta2"] == pytest.approx(80 / tpr, rel=1e-6)   # tick 400, zero 480, reversed
    assert bus["all.theta3"] == 0.0
    assert bus["all.torque1"] == pytest.approx(512 / 1023 * sb.STALL_TORQUE_NM, rel=1e-6)
    assert bus["all.torque2"] == pytest.approx(256 / 1023 * sb.STALL_TORQUE_NM, rel=1e-6)
    # 30 ms without a cycle: older than the 25 ms limit, no reading
    assert bus["all.stale_nan"] == 1


def test_a_silent_servo_times_out_at_the_tick_after_its_deadline(bus):
    assert bus["silent2.ok"] == 6 and bus["silent2.timeouts"] == 3
    assert bus["silent2.rdt2"] == 500  # no answer at the start: the factory return delay
    assert math.isnan(bus["silent2.theta2"]) and math.isnan(bus["silent2.torque2"])
    assert bus["silent2.theta1"] == bus["all.theta1"] and bus["silent2.theta3"] == 0.0
    # servo 2's READ ends at 530 us, its 740 us timeout at 1270 us, declared at the 2 ms tick;
    # servo 3 then answers by 2400 us: inside the 10 ms period
    assert sb.status_timeout_us(return_delay_us=500.0) == 740
    assert bus["silent2.cycle_max_us"] == 2000 + 80 + 200 + 120


def test_echoes_are_skipped(bus):
    assert bus["echo.ok"] == 9 and bus["echo.echoes"] == 9
    assert bus["echo.noise"] == 3 * 23  # the goal SYNC WRITE's echo (broadcast id) is dropped
    assert bus["echo.theta2"] == bus["all.theta2"]


def test_a_reply_after_its_timeout_but_before_the_tick_is_taken_and_counted(bus):
    assert bus["late1.ok"] == 6 and bus["late1.timeouts"] == 0
    assert bus["late1.late_replies"] == 2
    assert bus["late1.theta1"] == bus["all.theta1"]


def test_a_return_delay_status_with_the_checksum_or_instruction_bit_is_refused(bus):
    """The start's return delay READ: a status with the instruction or checksum error bit
    (the servo did not take the READ as sent: its param is not the register) gives the
    factory 500 us, counted; one with the overheating bit carries the register (200 us)."""
    assert bus["rdterr.rdt1"] == 500 and bus["rdtcsum.rdt1"] == 500
    assert bus["rdterr.rdt_rejected"] == 1 and bus["rdtcsum.rdt_rejected"] == 1
    assert bus["rdterr.rdt2"] == 200
    assert bus["all.rdt_rejected"] == 0 and bus["all.rdt_clamped"] == 0
    # the error came with the first status only: every present-state reading is taken
    assert bus["rdterr.ok"] == 6 and bus["rdterr.rejected"] == 0 and bus["rdterr.theta1"] == bus["all.theta1"]


def test_a_return_delay_register_above_254_is_clamped_to_508_us(bus):
    """The RX-24F's register holds 0..254 (2 us a unit): 255 is clamped to 508 us and
    counted; 254 is 508 us as read. Servo 3 then answers 510 us after each READ, inside
    the timeout of a 508 us delay, so the cycle is the goal, the three READs with their
    statuses and the three delays (20, 200, 510 us)."""
    assert bus["rdterr.rdt3"] == 508 and bus["rdterr.rdt_clamped"] == 1
    assert bus["rdtcsum.rdt3"] == 508 and bus["rdtcsum.rdt_clamped"] == 0
    assert sb.status_timeout_us(return_delay_us=508.0) > 510 + 120
    assert bus["rdterr.timeouts"] == 0 and bus["rdterr.cycle_max_us"] == 230 + 3 * (80 + 120) + 20 + 200 + 510
