"""The RX-24F servo bus driver (firmware/src/dq_servo_bus.c via deltaquad.servo_bus) against
ROBOTIS' own Protocol 1.0 packet handler (dynamixel-sdk, the independent reference), byte for
byte, on generated packets; corrupted status packets rejected; the unit conversions."""

import math

import numpy as np
import pytest
from dynamixel_sdk import COMM_RX_CORRUPT, COMM_SUCCESS, GroupSyncWrite, Protocol1PacketHandler

from deltaquad import servo_bus as sb


class FakePort:
    """The SDK's port handler without a serial port: records what is written, serves what
    is queued, times out when the queue is empty."""

    def __init__(self, rx=b""):
        self.written = bytearray()
        self.rx = bytearray(rx)
        self.is_using = False

    def clearPort(self):
        pass

    def writePort(self, packet):
        self.written += bytes(packet)
        return len(packet)

    def readPort(self, n):
        out, self.rx = self.rx[:n], self.rx[n:]
        return list(out)

    def setPacketTimeout(self, n):
        pass

    def isPacketTimeout(self):
        return not self.rx


PH = Protocol1PacketHandler()
RNG = np.random.default_rng(11)


def sdk_sync_write(address, length, values):
    port = FakePort()
    g = GroupSyncWrite(port, PH, address, length)
    for i, v in values.items():
        assert g.addParam(i, list(int(v).to_bytes(length, "little")))
    assert g.txPacket() == COMM_SUCCESS
    return bytes(port.written)


def sdk_parse(packet):
    rx, result = PH.rxPacket(FakePort(packet))
    return bytes(rx), result


def status_packet(sid, error, params):
    body = bytes([sid, len(params) + 2, error, *params])
    return b"\xff\xff" + body + bytes([~sum(body) & 0xFF])


def test_sync_write_matches_the_sdk_byte_for_byte():
    for _ in range(300):
        length = int(RNG.choice([1, 2, 4]))
        n = int(RNG.integers(1, 8))
        ids = RNG.choice(253, size=n, replace=False)
        values = {int(i): int(RNG.integers(0, 2 ** (8 * length))) for i in ids}
        address = int(RNG.integers(0, 50))
        ours = sb.sync_write(address, length, values)
        assert ours == sdk_sync_write(address, length, values), (address, length, values)


def test_read_matches_the_sdk_byte_for_byte():
    for _ in range(200):
        sid, address, length = int(RNG.integers(0, 253)), int(RNG.integers(0, 50)), int(RNG.integers(1, 50))
        port = FakePort()
        PH.readTx(port, sid, address, length)
        assert sb.read(sid, address, length) == bytes(port.written)
    # the RX-24F present position, speed and load in one read
    assert sb.read(1, sb.ADDR_PRESENT_POSITION, 6) == bytes.fromhex("ffff0104022406ce")


def test_status_parsing_agrees_with_the_sdk_and_rejects_corruption():
    for _ in range(200):
        sid = int(RNG.integers(0, 253))
        err = int(RNG.integers(0, 128))
        params = bytes(RNG.integers(0, 256, size=int(RNG.integers(0, 8))).astype(np.uint8))
        pkt = status_packet(sid, err, params)
        rx, result = sdk_parse(pkt)
        assert result == COMM_SUCCESS and rx == pkt
        assert sb.parse_status(pkt) == (sid, err, params)
        # one flipped bit anywhere past the header: the SDK sees corruption, we raise
        k = int(RNG.integers(2, len(pkt)))
        bad = bytearray(pkt)
        bad[k] ^= 1 << int(RNG.integers(0, 8))
        if k == 3:  # the length field: the SDK waits for more bytes (timeout), we reject the size
            with pytest.raises(ValueError, match="short packet|bad length"):
                sb.parse_status(bytes(bad))
            continue
        if k == 2 and bad[2] > 0xFD:
            continue  # the SDK drops such ids as noise before looking at the checksum
        assert sdk_parse(bytes(bad))[1] == COMM_RX_CORRUPT
        with pytest.raises(ValueError, match="bad checksum"):
            sb.parse_status(bytes(bad))
    good = status_packet(3, 0x20, b"\x00\x02")
    with pytest.raises(ValueError, match="short packet"):
        sb.parse_status(good[:-1])
    with pytest.raises(ValueError, match="short packet"):
        sb.parse_status(b"\xff\xff\x01")
    with pytest.raises(ValueError, match="wrong header"):
        sb.parse_status(b"\xff\xfe" + good[2:])
    assert sb.error_names(0x20 | 0x01) == ["input voltage", "overload"]


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="does not fit 2 unsigned bytes"):
        sb.sync_write(30, 2, {1: 70000})
    with pytest.raises(ValueError, match="servo id 254"):
        sb.sync_write(30, 2, {254: 1})
    with pytest.raises(ValueError, match="length must be 1..4"):
        sb.sync_write(30, 5, {1: 1})
    with pytest.raises(ValueError, match="servo id 300"):
        sb.read(300, 36, 2)


def test_goal_packet_is_the_sync_write_of_position_and_speed():
    servos = [(1, 512.0, 1), (2, 500.0, -1), (3, 530.5, 1)]
    theta = [0.3, -0.1, 1.2]
    rate = [13.2, 5.0, 0.0]
    pkt, clamped = sb.goal_packet(servos, theta, rate)
    assert not clamped
    values = {}
    for (i, z, d), t, r in zip(servos, theta, rate):
        pos = round(z + d * t * sb.TICKS_PER_RAD)
        spd = min(1023, max(1, round(r / (0.111 * 2 * math.pi / 60))))
        values[i] = pos | spd << 16
    assert pkt == sdk_sync_write(sb.ADDR_GOAL_POSITION, 4, values)
    assert len(pkt) == 23  # 6 + 2 + 3 x (1 + 4)
    _, clamped = sb.goal_packet(servos, [3.0, 0.0, 0.0], rate)
    assert clamped


def test_tick_angle_conversions_with_zero_and_direction():
    assert sb.TICKS_PER_RAD == pytest.approx(1023 / math.radians(300), rel=1e-6)
    for zero, d in [(512.0, 1), (300.0, -1), (700.25, 1)]:
        for theta in np.linspace(-0.5, 1.2, 9):
            tick, clamped = sb.angle_to_tick(theta, zero, d)
            assert not clamped
            assert tick == round(zero + d * theta * sb.TICKS_PER_RAD)
            # one tick is 0.29 deg: the round trip is within half a tick
            assert abs(sb.tick_to_angle(tick, zero, d) - theta) <= 0.5 / sb.TICKS_PER_RAD + 1e-6
    assert sb.angle_to_tick(-10.0, 512.0, 1) == (0, True)
    assert sb.angle_to_tick(10.0, 512.0, 1) == (1023, True)
    assert sb.angle_to_tick(float("nan"), 512.0, 1) == (0, True)
    # load: bit 10 set is clockwise; along +theta when the servo's direction is +1
    assert sb.load_fraction(1023, 1) == pytest.approx(1.0)
    assert sb.load_fraction(1024 + 512, 1) == pytest.approx(-512 / 1023)
    assert sb.load_fraction(512, -1) == pytest.approx(-512 / 1023)


def test_bus_budget_at_1_mbaud():
    b = sb.budget(1_000_000, 3, 4, 6, return_delay_us=20.0, turnaround_us=0.0, rate_hz=100.0)
    assert b["write_us"] == pytest.approx(230.0)              # 23 bytes x 10 us
    assert b["read_us"] == pytest.approx(3 * (8 + 12) * 10 + 3 * 20.0)
    assert b["total_us"] == pytest.approx(890.0)
    assert b["share"] == pytest.approx(0.089)
    # with the master's turnaround (20 us after each of the 4 packets)
    b = sb.budget(1_000_000, 3, 4, 6, return_delay_us=20.0, turnaround_us=20.0, rate_hz=100.0)
    assert b["total_us"] == pytest.approx(970.0)
    # every reply missing: each READ waits its timeout (12 + 2 characters, 20 + 100 us)
    assert b["worst_us"] == pytest.approx(250.0 + 3 * (80.0 + 260.0 + 20.0))
