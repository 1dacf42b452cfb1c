"""``deltaquad run SCENARIO_FILE --out DIR [--duration S] [--seed N] [--set key=value] [--overwrite]``:
run one scenario in the simulator, write the log (Parquet, incrementally) and
``metrics.json`` (strict JSON).

Python sets up, then advances the C++ loop in chunks (``logging.chunk_s`` of simulated
time), appending each chunk's log rows to the Parquet writer and updating the progress
bar; the flight ends at the duration or cleanly on an empty battery, a crash, an
overload, an arm reference outside the workspace, a landing or a MuJoCo warning
(``termination`` in metrics.json, docs/robustness.md); the exit code is 0 only for
``completed``.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from .controller import attach, load_controller
from .logio import LogWriter
from .outcome import arm_reach_stop, dumps, os_error_message, prepare_out, strict_json
from .plant import STREAMS, build_plant
from .scenario import Scenario, ScenarioError, load_scenario, scenario_to_dict

TERMINATION = {0: "completed", 1: "battery_empty", 2: "crashed", 3: "mujoco_warning", 4: "nonfinite",
               5: "overloaded"}

#: The health monitor's telemetry flag bits (core/include/dq/health.hpp).
HEALTH_FLAGS = {"battery_low": 1 << 24, "arm_silent": 1 << 25, "arm_stuck": 1 << 26, "arm_frozen": 1 << 27,
                "imu_lost": 1 << 28, "landing": 1 << 29}


def run_scenario(s: Scenario, out: str | Path | None = None, *, controller=None, progress: bool = False,
                 profile: bool = False, observer=None, model=None, overwrite: bool = False) -> dict:
    """Run ``s``; write ``out``/log and ``out``/metrics.json if ``out`` is given.
    ``controller``: an object with ``step(inp, out)`` (else made from ``s.controller``).
    ``profile``: add the loop's time split (MuJoCo, controller, C++ loop, Python side).
    ``observer``: an object with ``every_s`` [s] and ``__call__(plant)``, called at the start
    and every ``every_s`` of simulated time (the loop then runs in chunks of that length);
    it may read ``plant.model``/``plant.data`` (e.g. contacts) and must not write them.
    ``model``: a prebuilt MuJoCo model of the scene (else ``build_model(s)``).
    ``s.disturbance`` is applied by the plant (SimConfig.dist_tick).
    ``out`` must be empty or absent; a previous run there is cleared first with ``overwrite``
    (outcome.prepare_out). ``termination`` is ``completed`` only when the whole scenario was
    flown: an arm reference that leaves the workspace ends the run there as
    ``arm_unreachable`` (``metrics["arm_unreachable"]`` names the waypoint)."""
    arm_stop = arm_reach_stop(s)  # ScenarioError if the first waypoint is unreachable
    if out is not None:
        out = prepare_out(out, overwrite)
    plant = build_plant(s, model, profile=profile)
    ctrl = controller if controller is not None else load_controller(s.controller.kind, s.controller.entry,
                                                                    plant.context, spec=s.controller)
    sim = plant.sim
    attach(sim, ctrl)
    dt = float(plant.model.opt.timestep)
    n_total = int(round(s.duration / dt))
    if arm_stop is not None:
        n_total = min(n_total, max(1, int(math.floor(arm_stop[0] / dt))))
    chunk = max(1, int(round(s.logging.chunk_s / dt)))
    sim.reserve_logs(chunk)
    sim.reset(plant.hover_omega)
    obs_every = max(1, int(round(observer.every_s / dt))) if observer is not None else None
    if observer is not None:
        observer(plant)
    writer = None
    if out is not None:
        writer = LogWriter(out, {"scenario": scenario_to_dict(s)}, background=True)
    columns = [sim.columns(i) for i in range(len(STREAMS))]
    tel = STREAMS.index("telemetry")
    flag_col = columns[tel].index("flags")
    health = 0  # every telemetry flag the flight code raised (health monitor bits 24..29)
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
        for i, name in enumerate(STREAMS):
            rows = sim.take(i)
            if i == tel and len(rows):
                health |= int(np.bitwise_or.reduce(np.nan_to_num(rows[:, flag_col]).astype(np.int64)))
            if writer is not None:
                writer.append(name, columns[i], rows)
        if bar is not None:
            el = time.perf_counter() - wall0
            bar.set_postfix_str(f"{sim.time / max(el, 1e-9):.0f}x real time")
            bar.update(round(sim.time - bar.n, 3))
    wall = time.perf_counter() - wall0
    if bar is not None:
        bar.close()
    st = sim.state()
    termination = TERMINATION[status]
    if status == 0 and arm_stop is not None:
        termination = "arm_unreachable"
    if termination == "overloaded" and health & HEALTH_FLAGS["landing"]:
        termination = "landed"  # below its reference because the flight code chose to land
    metrics = {
        "scenario": s.name,
        "seed": s.seed,
        "termination": termination,
        "sim_time_s": sim.time,
        "wall_time_s": wall,
        "real_time_factor": sim.time / wall if wall > 0 else math.inf,
        "max_position_error_m": st["max_position_error"],
        "rms_attitude_error_deg": math.degrees(math.sqrt(st["sum_sq_attitude_error"] / max(st["ticks"], 1))),
        "energy_used_J": st["energy_J"],
        "charge_used_C": st["charge_C"],
        "battery_loss_J": st["loss_J"],
        "battery_voltage_min_V": st["min_voltage"],
        "battery_voltage_end_V": st["voltage"],
        "soc_start": state0["soc"],
        "soc_end": st["soc"],
        "radio_packets_sent": st["radio_sent"],
        # the ground truth: packets that never arrived (a sequence-gap count sees no loss
        # when nothing arrives at all); the vehicle's own gap count is radio_packets_lost_seen
        "radio_packets_lost": st["radio_dropped_in_air"],
        "radio_packets_lost_seen": st["radio_lost"],
        "radio_packets_late": st["radio_late"],
        "mocap_fixes": st["mocap_delivered"],
        "mujoco_warnings": st["mujoco_warnings"],
        "physics_hz": 1.0 / dt,
        "control_hz": s.rates.control_hz,
        "log_rows": dict(writer.rows) if writer is not None else {},
        "log_rows_dropped": {name: sim.dropped(i) for i, name in enumerate(STREAMS) if sim.dropped(i)},
    }
    if termination == "arm_unreachable":
        metrics["arm_unreachable"] = arm_stop[1]
    metrics["health"] = [name for name, bit in HEALTH_FLAGS.items() if health & bit]
    if profile:
        metrics["profile"] = {"seconds_mujoco": st["seconds_mujoco"], "seconds_controller": st["seconds_controller"],
                              "seconds_cpp_loop": st["seconds_total"], "seconds_wall": wall}
    if writer is not None:
        writer.close()
        tmp = out / ".metrics.json.tmp"
        tmp.write_text(dumps(metrics))
        os.replace(tmp, out / "metrics.json")  # whole or absent: absent means the run was cut short
    return strict_json(metrics)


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
    p.add_argument("--overwrite", action="store_true",
                   help="replace a previous run in --out (cleared first); without it a non-empty --out is refused")
    p.set_defaults(func=_cmd_run)


def _cmd_run(args: argparse.Namespace) -> int:
    overrides = list(args.overrides)
    if args.duration is not None:
        overrides.append(f"duration={args.duration!r}")
    if args.seed is not None:
        overrides.append(f"seed={args.seed}")
    try:
        s = load_scenario(args.scenario, overrides)
        m = run_scenario(s, args.out, progress=not args.no_progress, overwrite=args.overwrite)
    except ScenarioError as e:
        print(f"deltaquad run: {e}", file=sys.stderr)
        return 2
    except OSError as e:  # the disk filled up or --out went away during the run
        print(f"deltaquad run: {os_error_message(Path(args.out), e)}", file=sys.stderr)
        return 2
    if m["termination"] == "arm_unreachable":
        print(f"run: arm_unreachable at t = {m['arm_unreachable']['t_s']:.3f} s: {m['arm_unreachable']['reason']}",
              file=sys.stderr)
    def f(key: str, spec: str, scale: float = 1.0) -> str:
        v = m.get(key)
        return "n/a" if v is None else format(v * scale, spec)

    print(f"run: {m['termination']} after {m['sim_time_s']:.2f} s sim in {m['wall_time_s']:.2f} s wall "
          f"({f('real_time_factor', '.0f')}x real time); max position error "
          f"{f('max_position_error_m', '.1f', 1000)} mm, rms attitude error {f('rms_attitude_error_deg', '.2f')} deg, "
          f"energy {f('energy_used_J', '.0f')} J, V_min {f('battery_voltage_min_V', '.2f')} V, "
          f"radio lost {m['radio_packets_lost']}; wrote {args.out}")
    return 0 if m["termination"] == "completed" else 1


__all__ = ["run_scenario", "add_parser", "TERMINATION"]
