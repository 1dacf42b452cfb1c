"""Host side of the firmware's emulated test and cost report: build the Cortex-M4F
images, write the test vectors with the host build, run the image under QEMU.

Vectors (layout: firmware/test/vectors.h): Delta IK, FK, Jacobian and base reaction
at seeded points, servo-bus packets, and the full controller step over a recorded
closed-loop flight of the simulator (the core FlightController flying the Delta with
CTF, L1 and the end-effector hold). Expected values come from the host's double-precision
core and the host build of the servo-bus driver; the inputs are float32, as on the chip.
"""

from __future__ import annotations

import math
import re
import shutil
import struct
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
FIRMWARE = ROOT / "firmware"
TOOLCHAIN = FIRMWARE / "cmake" / "arm-none-eabi.cmake"
VECTORS_ADDR = 0x08080000
MAGIC = 0x31565144
QEMU_ARGS = ["-M", "netduinoplus2", "-nographic", "-monitor", "none", "-serial", "none"]

SEC_PARAMS, SEC_IK, SEC_FK, SEC_JAC, SEC_REACT, SEC_SERVO, SEC_FLIGHT, SEC_FLIGHT_ARM = range(1, 9)
SERVO_GOAL, SERVO_READ, SERVO_PARSE, SERVO_SYNC = 1, 2, 3, 4
SERVO_RECORD = struct.Struct("<I8I9f3i5II64sIIII64s")
FLIGHT_FLOATS_IN = 1 + 15 + 20
FLIGHT_OUT = 24
ARM_FLOATS = 15       # dq_arm_inputs_t: theta_meas, theta_ahead, torque_ff_B, force_ff_B, tau_load
FLIGHT_ARM_OUT = 31   # FLIGHT_OUT, force_ff_B 3, payload mass 1, theta_offset 3

# Tolerances |got - want| <= atol + rtol |want| (float32 on the chip against double on the
# host). One-shot kinematics: a few float ulps through atan/acos/sqrt chains. The flight:
# float rounding carried by the integrators over the recorded steps.
TOL = {
    SEC_IK: (1e-5, 1e-6),        # rad
    SEC_FK: (1e-5, 1e-7),        # m
    SEC_JAC: (1e-5, 1e-6),       # m/rad
    SEC_REACT: (1e-5, 1e-6),     # N m, N
    SEC_SERVO: (0.0, 0.0),       # bytes: exact
    SEC_FLIGHT: (2e-5, 2e-6),    # rad/s, rad, N m, N
    SEC_FLIGHT_ARM: (2e-5, 2e-6),
}
# The arm flight's own outputs (force_ff_B, payload mass, theta_offset): differences of much
# larger terms (the arm's reaction force minus its ~1 N weight; the servo reading minus the
# model's ~0.4 rad angle), so their float error is relative to those terms: atol 2e-5 (N, kg, rad).
TOL_ARM_EXTRA = (2e-5, 2e-5)


def which_tools() -> dict:
    """The programs the firmware build and test need, or None where missing."""
    return {t: shutil.which(t) for t in ("arm-none-eabi-gcc", "arm-none-eabi-g++", "arm-none-eabi-objdump",
                                         "arm-none-eabi-size", "qemu-system-arm", "cmake")}


def firmware_options() -> dict[str, str]:
    """The firmware's CMake options (``option(NAME "doc" DEFAULT)`` in firmware/CMakeLists.txt)
    and their defaults."""
    text = (FIRMWARE / "CMakeLists.txt").read_text()
    return {m[1]: m[2] for m in re.finditer(r'^\s*option\(\s*(\w+)\s+"[^"]*"\s+(\w+)\s*\)', text, re.M)}


def _defines(options: tuple) -> dict[str, str]:
    """``("-DNAME=VALUE", "-DNAME:TYPE=VALUE", ...)`` -> {NAME: VALUE}."""
    out = {}
    for o in options:
        m = re.fullmatch(r"-D([A-Za-z_][A-Za-z0-9_]*)(?::[A-Za-z]+)?=(.*)", o)
        if m is None:
            raise ValueError(f"firmware build option {o!r} is invalid: must be -DNAME=VALUE")
        out[m[1]] = m[2]
    return out


def _cmake_value(v: str) -> str:
    """A value as CMake's if() reads it for a boolean: ON / OFF; any other text as it is."""
    u = v.strip().upper()
    if u in ("ON", "YES", "TRUE", "Y", "1"):
        return "ON"
    if u in ("OFF", "NO", "FALSE", "N", "0", "IGNORE", "NOTFOUND", "") or u.endswith("-NOTFOUND"):
        return "OFF"
    return v


def configured_options(build_dir: Path) -> dict[str, str]:
    """The cache entries of a configured build directory: {NAME: VALUE}."""
    out = {}
    for line in (Path(build_dir) / "CMakeCache.txt").read_text().splitlines():
        m = re.match(r"([A-Za-z_][A-Za-z0-9_.+-]*):[A-Z]+=(.*)$", line)
        if m:
            out[m[1]] = m[2]
    return out


def build(build_dir: Path, python: str | None = None, jobs: int = 2, options: tuple = ()) -> Path:
    """Configure and build firmware/ into build_dir with the CMake options given
    ("-DDQ_FW_COM_HOLD=OFF", ...; the firmware's options not given at their defaults, all on);
    returns build_dir. A directory configured already is configured again (``cmake -D`` on it)
    when its cache differs from what is asked, so a build always has the options it is asked
    for, whatever the directory was built with before."""
    import sys

    build_dir = Path(build_dir)
    want = {**firmware_options(), **_defines(options)}
    if python:
        want["DQ_PYTHON"] = python  # (Eigen's headers come from that Python's cmeel-eigen)
    if not (build_dir / "CMakeCache.txt").exists():
        gen = ["-G", "Ninja"] if shutil.which("ninja") else []
        cmd = ["cmake", "-S", str(FIRMWARE), "-B", str(build_dir), *gen, f"-DCMAKE_TOOLCHAIN_FILE={TOOLCHAIN}",
               f"-DDQ_PYTHON={python or sys.executable}", *options]
    else:
        have = configured_options(build_dir)
        changed = [f"-D{k}={v}" for k, v in want.items() if k not in have or _cmake_value(have[k]) != _cmake_value(v)]
        cmd = ["cmake", "-S", str(FIRMWARE), "-B", str(build_dir), *changed] if changed else None
    if cmd is not None:
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            # no half-configured cache left behind: the next call configures from the start
            (build_dir / "CMakeCache.txt").unlink(missing_ok=True)
            raise RuntimeError(f"firmware configure failed ({' '.join(cmd)}):\n{r.stdout[-4000:]}\n{r.stderr[-4000:]}")
    r = subprocess.run(["cmake", "--build", str(build_dir), "-j", str(jobs)], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"firmware build failed:\n{r.stdout[-4000:]}\n{r.stderr[-4000:]}")
    return build_dir


# ------------------------------------------------------------------ recorded flight
@dataclass
class Flight:
    dt: np.ndarray         # (N,) float32
    sensors: np.ndarray    # (N, 15) float32, dq_sensors_t
    setpoints: np.ndarray  # (N, 20) float32, dq_setpoints_t
    params: object         # the controller's deltaquad.control.params.FlightControllerParams
    arm: np.ndarray | None = None  # (N, 15) float32, dq_arm_inputs_t (the arm feedforward's flight)

    def head(self, n: int) -> "Flight":
        return Flight(self.dt[:n], self.sensors[:n], self.setpoints[:n], self.params,
                      None if self.arm is None else self.arm[:n])


# the arm feedforward's switches (scenario keys, sim.scenario.ControllerSpec)
ARM_FF_SWITCHES = ("preview", "servo_feedback", "payload_estimate", "force_ff")


def record_flight(duration: float = 0.6, arm_ff: bool = False) -> Flight:
    """Fly the Delta-carrying vehicle in the simulator (C++ FlightController port, CTF + L1 +
    end-effector hold, the platform moving 60 mm sideways) and record what the controller
    saw each step, in the C interface's layout. ``arm_ff``: with the arm feedforward on too
    (preview, servo feedback, payload estimate, force feedforward), its inputs recorded as
    dq_arm_inputs_t."""
    from deltaquad import _plant, delta, scenarios
    from deltaquad.geometry import DeltaGeometry
    from deltaquad.sim.controller import attach, load_controller
    from deltaquad.sim.plant import build_plant
    from deltaquad.sim.port import INPUT_FIELDS
    from deltaquad.sim.scenario import load_scenario

    ov = [f"duration={duration}", "controller.kind=ctf_l1", "controller.ee_hold=true", "sensors.perfect=false",
          "trajectory.settle=0.0",  # the recording starts at once (the loop below runs `duration`)
          "trajectory.arm={platform = [0.0, 0.0, -0.18], segments = [{t = 0.0, duration = 0.25, "
          "profile = 'linear', platform = [0.06, 0.0, -0.2]}]}"]
    if arm_ff:
        ov += [f"controller.{k}=true" for k in ARM_FF_SWITCHES]
    s = load_scenario(scenarios.find("hover"), ov)
    plant = build_plant(s)
    ctrl = load_controller(s.controller.kind, s.controller.entry, plant.context, spec=s.controller)
    port = ctrl.port()
    f = {k: slice(o, o + n) for k, (o, n) in INPUT_FIELDS.items()}
    g = plant.context.gravity
    native = ctrl.params.native
    mount = np.asarray(native.ee_hold.delta_mount_B, float)
    gp = native.ctf.geom
    geom = DeltaGeometry(base_radius=gp.base_radius, platform_radius=gp.platform_radius, upper_arm=gp.upper_arm,
                         lower_arm=gp.lower_arm)
    att_col = list(_plant.TELEMETRY_COLUMNS).index("att_roll")
    rows_s, rows_sp, rows_dt, rows_arm = [], [], [], []

    class Recorder:
        """The C++ port in the loop; each step also records its inputs as the C interface's
        dq_sensors_t / dq_setpoints_t (the port's own mapping: attitude from its telemetry,
        a_B = f_B + R_WB^T g_W, theta = IK of the platform target, the hold's world target)."""

        def reset(self):
            port.reset()

        def step(self, inp, out):
            port.step(inp, out)
            att = np.asarray(port.telemetry())[att_col:att_col + 3]
            w, x, y, z = inp[f["quat_WB"]] / np.linalg.norm(inp[f["quat_WB"]])
            r2 = np.array([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)])
            sens = np.concatenate([inp[f["pos_W"]], inp[f["vel_W"]], att, inp[f["omega_B"]],
                                   inp[f["accel_B"]] - g * r2])
            arm = inp[f["sp_arm"]]
            yaw = float(inp[f["sp_yaw"]][0])
            v = mount + arm
            c, sn = math.cos(yaw), math.sin(yaw)
            ee = inp[f["sp_pos_W"]] + np.array([c * v[0] - sn * v[1], sn * v[0] + c * v[1], v[2]])
            theta = delta.inverse_kinematics(geom, arm, strict=False)
            sp = np.concatenate([inp[f["sp_pos_W"]], inp[f["sp_vel_W"]], inp[f["sp_acc_W"]], [yaw],
                                 np.zeros(3), [0.0], ee, theta])
            rows_s.append(sens)
            rows_sp.append(sp)
            rows_dt.append(inp[f["dt"]][0])
            # the port's mapping: present positions as read, the preview by the same IK (NaN: none)
            ahead = np.asarray(inp[f["sp_arm_ahead"]], float)
            th_ahead = (delta.inverse_kinematics(geom, ahead, strict=False) if np.all(np.isfinite(ahead))
                        else np.full(3, np.nan))
            rows_arm.append(np.concatenate([inp[f["arm_angle"]], th_ahead, inp[f["sp_torque_ff_B"]],
                                            inp[f["sp_force_ff_B"]], inp[f["arm_load"]]]))

    attach(plant.sim, Recorder())
    n = int(round(duration / plant.model.opt.timestep))
    plant.sim.reserve_logs(n)
    plant.sim.reset(plant.hover_omega)
    status = plant.sim.run(n)
    if status != 0:
        raise RuntimeError(f"the recorded flight ended early (status {status})")
    return Flight(np.asarray(rows_dt, np.float32), np.asarray(rows_s, np.float32),
                  np.asarray(rows_sp, np.float32), ctrl.params,
                  np.asarray(rows_arm, np.float32) if arm_ff else None)


# ------------------------------------------------------------------ vectors
def _f32(x) -> np.ndarray:
    return np.asarray(x, np.float32).astype(np.float64)


def _geometry(native):
    """The controller's DeltaGeometry and DeltaInertia with every value rounded to float32,
    as the C parameters carry them to the chip."""
    from deltaquad import _core

    src_g, src_m = native.ctf.geom, native.ctf.inertia
    g = _core.DeltaGeometry()
    for k in ("base_radius", "platform_radius", "upper_arm", "lower_arm", "theta_min", "theta_max", "passive_max"):
        setattr(g, k, float(np.float32(getattr(src_g, k))))
    m = _core.DeltaInertia()
    for k in ("upper_arm_mass", "upper_arm_com", "upper_arm_inertia", "lower_link_mass", "lower_link_inertia",
              "platform_mass", "payload_mass"):
        setattr(m, k, float(np.float32(getattr(src_m, k))))
    m.payload_offset = _f32(src_m.payload_offset)
    return g, m


def _kinematics_records(g, m, rng, n):
    from deltaquad import _core

    ik, fk, jac, react = [], [], [], []
    while len(ik) < n:
        p = _f32([rng.uniform(-0.08, 0.08), rng.uniform(-0.08, 0.08), rng.uniform(-0.26, -0.12)])
        th, _, code, nf = _core.delta_ik(g, p.reshape(1, 3), True)
        if nf:
            continue  # outside the workspace: drawn again (a few unreachable ones follow)
        th = th.reshape(3)
        ik.append(np.concatenate([p, th, [0]]))
        thf = _f32(th)
        pf, _, code, nf = _core.delta_fk(g, thf.reshape(1, 3), True)
        fk.append(np.concatenate([thf, pf.reshape(3), [code if nf else 0]]))
        J, _, code, nf = _core.delta_jacobian(g, thf.reshape(1, 3), False)
        jac.append(np.concatenate([thf, J.reshape(3, 3).flatten(order="F"), [code if nf else 0]]))
        v = _f32(rng.normal(0, 0.3, 3))
        a = _f32(rng.normal(0, 3.0, 3))
        gd = _f32(np.array([rng.normal(0, 1.0), rng.normal(0, 1.0), -9.81]))
        r = _core.delta_dynamics(g, m, p.reshape(1, 3), v.reshape(1, 3), a.reshape(1, 3), gd.reshape(1, 3),
                                 _core.DeltaModel.full, np.zeros(3), False)
        react.append(np.concatenate([p, v, a, gd, r[2].reshape(3), r[1].reshape(3), [r[8] if r[9] else 0]]))
    for p in ([0.0, 0.0, -0.40], [0.3, 0.0, -0.1]):  # out of reach: status unreachable, theta NaN
        pf = _f32(p)
        th, _, code, nf = _core.delta_ik(g, pf.reshape(1, 3), True)
        ik.append(np.concatenate([pf, th.reshape(3), [code]]))
    return ik, fk, jac, react


def _pack_float_records(rows, status_col=True) -> tuple[bytes, int]:
    out = bytearray()
    for r in rows:
        vals = r[:-1] if status_col else r
        out += np.asarray(vals, np.float32).tobytes()
        if status_col:
            out += struct.pack("<I", int(r[-1]))
    return bytes(out), (len(rows[0]))


def _servo_records(rng) -> list[bytes]:
    from deltaquad import servo_bus as sb

    recs = []

    def rec(type_, in_u=(), in_f=(), in_dir=(), in_values=(), in_bytes=b"", want_status=0, want=b"", want_id=0,
            want_error=0, want_n=None):
        u = list(in_u) + [0] * (8 - len(in_u))
        fl = list(in_f) + [0.0] * (9 - len(in_f))
        d = list(in_dir) + [0] * (3 - len(in_dir))
        vals = list(in_values) + [0] * (5 - len(in_values))
        recs.append(SERVO_RECORD.pack(type_, *u, *fl, *d, *vals, len(in_bytes), in_bytes.ljust(64, b"\0"),
                                      want_status, len(want) if want_n is None else want_n, want_id, want_error,
                                      want.ljust(64, b"\0")))

    for _ in range(20):
        ids = [int(i) for i in rng.choice(253, 3, replace=False)]
        zero = [float(np.float32(rng.uniform(300, 700))) for _ in range(3)]
        dirs = [int(rng.choice([-1, 1])) for _ in range(3)]
        theta = [float(np.float32(rng.uniform(-0.3, 1.3))) for _ in range(3)]
        rate = [float(np.float32(rng.uniform(0.5, 13.0))) for _ in range(3)]
        pkt, _ = sb.goal_packet(list(zip(ids, zero, dirs)), theta, rate)
        rec(SERVO_GOAL, ids, theta + rate + zero, dirs, want=pkt)
    for _ in range(10):
        i, a, n = int(rng.integers(0, 253)), int(rng.integers(0, 50)), int(rng.integers(1, 50))
        rec(SERVO_READ, [i, a, n], want=sb.read(i, a, n))
    for _ in range(10):
        length = int(rng.choice([1, 2, 4]))
        n = int(rng.integers(1, 6))
        ids = [int(i) for i in rng.choice(253, n, replace=False)]
        vals = [int(rng.integers(0, 2 ** (8 * length))) for _ in ids]
        addr = int(rng.integers(0, 50))
        rec(SERVO_SYNC, [addr, length, n, *ids], in_values=vals, want=sb.sync_write(addr, length, dict(zip(ids, vals))))
    for _ in range(10):
        sid, err = int(rng.integers(0, 253)), int(rng.integers(0, 128))
        params = bytes(rng.integers(0, 256, int(rng.integers(0, 7))).astype(np.uint8))
        body = bytes([sid, len(params) + 2, err, *params])
        pkt = b"\xff\xff" + body + bytes([~sum(body) & 0xFF])
        _, _, prm = sb.parse_status(pkt)
        rec(SERVO_PARSE, in_bytes=pkt, want=prm, want_id=sid, want_error=err)
        bad = bytearray(pkt)
        bad[-1] ^= 0x5A
        rec(SERVO_PARSE, in_bytes=bytes(bad), want_status=5)      # DQ_SB_BAD_CHECKSUM
        rec(SERVO_PARSE, in_bytes=pkt[:-1], want_status=3)        # DQ_SB_SHORT_PACKET
        rec(SERVO_PARSE, in_bytes=b"\xff\x00" + pkt[2:], want_status=4)  # DQ_SB_BAD_HEADER
    return recs


def make_vectors(path: Path, flight: Flight, seed: int = 11, n_points: int = 60, max_steps: int | None = None,
                 arm_flight: Flight | None = None) -> dict:
    """Write the vector blob; returns a summary (counts, host reference of the flight).
    ``arm_flight`` (record_flight(arm_ff=True)): a second flight section, with its own
    parameters and the arm feedforward's inputs and outputs."""
    from deltaquad import _core

    rng = np.random.default_rng(seed)
    params = _core.firmware.params_bytes(flight.params.native)
    g, m = _geometry(flight.params.native)
    ik, fk, jac, react = _kinematics_records(g, m, rng, n_points)
    if max_steps is not None:
        flight = flight.head(max_steps)
        arm_flight = arm_flight.head(max_steps) if arm_flight is not None else None
    out, flags = _core.firmware.replay(params, flight.dt, flight.sensors, flight.setpoints)
    flight_blob = bytearray()
    for k in range(len(flight.dt)):
        flight_blob += np.concatenate([[flight.dt[k]], flight.sensors[k], flight.setpoints[k],
                                       out[k]]).astype(np.float32).tobytes()
        flight_blob += struct.pack("<I", int(flags[k]))
    servo = _servo_records(rng)
    sections = [(SEC_PARAMS, 1, params, len(params) // 4)]
    for kind, rows in ((SEC_IK, ik), (SEC_FK, fk), (SEC_JAC, jac), (SEC_REACT, react)):
        blob, words = _pack_float_records(rows)
        sections.append((kind, len(rows), blob, words))
    sections.append((SEC_SERVO, len(servo), b"".join(servo), SERVO_RECORD.size // 4))
    sections.append((SEC_FLIGHT, len(flight.dt), bytes(flight_blob), FLIGHT_FLOATS_IN + FLIGHT_OUT + 1))
    arm_out = arm_flags = None
    if arm_flight is not None:
        # the section starts with its dq_params_t, then one record per step
        arm_params = _core.firmware.params_bytes(arm_flight.params.native)
        arm_out, arm_flags = _core.firmware.replay_arm(arm_params, arm_flight.dt, arm_flight.sensors,
                                                       arm_flight.setpoints, arm_flight.arm)
        blob = bytearray(arm_params)
        for k in range(len(arm_flight.dt)):
            blob += np.concatenate([[arm_flight.dt[k]], arm_flight.sensors[k], arm_flight.setpoints[k],
                                    arm_flight.arm[k], arm_out[k]]).astype(np.float32).tobytes()
            blob += struct.pack("<I", int(arm_flags[k]))
        sections.append((SEC_FLIGHT_ARM, len(arm_flight.dt), bytes(blob),
                         FLIGHT_FLOATS_IN + ARM_FLOATS + FLIGHT_ARM_OUT + 1))
    header_size = 16 + 8 * 32
    body = bytearray()
    table = bytearray()
    for kind, count, blob, words in sections:
        rtol, atol = TOL.get(kind, (0.0, 0.0))
        rtol2, atol2 = TOL_ARM_EXTRA if kind == SEC_FLIGHT_ARM else (0.0, 0.0)
        table += struct.pack("<IIIIffff", kind, count, header_size + len(body), words, rtol, atol, rtol2, atol2)
        body += blob
    table += b"\0" * (8 * 32 - len(table))
    total = header_size + len(body)
    data = struct.pack("<IIII", MAGIC, total, len(sections), len(params)) + bytes(table) + bytes(body)
    Path(path).write_bytes(data)
    return {"bytes": total, "flight_steps": len(flight.dt), "points": n_points, "servo_records": len(servo),
            "host_out": out, "host_flags": flags, "arm_out": arm_out, "arm_flags": arm_flags}


def flight_record_offset(path: Path, section: int = SEC_FLIGHT) -> tuple[int, int]:
    """(byte offset of the first record, record bytes) of a flight section in a vector file."""
    data = Path(path).read_bytes()
    n = struct.unpack_from("<I", data, 8)[0]
    params_bytes = struct.unpack_from("<I", data, 12)[0]
    for i in range(n):
        kind, count, off, words = struct.unpack_from("<IIII", data, 16 + 32 * i)
        if kind == section:
            return off + (params_bytes if section == SEC_FLIGHT_ARM else 0), 4 * words
    raise ValueError(f"no section {section}")


# ------------------------------------------------------------------ QEMU
@dataclass
class QemuRun:
    returncode: int
    output: str
    timed_out: bool


def run_qemu(elf: Path, vectors: Path, timeout: float = 60.0, icount: bool = True, extra=()) -> QemuRun:
    """Run an image with the vectors loaded at VECTORS_ADDR; semihosting output and exit code.
    ``icount``: -icount shift=0 (deterministic; SysTick then counts the instructions run)."""
    args = ["qemu-system-arm", *QEMU_ARGS, "-semihosting-config", "enable=on,target=native",
            "-kernel", str(elf), "-device", f"loader,file={vectors},addr={VECTORS_ADDR:#x},force-raw=on"]
    if icount:
        args += ["-icount", "shift=0"]
    args += list(extra)
    try:
        r = subprocess.run(args, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as e:
        out = (e.stdout or b"").decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
        return QemuRun(-1, out, True)
    return QemuRun(r.returncode, r.stdout + r.stderr, False)


def parse_fields(line_prefix: str, output: str) -> dict:
    """key=value pairs of the first output line starting with line_prefix."""
    for line in output.splitlines():
        if line.startswith(line_prefix):
            return {k: v for k, v in re.findall(r"(\w+)=(\S+)", line)}
    raise ValueError(f"no {line_prefix!r} line in the output:\n{output}")


def env_ok() -> bool:
    return all(which_tools().values())


if __name__ == "__main__":  # pragma: no cover - manual use
    import sys

    b = build(ROOT / "build" / "firmware")
    fl = record_flight()
    info = make_vectors(b / "vectors.bin", fl)
    r = run_qemu(b / "dq_test.elf", b / "vectors.bin")
    print(r.output)
    sys.exit(r.returncode)
