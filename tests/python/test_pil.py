"""Processor in the loop (deltaquad.sim.mcu): the simulator flies the vehicle with the flight
image on the emulated STM32F405 (qemu-system-arm -M netduinoplus2, -icount shift=0), over
the semihosting link (COBS frames, CRC-16; the USART link flies the same steps bit for
bit). A short hover with the MCU in the loop is checked step by step against the host
build of the same C interface (``_core.firmware.replay`` of the inputs the MCU received,
float chip against the double core at the emulated test's float tolerance, and the C
interface over the host's float core likewise); ``impl = "host_float"`` flies that float
build closed loop; the emulator killed mid-run ends the flight with ``mcu_exited`` and a
readable log, a stopped one with ``mcu_timeout``, and no process is left behind; the
framing rejects corrupted frames, and the link reports corrupted and lost ones."""

import binascii
import os
import signal
import struct
import sys
from pathlib import Path

import numpy as np
import pytest

from deltaquad import _core, scenarios
from deltaquad.sim import mcu
from deltaquad.sim.controller import load_controller
from deltaquad.sim.logio import read_stream_numpy
from deltaquad.sim.plant import build_plant
from deltaquad.sim.runner import run_scenario
from deltaquad.sim.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "firmware" / "tools"))
import fwtools  # noqa: E402

pytestmark = pytest.mark.skipif(not fwtools.env_ok(), reason="arm-none-eabi toolchain or qemu-system-arm missing "
                                                            "(scripts/setup.sh installs them)")

HOVER = ["controller.kind=ctf_l1", "controller.impl=mcu", "controller.ee_hold=true", "sensors.perfect=false",
         "trajectory.settle=0.0",
         "trajectory.arm={platform = [0.0, 0.0, -0.18], segments = [{t = 0.1, duration = 0.1, "
         "profile = 'linear', platform = [0.05, 0.0, -0.2]}]}"]


@pytest.fixture(scope="module")
def image():
    b = fwtools.build(ROOT / "build" / "firmware")
    return b / "dq_pil.elf"


def test_framing_round_trip_and_rejects_corruption():
    rng = np.random.default_rng(12)
    from deltaquad.control.params import FlightControllerParams

    n_params = len(_core.firmware.params_bytes(FlightControllerParams().native))  # the largest frame, PARAMS
    for n in (0, 1, 5, 247, 248, 249, 250, 253, 254, 255, 600, n_params):
        for p_zero in (0.0, 0.5, 0.95):
            body = bytes((rng.integers(1, 256, n) * (rng.random(n) >= p_zero)).astype(np.uint8))
            f = mcu.frame(0x02, body)
            assert f.count(0) == 1 and f[-1] == 0
            assert len(f) <= 4 + n + 2 + (4 + n + 2) // 254 + 2  # COBS: one code byte per 254 and one
            assert mcu.unframe(f[:-1]) == (0x02, body)
            p = bytes([2, 0, 0, 0]) + body  # the CRC against Python's own CRC-16/CCITT-FALSE
            crc = binascii.crc_hqx(p, 0xFFFF)
            assert binascii.crc_hqx(b"123456789", 0xFFFF) == 0x29B1
            assert _cobs_decode(f[:-1]) == p + struct.pack("<H", crc)
            bad = bytearray(f[:-1])
            bad[len(bad) // 2] ^= 0x40
            if 0 in bad:
                continue
            with pytest.raises(ValueError):
                mcu.unframe(bytes(bad))
    with pytest.raises(ValueError, match="bad COBS"):
        mcu.unframe(b"\x09\x01")  # a block past the end
    with pytest.raises(ValueError, match="shorter than header"):
        mcu.unframe(b"\x03\x01\x02")


def _cobs_decode(data: bytes) -> bytes:
    """A reference COBS decoder (the test's own)."""
    out, i = bytearray(), 0
    while i < len(data):
        code = data[i]
        out += data[i + 1:i + code]
        i += code
        if code != 0xFF and i < len(data):
            out.append(0)
    return bytes(out)


def test_hover_with_the_mcu_in_the_loop_matches_the_host_step_by_step(image, tmp_path, monkeypatch):
    monkeypatch.setenv("DELTAQUAD_MCU_IMAGE", str(image))
    s = load_scenario(scenarios.find("hover"), ["duration=0.4", *HOVER])
    plant = build_plant(s)
    ctrl = load_controller(s.controller.kind, s.controller.entry, plant.context, spec=s.controller)
    try:
        m = run_scenario(s, tmp_path, controller=ctrl)
    finally:
        ctrl.close()
    assert ctrl.emu.proc.returncode == 0  # QUIT: the image exited through semihosting
    assert m["termination"] == "completed"
    x = np.asarray(ctrl.record["inputs"])
    got = np.asarray(ctrl.record["outputs"], np.float64)
    assert len(x) == 200
    want, flags = _core.firmware.replay(ctrl._blob, x[:, 0].copy(), x[:, 1:16].copy(), x[:, 16:36].copy())
    # float32 on the chip against the double core in closed loop: each output within 2e-5 of
    # its own range (about 170 float ulps of it; the L1 filters and integrators carry the
    # rounding over the steps) plus the emulated test's absolute floor
    _, atol = fwtools.TOL[fwtools.SEC_FLIGHT]
    err = np.abs(got - want) - (atol + 2e-5 * np.abs(want).max(axis=0))
    assert err.max() <= 0, f"step, output {np.unravel_index(err.argmax(), err.shape)}"
    assert np.abs(got - want).max(axis=0)[11:14].max() > 0  # not bit-equal: float on the chip
    # the host's float build of the same interface: as far from the chip as the double one
    # (other rounding: the chip fuses multiply-adds, x86 here does not; its own libm)
    f32, flags32 = _core.firmware.replay_f32(ctrl._blob, x[:, 0].copy(), x[:, 1:16].copy(), x[:, 16:36].copy())
    err32 = np.abs(got - f32) - (atol + 2e-5 * np.abs(want).max(axis=0))
    assert err32.max() <= 0, f"step, output {np.unravel_index(err32.argmax(), err32.shape)}"
    assert np.array_equal(flags32, flags)
    assert np.array_equal(np.asarray(ctrl.record["flags"]), flags)
    # the comparison is on a flight that moved: the arm swung and the CTF acted
    assert np.ptp(want[:, 0]) > 1.0 and np.ptp(want[:, 18:21]) > 1e-3
    tm = read_stream_numpy(tmp_path, "telemetry")
    insn = tm["mcu_insn"]
    assert len(insn) == 200 and np.isfinite(insn).all()
    assert 2000 < insn.min() and insn.max() < 40000  # firmware/report: ~13 400 a full step
    assert np.allclose(tm["mcu_us_168MHz"], insn * mcu.US_PER_INSN_168MHZ)
    assert not tm["mcu_overrun"].any()
    np.testing.assert_allclose(tm["thrust_cmd"], want[:, 14], rtol=1e-6)


def test_killed_emulator_ends_the_run_with_a_readable_log(image, tmp_path, monkeypatch):
    monkeypatch.setenv("DELTAQUAD_MCU_IMAGE", str(image))
    s = load_scenario(scenarios.find("hover"), ["duration=0.6", "logging.chunk_s=0.1", *HOVER])
    plant = build_plant(s)
    ctrl = load_controller(s.controller.kind, s.controller.entry, plant.context, spec=s.controller)

    class Killer:
        """The MCU controller whose emulator is killed before step 120."""

        def __init__(self):
            self.k = 0

        def reset(self):
            ctrl.reset()

        def telemetry_row(self, row):
            return ctrl.telemetry_row(row)

        def step(self, inp, out):
            self.k += 1
            if self.k == 120:
                os.killpg(ctrl.emu.proc.pid, signal.SIGKILL)
            ctrl.step(inp, out)

    try:
        m = run_scenario(s, tmp_path, controller=Killer())
    finally:
        ctrl.close()
    assert m["termination"] == "mcu_exited"
    assert "exited with code" in m["termination_detail"] or "closed its semihost link" in m["termination_detail"]
    assert ctrl.emu.proc.returncode is not None  # waited for: no zombie
    tm = read_stream_numpy(tmp_path, "telemetry")
    n = len(tm["t"])
    assert 50 <= n < 120 and np.isfinite(tm["mcu_insn"]).all()
    truth = read_stream_numpy(tmp_path, "truth")
    assert len(truth["t"]) > 0 and truth["t"][-1] < 0.25


def test_missing_image_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv("DELTAQUAD_MCU_IMAGE", str(tmp_path / "nope.elf"))
    s = load_scenario(scenarios.find("hover"), ["duration=0.1", *HOVER])
    plant = build_plant(s)
    with pytest.raises(mcu.McuLinkError, match="nope.elf is missing") as e:
        load_controller(s.controller.kind, s.controller.entry, plant.context, spec=s.controller)
    assert e.value.reason == "mcu_image_missing"


def test_init_error_by_name_and_hanging_emulator_times_out(image, tmp_path, monkeypatch):
    monkeypatch.setenv("DELTAQUAD_MCU_IMAGE", str(image))
    s = load_scenario(scenarios.find("hover"), ["duration=0.3", *HOVER])
    plant = build_plant(s)
    spec = load_scenario(scenarios.find("hover"), ["duration=0.3", *HOVER[:1], *HOVER[2:]]).controller
    params = load_controller(spec.kind, spec.entry, plant.context, spec=spec).params
    ctrl = mcu.McuFlightController(params, plant.context, image=image, timeout_s=1.5)
    try:
        good = ctrl._blob
        ctrl._blob = struct.pack("<f", -1.0) + good[4:]  # quad.mass, the first field of dq_params_t
        with pytest.raises(mcu.McuLinkError, match=r"quad\.mass: finite and > 0") as e:
            ctrl._init()
        assert e.value.reason == "mcu_init_error"
        ctrl._blob = good

        class Freezer:
            """The MCU controller whose emulator is stopped (SIGSTOP) before step 30."""

            def __init__(self):
                self.k = 0

            def reset(self):
                ctrl.reset()

            def telemetry_row(self, row):
                return ctrl.telemetry_row(row)

            def step(self, inp, out):
                self.k += 1
                if self.k == 30:
                    os.killpg(ctrl.emu.proc.pid, signal.SIGSTOP)
                    _wait_stopped(ctrl.emu.proc.pid)
                ctrl.step(inp, out)

        m = run_scenario(s, tmp_path, controller=Freezer())
    finally:
        ctrl.close()
    assert m["termination"] == "mcu_timeout" and "hanging" in m["termination_detail"]
    assert ctrl.emu.proc.returncode is not None  # killed and reaped
    assert len(read_stream_numpy(tmp_path, "telemetry")["t"]) == 29


def _wait_stopped(pid: int, timeout_s: float = 5.0) -> None:
    """Until every thread of ``pid`` is stopped (a signal's stop is not immediate)."""
    import time

    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        states = []
        for t in Path(f"/proc/{pid}/task").iterdir():
            try:
                states.append((t / "stat").read_text().rsplit(")", 1)[1].split()[0])
            except OSError:
                pass
        if states and all(st in "Tt" for st in states):
            return
        time.sleep(0.001)
    raise AssertionError(f"process {pid} did not stop")


def test_switches_and_the_serial_arm_the_c_interface_does_not_carry_are_refused():
    s = load_scenario(scenarios.find("hover"), ["duration=0.1", *HOVER[:1], "controller.impl=host_float",
                                                "controller.servo_feedback=true", *HOVER[2:]])
    plant = build_plant(s)
    with pytest.raises(ValueError, match="controller.servo_feedback = true needs the arm inputs"):
        load_controller(s.controller.kind, s.controller.entry, plant.context, spec=s.controller)
    s = load_scenario(ROOT / "scenarios" / "ch6" / "6.7-serial.toml", ["controller.impl=mcu"])
    plant = build_plant(s)
    with pytest.raises(ValueError, match="flies the Delta vehicle only \\(arm = 'serial'\\)"):
        load_controller(s.controller.kind, s.controller.entry, plant.context, spec=s.controller)


def test_qemu_missing_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(mcu.McuLinkError, match="needs qemu-system-arm") as e:
        mcu.Emulator(tmp_path / "any.elf")
    assert e.value.reason == "mcu_qemu_missing"


def _fly(s, tmp_path, **kw):
    plant = build_plant(s)
    spec = s.controller
    params = load_controller(spec.kind, spec.entry, plant.context,
                             spec=load_scenario(scenarios.find("hover"), ["duration=0.1", *HOVER[:1], *HOVER[2:]])
                             .controller).params
    ctrl = kw.pop("make")(params, plant.context)
    try:
        m = run_scenario(s, tmp_path, controller=ctrl)
    finally:
        ctrl.close()
    return m, ctrl


def test_uart_link_flies_the_same_steps_bit_for_bit(image, tmp_path, monkeypatch):
    s = load_scenario(scenarios.find("hover"), ["duration=0.06", *HOVER])
    runs = {}
    for link in mcu.LINKS:
        m, ctrl = _fly(s, tmp_path / link, make=lambda p, c, link=link: mcu.McuFlightController(p, c, image=image,
                                                                                                  link=link))
        assert m["termination"] == "completed" and ctrl.emu.proc.returncode == 0
        runs[link] = ctrl.record
        # SysTick ticks of each step (each run converts them with its own calibration, about
        # 6 instructions a tick)
        runs[link]["ticks"] = np.rint(np.asarray(ctrl.record["insn"]) * ctrl.ticks_per_insn)
    assert len(runs["uart"]["outputs"]) == 30
    for k in ("inputs", "outputs", "flags"):
        assert np.array_equal(np.asarray(runs["uart"][k]), np.asarray(runs["semihost"][k])), k
    # the count of a step is read off SysTick: its phase at the step's start follows every
    # instruction before (the links' code differs), so the two agree to one tick
    d = np.abs(runs["uart"]["ticks"] - runs["semihost"]["ticks"])
    assert d.max() <= 1
    with pytest.raises(mcu.McuLinkError, match="'spi' is invalid") as e:
        mcu.Emulator(image, link="spi")
    assert e.value.reason == "mcu_link_error"


def test_host_float_flies_closed_loop_the_host_float_build(tmp_path):
    s = load_scenario(scenarios.find("hover"), ["duration=0.2", *HOVER[:1], "controller.impl=host_float", *HOVER[2:]])
    plant = build_plant(s)
    ctrl = load_controller(s.controller.kind, s.controller.entry, plant.context, spec=s.controller)
    assert isinstance(ctrl, mcu.HostFloatFlightController)
    m = run_scenario(s, tmp_path, controller=ctrl)
    assert m["termination"] == "completed"
    x = np.asarray(ctrl.record["inputs"])
    got = np.asarray(ctrl.record["outputs"])
    want, flags = _core.firmware.replay_f32(ctrl._blob, x[:, 0].copy(), x[:, 1:16].copy(), x[:, 16:36].copy())
    assert np.array_equal(got, want) and np.array_equal(np.asarray(ctrl.record["flags"]), flags)  # the same code
    dbl, _ = _core.firmware.replay(ctrl._blob, x[:, 0].copy(), x[:, 1:16].copy(), x[:, 16:36].copy())
    assert np.abs(got - dbl).max() > 0  # float, not the double core
    tm = read_stream_numpy(tmp_path, "telemetry")
    assert np.isnan(tm["mcu_insn"]).all() and np.isnan(tm["mcu_overrun"]).all()
    np.testing.assert_array_equal(tm["thrust_cmd"], want[:, 14].astype(np.float64))


def test_corrupted_and_lost_frames_end_the_flight_as_frame_corrupt(image, tmp_path):
    s = load_scenario(scenarios.find("hover"), ["duration=0.1", *HOVER])
    plant = build_plant(s)
    params = load_controller(s.controller.kind, s.controller.entry, plant.context,
                             spec=load_scenario(scenarios.find("hover"), ["duration=0.1", *HOVER[:1], *HOVER[2:]])
                             .controller).params
    ctrl = mcu.McuFlightController(params, plant.context, image=image, timeout_s=3.0)
    try:
        x = np.zeros(36, np.float32)
        x[0] = 0.002
        good = mcu.frame(mcu.STEP, struct.pack("<I", 1) + x.tobytes())
        assert len(ctrl._exchange(1, x)) == 4 * mcu.COMMAND_WORDS  # the link works
        bad = bytearray(good)
        bad[20] = bad[20] ^ 0x01 if bad[20] ^ 0x01 else 0x02  # one byte flipped, still no zero inside
        ctrl.emu.send(bytes(bad))
        with pytest.raises(mcu.McuLinkError, match="bad CRC") as e:
            ctrl._expect(mcu.COMMANDS)
        assert e.value.reason == "mcu_frame_corrupt"
        ctrl.emu.send(mcu.frame(mcu.STEP, struct.pack("<I", 7) + x.tobytes()))  # its reply taken for step 8's
        with pytest.raises(mcu.McuLinkError, match="reply to step 7, expected 8") as e:
            ctrl._exchange(8, x)
        assert e.value.reason == "mcu_frame_corrupt"
        assert struct.unpack_from("<I", ctrl._expect(mcu.COMMANDS)[1])[0] == 8  # step 8's reply, late
        ctrl.emu._buf += b"\x05\x01\x02\x00"  # a corrupted frame from the image's side
        with pytest.raises(mcu.McuLinkError, match="corrupted frame from the microcontroller") as e:
            ctrl.emu.receive()
        assert e.value.reason == "mcu_frame_corrupt"
    finally:
        ctrl.close()
    assert ctrl.emu.proc.returncode == 0


def test_the_image_exits_when_the_simulator_side_closes(image, tmp_path):
    emu = mcu.Emulator(image)
    try:
        kind, _ = emu.receive()
        assert kind == mcu.HELLO
        emu.sock.close()  # no QUIT: the simulator gone
        emu.sock = None
        assert emu.proc.wait(timeout=5) == 4  # end of file on SYS_READ: the image exits by itself
    finally:
        emu.close()


@pytest.mark.slow
def test_6_5_on_the_mcu_is_within_2_percent_of_host_float(image, tmp_path, monkeypatch):
    """Thesis fig. 6.5 (ctf_l1, 21 s) flown on the MCU and on the host's float build: the
    peak excited-axis error and the peak reaction torque within 2 % of each other."""
    from deltaquad.studies.stabilisation import metrics, runs

    monkeypatch.setenv("DELTAQUAD_MCU_IMAGE", str(image))
    run = next(r for r in runs._runs() if r.key == "6.5/ctf_l1")
    got = {}
    for impl in ("host_float", "mcu"):
        m = run_scenario(load_scenario(run.file, [f"controller.impl={impl}"]), tmp_path / impl)
        assert m["termination"] == "completed"
        got[impl] = metrics.run_metrics(run, tmp_path / impl)
    for k in ("peak_excited_axis_error_deg", "peak_tau_m_mNm"):
        assert got["mcu"][k] == pytest.approx(got["host_float"][k], rel=0.02), k
    assert got["mcu"]["peak_excited_axis_error_deg"] > 0.1  # the move excited the roll axis
    tm = read_stream_numpy(tmp_path / "mcu", "telemetry")
    assert len(tm["t"]) == 10500 and not tm["mcu_overrun"].any()
