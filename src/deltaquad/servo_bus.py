"""The Delta's servo bus: Dynamixel Protocol 1.0 packets of the RX-24F driver in
firmware/ (``firmware/include/dq_servo_bus.h``, plain C, no heap), bound here so
the packets the microcontroller sends, and its byte-wise reception of the servos' replies
(``receive``, ``read_cycle``), can be checked on the host.

Packet ``0xFF 0xFF id length instruction params... checksum`` with
``length = len(params) + 2`` and ``checksum = ~(id + length + instruction + sum(params)) & 0xFF``;
values little-endian. Joint convention of the servos: ``tick = zero_tick + direction * theta *
TICKS_PER_RAD`` (0..1023 ticks over 300 degrees), docs/firmware.md.
"""

from __future__ import annotations

from collections.abc import Mapping

from ._core import servo_bus as _sb

TICKS_PER_RAD: float = _sb.TICKS_PER_RAD
MAX_PACKET: int = _sb.MAX_PACKET
STALL_TORQUE_NM: float = _sb.STALL_TORQUE_NM  # RX-24F at 12 V: the present load's 100 %
PRESENT_LENGTH: int = _sb.PRESENT_LENGTH  # present position, speed, load: 6 bytes at 36

# RX-24F control table and instructions
ADDR_GOAL_POSITION = 30
ADDR_MOVING_SPEED = 32
ADDR_PRESENT_POSITION = 36
ADDR_PRESENT_SPEED = 38
ADDR_PRESENT_LOAD = 40
ERROR_BITS = {0: "input voltage", 1: "angle limit", 2: "overheating", 3: "range", 4: "checksum",
              5: "overload", 6: "instruction"}


def sync_write(address: int, length: int, values: Mapping[int, int]) -> bytes:
    """SYNC WRITE (broadcast id 0xFE) of one ``length``-byte unsigned value per servo id,
    in the mapping's order."""
    if not isinstance(values, Mapping):
        raise ValueError(f"values must be a mapping {{id: value}}, got {type(values).__name__}")
    return _sb.sync_write(int(address), int(length), [(int(k), int(v)) for k, v in values.items()])


def read(id: int, address: int, length: int) -> bytes:  # noqa: A002 - the protocol's name
    """READ instruction packet asking servo ``id`` for ``length`` bytes at ``address``."""
    return _sb.read(int(id), int(address), int(length))


def parse_status(packet: bytes) -> tuple[int, int, bytes]:
    """``(id, error byte, params)`` of a status packet; ValueError on a short packet, a wrong
    header, a bad length field or a bad checksum."""
    code, name, sid, err, params = _sb.parse_status_raw(bytes(packet))
    if code != 0:
        raise ValueError(f"status packet {bytes(packet).hex(' ')}: {name}")
    return sid, err, params


def error_names(error: int) -> list[str]:
    """Names of the bits set in a status' error byte."""
    return [n for b, n in ERROR_BITS.items() if error >> b & 1]


def goal_packet(servos, theta, rate_limit) -> tuple[bytes, bool]:
    """The driver's goal packet: SYNC WRITE at 30 of goal position and moving speed (4 bytes)
    of three servos ``(id, zero_tick, direction)`` for joint angles ``theta`` [rad] and
    speed limits [rad/s]; also whether an angle was clamped to 0..1023."""
    return _sb.goal_packet([(int(i), float(z), int(d)) for i, z, d in servos], [float(t) for t in theta],
                           [float(r) for r in rate_limit])


def angle_to_tick(theta: float, zero_tick: float = 512.0, direction: int = 1) -> tuple[int, bool]:
    """Goal tick of joint angle ``theta`` [rad] (rounded, clamped) and whether it was clamped."""
    return _sb.angle_to_tick(1, float(zero_tick), int(direction), float(theta))


def tick_to_angle(tick: int, zero_tick: float = 512.0, direction: int = 1) -> float:
    """Joint angle [rad] of a present-position tick."""
    return _sb.tick_to_angle(1, float(zero_tick), int(direction), int(tick))


def load_fraction(raw: int, direction: int = 1) -> float:
    """Present load as a signed fraction of the maximum torque along +theta."""
    return _sb.load_fraction(512.0, int(direction), int(raw))


def budget(baud: int = 1_000_000, n_servos: int = 3, write_length: int = 4, read_length: int = 6,
           return_delay_us: float = 20.0, turnaround_us: float = 20.0, rate_hz: float = 100.0) -> dict:
    """Bus time of one servo cycle (8N1): the goal SYNC WRITE, then one READ + status per servo,
    each packet followed by the master's turnaround; ``worst_us`` with every reply missing (each
    READ waits out its timeout, ``status_timeout_us``)."""
    w, r, t, s, worst, worst_s = _sb.budget(int(baud), int(n_servos), int(write_length), int(read_length),
                                            float(return_delay_us), float(turnaround_us), float(rate_hz))
    return {"baud": baud, "write_us": w, "read_us": r, "total_us": t, "share": s, "worst_us": worst,
            "worst_share": worst_s, "rate_hz": rate_hz}


def status_timeout_us(baud: int = 1_000_000, n_params: int = PRESENT_LENGTH, return_delay_us: float = 20.0) -> int:
    """A status reply's timeout from the READ's last stop bit: return delay + the status' bytes
    + 2 characters + 100 us."""
    return int(_sb.status_timeout_us(int(baud), int(n_params), float(return_delay_us)))


def receive(id: int, address: int, length: int, chunks, timeout_us: int | None = None) -> dict:  # noqa: A002
    """The driver's byte-wise reception of one READ's status, fed ``chunks`` (bytes as the UART
    delivers them) and then, if still waiting, its deadline (default: ``status_timeout_us`` of
    ``length`` params at 1 Mbaud, 20 us return delay): the result (``ok``, ``timeout``,
    ``bad checksum``, ...), the error byte, the params, and what it skipped."""
    if timeout_us is None:
        timeout_us = status_timeout_us(n_params=int(length))
    name, err, params, noise, echoes, others, used = _sb.receive(int(id), int(address), int(length),
                                                                 [bytes(c) for c in chunks], int(timeout_us))
    return {"status": name, "error": err, "params": params, "noise": noise, "echoes": echoes,
            "other_ids": others, "used": used}


def read_cycle(servos, replies, baud: int = 1_000_000, return_delay_us: float = 20.0) -> dict:
    """One cycle of the driver's reader: the READ of present position, speed and load (6 bytes at
    36) of three servos ``(id, zero_tick, direction)``, each fed its reply stream (``b""``: no
    reply). Per servo: result, and the reading (joint angle [rad], load fraction, torque [N m])."""
    results, readings, counters, bits = _sb.read_cycle(
        [(int(i), float(z), int(d)) for i, z, d in servos], [bytes(r) for r in replies], int(baud),
        float(return_delay_us))
    names = ("reads", "ok", "timeouts", "short_packets", "bad_checksums", "bad_lengths", "wrong_ids", "echoes",
             "noise_bytes", "servo_errors", "rejected")
    rd = [{"valid": v, "theta": th, "load": ld, "torque": tq, "position_raw": pr, "load_raw": lr, "error": e}
          for v, th, ld, tq, pr, lr, e in readings]
    return {"results": list(results), "readings": rd, "stats": dict(zip(names, counters)),
            "error_bits": {ERROR_BITS[b]: int(n) for b, n in enumerate(bits)}}
