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
            if cur is not None:
                if prev_last is not None and prev_last[0] + prev_last[1] != pc:
                    cur["cycles"] += 2  # the previous block ended in a taken branch
                    cur["func_cycles"][sym or "?"] += 2
                for _, _, mn, ops in insns:
                    c = insn_cycles(mn, ops)
                    cur["insns"] += 1
                    cur["cycles"] += c
                    cur["func"][sym or "?"] += 1
                    cur["func_cycles"][sym or "?"] += c
                    if _is_float_double(mn, ops):
                        cur["double"] += 1
            prev_last = (insns[-1][0], insns[-1][1])
    return steps


def function_split(steps, key: str = "func") -> list[tuple[str, float]]:
    """Mean per step by function (key "func": instructions, "func_cycles": cycles), largest first."""
    tot = defaultdict(int)
    for s in steps:
        for k, v in s[key].items():
            tot[k] += v
    n = max(len(steps), 1)
    return sorted(((k, v / n) for k, v in tot.items()), key=lambda kv: -kv[1])
