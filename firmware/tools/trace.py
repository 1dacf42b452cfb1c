"""Exact instruction counts and a cycle estimate from a QEMU execution trace
(-d in_asm,exec,nochain): every executed translation block is logged with its
guest PC; its instructions come from the in_asm listing that precedes its first
execution. The steps are cut at the calls of dq_mark_step_begin/end (test_main.cpp).

Cycle cost model (ARM Cortex-M4 Technical Reference Manual, instruction timing;
zero flash wait states, i.e. the STM32F4 ART accelerator hitting; real flash may
add 0-40 %):
  data processing, MOV, compare, IT, MUL, UMULL/SMULL  1
  MLA/MLS  2     SDIV/UDIV  7 (2-12)
  LDR*  2        STR*  1 (buffered)
  LDM/STM/PUSH/POP and VLDM/VSTM/VPUSH/VPOP  1 + registers (+2 when POP loads PC)
  branch taken (B, BL, BX, CBZ, POP pc, ...)  +2 (pipeline refill), not taken 1
  VADD/VSUB/VMUL/VNMUL/VABS/VNEG/VCMP/VCVT/VMOV/VMRS/VSEL  1
  VMLA/VMLS/VNMLA/VNMLS/VFMA/VFMS/VFNMA/VFNMS  3
  VDIV/VSQRT  14
  VLDR/VSTR  2
"""

from __future__ import annotations

import re
from collections import Counter, defaultdict

_IN = re.compile(r"^0x([0-9a-f]+):\s+([0-9a-f]{4}(?: [0-9a-f]{4})?)\s+(\S+)\s*(.*)$")
_TRACE = re.compile(r"^Trace \d+: 0x[0-9a-f]+ \[[0-9a-f]+/([0-9a-f]+)/[0-9a-f]+/([0-9a-f]+)\] ?(.*)$")
# QEMU logs a block's "Trace" line on entry; when it then leaves the block before its first
# instruction (an icount deadline or an interrupt request checked at the block's start) it
# logs this line, and the block runs again later: the entry just logged did not execute.
_STOPPED = re.compile(r"^Stopped execution of TB chain before 0x[0-9a-f]+ \[([0-9a-f]+)\]")


def insn_cycles(mnem: str, ops: str) -> int:
    m = mnem.lower().split(".")[0]
    base = re.sub(r"(eq|ne|cs|hs|cc|lo|mi|pl|vs|vc|hi|ls|ge|lt|gt|le|al)$", "", m) if len(m) > 3 else m
    if m.startswith("v"):
        if base in ("vdiv", "vsqrt"):
            return 14
        if base in ("vmla", "vmls", "vnmla", "vnmls", "vfma", "vfms", "vfnma", "vfnms"):
            return 3
        if base in ("vldr", "vstr"):
            return 2
        if base in ("vldm", "vstm", "vpush", "vpop", "vldmia", "vstmia", "vldmdb", "vstmdb"):
            regs = _count_regs(ops)
            return 1 + regs
        return 1
    if base.startswith("ldm") or base.startswith("stm") or base in ("push", "pop"):
        return 1 + _count_regs(ops) + (2 if base == "pop" and "pc" in ops else 0)
    if base.startswith("ldr") or base.startswith("ldrex"):
        return 2
    if base.startswith("str"):
        return 1
    if base in ("sdiv", "udiv"):
        return 7
    if base in ("mla", "mls"):
        return 2
    return 1


def _count_regs(ops: str) -> int:
    inside = ops[ops.find("{") + 1: ops.find("}")] if "{" in ops else ""
    n = 0
    for part in inside.split(","):
        part = part.strip()
        mm = re.match(r"([rsd])(\d+)\s*-\s*[rsd](\d+)", part)
        if mm:
            n += int(mm.group(3)) - int(mm.group(2)) + 1
        elif part:
            n += 1
    return max(n, 1)


def _is_float_double(mnem: str, ops: str) -> bool:
    # FPv4-SP has no double arithmetic: a .f64 operation would fault; VPUSH/VPOP/VMOV of
    # d registers only move 64 bits and are not counted
    return ".f64" in mnem.lower()


def analyse(log_path, begin_sym="dq_mark_step_begin", end_sym="dq_mark_step_end"):
    """Per step between the markers: instructions, estimated cycles, per-function split."""
    blocks: dict[tuple[int, str], list] = {}
    pending: list | None = None
    steps = []
    cur = None
    prev_last = None  # (pc, size) of the last instruction of the previous block
    last = None  # (pc, what it added, prev_last before it) of the block last logged
    with open(log_path, errors="replace") as f:
        for line in f:
            if line.startswith("IN:"):
                pending = []
                continue
            if pending is not None:
                m = _IN.match(line)
                if m:
                    size = 4 if " " in m.group(2) else 2
                    pending.append((int(m.group(1), 16), size, m.group(3), m.group(4)))
                    continue
            t = _TRACE.match(line)
            if not t:
                stop = _STOPPED.match(line)
                if stop and last is not None and last[0] == int(stop.group(1), 16):
                    # the block last logged did not run: its counts and its branch penalty undone
                    _, counted, prev_last = last
                    if counted is not None and cur is counted[0]:
                        _, sym_c, n_c, cyc_c, dbl_c = counted
                        cur["double"] -= dbl_c
                        cur["insns"] -= n_c
                        cur["cycles"] -= cyc_c
                        cur["func"][sym_c] -= n_c
                        cur["func_cycles"][sym_c] -= cyc_c
                    last = None
                continue
            pc, cf, sym = int(t.group(1), 16), t.group(2), t.group(3).strip()
            key = (pc, cf)
            if pending:
                blocks[key] = pending
                pending = None
            insns = blocks.get(key)
            if insns is None:
                continue
            if sym == begin_sym:
                cur = {"insns": 0, "cycles": 0, "func": Counter(), "func_cycles": Counter(), "double": 0}
            elif sym == end_sym and cur is not None:
                steps.append(cur)
                cur = None
            counted = None
            if cur is not None:
                n_b, cyc_b, dbl_b = 0, 0, 0
                if prev_last is not None and prev_last[0] + prev_last[1] != pc:
                    cyc_b += 2  # the previous block ended in a taken branch
                for _, _, mn, ops in insns:
                    n_b += 1
                    cyc_b += insn_cycles(mn, ops)
                    dbl_b += _is_float_double(mn, ops)
                cur["double"] += dbl_b
                cur["insns"] += n_b
                cur["cycles"] += cyc_b
                cur["func"][sym or "?"] += n_b
                cur["func_cycles"][sym or "?"] += cyc_b
                counted = (cur, sym or "?", n_b, cyc_b, dbl_b)
            last = (pc, counted, prev_last)
            prev_last = (insns[-1][0], insns[-1][1])
    return steps


# The stages of a step, by the (mangled) names of the functions that run them: callees
# apart, so code the compiler inlined counts in its caller's stage. First match wins.
STAGES = [
    ("libm (newlib)", re.compile(r"^(__ieee754_|__kernel_|__math_|sinf$|cosf$|sincosf$|tanf$|atanf$|atan2f$|asinf$|"
                                 r"acosf$|expf$|hypotf$|fmodf$|floorf$|sqrtf$|__aeabi_|__adddf|__muldf|__divdf)")),
    ("float kernels (sincos, atan, atan2)", re.compile(r"2fm\d")),
    ("PIDs (9 per full step)", re.compile(r"pid_update|pid_refresh|pid_step")),
    ("attitude cascade (besides the PIDs)", re.compile(r"attitude_update|wrap_pi")),
    ("position loop (besides the PIDs)", re.compile(r"position_update|com_hold")),
    ("L1, two axes", re.compile(r"l1_")),
    ("Delta dynamics (base wrench by momentum)", re.compile(r"dynamics_at|delta_dynamics|DeltaInertia|delta_wrench_to_body|"
                                                            r"bodies_of|(?<!arm_)wrench_at|pose_check|lumped_t")),
    ("CTF: servo model, pose, platform motion", re.compile(r"ctf_update|servo_update|delta_pose|fk_point|fk_from|"
                                                            r"delta_platform_motion|delta_arm_wrench|delta_jacobian|"
                                                            r"jacobian")),
    ("hold IK (servo ticks)", re.compile(r"ee_hold|hold_target|delta_ik|ik_point|delta_fk|closure")),
    ("mixer", re.compile(r"mixer_")),
    ("rotation R_WB", re.compile(r"rotation_from_euler")),
    ("controller glue: inputs, holds, telemetry, C interface", re.compile(r"FlightController|dq_fc_|memcpy|memset|"
                                                                         r"memmove|take|steps_in|copy_position|"
                                                                         r"clamp_joints|clear_l1|reset_l1|clear_ctf|"
                                                                         r"reset_ctf")),
]


def stage_of(sym: str) -> str:
    for name, rx in STAGES:
        if rx.search(sym):
            return name
    return "other"


def stage_split(step: dict) -> list[tuple[str, int, int]]:
    """(stage, instructions, cycles) of one traced step, largest first (STAGES)."""
    ins, cyc = Counter(), Counter()
    for sym, n in step["func"].items():
        ins[stage_of(sym)] += n
    for sym, n in step["func_cycles"].items():
        cyc[stage_of(sym)] += n
    return sorted(((k, ins[k], cyc[k]) for k in ins), key=lambda r: -r[2])


def function_split(steps, key: str = "func") -> list[tuple[str, float]]:
    """Mean per step by function (key "func": instructions, "func_cycles": cycles), largest first."""
    tot = defaultdict(int)
    for s in steps:
        for k, v in s[key].items():
            tot[k] += v
    n = max(len(steps), 1)
    return sorted(((k, v / n) for k, v in tot.items()), key=lambda kv: -kv[1])
