"""Processor in the loop against the host, three ways: one thesis ch. 6 scenario flown
closed loop with the core FlightController

- ``cpp``: the C++ port on the host, double precision (plant/include/dqp/flight_controller_port.hpp);
- ``host_float``: the C interface (firmware/include/dq_flight.h) built for the host over
  the float core (dq::real = float), stepped through the bindings;
- ``mcu``: the flight image on the emulated STM32F405 (qemu-system-arm, semihosting link).

Prints each run's wall time and real-time factor (with the load average around it) and
the MCU run's wall time as a ratio of the host double run's; the flight metrics of the
three (deltaquad.studies.stabilisation) and their relative differences; per pair the
largest difference of every logged controller output (telemetry and control streams);
the MCU's instructions per step. Then the inputs the MCU received are replayed open loop
through the host C interface over the double core and over the float core: the largest
difference of each output between the three on identical inputs. ``--uart S`` also flies
the first S simulated seconds over the USART link and times them.

    .venv/bin/python benchmarks/pil.py [--run 6.5/ctf_l1 ...] [--out out/pil] [--duration S] [--uart 0.5]

With several runs a closing table gives per scenario the proof metrics of the three, the
largest output difference relative to its range and the MCU's instructions and speed.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import sys
import time
from pathlib import Path

import numpy as np

from deltaquad import _core
from deltaquad.sim import mcu as mcu_mod
from deltaquad.sim.controller import load_controller
from deltaquad.sim.logio import read_stream_numpy
from deltaquad.sim.plant import build_plant
from deltaquad.sim.runner import run_scenario
from deltaquad.sim.scenario import load_scenario
from deltaquad.studies.stabilisation import metrics, runs

IMPLS = ("cpp", "host_float", "mcu")
PAIRS = (("host_float", "cpp"), ("mcu", "host_float"), ("mcu", "cpp"))
OUTPUTS = [f"omega_{i}" for i in range(1, 5)] + [f"omega_norm_{i}" for i in range(1, 5)] + \
    [f"theta_cmd_{i}" for i in range(3)] + [f"torque_cmd_{a}" for a in "xyz"] + ["thrust_cmd"] + \
    [f"att_cmd_{a}" for a in ("roll", "pitch", "yaw")] + [f"torque_ff_{a}" for a in "xyz"] + \
    [f"torque_l1_{a}" for a in "xyz"]


def cpu_seconds() -> float:
    """CPU time (user + system) of this process and of its reaped children (the emulator)."""
    a, b = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return a.ru_utime + a.ru_stime + b.ru_utime + b.ru_stime


def fly(path, impl, overrides, d, max_time=None, link=None):
    """One closed-loop run: (runner metrics, the controller, wall time incl. start-up, load before, after,
    CPU time of the simulator and the emulator incl. start-up)."""
    s = load_scenario(path, [f"controller.impl={impl}", *overrides])
    load0 = os.getloadavg()[0]
    c0 = cpu_seconds()
    t0 = time.perf_counter()
    plant = build_plant(s)
    if impl == "mcu" and link is not None:
        params = load_controller(s.controller.kind, s.controller.entry, plant.context,
                                 spec=load_scenario(path, overrides).controller).params
        ctrl = mcu_mod.McuFlightController(params, plant.context, link=link)
    else:
        ctrl = load_controller(s.controller.kind, s.controller.entry, plant.context, spec=s.controller)
    try:
        m = run_scenario(s, d, controller=ctrl, max_time=max_time, overwrite=True)
    finally:
        if hasattr(ctrl, "close"):
            ctrl.close()
    return m, ctrl, time.perf_counter() - t0, load0, os.getloadavg()[0], cpu_seconds() - c0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", nargs="+", default=["6.5/ctf_l1"], help="deltaquad.studies.stabilisation run keys")
    ap.add_argument("--out", default="out/pil")
    ap.add_argument("--duration", type=float)
    ap.add_argument("--uart", type=float, default=0.0, help="simulated seconds flown over the USART link too")
    a = ap.parse_args()
    keys = {r.key: r for r in runs._runs()}
    bad = [k for k in a.run if k not in keys]
    if bad:
        ap.error(f"--run {bad[0]!r} is not a run key: one of {', '.join(keys)}")
    summaries = [compare(keys[k], Path(a.out), [f"duration={a.duration}"] if a.duration else [], a.uart)
                 for k in a.run]
    if len(summaries) > 1:
        scenario_table(summaries)
    return 0


def scenario_table(summaries) -> None:
    """Per scenario: the two proof metrics of the three runs, the largest output difference
    relative to the output's range, the MCU's instructions and real-time factor."""
    print("\nper scenario (closed loop): peak excited-axis error [deg], peak tau_m [mN m] of cpp / host_float / "
          "mcu; largest |mcu - host_float| of any logged output over its range; MCU insn mean / max; RT")
    for sm in summaries:
        f = sm["flight"]
        e = " / ".join(f"{f[i].get('peak_excited_axis_error_deg', math.nan):.7g}" for i in IMPLS)
        t = " / ".join(f"{f[i].get('peak_tau_m_mNm', math.nan):.7g}" for i in IMPLS)
        worst = max(sm["output_relative_diff"]["mcu-host_float"].items(), key=lambda kv: kv[1],
                    default=("-", math.nan))
        print(f"  {sm['run']:14s} {e}   {t}   {worst[1]:.2g} ({worst[0]})   {sm['mcu_insn_mean']:.0f} / "
              f"{sm['mcu_insn_max']:.0f}   {sm['real_time_factor']['mcu']:.2f}x (load {sm['load_average']['mcu'][1]:.1f})")


def compare(run, out: Path, ov: list, uart_s: float) -> dict:
    """The three closed-loop runs of ``run`` and their comparison (printed; returned and written as JSON)."""
    res = {}
    for impl in IMPLS:
        d = out / f"{run.key.replace('/', '-')}-{impl}"
        m, ctrl, wall_all, l0, l1, cpu = fly(run.file, impl, ov, d)
        res[impl] = {"dir": d, "run": m, "ctrl": ctrl, "wall_all": wall_all, "load": (l0, l1), "cpu": cpu,
                     "flight": metrics.run_metrics(run, d) if m["termination"] == "completed" else {}}
        print(f"{impl:10s}: {m['termination']} {m['sim_time_s']:.2f} s sim in {m['wall_time_s']:.2f} s wall "
              f"({m['real_time_factor']:.2f}x real time; {wall_all:.2f} s with start-up), CPU {cpu:.2f} s "
              f"(simulator + emulator, {m['sim_time_s'] / cpu:.2f} sim s per CPU s), "
              f"load average {l0:.2f} -> {l1:.2f}", flush=True)
    ratio = res["mcu"]["run"]["wall_time_s"] / res["cpp"]["run"]["wall_time_s"]
    print(f"MCU wall / host double wall: {ratio:.1f}; MCU CPU / host double CPU: "
          f"{res['mcu']['cpu'] / res['cpp']['cpu']:.1f}")
    uart = None
    if uart_s > 0:
        d = out / f"{run.key.replace('/', '-')}-mcu-uart"
        m, _, _, l0, l1, _ = fly(run.file, "mcu", ov, d, max_time=uart_s, link="uart")
        steps = round(m["sim_time_s"] / 0.002)
        uart = {"sim_s": m["sim_time_s"], "wall_s": m["wall_time_s"], "real_time_factor": m["real_time_factor"],
                "ms_per_step": 1e3 * m["wall_time_s"] / steps, "load": (l0, l1)}
        print(f"uart link: {m['sim_time_s']:.2f} s sim in {m['wall_time_s']:.2f} s wall ({m['real_time_factor']:.3f}x "
              f"real time, {uart['ms_per_step']:.1f} ms a step), load average {l0:.2f} -> {l1:.2f}")

    print("\nflight metrics                          " + "".join(f"{i:>14s}" for i in IMPLS) +
          "".join(f"   {p} - {q} (relative)" for p, q in PAIRS))
    rel = {f"{p}-{q}": {} for p, q in PAIRS}
    for k, v in res["cpp"]["flight"].items():
        vals = [res[i]["flight"].get(k) for i in IMPLS]
        if not all(isinstance(x, float) for x in vals):
            continue
        line = f"  {k:40s}" + "".join(f"{x:14.7g}" for x in vals)
        for p, q in PAIRS:
            x, y = res[p]["flight"][k], res[q]["flight"][k]
            r = abs(x - y) / abs(y) if y else math.nan
            rel[f"{p}-{q}"][k] = r
            line += f"  {x - y:+10.2e} ({100 * r:.5f} %)"
        print(line)

    print("\nlargest difference of each logged controller output, per pair (closed loop)")
    print(f"  {'stream.column':36s}" + "".join(f"{p + '-' + q:>20s}" for p, q in PAIRS) + "   range (cpp)")
    diffs = {f"{p}-{q}": {} for p, q in PAIRS}
    reldiffs = {f"{p}-{q}": {} for p, q in PAIRS}
    data = {i: {st: read_stream_numpy(res[i]["dir"], st) for st in ("telemetry", "control")} for i in IMPLS}
    for stream in ("telemetry", "control"):
        for c in data["cpp"][stream]:
            if c == "t" or c.startswith("mcu_") or c == "flags":
                continue
            x = np.asarray(data["cpp"][stream][c], float)
            if not np.isfinite(x).any():
                continue
            line = f"  {stream + '.' + c:36s}"
            for p, q in PAIRS:
                A, B = data[p][stream][c], data[q][stream][c]
                n = min(len(A), len(B))
                e = np.abs(np.asarray(A[:n], float) - np.asarray(B[:n], float))
                dd = float(np.nanmax(e)) if np.isfinite(e).any() else math.nan  # nan: not logged by one
                diffs[f"{p}-{q}"][f"{stream}.{c}"] = dd
                span = float(np.nanmax(x) - np.nanmin(x))
                if math.isfinite(dd) and span > 1e-9:  # relative to a range that is not rounding noise
                    reldiffs[f"{p}-{q}"][f"{stream}.{c}"] = dd / span
                line += f"{dd:20.3g}"
            print(line + f"   {np.nanmin(x):.3g} .. {np.nanmax(x):.3g}")
    flags_equal = {f"{p}-{q}": bool(np.array_equal(data[p]["telemetry"]["flags"], data[q]["telemetry"]["flags"]))
                   for p, q in PAIRS}
    print(f"  flags equal: {flags_equal}")

    tm = data["mcu"]["telemetry"]
    insn = tm["mcu_insn"]
    print(f"\nMCU step: {np.nanmean(insn):.0f} insn mean, {np.nanmax(insn):.0f} max "
          f"({np.nanmax(tm['mcu_us_168MHz']):.1f} us at 168 MHz), overruns {int(np.nansum(tm['mcu_overrun']))}")

    rec = res["mcu"]["ctrl"].record
    x = np.asarray(rec["inputs"])
    got = np.asarray(rec["outputs"], np.float64)
    args = (res["mcu"]["ctrl"]._blob, x[:, 0].copy(), x[:, 1:16].copy(), x[:, 16:36].copy())
    f64, _ = _core.firmware.replay(*args)
    f32, _ = _core.firmware.replay_f32(*args)
    f64, f32 = f64.astype(np.float64), f32.astype(np.float64)
    print(f"\nthe MCU's {len(x)} inputs replayed on the host: largest difference of each output")
    print(f"  {'output':16s} {'mcu - f32':>11s} {'mcu - f64':>11s} {'f32 - f64':>11s}   max |f64|")
    replay = {}
    for i, nme in enumerate(OUTPUTS):
        r = (float(np.abs(got[:, i] - f32[:, i]).max()), float(np.abs(got[:, i] - f64[:, i]).max()),
             float(np.abs(f32[:, i] - f64[:, i]).max()))
        replay[nme] = r
        print(f"  {nme:16s} {r[0]:11.3g} {r[1]:11.3g} {r[2]:11.3g}   {np.abs(f64[:, i]).max():.3g}")
    summary = {"run": run.key,
               "wall": {k: r["run"]["wall_time_s"] for k, r in res.items()},
               "wall_with_startup": {k: r["wall_all"] for k, r in res.items()},
               "real_time_factor": {k: r["run"]["real_time_factor"] for k, r in res.items()},
               "load_average": {k: r["load"] for k, r in res.items()},
               "cpu_s": {k: r["cpu"] for k, r in res.items()},
               "mcu_over_cpp_wall": ratio, "uart": uart,
               "flight": {k: r["flight"] for k, r in res.items()},
               "flight_relative_diff": rel, "output_max_abs_diff": diffs, "output_relative_diff": reldiffs,
               "flags_equal": flags_equal,
               "replay_mcu_f32_f64": replay,
               "mcu_insn_mean": float(np.nanmean(insn)), "mcu_insn_max": float(np.nanmax(insn))}
    (out / f"{run.key.replace('/', '-')}-summary.json").write_text(json.dumps(summary, indent=2, default=float))
    return summary


if __name__ == "__main__":
    sys.exit(main())
