"""Processor in the loop against the host: one thesis ch. 6 scenario flown with the core
FlightController on the host (``controller.impl = "cpp"``, double precision, the C++ port)
and on the emulated STM32F405 (``controller.impl = "mcu"``, the float flight image under
qemu-system-arm). Prints the flight metrics of both (deltaquad.studies.stabilisation), the
largest difference of every logged controller output (telemetry and control streams), the
MCU's instructions per step and the wall time and real-time factor of each run.

    .venv/bin/python benchmarks/pil.py [--run 6.5/ctf_l1] [--out out/pil] [--duration S]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from deltaquad.sim.logio import read_stream_numpy
from deltaquad.sim.runner import run_scenario
from deltaquad.sim.scenario import load_scenario
from deltaquad.studies.stabilisation import metrics, runs


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", default="6.5/ctf_l1", help="a deltaquad.studies.stabilisation run key")
    ap.add_argument("--out", default="out/pil")
    ap.add_argument("--duration", type=float)
    a = ap.parse_args()
    run = next(r for r in runs._runs() if r.key == a.run)
    path = run.file
    out = Path(a.out)
    res = {}
    for impl in ("cpp", "mcu"):
        ov = [f"controller.impl={impl}"] + ([f"duration={a.duration}"] if a.duration else [])
        s = load_scenario(path, ov)
        d = out / f"{a.run.replace('/', '-')}-{impl}"
        m = run_scenario(s, d)
        res[impl] = {"dir": d, "run": m, "flight": metrics.run_metrics(run, d) if m["termination"] == "completed"
                     else {}}
        print(f"{impl}: {m['termination']} {m['sim_time_s']:.2f} s sim in {m['wall_time_s']:.1f} s wall "
              f"({m['real_time_factor']:.3f}x real time)", flush=True)
    print("\nflight metrics (cpp = host double, mcu = emulated chip, float)")
    rel = {}
    for k, v in res["cpp"]["flight"].items():
        w = res["mcu"]["flight"].get(k)
        if isinstance(v, float) and isinstance(w, float):
            r = abs(w - v) / abs(v) if v else math.nan
            rel[k] = r
            print(f"  {k:45s} {v:12.6g} {w:12.6g}  diff {w - v:+.3g} ({100 * r:.3f} %)")
    print("\nlargest |mcu - cpp| of each logged controller output")
    diffs = {}
    for stream in ("telemetry", "control"):
        A = read_stream_numpy(res["cpp"]["dir"], stream)
        B = read_stream_numpy(res["mcu"]["dir"], stream)
        n = min(len(A["t"]), len(B["t"]))
        for c in A:
            if c == "t" or c.startswith("mcu_") or c == "flags":
                continue
            x, y = np.asarray(A[c][:n], float), np.asarray(B[c][:n], float)
            if not np.isfinite(x).any():
                continue
            d = float(np.nanmax(np.abs(x - y)))
            diffs[f"{stream}.{c}"] = d
            print(f"  {stream}.{c:28s} {d:.3g}  (range {np.nanmin(x):.3g} .. {np.nanmax(x):.3g})")
    tm = read_stream_numpy(res["mcu"]["dir"], "telemetry")
    insn = tm["mcu_insn"]
    print(f"\nMCU step: {np.nanmean(insn):.0f} insn mean, {np.nanmax(insn):.0f} max "
          f"({np.nanmax(tm['mcu_us_168MHz']):.1f} us at 168 MHz), overruns {int(np.nansum(tm['mcu_overrun']))}")
    summary = {"run": a.run, "wall": {k: r["run"]["wall_time_s"] for k, r in res.items()},
               "real_time_factor": {k: r["run"]["real_time_factor"] for k, r in res.items()},
               "flight_relative_diff": rel, "output_max_abs_diff": diffs,
               "mcu_insn_mean": float(np.nanmean(insn)), "mcu_insn_max": float(np.nanmax(insn))}
    (out / f"{a.run.replace('/', '-')}-summary.json").write_text(json.dumps(summary, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
