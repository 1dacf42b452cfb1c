"""Processor in the loop: the core FlightController kinds flown by the flight image
running on an emulated STM32F405 (``[controller] impl = "mcu"``).

:class:`McuFlightController` starts ``qemu-system-arm -M netduinoplus2 -icount shift=0,sleep=off``
(deterministic: one instruction a virtual nanosecond) with ``dq_pil.elf``
(firmware/pil/pil_main.c), whose main loop calls the C interface (firmware/include/
dq_flight.h) exactly as the Crazyflie app does. The emulated USART1 is a QEMU chardev
socket; each control tick sends the sensor frame and the setpoints and receives the rotor
and servo commands and the telemetry, in COBS frames with a CRC-16 (firmware/include/
dq_link.h). The mapping of the plant's inputs to the C interface's is the C++ port's
(plant/include/dqp/flight_controller_port.hpp), computed in double and rounded to float32.

Timing: each step's SysTick count (under -icount it advances with the instructions, the
ratio calibrated at init on a loop of known length) gives its instructions
(``mcu_insn``), the cost model of firmware/report its microseconds at 168 MHz
(``mcu_us_168MHz``), and ``mcu_overrun`` is 1 where that exceeds the control period.

Faults (QEMU missing, image missing, an init error, a frame lost, corrupted or refused,
the emulator hanging or exiting) raise :class:`McuLinkError` with a short ``reason``; the
runner ends the flight with it as the termination and keeps the log written so far. The
emulator runs in its own process group, killed and waited for on close.
"""

from __future__ import annotations

import binascii
import math
import os
import shutil
import signal
import socket
import struct
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from .. import _plant
from .port import INPUT_FIELDS, ControllerContext

ROOT = Path(__file__).resolve().parents[3]
#: The flight image: $DELTAQUAD_MCU_IMAGE, else the firmware build of the source tree.
DEFAULT_IMAGE = ROOT / "build" / "firmware" / "dq_pil.elf"
#: The cost model's time per instruction at 168 MHz: firmware/report's traced full step
#: (13 356 instructions, 148.9 us with zero flash wait states; the chip may add 0-40 %).
US_PER_INSN_168MHZ = 148.9 / 13356
CAL_INSNS = 200000

PARAMS, STEP, QUIT = 0x01, 0x02, 0x03
HELLO, INIT_REPLY, COMMANDS, LINK_ERROR = 0x80, 0x81, 0x82, 0x83
LINK_VERSION = 1
LINK_ERRORS = {1: "bad COBS block", 2: "bad CRC", 3: "bad length", 4: "unknown frame type", 5: "frame overflow",
               6: "step before a successful init"}
COMMAND_WORDS = 37
MCU_COLUMNS = ("mcu_insn", "mcu_us_168MHz", "mcu_overrun")


class McuLinkError(RuntimeError):
    """The emulated microcontroller could not fly: ``reason`` is the run's termination
    (``mcu_qemu_missing``, ``mcu_image_missing``, ``mcu_init_error``, ``mcu_timeout``,
    ``mcu_exited``, ``mcu_frame_corrupt``, ``mcu_link_error``)."""

    def __init__(self, reason: str, message: str):
        super().__init__(message)
        self.reason = reason


# ------------------------------------------------------------------ framing
def crc16(data: bytes) -> int:
    """CRC-16/CCITT-FALSE (dq_link_crc16)."""
    return binascii.crc_hqx(data, 0xFFFF)


def cobs_encode(data: bytes) -> bytes:
    out = bytearray([0])
    code_at, code = 0, 1
    for b in data:
        if b:
            out.append(b)
            code += 1
        if not b or code == 0xFF:
            out[code_at] = code
            code, code_at = 1, len(out)
            out.append(0)
    out[code_at] = code
    return bytes(out)


def cobs_decode(data: bytes) -> bytes:
    out = bytearray()
    i, n = 0, len(data)
    while i < n:
        code = data[i]
        i += 1
        if code == 0 or i + code - 1 > n:
            raise ValueError("bad COBS block")
        out += data[i:i + code - 1]
        i += code - 1
        if code != 0xFF and i < n:
            out.append(0)
    return bytes(out)


def frame(kind: int, body: bytes) -> bytes:
    """A frame on the wire: COBS(header || body || crc16 little-endian) 0x00."""
    p = bytes([kind, 0, 0, 0]) + body
    return cobs_encode(p + struct.pack("<H", crc16(p))) + b"\0"


def unframe(raw: bytes) -> tuple[int, bytes]:
    """(type, body) of one frame without its delimiter; ValueError when corrupted."""
    p = cobs_decode(raw)
    if len(p) < 6:
        raise ValueError(f"frame of {len(p)} bytes: shorter than header + CRC")
    (crc,) = struct.unpack_from("<H", p, len(p) - 2)
    if crc16(p[:-2]) != crc:
        raise ValueError("bad CRC")
    return p[0], p[4:-2]


# ------------------------------------------------------------------ the emulator
def qemu_available() -> str | None:
    return shutil.which("qemu-system-arm")


def image_path() -> Path:
    return Path(os.environ.get("DELTAQUAD_MCU_IMAGE", str(DEFAULT_IMAGE)))


class Emulator:
    """qemu-system-arm with the flight image, USART1 on a Unix socket this side listens on."""

    def __init__(self, image: Path, timeout_s: float = 10.0):
        exe = qemu_available()
        if exe is None:
            raise McuLinkError("mcu_qemu_missing", "controller.impl = 'mcu' needs qemu-system-arm "
                               "(Debian package qemu-system-arm; scripts/setup.sh installs it)")
        image = Path(image)
        if not image.is_file():
            raise McuLinkError("mcu_image_missing", f"the flight image {image} is missing: build it with "
                               "cmake --build build/firmware --target dq_pil (docs/pil.md)")
        self.timeout_s = float(timeout_s)
        self._dir = tempfile.TemporaryDirectory(prefix="dq_mcu_")
        path = os.path.join(self._dir.name, "usart1")
        self._listen = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self._listen.bind(path)
        self._listen.listen(1)
        self._listen.settimeout(self.timeout_s)
        self.log_path = Path(self._dir.name) / "qemu.log"
        self._log = open(self.log_path, "wb")
        args = [exe, "-M", "netduinoplus2", "-nographic", "-monitor", "none", "-icount", "shift=0,sleep=off",
                "-semihosting-config", "enable=on,target=native", "-chardev", f"socket,id=usart1,path={path}",
                "-serial", "chardev:usart1", "-kernel", str(image)]
        self.proc = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=self._log, stderr=subprocess.STDOUT,
                                     start_new_session=True)
        self.sock = None
        self._buf = bytearray()
        try:
            self.sock, _ = self._listen.accept()
        except socket.timeout:
            self.close()
            raise McuLinkError("mcu_timeout", f"qemu-system-arm did not connect its USART within {timeout_s} s"
                               f"{self._tail()}") from None
        self.sock.settimeout(self.timeout_s)

    def _tail(self) -> str:
        try:
            self._log.flush()
            t = self.log_path.read_text(errors="replace").strip()[-600:]
        except OSError:
            t = ""
        return f"; emulator output: {t}" if t else ""

    def _dead(self) -> McuLinkError:
        try:
            rc = self.proc.wait(timeout=1.0)
        except subprocess.TimeoutExpired:
            rc = None
        what = f"exited with code {rc}" if rc is not None else "closed its USART"
        return McuLinkError("mcu_exited", f"the emulated microcontroller {what} mid-run{self._tail()}")

    def send(self, data: bytes) -> None:
        try:
            self.sock.sendall(data)
        except OSError:
            raise self._dead() from None

    def receive(self) -> tuple[int, bytes]:
        """The next frame; McuLinkError on a timeout, the emulator's exit or a corrupted frame."""
        deadline = time.monotonic() + self.timeout_s
        while True:
            k = self._buf.find(0)
            if k >= 0:
                raw = bytes(self._buf[:k])
                del self._buf[:k + 1]
                try:
                    return unframe(raw)
                except ValueError as e:
                    raise McuLinkError("mcu_frame_corrupt", f"a corrupted frame from the microcontroller: {e}") \
                        from None
            left = deadline - time.monotonic()
            if left <= 0:
                raise McuLinkError("mcu_timeout", f"no frame from the microcontroller within {self.timeout_s} s "
                                   f"(emulator hanging){self._tail()}")
            self.sock.settimeout(left)
            try:
                chunk = self.sock.recv(4096)
            except socket.timeout:
                continue
            except OSError:
                raise self._dead() from None
            if not chunk:
                raise self._dead()
            self._buf += chunk

    def close(self) -> None:
        """QUIT, then the process group killed if still there, and waited for (no zombie)."""
        if self.sock is not None:
            try:
                self.sock.sendall(frame(QUIT, b""))
            except OSError:
                pass
        if self.proc.poll() is None:
            try:
                self.proc.wait(timeout=1.0)
            except subprocess.TimeoutExpired:
                pass
        if self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            self.proc.wait()
        for s in (self.sock, self._listen):
            if s is not None:
                s.close()
        self.sock = None
        self._log.close()
        self._dir.cleanup()


# ------------------------------------------------------------------ the controller
def _euler_R(q):
    w, x, y, z = np.asarray(q, float) / math.sqrt(float(np.dot(q, q)))
    R00, R10, R20 = 1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)
    R21, R22 = 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
    att = (math.atan2(R21, R22), -math.asin(min(1.0, max(-1.0, R20))), math.atan2(R10, R00))
    return att, (R20, R21, R22)


class McuFlightController:
    """The FlightController of ``params`` (control.params.FlightControllerParams) on the
    emulated microcontroller: a Python controller of the plant (step, reset, telemetry_row).
    ``record``: per step the float32 inputs sent (dt, sensors 15, setpoints 20) and the
    outputs received (omega 4, omega_norm 4, theta_cmd 3, torque_cmd 3, thrust 1, att_cmd 3,
    torque_ff 3, torque_l1 3: the layout of ``_core.firmware.replay``), flags, instructions."""

    def __init__(self, params, context: ControllerContext, image: Path | None = None, timeout_s: float = 10.0):
        from .. import _core

        if context.arm != "delta":
            raise McuLinkError("mcu_link_error", f"controller.impl = 'mcu' flies the Delta vehicle only "
                               f"(arm = {context.arm!r}): the C interface carries the Delta's model")
        self.params, self.context = params, context
        self._core = _core
        self._blob = _core.firmware.params_bytes(params.native)
        g = params.native.ctf.geom
        self._geom = g
        self._mount = np.asarray(params.native.ee_hold.delta_mount_B, float)
        self._ee_hold = bool(params.native.enable_ee_hold)
        self._f = {k: slice(o, o + n) for k, (o, n) in INPUT_FIELDS.items()}
        self._slot_us = 1e6 * context.control_dt
        self.emu = Emulator(image if image is not None else image_path(), timeout_s)
        try:
            kind, body = self.emu.receive()
            if kind != HELLO:
                raise McuLinkError("mcu_link_error", f"expected HELLO from the image, got frame type {kind:#x}")
            version, nparams = struct.unpack_from("<II", body)
            if version != LINK_VERSION or nparams != len(self._blob):
                raise McuLinkError("mcu_link_error", f"the image speaks link version {version} with "
                                   f"{nparams}-byte parameters; this side {LINK_VERSION}, {len(self._blob)}")
            self._init()
        except BaseException:
            self.emu.close()
            raise
        self._seq = 0
        self._last = None
        self.record = {"inputs": [], "outputs": [], "flags": [], "insn": []}

    def _init(self) -> None:
        self.emu.send(frame(PARAMS, self._blob))
        kind, body = self._expect(INIT_REPLY)
        err, cal = struct.unpack_from("<II", body)
        if err != 0:
            raise McuLinkError("mcu_init_error", f"the microcontroller's dq_fc_init refused the parameters: "
                               f"{self._core.firmware.error_name(err)} (code {err})")
        self.ticks_per_insn = cal / CAL_INSNS

    def _expect(self, want: int) -> tuple[int, bytes]:
        kind, body = self.emu.receive()
        if kind == LINK_ERROR:
            (code,) = struct.unpack_from("<I", body)
            reason = "mcu_frame_corrupt" if code in (1, 2, 3, 5) else "mcu_link_error"
            raise McuLinkError(reason, f"the microcontroller refused a frame: {LINK_ERRORS.get(code, code)}")
        if kind != want:
            raise McuLinkError("mcu_link_error", f"expected frame type {want:#x}, got {kind:#x}")
        return kind, body

    def reset(self) -> None:
        self._init()
        self._last = None
        for v in self.record.values():
            v.clear()

    def inputs(self, inp) -> np.ndarray:
        """dt, dq_sensors_t, dq_setpoints_t (float32) of one plant input (the C++ port's mapping)."""
        f = self._f
        att, (R20, R21, R22) = _euler_R(inp[f["quat_WB"]])
        g = self.context.gravity
        a = inp[f["accel_B"]] - g * np.array([R20, R21, R22])
        arm = inp[f["sp_arm"]]
        th, _, _, nf = self._core.delta_ik(self._geom, np.asarray(arm, float).reshape(1, 3), True)
        theta = np.full(3, np.nan) if nf else np.asarray(th).reshape(3)
        yaw = float(inp[f["sp_yaw"]][0])
        ee = np.zeros(3)
        if self._ee_hold:
            v = self._mount + arm
            c, s = math.cos(yaw), math.sin(yaw)
            ee = inp[f["sp_pos_W"]] + np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])
        return np.concatenate([inp[f["dt"]], inp[f["pos_W"]], inp[f["vel_W"]], att, inp[f["omega_B"]], a,
                               inp[f["sp_pos_W"]], inp[f["sp_vel_W"]], inp[f["sp_acc_W"]], [yaw], np.zeros(3),
                               [0.0], ee, theta]).astype(np.float32)

    def step(self, inp, out) -> None:
        x = self.inputs(inp)
        self._seq = (self._seq + 1) & 0xFFFFFFFF
        self.emu.send(frame(STEP, struct.pack("<I", self._seq) + x.tobytes()))
        _, body = self._expect(COMMANDS)
        if len(body) != 4 * COMMAND_WORDS:
            raise McuLinkError("mcu_frame_corrupt", f"a COMMANDS frame of {len(body)} bytes, expected "
                               f"{4 * COMMAND_WORDS}")
        seq, err, ticks = struct.unpack_from("<III", body)
        if seq != self._seq:
            raise McuLinkError("mcu_frame_corrupt", f"reply to step {seq}, expected {self._seq} (a frame lost)")
        w = np.frombuffer(body, np.float32)
        servo_tick, flags = struct.unpack_from("<II", body, 4 * 14)
        omega, omega_norm, theta_cmd = w[3:7], w[7:11], w[11:14]
        tel = w[16:37]  # baseline 3, ff 3, l1 3, cmd 3, thrust, att_cmd 3, sigma 2, ctf_arm 3
        insn = ticks / self.ticks_per_insn
        us = insn * US_PER_INSN_168MHZ
        self._last = (tel, flags, insn, us, x)
        rec = self.record
        rec["inputs"].append(x)
        rec["outputs"].append(np.concatenate([omega, omega_norm, theta_cmd, tel[9:12], tel[12:13], tel[13:16],
                                              tel[3:6], tel[6:9]]))
        rec["flags"].append(flags)
        rec["insn"].append(insn)
        V = float(inp[self._f["battery_V"]][0])
        volt = V if math.isfinite(V) else getattr(self, "_volt", self.context.v_nominal)
        self._volt = volt
        scale = self.context.quad.omega_max * max(volt, 1.0) / self.context.v_nominal
        u = omega.astype(float) / scale
        out[0:4] = np.where(np.isfinite(u), np.clip(u, 0.0, 1.0), 0.0)
        out[4:7] = theta_cmd

    def telemetry_row(self, row) -> bool:
        if self._last is None:
            return False
        tel, flags, insn, us, x = self._last
        row[0:16] = tel[0:16]
        row[16] = float(flags)
        row[17:19] = tel[16:18]
        row[19:22] = tel[18:21]
        row[22:25] = x[7:10]
        col = _plant.TELEMETRY_COLUMNS.index  # the MCU's columns by name (the host parts before them)
        row[col("mcu_insn")] = insn
        row[col("mcu_us_168MHz")] = us
        row[col("mcu_overrun")] = 1.0 if us > self._slot_us else 0.0
        return True

    def close(self) -> None:
        self.emu.close()


__all__ = ["McuFlightController", "McuLinkError", "Emulator", "frame", "unframe", "crc16", "cobs_encode",
           "cobs_decode", "image_path", "MCU_COLUMNS", "US_PER_INSN_168MHZ"]
