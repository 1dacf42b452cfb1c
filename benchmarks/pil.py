"""Processor in the loop against the host: one thesis ch. 6 scenario flown with the core
FlightController on the host (``controller.impl = "cpp"``, double precision, the C++ port)
and on the emulated STM32F405 (``controller.impl = "mcu"``, the float flight image under
qemu-system-arm). Prints the flight metrics of both (deltaquad.studies.stabilisation), the
largest difference of every logged controller output (telemetry and control streams), the
MCU's instructions per step and the wall time and real-time factor of each run. Then the
inputs the MCU received are replayed through the same C interface on the host, over the
double core (``_core.firmware.replay``) and over the float core (``replay_f32``): the
largest difference of each output between the three on identical inputs.

    .venv/bin/python benchmarks/pil.py [--run 6.5/ctf_l1] [--out out/pil] [--duration S]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from deltaquad import _core
from deltaquad.sim.controller import load_controller
from deltaquad.sim.logio import read_stream_numpy
from deltaquad.sim.plant import build_plant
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
        if impl == "mcu":
            plant = build_plant(s)
            mcu = load_controller(s.controller.kind, s.controller.entry, plant.context, spec=s.controller)
            try:
                m = run_scenario(s, d, controller=mcu)
            finally:
                mcu.close()
        else:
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
    x = np.asarray(mcu.record["inputs"])
    got = np.asarray(mcu.record["outputs"], np.float64)
    args = (mcu._blob, x[:, 0].copy(), x[:, 1:16].copy(), x[:, 16:36].copy())
    f64, _ = _core.firmware.replay(*args)
    f32, _ = _core.firmware.replay_f32(*args)
    f64, f32 = f64.astype(np.float64), f32.astype(np.float64)
    names = [f"omega_{i}" for i in range(1, 5)] + [f"omega_norm_{i}" for i in range(1, 5)] + \
        [f"theta_cmd_{i}" for i in range(3)] + [f"torque_cmd_{a}" for a in "xyz"] + ["thrust_cmd"] + \
        [f"att_cmd_{a}" for a in ("roll", "pitch", "yaw")] + [f"torque_ff_{a}" for a in "xyz"] + \
        [f"torque_l1_{a}" for a in "xyz"]
    print(f"\nthe MCU's {len(x)} inputs replayed on the host: largest difference of each output")
    print(f"  {'output':16s} {'mcu - f32':>11s} {'mcu - f64':>11s} {'f32 - f64':>11s}   max |f64|")
    replay = {}
    for i, nme in enumerate(names):
        r = (float(np.abs(got[:, i] - f32[:, i]).max()), float(np.abs(got[:, i] - f64[:, i]).max()),
             float(np.abs(f32[:, i] - f64[:, i]).max()))
        replay[nme] = r
        print(f"  {nme:16s} {r[0]:11.3g} {r[1]:11.3g} {r[2]:11.3g}   {np.abs(f64[:, i]).max():.3g}")
    summary = {"run": a.run, "wall": {k: r["run"]["wall_time_s"] for k, r in res.items()},
               "real_time_factor": {k: r["run"]["real_time_factor"] for k, r in res.items()},
               "flight_relative_diff": rel, "output_max_abs_diff": diffs, "replay_mcu_f32_f64": replay,
               "mcu_insn_mean": float(np.nanmean(insn)), "mcu_insn_max": float(np.nanmax(insn))}
    (out / f"{a.run.replace('/', '-')}-summary.json").write_text(json.dumps(summary, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
