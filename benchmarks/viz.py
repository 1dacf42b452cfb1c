"""Visualisation benchmark: a 60 s hover at 1 kHz (every model on) exported three ways,
with the page measured in headless Chromium.

Prints: the run's log rows; the replay page's size and its write time; the page's load
time (navigation to ready, and the page's own count from its first script) and the mean
time to move the slider to a new frame and draw it; the MCAP's size, message count and
write time; the animation's seconds per frame. The log write time of the same run is
the baseline the export times are given against.

    .venv/bin/python benchmarks/viz.py [--duration 60] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=60.0, help="simulated seconds (default 60)")
    ap.add_argument("--json", help="write the figures here")
    args = ap.parse_args()

    from playwright.sync_api import sync_playwright

    from deltaquad.sim.runner import run_scenario
    from deltaquad.sim.scenario import load_scenario
    from deltaquad.viz.animate import animate
    from deltaquad.viz.mcap_export import export_mcap
    from deltaquad.viz.replay import write_replay

    tmp = Path(tempfile.mkdtemp(prefix="dq_viz_bench_"))
    try:
        s = load_scenario(ROOT / "scenarios" / "hover.toml", [f"duration={args.duration!r}"])
        t0 = time.perf_counter()
        m = run_scenario(s, tmp / "run")
        t_run = time.perf_counter() - t0
        t0 = time.perf_counter()
        page = write_replay(tmp / "run", tmp / "replay.html")
        t_page = time.perf_counter() - t0
        with sync_playwright() as p:
            b = p.chromium.launch(executable_path=shutil.which("chromium") or "/usr/bin/chromium", headless=True,
                                  args=["--no-sandbox", "--disable-gpu"])
            pg = b.new_page(viewport={"width": 1280, "height": 800})
            t0 = time.perf_counter()
            pg.goto(page.as_uri())
            pg.wait_for_function("document.body.dataset.ready === '1'", timeout=120_000)
            t_load = time.perf_counter() - t0
            load_ms = pg.evaluate("replay.loadMs")
            frames = pg.evaluate("replay.frames")
            # a new frame drawn and read back (readPixels waits for the GPU: the real cost per step)
            step_ms = pg.evaluate("""() => { const n = 100, gl = replay.renderer.getContext(), px = new Uint8Array(4);
                const t0 = performance.now();
                for (let i = 0; i < n; i++) {
                  replay.setFrame(Math.floor(Math.random() * replay.frames)); replay.render();
                  gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
                }
                return (performance.now() - t0) / n; }""")
            b.close()
        t0 = time.perf_counter()
        mc, counts = export_mcap(tmp / "run", tmp / "run.mcap")
        t_mcap = time.perf_counter() - t0
        t0 = time.perf_counter()
        anim = animate(tmp / "run", tmp / "a.gif", fps=10, width=480, height=360, start=0.0, end=2.0)
        t_anim = time.perf_counter() - t0
        res = {
            "sim_s": m["sim_time_s"], "truth_rows": m["log_rows"]["truth"],
            "log_rows_total": sum(m["log_rows"].values()), "run_wall_s": t_run,
            "page_MB": page.stat().st_size / 1e6, "page_write_s": t_page, "page_frames": frames,
            "page_ready_s": t_load, "page_own_load_ms": load_ms, "slider_step_ms": step_ms,
            "mcap_MB": mc.stat().st_size / 1e6, "mcap_messages": sum(counts.values()), "mcap_write_s": t_mcap,
            "mcap_write_over_run": t_mcap / t_run, "page_write_over_run": t_page / t_run,
            "animate_s_per_frame": t_anim / anim.frames, "animate_renderer": anim.renderer,
        }
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    for k, v in res.items():
        print(f"{k:24s} {v:.4g}" if isinstance(v, float) else f"{k:24s} {v}")
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
