"""Processor in the loop: the core FlightController kinds flown by the flight image
running on an emulated STM32F405 (``[controller] impl = "mcu"``), and by the same C
interface compiled for the host over the float core (``impl = "host_float"``).

:class:`McuFlightController` starts ``qemu-system-arm -M netduinoplus2 -icount shift=0,sleep=off``
(deterministic: one instruction a virtual nanosecond) with ``dq_pil.elf``
(firmware/pil/pil_main.c), whose main loop calls the C interface (firmware/include/
dq_flight.h) exactly as the Crazyflie app does. Each control tick sends the sensor frame
and the setpoints and receives the rotor and servo commands and the telemetry, in COBS
frames with a CRC-16 (firmware/include/dq_link.h), over one of two links (``link``, or
$DELTAQUAD_MCU_LINK):

- ``semihost`` (default): ARM semihosting SYS_READ / SYS_WRITE on ``:tt``, which QEMU
  serves from its standard input and output, here one end of a socket pair: a whole
  frame per call, about 0.1 ms a step's exchange;
- ``uart``: the emulated USART1 on a QEMU chardev socket, which QEMU's STM32 USART model
  moves one byte per turn of its I/O loop (about 0.1 ms a byte: 10-40 ms a step).

The mapping of the plant's inputs to the C interface's is the C++ port's
(plant/include/dqp/flight_controller_port.hpp), computed in double and rounded to float32.
:class:`HostFloatFlightController` maps the same way and steps the host build of the C
interface over the float core (``_core.firmware.host_step``), which answers in the
image's reply layout (dq_link_pack_commands).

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

from .. import _core, _plant
from .port import INPUT_FIELDS, ControllerContext

ROOT = Path(__file__).resolve().parents[3]
#: The flight image: $DELTAQUAD_MCU_IMAGE, else the firmware build of the source tree.
DEFAULT_IMAGE = ROOT / "build" / "firmware" / "dq_pil.elf"
#: The links the image speaks (firmware/pil/pil_main.c); $DELTAQUAD_MCU_LINK picks one.
LINKS = ("semihost", "uart")
#: The cost model's time per instruction at 168 MHz: firmware/report's traced full step
#: (6 001 instructions, 8 898 cycles, 53.0 us with zero flash wait states; the chip may add
#: 0-40 %). Regenerate from `firmware/report` when the step's code changes.
US_PER_INSN_168MHZ = 53.0 / 6001
CAL_INSNS = 200000

PARAMS, STEP, QUIT = 0x01, 0x02, 0x03
HELLO, INIT_REPLY, COMMANDS, LINK_ERROR = 0x80, 0x81, 0x82, 0x83
LINK_VERSION = 1
LINK_ERRORS = {1: "bad COBS block", 2: "bad CRC", 3: "bad length", 4: "unknown frame type", 5: "frame overflow",
               6: "step before a successful init"}
COMMAND_WORDS = _core.firmware.COMMAND_WORDS  # DQ_LINK_COMMAND_WORDS (dq_link.h)
#: The COMMANDS words of ``record["outputs"]`` (``_core.firmware.replay``'s layout): omega 4,
#: omega_norm 4, theta_cmd 3, torque_cmd 3, thrust 1, att_cmd 3, torque_ff 3, torque_l1 3.
RECORD_WORDS = np.r_[3:14, 25:29, 29:32, 19:22, 22:25]
#: Controller switches of the core that the C interface (firmware/include/dq_flight.h) does not carry.
# switches that need the arm inputs of dq_fc_step_arm (present positions, previewed joints),
# which the link's STEP frame does not carry; the rest travel with the parameters
NOT_CARRIED = ("preview", "servo_feedback")
MCU_COLUMNS = ("mcu_insn", "mcu_us_168MHz", "mcu_overrun")


class McuLinkError(RuntimeError):
    """The emulated microcontroller could not fly: ``reason`` is the run's termination
    (``mcu_qemu_missing``, ``mcu_image_missing``, ``mcu_init_error``, ``mcu_timeout``,
    ``mcu_exited``, ``mcu_frame_corrupt``, ``mcu_link_error``)."""

    def __init__(self, reason: str, message: str):
        super().__init__(message)
        self.reason = reason


# ------------------------------------------------------------------ framing
def frame(kind: int, body: bytes) -> bytes:
    """A frame on the wire: COBS(header || body || crc16 little-endian) 0x00, coded by the
    image's own dq_link.c (CRC-16/CCITT-FALSE, Python's binascii.crc_hqx(p, 0xFFFF))."""
    return _core.firmware.link_frame(kind, body)


def unframe(raw: bytes) -> tuple[int, bytes]:
    """(type, body) of one frame without its delimiter; ValueError when corrupted."""
    return _core.firmware.link_unframe(raw)


# ------------------------------------------------------------------ the emulator
def qemu_available() -> str | None:
    return shutil.which("qemu-system-arm")


def image_path() -> Path:
    return Path(os.environ.get("DELTAQUAD_MCU_IMAGE", str(DEFAULT_IMAGE)))


def link_name() -> str:
    """$DELTAQUAD_MCU_LINK (``semihost`` when unset)."""
    return os.environ.get("DELTAQUAD_MCU_LINK", "semihost")


class Emulator:
    """qemu-system-arm with the flight image and the link to it: ``semihost``, QEMU's
    standard input and output on a socket pair; ``uart``, USART1 on a Unix socket this
    side listens on."""

    def __init__(self, image: Path, timeout_s: float = 10.0, link: str = "semihost"):
        if link not in LINKS:
            raise McuLinkError("mcu_link_error", f"the MCU link {link!r} is invalid: must be one of "
                               f"{', '.join(LINKS)} (DELTAQUAD_MCU_LINK)")
        exe = qemu_available()
        if exe is None:
            raise McuLinkError("mcu_qemu_missing", "controller.impl = 'mcu' needs qemu-system-arm "
                               "(Debian package qemu-system-arm; scripts/setup.sh installs it)")
        image = Path(image)
        if not image.is_file():
            raise McuLinkError("mcu_image_missing", f"the flight image {image} is missing: build it with "
                               "cmake --build build/firmware --target dq_pil (docs/pil.md)")
        self.timeout_s = float(timeout_s)
        self.link = link
        self._dir = tempfile.TemporaryDirectory(prefix="dq_mcu_")
        self.log_path = Path(self._dir.name) / "qemu.log"
        self._log = open(self.log_path, "wb")
        args = [exe, "-M", "netduinoplus2", "-display", "none", "-monitor", "none", "-icount", "shift=0,sleep=off",
                "-semihosting-config", "enable=on,target=native"]
        self.sock = None
        self._listen = None
        self._buf = bytearray()
        if link == "semihost":
            mine, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
            args += ["-serial", "none", "-kernel", str(image)]
            try:
                self.proc = subprocess.Popen(args, stdin=theirs, stdout=theirs, stderr=self._log,
                                             start_new_session=True)
            except OSError as e:
                mine.close()
                self._log.close()
                self._dir.cleanup()
                raise McuLinkError("mcu_exited", f"qemu-system-arm could not be started: {e}") from None
            finally:
                theirs.close()
            self.sock = mine
        else:
            path = os.path.join(self._dir.name, "usart1")
            self._listen = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            self._listen.bind(path)
            self._listen.listen(1)
            self._listen.settimeout(self.timeout_s)
            args += ["-chardev", f"socket,id=usart1,path={path}", "-serial", "chardev:usart1", "-kernel", str(image),
                     "-append", "link=uart"]
            self.proc = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=self._log, stderr=subprocess.STDOUT,
                                         start_new_session=True)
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
        except (OSError, ValueError):
            t = ""
        return f"; emulator output: {t}" if t else ""

    def _dead(self) -> McuLinkError:
        try:
            rc = self.proc.wait(timeout=1.0)
        except subprocess.TimeoutExpired:
            rc = None
        what = f"exited with code {rc}" if rc is not None else f"closed its {self.link} link"
        return McuLinkError("mcu_exited", f"the emulated microcontroller {what} mid-run{self._tail()}")

    def send(self, data: bytes) -> None:
        try:
            self.sock.sendall(data)
        except OSError:
            raise self._dead() from None

    def receive(self) -> tuple[int, bytes]:
        """The next frame; McuLinkError on a timeout, the emulator's exit or a corrupted frame."""
        deadline = None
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
            if deadline is None:
                deadline = time.monotonic() + self.timeout_s
            else:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise McuLinkError("mcu_timeout", f"no frame from the microcontroller within {self.timeout_s} s "
                                       f"(emulator hanging){self._tail()}")
                self.sock.settimeout(left)
            try:
                chunk = self.sock.recv(65536)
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


# ------------------------------------------------------------------ the controllers
class CInterfaceController:
    """The FlightController of ``params`` (control.params.FlightControllerParams) behind the
    C interface (dq_flight.h), as a Python controller of the plant (step, reset,
    telemetry_row): the plant's inputs mapped as the C++ port maps them, the reply in the
    image's COMMANDS layout. Subclasses say where the C interface runs (:meth:`_init`,
    :meth:`_exchange`). ``record``: per step the float32 inputs sent (dt, sensors 15,
    setpoints 20) and the outputs received (omega 4, omega_norm 4, theta_cmd 3, torque_cmd 3,
    thrust 1, att_cmd 3, torque_ff 3, torque_l1 3: the layout of ``_core.firmware.replay``),
    flags, instructions."""

    def __init__(self, params, context: ControllerContext):
        if context.arm != "delta":
            raise ValueError(f"the C interface flies the Delta vehicle only (arm = {context.arm!r}): dq_params_t "
                             f"carries the Delta's model; fly it with controller.impl = 'cpp'")
        on = [k for k in NOT_CARRIED if getattr(params.native, f"enable_{k}")]
        if on:
            raise ValueError(f"controller.{on[0]} = true needs the arm inputs (dq_arm_inputs_t), which the link's "
                             f"STEP frame does not carry: fly it with controller.impl = 'cpp'")
        self.params, self.context = params, context
        self._core = _core
        self._blob = _core.firmware.params_bytes(params.native)
        self._geom = params.native.ctf.geom
        self._mount = [float(v) for v in params.native.ee_hold.delta_mount_B]
        self._ee_hold = bool(params.native.enable_ee_hold)
        self._f = {k: slice(o, o + n) for k, (o, n) in INPUT_FIELDS.items()}
        self._slot_us = 1e6 * context.control_dt
        cols = _plant.TELEMETRY_COLUMNS
        self._mcu_cols = [cols.index(c) for c in MCU_COLUMNS]  # the MCU's columns (the host parts before them)
        self._x = np.zeros(1 + 15 + 20)  # direct attitude and thrust, and without the hold its target: 0
        pairs = [(0, "dt"), (1, "pos_W"), (4, "vel_W"), (10, "omega_B"), (16, "sp_pos_W"), (19, "sp_vel_W"),
                 (22, "sp_acc_W"), (25, "sp_yaw")]
        self._dst = np.concatenate([np.arange(d, d + INPUT_FIELDS[k][1]) for d, k in pairs])
        self._src = np.concatenate([np.arange(INPUT_FIELDS[k][0], sum(INPUT_FIELDS[k])) for _, k in pairs])
        self._arm_last = None
        self._theta_last = None
        self._omega_max, self._v_nominal = float(context.quad.omega_max), float(context.v_nominal)
        self._volt = self._v_nominal  # the last finite pack voltage (V_nominal before any)
        self._seq = 0
        self._last = None
        self.record = {"inputs": [], "outputs": [], "flags": [], "insn": []}

    def reset(self) -> None:
        self._init()
        self._last = None
        self._arm_last = None
        for v in self.record.values():
            v.clear()

    def inputs(self, inp) -> np.ndarray:
        """dt, dq_sensors_t, dq_setpoints_t (float32) of one plant input (the C++ port's mapping)."""
        f, x = self._f, self._x
        x[self._dst] = inp[self._src]  # the fields passed as they are (one gather)
        w, qx, qy, qz = inp[f["quat_WB"]].tolist()
        r = math.sqrt(w * w + qx * qx + qy * qy + qz * qz)
        w, qx, qy, qz = w / r, qx / r, qy / r, qz / r
        R00, R10, R20 = 1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy + w * qz), 2 * (qx * qz - w * qy)
        R21, R22 = 2 * (qy * qz + w * qx), 1 - 2 * (qx * qx + qy * qy)
        g = self.context.gravity
        x[7] = math.atan2(R21, R22)
        x[8] = -math.asin(min(1.0, max(-1.0, R20)))
        x[9] = math.atan2(R10, R00)
        a0, a1, a2 = inp[f["accel_B"]].tolist()
        x[13], x[14], x[15] = a0 - g * R20, a1 - g * R21, a2 - g * R22
        yaw = x[25]
        key = tuple(inp[f["sp_arm"]].tolist())
        if key != self._arm_last:  # the IK of a new platform setpoint (the setpoint is often held)
            th, _, _, nf = self._core.delta_ik(self._geom, np.array(key).reshape(1, 3), True)
            self._theta_last = np.full(3, np.nan) if nf else np.asarray(th).reshape(3)
            self._arm_last = key
        if self._ee_hold:
            m = self._mount
            v0, v1, v2 = m[0] + key[0], m[1] + key[1], m[2] + key[2]
            c, s = math.cos(yaw), math.sin(yaw)
            x[30] = x[16] + c * v0 - s * v1
            x[31] = x[17] + s * v0 + c * v1
            x[32] = x[18] + v2
        x[33:36] = self._theta_last
        return x.astype(np.float32)

    def _init(self) -> None:
        raise NotImplementedError

    def _exchange(self, seq: int, x: np.ndarray) -> bytes:
        """The COMMANDS body answering step ``seq`` on the float32 inputs ``x``."""
        raise NotImplementedError

    def _insn(self, ticks: int) -> float:
        return math.nan

    def step(self, inp, out) -> None:
        x = self.inputs(inp)
        self._seq = (self._seq + 1) & 0xFFFFFFFF
        body = self._exchange(self._seq, x)
        if len(body) != 4 * COMMAND_WORDS:
            raise McuLinkError("mcu_frame_corrupt", f"a COMMANDS frame of {len(body)} bytes, expected "
                               f"{4 * COMMAND_WORDS}")
        w = np.frombuffer(body, np.float32)
        ticks, = struct.unpack_from("<I", body, 8)
        flags, = struct.unpack_from("<I", body, 4 * 15)
        omega, theta_cmd = w[3:7], w[11:14]
        tel = w[16:37]  # baseline 3, ff 3, l1 3, cmd 3, thrust, att_cmd 3, sigma 2, ctf_arm 3
        insn = self._insn(ticks)
        us = insn * US_PER_INSN_168MHZ
        self._last = (tel, flags, insn, us, x)
        rec = self.record
        rec["inputs"].append(x)
        rec["outputs"].append(w[RECORD_WORDS])
        rec["flags"].append(flags)
        rec["insn"].append(insn)
        V = float(inp[self._f["battery_V"]][0])
        volt = V if math.isfinite(V) else self._volt
        self._volt = volt
        scale = self._omega_max * max(volt, 1.0) / self._v_nominal
        out[0:4] = [min(1.0, max(0.0, u)) if math.isfinite(u) else 0.0 for u in (o / scale for o in omega.tolist())]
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
        i_insn, i_us, i_over = self._mcu_cols
        row[i_insn] = insn
        row[i_us] = us
        row[i_over] = 1.0 if us > self._slot_us else (math.nan if math.isnan(us) else 0.0)
        return True

    def close(self) -> None:
        pass


class McuFlightController(CInterfaceController):
    """The FlightController of ``params`` on the emulated microcontroller (``link``:
    ``semihost`` or ``uart``; None: $DELTAQUAD_MCU_LINK, else ``semihost``)."""

    def __init__(self, params, context: ControllerContext, image: Path | None = None, timeout_s: float = 10.0,
                 link: str | None = None):
        super().__init__(params, context)
        self.emu = Emulator(image if image is not None else image_path(), timeout_s,
                            link if link is not None else link_name())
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

    def _exchange(self, seq: int, x: np.ndarray) -> bytes:
        self.emu.send(frame(STEP, struct.pack("<I", seq) + x.tobytes()))
        _, body = self._expect(COMMANDS)
        if len(body) >= 4:
            (got,) = struct.unpack_from("<I", body)
            if got != seq:
                raise McuLinkError("mcu_frame_corrupt", f"reply to step {got}, expected {seq} (a frame lost)")
        return body

    def _insn(self, ticks: int) -> float:
        return ticks / self.ticks_per_insn

    def close(self) -> None:
        self.emu.close()


class HostFloatFlightController(CInterfaceController):
    """The FlightController of ``params`` on the host build of the C interface over the
    float core (dq::real = float, the microcontroller's type; bindings/CMakeLists.txt
    dq_flight_f32), flown closed loop: ``controller.impl = "host_float"``. One instance
    at a time (the C interface's static storage)."""

    def __init__(self, params, context: ControllerContext):
        super().__init__(params, context)
        self._init()

    def _init(self) -> None:
        err = self._core.firmware.host_init(self._blob, True)
        if err != 0:
            raise ValueError(f"the host float C interface's dq_fc_init refused the parameters: "
                             f"{self._core.firmware.error_name(err)} (code {err})")

    def _exchange(self, seq: int, x: np.ndarray) -> bytes:
        return self._core.firmware.host_step(x, True)


__all__ = ["McuFlightController", "HostFloatFlightController", "CInterfaceController", "McuLinkError", "Emulator",
           "frame", "unframe", "crc16", "cobs_encode", "cobs_decode", "image_path", "link_name", "LINKS",
           "MCU_COLUMNS", "US_PER_INSN_168MHZ"]
