"""Cost report of the flight code on the STM32F405 (firmware/report): flash and RAM,
exact instructions per full controller step counted under emulation, cycles from the
Cortex-M4 cost model of trace.py, where they go (by stage, trace.STAGES, and by function),
share of the 500 Hz loop, worst case, stack high-water
mark, the servo bus' time budget. The last line is machine-readable:
insn_per_step=<n> est_us_168MHz=<x> flash_bytes=<n> ram_bytes=<n> stack_bytes=<n>
(insn_per_step and est_us: the worst full step traced; flash_bytes: the flight core,
core/ and its Eigen code, in the flight image; ram_bytes: static RAM of the flight image;
stack_bytes: the step's stack high-water mark)."""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import fwtools  # noqa: E402
import trace as tr  # noqa: E402

F_CPU = 168e6
LOOP_HZ = 500.0
N_TRACED = 25  # steps traced per flight (5 full steps)


def _short(sym: str) -> str:
    """dq::f32::delta_pose(...) for _ZN2dq3f3210delta_poseE...: the demangled name without arguments."""
    r = subprocess.run(["arm-none-eabi-c++filt", sym], capture_output=True, text=True)
    name = r.stdout.strip() if r.returncode == 0 and r.stdout.strip() else sym
    name = name.replace("(anonymous namespace)", "{anonymous}")
    return (name.split("(")[0] if "(" in name else name)[:90]


def _sizes(elf: Path) -> dict:
    out = subprocess.run(["arm-none-eabi-nm", "-S", "-C", str(elf)], capture_output=True, text=True, check=True).stdout
    groups = {"core": 0, "c_interface": 0, "libm_libc": 0}
    seen = set()
    for line in out.splitlines():
        p = line.split(None, 3)
        if len(p) < 4 or p[2] not in "TtWwRr":
            continue
        if p[0] in seen:  # an alias of a symbol counted (a constructor's complete and base-object names)
            continue
        seen.add(p[0])
        s, n = int(p[1], 16), p[3]
        if n.startswith("dq::") or "Eigen" in n:
            groups["core"] += s
        elif n.startswith(("dq_", "(anonymous")):
            groups["c_interface"] += s
        else:
            groups["libm_libc"] += s
    sec = {}
    for line in subprocess.run(["arm-none-eabi-size", "-A", str(elf)], capture_output=True, text=True,
                               check=True).stdout.splitlines():
        p = line.split()
        if len(p) >= 2 and p[0].startswith(".") and p[1].isdigit():  # (not the header: the file's name)
            sec[p[0]] = int(p[1])
    groups["image_flash"] = sec.get(".isr_vector", 0) + sec.get(".text", 0) + sec.get(".data", 0)
    groups["image_ram_static"] = sec.get(".data", 0) + sec.get(".bss", 0)
    groups["heap"] = sec.get(".heap", 0)
    return groups


def main() -> int:
    if not fwtools.env_ok():
        print("firmware/report: needs arm-none-eabi-gcc and qemu-system-arm (bash scripts/setup.sh)", file=sys.stderr)
        return 2
    b = fwtools.build(fwtools.ROOT / "build" / "firmware")
    flight = fwtools.record_flight(0.6)
    arm = fwtools.record_flight(0.6, arm_ff=True)  # the arm feedforward on as well
    with tempfile.TemporaryDirectory() as td:
        td = Path(td)
        fwtools.make_vectors(td / "v.bin", flight, arm_flight=arm)
        run = fwtools.run_qemu(b / "dq_test.elf", td / "v.bin")
        if run.returncode != 0:
            print(run.output)
            print(f"firmware/report: the emulated test failed (exit {run.returncode})", file=sys.stderr)
            return 1
        cal = fwtools.parse_fields("CAL", run.output)
        ticks_per_insn = int(cal["ticks"]) / int(cal["insns"])
        st = fwtools.parse_fields("STEP ", run.output)
        st_arm = fwtools.parse_fields("STEP_ARM ", run.output)
        stack = int(fwtools.parse_fields("FLIGHT_STACK", run.output)["step_bytes"])
        stack_arm = int(fwtools.parse_fields("FLIGHT_ARM_STACK", run.output)["step_bytes"])
        # exact counts from an execution trace of the first 25 steps (5 full ones) of each flight
        fwtools.make_vectors(td / "t.bin", flight, n_points=1, max_steps=N_TRACED, arm_flight=arm)
        log = td / "trace.log"
        r2 = fwtools.run_qemu(b / "dq_test.elf", td / "t.bin", timeout=300,
                              extra=["-d", "in_asm,exec,nochain", "-D", str(log)])
        if r2.returncode != 0:
            print(r2.output)
            return 1
        traced = tr.analyse(log)
    steps, steps_arm = traced[:N_TRACED], traced[N_TRACED:]
    full = [s for i, s in enumerate(steps) if i % 5 == 0]  # position and servo ticks every 5th step
    worst = max(full, key=lambda s: s["cycles"])
    worst_any = max(steps, key=lambda s: s["cycles"])
    full_arm = [s for i, s in enumerate(steps_arm) if i % 5 == 0]
    worst_arm = max(full_arm, key=lambda s: s["cycles"])
    sz = _sizes(b / "dq_flight.elf")
    us = worst["cycles"] / F_CPU * 1e6
    print("deltaquad flight code on the STM32F405 (Cortex-M4F, 168 MHz), measured under qemu-system-arm 7.2")
    print(f"  steps traced: {len(steps)} (full steps: {len(full)}); over the recorded flight "
          f"({st['steps']} steps) by SysTick at {ticks_per_insn:.4f} ticks/insn:")
    print(f"    mean step {int(st['ticks_sum']) / int(st['steps']) / ticks_per_insn:.0f} insn, worst "
          f"{int(st['ticks_max']) / ticks_per_insn:.0f} insn (step {st['at']}), "
          f"worst full step {int(st['full_ticks_max']) / ticks_per_insn:.0f} insn")
    print(f"  full step (position loop + hold IK + CTF + inertia cancellation + L1 x2 + PID cascade + mixer):")
    print(f"    exact {worst['insns']} instructions, {worst['cycles']} cycles (cost model, zero wait states) "
          f"= {us:.1f} us at 168 MHz = {100 * us * 1e-6 * LOOP_HZ:.2f} % of the 500 Hz loop")
    print(f"    flash wait states may add 0-40 %: up to {1.4 * us:.1f} us")
    last = full[-1]  # past the first steps' one-time work (the filters' exponentials)
    print(f"    the last full step traced (step {5 * (len(full) - 1)}): {last['insns']} instructions, "
          f"{last['cycles']} cycles = {last['cycles'] / F_CPU * 1e6:.1f} us")
    print(f"  worst traced step: {worst_any['insns']} insn, {worst_any['cycles']} cycles; "
          f"double-precision instructions executed: {sum(s['double'] for s in traced)}")
    print("  where the full step goes, by stage (instructions, cycles of the model, share of the cycles; "
          f"then the cycles of the last full step, step {5 * (len(full) - 1)}, past the one-time work):")
    last_cyc = {name: c for name, _, c in tr.stage_split(full[-1])}
    for name, n, c in tr.stage_split(worst):
        print(f"    {n:7d} {c:7d} {100 * c / worst['cycles']:5.1f} %  {last_cyc.get(name, 0):7d}  {name}")
    print("  by function (instructions, cycles; callees apart):")
    cyc = dict(tr.function_split([worst], "func_cycles"))
    for name, n in tr.function_split([worst])[:16]:
        print(f"    {n:7.0f} {cyc.get(name, 0):7.0f}  {_short(name)}")
    us_arm = worst_arm["cycles"] / F_CPU * 1e6
    print("  with the arm feedforward on as well (preview, servo feedback, payload estimate, force feedforward):")
    print(f"    full step exact {worst_arm['insns']} instructions, {worst_arm['cycles']} cycles = {us_arm:.1f} us "
          f"({100 * us_arm * 1e-6 * LOOP_HZ:.2f} % of the loop); over its flight ({st_arm['steps']} steps) by "
          f"SysTick: mean {int(st_arm['ticks_sum']) / int(st_arm['steps']) / ticks_per_insn:.0f} insn, worst "
          f"{int(st_arm['ticks_max']) / ticks_per_insn:.0f} insn (step {st_arm['at']}); stack {stack_arm} B")
    print("    its largest parts (instructions, cycles):")
    cyc_arm = dict(tr.function_split([worst_arm], "func_cycles"))
    for name, n in tr.function_split([worst_arm])[:8]:
        print(f"      {n:7.0f} {cyc_arm.get(name, 0):7.0f}  {_short(name)}")
    print(f"  flash: flight core (core/ + Eigen) {sz['core']} B, C interface {sz['c_interface']} B, "
          f"libm/libc {sz['libm_libc']} B; whole flight image {sz['image_flash']} B")
    print(f"  RAM: static {sz['image_ram_static']} B, heap {sz['heap']} B (no heap: malloc fails to link), "
          f"step stack high-water {stack} B")
    from deltaquad import servo_bus as sb

    bud = sb.budget(1_000_000, 3, 4, 6, return_delay_us=20.0, turnaround_us=20.0, rate_hz=100.0)
    print(f"  servo bus at 1 Mbaud, 100 Hz: goal sync write {bud['write_us']:.0f} us + 3 reads of position, speed, "
          f"load {bud['read_us']:.0f} us = {bud['total_us']:.0f} us per cycle ({100 * bud['share']:.1f} % of the bus); "
          f"every reply missing {bud['worst_us']:.0f} us at the {sb.status_timeout_us()} us reply timeout "
          f"({100 * bud['worst_share']:.1f} %)")
    print(f"  feedforward on: insn_per_step={worst_arm['insns']} est_us_168MHz={us_arm:.1f} stack_bytes={stack_arm}")
    goals = [("<= 25 us per full step", us <= 25.0), ("flight core <= 32 KB flash", sz["core"] <= 32 * 1024),
             ("zero heap", sz["heap"] == 0), ("no double precision executed", all(s["double"] == 0 for s in traced))]
    for g, ok in goals:
        print(f"  goal {g}: {'met' if ok else 'NOT MET'}")
    print(f"insn_per_step={worst['insns']} est_us_168MHz={us:.1f} flash_bytes={sz['core']} "
          f"ram_bytes={sz['image_ram_static']} stack_bytes={stack}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
