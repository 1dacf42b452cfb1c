"""``deltaquad run SCENARIO_FILE --out DIR [--duration S] [--seed N] [--set key=value]``:
run one scenario in the simulator, write the log (Parquet, incrementally) and
``metrics.json``.

Python sets up, then advances the C++ loop in chunks (``logging.chunk_s`` of simulated
time), appending each chunk's log rows to the Parquet writer and updating the progress
bar; the flight ends at the duration or cleanly on an empty battery, a crash or a MuJoCo
warning (``termination`` in metrics.json).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

from .controller import attach, load_controller
from .logio import LogWriter
from .plant import STREAMS, build_plant
from .scenario import Scenario, ScenarioError, load_scenario, scenario_to_dict
from .world import world_geoms

TERMINATION = {0: "completed", 1: "battery_empty", 2: "crashed", 3: "mujoco_warning", 4: "nonfinite"}


def run_scenario(s: Scenario, out: str | Path | None = None, *, controller=None, progress: bool = False,
                 profile: bool = False, observer=None, model=None, objects=()) -> dict:
    """Run ``s``; write ``out``/log and ``out``/metrics.json if ``out`` is given.
    ``controller``: an object with ``step(inp, out)`` (else made from ``s.controller``).
    ``profile``: add the loop's time split (MuJoCo, controller, C++ loop, Python side).
    ``observer``: an object with ``every_s`` [s] and ``__call__(plant)``, called at the start
    and every ``every_s`` of simulated time (the loop then runs in chunks of that length);
    it may read ``plant.model``/``plant.data`` (e.g. contacts) and must not write them.
    ``model``: a prebuilt MuJoCo model of the scene (else ``build_model(s)``).
    ``objects``: extra world shapes for the viewers, not in the physics (deltaquad.sim.world);
    with the scene's static geoms they go to log/meta.json as ``world``.
    ``s.disturbance`` is applied by the plant (SimConfig.dist_tick)."""
    plant = build_plant(s, model, profile=profile)
    ctrl = controller if controller is not None else load_controller(s.controller.kind, s.controller.entry,
                                                                    plant.context, spec=s.controller)
    sim = plant.sim
    attach(sim, ctrl)
    dt = float(plant.model.opt.timestep)
    n_total = int(round(s.duration / dt))
    chunk = max(1, int(round(s.logging.chunk_s / dt)))
    sim.reserve_logs(chunk)
    sim.reset(plant.hover_omega)
    obs_every = max(1, int(round(observer.every_s / dt))) if observer is not None else None
    if observer is not None:
        observer(plant)
    writer = None
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        world = world_geoms(plant.model) + [dict(o) for o in objects]
        writer = LogWriter(out, {"scenario": scenario_to_dict(s), "world": world}, background=True)
    columns = [sim.columns(i) for i in range(len(STREAMS))]
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=round(s.duration, 3), unit="sim s", file=sys.stderr, dynamic_ncols=True,
                   bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} sim s [{elapsed}<{remaining}{postfix}]")
    status = 0
    wall0 = time.perf_counter()
    state0 = sim.state()
    done = 0
    while done < n_total and status == 0:
        n = min(chunk - done % chunk, n_total - done)
        if obs_every is not None:
            n = min(n, obs_every - done % obs_every)
        status = sim.run(n)
        done = sim.tick
        if obs_every is not None and done % obs_every == 0:
            observer(plant)
        if done % chunk and done < n_total and status == 0:
            continue  # logs are taken on whole chunks (one Parquet part each)
        if writer is not None:
            for i, name in enumerate(STREAMS):
                writer.append(name, columns[i], sim.take(i))
        else:
            for i in range(len(STREAMS)):
                sim.take(i)
        if bar is not None:
            el = time.perf_counter() - wall0
            bar.set_postfix_str(f"{sim.time / max(el, 1e-9):.0f}x real time")
            bar.update(round(sim.time - bar.n, 3))
    wall = time.perf_counter() - wall0
    if bar is not None:
        bar.close()
    st = sim.state()
    metrics = {
        "scenario": s.name,
        "seed": s.seed,
        "termination": TERMINATION[status],
        "sim_time_s": sim.time,
        "wall_time_s": wall,
        "real_time_factor": sim.time / wall if wall > 0 else math.inf,
        "max_position_error_m": st["max_position_error"],
        "rms_attitude_error_deg": math.degrees(math.sqrt(st["sum_sq_attitude_error"] / max(st["ticks"], 1))),
        "max_attitude_error_deg": math.degrees(st["max_attitude_error"]),
        "energy_used_J": st["energy_J"],
        "charge_used_C": st["charge_C"],
        "battery_loss_J": st["loss_J"],
        "battery_voltage_min_V": st["min_voltage"],
        "battery_voltage_end_V": st["voltage"],
        "soc_start": state0["soc"],
        "soc_end": st["soc"],
        "radio_packets_sent": st["radio_sent"],
        "radio_packets_lost": st["radio_lost"],
        "radio_packets_late": st["radio_late"],
        "mocap_fixes": st["mocap_delivered"],
        "mujoco_warnings": st["mujoco_warnings"],
        "physics_hz": 1.0 / dt,
        "control_hz": s.rates.control_hz,
        "log_rows": dict(writer.rows) if writer is not None else {},
        "log_rows_dropped": {name: sim.dropped(i) for i, name in enumerate(STREAMS) if sim.dropped(i)},
    }
    if profile:
        metrics["profile"] = {"seconds_mujoco": st["seconds_mujoco"], "seconds_controller": st["seconds_controller"],
                              "seconds_cpp_loop": st["seconds_total"], "seconds_wall": wall}
    if writer is not None:
        writer.close()
        (out / "metrics.json").write_text(json.dumps(metrics, indent=2))
    return metrics


def add_parser(sub) -> None:
    """Register ``run`` on the CLI's subparsers (called by deltaquad.cli)."""
    p = sub.add_parser("run", help="run one scenario in the simulator; write the log and metrics.json")
    p.add_argument("scenario", help="scenario file (TOML) or a shipped scenario's name, e.g. hover")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--duration", type=float, help="simulated time [s] (overrides the scenario's)")
    p.add_argument("--seed", type=int, help="random seed (overrides the scenario's)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="overrides",
                   help="override a scenario field by its dotted path, e.g. --set wind.mean=[2,0,0]")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_run)


def _cmd_run(args: argparse.Namespace) -> int:
    overrides = list(args.overrides)
    if args.duration is not None:
        overrides.append(f"duration={args.duration!r}")
    if args.seed is not None:
        overrides.append(f"seed={args.seed}")
    try:
        s = load_scenario(args.scenario, overrides)
        m = run_scenario(s, args.out, progress=not args.no_progress and sys.stderr.isatty())
    except ScenarioError as e:
        print(f"deltaquad run: {e}", file=sys.stderr)
        return 2
    print(f"run: {m['termination']} after {m['sim_time_s']:.2f} s sim in {m['wall_time_s']:.2f} s wall "
          f"({m['real_time_factor']:.0f}x real time); max position error {m['max_position_error_m'] * 1000:.1f} mm, "
          f"rms attitude error {m['rms_attitude_error_deg']:.2f} deg, energy {m['energy_used_J']:.0f} J, "
          f"V_min {m['battery_voltage_min_V']:.2f} V, radio lost {m['radio_packets_lost']}; wrote {args.out}")
    return 0 if m["termination"] == "completed" else 1


__all__ = ["run_scenario", "add_parser", "TERMINATION"]
