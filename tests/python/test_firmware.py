"""The flight code on its microcontroller: the Cortex-M4F image (firmware/) run under
qemu-system-arm -M netduinoplus2 (an STM32F405) on vectors written by the host build
(Delta IK, FK, Jacobian, base reaction, servo-bus packets, the full controller step over a
recorded closed-loop flight); semihosting exit code as the verdict. Also: one perturbed
vector fails it, the link has no heap or stdio, the image has no double-precision or
soft-float code. Toolchain and QEMU: scripts/setup.sh (Debian packages)."""

import shlex
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "firmware" / "tools"))
import fwtools  # noqa: E402

pytestmark = pytest.mark.skipif(not fwtools.env_ok(), reason="arm-none-eabi toolchain or qemu-system-arm missing "
                                                            "(scripts/setup.sh installs them)")


@pytest.fixture(scope="module")
def fw(tmp_path_factory):
    b = fwtools.build(ROOT / "build" / "firmware")
    vec = tmp_path_factory.mktemp("fw") / "vectors.bin"
    info = fwtools.make_vectors(vec, fwtools.record_flight(0.6), arm_flight=fwtools.record_flight(0.6, arm_ff=True))
    return b, vec, info


def test_emulated_image_passes_every_vector(fw):
    b, vec, info = fw
    r = fwtools.run_qemu(b / "dq_test.elf", vec)
    assert not r.timed_out, r.output
    assert r.returncode == 0, r.output
    assert "PASS" in r.output
    for name, n in (("ik", 62), ("fk", 60), ("jacobian", 60), ("reaction", 60), ("servo_bus", 80), ("flight", 300),
                    ("flight_arm", 300)):
        f = fwtools.parse_fields(f"SECTION {name} ", r.output)
        assert int(f["records"]) == n and int(f["fails"]) == 0
    assert int(fwtools.parse_fields("SECTION params", r.output)["fails"]) == 0
    assert int(fwtools.parse_fields("SECTION delta_only", r.output)["fails"]) == 0
    # the comparison is on a flight that moved: commands and the CTF torque vary
    out = info["host_out"]
    assert np.ptp(out[:, 0]) > 1.0 and np.ptp(out[:, 18:21]) > 1e-3
    # and the arm feedforward worked in its flight: the preview was used, the servo-feedback
    # offset and the arm's force feedforward moved
    arm, flags = info["arm_out"], info["arm_flags"]
    assert np.mean((flags & (1 << 16)) != 0) > 0.9
    assert np.ptp(arm[:, 24:27]) > 1e-3 and np.ptp(arm[:, 28:31]) > 1e-4


def test_one_perturbed_flight_value_fails_the_image(fw):
    b, vec, _ = fw
    data = bytearray(vec.read_bytes())
    off, size = fwtools.flight_record_offset(vec)
    k = off + 150 * size + 4 * (1 + 15 + 20 + 1)  # record 150, want[1] = omega of rotor 2
    (v,) = struct.unpack_from("<f", data, k)
    struct.pack_into("<f", data, k, v * 1.001)
    bad = vec.with_name("perturbed.bin")
    bad.write_bytes(bytes(data))
    r = fwtools.run_qemu(b / "dq_test.elf", bad)
    assert r.returncode == 1, r.output
    assert "mismatch flight record 150" in r.output
    f = fwtools.parse_fields("SECTION flight ", r.output)
    assert int(f["fails"]) == 1


def test_one_perturbed_arm_flight_value_fails_the_image(fw):
    b, vec, _ = fw
    data = bytearray(vec.read_bytes())
    off, size = fwtools.flight_record_offset(vec, fwtools.SEC_FLIGHT_ARM)
    k = off + 150 * size + 4 * (1 + 15 + 20 + fwtools.ARM_FLOATS + 1)  # record 150, want[1] = omega of rotor 2
    (v,) = struct.unpack_from("<f", data, k)
    struct.pack_into("<f", data, k, v * 1.001)
    bad = vec.with_name("perturbed_arm.bin")
    bad.write_bytes(bytes(data))
    r = fwtools.run_qemu(b / "dq_test.elf", bad)
    assert r.returncode == 1, r.output
    assert "mismatch flight_arm record 150" in r.output
    assert int(fwtools.parse_fields("SECTION flight_arm ", r.output)["fails"]) == 1
    assert int(fwtools.parse_fields("SECTION flight ", r.output)["fails"]) == 0


def test_a_hang_or_fault_is_a_failure(fw, tmp_path):
    b, vec, _ = fw
    # no vectors at all: the image reports it and exits 2, it does not pass
    empty = tmp_path / "none.bin"
    empty.write_bytes(b"\0" * 64)
    r = fwtools.run_qemu(b / "dq_test.elf", empty)
    assert r.returncode == 2 and "BAD VECTORS" in r.output


def _link(b, tmp_path, body):
    src = tmp_path / "bad.c"
    src.write_text("#include <stdlib.h>\n#include <stdio.h>\nint main(void) {" + body + " return 0; }\n")
    elf = tmp_path / "bad.elf"
    flags = ["-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard", "-nostartfiles",
             "-Wl,--gc-sections", f"-T{ROOT / 'firmware/startup/stm32f405.ld'}"]
    d = b / "CMakeFiles" / "dq_startup.dir" / "startup"
    objs = sorted([*d.glob("*.obj"), *d.glob("*.o")])
    assert len(objs) == 2, objs  # startup and semihosting
    return subprocess.run(["arm-none-eabi-gcc", *flags, str(src), *map(str, objs), str(b / "libdq_flight.a"), "-lm",
                           "-o", str(elf)], capture_output=True, text=True)


def _core_compile(b, tmp_path, body):
    """Compiles body (in a function of a FlightController fc) against the core's headers with
    the firmware library's own definitions and flags (its command for flight_controller.cpp)."""
    cmds = subprocess.run(["ninja", "-C", str(b), "-t", "commands", "dq_flight"], capture_output=True, text=True)
    if cmds.returncode != 0:
        pytest.skip("the firmware build is not a Ninja build")
    args = shlex.split(next(c for c in cmds.stdout.splitlines() if c.endswith("core/src/flight_controller.cpp")))
    keep, i = [], 1
    while i < len(args):
        if args[i] == "-isystem":
            keep += args[i:i + 2]
            i += 2
            continue
        if args[i].startswith(("-D", "-I", "-m", "-f", "-std")):
            keep.append(args[i])
        i += 1
    src = tmp_path / "use.cpp"
    src.write_text('#include "dq/flight_controller.hpp"\nvoid use(dq::FlightController& fc) { ' + body + " }\n")
    return subprocess.run([args[0], *keep, "-fsyntax-only", str(src)], capture_output=True, text=True)


def test_the_firmware_build_has_the_built_in_delta_only(fw, tmp_path):
    """DQ_FW_DELTA_ONLY (firmware/CMakeLists.txt, on): the library has no serial arm code and
    FlightController has no set_arm_model or set_ee_serial, so neither can be given to the
    firmware's controller; the image's delta_only section checks that the CTF refuses an
    external arm model (invalid_input, no feedforward) rather than ignoring it."""
    b, _, _ = fw
    nm = subprocess.run(["arm-none-eabi-nm", "-C", "--defined-only", str(b / "libdq_flight.a")], capture_output=True,
                        text=True, check=True).stdout
    defined = [p[2] for p in (ln.split(None, 2) for ln in nm.splitlines()) if len(p) == 3 and p[1] in "TtWw"]
    assert any("FlightController::step" in n for n in defined) and any("delta_ik" in n for n in defined)
    serial = [n for n in defined if "serial_" in n or "SerialArm" in n]
    assert not serial, serial[:5]
    ok = _core_compile(b, tmp_path, "fc.reset();")
    assert ok.returncode == 0, ok.stderr
    for name, call in (("set_arm_model", "fc.set_arm_model(dq::ArmReactionModel{});"),
                       ("set_ee_serial", "fc.set_ee_serial(nullptr);")):
        r = _core_compile(b, tmp_path, call)
        assert r.returncode != 0 and name in r.stderr, r.stderr


LEFT_OUT_PROBE = r"""
#include "dq_flight.h"
/* exit 0: each switch of a left-out part refused with its code, then the checks go on as
 * before (the reference parameters carry no L1 design); 1, 2, 3: the first check that failed */
int main(void) {
  static dq_params_t p;
  dq_fc_reference_params(&p);
  p.enable_payload_estimate = 1;
  if (dq_fc_init(&p) != DQ_ERR_PAYLOAD_ESTIMATE_LEFT_OUT) return 1;
  p.enable_payload_estimate = 0;
  p.enable_com_hold = 1;
  if (dq_fc_init(&p) != DQ_ERR_COM_HOLD_LEFT_OUT) return 2;
  p.enable_com_hold = 0;
  if (dq_fc_init(&p) != DQ_ERR_L1_DESIGN_ROLL) return 3;
  return 0;
}
"""


def _run_probe(b, tmp_path, name):
    src = tmp_path / f"{name}.c"
    src.write_text(LEFT_OUT_PROBE)
    elf = tmp_path / f"{name}.elf"
    flags = ["-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard", "-nostartfiles",
             "-Wl,--gc-sections", f"-T{ROOT / 'firmware/startup/stm32f405.ld'}", f"-I{ROOT / 'firmware/include'}"]
    d = b / "CMakeFiles" / "dq_startup.dir" / "startup"
    objs = sorted([*d.glob("*.obj"), *d.glob("*.o")])
    r = subprocess.run(["arm-none-eabi-gcc", *flags, str(src), *map(str, objs), str(b / "libdq_flight.a"), "-lm",
                        "-o", str(elf)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    none = tmp_path / "none.bin"
    none.write_bytes(b"\0" * 64)
    return fwtools.run_qemu(elf, none)


def test_the_default_builds_flight_core_fits_32_kb(fw):
    """The flight core (firmware/report's count: core/ and its Eigen code in the flight image)
    of the default build, every option on, within the 32 KB goal."""
    import report

    b, _, _ = fw
    assert report._sizes(b / "dq_flight.elf")["core"] <= 32 * 1024


def test_a_lean_build_leaves_out_the_payload_estimate_and_com_hold(fw, tmp_path):
    """DQ_FW_PAYLOAD_ESTIMATE=OFF DQ_FW_COM_HOLD=OFF: the flight core fits the 32 KB goal
    (firmware/report's count) without the payload estimators and the centre-of-mass hold, and
    dq_fc_init refuses either switch with its own code instead of ignoring it; the default
    build keeps both (the same probe fails its first check there)."""
    import report

    b, _, _ = fw
    lean = fwtools.build(ROOT / "build" / "firmware-lean", options=("-DDQ_FW_PAYLOAD_ESTIMATE=OFF",
                                                                     "-DDQ_FW_COM_HOLD=OFF"))
    assert report._sizes(lean / "dq_flight.elf")["core"] <= 32 * 1024
    nm = subprocess.run(["arm-none-eabi-nm", "-C", str(lean / "dq_flight.elf")], capture_output=True, text=True,
                        check=True).stdout
    assert "payload_estimate_update" not in nm and "FlightController::com_hold" not in nm
    assert "payload_estimate_update" in subprocess.run(["arm-none-eabi-nm", "-C", str(b / "dq_flight.elf")],
                                                       capture_output=True, text=True, check=True).stdout
    r = _run_probe(lean, tmp_path, "lean")
    assert not r.timed_out and r.returncode == 0, r.output
    r = _run_probe(b, tmp_path, "default")
    assert not r.timed_out and r.returncode == 1, r.output


def test_heap_and_stdio_fail_to_link(fw, tmp_path):
    b, _, _ = fw
    ok = _link(b, tmp_path, "")
    assert ok.returncode == 0, ok.stderr
    r = _link(b, tmp_path, "void* volatile p = malloc(16); (void)p;")
    assert r.returncode != 0 and "_sbrk" in r.stderr
    r = _link(b, tmp_path, 'printf("%d", 1);')
    assert r.returncode != 0 and ("_write" in r.stderr or "_sbrk" in r.stderr)


SOFT_FLOAT = ("__aeabi_d", "__aeabi_f2d", "__aeabi_i2d", "__aeabi_ui2d", "__aeabi_l2d", "__aeabi_fadd",
              "__aeabi_fsub", "__aeabi_fmul", "__aeabi_fdiv", "__adddf3", "__muldf3", "__divdf3", "__subdf3",
              "__extendsfdf2", "__truncdfsf2", "__addsf3", "__mulsf3", "__divsf3")


@pytest.mark.parametrize("image", ["dq_test.elf", "dq_flight.elf", "dq_pil.elf"])
def test_no_double_precision_or_soft_float_in_the_image(fw, image):
    b, _, _ = fw
    dis = subprocess.run(["arm-none-eabi-objdump", "-d", "--no-show-raw-insn", str(b / image)], capture_output=True,
                         text=True, check=True).stdout
    lines = dis.splitlines()
    assert len(lines) > 5000  # a real disassembly
    assert sum(".f32" in ln for ln in lines) > 500  # hard-float single precision in use
    f64 = [ln for ln in lines if ".f64" in ln]
    assert not f64, f64[:5]
    soft = [ln for ln in lines if any(s in ln for s in SOFT_FLOAT)]
    assert not soft, soft[:5]


def test_the_step_calls_the_float_kernels_not_newlib(fw):
    """The step's trigonometry (R_WB, the CTF's pose, the position loop, the hold's IK) goes
    through the float kernels (core/include/dq/float_math.hpp): none of these functions calls
    newlib's sinf, cosf, tanf, atanf, atan2f, asinf or hypotf; the kernels themselves hand only
    out-of-range arguments to sinf/cosf."""
    b, _, _ = fw
    dis = subprocess.run(["arm-none-eabi-objdump", "-d", "--no-show-raw-insn", str(b / "dq_flight.elf")],
                         capture_output=True, text=True, check=True).stdout
    calls, func = {}, None
    for ln in dis.splitlines():
        if ln.endswith(">:"):
            func = ln.split("<", 1)[1][:-2]
            calls[func] = set()
        elif func and "\tbl\t" in ln and "<" in ln:
            calls[func].add(ln.rsplit("<", 1)[1].rstrip(">"))
    libm = {"sinf", "cosf", "tanf", "atanf", "atan2f", "asinf", "hypotf"}
    hot = ["rotation_from_euler", "delta_pose", "fk_point", "position_update", "delta_ik"]
    seen = {h: [f for f in calls if h in f] for h in hot}
    assert all(seen.values()), seen  # each is a function of the image
    for h, fs in seen.items():
        for f in fs:
            assert not calls[f] & libm, (f, calls[f] & libm)
    kernels = [f for f in calls if "2fm" in f]
    assert any("sincos" in f for f in kernels) and any("atan" in f for f in kernels)
    assert set().union(*(calls[f] for f in kernels)) & libm <= {"sinf", "cosf"}


def test_the_trace_does_not_count_a_block_qemu_stopped_before(tmp_path):
    # QEMU logs a block's entry, then "Stopped execution of TB chain before" it when it
    # leaves before the block's first instruction (an icount deadline, an interrupt): the
    # block runs again afterwards and is counted once, with one taken-branch penalty.
    import trace as tr

    def block(pc, sym, insns):
        lines = ["----------------", f"IN: {sym}"]
        for i, (code, text) in enumerate(insns):
            lines.append(f"0x{pc + 4 * i:08x}:  {code}  {text}")
        return lines + [""]

    def entry(pc, sym):
        return f"Trace 0: 0x7f0000000000 [00800400/{pc:08x}/00000010/ff020200] {sym}"

    body = [("ee20 0a20", "vmul.f32 s0, s0, s1"), ("ed90 0a00", "vldr     s0, [r0]"), ("e7fe", "b        #0x0")]
    log = block(0x100, "begin", [("bf00", "nop")]) + [entry(0x100, "begin")]
    log += block(0x200, "work", body) + [entry(0x200, "work")]
    log += [entry(0x200, "work"), "Stopped execution of TB chain before 0x7f0000000000 [00000200] work"]
    log += [entry(0x200, "work")]
    log += block(0x300, "end", [("bf00", "nop")]) + [entry(0x300, "end")]
    path = tmp_path / "t.log"
    path.write_text("\n".join(log) + "\n")
    (step,) = tr.analyse(path, begin_sym="begin", end_sym="end")
    # work ran twice: 2 x (3 instructions, 1 + 2 + 1 cycles, +2 for the branch into it)
    assert step["func"]["work"] == 6 and step["func_cycles"]["work"] == 2 * (4 + 2)
    assert step["insns"] == 1 + 6


def test_the_cost_report_puts_each_function_in_its_stage():
    import trace as tr

    assert tr.stage_of("_ZN2dq3f3210pid_updateERKNS0_9PidParamsERNS0_8PidStateEffff").startswith("PIDs")
    assert tr.stage_of("_ZN2dq3f322fm6sincosEfRfS2_").startswith("float kernels")
    assert tr.stage_of("__kernel_cosf").startswith("libm")
    assert tr.stage_of("_ZN2dq3f3214l1_update_intoERKNS0_8L1DesignERNS0_7L1StateERKNS0_7L1InputERNS0_8L1OutputE") \
        == "L1, two axes"
    assert tr.stage_of("_ZN2dq3f3216FlightController4stepEfRKNS0_7SensorsERKNS0_9SetpointsERNS0_22"
                       "FlightControllerOutputE").startswith("controller glue")
    assert tr.stage_of("no_such_function") == "other"
    step = {"func": {"_ZN2dq3f322fm6sincosEfRfS2_": 10, "memcpy": 4}, "func_cycles": {"_ZN2dq3f322fm6sincosEfRfS2_": 15,
                                                                                     "memcpy": 8}}
    assert tr.stage_split(step)[0] == ("float kernels (sincos, atan, atan2)", 10, 15)


def test_build_configures_a_directory_again_when_its_options_differ(tmp_path, monkeypatch):
    """fwtools.build on a directory configured with other options sets them on it (cmake -D on
    the existing directory, the firmware's options not given back at their defaults); with the
    same options it configures nothing. CMake configures for real; the compile is skipped."""
    real = subprocess.run
    calls = []

    def run(cmd, *a, **k):
        if cmd[:2] == ["cmake", "--build"]:
            calls.append("compile")
            return subprocess.CompletedProcess(cmd, 0, "", "")
        calls.append(cmd)
        return real(cmd, *a, **k)

    monkeypatch.setattr(fwtools.subprocess, "run", run)
    d = tmp_path / "fw"
    fwtools.build(d, options=("-DDQ_FW_COM_HOLD=OFF",))
    assert len(calls) == 2 and any(c.startswith("-DCMAKE_TOOLCHAIN_FILE=") for c in calls[0])
    opts = lambda: {k: v for k, v in fwtools.configured_options(d).items() if k.startswith("DQ_FW_")}  # noqa: E731
    assert opts() == {"DQ_FW_COM_HOLD": "OFF", "DQ_FW_DELTA_ONLY": "ON", "DQ_FW_PAYLOAD_ESTIMATE": "ON"}
    n = len(calls)
    fwtools.build(d, options=("-DDQ_FW_COM_HOLD:BOOL=off",))  # the same options: compiled only
    assert calls[n:] == ["compile"]
    n = len(calls)
    fwtools.build(d)  # the default build: the hold back on
    assert calls[n:] == [["cmake", "-S", str(fwtools.FIRMWARE), "-B", str(d), "-DDQ_FW_COM_HOLD=ON"], "compile"]
    assert opts() == {"DQ_FW_COM_HOLD": "ON", "DQ_FW_DELTA_ONLY": "ON", "DQ_FW_PAYLOAD_ESTIMATE": "ON"}
    fwtools.build(d, options=("-DDQ_FW_PAYLOAD_ESTIMATE=OFF", "-DDQ_FW_COM_HOLD=OFF"))
    assert opts() == {"DQ_FW_COM_HOLD": "OFF", "DQ_FW_DELTA_ONLY": "ON", "DQ_FW_PAYLOAD_ESTIMATE": "OFF"}
    with pytest.raises(ValueError, match="'DQ_FW_COM_HOLD' is invalid: must be -DNAME=VALUE"):
        fwtools.build(d, options=("DQ_FW_COM_HOLD",))
