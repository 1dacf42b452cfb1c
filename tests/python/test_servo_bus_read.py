"""The servo bus' read path (firmware/src/dq_servo_bus.c): the READ transaction's byte-wise
reception and the three-servo reader, in C on the host (tests/firmware/servo_bus_test.c, fed
byte streams on a simulated clock) and through deltaquad.servo_bus against ROBOTIS' own
Protocol 1.0 packet handler (dynamixel-sdk): present position and load replies parsed by both,
whole, in pieces, after noise, corrupted."""

import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from dynamixel_sdk import COMM_RX_CORRUPT, COMM_RX_TIMEOUT, COMM_SUCCESS, DXL_MAKEWORD, Protocol1PacketHandler

from deltaquad import servo_bus as sb
from test_servo_bus import FakePort, status_packet  # the SDK's port without a serial port, a status

ROOT = Path(__file__).resolve().parents[2]
PH = Protocol1PacketHandler()
RNG = np.random.default_rng(24)
SERVOS = [(1, 512.0, 1), (2, 480.0, -1), (3, 530.0, 1)]


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    cc = shutil.which("gcc") or shutil.which("cc")
    exe = tmp_path_factory.mktemp("sb") / "servo_bus_test"
    subprocess.run([cc, "-std=c11", "-Wall", "-Wextra", "-Werror", "-I", str(ROOT / "firmware/include"),
                    str(ROOT / "firmware/src/dq_servo_bus.c"), str(ROOT / "tests/firmware/servo_bus_test.c"),
                    "-lm", "-o", str(exe)], check=True, capture_output=True, text=True)
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout
    return {k: _value(v) for k, v in (ln.split("=", 1) for ln in out.splitlines())}


def _value(v):
    try:
        return float(v)
    except ValueError:
        return v  # a status name


def present_reply(sid, error, pos, speed, load):
    return status_packet(sid, error, b"".join(int(v).to_bytes(2, "little") for v in (pos, speed, load)))


def sdk_read(stream, sid, length=6):
    data, result, error = PH.readRx(FakePort(stream), sid, length)
    return bytes(data), result, error


def split(b, rng):
    cuts = sorted(rng.choice(np.arange(1, len(b)), size=min(3, len(b) - 1), replace=False)) if len(b) > 1 else []
    return [b[i:j] for i, j in zip([0, *cuts], [*cuts, len(b)])]


# ---- the C state machine on the host


def test_timeout_and_budget_at_1_mbaud(host):
    # status of 12 bytes (120 us) + 20 us return delay + 2 characters + 100 us
    assert host["timeout_us"] == 260
    assert host["budget_write_us"] == pytest.approx(230 + 20)
    assert host["budget_read_us"] == pytest.approx(3 * (80 + 20 + 120 + 20))
    assert host["budget_total_us"] == pytest.approx(970)
    assert host["budget_worst_us"] == pytest.approx(250 + 3 * (80 + 260 + 20))


def test_good_reply_whole_bytewise_and_split(host):
    for mode in ("whole", "bytewise", "split5"):
        assert host[f"good_{mode}"] == "ok"
        assert host[f"good_{mode}_pos"] == 600
    # what to ask the UART for: the whole status, then the rest its length field says
    assert (host["needed_0"], host["needed_4"], host["needed_9"]) == (12, 8, 3)
    # bytes after the reply are left to the caller
    assert host["trailing"] == "ok" and host["trailing_used"] == 12


def test_noise_before_the_header_is_dropped(host):
    for mode in ("noise", "noise_bytewise"):
        assert host[mode] == "ok"
        assert host[f"{mode}_dropped"] == 15  # every byte before the packet's own 0xFF 0xFF
    assert host["noise_pos"] == 1023


def test_bad_checksum_wrong_id_echo_missing_short(host):
    assert host["bad_checksum"] == "bad checksum"
    assert host["bad_param_bit"] == "bad checksum"
    # another servo's reply is skipped: alone it leads to the timeout, the right one after it is taken
    assert host["wrong_id"] == "timeout" and host["wrong_id_count"] == 1
    assert host["wrong_id_then_right"] == "ok" and host["wrong_id_then_right_pos"] == 601
    assert host["echo"] == "ok" and host["echo_count"] == 1
    assert host["missing"] == "timeout"
    assert host["short"] == "short packet"
    assert host["noise_only"] == "timeout"


def test_each_error_bit_is_surfaced(host):
    for bit in range(7):
        assert host[f"error_bit{bit}"] == "servo reported an error"
        assert host[f"error_bit{bit}_byte"] == 1 << bit
    # an instruction error without data: the length is wrong, the error byte is kept
    assert host["no_data"] == "bad length field" and host["no_data_error"] == 64


def test_reader_cycle_conversions_counters_and_age(host):
    tpr = sb.TICKS_PER_RAD
    for i in range(3):
        assert host[f"cycle_packet{i}_id"] == i + 1 and host[f"cycle_packet{i}_addr"] == 36
        assert host[f"cycle_reply{i}"] == "ok"
    assert host["cycle_done"] == 1
    assert host["reader_init"] == "ok"
    assert host["reader_init_bad_direction"] == "bad argument"
    assert host["before_any_theta0_isnan"] == 1
    # ticks 612, 400, 530 at zeros 512, 480, 530 and directions +1, -1, +1
    assert host["theta0"] == pytest.approx(100 / tpr, rel=1e-6)
    assert host["theta1"] == pytest.approx(80 / tpr, rel=1e-6)
    assert host["theta2"] == 0.0
    # loads 512 (counter-clockwise), 1024 + 256 (clockwise, servo reversed), 1023
    assert host["load0"] == pytest.approx(512 / 1023, rel=1e-6)
    assert host["load1"] == pytest.approx(256 / 1023, rel=1e-6)
    assert host["load2"] == pytest.approx(1.0)
    assert host["torque0"] == pytest.approx(512 / 1023 * 2.6, rel=1e-6)
    assert host["torque2"] == pytest.approx(2.6, rel=1e-6)
    # second cycle: an overload status (taken), a silent servo (timeout), a bad checksum
    assert host["cycle2_servo2_before"] == "pending" and host["cycle2_servo2"] == "timeout"
    assert host["cycle2_servo3"] == "bad checksum"
    assert (host["stats_cycles"], host["stats_reads"], host["stats_ok"]) == (2, 6, 4)
    assert (host["stats_timeouts"], host["stats_bad_checksums"]) == (1, 1)
    assert (host["stats_servo_errors"], host["stats_overload"], host["stats_last_error"]) == (1, 1, 32)
    assert host["theta0_cycle2"] == pytest.approx(101 / tpr, rel=1e-6)
    # servos 2 and 3 keep the first cycle's reading, 10.6 ms old: within 25 ms, not within 5 ms
    assert host["fresh25_theta1"] == host["theta1"] and host["fresh25_theta2"] == 0.0
    assert host["fresh25_torque0"] == pytest.approx(100 / 1023 * 2.6, rel=1e-6)
    assert (host["fresh5_isnan0"], host["fresh5_isnan1"], host["fresh5_isnan2"]) == (0, 1, 1)
    assert host["stale_all_nan"] == 1


def test_exchange_hands_over_the_latest(host):
    assert host["exchange_empty"] == 0
    assert host["exchange_take1"] == 1 and host["exchange_theta0_1"] == host["theta0_cycle2"]
    assert host["exchange_take2"] == 1 and host["exchange_theta0_2"] == 0.5
    assert host["exchange_seq"] == 4


# ---- against the SDK, through deltaquad.servo_bus


def test_present_state_replies_parse_as_the_sdk_parses_them():
    timeout = sb.status_timeout_us()
    for _ in range(300):
        sid = int(RNG.integers(0, 253))
        pos, speed, load = (int(v) for v in RNG.integers(0, 2048, size=3))
        err = int(RNG.choice([0, 0, 0, *[1 << b for b in range(7)]]))
        reply = present_reply(sid, err, pos, speed, load)
        noise = bytes(RNG.integers(0, 255, size=int(RNG.integers(0, 6))).astype(np.uint8))
        noise = bytes(b for b in noise if b != 0xFF)  # noise without a header of its own
        stream = noise + reply
        data, result, error = sdk_read(stream, sid)
        assert result == COMM_SUCCESS
        ours = sb.receive(sid, sb.ADDR_PRESENT_POSITION, 6, split(stream, RNG), timeout)
        assert ours["status"] == ("ok" if err == 0 else "servo reported an error")
        assert ours["params"] == data and ours["error"] == error
        assert ours["noise"] == len(noise)
        assert DXL_MAKEWORD(data[0], data[1]) == pos and DXL_MAKEWORD(data[4], data[5]) == load


def test_other_ids_corruption_and_silence_agree_with_the_sdk():
    timeout = sb.status_timeout_us()
    for _ in range(200):
        sid = int(RNG.integers(0, 253))
        reply = present_reply(sid, 0, *(int(v) for v in RNG.integers(0, 1024, size=3)))
        # another servo's reply first: the SDK's readRx and ours skip it
        other = present_reply((sid + 1) % 253, 0, 1, 2, 3)
        data, result, _ = sdk_read(other + reply, sid)
        ours = sb.receive(sid, 36, 6, [other + reply], timeout)
        assert result == COMM_SUCCESS and ours["status"] == "ok" and ours["params"] == data
        assert ours["other_ids"] == 1
        # a flipped bit in the params or the checksum: corrupt for both
        bad = bytearray(reply)
        bad[int(RNG.integers(5, len(bad)))] ^= 1 << int(RNG.integers(0, 8))
        assert sdk_read(bytes(bad), sid)[1] == COMM_RX_CORRUPT
        assert sb.receive(sid, 36, 6, [bytes(bad)], timeout)["status"] == "bad checksum"
        # cut short: the SDK's corrupt-on-timeout, our short packet; nothing: timeout for both
        cut = reply[: int(RNG.integers(1, len(reply)))]
        assert sdk_read(cut, sid)[1] in (COMM_RX_CORRUPT, COMM_RX_TIMEOUT)
        assert sb.receive(sid, 36, 6, [cut], timeout)["status"] == "short packet"
    assert sdk_read(b"", 1)[1] == COMM_RX_TIMEOUT
    assert sb.receive(1, 36, 6, [], timeout)["status"] == "timeout"


def test_echo_of_the_read_is_skipped():
    # a transceiver whose receiver stays on hears our READ: the SDK would take it for the
    # status (same id), the driver recognises it
    echo = sb.read(4, sb.ADDR_PRESENT_POSITION, 6)
    reply = present_reply(4, 0, 700, 0, 5)
    ours = sb.receive(4, 36, 6, [echo[:5], echo[5:] + reply[:3], reply[3:]])
    assert ours["status"] == "ok" and ours["echoes"] == 1
    assert ours["params"] == reply[5:11]
    sdk_data, sdk_result, _ = sdk_read(echo + reply, 4)
    assert sdk_result == COMM_SUCCESS and sdk_data != reply[5:11]


def test_read_cycle_converts_with_each_servo_zero_and_direction():
    for _ in range(50):
        pos = [int(v) for v in RNG.integers(0, 1024, size=3)]
        load = [int(v) for v in RNG.integers(0, 2048, size=3)]
        replies = [present_reply(i, 0, p, 0, ld) for (i, _, _), p, ld in zip(SERVOS, pos, load)]
        out = sb.read_cycle(SERVOS, replies)
        assert out["results"] == ["ok"] * 3 and out["stats"]["ok"] == 3
        for (i, zero, d), p, ld, rd in zip(SERVOS, pos, load, out["readings"]):
            data, result, _ = sdk_read(present_reply(i, 0, p, 0, ld), i)
            assert result == COMM_SUCCESS
            tick, raw = DXL_MAKEWORD(data[0], data[1]), DXL_MAKEWORD(data[4], data[5])
            assert rd["position_raw"] == tick and rd["load_raw"] == raw
            # the existing joint conversion: tick = zero + d theta TICKS_PER_RAD
            assert rd["theta"] == pytest.approx(sb.tick_to_angle(tick, zero, d), abs=1e-7)
            assert rd["theta"] == pytest.approx(d * (tick - zero) * math.radians(300) / 1023, abs=1e-6)
            frac = (raw & 0x3FF) / 1023 * (-1 if raw & 0x400 else 1) * d
            assert rd["load"] == pytest.approx(frac, abs=1e-6)
            assert rd["torque"] == pytest.approx(frac * sb.STALL_TORQUE_NM, abs=1e-6)
    # a silent servo and an error bit
    replies = [present_reply(1, 0x24, 600, 0, 0), b"", present_reply(3, 0, 500, 0, 0)]
    out = sb.read_cycle(SERVOS, replies)
    assert out["results"] == ["servo reported an error", "timeout", "ok"]
    assert not out["readings"][1]["valid"] and math.isnan(out["readings"][1]["theta"])
    assert out["error_bits"]["overload"] == 1 and out["error_bits"]["overheating"] == 1
    assert out["stats"]["timeouts"] == 1 and out["stats"]["servo_errors"] == 1
    # the checksum or instruction bit: the servo did not take the READ, its data is no reading
    for err in (0x10, 0x40):
        out = sb.read_cycle(SERVOS, [present_reply(1, err, 600, 0, 0), *replies[1:]])
        assert out["results"][0] == "servo reported an error"
        assert not out["readings"][0]["valid"] and out["stats"]["rejected"] == 1
        assert out["readings"][2]["valid"]


def test_the_cycle_fits_the_servo_period():
    b = sb.budget()
    assert b["total_us"] == pytest.approx(970.0) and b["share"] == pytest.approx(0.097)
    assert b["worst_us"] < 1e6 / b["rate_hz"]


def test_bad_arguments_of_the_read_path_are_named():
    with pytest.raises(ValueError, match="return_delay_us 600.* not in 0..508"):
        sb.read_cycle(SERVOS, [b""] * 3, return_delay_us=600.0)
    with pytest.raises(ValueError, match="direction"):
        sb.read_cycle([(1, 512.0, 0), *SERVOS[1:]], [b""] * 3)
    with pytest.raises(ValueError, match="servo id 254"):
        sb.receive(254, 36, 6, [])
